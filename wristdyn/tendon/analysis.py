"""Cross-coupling of a tendon transmission (thesis 5.5), static and kinematic.

Cross-coupling is the motion of joint j caused by the motion of joint i, in deg/deg
(thesis 5.5). The transmission causes it two ways:

* static, motors locked: the joints sit on the tendon springs. For taut tendons of
  local stiffness k_t = ∂T_t/∂e_t the joint stiffness is

      K_q = Rᵀ diag(k) R                                       [N m/rad]

  and loading (or moving) joint i alone, the other joints follow with
  δq_j/δq_i = (K_q⁻¹)_ji / (K_q⁻¹)_ii (:func:`static_coupling`). Slack makes this
  piecewise: inside a deadband a tendon's k is 0, so :func:`locked_motor_equilibrium`
  solves the exact nonlinear equilibrium instead, and :func:`coupling_sweep` follows it
  while joint i is moved (quasi-static continuation).

* kinematic: motors moved by δθ_m with all tendons taut and of equal stiffness, the
  joints move by δq = R⁺ r_m δθ_m, the least-squares (minimum stored energy) solution of
  R δq = r_m δθ_m (:func:`kinematic_coupling`); :func:`pair_kinematic_coupling` moves
  one antagonistic motor pair at a time.

Rows of every coupling matrix returned here are the responding joint j, columns the
moved joint i, in the order of ``coupling.joint_names``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from wristdyn.exceptions import ConvergenceError, ParameterError
from wristdyn.tendon.coupling import CouplingMatrix
from wristdyn.tendon.tendon import TensionLaw, offsets, tensions, total_energy

FloatArray = NDArray[np.float64]


def joint_stiffness(coupling: CouplingMatrix, stiffness: ArrayLike) -> FloatArray:
    """Joint stiffness with the motors locked, K_q = Rᵀ diag(k) R [N m/rad].

    coupling: the coupling matrix R [m/rad]
    stiffness: local tendon stiffness k_t = ∂T_t/∂e_t per tendon [N/m], shape (m,) or
        scalar (0 for a slack tendon)
    Returns K_q, shape (n, n) [N m/rad].
    """
    k = np.broadcast_to(np.asarray(stiffness, dtype=float), (coupling.n_tendons,))
    if np.any(k < 0) or not np.all(np.isfinite(k)):
        bad = int(np.argmax((k < 0) | ~np.isfinite(k)))
        raise ParameterError(
            f"joint_stiffness: stiffness[{coupling.tendon_names[bad]!r}] must be >= 0, got "
            f"{float(k[bad])!r} [N/m]"
        )
    R = coupling.R
    return np.asarray(R.T @ (k[:, None] * R), dtype=float)


def local_stiffness(
    coupling: CouplingMatrix,
    laws: Sequence[TensionLaw],
    q: ArrayLike,
    theta_m: ArrayLike,
    r_m: ArrayLike,
) -> FloatArray:
    """Local tendon stiffness ∂T_t/∂e_t [N/m] at a state (0 for slack tendons).

    laws: one tension law per tendon
    q: joint angles [rad], shape (n,); theta_m: motor output angles [rad], shape (m,)
    r_m: motor pulley radii [m]
    """
    e = coupling.stretch(np.asarray(q, float), np.asarray(theta_m, float), r_m, offsets(laws))
    return np.array([law.stiffness(e[i]) for i, law in enumerate(laws)], dtype=float)


def static_coupling(coupling: CouplingMatrix, stiffness: ArrayLike) -> FloatArray:
    """Static cross-coupling with the motors locked, C[j, i] = δq_j/δq_i [rad/rad].

    Joint i loaded (or moved) alone, the others free: δq = K_q⁻¹ e_i δτ, so
    C[j, i] = (K_q⁻¹)_ji/(K_q⁻¹)_ii, C[i, i] = 1. Equivalently, with joint i imposed,
    δq_o = −K_oo⁻¹ K_oi δq_i for the others.
    coupling: the coupling matrix R [m/rad]
    stiffness: local tendon stiffness per tendon [N/m] (0 for slack tendons)
    Returns C, shape (n, n) [rad/rad]. Raises :class:`ParameterError` if K_q is singular
    (a joint held by no taut tendon), naming the joint.
    """
    Kq = joint_stiffness(coupling, stiffness)
    scale = float(np.max(np.abs(np.diag(Kq)))) if Kq.size else 0.0
    eig = np.linalg.eigvalsh(Kq)
    if scale == 0.0 or eig[0] <= 1e-12 * scale:
        w, v = np.linalg.eigh(Kq)
        j = coupling.joint_names[int(np.argmax(np.abs(v[:, 0])))]
        raise ParameterError(
            f"static_coupling: joint stiffness K_q is singular (least eigenvalue "
            f"{float(w[0])!r} N m/rad); joint {j!r} is not held by taut tendons"
        )
    C = np.linalg.inv(Kq)
    return np.asarray(C / np.diag(C)[None, :], dtype=float)


def kinematic_coupling(
    coupling: CouplingMatrix, r_m: ArrayLike, stiffness: ArrayLike | None = None
) -> FloatArray:
    """Joint motion per motor motion with taut tendons, δq = J δθ_m, J [rad/rad].

    Equal stiffness (``stiffness=None``): J = R⁺ r_m, the least-squares solution of
    R δq = r_m δθ_m. Else the stiffness-weighted one J = (Rᵀ K R)⁻¹ Rᵀ K r_m, the
    equilibrium of the locked joints on the springs.
    coupling: the coupling matrix R [m/rad]
    r_m: motor pulley radii [m], scalar or shape (m,)
    stiffness: tendon stiffness per tendon [N/m], or None
    Returns J, shape (n, m) [rad/rad].
    """
    rm = np.broadcast_to(np.asarray(r_m, dtype=float), (coupling.n_tendons,))
    coupling.stretch(np.zeros(coupling.n_joints), np.zeros(coupling.n_tendons), rm)  # checks
    R = coupling.R
    if stiffness is None:
        return np.asarray(np.linalg.pinv(R) @ np.diag(rm), dtype=float)
    Kq = joint_stiffness(coupling, stiffness)
    k = np.broadcast_to(np.asarray(stiffness, dtype=float), (coupling.n_tendons,))
    return np.asarray(np.linalg.solve(Kq, R.T @ np.diag(k * rm)), dtype=float)


def pair_motion(coupling: CouplingMatrix, r_m: ArrayLike) -> FloatArray:
    """Motor motions that move each joint's own pair, P [rad/rad], shape (m, n).

    Column i turns every tendon t anchored on joint i by R[t, i]/r_m,t, which moves
    joint i by 1 rad if nothing else moved. Needs ``coupling.drives``.
    r_m: motor pulley radii [m]
    """
    rm = np.broadcast_to(np.asarray(r_m, dtype=float), (coupling.n_tendons,))
    pairs = coupling.pairs()
    P = np.zeros((coupling.n_tendons, coupling.n_joints))
    for i, j in enumerate(coupling.joint_names):
        for t in pairs[j]:
            ti = coupling.tendon_index(t)
            P[ti, i] = coupling.R[ti, i] / rm[ti]
    return P


def pair_kinematic_coupling(
    coupling: CouplingMatrix, r_m: ArrayLike, stiffness: ArrayLike | None = None
) -> FloatArray:
    """Joint motion per unit motion of each antagonistic motor pair, C = J P [rad/rad].

    C[j, i] is the motion of joint j when the pair of joint i is driven to move joint i
    by 1 rad (:func:`pair_motion`), with J from :func:`kinematic_coupling`.
    Returns C, shape (n, n).
    """
    return np.asarray(
        kinematic_coupling(coupling, r_m, stiffness) @ pair_motion(coupling, r_m), dtype=float
    )


def _stiffness_scale(coupling: CouplingMatrix, laws: Sequence[TensionLaw]) -> float:
    k_taut = max(float(law.stiffness(1.0)) for law in laws)  # 1 m: beyond any slack
    return k_taut * float(np.max(np.abs(coupling.R))) ** 2


def locked_motor_equilibrium(
    coupling: CouplingMatrix,
    laws: Sequence[TensionLaw],
    r_m: ArrayLike,
    theta_m: ArrayLike,
    fixed: Mapping[str, float] | None = None,
    tau_ext: ArrayLike | None = None,
    q0: ArrayLike | None = None,
    regularization: float = 1e-9,
) -> FloatArray:
    """Quasi-static joint angles with the motors held at θ_m, by the exact laws.

    Minimises the potential Π(q) = Σ_t V_t(e_t(q)) − τ_extᵀ q + ½ ε ‖q − q0‖² over the
    joints not in ``fixed`` (convex, piecewise quadratic; its stationarity is
    −Rᵀ T(e) + τ_ext = ε (q − q0)). ε = regularization · max_t k_t · max|R|² is a tiny
    proximal term: inside a slack deadband, where the tendons leave a joint free, the
    joint stays where it was (q0), as friction would keep it.
    coupling: the coupling matrix R [m/rad]
    laws: one tension law per tendon (their e0 is used)
    r_m: motor pulley radii [m]
    theta_m: locked motor output angles [rad], shape (m,)
    fixed: joints held at given angles {name: angle [rad]}
    tau_ext: external joint torques [N m], shape (n,) (None: zero)
    q0: start and proximal point [rad], shape (n,) (None: zero)
    regularization: relative proximal stiffness ε [1]
    Returns q [rad], shape (n,).
    """
    n = coupling.n_joints
    if len(laws) != coupling.n_tendons:
        raise ParameterError(
            f"locked_motor_equilibrium: need one law per tendon ({coupling.n_tendons}), "
            f"got {len(laws)}"
        )
    th = np.asarray(theta_m, dtype=float).reshape(-1)
    tau = np.zeros(n) if tau_ext is None else np.asarray(tau_ext, dtype=float).reshape(-1)
    qp = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float).reshape(-1).copy()
    fixed = dict(fixed or {})
    fixed_idx = {coupling.joint_index(j): float(v) for j, v in fixed.items()}
    for i, v in fixed_idx.items():
        qp[i] = v
    free = np.array([i for i in range(n) if i not in fixed_idx], dtype=int)
    if free.size == 0:
        return qp
    e0 = offsets(laws)
    eps = regularization * _stiffness_scale(coupling, laws)
    q_anchor = qp.copy()

    def full(z: FloatArray) -> FloatArray:
        q = q_anchor.copy()
        q[free] = z
        return q

    def fun(z: FloatArray) -> tuple[float, FloatArray]:
        q = full(z)
        e = coupling.stretch(q, th, r_m, e0)
        dz = z - q_anchor[free]
        val = float(total_energy(laws, e)) - float(tau @ q) + 0.5 * eps * float(dz @ dz)
        grad = -np.asarray(coupling.joint_torque(tensions(laws, e)))[free] - tau[free]
        return val, grad + eps * dz

    def hess(z: FloatArray) -> FloatArray:
        q = full(z)
        k = local_stiffness(coupling, laws, q, th, r_m)
        H = joint_stiffness(coupling, k)[np.ix_(free, free)]
        return np.asarray(H + eps * np.eye(free.size), dtype=float)

    scale = _stiffness_scale(coupling, laws)
    res = scipy.optimize.minimize(
        fun,
        qp[free],
        jac=True,
        hess=hess,
        method="trust-exact",
        options={"gtol": 1e-13 * scale, "maxiter": 500},
    )
    if not res.success and np.linalg.norm(res.jac) > 1e-10 * scale:
        raise ConvergenceError(f"locked_motor_equilibrium: {res.message} (|grad| {res.jac})")
    return full(np.asarray(res.x, dtype=float))


def coupling_sweep(
    coupling: CouplingMatrix,
    laws: Sequence[TensionLaw],
    r_m: ArrayLike,
    joint: str,
    values: ArrayLike,
    theta_m: ArrayLike | None = None,
    tau_ext: ArrayLike | None = None,
    q_start: ArrayLike | None = None,
    **kwargs: Any,
) -> FloatArray:
    """Move one joint through ``values`` with the motors locked; the others follow.

    Quasi-static continuation: each point is :func:`locked_motor_equilibrium` with
    ``joint`` fixed at the value and the previous point as q0, so a joint left free in a
    slack deadband stays where the sweep left it. The cross-coupling in deg/deg is the
    slope of column j against column i (piecewise with slack).
    joint: the moved joint's name; values: its angles [rad], in sweep order
    theta_m: locked motor angles [rad] (None: zero); tau_ext: external torques [N m]
    q_start: start point [rad] (None: zero)
    kwargs: passed to :func:`locked_motor_equilibrium`
    Returns q, shape (len(values), n) [rad].
    """
    vals = np.asarray(values, dtype=float).reshape(-1)
    th = np.zeros(coupling.n_tendons) if theta_m is None else np.asarray(theta_m, float)
    q = np.zeros(coupling.n_joints) if q_start is None else np.asarray(q_start, float)
    out = np.empty((vals.size, coupling.n_joints))
    for s, v in enumerate(vals):
        q = locked_motor_equilibrium(
            coupling, laws, r_m, th, fixed={joint: float(v)}, tau_ext=tau_ext, q0=q, **kwargs
        )
        out[s] = q
    return out
