"""A DC motor behind a gearbox, seen from the output shaft, with voltage saturation.

State and input (arrays passed explicitly): armature current ``i`` [A] (a state only when
L > 0), output-shaft speed ``ω`` [rad/s] (a state of the plant), command voltage ``u``
[V]. With N the reduction, ``ω_r = N ω``, ``s = sgn(ω)`` (exact) or ``tanh(ω/eps)``
(smooth)::

    u_a     = clip(u, -U_max, U_max)                         voltage saturation
    L di/dt = u_a - R i - Ke ω_r         (L > 0)   or   i = (u_a - Ke ω_r)/R   (L = 0)
    τ_f     = T_c s + b ω_r                                  motor friction [N m, rotor]
    τ_in    = Kt i - τ_f                                     torque into the gearbox
    τ_out   = N τ_in - τ_loss(τ_in, ω)                       output torque (gearbox law)
    J_refl  = N² J_rotor                                     reflected rotor inertia

The plant adds ``J_refl`` to the inertia of the output shaft:
``(J_load + N² J_rotor) dω/dt = τ_out - τ_load``. This places the rotor inertia after the
gearbox loss: the torque that accelerates the rotor also pays the loss, so an unloaded
gearmotor spins up with the time constant ``τ_M/η`` rather than the bare motor's ``τ_M``.
(Putting the inertia before the loss makes the loss depend on the acceleration and the
ODE implicit.) Steady states are unaffected.

Power balance (exact identity, see :meth:`GearMotor.power_terms`)::

    u_a i = R i² + L i di/dt + (Ke - Kt) i ω_r + τ_f ω_r + τ_loss ω + τ_out ω

All laws accept floats, numpy arrays and CasADi SX/MX expressions (same code); the
steady-state helpers are numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wristdyn.drive.gearbox import Gearbox
from wristdyn.drive.motor import DEFAULT_EPS, DCMotor, arg, coulomb_sign
from wristdyn.params import require_positive
from wristdyn.symbolic import Value, as_numeric, clip, ops

#: default smoothing width of the smooth voltage clip [V]
DEFAULT_EPS_VOLTAGE = 0.05


@dataclass(frozen=True)
class DriveTorques:
    """The torques of one evaluation of the drive train.

    friction: motor friction τ_f at the rotor [N m]
    gear_input: torque into the gearbox τ_in = Kt i - τ_f [N m]
    gear_loss: loss torque τ_loss at the output [N m]
    output: output-shaft torque τ_out [N m]
    """

    friction: Value
    gear_input: Value
    gear_loss: Value
    output: Value


@dataclass(frozen=True)
class PowerTerms:
    """The power flows of the drive at one state [W]; see :meth:`residual`.

    electrical: electrical input u i
    copper: copper loss R i²
    magnetic: rate of magnetic energy L i di/dt
    conversion: electromechanical conversion term (Ke - Kt) i ω_r (0 when Ke = Kt)
    motor_friction: motor friction loss τ_f ω_r (>= 0)
    gearbox: gearbox loss τ_loss ω (>= 0)
    mechanical: mechanical output power τ_out ω at the output shaft
    """

    electrical: Value
    copper: Value
    magnetic: Value
    conversion: Value
    motor_friction: Value
    gearbox: Value
    mechanical: Value

    def residual(self) -> Value:
        """electrical - (copper + magnetic + conversion + friction + gearbox + mechanical) [W].

        Zero up to rounding for any state (the balance is an identity of the model).
        """
        return self.electrical - (
            self.copper
            + self.magnetic
            + self.conversion
            + self.motor_friction
            + self.gearbox
            + self.mechanical
        )

    def scale(self) -> Value:
        """Sum of the magnitudes of all terms [W], the yardstick for a relative residual."""
        o = ops(self.electrical, self.mechanical)
        return (
            o.fabs(self.electrical)
            + o.fabs(self.copper)
            + o.fabs(self.magnetic)
            + o.fabs(self.conversion)
            + o.fabs(self.motor_friction)
            + o.fabs(self.gearbox)
            + o.fabs(self.mechanical)
        )


@dataclass(frozen=True)
class GearMotor:
    """A DC motor, its gearbox and the voltage saturation of its amplifier.

    motor: the motor [SI fields, see :class:`DCMotor`]
    gearbox: the reduction and its efficiency [see :class:`Gearbox`]
    voltage_limit: saturation U_max of the applied voltage, |u_a| <= U_max [V]
    """

    motor: DCMotor
    gearbox: Gearbox
    voltage_limit: float = arg("V")

    def __post_init__(self) -> None:
        require_positive(f"GearMotor {self.motor.name!r}", voltage_limit=self.voltage_limit)

    @property
    def name(self) -> str:
        """``"<motor> + <gearbox>"``."""
        return f"{self.motor.name} + {self.gearbox.name}"

    @property
    def ratio(self) -> float:
        """Reduction N [1]."""
        return self.gearbox.ratio

    @property
    def reflected_inertia(self) -> float:
        """Rotor inertia seen at the output, N² J_rotor [kg m²]."""
        return self.gearbox.ratio**2 * self.motor.J_rotor

    @property
    def quasi_static(self) -> bool:
        """True when the motor has L = 0 (current algebraic)."""
        return self.motor.quasi_static

    def rotor_speed(self, omega_out: Value) -> Value:
        """ω_r = N ω [rad/s]. omega_out: output speed [rad/s]."""
        return self.gearbox.ratio * omega_out

    # --- voltage --------------------------------------------------------------------

    def saturate(self, u: Value, smooth: bool = False, eps: float = DEFAULT_EPS_VOLTAGE) -> Value:
        """Applied voltage u_a [V] from the command u [V].

        Exact: ``min(max(u, -U), U)``. Smooth (eps [V] > 0)::

            u_a = ( sqrt((u + U)² + eps²) - sqrt((u - U)² + eps²) ) / 2

        odd, strictly increasing, |u_a| < U, u_a(0) = 0, and within eps/2 of the exact clip.
        """
        lim = self.voltage_limit
        if smooth:
            require_positive("GearMotor.saturate", eps=eps)
            o = ops(u)
            return 0.5 * (o.sqrt((u + lim) ** 2 + eps**2) - o.sqrt((u - lim) ** 2 + eps**2))
        return clip(u, -lim, lim)

    # --- armature ---------------------------------------------------------------------

    def current_derivative(self, u: Value, i: Value, omega_out: Value) -> Value:
        """di/dt = (u - R i - Ke N ω)/L [A/s] (L > 0 only; ParameterError if L = 0).

        u: applied (saturated) voltage [V]; i: current [A]; omega_out: output speed [rad/s].
        """
        return self.motor.current_derivative(u, i, self.rotor_speed(omega_out))

    def quasi_static_current(self, u: Value, omega_out: Value) -> Value:
        """i = (u - Ke N ω)/R [A] (the L = 0 current, and the L > 0 current once settled).

        u: applied voltage [V]; omega_out: output speed [rad/s].
        """
        return self.motor.quasi_static_current(u, self.rotor_speed(omega_out))

    # --- torques ------------------------------------------------------------------------

    def torques(
        self, i: Value, omega_out: Value, smooth: bool = False, eps: float = DEFAULT_EPS
    ) -> DriveTorques:
        """All torques of the drive train [N m] (module docstring).

        i: armature current [A]
        omega_out: output speed [rad/s]
        smooth: exact sgn(ω) (False) or tanh(ω/eps) (True) in motor friction and gear loss
        eps: smoothing speed at the output shaft [rad/s]
        """
        m = self.motor
        s = coulomb_sign(omega_out, smooth, eps)
        tau_f = m.coulomb * s + m.viscous * self.rotor_speed(omega_out)
        tau_in = m.Kt * i - tau_f
        tau_loss = self.gearbox.loss_torque_from_sign(tau_in, s)
        tau_out = self.gearbox.ratio * tau_in - tau_loss
        return DriveTorques(friction=tau_f, gear_input=tau_in, gear_loss=tau_loss, output=tau_out)

    def output_torque(
        self, i: Value, omega_out: Value, smooth: bool = False, eps: float = DEFAULT_EPS
    ) -> Value:
        """Output-shaft torque τ_out [N m] (rotor inertia excluded: see reflected_inertia).

        i: current [A]; omega_out: output speed [rad/s]; smooth, eps [rad/s]: as in
        :meth:`torques`.
        """
        return self.torques(i, omega_out, smooth, eps).output

    # --- power ----------------------------------------------------------------------------

    def power_terms(
        self,
        u: Value,
        i: Value,
        omega_out: Value,
        smooth: bool = False,
        eps: float = DEFAULT_EPS,
    ) -> PowerTerms:
        """The power flows at one state [W] (each a float/array/CasADi expression).

        u: applied (saturated) terminal voltage [V]
        i: armature current [A]; for L = 0 pass the quasi-static current
        omega_out: output speed [rad/s]
        smooth, eps: friction/gear-loss sign form, smoothing speed [rad/s]

        ``magnetic`` is computed as ``i (u - R i - Ke ω_r)``, which equals ``L i di/dt`` by
        the armature equation; for L = 0 it is the (zero) residual of the quasi-static
        circuit, so a non-zero value flags a current that is not quasi-static.
        ``residual()`` vanishes to rounding at every state.
        """
        m = self.motor
        w_r = self.rotor_speed(omega_out)
        t = self.torques(i, omega_out, smooth, eps)
        return PowerTerms(
            electrical=u * i,
            copper=m.R * i * i,
            magnetic=i * (u - m.R * i - m.Ke * w_r),
            conversion=(m.Ke - m.Kt) * i * w_r,
            motor_friction=t.friction * w_r,
            gearbox=t.gear_loss * omega_out,
            mechanical=t.output * omega_out,
        )

    # --- steady states (numpy) ---------------------------------------------------------------

    def no_load_speed(self, u: Any) -> Any:
        """Steady output speed with no load [rad/s] at applied voltage u [V] (float/array).

        With τ_out = 0 the gearbox transmits no torque (τ_in = 0, no loss), so this is the
        motor's no-load speed over N: ``sgn(u) max(Kt|u| - R T_c, 0)/((Kt Ke + R b) N)``.
        """
        return as_numeric(self.motor.no_load_speed(u) / self.gearbox.ratio)

    def no_load_current(self, u: Any) -> Any:
        """Steady no-load current [A] at applied voltage u [V] (float/array)."""
        return self.motor.no_load_current(u)

    def stall_torque(self, u: Any) -> Any:
        """Output torque at stall, at the onset of motion in the direction of u [N m].

        u: applied voltage [V] (float/array). With ω → 0 from the side of u, i = u/R::

            τ_stall = sgn(u) η N max(Kt|u|/R - T_c, 0)

        (the largest load the gearmotor can still turn forward). At exactly ω = 0 the exact
        model transmits N Kt u/R (no friction and no gear loss at rest).
        """
        uu = as_numeric(u)
        m = self.motor
        net = np.maximum(m.Kt * np.abs(uu) / m.R - m.coulomb, 0.0)
        return as_numeric(np.sign(uu) * self.gearbox.efficiency * self.gearbox.ratio * net)
