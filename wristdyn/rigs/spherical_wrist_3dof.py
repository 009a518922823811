"""Rig 2: the 3-DOF spherical tendon wrist, thesis ch. 5.

Three revolute axes cross at one point, AXIS_xyz (thesis 5.2), in every pose. The
drawings of appendix II did not survive, so the geometry below is chosen, hand-sized
like the Utah/MIT hand (thesis 5.2), from the part list the appendix still names:
rotational base joint, bottom pulley, axis shafts, manipulator joint, motor pulleys.
Every dimension is an assumption except where a source is cited.

Kinematic chain (wrist frame, y up at home; all joint origins at AXIS_xyz):

* **Y** - the rotational base joint: a turntable turning about the vertical y axis,
  carrying the lower yoke and everything above it (so the largest inertia, thesis 5.6),
  driven through the bottom pulley, whose size differs from the X/Z pulleys (thesis 5.6);
* **Z** - the cross-axis block (the spider of the universal joint, with both axis
  shafts) turning about z in the lower yoke; it carries the cross-axis block that makes
  Z slightly slower than X (thesis 5.6);
* **X** - the upper yoke and the hand plate ("manipulator joint") turning about x on
  the cross-axis block.

The home pose is all zero (thesis 5.4). X and Z travel ±90° ("± 90 is full lock for X
and Z", thesis 5.7). Y's travel is set by the tendon wrap on the bottom pulley.
The wrist frame is turned onto the world (z up) by the base joint, so gravity acts
along −y of the wrist frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from wristdyn.drive import GearMotor, locog_6x12_gearmotor
from wristdyn.drivetrain import DriveTrain
from wristdyn.friction import CoulombViscous
from wristdyn.geometry import Box, Cylinder
from wristdyn.params import require_positive, sourced
from wristdyn.rigs.description import Joint, Link, RigDescription
from wristdyn.tendon import TendonParams
from wristdyn.tendon.routing import spherical_wrist_routing
from wristdyn.tendon.tendon import DYNEEMA_BRAID_MODULUS

#: joint order of the chain, base outwards
JOINTS = ("Y", "Z", "X")

_A = "assumption"


@dataclass(frozen=True)
class SphericalWrist3Dof:
    """Geometry of the 3-DOF spherical wrist. All lengths [m], angles [rad]."""

    center_height: float = sourced(0.160, "m", f"{_A}: AXIS_xyz above the base plate")
    turntable_radius: float = sourced(
        0.075, "m", f"{_A}: rotational base joint (appendix II dwg 000002, aluminium)"
    )
    turntable_thickness: float = sourced(0.015, "m", f"{_A}: rotational base joint")
    turntable_drop: float = sourced(0.062, "m", f"{_A}: turntable centre below AXIS_xyz")
    bottom_pulley_radius: float = sourced(
        0.0680,
        "m",
        "calibrated: Y no-load speed 16.8 deg/s at 10 V (thesis 5.7); see "
        "docs/calibration.md (bottom pulley, dwg 000004)",
    )
    joint_pulley_radius: float = sourced(
        0.0195,
        "m",
        "calibrated: X/Z no-load speed 58.5 deg/s at 10 V (thesis 5.7); X and Z "
        "pulleys identical (thesis 5.4); see docs/calibration.md",
    )
    pulley_thickness: float = sourced(0.008, "m", f"{_A}: aluminium pulleys")
    yoke_half_span: float = sourced(0.032, "m", f"{_A}: bearing half-span of both yokes")
    yoke_bar: tuple[float, float] = sourced(
        (0.012, 0.008), "m", f"{_A}: yoke arm cross-section (width, thickness), aluminium"
    )
    cross_block: float = sourced(0.018, "m", f"{_A}: edge of the steel cross-axis block")
    axis_shaft_radius: float = sourced(0.003, "m", f"{_A}: 6 mm steel axis shafts (dwg 000003)")
    hand_plate: tuple[float, float, float] = sourced(
        (0.080, 0.008, 0.060), "m", f"{_A}: hand plate, palm-sized (thesis 5.2, Utah/MIT hand)"
    )
    hand_height: float = sourced(0.050, "m", f"{_A}: hand plate centre above AXIS_xyz")
    limit_xz: float = sourced(math.pi / 2, "rad", "thesis 5.7: ±90 deg is full lock for X and Z")
    limit_y: float = sourced(
        3 * math.pi / 4, "rad", f"{_A}: 270 deg of tendon wrap on the bottom pulley"
    )
    max_speed: float = sourced(
        3.0, "rad/s", f"{_A}: above the 1.02 rad/s no-load joint speed (thesis 5.7)"
    )
    max_torque: float = sourced(2.0, "N m", f"{_A}: LO-COG 6X12 stall torque through gearhead")

    # ---- drive train (thesis 5.3-5.7) -------------------------------------------------
    gearhead_ratio: float = sourced(
        107.0,
        "1",
        f"{_A}: the largest LO-COG gearhead (4:1-107:1, thesis 5.3); the ratio used is not stated",
    )
    gearhead_efficiency: float = sourced(
        0.70, "1", f"{_A}: three-stage planetary gearhead; not printed in the thesis"
    )
    motor_pulley_radius: float = sourced(
        0.003, "m", f"{_A}: 6 mm capstan, the same on all six motors (thesis 5.4, dwg 000007)"
    )
    motor_pulley_inertia: float = sourced(
        2.0e-8, "kg m^2", f"{_A}: aluminium capstan 6 mm dia, 10 mm long"
    )
    idler_radius: float = sourced(
        0.006, "m", f"{_A}: idlers where a distal tendon pair crosses a proximal axis"
    )
    tendon_diameter: float = sourced(0.5e-3, "m", f"{_A}: braided line; not given in the thesis")
    tendon_free_length: float = sourced(0.30, "m", f"{_A}: motor on the base to the joint")
    tendon_damping: float = sourced(20.0, "N s/m", f"{_A}: loss factor ~0.05 near 10 Hz")
    tendon_slack: float = sourced(
        0.0, "m", "thesis 5.5: slack could not be simulated in the thesis; studied here"
    )
    pretension: float = sourced(5.0, "N", f"{_A}: keeps all six tendons taut at rest")
    joint_coulomb: float = sourced(
        2.0e-4, "N m", f"{_A}: ball-bearing joints, about 1 % of the stall torque per joint"
    )
    joint_viscous: float = sourced(1.0e-4, "N m s/rad", f"{_A}: ball-bearing joints")
    voltage_limit: float = sourced(10.0, "V", "thesis 5.6: 10 V, the DAQ's maximum output")

    def __post_init__(self) -> None:
        require_positive(
            "SphericalWrist3Dof",
            turntable_radius=self.turntable_radius,
            bottom_pulley_radius=self.bottom_pulley_radius,
            joint_pulley_radius=self.joint_pulley_radius,
            yoke_half_span=self.yoke_half_span,
            cross_block=self.cross_block,
        )

    @property
    def gearmotor(self) -> GearMotor:
        """The LO-COG 6X12 on its gearhead (all six motors identical, thesis 5.4)."""
        return locog_6x12_gearmotor(
            self.gearhead_ratio,
            self.gearhead_efficiency,
            voltage_limit=self.voltage_limit,
            source="assumption: see SphericalWrist3Dof.gearhead_ratio",
        )

    def pulley_radii(self) -> dict[str, float]:
        """Joint pulley radius per joint [m]: the bottom pulley for Y, X and Z identical."""
        return {
            "Y": self.bottom_pulley_radius,
            "Z": self.joint_pulley_radius,
            "X": self.joint_pulley_radius,
        }

    def drive_train(self) -> DriveTrain:
        """Six motors in three antagonistic pairs (thesis 5.4); distal pairs cross the
        proximal axes over idlers, which makes R block lower-triangular."""
        routing = spherical_wrist_routing(
            self.pulley_radii(),
            {"Y": self.idler_radius, "Z": self.idler_radius},
            order=JOINTS,
            idler_side="opposite",
        )
        cm = routing.coupling_matrix()
        cable = TendonParams.from_cable(
            DYNEEMA_BRAID_MODULUS,
            self.tendon_diameter,
            self.tendon_free_length,
            c=self.tendon_damping,
            s=self.tendon_slack,
        ).with_pretension_stretch(self.pretension)  # slack eats into the pretension
        gm = self.gearmotor
        m = len(cm.tendon_names)
        friction = CoulombViscous(viscous=self.joint_viscous, coulomb=self.joint_coulomb)
        return DriveTrain(
            coupling=cm,
            motors=(gm,) * m,
            motor_pulley_radius=(self.motor_pulley_radius,) * m,
            motor_pulley_inertia=(self.motor_pulley_inertia,) * m,
            tendons=(cable,) * m,
            joint_friction=(friction,) * 3,
        )

    def description(self) -> RigDescription:
        """The kinematic tree base → Y → Z → X, every joint origin at AXIS_xyz."""
        a = self.yoke_half_span
        bw, bt = self.yoke_bar
        drop = self.turntable_drop
        pt = self.pulley_thickness
        # Y: turntable, bottom pulley, lower yoke (arms rise from the turntable to the
        # Z bearings at z = ±a)
        arm_len = drop
        y_link = (
            Cylinder(
                self.turntable_radius, self.turntable_thickness, "y", (0.0, -drop, 0.0), "aluminium"
            ),
            Cylinder(
                self.bottom_pulley_radius,
                pt,
                "y",
                (0.0, -drop - self.turntable_thickness / 2 - pt / 2, 0.0),
                "aluminium",
            ),
            Box((bw, arm_len, bt), (0.0, -drop / 2, a + bt / 2), "aluminium"),
            Box((bw, arm_len, bt), (0.0, -drop / 2, -a - bt / 2), "aluminium"),
        )
        # Z: the cross-axis block with both axis shafts, and the Z pulley outside the yoke
        r_sh = self.axis_shaft_radius
        shaft_len = 2 * a + 2 * bt
        z_link = (
            Box((self.cross_block,) * 3, (0.0, 0.0, 0.0), "steel"),
            Cylinder(r_sh, shaft_len, "z", (0.0, 0.0, 0.0), "steel"),
            Cylinder(r_sh, shaft_len, "x", (0.0, 0.0, 0.0), "steel"),
            Cylinder(self.joint_pulley_radius, pt, "z", (0.0, 0.0, a + bt + pt / 2), "aluminium"),
        )
        # X: the upper yoke (arms at x = ±a), the hand plate, and the X pulley
        h = self.hand_height
        x_link = (
            Box((bt, h, bw), (a + bt / 2, h / 2, 0.0), "aluminium"),
            Box((bt, h, bw), (-a - bt / 2, h / 2, 0.0), "aluminium"),
            Box(self.hand_plate, (0.0, h + self.hand_plate[1] / 2, 0.0), "aluminium"),
            Cylinder(self.joint_pulley_radius, pt, "x", (a + bt + pt / 2, 0.0, 0.0), "aluminium"),
        )
        hc = self.center_height
        base: tuple[Cylinder | Box, ...] = (
            Box((0.25, 0.25, 0.012), (0.0, 0.0, 0.006), "aluminium"),
            Cylinder(
                0.020,
                hc - drop - 0.03,
                "z",
                (0.0, 0.0, (hc - drop - 0.03) / 2 + 0.012),
                "aluminium",
            ),
            # the dual motor mount with the six LO-COG motors (thesis 5.3), for context
            Box((0.16, 0.05, 0.03), (0.0, -0.09, 0.027), "aluminium"),
            *(
                Cylinder(0.011, 0.032, "z", (x, -0.09, 0.058), "plastic")
                for x in (-0.06, -0.036, -0.012, 0.012, 0.036, 0.06)
            ),
        )
        links = (
            Link("base", base),
            Link("turntable", y_link),
            Link("cross_block", z_link),
            Link("hand", x_link),
        )
        lim_y, lim_xz = self.limit_y, self.limit_xz
        v, e = self.max_speed, self.max_torque
        joints = (
            # the wrist frame: y up, so rotate it by +90 deg about world x
            Joint(
                "Y",
                "revolute",
                "base",
                "turntable",
                xyz=(0.0, 0.0, hc),
                rpy=(math.pi / 2, 0.0, 0.0),
                axis=(0.0, 1.0, 0.0),
                lower=-lim_y,
                upper=lim_y,
                effort=e,
                velocity=v,
            ),
            Joint(
                "Z",
                "revolute",
                "turntable",
                "cross_block",
                axis=(0.0, 0.0, 1.0),
                lower=-lim_xz,
                upper=lim_xz,
                effort=e,
                velocity=v,
            ),
            Joint(
                "X",
                "revolute",
                "cross_block",
                "hand",
                axis=(1.0, 0.0, 0.0),
                lower=-lim_xz,
                upper=lim_xz,
                effort=e,
                velocity=v,
            ),
        )
        return RigDescription("spherical_wrist_3dof", "spherical", links, joints)
