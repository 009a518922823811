"""Load a rig by name or URDF path: the Pinocchio model and the CasADi terms, one file.

>>> rig = load_rig("spherical_wrist_3dof")
>>> rig.model.nq, rig.joint_names
(3, ('Y', 'Z', 'X'))
>>> M = rig.casadi.mass_matrix(np.zeros(3))

Both come from the same URDF, validated first (:mod:`wristdyn.urdf_check`).
"""

from __future__ import annotations

import contextlib
import functools
import io
import os
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from wristdyn.exceptions import URDFError
from wristdyn.rigid_body import RigidBodyTerms, rigid_body_terms
from wristdyn.rigs import RIGS, get_rig
from wristdyn.urdf_check import axes_meeting_point, check_urdf

#: folder of the committed URDFs (next to the package in a checkout)
URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"
#: gravity in the world frame [m/s²] (Pinocchio's and MuJoCo's default)
GRAVITY = np.array([0.0, 0.0, -9.81])
#: largest distance [m] between the revolute axes of a spherical rig and their meeting point
SPHERICAL_TOL = 1e-9


def urdf_path(name: str) -> Path:
    """Path of a built-in rig's committed URDF. name: rig name (see ``wristdyn.rigs.RIGS``)."""
    get_rig(name)  # raises with the known names
    return URDF_DIR / f"{name}.urdf"


@contextlib.contextmanager
def _captured_stderr() -> Iterator[io.StringIO]:
    """Capture C-level stderr (urdfdom prints its parse errors there, not in the exception)."""
    buf = io.StringIO()
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, io.UnsupportedOperation):
        yield buf
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), fd)
        try:
            yield buf
        finally:
            sys.stderr.flush()
            os.dup2(saved, fd)
            os.close(saved)
            tmp.seek(0)
            buf.write(tmp.read().decode(errors="replace"))


@dataclass(frozen=True, eq=False)
class RigModel:
    """A loaded rig: its URDF, the Pinocchio model and the CasADi rigid-body terms.

    name: robot name
    urdf_path: the URDF file both models were built from
    kind: "serial" or "spherical"
    model: Pinocchio model (fixed base, gravity (0, 0, −9.81) m/s²)
    joint_names: moving joints in the order of q
    """

    name: str
    urdf_path: Path
    kind: str
    model: pin.Model
    joint_names: tuple[str, ...]
    _cache: dict[str, object] = field(default_factory=dict, repr=False)

    @property
    def nq(self) -> int:
        """Number of joint coordinates."""
        return int(self.model.nq)

    def data(self) -> pin.Data:
        """A fresh Pinocchio Data (work buffers) for this model."""
        return self.model.createData()

    @property
    def casadi(self) -> RigidBodyTerms:
        """The CasADi terms M(q), b(q, v), g(q), forward and inverse dynamics (built once)."""
        if "casadi" not in self._cache:
            text = self.urdf_path.read_text(encoding="utf-8")
            self._cache["casadi"] = rigid_body_terms(
                text, self.joint_names, np.asarray(self.model.gravity.linear)
            )
        terms = self._cache["casadi"]
        assert isinstance(terms, RigidBodyTerms)
        return terms

    @property
    def lower(self) -> NDArray[np.float64]:
        """Lower joint limits [rad]."""
        return np.asarray(self.model.lowerPositionLimit, dtype=float).copy()

    @property
    def upper(self) -> NDArray[np.float64]:
        """Upper joint limits [rad]."""
        return np.asarray(self.model.upperPositionLimit, dtype=float).copy()

    def joint_axes_world(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """Each moving joint's axis line in the world at pose q [rad].

        Returns (origins [m], directions), each shape (n, 3).
        """
        data = self.data()
        pin.forwardKinematics(self.model, data, np.asarray(q, dtype=float))
        origins, dirs = [], []
        for jid in range(1, self.model.njoints):
            placement = data.oMi[jid]
            jm = self.model.joints[jid]
            axis = _joint_axis(jm)
            origins.append(np.array(placement.translation))
            dirs.append(np.array(placement.rotation) @ axis)
        return np.array(origins), np.array(dirs)


def _joint_axis(jm: pin.JointModel) -> NDArray[np.float64]:
    short = jm.shortname()
    for suffix, ax in (("RX", (1, 0, 0)), ("RY", (0, 1, 0)), ("RZ", (0, 0, 1))):
        if short.endswith(suffix):
            return np.array(ax, dtype=float)
    if hasattr(jm, "axis"):
        return np.asarray(jm.axis, dtype=float)
    raise URDFError(f"joint model {short} has no single axis")  # pragma: no cover


def _build_pinocchio(path: Path) -> pin.Model:
    with _captured_stderr() as err:
        try:
            model = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as exc:
            raise URDFError(
                f"{path}: Pinocchio cannot build a model ({exc}; {err.getvalue().strip()})"
            ) from None
    model.gravity.linear = GRAVITY.copy()
    return model


@functools.lru_cache(maxsize=16)
def _load_cached(path: Path, mtime_ns: int) -> RigModel:
    summary = check_urdf(path)
    model = _build_pinocchio(path)
    names = tuple(model.names[i] for i in range(1, model.njoints))
    if set(names) != set(summary.moving_joints):
        raise URDFError(  # pragma: no cover - both parse the same file
            f"{path}: Pinocchio joints {names} differ from the URDF's {summary.moving_joints}"
        )
    rig = RigModel(summary.robot, path, summary.kind, model, names)
    if summary.kind == "spherical":
        _check_spherical(rig)
    return rig


def _check_spherical(rig: RigModel, n_poses: int = 16, seed: int = 0) -> None:
    """Raise URDFError unless every revolute axis passes through one point in every pose."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(rig.lower), rig.lower, -np.pi)
    hi = np.where(np.isfinite(rig.upper), rig.upper, np.pi)
    poses = [np.zeros(rig.nq), *(rng.uniform(lo, hi) for _ in range(n_poses))]
    for q in poses:
        origins, dirs = rig.joint_axes_world(q)
        point, dist = axes_meeting_point(origins, dirs)
        if dist > SPHERICAL_TOL:
            raise URDFError(
                f"{rig.urdf_path}: declared spherical, but at q = {np.round(q, 4).tolist()} rad "
                f"the joint axes {list(rig.joint_names)} miss their common point "
                f"{np.round(point, 6).tolist()} m by {dist:.3g} m (tolerance {SPHERICAL_TOL} m)"
            )


def load_rig(name_or_path: str | Path) -> RigModel:
    """Load a rig by built-in name or by URDF path.

    name_or_path: a name in ``wristdyn.rigs.RIGS`` ("tendon_rig_1dof",
        "spherical_wrist_3dof") or the path of a URDF file
    Raises :class:`UnknownNameError` for an unknown name (listing the known ones) and
    :class:`URDFError` for a missing, unreadable or invalid file.
    """
    s = str(name_or_path)
    if s in RIGS:
        path = urdf_path(s)
    elif s.endswith(".urdf") or os.sep in s or Path(s).exists():
        path = Path(s)
    else:
        get_rig(s)  # raises UnknownNameError listing the rigs
        raise AssertionError  # pragma: no cover
    path = path.resolve()
    if not path.exists():
        raise URDFError(f"{path}: no such file")
    return _load_cached(path, path.stat().st_mtime_ns)
