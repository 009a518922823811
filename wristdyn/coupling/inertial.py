"""Inertial cross-coupling of a rig from Pinocchio's rigid-body dynamics (thesis 5.5).

The joint-space equations of the links, M(q) q̈ + C(q, q̇) q̇ + g(q) = τ, couple the
joints through the off-diagonal entries of M (acceleration coupling, thesis fig. 5.5.1)
and through the velocity products C(q, q̇) q̇ (centrifugal and Coriolis torques). Matrices
returned here have rows = the responding joint j and columns = the moved joint i.

* Normalised mass coupling, N_ji = M_ji / √(M_jj M_ii) [1]: the cosine of the angle
  between joints i and j in the kinetic-energy metric; 0 decoupled, ±1 rigidly tied.
* Joint j free (zero torque), joint i driven alone by a torque: q̈ = M⁻¹ e_i τ_i, so
  joint j accelerates by A_ji = (M⁻¹)_ji / (M⁻¹)_ii per unit acceleration of joint i
  [rad/s² per rad/s²]. (By the Schur complement this equals −M_oo⁻¹ M_oi for joint i's
  motion imposed and all other joints free.) Starting at rest and for small motions it
  is also the deg/deg position coupling of an unactuated joint.
* Joint j servoed (held, q̈_j = 0) while joint i accelerates alone: the servo of j must
  supply the reaction torque τ_j = M_ji q̈_i [N m], i.e. M_ji [N m per rad/s²].
* Velocity products: with ``rnea(q, v, 0) − g(q) = C(q, v) v``, the centrifugal torque on
  joint j from joint i turning alone at speed w_i is Γ_jii w_i² [N m], and the worst
  velocity-product torque on j for speeds |v_k| ≤ w_k is taken over v_k ∈ {−w_k, 0, w_k}.

With the drive attached, every joint also carries the inertia of its motors reflected
through the tendons: for rigid tendons θ_m = r_m⁻¹ R q, so the motors' kinetic energy
½ θ̇_mᵀ J_out θ̇_m adds M_drive = Rᵀ diag(J_out / r_m²) R [kg m²] (:func:`drive_inertia`).
Its off-diagonal entries come from the idlers (the transmission coupling seen as
inertia); its diagonal dwarfs the links' on geared rigs.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from wristdyn.coupling.workspace import WorkspaceGrid
from wristdyn.drivetrain import DriveTrain
from wristdyn.exceptions import ParameterError

FloatArray = NDArray[np.float64]


# ------------------------------------------------------------------ pointwise algebra


def mass_matrix(model: pin.Model, data: pin.Data, q: ArrayLike) -> FloatArray:
    """Joint-space mass matrix M(q) [kg m²] from Pinocchio's CRBA, symmetrised.

    model, data: Pinocchio model and its work buffers
    q: joint angles [rad], shape (n,)
    """
    M = np.array(pin.crba(model, data, np.asarray(q, dtype=float)), dtype=float)
    return np.triu(M) + np.triu(M, 1).T


def normalized_coupling(M: ArrayLike) -> FloatArray:
    """N_ji = M_ji / √(M_jj M_ii) [1], shape (n, n), ones on the diagonal.

    M: symmetric positive definite mass matrix [kg m²], shape (n, n)
    """
    Ma = np.asarray(M, dtype=float)
    d = np.sqrt(np.diag(Ma))
    return np.asarray(Ma / np.outer(d, d), dtype=float)


def free_acceleration_coupling(M: ArrayLike) -> FloatArray:
    """A_ji = (M⁻¹)_ji / (M⁻¹)_ii [rad/s² per rad/s²]: joint j free, joint i driven.

    M: symmetric positive definite mass matrix [kg m²], shape (n, n)
    Returns A, shape (n, n), A_ii = 1.
    """
    Minv = np.linalg.inv(np.asarray(M, dtype=float))
    return np.asarray(Minv / np.diag(Minv)[None, :], dtype=float)


def held_reaction(M: ArrayLike) -> FloatArray:
    """H_ji = M_ji [N m per rad/s²]: torque joint j's servo supplies to hold it while
    joint i accelerates alone (diagonal: the torque joint i itself needs).

    M: mass matrix [kg m²], shape (n, n)
    """
    return np.array(M, dtype=float)


def velocity_torques(model: pin.Model, data: pin.Data, q: ArrayLike, v: ArrayLike) -> FloatArray:
    """Velocity-product torques C(q, v) v = rnea(q, v, 0) − g(q) [N m], shape (n,).

    q: joint angles [rad]; v: joint speeds [rad/s]
    """
    qa = np.asarray(q, dtype=float)
    va = np.asarray(v, dtype=float)
    z = np.zeros_like(qa)
    return np.asarray(pin.rnea(model, data, qa, va, z) - pin.rnea(model, data, qa, z, z), float)


def centrifugal_matrix(
    model: pin.Model, data: pin.Data, q: ArrayLike, speeds: ArrayLike
) -> FloatArray:
    """Z_ji = torque on joint j when joint i alone turns at speeds[i] [N m], (n, n).

    Z_ji = Γ_jii w_i² (the centrifugal terms; Z_ii = 0 for a revolute chain).
    q: joint angles [rad]; speeds: w [rad/s], shape (n,)
    """
    w = np.asarray(speeds, dtype=float).reshape(-1)
    n = w.size
    Z = np.zeros((n, n))
    for i in range(n):
        v = np.zeros(n)
        v[i] = w[i]
        Z[:, i] = velocity_torques(model, data, q, v)
    return Z


def worst_velocity_torque(
    model: pin.Model, data: pin.Data, q: ArrayLike, speeds: ArrayLike
) -> FloatArray:
    """max |C(q, v) v|_j over v_k ∈ {−w_k, 0, w_k} [N m], shape (n,).

    q: joint angles [rad]; speeds: the speed bound w per joint [rad/s], shape (n,)
    """
    w = np.asarray(speeds, dtype=float).reshape(-1)
    best = np.zeros(w.size)
    for signs in itertools.product((-1.0, 0.0, 1.0), repeat=w.size):
        best = np.maximum(best, np.abs(velocity_torques(model, data, q, w * np.array(signs))))
    return best


def drive_inertia(drive: DriveTrain) -> FloatArray:
    """Motor inertia reflected to the joints through rigid tendons [kg m²], (n, n).

    M_drive = Rᵀ diag(J_out / r_m²) R with J_out = N² J_rotor + J_pulley per motor
    (:attr:`DriveTrain.output_inertia`) and r_m the motor pulley radii.
    """
    R = drive.coupling.R
    w = drive.output_inertia / drive.r_m**2
    return np.asarray(R.T @ (w[:, None] * R), dtype=float)


# ------------------------------------------------------------------ workspace maps


@dataclass(frozen=True)
class InertialMaps:
    """Inertial coupling over a workspace grid (rows j respond, columns i move).

    grid: the configurations
    mass: M(q) per point [kg m²], shape (G, n, n)
    normalized: N per point [1], (G, n, n)
    free_acceleration: A of the links alone per point [1], (G, n, n)
    free_acceleration_drive: A of M + M_drive (motors attached, tendons rigid) [1]
    centrifugal: {speed label: Z per point [N m], (G, n, n)}
    worst_velocity: {speed label: worst velocity-product torque per point [N m], (G, n)}
    speeds: {speed label: speed bound per joint [rad/s], (n,)}
    """

    grid: WorkspaceGrid
    mass: FloatArray
    normalized: FloatArray
    free_acceleration: FloatArray
    free_acceleration_drive: FloatArray
    centrifugal: Mapping[str, FloatArray]
    worst_velocity: Mapping[str, FloatArray]
    speeds: Mapping[str, FloatArray]

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names, in the order of q."""
        return self.grid.joint_names

    @staticmethod
    def peak(values: FloatArray) -> FloatArray:
        """max over the grid of |values| (first axis), e.g. (n, n) from (G, n, n)."""
        return np.asarray(np.max(np.abs(values), axis=0), dtype=float)

    def argpeak(self, values: FloatArray, j: int, i: int) -> FloatArray:
        """The configuration [rad] where |values[:, j, i]| is largest."""
        return np.asarray(self.grid.points[int(np.argmax(np.abs(values[:, j, i])))], float)


