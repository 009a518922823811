"""The same rig in MuJoCo, built from the same URDF file, for cross-checking Pinocchio.

>>> rig = load_rig("spherical_wrist_3dof")
>>> mj = load_mujoco(rig, limits=False, integrator="rk4", timestep=1e-4)
>>> mj.forward(q, v, tau)          # v̇ [rad/s²], q/v/tau in Pinocchio's order

MuJoCo solves the same rigid-body equation as Pinocchio,

    M(q) v̇ + b(q, v) = τ,   b = C(q, v) v + g(q)   (MuJoCo's ``qfrc_bias``),

so with zero joint damping, armature, friction loss and stiffness (forced here, whatever
the URDF says) and without active constraints the two must agree to rounding.

How MuJoCo reads these URDFs (checked with mujoco 4.0.1):

- the custom ``<wristdyn kind=.../>`` element is ignored without a message;
- visuals are discarded (``discardvisual``) and the URDFs have no collision elements, so
  the model has no geoms and no contacts;
- the static base link is fused into the world body (``fusestatic``); it does not move and
  carries no weight in the joint dynamics, as in Pinocchio (where it is the universe);
- URDF joint limits are enforced; ``limits=False`` sets ``mjDSBL_LIMIT``;
- inertias: ``inertiafromgeom`` is forced to "false" and ``balanceinertia`` off, and
  :func:`load_mujoco` verifies mass, centre of mass and inertia of every moving body against
  Pinocchio's before returning (MuJoCo stores principal moments and a rotation; the
  rotation is undone for the comparison).

The module imports mujoco lazily: it is a test extra, not a dependency of wristdyn.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wristdyn.exceptions import ParameterError, URDFError, WristdynError

if TYPE_CHECKING:  # pragma: no cover
    from wristdyn.model import RigModel

#: integrator names accepted by :func:`load_mujoco` → MuJoCo ``mjtIntegrator`` member
INTEGRATORS = {
    "euler": "mjINT_EULER",
    "rk4": "mjINT_RK4",
    "implicit": "mjINT_IMPLICIT",
    "implicitfast": "mjINT_IMPLICITFAST",
}
#: relative tolerance of the per-body mass/inertia check against Pinocchio
INERTIA_RTOL = 1e-9


class MujocoMissingError(WristdynError, ImportError):
    """MuJoCo is not installed (it is a test extra: ``pip install -e ".[test]"``)."""


def _mujoco() -> ModuleType:
    """Import mujoco or raise :class:`MujocoMissingError` saying how to get it."""
    try:
        return importlib.import_module("mujoco")
    except ImportError as exc:
        raise MujocoMissingError(
            f"wristdyn.mujoco_model needs the 'mujoco' package, which is not importable "
            f"({exc}); it is a test extra: pip install -e '.[test]' or pip install mujoco"
        ) from None


# --------------------------------------------------------------------------------------
# Helpers on a raw (MjModel, MjData) pair, in MuJoCo's own qpos/qvel order
# --------------------------------------------------------------------------------------


def mass_matrix(m: Any, d: Any, q: ArrayLike) -> NDArray[np.float64]:
    """Dense joint-space mass matrix from MuJoCo, in MuJoCo's dof order.

    m, d: MjModel and MjData (d is overwritten)
    q: joint positions ``qpos`` [rad], shape (nq,)
    Returns M(q) [kg m²], shape (nv, nv) (includes armature, zero in :func:`load_mujoco`).
    mujoco ≥ 4 ``mj_fullM(m, d, dst)`` reads the sparse ``qM`` from the data object.
    """
    mj = _mujoco()
    d.qpos[:] = q
    mj.mj_fwdPosition(m, d)
    out = np.zeros((m.nv, m.nv))
    mj.mj_fullM(m, d, out)
    return out


def bias(m: Any, d: Any, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
    """Bias forces b(q, v) = C(q, v) v + g(q) [N m] (MuJoCo's ``qfrc_bias``), dof order.

    m, d: MjModel and MjData (d is overwritten)
    q: joint positions [rad], shape (nq,); v: joint velocities [rad/s], shape (nv,)
    """
    mj = _mujoco()
    d.qpos[:] = q
    d.qvel[:] = v
    mj.mj_fwdPosition(m, d)
    mj.mj_fwdVelocity(m, d)
    return np.array(d.qfrc_bias, dtype=float)


def forward(m: Any, d: Any, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]:
    """Forward dynamics v̇ = M⁻¹ (τ + passive − b + constraint) [rad/s²] by ``mj_forward``.

    m, d: MjModel and MjData (d is overwritten; no actuators, ``ctrl`` unused)
    q [rad], v [rad/s]: state in qpos/qvel order; tau: generalized force [N m] applied as
    ``qfrc_applied``, shape (nv,)
    """
    mj = _mujoco()
    d.qpos[:] = q
    d.qvel[:] = v
    d.qfrc_applied[:] = tau
    mj.mj_forward(m, d)
    return np.array(d.qacc, dtype=float)


# --------------------------------------------------------------------------------------
# The rig in MuJoCo, addressed in Pinocchio's order
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class MujocoRig:
    """A rig's MuJoCo model and data, with the joint map to Pinocchio's order.

    model: MjModel compiled from the rig's URDF
    data: MjData work buffers (overwritten by every call)
    joint_names: moving joints in Pinocchio's order (the order of q)
    qpos_adr: ``qpos_adr[i]`` is MuJoCo's qpos address of Pinocchio coordinate i
    dof_adr: ``dof_adr[i]`` is MuJoCo's dof (qvel) address of Pinocchio velocity i
    """

    model: Any
    data: Any
    joint_names: tuple[str, ...]
    qpos_adr: NDArray[np.intp]
    dof_adr: NDArray[np.intp]

    @property
    def nv(self) -> int:
        """Number of joints."""
        return len(self.joint_names)

    def to_mujoco_q(self, q: ArrayLike) -> NDArray[np.float64]:
        """Pinocchio-ordered positions [rad] → MuJoCo qpos [rad]."""
        out = np.zeros(self.model.nq)
        out[self.qpos_adr] = np.asarray(q, dtype=float)
        return out

    def to_mujoco_v(self, v: ArrayLike) -> NDArray[np.float64]:
        """Pinocchio-ordered velocities (or forces) → MuJoCo dof order (same units)."""
        out = np.zeros(self.model.nv)
        out[self.dof_adr] = np.asarray(v, dtype=float)
        return out

    def from_mujoco_v(self, v_mj: ArrayLike) -> NDArray[np.float64]:
        """MuJoCo dof-ordered vector → Pinocchio order (same units)."""
        return np.asarray(v_mj, dtype=float)[self.dof_adr].copy()

    def from_mujoco_q(self, q_mj: ArrayLike) -> NDArray[np.float64]:
        """MuJoCo qpos [rad] → Pinocchio-ordered positions [rad]."""
        return np.asarray(q_mj, dtype=float)[self.qpos_adr].copy()

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """M(q) [kg m²], shape (n, n), rows/columns in Pinocchio's order. q: [rad]."""
        full = mass_matrix(self.model, self.data, self.to_mujoco_q(q))
        return full[np.ix_(self.dof_adr, self.dof_adr)]

    def bias(self, q: ArrayLike, v: ArrayLike) -> NDArray[np.float64]:
        """b(q, v) = C v + g [N m] in Pinocchio's order. q: [rad], v: [rad/s]."""
        b = bias(self.model, self.data, self.to_mujoco_q(q), self.to_mujoco_v(v))
        return self.from_mujoco_v(b)

    def forward(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]:
        """v̇ [rad/s²] in Pinocchio's order. q: [rad], v: [rad/s], tau: joint torque [N m]."""
        a = forward(
            self.model, self.data, self.to_mujoco_q(q), self.to_mujoco_v(v), self.to_mujoco_v(tau)
        )
        return self.from_mujoco_v(a)

    def simulate(
        self, q0: ArrayLike, v0: ArrayLike, duration: float, tau: ArrayLike | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Step MuJoCo's integrator from (q0 [rad], v0 [rad/s]) for ``duration`` [s].

        tau: constant joint torque [N m] (default zero). The step is the model's timestep
        (``load_mujoco(timestep=...)``); the number of steps is round(duration / timestep).
        Returns (t [s], shape (N+1,); q [rad], shape (N+1, n); v [rad/s], shape (N+1, n)),
        in Pinocchio's joint order.
        """
        mj = _mujoco()
        m, d = self.model, self.data
        dt = float(m.opt.timestep)
        n_steps = round(float(duration) / dt)
        mj.mj_resetData(m, d)
        d.qpos[:] = self.to_mujoco_q(q0)
        d.qvel[:] = self.to_mujoco_v(v0)
        d.qfrc_applied[:] = self.to_mujoco_v(np.zeros(self.nv) if tau is None else tau)
        qs = np.empty((n_steps + 1, self.nv))
        vs = np.empty((n_steps + 1, self.nv))
        qs[0], vs[0] = self.from_mujoco_q(d.qpos), self.from_mujoco_v(d.qvel)
        for k in range(1, n_steps + 1):
            mj.mj_step(m, d)
            qs[k] = d.qpos[self.qpos_adr]
            vs[k] = d.qvel[self.dof_adr]
        return np.arange(n_steps + 1, dtype=np.float64) * dt, qs, vs


def urdf_spec(rig: RigModel, *, integrator: str, timestep: float, limits: bool) -> Any:
    """A MuJoCo ``MjSpec`` of the rig's URDF with the URDF's inertias kept as written.

    rig: a loaded rig; integrator: one of :data:`INTEGRATORS`; timestep: step [s], > 0;
    limits: False sets ``mjDSBL_LIMIT``. Gravity is the Pinocchio model's [m/s²]; inertias
    are neither derived from geometry nor balanced nor bounded. Raises
    :class:`ParameterError` for a bad option and :class:`URDFError` if MuJoCo cannot
    parse the file.
    """
    mj = _mujoco()
    if integrator not in INTEGRATORS:
        raise ParameterError(
            f"integrator={integrator!r} is not known; choose one of {sorted(INTEGRATORS)}"
        )
    if not (np.isfinite(timestep) and timestep > 0):
        raise ParameterError(f"timestep={timestep!r} s must be positive and finite")
    path = str(rig.urdf_path)
    try:
        spec = mj.MjSpec.from_file(path)
    except ValueError as exc:
        raise URDFError(f"{path}: MuJoCo cannot parse the URDF ({exc})") from None
    spec.compiler.inertiafromgeom = mj.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.balanceinertia = False
    spec.compiler.boundmass = 0.0
    spec.compiler.boundinertia = 0.0
    spec.option.gravity = np.asarray(rig.model.gravity.linear, dtype=float).copy()
    spec.option.integrator = getattr(mj.mjtIntegrator, INTEGRATORS[integrator])
    spec.option.timestep = float(timestep)
    if not limits:
        spec.option.disableflags |= int(mj.mjtDisableBit.mjDSBL_LIMIT)
    return spec


def load_mujoco(
    rig: RigModel,
    *,
    limits: bool = True,
    integrator: str = "rk4",
    timestep: float = 1e-3,
) -> MujocoRig:
    """Build the MuJoCo model of a rig from the same URDF file Pinocchio read.

    rig: a loaded rig (:func:`wristdyn.model.load_rig`)
    limits: enforce the URDF joint limits; False sets ``mjDSBL_LIMIT`` (free motion)
    integrator: "euler", "rk4", "implicit" or "implicitfast" (used by ``mj_step``)
    timestep: integrator step [s]

    Gravity is set to the Pinocchio model's [m/s²]; joint damping, armature, friction loss
    and stiffness are set to zero. Raises :class:`URDFError` if MuJoCo cannot compile the
    file, has a joint Pinocchio lacks (or the reverse), a joint that is not one-dof, or a
    moving body whose mass, centre of mass or inertia differs from Pinocchio's by more than
    :data:`INERTIA_RTOL` relative; :class:`ParameterError` for a bad option;
    :class:`MujocoMissingError` without mujoco.
    """
    mj = _mujoco()
    spec = urdf_spec(rig, integrator=integrator, timestep=timestep, limits=limits)
    path = str(rig.urdf_path)
    for joint in spec.joints:
        # mujoco 4 holds damping and stiffness as polynomial coefficients (arrays), 3.x as
        # scalars: zero whichever shape the attribute has
        for attr in ("damping", "armature", "frictionloss", "stiffness", "springdamper"):
            if hasattr(joint, attr):
                old = np.asarray(getattr(joint, attr), dtype=float)
                setattr(joint, attr, 0.0 if old.ndim == 0 else np.zeros_like(old))
    try:
        model = spec.compile()
    except ValueError as exc:
        raise URDFError(f"{path}: MuJoCo cannot compile the URDF ({exc})") from None
    data = mj.MjData(model)

    qpos_adr, dof_adr = _joint_map(mj, model, rig, path)
    mjrig = MujocoRig(model, data, rig.joint_names, qpos_adr, dof_adr)
    _check_inertias(mj, mjrig, rig, path)
    return mjrig


def _joint_map(
    mj: ModuleType, model: Any, rig: RigModel, path: str
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """qpos and dof address in MuJoCo of each Pinocchio coordinate, matched by joint name."""
    mj_names = {model.joint(j).name: j for j in range(model.njnt)}
    if set(mj_names) != set(rig.joint_names):
        raise URDFError(
            f"{path}: MuJoCo joints {sorted(mj_names)} differ from Pinocchio's "
            f"{list(rig.joint_names)}"
        )
    one_dof = {int(mj.mjtJoint.mjJNT_HINGE), int(mj.mjtJoint.mjJNT_SLIDE)}
    qpos_adr = np.empty(rig.nq, dtype=np.intp)
    dof_adr = np.empty(rig.nq, dtype=np.intp)
    pm = rig.model
    if pm.nq != pm.nv:
        raise URDFError(f"{path}: Pinocchio nq={pm.nq} != nv={pm.nv}; only one-dof joints")
    for name in rig.joint_names:
        j = mj_names[name]
        if int(model.jnt_type[j]) not in one_dof:
            raise URDFError(f"{path}: joint {name!r} is not one-dof in MuJoCo")
        jid = pm.getJointId(name)
        iq = pm.joints[jid].idx_q
        qpos_adr[iq] = model.jnt_qposadr[j]
        dof_adr[pm.joints[jid].idx_v] = model.jnt_dofadr[j]
    return qpos_adr, dof_adr


def _quat_to_rot(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrix of a unit quaternion (w, x, y, z), MuJoCo's convention."""
    w, x, y, z = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def body_inertia(model: Any, body: int) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
    """A MuJoCo body's (mass [kg], centre of mass [m], rotational inertia at the centre of
    mass [kg m²] (3, 3)) in the body frame: I = R diag(body_inertia) Rᵀ with R = R(iquat)."""
    rot = _quat_to_rot(model.body_iquat[body])
    inertia = rot @ np.diag(model.body_inertia[body]) @ rot.T
    return float(model.body_mass[body]), np.array(model.body_ipos[body]), inertia


def _check_inertias(mj: ModuleType, mjrig: MujocoRig, rig: RigModel, path: str) -> None:
    """Raise URDFError unless every moving body's inertial matches Pinocchio's.

    The body of a MuJoCo joint sits in the URDF child-link frame, which is also Pinocchio's
    joint frame (the rigs have no fixed joints below the base), so the two inertials are
    compared in the same frame.
    """
    model = mjrig.model
    for name in rig.joint_names:
        j = mj.mj_name2id(model, mj.mjtObj.mjOBJ_JOINT, name)
        body = int(model.jnt_bodyid[j])
        mass, com, inertia = body_inertia(model, body)
        pin_in = rig.model.inertias[rig.model.getJointId(name)]
        # (what, MuJoCo's, Pinocchio's, floor of the scale for a zero quantity)
        checks = (
            ("mass [kg]", mass, float(pin_in.mass), 1e-9),
            ("centre of mass [m]", com, np.asarray(pin_in.lever), 1e-6),
            ("inertia [kg m²]", inertia, np.asarray(pin_in.inertia), 1e-12),
        )
        for what, got, want, floor in checks:
            err = float(np.max(np.abs(np.asarray(got) - want)))
            scale = float(np.max(np.abs(want)))
            if err > INERTIA_RTOL * max(scale, floor):
                raise URDFError(
                    f"{path}: body {model.body(body).name!r} (joint {name!r}) {what} differs "
                    f"between MuJoCo ({np.round(got, 12).tolist()}) and Pinocchio "
                    f"({np.round(want, 12).tolist()}) by {err:.3g} "
                    f"(relative tolerance {INERTIA_RTOL})"
                )
