"""LuGre friction: a bristle model with one internal state z [rad].

    dz/dt  = v − sigma0·|v|·z / g(v)
    τ_f    = −(sigma0·z + sigma1·dz/dt + sigma2·v)

with the Stribeck level g(v) of :func:`wristdyn.friction.stribeck.stribeck_level`
(coulomb, static, stribeck_velocity, stribeck_exponent). z is the mean bristle deflection,
positive in the +v direction. Signs as in :mod:`wristdyn.friction.base`.

Steady state: at constant v, dz/dt = 0 gives z_ss = sign(v)·g(v)/sigma0, and then
τ_f = −(g(v)·sign(v) + sigma2·v), which is exactly the :class:`~wristdyn.friction.stribeck.
Stribeck` curve with viscous = sigma2 (see :meth:`LuGre.as_stribeck`). :meth:`LuGre.torque`
(the base-class, state-free form) returns that steady-state curve; the dynamic torque of a
simulation is :meth:`LuGre.dynamic_torque`, with z integrated by the plant from
:meth:`LuGre.z_dot`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from wristdyn.friction._rig1 import (
    RIG1_KINETIC,
    RIG1_KINETIC_SOURCE,
    RIG1_STATIC,
    RIG1_STATIC_SOURCE,
    RIG1_VISCOUS_SOURCE,
)
from wristdyn.friction.arguments import backend, check_eps, param_list
from wristdyn.friction.base import DEFAULT_EPS, FrictionLaw
from wristdyn.friction.stribeck import Stribeck, stribeck_level, validate_stribeck
from wristdyn.params import require_nonnegative, require_positive, sourced
from wristdyn.symbolic import Value, sign_or_tanh


@dataclass(frozen=True)
class LuGre(FrictionLaw):
    """LuGre dynamic friction (Canudas de Wit et al. form).

    sigma0: bristle stiffness [N m/rad], > 0
    sigma1: bristle damping [N m s/rad], >= 0
    sigma2: viscous coefficient [N m s/rad], >= 0
    coulomb: kinetic (Coulomb) friction torque [N m], > 0 (g(v) → coulomb for large |v|
        and z_dot divides by g)
    static: static friction torque [N m], >= coulomb
    stribeck_velocity: Stribeck velocity [rad/s], > 0
    stribeck_exponent: Stribeck shape exponent [1], > 0

    Math: see the module docstring. The presliding (bristle) stiffness makes the model
    stiff: its fastest rate is about sigma0·|v|/coulomb [1/s]; a fixed-step explicit
    integrator needs dt·sigma0·|v|/coulomb < 2 (Euler) at the largest speed it meets.
    """

    sigma0: float = sourced(
        3.0,
        "N m/rad",
        "assumption: presliding deflection static/sigma0 = 1 mrad on the rig-1 shaft "
        "(the thesis gives no bristle parameters)",
    )
    sigma1: float = sourced(
        0.07,
        "N m s/rad",
        "assumption: about critical bristle damping 2·sqrt(sigma0·J) for J ≈ 4e-4 kg m², "
        "the order of the rig-1 rotor-side inertia (no bristle parameters in the thesis)",
    )
    sigma2: float = sourced(0.0, "N m s/rad", RIG1_VISCOUS_SOURCE)
    coulomb: float = sourced(RIG1_KINETIC, "N m", RIG1_KINETIC_SOURCE)
    static: float = sourced(RIG1_STATIC, "N m", RIG1_STATIC_SOURCE)
    stribeck_velocity: float = sourced(
        0.01, "rad/s", "assumption: as Stribeck.stribeck_velocity (not given in the thesis)"
    )
    stribeck_exponent: float = sourced(
        2.0, "1", "assumption: Gaussian decay, as Stribeck.stribeck_exponent"
    )

    parameter_names: ClassVar[tuple[str, ...]] = (
        "sigma0",
        "sigma1",
        "sigma2",
        "coulomb",
        "static",
        "stribeck_velocity",
        "stribeck_exponent",
    )

    def __post_init__(self) -> None:
        require_positive("LuGre", sigma0=self.sigma0, coulomb=self.coulomb)
        require_nonnegative("LuGre", sigma1=self.sigma1, sigma2=self.sigma2)
        validate_stribeck(
            "LuGre", self.coulomb, self.static, self.stribeck_velocity, self.stribeck_exponent
        )

    def _params(self, p: Any) -> list[Value]:
        return param_list(
            self.parameter_values() if p is None else p, self.parameter_names, "LuGre"
        )

    def z_dot(self, v: Value, z: Value, p: Any = None) -> Value:
        """Bristle deflection rate dz/dt = v − sigma0·|v|·z/g(v) [rad/s].

        v: velocity [rad/s]; z: bristle deflection [rad]
        p: parameters in :attr:`parameter_names` order [SI], or None for this law's own
        Works on floats, numpy arrays and CasADi expressions (exact |v|: the right-hand side
        is continuous and Lipschitz, so no smooth form is needed).
        """
        params = self._params(p)
        sigma0, _, _, coulomb, static, vs, expo = params
        ops, (v, z) = backend([v, z], params)
        g = stribeck_level(ops, v, coulomb, static, vs, expo, False, DEFAULT_EPS)
        return v - sigma0 * ops.fabs(v) * z / g

    def dynamic_torque(self, v: Value, z: Value, z_dot: Value, p: Any = None) -> Value:
        """Friction torque applied to the body, τ_f = −(sigma0·z + sigma1·ż + sigma2·v) [N m].

        v: velocity [rad/s]; z: bristle deflection [rad]; z_dot: its rate from
        :meth:`z_dot` [rad/s]; p: parameters [SI] or None for this law's own.
        """
        params = self._params(p)
        sigma0, sigma1, sigma2 = params[:3]
        _, (v, z, z_dot) = backend([v, z, z_dot], params)
        return -(sigma0 * z + sigma1 * z_dot + sigma2 * v)

    def steady_state_z(self, v: Value, p: Any = None) -> Value:
        """Bristle deflection at constant v, z_ss = sign(v)·g(v)/sigma0 [rad].

        v: velocity [rad/s]; p: parameters [SI] or None for this law's own.
        """
        params = self._params(p)
        sigma0, _, _, coulomb, static, vs, expo = params
        ops, (v,) = backend([v], params)
        g = stribeck_level(ops, v, coulomb, static, vs, expo, False, DEFAULT_EPS)
        return ops.sign(v) * g / sigma0

    def torque_p(self, v: Value, p: Any, smooth: bool = False, eps: float = DEFAULT_EPS) -> Value:
        """Steady-state friction torque [N m] (the Stribeck curve with viscous = sigma2).

        v: velocity [rad/s]; p: parameters in :attr:`parameter_names` order [SI];
        smooth, eps [rad/s]: as in :meth:`Stribeck.torque_p`.
        """
        check_eps("LuGre", eps)
        params = param_list(p, self.parameter_names, "LuGre")
        _, _, sigma2, coulomb, static, vs, expo = params
        ops, (v,) = backend([v], params)
        g = stribeck_level(ops, v, coulomb, static, vs, expo, smooth, eps)
        return -(g * sign_or_tanh(v, smooth, eps) + sigma2 * v)

    def as_stribeck(self) -> Stribeck:
        """The Stribeck law equal to this law's steady state (viscous = sigma2)."""
        return Stribeck(
            viscous=self.sigma2,
            coulomb=self.coulomb,
            static=self.static,
            stribeck_velocity=self.stribeck_velocity,
            stribeck_exponent=self.stribeck_exponent,
        )
