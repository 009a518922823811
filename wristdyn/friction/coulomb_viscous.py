"""Coulomb plus viscous friction, with an optional constant offset.

    τ_f(v) = −(viscous·v + coulomb·s(v) + offset),   s(v) = sign(v) or tanh(v/eps)

Signs as in :mod:`wristdyn.friction.base` (τ_f is the torque friction applies to the body).
Linear in (viscous, coulomb, offset), so it has a regressor for least squares.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from wristdyn.friction._rig1 import RIG1_KINETIC, RIG1_KINETIC_SOURCE, RIG1_VISCOUS_SOURCE
from wristdyn.friction.arguments import backend, check_eps, param_list, require_finite
from wristdyn.friction.base import DEFAULT_EPS, LinearFrictionLaw
from wristdyn.params import require_nonnegative, sourced
from wristdyn.symbolic import Value, hstack, sign_or_tanh, vertcat


@dataclass(frozen=True)
class CoulombViscous(LinearFrictionLaw):
    """Coulomb + viscous friction with a constant offset.

    viscous: viscous coefficient [N m s/rad], >= 0
    coulomb: Coulomb (kinetic) friction torque [N m], >= 0
    offset: constant resistive torque [N m], any sign (e.g. an unbalanced load or a
        torque-sensor bias); it enters as −offset in τ_f

    Math: τ_f(v) = −(viscous·v + coulomb·sign(v) + offset); smooth form with
    tanh(v/eps) in place of sign(v).
    """

    viscous: float = sourced(0.0, "N m s/rad", RIG1_VISCOUS_SOURCE)
    coulomb: float = sourced(RIG1_KINETIC, "N m", RIG1_KINETIC_SOURCE)
    offset: float = sourced(0.0, "N m", "assumption: no constant load on the rig-1 shaft")

    parameter_names: ClassVar[tuple[str, ...]] = ("viscous", "coulomb", "offset")

    def __post_init__(self) -> None:
        require_nonnegative("CoulombViscous", viscous=self.viscous, coulomb=self.coulomb)
        require_finite("CoulombViscous", offset=self.offset)

    def torque_p(self, v: Value, p: Any, smooth: bool = False, eps: float = DEFAULT_EPS) -> Value:
        """Friction torque [N m]; p = (viscous [N m s/rad], coulomb [N m], offset [N m]).

        v: velocity [rad/s]; smooth, eps [rad/s]: see :meth:`FrictionLaw.torque`.
        """
        check_eps("CoulombViscous", eps)
        viscous, coulomb, offset = param_list(p, self.parameter_names, "CoulombViscous")
        _, (v,) = backend([v], [viscous, coulomb, offset])
        return -(viscous * v + coulomb * sign_or_tanh(v, smooth, eps) + offset)

    def regressor(self, v: Value, smooth: bool = False, eps: float = DEFAULT_EPS) -> Value:
        """Y(v) = −[v, s(v), 1] (N x 3) [rad/s, 1, 1], so τ_f = Y @ (viscous, coulomb, offset).

        v: velocity samples [rad/s]; smooth, eps [rad/s]: see :meth:`FrictionLaw.torque`.
        """
        check_eps("CoulombViscous", eps)
        ops, (v,) = backend([v], [])
        v = vertcat(v)
        return -hstack([v, sign_or_tanh(v, smooth, eps), ops.ones_like(v)])
