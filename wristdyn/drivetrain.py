"""The drive train of a rig: gearmotors, motor pulleys, tendons, routing, friction.

One :class:`DriveTrain` holds everything between the motor voltages and the joint
torques that is not rigid-body dynamics. Tendon ``t`` is driven by motor ``t``; the
routing's coupling matrix R gives the stretch e = R q − r_m θ_m − e0
(:mod:`wristdyn.tendon.coupling`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wristdyn.drive import GearMotor
from wristdyn.exceptions import ParameterError
from wristdyn.friction.base import FrictionLaw
from wristdyn.params import require_nonnegative, require_positive
from wristdyn.tendon import CouplingMatrix
from wristdyn.tendon.tendon import TensionLaw


@dataclass(frozen=True)
class DriveTrain:
    """Motors, pulleys, tendons and friction of a tendon-driven rig.

    coupling: coupling matrix R (m tendons × n joints) [m/rad] with names
    motors: one gearmotor per tendon, in tendon order
    motor_pulley_radius: r_m per tendon [m]
    motor_pulley_inertia: inertia of each motor pulley (and anything else on the output
        shaft) [kg m²]
    tendons: one tension law per tendon (slack, stiffness, damping, pretension via e0)
    joint_friction: one friction law per joint, in joint order
    """

    coupling: CouplingMatrix
    motors: tuple[GearMotor, ...]
    motor_pulley_radius: tuple[float, ...]
    motor_pulley_inertia: tuple[float, ...]
    tendons: tuple[TensionLaw, ...]
    joint_friction: tuple[FrictionLaw, ...]

    def __post_init__(self) -> None:
        m, n = self.coupling.R.shape
        for name, seq in (
            ("motors", self.motors),
            ("motor_pulley_radius", self.motor_pulley_radius),
            ("motor_pulley_inertia", self.motor_pulley_inertia),
            ("tendons", self.tendons),
        ):
            if len(seq) != m:
                raise ParameterError(
                    f"DriveTrain: {name} has {len(seq)} entries, the coupling matrix "
                    f"{m} tendons ({', '.join(self.coupling.tendon_names)})"
                )
        if len(self.joint_friction) != n:
            raise ParameterError(
                f"DriveTrain: joint_friction has {len(self.joint_friction)} laws for {n} joints"
            )
        for t, r, j in zip(
            self.coupling.tendon_names,
            self.motor_pulley_radius,
            self.motor_pulley_inertia,
            strict=True,
        ):
            require_positive(f"DriveTrain tendon {t!r}", motor_pulley_radius=r)
            require_nonnegative(f"DriveTrain tendon {t!r}", motor_pulley_inertia=j)
        quasi = {gm.quasi_static for gm in self.motors}
        if len(quasi) > 1:
            raise ParameterError("DriveTrain: mix of L = 0 and L > 0 motors is not supported")

    @property
    def n_tendons(self) -> int:
        """Number of tendons (= motors)."""
        return len(self.motors)

    @property
    def n_joints(self) -> int:
        """Number of joints."""
        return int(self.coupling.R.shape[1])

    @property
    def r_m(self) -> np.ndarray:
        """Motor pulley radii r_m [m], shape (m,)."""
        return np.array(self.motor_pulley_radius, dtype=float)

    @property
    def output_inertia(self) -> np.ndarray:
        """Inertia on each motor output shaft, N² J_rotor + J_pulley [kg m²], shape (m,)."""
        return np.array(
            [
                gm.reflected_inertia + jp
                for gm, jp in zip(self.motors, self.motor_pulley_inertia, strict=True)
            ]
        )

    @property
    def e0(self) -> np.ndarray:
        """Stretch offsets e0 of the tendons [m], shape (m,)."""
        return np.array([t.stretch_offset() for t in self.tendons], dtype=float)

    def motor_speed_for_joint_speed(self, v: np.ndarray) -> np.ndarray:
        """Motor output speeds [rad/s] that keep every stretch constant for joint speeds v
        [rad/s]: θ̇_m = r_m⁻¹ R v."""
        return (self.coupling.R @ np.asarray(v, dtype=float)) / self.r_m