def inertial_maps(
    model: pin.Model,
    grid: WorkspaceGrid,
    speeds: Mapping[str, ArrayLike],
    drive: DriveTrain | None = None,
) -> InertialMaps:
    """Evaluate every inertial coupling measure at every point of ``grid``.

    model: Pinocchio model of the rig (joint order = grid.joint_names)
    grid: workspace grid
    speeds: named speed bounds {label: w per joint [rad/s]} for the velocity products
    drive: the drive train, for the motor inertia reflected to the joints (None: the
        drive columns equal the links' own)
    """
    if model.nv != len(grid.joint_names):
        raise ParameterError(
            f"inertial_maps: model has {model.nv} joints, grid {len(grid.joint_names)}"
        )
    data = model.createData()
    pts = grid.points
    n = model.nv
    Md = np.zeros((n, n)) if drive is None else drive_inertia(drive)
    sp = {k: np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy() for k, v in speeds.items()}
    G = pts.shape[0]
    mass = np.zeros((G, n, n))
    norm = np.zeros_like(mass)
    free = np.zeros_like(mass)
    free_d = np.zeros_like(mass)
    cent = {k: np.zeros((G, n, n)) for k in sp}
    worst = {k: np.zeros((G, n)) for k in sp}
    for g, q in enumerate(pts):
        M = mass_matrix(model, data, q)
        mass[g] = M
        norm[g] = normalized_coupling(M)
        free[g] = free_acceleration_coupling(M)
        free_d[g] = free_acceleration_coupling(M + Md)
        for k, w in sp.items():
            cent[k][g] = centrifugal_matrix(model, data, q, w)
            worst[k][g] = worst_velocity_torque(model, data, q, w)
    return InertialMaps(grid, mass, norm, free, free_d, cent, worst, sp)


