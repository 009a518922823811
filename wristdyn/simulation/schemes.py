"""Fixed-step integration schemes for the plant substeps (one step of size h, u held).

Each scheme maps ``(x, u, p)`` to the state one substep later, on CasADi symbols:

* ``"rk4"`` — classical Runge–Kutta, order 4::

      k1 = f(x), k2 = f(x + h/2·k1), k3 = f(x + h/2·k2), k4 = f(x + h·k3)
      x⁺ = x + h/6·(k1 + 2k2 + 2k3 + k4)

* ``"euler"`` — explicit Euler, order 1: ``x⁺ = x + h·f(x)``.
* ``"symplectic_euler"`` — semi-implicit Euler, order 1, with the states split into
  positions P (the plant's ``positions``) and the rest V (velocities, currents, ...)::

      x_V⁺ = x_V + h·f_V(x_P, x_V),   x_P⁺ = x_P + h·f_P(x_P, x_V⁺)

  For a mechanical system with ``q̇ = v`` this is ``v⁺ = v + h·a(q, v)``, ``q⁺ = q + h·v⁺``,
  which keeps the energy of an undamped oscillator bounded where explicit Euler grows it.

(u and p are fixed over the substep and omitted from ``f`` above.)
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any

import casadi as ca

from wristdyn.exceptions import ParameterError

#: f(x) with u and p bound: state -> state derivative
Rhs = Callable[[Any], Any]


class Scheme(ABC):
    """Abstract base of a one-step fixed-step integration scheme."""

    #: name used in :class:`~wristdyn.simulation.SimOptions`
    name: str = ""
    #: global order of accuracy (error ∝ h^order)
    order: int = 0

    @abstractmethod
    def step(self, rhs: Rhs, x: Any, h: float, positions: Sequence[int]) -> Any:
        """State after one substep.

        rhs: ẋ as a function of x (u, p bound) [state units / s]
        x: state at the start of the substep (CasADi column) [state units]
        h: substep [s]
        positions: indices of the position states (used by partitioned schemes)
        """


class RK4(Scheme):
    """Classical 4th-order Runge–Kutta."""

    name = "rk4"
    order = 4

    def step(self, rhs: Rhs, x: Any, h: float, positions: Sequence[int]) -> Any:
        k1 = rhs(x)
        k2 = rhs(x + (h / 2) * k1)
        k3 = rhs(x + (h / 2) * k2)
        k4 = rhs(x + h * k3)
        return x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)


class Euler(Scheme):
    """Explicit (forward) Euler."""

    name = "euler"
    order = 1

    def step(self, rhs: Rhs, x: Any, h: float, positions: Sequence[int]) -> Any:
        return x + h * rhs(x)


class SymplecticEuler(Scheme):
    """Semi-implicit Euler: non-position states first, then positions from the new ones."""

    name = "symplectic_euler"
    order = 1

    def step(self, rhs: Rhs, x: Any, h: float, positions: Sequence[int]) -> Any:
        if not positions:
            raise ParameterError(
                "symplectic_euler needs the plant's positions (the states updated last), "
                "got none; set Plant(positions=(...)) or use 'rk4' / 'euler'"
            )
        n = x.shape[0]
        pos = set(positions)
        rest = [i for i in range(n) if i not in pos]
        xdot = rhs(x)
        parts = [x[i] + h * xdot[i] if i in rest else x[i] for i in range(n)]
        x_mid = ca.vertcat(*parts)
        xdot_mid = rhs(x_mid)
        parts = [x_mid[i] + h * xdot_mid[i] if i in pos else x_mid[i] for i in range(n)]
        return ca.vertcat(*parts)


SCHEMES: dict[str, Scheme] = {s.name: s for s in (RK4(), Euler(), SymplecticEuler())}


def get_scheme(name: str) -> Scheme:
    """The scheme called ``name``; raises :class:`ParameterError` listing the choices."""
    try:
        return SCHEMES[name]
    except KeyError:
        raise ParameterError(
            f"unknown integration method {name!r}; choices: {', '.join(SCHEMES)}"
        ) from None
