"""Rig 1: the 1-DOF tendon rig (a modified ECP Model 505 rotor shaft), thesis ch. 3-4.

The ECP 505 pendulum pivot shaft, stripped of its pendulum rod (thesis 3.3, figure
3.3.1), carries two 1/2" V-belt pulleys on a common shaft and a potentiometer on the
opposite end. Two Pittman GM14602D261 gearmotors drive the pulleys through an
antagonistic tendon pair (thesis 3.3). The shaft is horizontal (it is the pendulum
pivot, ECP manual, appendix VI), so the clamp hub that held the rod gives a small
gravity torque.

Frames: the shaft turns about the link's y axis; at q = 0 the hub points up (+z). The
travel is 90° (thesis 3.3: "limited to 90 degrees of rotation"); the user command is
0-90° (thesis 3.4), so the limits are [0, 90°].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from wristdyn.drive import PITTMAN_GM14602D261, GearMotor
from wristdyn.drivetrain import DriveTrain
from wristdyn.friction import Stribeck
from wristdyn.friction._rig1 import RIG1_KINETIC, RIG1_STATIC
from wristdyn.geometry import Box, Cylinder
from wristdyn.params import require_positive, sourced
from wristdyn.rigs.description import Joint, Link, RigDescription
from wristdyn.tendon import TendonParams
from wristdyn.tendon.routing import antagonistic_pair_1dof
from wristdyn.tendon.tendon import DYNEEMA_BRAID_MODULUS, TSASTendon
from wristdyn.units import inch2m

_A = "assumption"


@dataclass(frozen=True)
class TendonRig1Dof:
    """Geometry of the 1-DOF tendon rig. All lengths [m], angles [rad].

    The inertia of the rotor follows from these solids (:mod:`wristdyn.geometry`).
    """

    shaft_radius: float = sourced(
        inch2m(0.25) / 2, "m", "thesis 3.3: pulleys with 1/4 in inside diameter fit the shaft"
    )
    shaft_length: float = sourced(
        0.160, "m", f"{_A}: spans the 30 cm ECP 505 frame (appendix VI) between its bearings"
    )
    shaft_height: float = sourced(
        0.200, "m", f"{_A}: pivot height in the 40 cm tall ECP 505 (appendix VI)"
    )
    pulley_outer_radius: float = sourced(
        inch2m(1.0), "m", f"{_A}: 2 in OD, the smallest common 1/2 in V-belt pulley (thesis 3.3)"
    )
    pulley_pitch_radius: float = sourced(
        0.0222, "m", f"{_A}: tendon radius at the groove of a 2 in OD 1/2 in V pulley"
    )
    pulley_width: float = sourced(inch2m(0.5), "m", "thesis 3.3: 1/2 in V belt pulleys")
    pulley_web_thickness: float = sourced(0.004, "m", f"{_A}: cast pulley web")
    pulley_hub_radius: float = sourced(0.0095, "m", f"{_A}: 3/4 in hub of a 1/4 in bore pulley")
    pulley_offsets: tuple[float, float] = sourced(
        (0.045, 0.062), "m", f"{_A}: both pulleys on one side of the shaft (thesis 3.3, fig. 3.3.2)"
    )
    pot_offset: float = sourced(
        -0.070, "m", "thesis 3.3: potentiometer on the end of the shaft opposite the pulleys"
    )
    pot_coupling_radius: float = sourced(0.006, "m", f"{_A}: potentiometer coupling")
    pot_coupling_length: float = sourced(0.020, "m", f"{_A}: potentiometer coupling")
    hub_size: tuple[float, float, float] = sourced(
        (0.030, 0.022, 0.030), "m", f"{_A}: clamp hub that held the ECP pendulum rod"
    )
    hub_offset: float = sourced(
        0.008, "m", f"{_A}: hub centre above the shaft axis (rod removed, thesis 3.3)"
    )
    travel: tuple[float, float] = sourced(
        (0.0, math.pi / 2), "rad", "thesis 3.3 (90 degrees of rotation) and 3.4 (0-90 deg input)"
    )
    max_speed: float = sourced(
        7.0, "rad/s", "Pittman GM14602 line 16: 65.5:1 no-load speed 7 rad/s (1:1 tendon drive)"
    )
    max_torque: float = sourced(
        2.12, "N m", "Pittman GM14602 line 2: gearbox max load (1:1 tendon drive)"
    )

    # ---- drive train (thesis 3.3, 3.7, 4.3-4.5) ----------------------------------------
    gearmotor: GearMotor = sourced(  # noqa: RUF009 - frozen, shared default is safe
        PITTMAN_GM14602D261, "-", "thesis 3.3: two Pittman GM14602D261 gearmotors"
    )
    motor_pulley_radius: float = sourced(
        0.0222,
        "m",
        f"{_A}: 1:1 with the joint pulley; a 61.23 g steel disc of this radius is "
        "5 mm thick (thesis 4.3)",
    )
    motor_pulley_mass: float = sourced(61.23e-3, "kg", "thesis 4.3: SolidWorks mass of the pulley")
    tendon_diameter: float = sourced(0.8e-3, "m", f"{_A}: braided line; not given in the thesis")
    tendon_free_length: float = sourced(
        0.15, "m", f"{_A}: motor pulley to shaft pulley in the 30x30x40 cm frame"
    )
    tendon_damping: float = sourced(50.0, "N s/m", f"{_A}: loss factor ~0.05 near 25 Hz")
    tendon_slack: float = sourced(
        0.0, "m", "thesis 3.7: both tendon ends anchored on pulleys; residual slack studied"
    )
    pretension: float = sourced(5.0, "N", f"{_A}: set by the TSAS spring (thesis 3.7)")
    tsas_stiffness: float = sourced(
        500.0, "N/m", f"{_A}: TSAS frame spring referred to the tendon path (thesis 3.7)"
    )
    tsas_preload: float = sourced(1.0, "N", f"{_A}: TSAS spring preload on the tendon path")
    tsas_take_up: float = sourced(
        0.005, "m", f"{_A}: tendon path the TSAS can take up (thesis 3.7)"
    )
    joint_static_friction: float = sourced(RIG1_STATIC, "N m", "thesis 4.5: static friction 0.003")
    joint_kinetic_friction: float = sourced(
        RIG1_KINETIC, "N m", "thesis 4.5: kinetic friction .0023"
    )
    joint_stribeck_velocity: float = sourced(
        0.01, "rad/s", f"{_A}: thesis 4.4 gives static and kinetic levels only"
    )

    def __post_init__(self) -> None:
        require_positive(
            "TendonRig1Dof",
            shaft_radius=self.shaft_radius,
            shaft_length=self.shaft_length,
            pulley_outer_radius=self.pulley_outer_radius,
            pulley_pitch_radius=self.pulley_pitch_radius,
            pulley_width=self.pulley_width,
        )

    @property
    def motor_pulley_inertia(self) -> float:
        """Inertia of one motor pulley, a solid steel disc ½ m r² [kg m²].

        Thesis 4.3 prints 417e-6 kg m² for the 61.23 g pulley, which would need a radius
        of about 0.117 m (r = sqrt(2 J/m)); the disc that the mass and the steel density
        imply, at the radius used here, has ½ m r² = 1.5e-5 kg m².
        """
        return 0.5 * self.motor_pulley_mass * self.motor_pulley_radius**2

    def drive_train(self) -> DriveTrain:
        """Two end-anchored tendons (thesis 3.7) with the TSAS spring in series, each driven
        by its own GM14602D261; Stribeck friction at the shaft (thesis 4.5 levels)."""
        cable = TendonParams.from_cable(
            DYNEEMA_BRAID_MODULUS,
            self.tendon_diameter,
            self.tendon_free_length,
            c=self.tendon_damping,
            s=self.tendon_slack,
        ).with_pretension_stretch(self.pretension)  # slack eats into the pretension
        tendon = TSASTendon(
            cable, k_s=self.tsas_stiffness, preload=self.tsas_preload, take_up=self.tsas_take_up
        )
        routing = antagonistic_pair_1dof(self.pulley_pitch_radius, joint="shaft")
        friction = Stribeck(
            viscous=0.0,
            coulomb=self.joint_kinetic_friction,
            static=self.joint_static_friction,
            stribeck_velocity=self.joint_stribeck_velocity,
        )
        return DriveTrain(
            coupling=routing.coupling_matrix(),
            motors=(self.gearmotor, self.gearmotor),
            motor_pulley_radius=(self.motor_pulley_radius,) * 2,
            motor_pulley_inertia=(self.motor_pulley_inertia,) * 2,
            tendons=(tendon, tendon),
            joint_friction=(friction,),
        )

    def description(self) -> RigDescription:
        """The kinematic tree: a fixed frame and the rotor on one revolute joint."""
        r_s = self.shaft_radius
        rotor: list[Cylinder | Box] = [
            Cylinder(r_s, self.shaft_length, "y", (0.0, 0.0, 0.0), "steel"),
            Box(self.hub_size, (0.0, 0.0, self.hub_offset), "aluminium"),
            Cylinder(
                self.pot_coupling_radius,
                self.pot_coupling_length,
                "y",
                (0.0, self.pot_offset, 0.0),
                "brass",
            ),
        ]
        for y in self.pulley_offsets:
            rim_in = self.pulley_pitch_radius - 0.002
            rotor += [
                Cylinder(
                    self.pulley_hub_radius,
                    self.pulley_width,
                    "y",
                    (0.0, y, 0.0),
                    "steel",
                    inner_radius=r_s,
                ),
                Cylinder(
                    rim_in,
                    self.pulley_web_thickness,
                    "y",
                    (0.0, y, 0.0),
                    "steel",
                    inner_radius=self.pulley_hub_radius,
                ),
                Cylinder(
                    self.pulley_outer_radius,
                    self.pulley_width,
                    "y",
                    (0.0, y, 0.0),
                    "steel",
                    inner_radius=rim_in,
                ),
            ]
        h = self.shaft_height
        frame = (
            Box((0.30, 0.30, 0.012), (0.0, 0.0, 0.006), "aluminium"),
            Box((0.030, 0.012, h), (0.0, -0.085, h / 2), "aluminium"),
            Box((0.030, 0.012, h), (0.0, 0.085, h / 2), "aluminium"),
            # the two gearmotors below the pulleys (thesis fig. 3.3.2), shown for context
            Cylinder(0.019, 0.116, "x", (0.0, 0.045, 0.06), "steel"),
            Cylinder(0.019, 0.116, "x", (0.0, 0.062 + 0.04, 0.06), "steel"),
        )
        links = (Link("frame", frame), Link("rotor", tuple(rotor)))
        lo, hi = self.travel
        joints = (
            Joint(
                "shaft",
                "revolute",
                "frame",
                "rotor",
                xyz=(0.0, 0.0, h),
                axis=(0.0, 1.0, 0.0),
                lower=lo,
                upper=hi,
                effort=self.max_torque,
                velocity=self.max_speed,
            ),
        )
        return RigDescription("tendon_rig_1dof", "serial", links, joints)