# ------------------------------------------------------------------ torque budget


@dataclass(frozen=True)
class JointTorqueBudget:
    """Inertial torques on one joint next to the torques that hold it [N m].

    joint: joint name
    velocity: {speed label: worst velocity-product torque over the grid [N m]}
    reaction: worst inertial reaction max_q max_(i≠j) |M_ji| a_i at the reference
        accelerations [N m]
    joint_friction: Coulomb friction of the joint bearing [N m]
    motor_friction: Coulomb friction of the joint's motor pair (rotor friction through
        the gearhead), referred to the joint through the tendons [N m]
    motor_torque: stall torque of the joint's motor pair at the voltage limit, referred
        to the joint [N m]
    tendon_stiffness: joint stiffness K_q,jj of its taut tendons with the motors locked
        [N m/rad]
    """

    joint: str
    velocity: Mapping[str, float]
    reaction: float
    joint_friction: float
    motor_friction: float
    motor_torque: float
    tendon_stiffness: float

    def deflection(self, torque: float) -> float:
        """Joint deflection [rad] a torque [N m] causes on the locked-motor tendons."""
        return torque / self.tendon_stiffness


def torque_budget(
    maps: InertialMaps,
    drive: DriveTrain,
    accelerations: ArrayLike,
    tendon_stiffness: ArrayLike,
    voltage: float | None = None,
) -> list[JointTorqueBudget]:
    """The per-joint comparison of inertial torques with friction and motor torque.

    maps: the inertial maps (their speed sets give the velocity-product columns)
    drive: the drive train (motors, pulleys, joint friction, coupling matrix)
    accelerations: reference joint accelerations a_i [rad/s²], shape (n,)
    tendon_stiffness: locked-motor joint stiffness matrix K_q [N m/rad], shape (n, n)
    voltage: voltage for the stall torque [V] (None: each motor's limit)

    Referral to joint j: a motor-output torque τ_out on tendon t acts on joint j with the
    ratio |R_tj| / r_m,t (virtual work, τ_q = −Rᵀ T, τ_m = r_m T), summed over the pair
    of tendons anchored on joint j.
    """
    a = np.asarray(accelerations, dtype=float).reshape(-1)
    K = np.asarray(tendon_stiffness, dtype=float)
    cm = drive.coupling
    pairs = cm.pairs()
    out = []
    n = cm.n_joints
    for j, name in enumerate(cm.joint_names):
        offdiag = np.abs(maps.mass[:, j, :]) * a[None, :]
        offdiag[:, j] = 0.0
        reaction = float(np.max(offdiag)) if n > 1 else 0.0
        fric = drive.joint_friction[j].parameters()
        coul = float(fric["coulomb"]) if "coulomb" in fric.names else 0.0
        m_f, m_t = 0.0, 0.0
        for t in pairs[name]:
            k = cm.tendon_index(t)
            gm = drive.motors[k]
            arm = abs(cm.R[k, j]) / drive.r_m[k]
            m_f += arm * gm.ratio * gm.motor.coulomb
            u = gm.voltage_limit if voltage is None else voltage
            m_t += arm * abs(float(gm.stall_torque(u)))
        vel = {lab: float(np.max(w[:, j])) for lab, w in maps.worst_velocity.items()}
        out.append(JointTorqueBudget(name, vel, reaction, coul, m_f, m_t, float(K[j, j])))
    return out


