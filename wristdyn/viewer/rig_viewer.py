"""A Meshcat viewer of a rig: its URDF visuals, joint axes, AXIS_xyz and tendons.

>>> v = RigViewer("spherical_wrist_3dof")      # starts a Meshcat server, prints its URL
>>> v.show_pose([0.3, -0.2, 0.5])               # q [rad], rig joint order (Y, Z, X)
>>> v.play(trace, speed=0.5)                    # joint angles (and tensions) over time
>>> v.save_html("wrist.html")                   # self-contained page of the animation

With ``WRISTDYN_NO_VIEWER=1`` (or ``mode="offline"``) no server is started and no
browser opened; the scene is still built (:attr:`RigViewer.scene`) and
:meth:`RigViewer.save_html` still writes the page.

Scene layout (Meshcat paths under ``/meshcat/wristdyn``):

* ``links/<link>``: one node per URDF link, placed at the link frame oMf; its children
  are the link's visuals (boxes and cylinders with their material colours);
* ``joint_axes/<joint>``: an arrow along each joint axis through the joint origin oMi;
* ``axis_xyz``: the point where the axes of a spherical rig meet, with a world triad;
* ``motor_pulleys/<tendon>``: the motor pulley of each tendon, on the base;
* ``tendons/<tendon>``: the free part of each tendon from its motor pulley to its joint
  pulley (:mod:`wristdyn.viewer.pulleys`): a rod (child ``taut``) whose colour and
  width show the tension (:class:`~wristdyn.viewer.style.TensionStyle`), or a thin
  dashed line (child ``slack``) when the tendon is slack.

The node ``tendons/<t>`` is a unit segment along its local x axis, placed by
M = [R diag(L, w, w) | a]: a the start point [m], R a rotation taking x onto the tendon
direction, L the tendon length [m] and w the drawn diameter [m].

The camera orbits the world origin, so the whole rig is shifted by −c (c the centre of
its bounding box at home) in the root node: every node below the root holds Pinocchio's
world placement.
"""

from __future__ import annotations

import os
import webbrowser
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from wristdyn.drivetrain import DriveTrain
from wristdyn.exceptions import SpecError, TraceError
from wristdyn.model import RigModel, _joint_axis, load_rig
from wristdyn.rigs import RIGS, Rig, get_rig
from wristdyn.trace import Trace
from wristdyn.urdf_check import axes_meeting_point
from wristdyn.viewer import animation as anim
from wristdyn.viewer import page
from wristdyn.viewer.playback import (
    frame_times,
    joint_angles,
    n_frames,
    resample,
    rest_tension,
    tendon_tensions,
)
from wristdyn.viewer.pulleys import TendonPath, segments, tendon_paths
from wristdyn.viewer.scene import ANIMATION_PATH, Scene
from wristdyn.viewer.style import TensionStyle, rgb_to_int

FloatArray = NDArray[np.float64]
Mode = Literal["auto", "live", "offline"]

#: environment variable that turns the server and the browser off
NO_VIEWER_ENV = "WRISTDYN_NO_VIEWER"
#: root of the rig's nodes in the Meshcat tree
ROOT = "/meshcat/wristdyn"
#: default display frame rate of a played trace [1/s]
DEFAULT_FPS = 30.0
#: largest static page :meth:`RigViewer.save_html` writes by default [B]
MAX_HTML_BYTES = 50_000_000
#: dashes of a slack tendon's line
SLACK_DASHES = 14

_AXIS_COLOURS = {"X": 0xE0352B, "Y": 0x2CA02C, "Z": 0x1F5FD6}
_PALETTE = (0xE0352B, 0x2CA02C, 0x1F5FD6, 0xFF9F1C, 0x9467BD, 0x17BECF)
_AXIS_XYZ_COLOUR = 0xFFC400
_MOTOR_PULLEY_COLOUR = 0xB08D57


def no_viewer() -> bool:
    """True if ``WRISTDYN_NO_VIEWER`` is set to anything but "" or "0"."""
    return os.environ.get(NO_VIEWER_ENV, "").strip() not in ("", "0")


