"""The discrete controller of a closed loop, sampled with a zero-order hold on its output.

A :class:`Controller` is a CasADi Function with named layouts::

    (x_c[k+1], u[k]) = step(x_c[k], y_meas[k], r[k], p_c)

evaluated at ``t_k = t0 + k·Ts``; ``u[k]`` is held constant over ``[t_k, t_k + Ts)``.
``y_meas[k] = h(x(t_k), p) + noise[k]`` is the plant's sensor vector plus the explicit
measurement-noise sample, ``r[k]`` the reference sample. Filters, observers, dead zones,
saturation and quantisation all belong inside ``step``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wristdyn.exceptions import ParameterError
from wristdyn.params import NamedVector, require_positive
from wristdyn.simulation.layout import (
    Layout,
    as_layout,
    check_signature,
    names,
    require_finite,
)

#: default controller sample time [s] (1 kHz, thesis 3.4)
DEFAULT_TS = 1e-3


@dataclass(frozen=True)
class Controller:
    """A sampled controller ``(x_c⁺, u) = step(x_c, y_meas, r, p_c)`` with ZOH output.

    step: casadi.Function ``(xc[nxc], y_meas[ny], r[nr], pc[npc]) -> (xc_next[nxc], u[nu])``
        (ny and nu must match the plant's outputs and inputs)
    states: layout of x_c, ``(name, SI unit)`` pairs (may be empty)
    references: layout of r (e.g. ``(("q_ref", "rad"),)``)
    params: names, units and default values of p_c [their units] (may be empty)
    ts: sample time Ts [s], > 0 (default 1e-3: 1 kHz)
    initial_state: x_c at t0 [state units]; None for zeros
    name: label for messages and trace sources
    """

    step: Any
    states: Layout
    references: Layout
    params: NamedVector
    ts: float = DEFAULT_TS
    initial_state: tuple[float, ...] | None = None
    name: str = "controller"

    def __post_init__(self) -> None:
        owner = f"Controller {self.name!r}"
        object.__setattr__(self, "states", as_layout(owner, "states", self.states))
        object.__setattr__(self, "references", as_layout(owner, "references", self.references))
        if not isinstance(self.params, NamedVector):
            raise ParameterError(
                f"{owner}: params must be a wristdyn.params.NamedVector, "
                f"got {type(self.params).__name__}"
            )
        require_positive(owner, ts=self.ts)
        check_signature(
            owner,
            self.step,
            [("xc", self.nxc), ("y_meas", None), ("r", self.nr), ("pc", len(self.params))],
            [("xc_next", self.nxc), ("u", None)],
        )
        x0 = self.initial_state
        if x0 is not None:
            arr = np.asarray(x0, dtype=np.float64).reshape(-1)
            if arr.size != self.nxc:
                raise ParameterError(
                    f"{owner}: initial_state needs {self.nxc} values, got {arr.size}"
                )
            require_finite(owner, "initial_state", arr, names(self.states))
            object.__setattr__(self, "initial_state", tuple(float(v) for v in arr))

    @property
    def nxc(self) -> int:
        """Number of controller states."""
        return len(self.states)

    @property
    def nr(self) -> int:
        """Number of reference channels."""
        return len(self.references)

    @property
    def ny(self) -> int:
        """Length of the measurement vector the step expects."""
        return int(self.step.numel_in(1))

    @property
    def nu(self) -> int:
        """Length of the output (plant input) vector."""
        return int(self.step.numel_out(1))

    def state0(self) -> np.ndarray:
        """x_c at t0 [state units]: :attr:`initial_state` or zeros."""
        if self.initial_state is None:
            return np.zeros(self.nxc)
        return np.array(self.initial_state, dtype=np.float64)