def drive_limited_acceleration(
    drive: DriveTrain, links_inertia: ArrayLike, voltage: float | None = None
) -> FloatArray:
    """Largest joint acceleration the drive can give each joint from rest [rad/s²].

    a_j = τ_stall,pair,j / (M_jj + M_drive,jj): the stall torque of joint j's pair
    referred to the joint over the joint's link inertia plus the reflected inertia of
    all motors its motion drags (tendons rigid).
    links_inertia: a link mass matrix M [kg m²] (e.g. the largest diagonal over the grid)
    voltage: stall voltage [V] (None: each motor's limit)
    """
    cm = drive.coupling
    Md = drive_inertia(drive)
    Ml = np.asarray(links_inertia, dtype=float)
    pairs = cm.pairs()
    out = np.zeros(cm.n_joints)
    for j, name in enumerate(cm.joint_names):
        tau = 0.0
        for t in pairs[name]:
            k = cm.tendon_index(t)
            gm = drive.motors[k]
            u = gm.voltage_limit if voltage is None else voltage
            tau += abs(cm.R[k, j]) / drive.r_m[k] * abs(float(gm.stall_torque(u)))
        out[j] = tau / (Ml[j, j] + Md[j, j])
    return out


def speed_for_torque(reference_speed: float, reference_torque: float, torque: float) -> float:
    """Speed [rad/s] at which a velocity-product torque reaches ``torque`` [N m].

    Velocity products scale with the square of the speed: w = w_ref √(τ/τ_ref).
    reference_speed: w_ref [rad/s]; reference_torque: τ_ref at w_ref [N m], > 0
    """
    if reference_torque <= 0:
        return float("inf")
    return float(reference_speed * np.sqrt(torque / reference_torque))


def speed_sets(
    joint_names: Sequence[str], sets: Mapping[str, Mapping[str, float]]
) -> dict[str, FloatArray]:
    """Named per-joint speed vectors [rad/s] from ``{label: {joint: speed [rad/s]}}``."""
    out = {}
    for lab, d in sets.items():
        missing = [j for j in joint_names if j not in d]
        if missing:
            raise ParameterError(f"speed_sets: set {lab!r} lacks joints {missing}")
        out[lab] = np.array([float(d[j]) for j in joint_names])
    return out
