"""Where each tendon runs: from its motor pulley on the base to its joint pulley.

Both ends are found in the rig's own description (the dataclass's ``description()``,
the same solids the URDF visuals are generated from), so the drawing follows the rig:

* **motor pulleys**: tendon t is driven by motor t (:class:`~wristdyn.drivetrain.DriveTrain`),
  and motor t is the t-th of the last m cylinders of the base link's solids (the motor
  cans drawn on the base; m tendons). Its pulley, of the drive train's radius r_m, sits
  on the can's axis just beyond the end face nearest to the tendon's joint pulley.
* **joint pulleys**: tendon t is anchored on the pulley of joint ``coupling.drives[t]``
  with the wrap radius |R[t, j]| (:mod:`wristdyn.tendon.routing`). That pulley is the
  cylinder of the joint's child link that is coaxial with the joint and whose annulus
  [inner radius, radius] holds the wrap radius, the closest in radius; if several such
  cylinders are equally close (rig 1: one pulley per tendon), the joint's tendons take
  them in order.

In a pose q the world points come from Pinocchio's frame placements oMf of the base and
of the joint pulley's link. The tendon leaves the joint pulley at a tangent point x of
the pulley circle (centre c, unit axis a, radius r) seen from the motor pulley centre p,
with p' its projection on the pulley plane, d = |p' − c|, ŵ = (p' − c)/d, cos φ = r/d:

    x± = c + r (cos φ ŵ ± sin φ (a × ŵ))

At x+ the rim moves away from p when the joint turns positive, (a × (x − c))·(p − x) < 0,
so turning the joint positive winds the tendon on: a tendon whose path lengthens with
the joint (sign of R[t, j] > 0) leaves at x+, the antagonist at x−.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from wristdyn.drivetrain import DriveTrain
from wristdyn.exceptions import SpecError
from wristdyn.geometry import Cylinder
from wristdyn.model import RigModel
from wristdyn.rigs.description import RigDescription

FloatArray = NDArray[np.float64]

#: thickness of a drawn motor pulley [m] and its gap to the motor can [m]
MOTOR_PULLEY_THICKNESS = 4e-3
MOTOR_PULLEY_GAP = 2e-3
_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
_TOL = 1e-9
_ITERATIONS = 50


@dataclass(frozen=True)
class Pulley:
    """A pulley disc fixed on a link.

    link: link name (its Pinocchio body frame)
    center: centre in the link frame [m], shape (3,)
    axis: unit axis in the link frame [1], shape (3,)
    radius: radius at the tendon's centre line [m]
    thickness: drawn thickness along the axis [m]
    """

    link: str
    center: tuple[float, float, float]
    axis: tuple[float, float, float]
    radius: float
    thickness: float


@dataclass(frozen=True)
class TendonPath:
    """One tendon: the motor pulley it leaves and the joint pulley it is anchored on.

    name: tendon name (row of the coupling matrix)
    joint: joint it drives
    sign: +1 if turning the joint positive lengthens its path (R[t, j] > 0), else −1
    motor_pulley: on the base link
    joint_pulley: on the joint's child link
    """

    name: str
    joint: str
    sign: int
    motor_pulley: Pulley
    joint_pulley: Pulley


def _cylinders(solids: Sequence[object]) -> list[Cylinder]:
    return [s for s in solids if isinstance(s, Cylinder)]


def _link_in_world(rig: RigModel, data: pin.Data, link: str) -> pin.SE3:
    if not rig.model.existFrame(link):
        raise SpecError(
            f"{rig.name}: link {link!r} of the rig description has no frame in the URDF model"
        )
    return data.oMf[rig.model.getFrameId(link)]


def _joint_pulley_candidates(
    desc: RigDescription, joint: str, radius: float
) -> tuple[str, tuple[float, float, float], list[Cylinder]]:
    joints = {j.name: j for j in desc.joints}
    if joint not in joints:
        raise SpecError(
            f"{desc.name}: the coupling names joint {joint!r}; the description has "
            f"{', '.join(joints)}"
        )
    j = joints[joint]
    axis = np.asarray(j.axis, dtype=float)
    link = next(lk for lk in desc.links if lk.name == j.child)
    found: list[tuple[float, Cylinder]] = []
    for cyl in _cylinders(link.solids):
        cax = np.asarray(_AXES[cyl.axis])
        c = np.asarray(cyl.center, dtype=float)
        off_axis = c - np.dot(c, axis) * axis
        coaxial = (
            abs(abs(float(np.dot(cax, axis))) - 1.0) < _TOL and np.linalg.norm(off_axis) < 1e-9
        )
        if coaxial and cyl.inner_radius - _TOL <= radius <= cyl.radius + _TOL:
            found.append((abs(cyl.radius - radius), cyl))
    if not found:
        raise SpecError(
            f"{desc.name}: no pulley of radius {radius:.6g} m coaxial with joint {joint!r} "
            f"among the cylinders of link {link.name!r}"
        )
    best = min(d for d, _ in found)
    ax = (float(axis[0]), float(axis[1]), float(axis[2]))
    return link.name, ax, [cyl for d, cyl in found if d <= best + _TOL]


def tendon_paths(rig: RigModel, desc: RigDescription, drive: DriveTrain) -> tuple[TendonPath, ...]:
    """Motor and joint pulley of every tendon (module docstring).

    rig: the loaded rig (for the home-pose frame placements)
    desc: the rig's description (links of solids), ``params.description()``
    drive: its drive train (coupling matrix with ``drives``, motor pulley radii r_m [m])
    Raises :class:`SpecError` when the description lacks the motor cans or a pulley.
    """
    cm = drive.coupling
    if cm.drives is None:
        raise SpecError(
            f"{desc.name}: the coupling matrix does not say which joint each tendon drives"
        )
    m = cm.n_tendons
    cans = _cylinders(desc.links[0].solids)
    if len(cans) < m:
        raise SpecError(
            f"{desc.name}: {m} tendons ({', '.join(cm.tendon_names)}) but only {len(cans)} "
            f"motor cans (cylinders) on base link {desc.links[0].name!r}"
        )
    cans = cans[-m:]
    data = rig.data()
    pin.framesForwardKinematics(rig.model, data, pin.neutral(rig.model))
    base_w = _link_in_world(rig, data, desc.links[0].name)
    used: dict[tuple[str, float], int] = {}
    paths = []
    for t, name in enumerate(cm.tendon_names):
        joint = cm.drives[t]
        r_wrap = float(cm.R[t, cm.joint_index(joint)])
        if r_wrap == 0.0:
            raise SpecError(f"{desc.name}: tendon {name!r} has no moment arm on joint {joint!r}")
        link, axis, cands = _joint_pulley_candidates(desc, joint, abs(r_wrap))
        key = (joint, abs(r_wrap))
        n_on_joint = sum(
            1
            for k in range(m)
            if cm.drives[k] == joint and abs(abs(cm.R[k, cm.joint_index(joint)]) - key[1]) < _TOL
        )
        k = used.get(key, 0)
        used[key] = k + 1
        cyl = cands[k] if len(cands) == n_on_joint else cands[0]
        jp = Pulley(link, cyl.center, axis, abs(r_wrap), cyl.length)
        # the motor can's end face nearest to the joint pulley at home
        jp_w = _link_in_world(rig, data, link).act(np.asarray(cyl.center, dtype=float))
        can = cans[t]
        cax = np.asarray(_AXES[can.axis])
        c = np.asarray(can.center, dtype=float)
        reach = can.length / 2 + MOTOR_PULLEY_GAP + MOTOR_PULLEY_THICKNESS / 2
        ends = [c + s * reach * cax for s in (1.0, -1.0)]
        dist = [float(np.linalg.norm(base_w.act(e) - jp_w)) for e in ends]
        s_end = 1.0 if dist[0] <= dist[1] + _TOL else -1.0
        centre = ends[0] if s_end > 0 else ends[1]
        mp = Pulley(
            desc.links[0].name,
            (float(centre[0]), float(centre[1]), float(centre[2])),
            (float(s_end * cax[0]), float(s_end * cax[1]), float(s_end * cax[2])),
            float(drive.r_m[t]),
            MOTOR_PULLEY_THICKNESS,
        )
        paths.append(TendonPath(name, joint, 1 if r_wrap > 0 else -1, mp, jp))
    return tuple(paths)


def tangent_point(
    center: ArrayLike, axis: ArrayLike, radius: float, point: ArrayLike, side: int
) -> FloatArray:
    """Tangent point x± on a pulley circle seen from an outside point (module docstring).

    center: pulley centre c [m]; axis: unit axis a; radius: r [m]
    point: the point p the tendon runs to [m]
    side: +1 for x+, −1 for x−
    Returns x [m], shape (3,); for p inside the circle (d ≤ r) the rim point towards p.
    """
    c = np.asarray(center, dtype=float)
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    v = np.asarray(point, dtype=float) - c
    w = v - np.dot(v, a) * a
    d = float(np.linalg.norm(w))
    if d < _TOL:
        # p on the axis: any rim point; take one perpendicular to the axis
        helper = np.eye(3)[int(np.argmin(np.abs(a)))]
        w = np.cross(a, helper)
        return c + radius * w / np.linalg.norm(w)
    w_hat = w / d
    if d <= radius:
        return c + radius * w_hat
    cos_phi = radius / d
    sin_phi = np.sqrt(1.0 - cos_phi**2)
    return c + radius * (cos_phi * w_hat + side * sin_phi * np.cross(a, w_hat))


def rim_point_towards(
    center: ArrayLike, axis: ArrayLike, radius: float, point: ArrayLike
) -> FloatArray:
    """The rim point of a pulley nearest to a point, projected on the pulley plane [m].

    center: c [m]; axis: unit axis; radius: r [m]; point: [m]. Returns shape (3,).
    """
    c = np.asarray(center, dtype=float)
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    v = np.asarray(point, dtype=float) - c
    w = v - np.dot(v, a) * a
    n = float(np.linalg.norm(w))
    return c if n < _TOL else c + radius * w / n


@dataclass(frozen=True)
class PulleyPlacement:
    """A pulley in the world at one pose: centre [m] and unit axis, each shape (3,)."""

    center: FloatArray
    axis: FloatArray


def place(pulley: Pulley, oMf: pin.SE3) -> PulleyPlacement:
    """A pulley in the world. oMf: world placement of its link frame (Pinocchio)."""
    R = np.asarray(oMf.rotation)
    return PulleyPlacement(
        oMf.act(np.asarray(pulley.center, dtype=float)), R @ np.asarray(pulley.axis, dtype=float)
    )


def segment(
    path: TendonPath, motor: PulleyPlacement, joint: PulleyPlacement
) -> tuple[FloatArray, FloatArray]:
    """The straight free part of a tendon in the world [m]: (start on the motor pulley,
    end on the joint pulley), each shape (3,).

    The end is the tangent point x± seen from the start, and the start the motor
    pulley's rim point towards the end; the two are found by fixed-point iteration.

    path: the tendon; motor, joint: its two pulleys placed in the world
    """
    r_j, r_m = path.joint_pulley.radius, path.motor_pulley.radius
    start = motor.center
    end = tangent_point(joint.center, joint.axis, r_j, start, path.sign)
    for _ in range(_ITERATIONS):
        # the start moves to the motor pulley's rim, the tangent follows it
        start = rim_point_towards(motor.center, motor.axis, r_m, end)
        new_end = tangent_point(joint.center, joint.axis, r_j, start, path.sign)
        moved = float(np.linalg.norm(new_end - end))
        end = new_end
        if moved < 1e-13:
            break
    return start, end


def segments(
    rig: RigModel, paths: Sequence[TendonPath], q: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """Start and end points of every tendon at pose q, from Pinocchio's frame placements.

    rig: the loaded rig; paths: from :func:`tendon_paths`; q: joint angles [rad], (n,)
    Returns (starts [m], ends [m]), each shape (m, 3).
    """
    data = rig.data()
    pin.framesForwardKinematics(rig.model, data, np.asarray(q, dtype=float))
    starts, ends = [], []
    for p in paths:
        mp = place(p.motor_pulley, _link_in_world(rig, data, p.motor_pulley.link))
        jp = place(p.joint_pulley, _link_in_world(rig, data, p.joint_pulley.link))
        s, e = segment(p, mp, jp)
        starts.append(s)
        ends.append(e)
    m = len(paths)
    return np.array(starts).reshape(m, 3), np.array(ends).reshape(m, 3)
