"""Transmission cross-coupling: routing, slack (backlash) and servo (thesis 5.5).

Builds on :mod:`wristdyn.tendon.analysis` (stretch e = R q − r_m θ_m − e0, tensions
T ≥ 0, τ_q = −Rᵀ T). Matrices have rows = the responding joint j, columns = the moved
joint i, in [rad/rad] (= deg/deg).

Locked motors (:func:`locked_motor_coupling`)
    Joint i is driven by its own motor pair (:func:`wristdyn.tendon.analysis.pair_motion`),
    every other motor stands still. With taut tendons a distal tendon crossing a
    proximal axis over an idler of radius a must keep its length, so the distal joint
    turns by −a/r_j per radian of the proximal one (opposite-side idlers): for the
    wrist's chain Y → Z → X, C_ZY = −a_Y/r_Z, C_XZ = −a_Z/r_X,
    C_XY = −(a_Y/r_X)(1 − a_Z/r_Z), and nothing moves proximal joints.
    :func:`load_coupling` is the other static case: joint i loaded by an external torque.

Servoed axes (:func:`servoed_coupling`)
    The other joints' pairs move by φ_j = −κ_j q_j (a proportional servo of static gain
    κ_j [rad of pair motion per rad of error]). With the pair coupling C = J P,
    q = C φ, the responding joints settle at q_j = C_ji q_i/(1 + κ_j) for one coupled
    pair; κ = ∞ (any loop with integral action, or a position loop around an integrating
    motor) holds them at zero whenever their tendons are taut.

Slack (:func:`lost_length_laws`, :func:`free_play`, :func:`hysteresis_loop`)
    A tendon pretensioned to T0 at home (e0 = −T0/k) that then loses a length b (cable
    creep, a slipped anchor) has the slack deadband s = b: it is taut at home only while
    b < T0/k, with home tension max(0, T0 − k b). Inside the deadband of a joint's pair
    the tendons leave the joint free: with the other joints and the motors fixed, joint
    j can move through

        w_j = min_(t: R_tj>0) (s_t − c_t)/R_tj − max_(t: R_tj<0) (s_t − c_t)/R_tj    [rad]

    (c_t the stretch of tendon t at q_j = 0), i.e. w_j = Σ_pair (b − T0/k)/r_j =
    2 (b − T0/k)/r_j for two equal tendons, and 0 while b ≤ T0/k. Swept back and forth
    quasi-statically with no load, a joint j dragged by joint i is pushed by one edge of
    that band on the way up and by the other on the way down, so its hysteresis loop
    (q_j against q_i) is w_j wide along q_j. A load that keeps one tendon of the pair
    taut (gravity, a payload) pins the joint to one edge and closes the loop into an
    offset of w_j/2.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from wristdyn.exceptions import ConvergenceError, ParameterError
from wristdyn.tendon.analysis import (
    local_stiffness,
    locked_motor_equilibrium,
    pair_kinematic_coupling,
    static_coupling,
)
from wristdyn.tendon.coupling import CouplingMatrix
from wristdyn.tendon.tendon import TendonParams, TensionLaw, offsets

FloatArray = NDArray[np.float64]
#: a load model τ_ext(q) [N m] for the quasi-static sweeps
Load = Callable[[FloatArray], FloatArray]


# ------------------------------------------------------------------ taut tendons


def locked_motor_coupling(coupling: CouplingMatrix, r_m: ArrayLike) -> FloatArray:
    """C_ji [rad/rad]: joint i driven by its pair, every other motor locked, taut tendons.

    coupling: the coupling matrix R [m/rad] (with ``drives``)
    r_m: motor pulley radii [m]
    Returns C, shape (n, n), C_ii = 1 (:func:`~wristdyn.tendon.analysis.pair_kinematic_coupling`
    with equal tendon stiffness).
    """
    return pair_kinematic_coupling(coupling, r_m)


def load_coupling(
    coupling: CouplingMatrix,
    laws: Sequence[TensionLaw],
    r_m: ArrayLike,
    q: ArrayLike | None = None,
    theta_m: ArrayLike | None = None,
) -> FloatArray:
    """C_ji [rad/rad]: joint i loaded by an external torque, motors locked, at a state.

    Uses the local tendon stiffness at (q [rad], θ_m [rad]) (default home) with
    :func:`~wristdyn.tendon.analysis.static_coupling`; raises ParameterError if a joint
    has no taut tendon there.
    laws: one tension law per tendon; r_m: motor pulley radii [m]
    """
    qa = np.zeros(coupling.n_joints) if q is None else np.asarray(q, dtype=float)
    th = np.zeros(coupling.n_tendons) if theta_m is None else np.asarray(theta_m, dtype=float)
    return static_coupling(coupling, local_stiffness(coupling, laws, qa, th, r_m))


def servoed_coupling(
    coupling: CouplingMatrix, r_m: ArrayLike, loop_gain: float | ArrayLike
) -> FloatArray:
    """Static C_ji [rad/rad] with every joint but i held by a proportional servo.

    Pair commands φ [rad of joint motion each pair alone would give] move the joints by
    q = C φ (C = :func:`locked_motor_coupling`); joint i's pair is commanded, the others
    follow φ_j = −κ_j q_j. Column i solves (I + C_oo K_o) q_o = C_oi φ_i, q_i follows.
    loop_gain: κ per joint [1] (scalar or (n,)), ≥ 0; ``inf`` holds the joint exactly
    Returns the coupling matrix normalised by q_i, shape (n, n).
    """
    C = locked_motor_coupling(coupling, r_m)
    n = coupling.n_joints
    kap = np.broadcast_to(np.asarray(loop_gain, dtype=float), (n,)).copy()
    if np.any(np.isnan(kap)) or np.any(kap < 0):
        raise ParameterError(f"servoed_coupling: loop_gain must be >= 0, got {kap.tolist()}")
    out = np.zeros((n, n))
    for i in range(n):
        o = [j for j in range(n) if j != i]
        # unknowns: q (n) and φ_o; equations q = C φ, and for j in o: φ_j = −κ_j q_j
        # (κ = inf: q_j = 0)
        A = np.zeros((n + len(o), n + len(o)))
        b = np.zeros(n + len(o))
        A[:n, :n] = np.eye(n)
        for c, j in enumerate(o):
            A[:n, n + c] = -C[:, j]
        b[:n] = C[:, i]
        for c, j in enumerate(o):
            row = n + c
            if np.isinf(kap[j]):
                A[row, j] = 1.0
            else:
                A[row, n + c] = 1.0
                A[row, j] = kap[j]
        z = np.linalg.solve(A, b)
        out[:, i] = z[:n] / z[i]
    return out


# ------------------------------------------------------------------ slack


def lost_length_laws(
    laws: Sequence[TensionLaw],
    slack: float | ArrayLike,
    pretension: float | ArrayLike | None = None,
    stiffness: float | ArrayLike | None = None,
) -> tuple[TendonParams, ...]:
    """Tendons pretensioned to T0 at home, then lengthened by ``slack`` (module docstring).

    laws: the nominal tendons (:class:`TendonParams`; TSAS tendons are not supported)
    slack: lost length b per tendon [m], ≥ 0 (scalar or one per tendon)
    pretension: home pretension T0 before the loss [N] (None: keep each law's, i.e.
        T0 = −k (e0 + s))
    stiffness: tendon stiffness k [N/m] (None: keep each law's)
    Returns laws with s = b and e0 = −T0/k: home stretch T0/k, taut at home iff b < T0/k.
    """
    m = len(laws)
    b = np.broadcast_to(np.asarray(slack, dtype=float), (m,))
    out = []
    for t, law in enumerate(laws):
        if not isinstance(law, TendonParams):
            raise ParameterError(
                f"lost_length_laws: tendon {t} is a {type(law).__name__}; only TendonParams"
            )
        k = law.k if stiffness is None else float(np.broadcast_to(stiffness, (m,))[t])
        t0 = (
            -law.k * (law.e0 + law.s)
            if pretension is None
            else float(np.broadcast_to(pretension, (m,))[t])
        )
        if b[t] < 0 or not np.isfinite(b[t]) or t0 < 0:
            raise ParameterError(
                f"lost_length_laws: need slack >= 0 and pretension >= 0 for tendon {t}, got "
                f"slack={float(b[t])!r} m, pretension={t0!r} N"
            )
        out.append(dataclasses.replace(law, k=k, s=float(b[t]), e0=-t0 / k))
    return tuple(out)


def free_play(
    coupling: CouplingMatrix,
    laws: Sequence[TensionLaw],
    r_m: ArrayLike,
    joint: str,
    q: ArrayLike | None = None,
    theta_m: ArrayLike | None = None,
) -> float:
    """Width w_j [rad] of the band where joint ``joint``'s own pair leaves it free.

    The other joints and the motors are held at q, θ_m [rad] (default home); see the
    module docstring for w_j. Only the tendons anchored on the joint count (the pair);
    distal tendons crossing it over idlers are assumed free to follow (their joint is
    free too). Returns 0 when the pair is taut somewhere in every position.
    laws: one law per tendon (:class:`TendonParams`); r_m: motor pulley radii [m]
    """
    j = coupling.joint_index(joint)
    qa = np.zeros(coupling.n_joints) if q is None else np.asarray(q, dtype=float).copy()
    th = np.zeros(coupling.n_tendons) if theta_m is None else np.asarray(theta_m, dtype=float)
    qa[j] = 0.0
    e = coupling.stretch(qa, th, r_m, offsets(laws))
    upper, lower = np.inf, -np.inf
    for t in coupling.pairs()[joint]:
        k = coupling.tendon_index(t)
        law = laws[k]
        if not isinstance(law, TendonParams):
            raise ParameterError(f"free_play: tendon {t!r} is not a TendonParams")
        arm = coupling.R[k, j]
        edge = (law.s - e[k]) / arm
        if arm > 0:
            upper = min(upper, edge)
        else:
            lower = max(lower, edge)
    return float(max(0.0, upper - lower))


@dataclass(frozen=True)
class HysteresisLoop:
    """A quasi-static back-and-forth sweep of one joint with the motors locked.

    joint_names: joint order of q
    moved: name of the swept joint
    path: the swept joint's angles [rad], in sweep order, shape (N,)
    q: equilibrium joint angles [rad], shape (N, n)
    direction: +1 where the sweep rises, −1 where it falls, shape (N,)
    """

    joint_names: tuple[str, ...]
    moved: str
    path: FloatArray
    q: FloatArray
    direction: FloatArray

    def branch(self, joint: str, rising: bool) -> tuple[FloatArray, FloatArray]:
        """(swept angle, joint angle) [rad] of the last rising or falling branch, sorted."""
        j = self.joint_names.index(joint)
        d = 1.0 if rising else -1.0
        idx = np.flatnonzero(self.direction == d)
        # the last contiguous run of that direction
        breaks = np.flatnonzero(np.diff(idx) > 1)
        if breaks.size:
            idx = idx[breaks[-1] + 1 :]
        x, y = self.path[idx], self.q[idx, j]
        order = np.argsort(x)
        return x[order], y[order]

    def width(self, joint: str, at: float = 0.0) -> float:
        """Loop width along ``joint`` [rad]: falling minus rising branch at swept angle ``at``."""
        xr, yr = self.branch(joint, True)
        xf, yf = self.branch(joint, False)
        return float(abs(np.interp(at, xf, yf) - np.interp(at, xr, yr)))

    def slope(self, joint: str, fraction: float = 0.3) -> float:
        """Mean coupling slope dq_j/dq_i [rad/rad] on both branches, over the outer
        ``fraction`` of the sweep at each end (beyond the lost motion)."""
        xr, yr = self.branch(joint, True)
        xf, yf = self.branch(joint, False)
        span = float(np.max(self.path) - np.min(self.path))
        slopes = []
        for x, y, hi in ((xr, yr, True), (xf, yf, False)):
            sel = x >= np.max(x) - fraction * span if hi else x <= np.min(x) + fraction * span
            if np.count_nonzero(sel) >= 2:
                slopes.append(float(np.polyfit(x[sel], y[sel], 1)[0]))
        return float(np.mean(slopes)) if slopes else float("nan")


def cable_equilibrium(
    coupling: CouplingMatrix,
    laws: Sequence[TendonParams],
    r_m: ArrayLike,
    theta_m: ArrayLike,
    fixed: dict[str, float],
    tau_ext: ArrayLike | None = None,
    q0: ArrayLike | None = None,
    regularization: float = 1e-9,
    max_iter: int = 200,
) -> FloatArray:
    """Locked-motor equilibrium for cable tendons by damped Newton steps (fast path).

    Minimises the same convex, piecewise quadratic potential as
    :func:`~wristdyn.tendon.analysis.locked_motor_equilibrium`,
    Π(q) = Σ ½ k_t max(0, e_t − s_t)² − τ_extᵀ q + ½ ε ‖q − q0‖², over the joints not in
    ``fixed``: Newton steps on ∇Π = Rᵀ T − τ_ext + ε (q − q0) with the exact piecewise
    Hessian Rᵀ diag(k [e > s]) R + ε I and backtracking on Π (so it also crosses slack
    deadbands, where only ε holds a joint). Tendon damping plays no part (statics).
    laws: :class:`TendonParams` per tendon; r_m: motor pulley radii [m]
    theta_m: locked motor angles [rad]; fixed: {joint: angle [rad]}
    tau_ext: external joint torques [N m] (None: zero); q0: start and proximal point [rad]
    regularization: relative proximal stiffness ε [1] (scaled by max k · max|R|²)
    Returns q [rad], shape (n,); ConvergenceError if the gradient does not vanish.
    """
    n = coupling.n_joints
    R = coupling.R
    k = np.array([law.k for law in laws], dtype=float)
    s = np.array([law.s for law in laws], dtype=float)
    e0 = np.array([law.e0 for law in laws], dtype=float)
    rm = np.broadcast_to(np.asarray(r_m, dtype=float), (coupling.n_tendons,))
    th = np.asarray(theta_m, dtype=float)
    tau = np.zeros(n) if tau_ext is None else np.asarray(tau_ext, dtype=float)
    qp = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float).copy()
    for j, v in fixed.items():
        qp[coupling.joint_index(j)] = float(v)
    free = np.array([i for i in range(n) if coupling.joint_names[i] not in fixed], dtype=int)
    if free.size == 0:
        return qp
    scale = float(np.max(k)) * float(np.max(np.abs(R))) ** 2
    eps = regularization * scale
    Rf = R[:, free]
    base = R @ qp - rm * th - e0 - Rf @ qp[free]
    z0 = qp[free].copy()

    def parts(z: FloatArray) -> tuple[float, FloatArray, FloatArray]:
        d = base + Rf @ z - s
        dp = np.maximum(d, 0.0)
        dz = z - z0
        val = 0.5 * float(k @ (dp * dp)) - float(tau[free] @ z) + 0.5 * eps * float(dz @ dz)
        grad = Rf.T @ (k * dp) - tau[free] + eps * dz
        return val, grad, d

    z = z0.copy()
    val, grad, d = parts(z)
    tol = 1e-13 * scale + 1e-12 * float(np.max(np.abs(tau), initial=0.0))
    for _ in range(max_iter):
        if float(np.max(np.abs(grad))) <= tol:
            break
        H = Rf.T @ ((k * (d > 0))[:, None] * Rf) + eps * np.eye(free.size)
        step = -np.linalg.solve(H, grad)
        t, slope = 1.0, float(grad @ step)
        while True:
            v2, g2, d2 = parts(z + t * step)
            if v2 <= val + 1e-4 * t * slope or t < 1e-14:
                break
            t *= 0.5
        z, val, grad, d = z + t * step, v2, g2, d2
    else:
        raise ConvergenceError(f"cable_equilibrium: no convergence (|grad| {np.abs(grad).max()})")
    q = qp.copy()
    q[free] = z
    return q


def sweep_path(amplitude: float, n: int, cycles: float = 1.25) -> tuple[FloatArray, FloatArray]:
    """Triangle path 0 → +A → −A → +A … [rad] and its direction (±1).

    amplitude: A [rad], > 0; n: points per quarter cycle [1]; cycles: length [cycles]
    """
    if amplitude <= 0 or n < 2:
        raise ParameterError(f"sweep_path: need amplitude > 0 and n >= 2, got {amplitude!r}, {n!r}")
    quarters = round(4 * cycles)
    pts, dirs = [0.0], [1.0]
    x, d = 0.0, 1.0
    step = amplitude / n
    for _ in range(quarters):
        for _ in range(n):
            x = x + d * step
            pts.append(x)
            dirs.append(d)
        if abs(x) >= amplitude - 1e-12:
            d = -d
    return np.array(pts), np.array(dirs)


def hysteresis_loop(
    coupling: CouplingMatrix,
    laws: Sequence[TensionLaw],
    r_m: ArrayLike,
    moved: str,
    amplitude: float,
    n: int = 40,
    cycles: float = 1.25,
    load: Load | None = None,
    theta_m: ArrayLike | None = None,
    q_start: ArrayLike | None = None,
    iterations: int = 6,
    tol: float = 1e-9,
) -> HysteresisLoop:
    """Sweep ``moved`` through a triangle path with the motors locked (quasi-static).

    Each point is the locked-motor equilibrium (:func:`cable_equilibrium` for cable
    tendons, else :func:`~wristdyn.tendon.analysis.locked_motor_equilibrium`) with the
    swept joint fixed and the previous point as the proximal anchor (a joint left free in
    a deadband stays where it was, as friction keeps it). ``load(q)`` gives external
    joint torques τ_ext(q) [N m] (e.g. −g(q)); it is solved by fixed-point iteration
    (at most ``iterations`` per point, until the joints move less than ``tol`` [rad]).
    amplitude: sweep amplitude [rad]; n: points per quarter cycle; cycles: sweep length
    theta_m: locked motor angles [rad] (None: zero); q_start: start [rad] (None: zero)
    """
    path, dirs = sweep_path(amplitude, n, cycles)
    th = np.zeros(coupling.n_tendons) if theta_m is None else np.asarray(theta_m, float)
    q = np.zeros(coupling.n_joints) if q_start is None else np.asarray(q_start, float).copy()
    out = np.empty((path.size, coupling.n_joints))
    cables = [law for law in laws if isinstance(law, TendonParams)]
    if len(cables) != len(laws):
        cables = []
    for s, v in enumerate(path):
        q_prev = q.copy()
        q_prev[coupling.joint_index(moved)] = v
        q = q_prev
        for _ in range(max(1, iterations) if load is not None else 1):
            tau = None if load is None else load(q)
            if cables:
                q_new = cable_equilibrium(
                    coupling, cables, r_m, th, {moved: float(v)}, tau_ext=tau, q0=q_prev
                )
            else:
                q_new = locked_motor_equilibrium(
                    coupling, laws, r_m, th, fixed={moved: float(v)}, tau_ext=tau, q0=q_prev
                )
            done = float(np.max(np.abs(q_new - q))) < tol
            q = q_new
            if done:
                break
        out[s] = q
    return HysteresisLoop(tuple(coupling.joint_names), moved, path, out, dirs)


# ------------------------------------------------------------------ loads


def gravity_load(model: pin.Model) -> Load:
    """τ_ext(q) = −g(q) [N m] from Pinocchio (joint order of the model)."""
    data = model.createData()

    def load(q: FloatArray) -> FloatArray:
        return -np.asarray(pin.computeGeneralizedGravity(model, data, np.asarray(q, float)))

    return load


def with_payload(
    model: pin.Model,
    joint: str,
    mass: float,
    position: ArrayLike,
    radius: float = 0.02,
) -> pin.Model:
    """A copy of ``model`` with a solid-sphere payload fixed to ``joint``'s body.

    joint: name of the joint whose child body carries the payload
    mass: payload mass [kg], ≥ 0
    position: payload centre in that joint's frame [m], shape (3,)
    radius: sphere radius for its rotational inertia [m], > 0
    """
    if not np.isfinite(mass) or mass < 0 or radius <= 0:
        raise ParameterError(
            f"with_payload: need mass >= 0 and radius > 0, got mass={mass!r} kg, "
            f"radius={radius!r} m"
        )
    if not model.existJointName(joint):
        names = [model.names[i] for i in range(1, model.njoints)]
        raise ParameterError(f"with_payload: unknown joint {joint!r}; known: {names}")
    m2 = model.copy()
    if mass == 0:
        return m2
    jid = m2.getJointId(joint)
    inertia = pin.Inertia.FromSphere(float(mass), float(radius))
    placed = pin.SE3(np.eye(3), np.asarray(position, dtype=float)).act(inertia)
    m2.inertias[jid] = m2.inertias[jid] + placed
    return m2
