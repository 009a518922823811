"""Asymmetric Coulomb + viscous friction: separate coefficients for v > 0 and v < 0.

With s(v) = sign(v) (exact) or tanh(v/eps) (smooth), the direction weights

    w⁺ = (1 + s)/2,  w⁻ = (1 − s)/2          (viscous: select the side of v)
    c⁺ = (s + s²)/2, c⁻ = (s − s²)/2          (Coulomb: +1 / 0 / 0 and 0 / 0 / −1 for
                                               v > 0 / v = 0 / v < 0 in the exact form)

give

    τ_f(v) = −(viscous_pos·w⁺·v + viscous_neg·w⁻·v
               + coulomb_pos·c⁺ + coulomb_neg·c⁻ + offset).

All magnitudes are >= 0: for v > 0 the resistance is viscous_pos·v + coulomb_pos, for v < 0
it is viscous_neg·v − coulomb_neg, and the Coulomb part is 0 at v = 0 (sign(0) = 0).
The smooth weights are smooth in v and the law stays linear in its parameters.
Signs as in :mod:`wristdyn.friction.base`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from wristdyn.friction._rig1 import RIG1_KINETIC, RIG1_KINETIC_SOURCE, RIG1_VISCOUS_SOURCE
from wristdyn.friction.arguments import backend, check_eps, param_list, require_finite
from wristdyn.friction.base import DEFAULT_EPS, LinearFrictionLaw
from wristdyn.params import require_nonnegative, sourced
from wristdyn.symbolic import Value, hstack, sign_or_tanh, vertcat

_SYMMETRIC = "; assumption: symmetric until the two directions are identified separately"


def _weights(v: Value, smooth: bool, eps: float) -> tuple[Value, ...]:
    s = sign_or_tanh(v, smooth, eps)
    return (1 + s) / 2, (1 - s) / 2, s * (1 + s) / 2, s * (1 - s) / 2


@dataclass(frozen=True)
class AsymmetricCoulombViscous(LinearFrictionLaw):
    """Coulomb + viscous friction with direction-dependent coefficients and an offset.

    viscous_pos, viscous_neg: viscous coefficients for v > 0 and v < 0 [N m s/rad], >= 0
    coulomb_pos, coulomb_neg: Coulomb torque magnitudes for v > 0 and v < 0 [N m], >= 0
    offset: constant resistive torque [N m], any sign; enters as −offset in τ_f

    Math: see the module docstring.
    """

    viscous_pos: float = sourced(0.0, "N m s/rad", RIG1_VISCOUS_SOURCE)
    viscous_neg: float = sourced(0.0, "N m s/rad", RIG1_VISCOUS_SOURCE)
    coulomb_pos: float = sourced(RIG1_KINETIC, "N m", RIG1_KINETIC_SOURCE + _SYMMETRIC)
    coulomb_neg: float = sourced(RIG1_KINETIC, "N m", RIG1_KINETIC_SOURCE + _SYMMETRIC)
    offset: float = sourced(0.0, "N m", "assumption: no constant load on the rig-1 shaft")

    parameter_names: ClassVar[tuple[str, ...]] = (
        "viscous_pos",
        "viscous_neg",
        "coulomb_pos",
        "coulomb_neg",
        "offset",
    )

    def __post_init__(self) -> None:
        require_nonnegative(
            "AsymmetricCoulombViscous",
            viscous_pos=self.viscous_pos,
            viscous_neg=self.viscous_neg,
            coulomb_pos=self.coulomb_pos,
            coulomb_neg=self.coulomb_neg,
        )
        require_finite("AsymmetricCoulombViscous", offset=self.offset)

    def torque_p(self, v: Value, p: Any, smooth: bool = False, eps: float = DEFAULT_EPS) -> Value:
        """Friction torque [N m]; p = (viscous_pos, viscous_neg [N m s/rad], coulomb_pos,
        coulomb_neg [N m], offset [N m]).

        v: velocity [rad/s]; smooth, eps [rad/s]: see :meth:`FrictionLaw.torque`.
        """
        check_eps("AsymmetricCoulombViscous", eps)
        params = param_list(p, self.parameter_names, "AsymmetricCoulombViscous")
        vp, vn, cp, cn, offset = params
        _, (v,) = backend([v], params)
        wp, wn, c_pos, c_neg = _weights(v, smooth, eps)
        return -(vp * wp * v + vn * wn * v + cp * c_pos + cn * c_neg + offset)

    def regressor(self, v: Value, smooth: bool = False, eps: float = DEFAULT_EPS) -> Value:
        """Y(v) = −[w⁺·v, w⁻·v, c⁺, c⁻, 1] (N x 5) [rad/s, rad/s, 1, 1, 1].

        v: velocity samples [rad/s]; smooth, eps [rad/s]: see :meth:`FrictionLaw.torque`.
        """
        check_eps("AsymmetricCoulombViscous", eps)
        ops, (v,) = backend([v], [])
        v = vertcat(v)
        wp, wn, c_pos, c_neg = _weights(v, smooth, eps)
        return -hstack([wp * v, wn * v, c_pos, c_neg, ops.ones_like(v)])
