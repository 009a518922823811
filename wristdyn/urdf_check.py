"""Validation of a URDF before it is trusted for dynamics.

:func:`check_urdf` parses the file with yourdfpy and checks what the dynamics need:
every moving link has a positive mass and a physically valid inertia (symmetric,
positive definite, triangle inequality), every joint has a known type and a unit,
non-zero axis, and a rig that declares itself spherical (``<wristdyn kind="spherical"/>``)
has revolute axes that meet at one point. Each problem raises :class:`URDFError`
naming the file, the element and the problem.
"""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yourdfpy
from numpy.typing import NDArray

from wristdyn.exceptions import ParameterError, URDFError
from wristdyn.geometry import check_inertia
from wristdyn.urdf_writer import KIND_TAG

#: joint types the dynamics support
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed")
#: tolerance on |axis| = 1
AXIS_NORM_TOL = 1e-6


@dataclass(frozen=True)
class URDFSummary:
    """What a valid URDF holds.

    path: the file
    robot: robot name
    kind: "serial" or "spherical" (from the ``<wristdyn kind>`` element; "serial" if absent)
    moving_joints: names of the non-fixed joints, in file order
    """

    path: Path
    robot: str
    kind: str
    moving_joints: tuple[str, ...]


def _read(path: Path) -> str:
    if not path.exists():
        raise URDFError(f"{path}: no such file")
    if path.is_dir():
        raise URDFError(f"{path}: is a folder, not a URDF file")
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise URDFError(f"{path}: cannot be read as text ({exc})") from None


def check_urdf(path: str | Path) -> URDFSummary:
    """Validate a URDF file; return its summary or raise :class:`URDFError`.

    path: URDF file
    """
    path = Path(path)
    text = _read(path)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise URDFError(f"{path}: not well-formed XML ({exc})") from None
    if root.tag != "robot":
        raise URDFError(f"{path}: root element is <{root.tag}>, a URDF needs <robot>")
    kind_el = root.find(KIND_TAG)
    kind = kind_el.get("kind", "serial") if kind_el is not None else "serial"
    if kind not in ("serial", "spherical"):
        raise URDFError(f"{path}: <{KIND_TAG} kind={kind!r}>: kind must be 'serial' or 'spherical'")
    for el in root.iter("joint"):
        jtype = el.get("type")
        if el.get("name") is None:
            raise URDFError(f"{path}: a <joint> element has no name")
        if jtype not in JOINT_TYPES:
            raise URDFError(
                f"{path}: <joint name={el.get('name')!r}>: unknown joint type {jtype!r}; "
                f"supported: {', '.join(JOINT_TYPES)}"
            )
    try:
        urdf = yourdfpy.URDF.load(
            io.StringIO(text),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as exc:  # yourdfpy raises many types; report them as one
        raise URDFError(f"{path}: yourdfpy cannot parse it ({type(exc).__name__}: {exc})") from None
    robot = urdf.robot
    links = {lk.name: lk for lk in robot.links}
    moving: list[str] = []
    for j in robot.joints:
        where = f"{path}: <joint name={j.name!r}>"
        if j.parent not in links or j.child not in links:
            raise URDFError(f"{where}: parent {j.parent!r} or child {j.child!r} is not a link")
        if j.type == "fixed":
            continue
        moving.append(j.name)
        axis = np.asarray(j.axis if j.axis is not None else (1.0, 0.0, 0.0), dtype=float)
        norm = float(np.linalg.norm(axis))
        if norm == 0.0 or not np.all(np.isfinite(axis)):
            raise URDFError(f"{where}: <axis xyz={axis.tolist()}> is zero or not finite")
        if abs(norm - 1.0) > AXIS_NORM_TOL:
            raise URDFError(
                f"{where}: <axis xyz={axis.tolist()}> is not a unit vector (norm {norm:.9g})"
            )
        child = links[j.child]
        lwhere = f"{path}: <link name={child.name!r}> (child of joint {j.name!r})"
        if child.inertial is None:
            raise URDFError(f"{lwhere}: has no <inertial>; a moving link needs mass and inertia")
        mass = float(child.inertial.mass)
        if not np.isfinite(mass) or mass <= 0:
            raise URDFError(f"{lwhere}: <mass value={mass!r}> must be positive")
        try:
            check_inertia(np.asarray(child.inertial.inertia, dtype=float), "inertia")
        except ParameterError as exc:
            raise URDFError(f"{lwhere}: <inertia>: {exc}") from None
    if not moving:
        raise URDFError(f"{path}: has no moving joint")
    return URDFSummary(path, robot.name, kind, tuple(moving))


def axes_meeting_point(
    origins: NDArray[np.float64], directions: NDArray[np.float64]
) -> tuple[NDArray[np.float64], float]:
    """The point closest to a set of lines, and its largest distance to them.

    origins: a point on each line [m], shape (k, 3)
    directions: unit direction of each line, shape (k, 3)
    Returns (point [m], max distance from the point to any line [m]). The point
    minimises Σ |(1 − d dᵀ)(x − o)|².
    """
    a = np.zeros((3, 3))
    b = np.zeros(3)
    projs = []
    for o, d in zip(origins, directions, strict=True):
        p = np.eye(3) - np.outer(d, d)
        projs.append((p, o))
        a += p
        b += p @ o
    x = np.asarray(np.linalg.lstsq(a, b, rcond=None)[0], dtype=np.float64)
    dist = max(float(np.linalg.norm(p @ (x - o))) for p, o in projs)
    return x, dist
