"""The closed-loop engine: one CasADi tick, chained over the run, compiled and cached.

One controller tick of length Ts, from ``t_k`` to ``t_{k+1}``::

    y[k]       = h(x_k, p)
    y_meas[k]  = y[k] + noise[k]
    x_c[k+1], u[k] = step(x_c[k], y_meas[k], r[k], p_c)
    x_k,0 = x_k;  x_k,j+1 = post_step(Φ_h(x_k,j; u[k], p), x_k,j, u[k], p),  j < n_sub
    x_{k+1} = x_k,n_sub

with Φ_h one substep of the chosen scheme (h = Ts / n_sub) and ``post_step`` the plant's
optional projection. It is the CasADi Function

    tick(x, xc, r, noise, p, pc) -> (x_next, xc_next, out)

where ``out`` stacks the logged channels at ``t_k``. K ticks are chained inside a wrapper
Function named ``run<K>_<tick name>``: blocks of :data:`RUN_BLOCK` ticks (a ``mapaccum``
whose block Function outputs only the block's last x and xc), a ``mapaccum`` over the
blocks and one over the K mod RUN_BLOCK remaining ticks, so the run is one Function
``(x0, xc0, R[nr×K], Noise[ny×K], p, pc) -> (x_final[nx], xc_final[nxc], OUT[nout×K])``
with x_final, xc_final the states at t_K. The per-tick states are not output: the logged
channels hold whatever the trace needs (log "states" / "controller_states"), and copying
24 + 72 states per tick out of nested accumulations cost about a third of the run.
A batch over n parameter sets maps the run n times (``Function.map``, serial or threaded)
inside ``batch<n>_<run name>``.

Both are compiled with :func:`wristdyn.codegen.compile_function` (C code generation and
gcc) and cached on disk. The cache key is compact (:func:`wristdyn.codegen.with_cache_key`):
the serialized tick (model, scheme, n_sub, Ts, logged channels), K, the block size, the
number of sets and the mapping (serial / threads), plus the compiler, flags and casadi
version; serializing the whole run instead took gigabytes for long batches. An equal loop
built again loads without compiling. The library is called through
:class:`wristdyn.codegen.BufferedCall` (bound numpy buffers, no per-call conversion).
Without a compiler the uncompiled Function is used (a CodegenWarning says so).

Checks: a StabilityError names the first non-finite logged sample (OUT), else the final
states when they are not finite (sample K).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from wristdyn.codegen import BufferedCall, compile_function, with_cache_key
from wristdyn.exceptions import ParameterError, StabilityError, WristdynError
from wristdyn.params import NamedVector
from wristdyn.simulation.channels import (
    Channel,
    build_trace,
    checked_trace,
    log_channels,
    logged_values,
)
from wristdyn.simulation.controller import Controller
from wristdyn.simulation.layout import (
    Layout,
    check_column,
    names,
    params_from,
    vector_from,
)
from wristdyn.simulation.options import SimOptions
from wristdyn.simulation.plant import Plant
from wristdyn.simulation.schemes import get_scheme
from wristdyn.trace import Trace

FloatArray = NDArray[np.float64]

_RUN_INPUTS = ["x0", "xc0", "R", "Noise", "p", "pc"]
_RUN_OUTPUTS = ["x_final", "xc_final", "OUT"]
#: ticks per block of the run Function (see :meth:`ClosedLoop.run_function`)
RUN_BLOCK = 100


def _c_name(text: str) -> str:
    """A C identifier from a label (Function names become C symbols)."""
    s = re.sub(r"\W", "_", text)
    return s if s and not s[0].isdigit() else f"f_{s}"


def _compile(fun: Any, options: SimOptions) -> Any:
    """Compiled fun (or fun itself when ``options.compile`` is off or no compiler works)."""
    if not options.compile:
        return fun
    return compile_function(
        fun, compiler=options.compiler, flags=options.flags, cache=options.cache
    )


@dataclass
class _Runner:
    """A (compiled) run or batch Function bound to numpy buffers."""

    function: Any
    call: BufferedCall
    compiled: bool

    def __call__(self, inputs: Sequence[FloatArray]) -> list[FloatArray]:
        for buf, a in zip(self.call.inputs, inputs, strict=True):
            buf[:] = a
        self.call()
        if self.call.status != 0:  # pragma: no cover - generated code does not fail
            raise WristdynError(f"{self.function.name()} returned status {self.call.status}")
        return [o.copy() for o in self.call.outputs]


class ClosedLoop:
    """A plant and a sampled controller in closed loop, simulated by fixed substeps.

    plant: the continuous plant (:class:`~wristdyn.simulation.Plant`)
    controller: the sampled controller (:class:`~wristdyn.simulation.Controller`),
        sample time ``controller.ts`` [s], zero-order hold on u
    options: scheme, substeps, logging, compilation (:class:`SimOptions`)

    Raises :class:`ParameterError` when the controller's measurement or output size does
    not match the plant's outputs or inputs, or the sample time is not a whole multiple of
    the substep. Compiled runs are built lazily per horizon and kept on the instance.
    """

    def __init__(self, plant: Plant, controller: Controller, options: SimOptions | None = None):
        self.plant = plant
        self.controller = controller
        self.options = options if options is not None else SimOptions()
        owner = f"closed loop {plant.name!r} + {controller.name!r}"
        self._owner = owner
        check_column(owner, controller.step, "input", 1, "y_meas = plant outputs", plant.ny)
        check_column(owner, controller.step, "output", 1, "u = plant inputs", plant.nu)
        self.n_sub, self.substep = self.options.substeps(controller.ts)
        self.scheme = get_scheme(self.options.method)
        if self.scheme.name == "symplectic_euler" and not plant.positions:
            raise ParameterError(
                f"{owner}: method 'symplectic_euler' needs Plant(positions=...) naming the "
                f"position states among {', '.join(plant.state_names)}"
            )
        self.channels: tuple[Channel, ...] = log_channels(plant, controller, self.options.log)
        self.tick = self._build_tick()
        self._runners: dict[tuple[int, int], _Runner] = {}
        self._tick_serialized: str | None = None

    # ------------------------------------------------------------------ building

    @property
    def ts(self) -> float:
        """Controller sample time Ts [s]."""
        return float(self.controller.ts)

    def _build_tick(self) -> Any:
        try:
            return self._tick_with(ca.SX)
        except (RuntimeError, NotImplementedError, TypeError):  # an MX-only plant
            return self._tick_with(ca.MX)

    def _tick_with(self, sym: Any) -> Any:
        pl, ct = self.plant, self.controller
        x = sym.sym("x", pl.nx)
        # empty vectors are carried as one unused entry (bound buffers cannot be empty)
        xc_s = sym.sym("xc", _padded(ct.nxc))
        r_s = sym.sym("r", _padded(ct.nr))
        noise_s = sym.sym("noise", _padded(pl.ny))
        p_s = sym.sym("p", _padded(len(pl.params)))
        pc_s = sym.sym("pc", _padded(len(ct.params)))
        xc, r, noise = xc_s[: ct.nxc], r_s[: ct.nr], noise_s[: pl.ny]
        p, pc = p_s[: len(pl.params)], pc_s[: len(ct.params)]
        y = pl.h(x, p)
        y_meas = y + noise
        xc_next, u = ct.step(xc, y_meas, r, pc)
        if ct.nxc == 0:
            xc_next = xc_s
        positions = pl.position_indices()

        def rhs(z: Any) -> Any:
            return pl.f(z, u, p)

        xs = x
        for _ in range(self.n_sub):
            xn = self.scheme.step(rhs, xs, self.substep, positions)
            if pl.post_step is not None:
                xn = pl.post_step(xn, xs, u, p)
            xs = xn
        out = ca.vertcat(*logged_values(self.channels, x=x, u=u, y=y, y_meas=y_meas, r=r, xc=xc))
        name = _c_name(f"tick_{pl.name}_{ct.name}")
        return ca.Function(
            name,
            [x, xc_s, r_s, noise_s, p_s, pc_s],
            [xs, xc_next, out],
            ["x", "xc", "r", "noise", "p", "pc"],
            ["x_next", "xc_next", "out"],
        )

    def run_function(self, n_ticks: int) -> Any:
        """The uncompiled run of ``n_ticks`` ticks as one CasADi Function.

        ``(x0[nx], xc0[nxc], R[nr×K], Noise[ny×K], p[np], pc[npc]) ->
        (x_final[nx], xc_final[nxc], OUT[nout×K])``: the states after the last tick (at
        t_K) and, column k of OUT, the logged channels at t_k [layout units].
        An empty xc, r, noise, p or pc is one unused entry (value ignored).

        The ticks are chained in blocks of :data:`RUN_BLOCK` (a mapaccum inside a block
        Function that outputs only the block's last state, mapaccum'ed over the blocks),
        plus a mapaccum over the remaining K mod RUN_BLOCK ticks, so the per-tick states
        are never copied out. The Function carries a compact cache key
        (:func:`wristdyn.codegen.with_cache_key`: the serialized tick, K and this layout).
        """
        k = _require_ticks(n_ticks)
        tick = self.tick
        pl, ct = self.plant, self.controller
        args = [
            ca.MX.sym("x0", pl.nx),
            ca.MX.sym("xc0", _padded(ct.nxc)),
            ca.MX.sym("R", _padded(ct.nr), k),
            ca.MX.sym("Noise", _padded(pl.ny), k),
            ca.MX.sym("p", _padded(len(pl.params))),
            ca.MX.sym("pc", _padded(len(ct.params))),
        ]
        x0, xc0, R, Noise, p, pc = args
        q, rest = divmod(k, RUN_BLOCK)
        x, xc = x0, xc0
        outs = []
        if q:
            blk = self._block_function()
            n = q * RUN_BLOCK
            acc = blk.mapaccum(f"{blk.name()}_acc", q, 2)
            xs, xcs, out = acc(x, xc, R[:, :n], Noise[:, :n], p, pc)
            x, xc = xs[:, -1], xcs[:, -1]
            outs.append(out)
        if rest:
            n = q * RUN_BLOCK
            acc = tick.mapaccum(f"{tick.name()}_rest", rest, 2)
            xs, xcs, out = acc(x, xc, R[:, n:], Noise[:, n:], p, pc)
            x, xc = xs[:, -1], xcs[:, -1]
            outs.append(out)
        fun = ca.Function(
            f"run{k}_{tick.name()}", args, [x, xc, ca.horzcat(*outs)], _RUN_INPUTS, _RUN_OUTPUTS
        )
        return with_cache_key(fun, self._tick_key(), f"run ticks={k} block={RUN_BLOCK}")

    def _block_function(self) -> Any:
        """RUN_BLOCK ticks: ``(x, xc, R[nr×B], Noise[ny×B], p, pc) -> (x_B, xc_B, OUT)``."""
        tick = self.tick
        a = [
            ca.MX.sym(tick.name_in(i), tick.size1_in(i), RUN_BLOCK if i in (2, 3) else 1)
            for i in range(6)
        ]
        xs, xcs, outs = tick.mapaccum(f"{tick.name()}_acc", RUN_BLOCK, 2)(*a)
        return ca.Function(f"{tick.name()}_blk{RUN_BLOCK}", a, [xs[:, -1], xcs[:, -1], outs])

    def _tick_key(self) -> str:
        """The serialized tick (model, scheme, substeps, logged channels), once per loop."""
        if self._tick_serialized is None:
            self._tick_serialized = self.tick.serialize()
        return self._tick_serialized

    def batch_function(self, n_ticks: int, n_sets: int) -> Any:
        """The run mapped over ``n_sets`` sets: every input and output of
        :meth:`run_function` concatenated horizontally, set by set."""
        n = _require_ticks(n_sets, "n_sets")
        run = self.run_function(n_ticks)
        opts = self.options
        if opts.parallelization == "thread":
            mapped = run.map(n, "thread", min(n, int(opts.n_threads)))
        else:
            mapped = run.map(n, "serial")
        args = [ca.MX.sym(run.name_in(i), run.size1_in(i), run.size2_in(i) * n) for i in range(6)]
        fun = ca.Function(f"batch{n}_{run.name()}", args, mapped(*args), _RUN_INPUTS, _RUN_OUTPUTS)
        how = f"{opts.parallelization}" + (
            f" threads={min(n, int(opts.n_threads))}" if opts.parallelization == "thread" else ""
        )
        return with_cache_key(
            fun,
            self._tick_key(),
            f"batch ticks={n_ticks} block={RUN_BLOCK} sets={n} map={how}",
        )

    def _runner(self, n_ticks: int, n_sets: int) -> _Runner:
        key = (n_ticks, n_sets)
        runner = self._runners.get(key)
        if runner is None:
            fun = (
                self.run_function(n_ticks) if n_sets == 1 else self.batch_function(n_ticks, n_sets)
            )
            compiled = _compile(fun, self.options)
            runner = _Runner(compiled, BufferedCall(compiled), compiled is not fun)
            self._runners[key] = runner
        return runner

    # ------------------------------------------------------------------ running

    def simulate(
        self,
        x0: Any,
        reference: Any,
        *,
        p: Any = None,
        pc: Any = None,
        xc0: Any = None,
        noise: Any = None,
        t0: float = 0.0,
    ) -> Trace:
        """Run the closed loop for ``len(reference)`` ticks; return the logged trace.

        x0: plant state at t0 [state units], array or mapping state name → value
        reference: r[k] for k = 0..K-1, shape (K, nr) (or (K,) when nr = 1) [ref units]
        p: plant parameters: None (defaults), NamedVector, partial mapping, or array
        pc: controller parameters, same forms
        xc0: controller state at t0 (default ``controller.initial_state`` or zeros)
        noise: measurement noise samples added to y, (K, ny) (or (K,) when ny = 1)
            [output units]; None for none. Generate it with a seeded rng
            (:func:`measurement_noise`) for reproducible runs.
        t0: time of the first sample [s]
        Returns a :class:`~wristdyn.trace.Trace` with K samples at ``t0 + k·Ts``, one
        channel per logged signal; ``meta`` holds the run's settings and the final states
        (``x_final``, ``xc_final`` at ``t_final`` = t0 + K·Ts).
        Raises :class:`ParameterError` for bad inputs (naming the value) and
        :class:`StabilityError` naming the time of the first non-finite sample.
        """
        ct = self.controller
        x0a, xc0a, pa, pca, ref, nz = self.run_inputs(x0, reference, p, pc, xc0, noise)
        k = ref.shape[0]
        runner = self._runner(k, 1)
        x_final, xc_final, outs = runner([_pad(a) for a in (x0a, xc0a, ref, nz, pa, pca)])
        xc_final = xc_final[: ct.nxc]
        OUT = outs.reshape(k, len(self.channels))
        self._check_finite(x_final, xc_final, OUT, t0, None)
        time = _time_axis(t0, self.ts, k)
        return self._trace(
            time, x_final, xc_final, OUT, t0, runner.compiled, x0a, pa, pca, xc0a, None, False
        )

    def simulate_batch(
        self,
        x0: Any,
        reference: Any,
        P: Any,
        *,
        pc: Any = None,
        PC: Any = None,
        xc0: Any = None,
        noise: Any = None,
        t0: float = 0.0,
    ) -> list[Trace]:
        """Run the closed loop once per plant parameter set, in one compiled call.

        x0: initial state [state units], shared (nx,) / mapping, or one per set (n, nx)
        reference: shared (K, nr) (or (K,) when nr = 1), or one per set (n, K, nr)
        P: plant parameter sets: array (n, np) in ``plant.params`` order, or a sequence of
            NamedVector / partial mappings / arrays [parameter units]
        pc: controller parameters shared by all sets (forms as in :meth:`simulate`)
        PC: per-set controller parameters (sequence of n, same forms); overrides ``pc``
        xc0: controller state at t0, shared (nxc,) or one per set (n, nxc)
        noise: None, shared (K, ny), or one per set (n, K, ny) [output units]
        t0: time of the first sample [s]
        Returns one :class:`Trace` per set, equal value for value to :meth:`simulate` on
        that set. Raises like :meth:`simulate`; a StabilityError names the set and time.
        """
        pl, ct = self.plant, self.controller
        sets = _param_sets(self._owner, "P", pl.params, P)
        n = sets.shape[0]
        if PC is not None:
            pcs = _param_sets(self._owner, "PC", ct.params, PC)
            if pcs.shape[0] != n:
                raise ParameterError(
                    f"{self._owner}: PC has {pcs.shape[0]} sets, P has {n}; give one per set"
                )
        else:
            pcs = np.tile(params_from(self._owner, "pc", ct.params, pc), (n, 1))
        x0s = self._per_set("x0", x0, n, lambda v: vector_from(self._owner, "x0", pl.states, v))
        xc0s = self._per_set("xc0", xc0, n, self._xc0)
        ref_arr = np.asarray(reference, dtype=np.float64)
        refs = self._per_set_sequence("reference", ref_arr, ct.references, None, n)
        k = refs.shape[1]
        nz_arr = None if noise is None else np.asarray(noise, dtype=np.float64)
        nzs = self._per_set_sequence("noise", nz_arr, pl.outputs, k, n)
        runner = self._runner(k, n)
        xs, xcs, outs = runner([_pad(a) for a in (x0s, xc0s, refs, nzs, sets, pcs)])
        X = xs.reshape(n, pl.nx)
        XC = xcs.reshape(n, _padded(ct.nxc))[:, : ct.nxc]
        OUT = outs.reshape(n, k, len(self.channels))
        for j in range(n):
            self._check_finite(X[j], XC[j], OUT[j], t0, j)
        # one time axis for all sets: the first trace validates it, the others share it
        time = _time_axis(t0, self.ts, k)
        traces = []
        for j in range(n):
            tr = self._trace(
                time,
                X[j],
                XC[j],
                OUT[j],
                t0,
                runner.compiled,
                x0s[j],
                sets[j],
                pcs[j],
                xc0s[j],
                j,
                j > 0,
            )
            time = np.asarray(tr.time, dtype=np.float64)  # the validated, read-only axis
            traces.append(tr)
        return traces

    # ------------------------------------------------------------------ helpers

    def run_inputs(
        self, x0: Any, reference: Any, p: Any, pc: Any, xc0: Any, noise: Any
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """The inputs of one run, checked (forms as in :meth:`simulate`): ``(x0, xc0, p, pc,
        reference (K, nr), noise (K, ny))`` as arrays [layout units]."""
        pl, ct = self.plant, self.controller
        x0a = vector_from(self._owner, "x0", pl.states, x0)
        xc0a = self._xc0(xc0)
        pa = params_from(self._owner, "p", pl.params, p)
        pca = params_from(self._owner, "pc", ct.params, pc)
        ref = self._sequence("reference", reference, ct.references, None)
        nz = self._sequence("noise", noise, pl.outputs, ref.shape[0])
        return x0a, xc0a, pa, pca, ref, nz

    def _per_set_sequence(
        self, what: str, arr: FloatArray | None, layout: Layout, k: int | None, n: int
    ) -> FloatArray:
        """(n, K, len(layout)) samples: one sequence per set (arr (n, K, ...)) or one shared
        sequence broadcast to every set, each checked by :meth:`_sequence`."""
        if arr is not None and arr.ndim == 3:
            if arr.shape[0] != n:
                raise ParameterError(f"{self._owner}: {what} has {arr.shape[0]} sets, P has {n}")
            return np.stack([self._sequence(what, a, layout, k) for a in arr])
        one = self._sequence(what, arr, layout, k)
        return np.broadcast_to(one, (n, *one.shape))

    def _xc0(self, xc0: Any) -> FloatArray:
        ct = self.controller
        if xc0 is None:
            return ct.state0()
        return vector_from(self._owner, "xc0", ct.states, xc0)

    def _per_set(self, what: str, value: Any, n: int, one: Any) -> FloatArray:
        if value is not None and not isinstance(value, Mapping):
            arr = np.asarray(value, dtype=np.float64)
            if arr.ndim == 2:
                if arr.shape[0] != n:
                    raise ParameterError(f"{self._owner}: {what} has {arr.shape[0]} rows, need {n}")
                return np.stack([one(row) for row in arr])
        return np.tile(one(value), (n, 1))

    def _sequence(self, what: str, value: Any, layout: Layout, k: int | None) -> FloatArray:
        """A (K, len(layout)) C-ordered array of per-tick samples, checked."""
        width = len(layout)
        if value is None:
            if k is None:  # pragma: no cover - references are required
                raise ParameterError(f"{self._owner}: {what} is required")
            return np.zeros((k, width))
        arr = np.asarray(value, dtype=np.float64)
        if arr.ndim == 1 and width == 1:
            arr = arr.reshape(-1, 1)
        if arr.ndim != 2 or arr.shape[1] != width:
            raise ParameterError(
                f"{self._owner}: {what} must have shape (K, {width}) "
                f"({', '.join(names(layout)) or 'no channels'}), got {arr.shape}"
            )
        if k is None and arr.shape[0] < 2:
            raise ParameterError(
                f"{self._owner}: {what} has {arr.shape[0]} samples; a run needs K >= 2 ticks "
                "(a trace holds at least 2 samples)"
            )
        if k is not None and arr.shape[0] != k:
            raise ParameterError(
                f"{self._owner}: {what} has {arr.shape[0]} samples, the reference {k}"
            )
        bad = np.argwhere(~np.isfinite(arr))
        if bad.size:
            i, j = (int(v) for v in bad[0])
            raise ParameterError(
                f"{self._owner}: {what} {layout[j][0]!r} is {float(arr[i, j])!r} at sample {i} "
                f"(t = t0 + {i * self.ts:.6g} s); all samples must be finite"
            )
        return np.ascontiguousarray(arr)

    def _check_finite(
        self,
        x_final: FloatArray,
        xc_final: FloatArray,
        OUT: FloatArray,
        t0: float,
        set_index: int | None,
    ) -> None:
        """Raise StabilityError at the first non-finite logged sample (time order), else
        when the final states (sample K, at t_final) are not finite."""
        k = OUT.shape[0]
        found: tuple[int, str, str, float] | None = None
        rows = np.flatnonzero(~np.isfinite(OUT).all(axis=1)) if OUT.size else OUT[:0, 0]
        if rows.size:
            i = int(rows[0])
            j = int(np.flatnonzero(~np.isfinite(OUT[i]))[0])
            found = (i, "channel", self.channels[j].name, float(OUT[i, j]))
        else:
            for arr, labels, what in (
                (x_final, list(self.plant.state_names), "plant state"),
                (xc_final, list(names(self.controller.states)), "controller state"),
            ):
                bad = np.flatnonzero(~np.isfinite(arr))
                if bad.size:
                    j = int(bad[0])
                    found = (k, what, labels[j], float(arr[j]))
                    break
        if found is None:
            return
        sample, what, label, value = found
        where = "" if set_index is None else f" (parameter set {set_index})"
        raise StabilityError(
            f"{self._owner}{where}: {what} {label!r} became {value} at t = "
            f"{t0 + sample * self.ts:.6g} s (sample {sample} of {k}); the closed loop is "
            f"unstable for these gains/parameters, or the substep {self.substep:.3g} s is "
            f"too long for the plant's fastest mode ({self.options.method}, n_sub "
            f"{self.n_sub})"
        )

    def _trace(
        self,
        time: FloatArray,
        x_final: FloatArray,
        xc_final: FloatArray,
        OUT: FloatArray,
        t0: float,
        compiled: bool,
        x0: FloatArray,
        p: FloatArray,
        pc: FloatArray,
        xc0: FloatArray,
        set_index: int | None,
        checked: bool,
    ) -> Trace:
        """The run's trace; ``checked``: time and OUT are already validated (a batch
        after its first set, OUT checked finite), so the trace is assembled directly."""
        pl, ct = self.plant, self.controller
        k = OUT.shape[0]
        how = "compiled" if compiled else "uncompiled"
        source = (
            f"simulated: wristdyn.simulation {pl.name} + {ct.name}, {self.options.method} "
            f"{self.n_sub}x{self.substep:.6g} s per Ts {self.ts:.6g} s ({how})"
        )
        meta: dict[str, Any] = {
            "plant": pl.name,
            "controller": ct.name,
            "method": self.options.method,
            "n_sub": self.n_sub,
            "substep": self.substep,
            "ts": self.ts,
            "compiled": compiled,
            "x0": dict(zip(pl.state_names, x0.tolist(), strict=True)),
            "xc0": xc0.tolist(),
            "p": NamedVector(pl.params.names, p, pl.params.units).to_dict(),
            "pc": NamedVector(ct.params.names, pc, ct.params.units).to_dict(),
            "t_final": float(t0 + k * self.ts),
            "x_final": dict(zip(pl.state_names, x_final.tolist(), strict=True)),
            "xc_final": xc_final.tolist(),
        }
        if set_index is not None:
            meta["set_index"] = set_index
        if checked:
            return checked_trace(time, OUT, self.channels, source, meta)
        return build_trace(time, OUT, self.channels, source, meta)


def _time_axis(t0: float, ts: float, k: int) -> FloatArray:
    """Sample times t0 + k·Ts, k = 0..K-1 [s]."""
    return np.asarray(t0 + ts * np.arange(k), dtype=np.float64)


def _padded(n: int) -> int:
    """Length of a vector inside the run Functions: empty vectors carry one unused entry."""
    return max(int(n), 1)


def _pad(a: FloatArray) -> FloatArray:
    """Flat C-order values of a, with a zero column added when its last axis is empty."""
    if a.shape[-1] == 0:
        a = np.zeros((*a.shape[:-1], 1))
    return np.ascontiguousarray(a).ravel()


def _require_ticks(n: Any, what: str = "n_ticks") -> int:
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ParameterError(f"{what} must be an integer >= 1, got {n!r}")
    return int(n)


def _param_sets(owner: str, what: str, default: NamedVector, P: Any) -> FloatArray:
    """(n, len(default)) array of parameter sets, each checked."""
    if isinstance(P, np.ndarray) and P.ndim == 1 and len(default) != 1:
        raise ParameterError(
            f"{owner}: {what} must be a 2-D array (n sets, {len(default)}) or a sequence of sets"
        )
    items = list(P)
    if not items:
        raise ParameterError(f"{owner}: {what} holds no parameter sets")
    rows = [params_from(owner, f"{what}[{i}]", default, v) for i, v in enumerate(items)]
    return np.stack(rows) if rows[0].size else np.zeros((len(rows), 0))


def simulate(
    plant: Plant,
    controller: Controller,
    x0: Any,
    reference: Any,
    *,
    options: SimOptions | None = None,
    p: Any = None,
    pc: Any = None,
    xc0: Any = None,
    noise: Any = None,
    t0: float = 0.0,
) -> Trace:
    """Simulate a plant under a sampled controller; see :meth:`ClosedLoop.simulate`.

    plant, controller, options: as for :class:`ClosedLoop`; the other arguments as for
    :meth:`ClosedLoop.simulate` (x0 [state units], reference (K, nr) [ref units], ...).
    Builds the loop each call; the compiled library comes from the disk cache after the
    first call with an equal model and options. Keep a :class:`ClosedLoop` to skip even
    the rebuild.
    """
    loop = ClosedLoop(plant, controller, options)
    return loop.simulate(x0, reference, p=p, pc=pc, xc0=xc0, noise=noise, t0=t0)


def simulate_batch(
    plant: Plant,
    controller: Controller,
    x0: Any,
    reference: Any,
    P: Any,
    *,
    options: SimOptions | None = None,
    pc: Any = None,
    PC: Any = None,
    xc0: Any = None,
    noise: Any = None,
    t0: float = 0.0,
) -> list[Trace]:
    """Simulate one run per plant parameter set; see :meth:`ClosedLoop.simulate_batch`."""
    loop = ClosedLoop(plant, controller, options)
    return loop.simulate_batch(x0, reference, P, pc=pc, PC=PC, xc0=xc0, noise=noise, t0=t0)


def measurement_noise(
    plant: Plant, n_ticks: int, sigma: Mapping[str, float] | Sequence[float] | float, seed: int
) -> FloatArray:
    """Seeded white Gaussian measurement noise, one sample per tick and sensor channel.

    plant: gives the output layout; n_ticks: K [1]
    sigma: standard deviation per output [output units]: a mapping output name → σ
        (missing names: 0), a sequence in output order, or one value for all
    seed: seed of ``np.random.default_rng``
    Returns a (K, ny) array [output units]; the same seed gives the same array.
    """
    k = _require_ticks(n_ticks)
    if isinstance(sigma, Mapping):
        outs = names(plant.outputs)
        unknown = sorted(set(sigma) - set(outs))
        if unknown:
            raise ParameterError(f"measurement_noise: unknown outputs {unknown}; known: {outs}")
        s = np.array([float(sigma.get(n, 0.0)) for n in outs])
    else:
        s = np.broadcast_to(np.asarray(sigma, dtype=np.float64), (plant.ny,)).copy()
    if not np.all(np.isfinite(s)) or np.any(s < 0):
        raise ParameterError(f"measurement_noise: sigma must be finite and >= 0, got {s}")
    rng = np.random.default_rng(seed)
    return rng.standard_normal((k, plant.ny)) * s


__all__ = ["ClosedLoop", "measurement_noise", "simulate", "simulate_batch"]
