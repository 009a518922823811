"""The permanent-magnet brushed DC motor: armature circuit, torque constant, friction.

Model (rotor side, all SI)::

    L di/dt = u - R i - Ke ω_r                  armature circuit (Kirchhoff, thesis 3.5)
    τ_m     = Kt i                              electromagnetic torque (thesis 2.3 eq. 1)
    τ_f     = T_c sgn(ω_r) + b ω_r              motor Coulomb + viscous friction
    J_r dω_r/dt = τ_m - τ_f - τ_shaft           rotor (τ_shaft: torque taken by the load)

With ``L = 0`` the circuit is quasi-static (thesis 2.3 eq. 6): ``i = (u - Ke ω_r)/R``.

For an ideal machine ``Kt = Ke`` in SI units (thesis 2.3 eq. 5). The data sets keep the
two catalogue values apart (they differ by the rounding of the printed digits, or, for the
MS150, by an "effective" back-emf); the gap appears as a conversion term
``(Ke - Kt) i ω_r`` in the power balance (:meth:`wristdyn.drive.gearmotor.GearMotor.power_terms`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from wristdyn.exceptions import ParameterError
from wristdyn.params import require_nonnegative, require_positive
from wristdyn.symbolic import Value, as_numeric, sign_or_tanh

#: default smoothing speed of the smooth Coulomb sign, tanh(ω/eps) [rad/s]
DEFAULT_EPS = 1e-3

_CALLER = "constructor argument (data sets in wristdyn.drive.catalogue cite their sources)"


def arg(unit: str) -> Any:
    """A required dataclass field with its SI unit; the source is the caller's."""
    return field(metadata={"unit": unit, "source": _CALLER})


def coulomb_sign(omega: Value, smooth: bool = False, eps: float = DEFAULT_EPS) -> Value:
    """The direction factor of a Coulomb law.

    omega: speed [rad/s]
    smooth: False for the exact ``sgn(omega)`` (0 at rest), True for ``tanh(omega/eps)``
    eps: smoothing speed of the smooth form [rad/s], > 0
    Returns a value in [-1, 1] [1]; it always has the sign of ``omega``, so
    ``omega * coulomb_sign(omega) >= 0`` in both forms (a Coulomb term always dissipates).
    """
    if smooth:
        require_positive("coulomb_sign", eps=eps)
    return sign_or_tanh(omega, smooth, eps)


