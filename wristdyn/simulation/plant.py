"""The continuous plant of a closed loop: ODE, sensor map, optional per-substep projection.

A :class:`Plant` bundles CasADi Functions with named layouts::

    ẋ = f(x, u, p)            (continuous dynamics, SX)
    y = h(x, p)               (sensor channels, continuous values)
    x⁺ = post_step(x⁺, x, u, p)   (optional, after every fixed substep)

``post_step`` is the hook for nonsmooth laws that act on the discrete state rather than
inside the ODE: a stiction lock that zeroes a velocity whose sign changed during the
substep, a hard stop that clamps a position. It receives the state after the substep
(``x⁺``), the state before it (``x``), the held input and the parameters, and returns the
corrected state. Without it the fixed-step result converges to the exact solution at the
order of the integration scheme; with it, the order is whatever the projected law allows.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca

from wristdyn.exceptions import ParameterError
from wristdyn.params import NamedVector
from wristdyn.simulation.layout import Layout, as_layout, check_signature, names


@dataclass(frozen=True)
class Plant:
    """A continuous plant ``ẋ = f(x, u, p)`` with sensors ``y = h(x, p)``.

    f: casadi.Function ``(x[nx], u[nu], p[np]) -> xdot[nx]`` [state units / s]
    h: casadi.Function ``(x[nx], p[np]) -> y[ny]`` [output units]
    states: layout of x, ``(name, SI unit)`` pairs, e.g. ``(("q", "rad"), ("v", "rad/s"))``
    inputs: layout of u (e.g. ``(("u", "V"),)``)
    outputs: layout of y (sensor channels, e.g. ``(("q_pot", "rad"),)``)
    params: names, units and default values of p [their units]
    post_step: optional casadi.Function ``(x_next, x, u, p) -> x_next`` applied after every
        substep (nonsmooth laws on the discrete state); None for none
    positions: names of the states that the semi-implicit (symplectic) Euler scheme
        updates last, from the already updated other states (the generalised positions
        whose derivatives are velocities in the state); only that scheme uses it
    name: label for messages and trace sources

    Functions should be SX (expanded); MX Functions work if they can be evaluated on SX.
    """

    f: Any
    h: Any
    states: Layout
    inputs: Layout
    outputs: Layout
    params: NamedVector
    post_step: Any = None
    positions: tuple[str, ...] = ()
    name: str = "plant"

    def __post_init__(self) -> None:
        owner = f"Plant {self.name!r}"
        object.__setattr__(self, "states", as_layout(owner, "states", self.states))
        object.__setattr__(self, "inputs", as_layout(owner, "inputs", self.inputs))
        object.__setattr__(self, "outputs", as_layout(owner, "outputs", self.outputs))
        if not isinstance(self.params, NamedVector):
            raise ParameterError(
                f"{owner}: params must be a wristdyn.params.NamedVector, "
                f"got {type(self.params).__name__}"
            )
        nx, nu, ny, n_p = self.nx, self.nu, self.ny, len(self.params)
        check_signature(owner, self.f, [("x", nx), ("u", nu), ("p", n_p)], [("xdot", nx)])
        check_signature(owner, self.h, [("x", nx), ("p", n_p)], [("y", ny)])
        if self.post_step is not None:
            check_signature(
                owner,
                self.post_step,
                [("x_next", nx), ("x", nx), ("u", nu), ("p", n_p)],
                [("x_next", nx)],
            )
        positions = tuple(self.positions)
        unknown = [s for s in positions if s not in names(self.states)]
        if unknown:
            raise ParameterError(
                f"{owner}: positions {unknown} are not states; states: "
                f"{', '.join(names(self.states))}"
            )
        object.__setattr__(self, "positions", positions)

    @property
    def nx(self) -> int:
        """Number of states."""
        return len(self.states)

    @property
    def nu(self) -> int:
        """Number of inputs."""
        return len(self.inputs)

    @property
    def ny(self) -> int:
        """Number of sensor outputs."""
        return len(self.outputs)

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the states, in order."""
        return names(self.states)

    def position_indices(self) -> tuple[int, ...]:
        """Indices of :attr:`positions` in the state vector."""
        return tuple(self.state_names.index(s) for s in self.positions)


def plant_from_expressions(
    x: Any,
    u: Any,
    p: Any,
    xdot: Any,
    y: Any,
    *,
    states: Sequence[Sequence[str]],
    inputs: Sequence[Sequence[str]],
    outputs: Sequence[Sequence[str]],
    params: NamedVector,
    post_step: Any = None,
    positions: Sequence[str] = (),
    name: str = "plant",
) -> Plant:
    """Build a :class:`Plant` from CasADi symbols and expressions.

    x, u, p: SX column symbols of the state [state units], input [input units] and
        parameters [parameter units]
    xdot: expression of ẋ in x, u, p [state units / s]; y: expression of the sensors in
        x, p [output units]
    states, inputs, outputs, params, post_step, positions, name: as for :class:`Plant`
    """
    f = ca.Function(f"{name}_f", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])
    h = ca.Function(f"{name}_h", [x, p], [y], ["x", "p"], ["y"])
    return Plant(
        f=f,
        h=h,
        states=tuple(tuple(s) for s in states),  # type: ignore[misc]
        inputs=tuple(tuple(s) for s in inputs),  # type: ignore[misc]
        outputs=tuple(tuple(s) for s in outputs),  # type: ignore[misc]
        params=params,
        post_step=post_step,
        positions=tuple(positions),
        name=name,
    )
