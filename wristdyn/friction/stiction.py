"""Karnopp stiction: friction that truly sticks in a fixed-step simulation.

A regularised law (tanh) always has some torque-free slope at v = 0, so a body loaded
below the static limit creeps at the velocity where the smooth friction balances the load.
Karnopp's law (Karnopp 1985) instead looks at the net non-friction torque ``applied``
acting on the body and, inside a small velocity band |v| < velocity_band, returns exactly
the torque that cancels it, as long as |applied| < static:

    |v| <  band, |applied| <  static :  τ_f = −applied                     (stick)
    |v| <  band, |applied| >= static :  τ_f = −coulomb·sign(applied) − viscous·v   (break-away)
    |v| >= band                      :  τ_f = −coulomb·sign(v) − viscous·v  (slip)

Signs as in :mod:`wristdyn.friction.base` (τ_f is applied to the body, J·dv/dt =
applied + τ_f). In the stick branch applied + τ_f is exactly 0.0 in floating point, so a
body that starts at rest stays at rest. A body that arrives in the band from slipping still
has a small velocity that the law alone would keep (dv/dt = 0 in the band): use
:meth:`KarnoppStiction.stick_slip_step`, which also resets that velocity to exactly zero.

How a fixed-step plant integrator must use it (single inertia J, step dt)::

    for k in range(n_steps):
        applied = all torques on the body except this friction, at step k   # [N m]
        step = law.stick_slip_step(v, applied, J, dt)
        v = step.velocity                      # exactly 0.0 while stuck
        theta = theta + dt * v                 # semi-implicit Euler: the NEW velocity
        # step.friction is the friction torque [N m] that acted over the step

With the new velocity in the position update, every stuck step leaves theta bit-for-bit
unchanged. In a coupled plant, ``applied`` must be the net non-friction torque on the
friction DOF with that DOF held (not provided here). The base-class :meth:`torque` is the
slip branch (Coulomb + viscous), the state-free part a fit sees.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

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
from wristdyn.symbolic import Value, sign_or_tanh


class StickSlipStep(NamedTuple):
    """Result of one :meth:`KarnoppStiction.stick_slip_step`.

    velocity: velocity at the end of the step [rad/s] (exactly 0.0 when stuck)
    friction: friction torque that acted over the step [N m]; when stuck it is the torque
        that brings the body to rest in this step, −applied − J·v/dt
    stuck: True (1) where the body is held at rest after the step
    """

    velocity: Value
    friction: Value
    stuck: Value


@dataclass(frozen=True)
class KarnoppStiction(FrictionLaw):
    """Karnopp stick-slip friction for fixed-step simulation.

    viscous: viscous coefficient while slipping [N m s/rad], >= 0
    coulomb: kinetic (Coulomb) friction torque [N m], >= 0
    static: static limit (largest torque held at rest) [N m], >= coulomb
    velocity_band: half-width of the stick band [rad/s], > 0 (a numerical setting, not a
        parameter). Used with the law alone (no reset) it must exceed the velocity change
        of one step, dt·|applied + τ_f|/J, or the velocity can jump across the band.

    Math: see the module docstring.
    """

    viscous: float = sourced(0.0, "N m s/rad", RIG1_VISCOUS_SOURCE)
    coulomb: float = sourced(RIG1_KINETIC, "N m", RIG1_KINETIC_SOURCE)
    static: float = sourced(RIG1_STATIC, "N m", RIG1_STATIC_SOURCE)
    velocity_band: float = sourced(
        1e-3,
        "rad/s",
        "assumption: small against rig-1 speeds; stick_slip_step also catches zero "
        "crossings, so the band need not cover one step's velocity change",
    )

    parameter_names: ClassVar[tuple[str, ...]] = ("viscous", "coulomb", "static")

    def __post_init__(self) -> None:
        require_nonnegative(
            "KarnoppStiction", viscous=self.viscous, coulomb=self.coulomb, static=self.static
        )
        require_positive("KarnoppStiction", velocity_band=self.velocity_band)
        if self.static < self.coulomb:
            raise ParameterError(
                f"KarnoppStiction: static must be >= coulomb (kinetic), got "
                f"static={self.static!r} < coulomb={self.coulomb!r}"
            )

    def _params(self, p: Any) -> list[Value]:
        return param_list(
            self.parameter_values() if p is None else p, self.parameter_names, "KarnoppStiction"
        )

    def torque_p(self, v: Value, p: Any, smooth: bool = False, eps: float = DEFAULT_EPS) -> Value:
        """Slip-branch friction −(coulomb·s(v) + viscous·v) [N m].

        v: velocity [rad/s]; p = (viscous [N m s/rad], coulomb [N m], static [N m]);
        smooth, eps [rad/s]: see :meth:`FrictionLaw.torque`.
        """
        check_eps("KarnoppStiction", eps)
        params = param_list(p, self.parameter_names, "KarnoppStiction")
        viscous, coulomb, _ = params
        _, (v,) = backend([v], params)
        return -(coulomb * sign_or_tanh(v, smooth, eps) + viscous * v)

    def karnopp_torque(self, v: Value, applied: Value, p: Any = None) -> Value:
        """Karnopp friction torque applied to the body [N m].

        v: velocity [rad/s]
        applied: net non-friction torque on the body [N m]
        p: (viscous, coulomb, static) [SI] or None for this law's own
        Returns −applied in the stick branch, kinetic friction otherwise (module doc).
        """
        params = self._params(p)
        viscous, coulomb, static = params
        ops, (v, applied) = backend([v, applied], params)
        in_band = ops.fabs(v) < self.velocity_band
        holds = ops.fabs(applied) < static
        stick = -applied
        breakaway = -(coulomb * ops.sign(applied) + viscous * v)
        slip = -(coulomb * ops.sign(v) + viscous * v)
        return ops.where(in_band, ops.where(holds, stick, breakaway), slip)

    def stick_slip_step(
        self, v: Value, applied: Value, inertia: Value, dt: float, p: Any = None
    ) -> StickSlipStep:
        """One fixed step of J·dv/dt = applied + τ_f with stick detection and reset.

        v: velocity at the start of the step [rad/s]
        applied: net non-friction torque over the step [N m]
        inertia: J [kg m²], > 0
        dt: step [s], > 0
        p: (viscous, coulomb, static) [SI] or None for this law's own

        Math: τ = karnopp_torque(v, applied); v_free = v + dt·(applied + τ)/J. The body is
        stuck after the step if |applied| < static and either |v| < velocity_band or
        v·v_free <= 0 (it would pass through zero); then the velocity is 0.0 exactly and the
        friction is −applied − J·v/dt. Otherwise velocity = v_free, friction = τ.
        Update the position with the returned velocity (module doc).
        """
        if isinstance(inertia, float | int):
            require_positive("KarnoppStiction.stick_slip_step", inertia=inertia)
        require_positive("KarnoppStiction.stick_slip_step", dt=dt)
        params = self._params(p)
        static = params[2]
        tau = self.karnopp_torque(v, applied, params)
        ops, (v, applied, tau) = backend([v, applied, tau], params)
        v_free = v + dt * (applied + tau) / inertia
        near_rest = ops.logical_or(ops.fabs(v) < self.velocity_band, v * v_free <= 0)
        stuck = ops.logical_and(near_rest, ops.fabs(applied) < static)
        velocity = ops.where(stuck, 0.0, v_free)
        friction = ops.where(stuck, -applied - inertia * v / dt, tau)
        return StickSlipStep(velocity=velocity, friction=friction, stuck=stuck)
