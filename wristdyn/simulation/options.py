"""Options of a closed-loop simulation: integration scheme, substeps, logging, compilation."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from pathlib import Path

from wristdyn.codegen import DEFAULT_COMPILER, DEFAULT_FLAGS
from wristdyn.exceptions import ParameterError
from wristdyn.params import require_positive
from wristdyn.simulation.channels import DEFAULT_LOG, LOG_GROUPS
from wristdyn.simulation.schemes import SCHEMES

#: plant substeps per controller tick when neither n_sub nor substep is given
DEFAULT_N_SUB = 10
#: relative tolerance on Ts / substep being an integer
_RATIO_TOL = 1e-9
_PARALLEL = ("serial", "thread")


@dataclass(frozen=True)
class SimOptions:
    """How a closed loop is simulated.

    method: substep scheme, one of ``"rk4"`` (default), ``"euler"``, ``"symplectic_euler"``
    n_sub: plant substeps per controller tick [1], ≥ 1 (default 10 unless ``substep`` given)
    substep: plant substep h [s]; the controller sample time Ts must be a whole multiple
        of it (then ``n_sub = Ts / h``); give n_sub or substep (or both, consistent)
    log: channel groups written to the trace, in order, from ``"states"``, ``"inputs"``,
        ``"outputs"`` (noise-free sensors), ``"measurements"`` (sensors + noise, channels
        named ``<output>_meas``), ``"references"``, ``"controller_states"``
    compile: generate C, compile and load the run (cached on disk); False evaluates the
        CasADi Function in its virtual machine (same numbers to rounding)
    compiler, flags: compiler command and optimisation flags (part of the cache key);
        a compiler that is not found gives the uncompiled Function with a CodegenWarning
    cache: folder of compiled libraries (default ``$WRISTDYN_CACHE`` or
        ``~/.cache/wristdyn``)
    parallelization: how a batch maps the run over parameter sets, ``"serial"`` or
        ``"thread"`` (generated pthread code)
    n_threads: threads for ``"thread"`` [1], ≥ 1
    """

    method: str = "rk4"
    n_sub: int | None = None
    substep: float | None = None
    log: tuple[str, ...] = DEFAULT_LOG
    compile: bool = True
    compiler: str = DEFAULT_COMPILER
    flags: tuple[str, ...] = DEFAULT_FLAGS
    cache: str | Path | None = None
    parallelization: str = "serial"
    n_threads: int = 2

    def __post_init__(self) -> None:
        if self.method not in SCHEMES:
            raise ParameterError(
                f"SimOptions: method must be one of {tuple(SCHEMES)}, got {self.method!r}"
            )
        if self.n_sub is not None:
            bad = isinstance(self.n_sub, bool) or not isinstance(self.n_sub, numbers.Integral)
            if bad or self.n_sub < 1:
                raise ParameterError(
                    f"SimOptions: n_sub (plant substeps per controller tick) must be an "
                    f"integer >= 1, got {self.n_sub!r}"
                )
        if self.substep is not None:
            require_positive("SimOptions", substep=self.substep)
        log = tuple(self.log)
        unknown = [g for g in log if g not in LOG_GROUPS]
        if unknown or not log or len(set(log)) != len(log):
            raise ParameterError(
                f"SimOptions: log must be distinct groups from {LOG_GROUPS}, got {log!r}"
            )
        object.__setattr__(self, "log", log)
        object.__setattr__(self, "flags", tuple(self.flags))
        if self.parallelization not in _PARALLEL:
            raise ParameterError(
                f"SimOptions: parallelization must be one of {_PARALLEL}, "
                f"got {self.parallelization!r}"
            )
        if isinstance(self.n_threads, bool) or int(self.n_threads) != self.n_threads:
            raise ParameterError(f"SimOptions: n_threads must be an integer, got {self.n_threads}")
        require_positive("SimOptions", n_threads=self.n_threads)

    def substeps(self, ts: float) -> tuple[int, float]:
        """``(n_sub, h)`` for controller sample time ``ts`` [s]: substeps per tick [1] and
        substep [s]. Raises :class:`ParameterError` naming Ts and the substep when Ts is not
        a whole multiple of the substep, or n_sub and substep disagree."""
        require_positive("SimOptions.substeps", ts=ts)
        if self.substep is None:
            n = DEFAULT_N_SUB if self.n_sub is None else int(self.n_sub)
            return n, ts / n
        ratio = ts / self.substep
        n = round(ratio)
        if n < 1 or not math.isclose(ratio, n, rel_tol=_RATIO_TOL, abs_tol=0.0):
            raise ParameterError(
                f"controller sample time Ts = {ts!r} s is not a whole multiple of the plant "
                f"substep {self.substep!r} s (Ts/substep = {ratio:.6g}); use substep = Ts/n "
                f"for an integer n >= 1, e.g. {ts / max(1, math.ceil(ratio)):.6g} s"
            )
        if self.n_sub is not None and self.n_sub != n:
            raise ParameterError(
                f"n_sub = {self.n_sub} disagrees with substep {self.substep!r} s at Ts = {ts!r} s "
                f"(Ts/substep = {n}); give one of them"
            )
        return n, ts / n