def _rot_y_to(axis: ArrayLike) -> FloatArray:
    """A rotation taking the y axis (Meshcat's cylinder axis) onto a unit vector."""
    return _rot_from_to(np.array([0.0, 1.0, 0.0]), np.asarray(axis, dtype=float))


def _rot_from_to(u: FloatArray, v: FloatArray) -> FloatArray:
    """The smallest rotation taking unit vector u onto unit vector v, 3×3."""
    u = u / np.linalg.norm(u)
    v = v / np.linalg.norm(v)
    c = float(np.dot(u, v))
    if c > 1.0 - 1e-12:
        return np.eye(3)
    if c < -1.0 + 1e-12:
        helper = np.eye(3)[int(np.argmin(np.abs(u)))]
        k = np.cross(u, helper)
        k /= np.linalg.norm(k)
        return 2.0 * np.outer(k, k) - np.eye(3)
    k = np.cross(u, v)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + K + K @ K / (1.0 + c)


def _hom(R: ArrayLike, p: ArrayLike) -> FloatArray:
    M = np.eye(4)
    M[:3, :3] = np.asarray(R, dtype=float)
    M[:3, 3] = np.asarray(p, dtype=float)
    return M


def _se3(M: pin.SE3) -> FloatArray:
    return np.asarray(M.homogeneous, dtype=float).copy()


def tendon_matrix(start: ArrayLike, end: ArrayLike, width: float) -> FloatArray:
    """Placement of a tendon node, M = [R diag(L, w, w) | a] (module docstring).

    start: a [m]; end: [m]; width: drawn diameter w [m]. Returns 4×4.
    """
    a = np.asarray(start, dtype=float)
    d = np.asarray(end, dtype=float) - a
    L = float(np.linalg.norm(d))
    R = np.eye(3) if L < 1e-12 else _rot_from_to(np.array([1.0, 0.0, 0.0]), d / L)
    return _hom(R @ np.diag([max(L, 1e-9), width, width]), a)


def _quat_xyzw(R: FloatArray) -> list[float]:
    q = pin.Quaternion(np.asarray(R, dtype=float))
    q.normalize()
    return [float(x) for x in q.coeffs()]