@dataclass(frozen=True)
class DCMotor:
    """A brushed permanent-magnet DC motor, on its own shaft (no gearbox).

    name: label, e.g. ``"Pittman 14X02, 12 V winding"``
    Kt: torque constant [N m/A]
    Ke: back-emf constant [V s/rad]
    R: armature (terminal) resistance [Ω]
    L: armature inductance [H]; 0 selects the quasi-static current
    J_rotor: rotor inertia [kg m²]
    coulomb: Coulomb friction torque T_c [N m]
    viscous: viscous friction coefficient b [N m s/rad]
    rated_voltage: reference voltage of the winding [V]
    source: free-text provenance of an instance built by hand or derived (a spread)
    """

    name: str = field(metadata={"unit": "1", "source": _CALLER})
    Kt: float = arg("N m/A")
    Ke: float = arg("V s/rad")
    R: float = arg("ohm")
    L: float = arg("H")
    J_rotor: float = arg("kg m^2")
    coulomb: float = arg("N m")
    viscous: float = arg("N m s/rad")
    rated_voltage: float = arg("V")
    source: str = field(default="given by the caller", metadata={"unit": "1", "source": _CALLER})

    def __post_init__(self) -> None:
        owner = f"DCMotor {self.name!r}"
        require_positive(
            owner,
            Kt=self.Kt,
            Ke=self.Ke,
            R=self.R,
            J_rotor=self.J_rotor,
            rated_voltage=self.rated_voltage,
        )
        require_nonnegative(owner, L=self.L, coulomb=self.coulomb, viscous=self.viscous)

    def plain_copy(self, **changes: Any) -> DCMotor:
        """A plain :class:`DCMotor` with this motor's field values, some replaced.

        changes: field name -> new value [SI unit of the field]; the result is validated.
        A data-set subclass (whose fields cite their sources) becomes a plain DCMotor, so
        no citation is kept for a changed value: say where it comes from in ``source``.
        """
        values = {f.name: getattr(self, f.name) for f in fields(DCMotor)}
        return DCMotor(**{**values, **changes})

    # --- laws (numpy and CasADi) -------------------------------------------------------

    @property
    def quasi_static(self) -> bool:
        """True when ``L == 0``: the current is algebraic, ``i = (u - Ke ω_r)/R``."""
        return self.L == 0.0

    @property
    def electrical_time_constant(self) -> float:
        """τ_E = L/R [s]."""
        return self.L / self.R

    @property
    def mechanical_time_constant(self) -> float:
        """τ_M = J_rotor R/(Kt Ke) [s] (catalogue definition, friction ignored)."""
        return self.J_rotor * self.R / (self.Kt * self.Ke)

    @property
    def motor_constant(self) -> float:
        """K_M = Kt/√R [N m/√W] (torque per square-root of copper loss)."""
        return float(self.Kt / self.R**0.5)

    def back_emf(self, omega_r: Value) -> Value:
        """Back-emf ``Ke ω_r`` [V]. omega_r: rotor speed [rad/s]."""
        return self.Ke * omega_r

    def torque(self, i: Value) -> Value:
        """Electromagnetic torque ``Kt i`` [N m]. i: armature current [A]."""
        return self.Kt * i

    def friction_torque(
        self, omega_r: Value, smooth: bool = False, eps: float = DEFAULT_EPS
    ) -> Value:
        """Motor friction ``T_c sgn(ω_r) + b ω_r`` [N m], opposing the rotor speed.

        omega_r: rotor speed [rad/s]
        smooth: exact sign (False) or ``tanh(ω_r/eps)`` (True)
        eps: smoothing speed at the rotor [rad/s]
        """
        return self.coulomb * coulomb_sign(omega_r, smooth, eps) + self.viscous * omega_r

    def current_derivative(self, u: Value, i: Value, omega_r: Value) -> Value:
        """di/dt = (u - R i - Ke ω_r)/L [A/s].

        u: terminal voltage [V]; i: current [A]; omega_r: rotor speed [rad/s].
        Raises ParameterError when ``L == 0`` (use :meth:`quasi_static_current`).
        """
        if self.quasi_static:
            raise ParameterError(
                f"DCMotor {self.name!r}: L = 0.0 H, the current has no dynamics; "
                "use quasi_static_current(u, omega_r)"
            )
        return (u - self.R * i - self.Ke * omega_r) / self.L

    def quasi_static_current(self, u: Value, omega_r: Value) -> Value:
        """i = (u - Ke ω_r)/R [A], the current once the electrical transient has died.

        u: terminal voltage [V]; omega_r: rotor speed [rad/s].
        """
        return (u - self.Ke * omega_r) / self.R

    # --- catalogue quantities (numpy only) ---------------------------------------------

    def peak_torque(self, u: Any) -> Any:
        """Theoretical stall torque ``Kt u/R`` at the motor shaft [N m], friction not deducted.

        u: terminal voltage [V]. This is the catalogue's "peak torque (stall)" convention
        (T_PK = K_T I_P with I_P = E/R_T); the torque a gearmotor delivers at stall is
        :meth:`wristdyn.drive.gearmotor.GearMotor.stall_torque`.
        """
        return self.Kt * as_numeric(u) / self.R

    def no_load_speed(self, u: Any) -> Any:
        """Steady rotor speed with no load [rad/s].

        u: terminal voltage [V] (float or array).
        Steady state of the circuit and rotor with τ_shaft = 0 and exact Coulomb friction::

            ω_r = sgn(u) max(Kt|u| - R T_c, 0) / (Kt Ke + R b)

        (0 below the breakaway voltage R T_c/Kt).
        """
        uu = as_numeric(u)
        drive = np.maximum(self.Kt * np.abs(uu) - self.R * self.coulomb, 0.0)
        w = np.sign(uu) * drive / (self.Kt * self.Ke + self.R * self.viscous)
        return as_numeric(w)

    def no_load_current(self, u: Any) -> Any:
        """Steady no-load current [A]. u: terminal voltage [V]; ``(u - Ke ω_nl)/R``."""
        uu = as_numeric(u)
        return as_numeric((uu - self.Ke * self.no_load_speed(uu)) / self.R)
