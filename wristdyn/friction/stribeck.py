"""Stribeck friction: static level at rest, decaying to the kinetic (Coulomb) level.

    g(v)   = coulomb + (static − coulomb)·exp(−(|v|/stribeck_velocity)^stribeck_exponent)
    τ_f(v) = −(g(v)·s(v) + viscous·v),   s(v) = sign(v) or tanh(v/eps)

so |τ_f| → static as v → 0± and τ_f → −(coulomb·sign(v) + viscous·v) for |v| ≫
stribeck_velocity. In the smooth form |v| inside g is also replaced by the smooth, strictly
positive speed

    a_eps(v) = v·tanh(v/eps) + eps·(1 − tanh²(v/eps))   (>= eps, equal at v = 0),

with |a_eps(v) − |v|| <= (|v| + 2·eps)·(1 − tanh(|v|/eps)), exponentially small outside
|v| ≈ eps like the tanh itself. Since a_eps(0) = eps > 0, the power (a/vs)^exponent and its
derivatives with respect to every parameter (the exponent included) stay finite at v = 0,
where a measured velocity often sits. Signs as in :mod:`wristdyn.friction.base`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from wristdyn.exceptions import ParameterError
from wristdyn.friction._rig1 import (
    RIG1_KINETIC,
    RIG1_KINETIC_SOURCE,
    RIG1_STATIC,
    RIG1_STATIC_SOURCE,
    RIG1_VISCOUS_SOURCE,
)
from wristdyn.friction.arguments import backend, check_eps, param_list
from wristdyn.friction.base import DEFAULT_EPS, FrictionLaw
from wristdyn.params import require_nonnegative, require_positive, sourced
from wristdyn.symbolic import Ops, Value, sign_or_tanh


def stribeck_level(
    ops: Ops,
    v: Value,
    coulomb: Value,
    static: Value,
    stribeck_velocity: Value,
    stribeck_exponent: Value,
    smooth: bool,
    eps: float,
) -> Value:
    """The Stribeck level g(v) [N m] (magnitude of the velocity-weakening friction).

    v: velocity [rad/s]; coulomb, static: kinetic and static friction torques [N m];
    stribeck_velocity [rad/s]; stribeck_exponent [1]; smooth, eps [rad/s]: smooth form with
    |v| → a_eps(v) = v·tanh(v/eps) + eps·(1 − tanh²(v/eps)) (module doc).

    g(v) = coulomb + (static − coulomb)·exp(−(|v|/stribeck_velocity)^stribeck_exponent)
    """
    if smooth:
        t = ops.tanh(v / eps)
        speed = v * t + eps * (1 - t * t)
    else:
        speed = ops.fabs(v)
    decay = ops.exp(-ops.power(speed / stribeck_velocity, stribeck_exponent))
    return coulomb + (static - coulomb) * decay


def validate_stribeck(
    owner: str,
    coulomb: float,
    static: float,
    stribeck_velocity: float,
    stribeck_exponent: float,
) -> None:
    """Check coulomb >= 0 [N m], static >= coulomb [N m], positive velocity [rad/s] and
    exponent [1]; raises :class:`ParameterError` naming the parameter and its value."""
    require_nonnegative(owner, coulomb=coulomb, static=static)
    require_positive(
        owner, stribeck_velocity=stribeck_velocity, stribeck_exponent=stribeck_exponent
    )
    if static < coulomb:
        raise ParameterError(
            f"{owner}: static must be >= coulomb (kinetic), got static={static!r} < "
            f"coulomb={coulomb!r}"
        )


@dataclass(frozen=True)
class Stribeck(FrictionLaw):
    """Stribeck friction (static above kinetic, exponential decay, viscous).

    viscous: viscous coefficient [N m s/rad], >= 0
    coulomb: kinetic (Coulomb) friction torque [N m], >= 0
    static: static (break-away) friction torque [N m], >= coulomb (equal: plain Coulomb)
    stribeck_velocity: velocity scale of the decay from static to kinetic [rad/s], > 0
    stribeck_exponent: shape exponent of the decay [1], > 0 (2: Gaussian)

    Math: τ_f(v) = −(g(v)·sign(v) + viscous·v) with g from :func:`stribeck_level`.
    """

    viscous: float = sourced(0.0, "N m s/rad", RIG1_VISCOUS_SOURCE)
    coulomb: float = sourced(RIG1_KINETIC, "N m", RIG1_KINETIC_SOURCE)
    static: float = sourced(RIG1_STATIC, "N m", RIG1_STATIC_SOURCE)
    stribeck_velocity: float = sourced(
        0.01,
        "rad/s",
        "assumption: the thesis gives no Stribeck velocity; 0.01 rad/s is a typical scale "
        "for a ball-bearing shaft with a wiper potentiometer, to be identified",
    )
    stribeck_exponent: float = sourced(
        2.0, "1", "assumption: Gaussian decay, the common choice in the friction literature"
    )

    parameter_names: ClassVar[tuple[str, ...]] = (
        "viscous",
        "coulomb",
        "static",
        "stribeck_velocity",
        "stribeck_exponent",
    )

    def __post_init__(self) -> None:
        require_nonnegative("Stribeck", viscous=self.viscous)
        validate_stribeck(
            "Stribeck", self.coulomb, self.static, self.stribeck_velocity, self.stribeck_exponent
        )

    def torque_p(self, v: Value, p: Any, smooth: bool = False, eps: float = DEFAULT_EPS) -> Value:
        """Friction torque [N m]; p = (viscous [N m s/rad], coulomb [N m], static [N m],
        stribeck_velocity [rad/s], stribeck_exponent [1]).

        v: velocity [rad/s]; smooth, eps [rad/s]: see :meth:`FrictionLaw.torque`.
        """
        check_eps("Stribeck", eps)
        params = param_list(p, self.parameter_names, "Stribeck")
        viscous, coulomb, static, vs, expo = params
        ops, (v,) = backend([v], params)
        g = stribeck_level(ops, v, coulomb, static, vs, expo, smooth, eps)
        return -(g * sign_or_tanh(v, smooth, eps) + viscous * v)