def _dash_mesh(n: int) -> mg.TriangularMeshGeometry:
    """n dashes along x in [0, 1], each a box of unit cross-section, as one mesh."""
    verts: list[tuple[float, float, float]] = []
    faces: list[list[int]] = []
    box_faces = np.array(
        [
            [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
            [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],
        ]
    )  # fmt: skip
    for i in range(n):
        x0, x1 = (i + 0.15) / n, (i + 0.65) / n
        base = len(verts)
        for x in (x0, x1):
            for y in (-0.5, 0.5):
                for z in (-0.5, 0.5):
                    verts.append((x, y, z))
        faces.extend((box_faces + base).tolist())
    return mg.TriangularMeshGeometry(np.array(verts), np.array(faces))


@dataclass(frozen=True)
class PoseState:
    """Everything that moves, at one pose.

    links: link name → world placement oMf (4×4) [m], moving links only
    axes: joint name → world placement of the joint frame oMi (4×4) [m]
    tendons: tendon name → node placement M (4×4), see :func:`tendon_matrix`
    tension: T [N], shape (m,); colour: RGB (m, 3) [1]; slack: (m,) bool
    """

    links: dict[str, FloatArray]
    axes: dict[str, FloatArray]
    tendons: dict[str, FloatArray]
    tension: FloatArray
    colour: FloatArray
    slack: NDArray[np.bool_]


@dataclass(frozen=True)
class Playback:
    """What :meth:`RigViewer.play` loaded.

    n_frames: display frames; fps: display frame rate [1/s]; speed: playback speed
    factor [1]; n_objects: animated nodes; tension_origin: "trace", "plant state",
    "rest" or "none"; t_max: full-scale tension of the colour map [N]
    """

    n_frames: int
    fps: float
    speed: float
    n_objects: int
    tension_origin: str
    t_max: float


class RigViewer:
    """A rig in Meshcat (module docstring).

    rig: a built-in rig name, a URDF path or a loaded :class:`RigModel`
    params: the rig's parameter dataclass (for the tendons); default: the built-in rig
        of the same name, if any (a URDF of another robot is drawn without tendons)
    drive: its drive train; default ``params.drive_train()``
    style: tension colour/width map
    mode: "live" starts a Meshcat server, "offline" does not, "auto" is "offline" when
        ``WRISTDYN_NO_VIEWER`` is set and "live" otherwise
    zmq_url: connect to a running Meshcat server instead of starting one (live only)
    open_browser: open the viewer page in the default browser (live only)
    axis_length: length of the joint-axis arrows [m]; default 0.45 × the diagonal of
        the rig's bounding box at home
    """

    def __init__(
        self,
        rig: str | os.PathLike[str] | RigModel,
        *,
        params: Rig | None = None,
        drive: DriveTrain | None = None,
        style: TensionStyle | None = None,
        mode: Mode = "auto",
        zmq_url: str | None = None,
        open_browser: bool = False,
        axis_length: float | None = None,
    ) -> None:
        if mode not in ("auto", "live", "offline"):
            raise SpecError(f"viewer mode must be 'auto', 'live' or 'offline', got {mode!r}")
        self.rig = rig if isinstance(rig, RigModel) else load_rig(os.fspath(rig))
        if params is None and self.rig.name in RIGS:
            params = get_rig(self.rig.name)
        if drive is None and params is not None:
            drive = params.drive_train()
        self.params = params
        self.drive = drive
        self.style = style or TensionStyle()
        self._axis_length = axis_length
        if drive is not None and tuple(drive.coupling.joint_names) != tuple(self.rig.joint_names):
            raise SpecError(
                f"drive train joints {drive.coupling.joint_names} differ from rig "
                f"{self.rig.name!r} joints {self.rig.joint_names}"
            )
        self.paths: tuple[TendonPath, ...] = (
            tendon_paths(self.rig, params.description(), drive)
            if params is not None and drive is not None
            else ()
        )
        self.tendon_names = tuple(p.name for p in self.paths)
        self.visual = pin.buildGeomFromUrdf(
            self.rig.model, str(self.rig.urdf_path), pin.GeometryType.VISUAL
        )
        self.live = mode == "live" or (mode == "auto" and not no_viewer())
        self._vis: meshcat.Visualizer | None = (
            meshcat.Visualizer(zmq_url=zmq_url) if self.live else None
        )
        self.scene = Scene(self._vis)
        self._taut_uuid: dict[str, str] = {}
        self._rest = rest_tension(drive) if drive is not None else np.zeros(0)
        self.t_max = self.style.resolve_t_max(self._rest)
        self.playback: Playback | None = None
        self._build()
        self.show_pose(pin.neutral(self.rig.model))
        if self.live and open_browser:
            webbrowser.open(self.url or "", new=2)

    # ---- properties -------------------------------------------------------------------

    @property
    def url(self) -> str | None:
        """The viewer page of the live server, None offline."""
        return None if self._vis is None else str(self._vis.url())

    @property
    def visualizer(self) -> meshcat.Visualizer | None:
        """The live :class:`meshcat.Visualizer`, None offline."""
        return self._vis

    @property
    def link_names(self) -> tuple[str, ...]:
        """Links drawn, one node each under ``links/``."""
        return tuple(self._link_frames)

    def close(self) -> None:
        """Stop the Meshcat server this viewer started (if any)."""
        if self._vis is not None:
            proc = getattr(self._vis.window, "server_proc", None)
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)
            self._vis = None
            self.scene.live = None

    def __enter__(self) -> RigViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ---- scene ------------------------------------------------------------------------

    def _build(self) -> None:
        model = self.rig.model
        data = self.rig.data()
        q0 = pin.neutral(model)
        pin.framesForwardKinematics(model, data, q0)
        # the links: body frames of the URDF links, each with its visuals
        self._link_frames: dict[str, int] = {}
        for fid, f in enumerate(model.frames):
            if f.type == pin.FrameType.BODY:
                self._link_frames[f.name] = fid
        self._moving = tuple(
            n for n, fid in self._link_frames.items() if model.frames[fid].parentJoint != 0
        )
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for g in self.visual.geometryObjects:
            fr = model.frames[g.parentFrame]
            if fr.name not in self._link_frames:
                raise SpecError(f"{self.rig.name}: visual {g.name!r} is not on a link frame")
            in_link = fr.placement.inverse() * g.placement
            obj, M_geom, half = self._visual_object(g)
            self.scene.set_object(f"{ROOT}/links/{fr.name}/{g.name}", obj)
            self.scene.set_transform(f"{ROOT}/links/{fr.name}/{g.name}", _se3(in_link) @ M_geom)
            w = data.oMf[g.parentFrame] * in_link
            lo = np.minimum(lo, w.translation - half)
            hi = np.maximum(hi, w.translation + half)
        self.view_center = 0.5 * (lo + hi) if np.all(np.isfinite(lo)) else np.zeros(3)
        self.view_size = float(np.linalg.norm(hi - lo)) if np.all(np.isfinite(lo)) else 0.3
        for name, fid in self._link_frames.items():
            self.scene.set_transform(f"{ROOT}/links/{name}", _se3(data.oMf[fid]))
        self.axis_length = (
            float(self._axis_length) if self._axis_length is not None else 0.45 * self.view_size
        )
        # joint axes
        for jid in range(1, model.njoints):
            self._axis_arrow(model.names[jid], jid, _PALETTE[(jid - 1) % len(_PALETTE)])
        # AXIS_xyz
        self.axis_xyz: FloatArray | None = None
        if self.rig.kind == "spherical":
            origins, dirs = self.rig.joint_axes_world(q0)
            point, _ = axes_meeting_point(origins, dirs)
            self.axis_xyz = np.asarray(point, dtype=float)
            self.scene.set_object(
                f"{ROOT}/axis_xyz/point",
                mg.Mesh(
                    mg.Sphere(0.07 * self.axis_length),
                    mg.MeshLambertMaterial(color=_AXIS_XYZ_COLOUR, opacity=0.55),
                ),
            )
            self.scene.set_object(f"{ROOT}/axis_xyz/triad", mg.triad(0.3 * self.axis_length))
            self.scene.set_transform(f"{ROOT}/axis_xyz", _hom(np.eye(3), self.axis_xyz))
        # motor pulleys and tendons
        base_w = data.oMf
        for p in self.paths:
            mp = p.motor_pulley
            fid = model.getFrameId(mp.link)
            M = _se3(base_w[fid]) @ _hom(_rot_y_to(mp.axis), mp.center)
            self.scene.set_object(
                f"{ROOT}/motor_pulleys/{p.name}",
                mg.Mesh(
                    mg.Cylinder(mp.thickness, mp.radius),
                    mg.MeshLambertMaterial(color=_MOTOR_PULLEY_COLOUR),
                ),
            )
            self.scene.set_transform(f"{ROOT}/motor_pulleys/{p.name}", M)
            rod = mg.Mesh(
                mg.Cylinder(1.0, 0.5),
                mg.MeshLambertMaterial(color=rgb_to_int(self.style.zero_colour)),
            )
            self._taut_uuid[p.name] = rod.uuid
            base = f"{ROOT}/tendons/{p.name}"
            self.scene.set_object(f"{base}/taut", rod)
            self.scene.set_transform(
                f"{base}/taut", _hom(_rot_y_to([1.0, 0.0, 0.0]), [0.5, 0.0, 0.0])
            )
            self.scene.set_object(
                f"{base}/slack",
                mg.Mesh(
                    _dash_mesh(SLACK_DASHES),
                    mg.MeshLambertMaterial(color=rgb_to_int(self.style.slack_colour)),
                ),
            )
        # the rig shifted so that its centre sits where the camera orbits
        shift = _hom(np.eye(3), -self.view_center)
        self.scene.set_transform(ROOT, shift)
        self.scene.set_property("/Grid", "visible", False)
        self.scene.set_property("/Axes", "visible", False)
        self._floor(lo, hi)
        self.set_camera((1.0, -1.35, 0.75))

    def _floor(self, lo: FloatArray, hi: FloatArray, spacing: float = 0.04) -> None:
        """A square grid of lines on the plane z = 0 around the rig (spacing [m])."""
        half = 1.6 * max(float(np.max(np.abs(np.r_[lo[:2], hi[:2]]))), 0.05)
        n = int(np.ceil(half / spacing))
        ticks = np.arange(-n, n + 1) * spacing
        ext = n * spacing
        pts = []
        for t in ticks:
            pts += [(t, -ext, 0.0), (t, ext, 0.0), (-ext, t, 0.0), (ext, t, 0.0)]
        geom = mg.PointsGeometry(np.array(pts, dtype=np.float32).T)
        self.scene.set_object(
            f"{ROOT}/floor", mg.LineSegments(geom, mg.LineBasicMaterial(color=0x9AA4B0))
        )

    def _visual_object(self, g: pin.GeometryObject) -> tuple[Any, FloatArray, FloatArray]:
        """Meshcat object of a URDF visual, its intrinsic transform and its half extent [m]."""
        rgba = np.asarray(g.meshColor, dtype=float)
        mat = mg.MeshLambertMaterial(
            color=rgb_to_int((rgba[0], rgba[1], rgba[2])), opacity=float(rgba[3])
        )
        shape = type(g.geometry).__name__
        if shape == "Box":
            size = 2.0 * np.asarray(g.geometry.halfSide, dtype=float)
            return mg.Mesh(mg.Box(size.tolist()), mat), np.eye(4), size / 2
        if shape == "Cylinder":
            r, h = float(g.geometry.radius), 2.0 * float(g.geometry.halfLength)
            # the URDF's cylinder lies along z, Meshcat's along y
            M = _hom(_rot_y_to([0.0, 0.0, 1.0]), np.zeros(3))
            return mg.Mesh(mg.Cylinder(h, r), mat), M, np.array([r, r, max(r, h / 2)])
        if shape == "Sphere":
            r = float(g.geometry.radius)
            return mg.Mesh(mg.Sphere(r), mat), np.eye(4), np.full(3, r)
        raise SpecError(
            f"{self.rig.name}: visual {g.name!r} is a {shape}; the viewer draws boxes, "
            "cylinders and spheres"
        )

    def _axis_arrow(self, joint: str, jid: int, fallback: int) -> None:
        jm = self.rig.model.joints[jid]
        axis = _joint_axis(jm)
        colour = _AXIS_COLOURS.get(joint, fallback)
        L = self.axis_length
        head = 0.12 * L
        R = _rot_y_to(axis)
        mat = mg.MeshLambertMaterial(color=colour)
        base = f"{ROOT}/joint_axes/{joint}"
        self.scene.set_object(f"{base}/shaft", mg.Mesh(mg.Cylinder(L, 0.006 * L), mat))
        self.scene.set_transform(f"{base}/shaft", _hom(R, np.zeros(3)))
        cone = mg.Cylinder(head, radiusTop=0.0, radiusBottom=0.025 * L)
        self.scene.set_object(f"{base}/head", mg.Mesh(cone, mat))
        self.scene.set_transform(f"{base}/head", _hom(R, (L / 2 + head / 2) * axis))

    def set_camera(self, direction: Sequence[float], distance: float | None = None) -> None:
        """Look at the rig's centre from a direction.

        direction: world direction from the centre to the eye [1] (normalised here)
        distance: eye distance [m]; default 0.9 × the rig's bounding-box diagonal
        """
        d = np.asarray(direction, dtype=float)
        d = d / np.linalg.norm(d)
        eye = d * (distance if distance is not None else 0.9 * self.view_size)
        # the camera node is turned +90° about x (three.js y-up): world (x, y, z) is
        # local (x, z, −y)
        local = [float(eye[0]), float(eye[2]), float(-eye[1])]
        self.scene.set_property("/Cameras/default/rotated/<object>", "position", local)

    # ---- poses ------------------------------------------------------------------------

    def _check_q(self, q: ArrayLike | Mapping[str, float]) -> FloatArray:
        names = self.rig.joint_names
        if isinstance(q, Mapping):
            unknown = [k for k in q if k not in names]
            missing = [j for j in names if j not in q]
            if unknown or missing:
                raise SpecError(
                    f"pose names joints {sorted(q)}; rig {self.rig.name!r} has {list(names)}"
                )
            return np.array([float(q[j]) for j in names])
        arr = np.asarray(q, dtype=float).reshape(-1)
        if arr.shape[0] != len(names):
            raise SpecError(
                f"pose has {arr.shape[0]} joint angle(s); rig {self.rig.name!r} has "
                f"{len(names)} joints ({', '.join(names)})"
            )
        if not np.all(np.isfinite(arr)):
            raise SpecError(f"pose {arr.tolist()} rad is not finite")
        return arr

    def _tension_at(
        self, q: FloatArray, tension: ArrayLike | None, theta_m: ArrayLike | None
    ) -> FloatArray:
        m = len(self.paths)
        if tension is not None:
            t = np.asarray(tension, dtype=float).reshape(-1)
            if t.shape[0] != m:
                raise SpecError(
                    f"{t.shape[0]} tension(s) given; rig {self.rig.name!r} has {m} tendons "
                    f"({', '.join(self.tendon_names)})"
                )
            return t
        if theta_m is not None and self.drive is not None:
            th = np.asarray(theta_m, dtype=float).reshape(-1)
            if th.shape[0] != m:
                raise SpecError(f"{th.shape[0]} motor angle(s) given; the rig has {m} motors")
            e = self.drive.coupling.R @ q - self.drive.r_m * th - self.drive.e0
            return np.array(
                [float(law.tension(e[k], 0.0)) for k, law in enumerate(self.drive.tendons)]
            )
        return self._rest.copy()

    def pose_state(self, q: FloatArray, tension: FloatArray, t_max: float) -> PoseState:
        """Placements, colours and slack of every moving node at pose q [rad] with
        tensions T [N] (shape (m,)), colour map full scale t_max [N]."""
        model = self.rig.model
        data = self.rig.data()
        pin.framesForwardKinematics(model, data, q)
        links = {n: _se3(data.oMf[self._link_frames[n]]) for n in self._moving}
        axes = {model.names[j]: _se3(data.oMi[j]) for j in range(1, model.njoints)}
        tendons: dict[str, FloatArray] = {}
        if self.paths:
            starts, ends = segments(self.rig, self.paths, q)
            widths = self.style.width(tension, t_max)
            for k, p in enumerate(self.paths):
                tendons[p.name] = tendon_matrix(starts[k], ends[k], float(widths[k]))
        return PoseState(
            links,
            axes,
            tendons,
            tension,
            self.style.colour(tension, t_max).reshape(-1, 3),
            self.style.is_slack(tension).reshape(-1),
        )

    def show_pose(
        self,
        q: ArrayLike | Mapping[str, float],
        tension: ArrayLike | None = None,
        theta_m: ArrayLike | None = None,
    ) -> PoseState:
        """Draw the rig at a pose.

        q: joint angles [rad], in the rig's joint order or as {joint: angle}
        tension: tendon tensions T [N] in tendon order; default: from theta_m, else the
            rest tensions (pretension)
        theta_m: motor output angles [rad] in tendon order, giving T(R q − r_m θ_m − e0)
        Returns the drawn :class:`PoseState`.
        """
        qv = self._check_q(q)
        t = self._tension_at(qv, tension, theta_m)
        state = self.pose_state(qv, t, self.style.resolve_t_max(self._rest, t) if t.size else 1.0)
        self._send_state(state)
        return state

    def _send_state(self, s: PoseState) -> None:
        for n, M in s.links.items():
            self.scene.set_transform(f"{ROOT}/links/{n}", M)
        for j, M in s.axes.items():
            self.scene.set_transform(f"{ROOT}/joint_axes/{j}", M)
        for k, name in enumerate(self.tendon_names):
            base = f"{ROOT}/tendons/{name}"
            self.scene.set_transform(base, s.tendons[name])
            rgba = [float(c) for c in s.colour[k]] + [1.0]
            self.scene.set_property(f"{base}/taut", "color", rgba)
            self.scene.set_property(f"{base}/taut", "visible", not bool(s.slack[k]))
            self.scene.set_property(f"{base}/slack", "visible", bool(s.slack[k]))

    # ---- traces -----------------------------------------------------------------------

    def animated_objects(self) -> tuple[anim.ObjectTracks, ...]:
        """The nodes an animation moves and the types of their tracks."""
        pq = ("vector3", "quaternion")
        objs = [anim.ObjectTracks(f"{ROOT}/links/{n}", pq) for n in self._moving]
        objs += [
            anim.ObjectTracks(f"{ROOT}/joint_axes/{self.rig.model.names[j]}", pq)
            for j in range(1, self.rig.model.njoints)
        ]
        objs += [
            anim.ObjectTracks(
                f"{ROOT}/tendons/{t}", ("vector3", "quaternion", "vector3", "color", "bool", "bool")
            )
            for t in self.tendon_names
        ]
        return tuple(objs)

    def estimate_html_bytes(self, frames: int | None = None) -> int:
        """Estimated size of the static page [B]: the viewer script, the scene's
        commands, and an animation of ``frames`` frames (default: the one loaded)."""
        if frames is None:
            frames = self.playback.n_frames if self.playback is not None else 0
        est = page.script_size() + page.PAGE_OVERHEAD
        loaded = self._animation_blob()  # replaced by the estimate below
        for b in self.scene.packed_commands():
            if b is not loaded:
                est += 4 * ((len(b) + 2) // 3) + page.PER_COMMAND_OVERHEAD
        if frames > 0:
            est += anim.animation_bytes(frames, self.animated_objects())
        return int(est)

    def _animation_blob(self) -> bytes | None:
        node = self.scene.node(ANIMATION_PATH)
        return None if node is None else node.animation

    def check_static_export(self, frames: int, max_bytes: int = MAX_HTML_BYTES) -> int:
        """Raise :class:`TraceError` if a static page of ``frames`` frames would exceed
        ``max_bytes`` [B]; returns the estimate [B]."""
        est = self.estimate_html_bytes(frames)
        if est > max_bytes:
            n_obj = len(self.animated_objects())
            raise TraceError(
                f"static export refused: {frames} frames × {n_obj} animated objects would "
                f"make a page of about {est / 1e6:.1f} MB, above the limit of "
                f"{max_bytes / 1e6:.1f} MB; lower the frame rate, slice the trace or raise "
                "the limit"
            )
        return est

    def play(
        self,
        trace: Trace,
        speed: float = 1.0,
        fps: float = DEFAULT_FPS,
        repetitions: int = 1,
        max_bytes: int | None = None,
    ) -> Playback:
        """Load a trace as an animation (and start it in a live viewer).

        trace: joint angles (and tensions or motor angles) over time
            (:mod:`wristdyn.viewer.playback`)
        speed: playback speed factor [1] (2 plays twice as fast)
        fps: display frame rate [1/s]; the trace is resampled at it
        repetitions: times the animation plays
        max_bytes: refuse (before loading anything) an animation whose static page
            would exceed this [B]; None for no limit
        Raises :class:`TraceError` when the trace's joints or tendons do not match the
        rig's, or the animation is too large; the scene is then left unchanged.
        """
        if not (np.isfinite(speed) and speed > 0):
            raise SpecError(f"playback speed must be > 0, got {speed!r}")
        if not (np.isfinite(fps) and fps > 0):
            raise SpecError(f"display frame rate must be > 0 frames/s, got {fps!r}")
        q = joint_angles(trace, self.rig.joint_names)
        if self.drive is not None and self.paths:
            src = tendon_tensions(trace, self.drive, q)
            origin, T = src.origin, src.tension
        else:
            origin, T = "none", np.zeros((len(trace), 0))
        nf = n_frames(trace.duration, fps)
        if max_bytes is not None:
            self.check_static_export(nf, max_bytes)
        at = frame_times(trace, fps)
        time_s = np.asarray(trace.time, dtype=float)
        qf = resample(time_s, q, at)
        Tf = resample(time_s, T, at) if T.shape[1] else np.zeros((nf, 0))
        t_max = self.style.resolve_t_max(self._rest, Tf) if Tf.shape[1] else 1.0
        states = [self.pose_state(qf[k], Tf[k], t_max) for k in range(nf)]
        a = self._animation(states, fps * speed)
        self._send_state(states[0])
        self.scene.set_animation(a, play=True, repetitions=int(repetitions))
        self.t_max = t_max
        self.playback = Playback(
            nf, float(fps), float(speed), len(self.animated_objects()), origin, t_max
        )
        return self.playback

    def _animation(self, states: Sequence[PoseState], clip_fps: float) -> Any:
        a = anim.new_animation(clip_fps)

        def pos(M: FloatArray) -> list[float]:
            return [float(x) for x in M[:3, 3]]

        for n in self._moving:
            path = f"{ROOT}/links/{n}"
            anim.add_track(a, path, "position", "vector3", [pos(s.links[n]) for s in states])
            anim.add_track(
                a,
                path,
                "quaternion",
                "quaternion",
                [_quat_xyzw(s.links[n][:3, :3]) for s in states],
            )
        for j in range(1, self.rig.model.njoints):
            jn = self.rig.model.names[j]
            path = f"{ROOT}/joint_axes/{jn}"
            anim.add_track(a, path, "position", "vector3", [pos(s.axes[jn]) for s in states])
            anim.add_track(
                a,
                path,
                "quaternion",
                "quaternion",
                [_quat_xyzw(s.axes[jn][:3, :3]) for s in states],
            )
        for k, t in enumerate(self.tendon_names):
            path = f"{ROOT}/tendons/{t}"
            Ms = [s.tendons[t] for s in states]
            scales = [np.linalg.norm(M[:3, :3], axis=0) for M in Ms]
            rots = [M[:3, :3] / sc for M, sc in zip(Ms, scales, strict=True)]
            anim.add_track(a, path, "position", "vector3", [pos(M) for M in Ms])
            anim.add_track(a, path, "quaternion", "quaternion", [_quat_xyzw(R) for R in rots])
            anim.add_track(a, path, "scale", "vector3", [[float(x) for x in sc] for sc in scales])
            anim.add_track(
                a,
                path,
                f"{self._taut_uuid[t]}.material.color",
                "color",
                [[float(c) for c in s.colour[k]] for s in states],
                whole_name=True,
            )
            anim.add_track(
                a,
                path,
                "taut.visible",
                "bool",
                [not bool(s.slack[k]) for s in states],
                whole_name=True,
            )
            anim.add_track(
                a,
                path,
                "slack.visible",
                "bool",
                [bool(s.slack[k]) for s in states],
                whole_name=True,
            )
        return a

    # ---- export -----------------------------------------------------------------------

    def static_html(self) -> str:
        """The scene (and its animation) as one self-contained HTML page: from the live
        server (Meshcat's ``static_html()``) or, offline, from the recorded scene."""
        if self._vis is not None:
            return str(self._vis.static_html())
        return "".join(
            page.page_chunks(f"wristdyn: {self.rig.name}", self.scene.encoded_commands())
        )

    def save_html(self, path: str | os.PathLike[str], max_bytes: int = MAX_HTML_BYTES) -> Path:
        """Write the static page atomically (:func:`wristdyn.viewer.page.write_atomic`).

        path: the .html file; max_bytes: refuse a page estimated above this [B]
        Raises :class:`TraceError` (nothing written) when the estimate exceeds max_bytes.
        """
        self.check_static_export(self.playback.n_frames if self.playback else 0, max_bytes)
        if self._vis is not None:
            chunks: Any = [str(self._vis.static_html())]
        else:
            chunks = page.page_chunks(f"wristdyn: {self.rig.name}", self.scene.encoded_commands())
        return page.write_atomic(path, chunks)
