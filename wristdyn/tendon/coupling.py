"""The tendon coupling matrix R and the algebra of a tendon transmission.

This is the one place where the coupling algebra is stated; every other module of
:mod:`wristdyn.tendon` uses it as written here.

Coupling algebra
----------------
Joint angles q ∈ ℝⁿ [rad], motor OUTPUT angles θ_m ∈ ℝᵐ [rad] (one motor per
tendon, after the gearbox), motor pulley radii r_m = diag(r_m,1 … r_m,m) [m],
coupling matrix R ∈ ℝᵐˣⁿ [m/rad] (row t: the moment arms of tendon t on every joint
it wraps, positive when turning the joint positive lengthens the tendon's path), and a
constant offset e0 ∈ ℝᵐ [m]. The tendon stretch (elongation demanded by the geometry) is

    e = R q − r_m θ_m − e0                                    [m]

so a motor turning positive pays tendon out (shortens the demanded stretch) and a joint
turning against a positive moment arm pulls it in. At home (q = 0, θ_m = 0) the stretch is
−e0: a tendon is pretensioned at home when −e0 exceeds its slack (see
:meth:`wristdyn.tendon.tendon.TendonParams.with_pretension`).

Tensions T ≥ 0 [N] follow from the stretch by a tension-only law
(:mod:`wristdyn.tendon.tendon`). With the stored energy V(e), T = ∂V/∂e for the elastic
part, and virtual work δW = −Tᵀ δe = −Tᵀ R δq + Tᵀ r_m δθ_m gives the generalised forces
the tendons exert on

    the joints:   τ_q = −Rᵀ T          [N m]
    the motors:   τ_m =  r_m T         [N m]   (on each motor output shaft).

Power balance: the power the joints and motors push into the transmission,
−τ_qᵀ q̇ − τ_mᵀ θ̇_m = Tᵀ (R q̇ − r_m θ̇_m) = Tᵀ ė, equals the rate of change of the
energy stored in the tendon springs plus what their dampers dissipate (≥ 0).

Force closure (every joint has an antagonistic pair): tensions T ≥ 0 can produce any
joint torque iff rank R = n and a strictly positive T lies in the null space of Rᵀ.
Such a T is a pretension: it tightens every tendon without moving any joint.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from wristdyn.exceptions import ConvergenceError, ParameterError, UnknownNameError
from wristdyn.symbolic import as_casadi, is_symbolic, matvec

FloatArray = NDArray[np.float64]


def _fmt(a: ArrayLike) -> str:
    return np.array2string(np.asarray(a, dtype=float), precision=6, separator=", ")


@dataclass(frozen=True, eq=False)
class CouplingMatrix:
    """The coupling matrix R of a tendon transmission, with its joint and tendon names.

    R: coupling matrix, m tendons × n joints [m/rad]; R[t, k] is the moment arm of
        tendon t on joint k, signed by the convention of :mod:`wristdyn.tendon.coupling`
    joint_names: the n joint names, in column order
    tendon_names: the m tendon names, in row order (tendon t is driven by motor t)
    drives: optional, for each tendon the joint whose pulley it is anchored on (the
        others it only passes over idlers); needed to group tendons in pairs

    Validated on construction (:class:`ParameterError`): shape, finite entries, unique
    names, and force closure — rank R = n and, for every joint k, tensions T ≥ 0 that
    give a pure torque of either sign on k (linear programmes); the error names the joint
    that lacks an antagonistic pair.
    """

    R: FloatArray
    joint_names: tuple[str, ...]
    tendon_names: tuple[str, ...]
    drives: tuple[str, ...] | None = field(default=None)

    def __post_init__(self) -> None:
        R = np.array(self.R, dtype=float)
        joints = tuple(str(j) for j in self.joint_names)
        tendons = tuple(str(t) for t in self.tendon_names)
        object.__setattr__(self, "joint_names", joints)
        object.__setattr__(self, "tendon_names", tendons)
        for what, names in (("joint_names", joints), ("tendon_names", tendons)):
            if not names:
                raise ParameterError(f"CouplingMatrix: {what} is empty")
            if len(set(names)) != len(names):
                dup = sorted({n for n in names if names.count(n) > 1})
                raise ParameterError(f"CouplingMatrix: duplicate {what} {dup}")
        if R.ndim != 2 or R.shape != (len(tendons), len(joints)):
            raise ParameterError(
                f"CouplingMatrix: R must have shape (m tendons, n joints) = "
                f"({len(tendons)}, {len(joints)}), got shape {R.shape}"
            )
        if not np.all(np.isfinite(R)):
            raise ParameterError(f"CouplingMatrix: R must be finite, got {_fmt(R)}")
        R.setflags(write=False)
        object.__setattr__(self, "R", R)
        if self.drives is not None:
            drives = tuple(str(d) for d in self.drives)
            if len(drives) != len(tendons):
                raise ParameterError(
                    f"CouplingMatrix: drives needs one joint per tendon ({len(tendons)}), "
                    f"got {len(drives)}: {drives}"
                )
            for t, d in zip(tendons, drives, strict=True):
                if d not in joints:
                    raise UnknownNameError(
                        f"CouplingMatrix: tendon {t!r} drives unknown joint {d!r}; "
                        f"known: {', '.join(joints)}"
                    )
            object.__setattr__(self, "drives", drives)
        self._check_force_closure()

    # -- validation ---------------------------------------------------------------

    def _check_force_closure(self) -> None:
        R = self.R
        n = R.shape[1]
        scale = float(np.max(np.abs(R))) if R.size else 0.0
        if scale == 0.0:
            raise ParameterError(
                f"CouplingMatrix: R is zero; joint {self.joint_names[0]!r} has no antagonistic pair"
            )
        Rn = R / scale
        rank = int(np.linalg.matrix_rank(Rn))
        if rank < n:
            dependent = [
                self.joint_names[k]
                for k in range(n)
                if int(np.linalg.matrix_rank(np.delete(Rn, k, axis=1))) == rank
            ]
            j = dependent[-1]
            raise ParameterError(
                f"CouplingMatrix: rank R = {rank} < {n} joints, joint {j!r} has no "
                f"antagonistic pair of its own (column R[:, {j!r}] = "
                f"{_fmt(R[:, self.joint_names.index(j)])} [m/rad] depends on the others; "
                f"dependent joints: {dependent})"
            )
        m = R.shape[0]
        for k, name in enumerate(self.joint_names):
            for sign, word in ((1.0, "positive"), (-1.0, "negative")):
                target = np.zeros(n)
                target[k] = sign
                res = scipy.optimize.linprog(
                    np.zeros(m), A_eq=-Rn.T, b_eq=target, bounds=(0.0, None), method="highs"
                )
                if res.status == 2:  # infeasible
                    raise ParameterError(
                        f"CouplingMatrix: joint {name!r} has no antagonistic pair: no "
                        f"tensions T >= 0 give it a pure {word} torque (column "
                        f"R[:, {name!r}] = {_fmt(R[:, k])} [m/rad])"
                    )
                if res.status != 0:
                    raise ConvergenceError(
                        f"CouplingMatrix: force-closure LP for joint {name!r} failed: {res.message}"
                    )

    # -- names ----------------------------------------------------------------------

    @property
    def n_joints(self) -> int:
        """Number of joints n."""
        return len(self.joint_names)

    @property
    def n_tendons(self) -> int:
        """Number of tendons (and motors) m."""
        return len(self.tendon_names)

    def joint_index(self, name: str) -> int:
        """Column of joint ``name``; :class:`UnknownNameError` lists the known joints."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise UnknownNameError(
                f"unknown joint {name!r}; known: {', '.join(self.joint_names)}"
            ) from None

    def tendon_index(self, name: str) -> int:
        """Row of tendon ``name``; :class:`UnknownNameError` lists the known tendons."""
        try:
            return self.tendon_names.index(name)
        except ValueError:
            raise UnknownNameError(
                f"unknown tendon {name!r}; known: {', '.join(self.tendon_names)}"
            ) from None

    def pairs(self) -> dict[str, tuple[str, ...]]:
        """The tendons anchored on each joint's pulley, ``{joint: (tendon, ...)}``.

        Needs :attr:`drives`; raises :class:`ParameterError` without it.
        """
        if self.drives is None:
            raise ParameterError("CouplingMatrix: drives is None, tendon pairs are unknown")
        return {
            j: tuple(t for t, d in zip(self.tendon_names, self.drives, strict=True) if d == j)
            for j in self.joint_names
        }

    # -- the algebra --------------------------------------------------------------------

    def joint_torque(self, T: Any) -> Any:
        """Joint torques τ_q = −Rᵀ T from tendon tensions.

        T: tensions [N], shape (m,), or (k, m) for k states (numpy), or a CasADi m×1
        Returns τ_q [N m], shape (n,) / (k, n), or a CasADi n×1.
        """
        if is_symbolic(T):
            return -matvec(self.R.T, T)
        T_arr = np.asarray(T, dtype=float)
        return -(T_arr @ self.R)

    def motor_torque(self, T: Any, r_m: Any) -> Any:
        """Torques the tendons exert on the motor output shafts, τ_m = r_m T.

        T: tensions [N], shape (m,) or CasADi m×1
        r_m: motor pulley radii [m], scalar or shape (m,)
        Returns τ_m [N m], same shape as T.
        """
        return self._radii(r_m, casadi=is_symbolic(T)) * T

    def stretch(self, q: Any, theta_m: Any, r_m: Any, e0: Any = 0.0) -> Any:
        """Tendon stretch e = R q − r_m θ_m − e0.

        q: joint angles [rad], shape (n,) or CasADi n×1
        theta_m: motor output angles [rad], shape (m,) or CasADi m×1
        r_m: motor pulley radii [m], scalar or shape (m,)
        e0: stretch offset [m], scalar or shape (m,) (home stretch is −e0)
        Returns e [m], shape (m,) or CasADi m×1.
        """
        if is_symbolic(q, theta_m, e0, r_m):
            if not is_symbolic(e0):
                e0 = np.broadcast_to(np.asarray(e0, dtype=float), (self.n_tendons,)).copy()
            return (
                matvec(self.R, as_casadi(q))
                - self._radii(r_m, casadi=True) * as_casadi(theta_m)
                - as_casadi(e0)
            )
        rm = self._radii(r_m, casadi=False)
        return (
            self.R @ np.asarray(q, dtype=float)
            - rm * np.asarray(theta_m, dtype=float)
            - np.asarray(e0, dtype=float)
        )

    def stretch_rate(self, q_dot: Any, theta_m_dot: Any, r_m: Any) -> Any:
        """Stretch rate ė = R q̇ − r_m θ̇_m.

        q_dot: joint velocities [rad/s], shape (n,) or CasADi n×1
        theta_m_dot: motor output velocities [rad/s], shape (m,) or CasADi m×1
        r_m: motor pulley radii [m], scalar or shape (m,)
        Returns ė [m/s].
        """
        return self.stretch(q_dot, theta_m_dot, r_m, 0.0)

    def _radii(self, r_m: Any, casadi: bool) -> Any:
        if is_symbolic(r_m):
            return r_m
        r = np.broadcast_to(np.asarray(r_m, dtype=float), (self.n_tendons,))
        for t, v in zip(self.tendon_names, r, strict=True):
            if not np.isfinite(v) or v <= 0:
                raise ParameterError(
                    f"CouplingMatrix: motor pulley radius r_m[{t!r}] must be positive and "
                    f"finite, got {float(v)!r} [m]"
                )
        return ca.DM(r) if casadi else np.array(r)

    # -- pretension -------------------------------------------------------------------

    def null_space_basis(self) -> FloatArray:
        """Orthonormal basis N of the null space of Rᵀ, shape (m, m − n) [1].

        Any tensions N z (z ∈ ℝᵐ⁻ⁿ [N]) give zero joint torque: −Rᵀ N z = 0.
        """
        return np.asarray(scipy.linalg.null_space(self.R.T), dtype=float)

    @cached_property
    def positive_null_vector(self) -> FloatArray:
        """A strictly positive pretension direction p in the null space of Rᵀ [1].

        p is the projection of (1, …, 1) onto null(Rᵀ) when that is strictly positive
        (uniform pretension for balanced routings, where Rᵀ 1 = 0), else the LP point
        that maximises min(p) on null(Rᵀ); it is scaled so max(p) = 1, so a pretension
        λ p puts λ [N] on the most pretensioned tendon.
        """
        N = self.null_space_basis()
        p = N @ (N.T @ np.ones(self.n_tendons))
        if p.size and np.min(p) > 1e-9 * np.max(np.abs(p)):
            return np.asarray(p / np.max(p), dtype=float)
        m = self.n_tendons
        Rn = self.R / np.max(np.abs(self.R))
        # variables [T (m), t]: maximise t with Rᵀ T = 0, T_i >= t, Σ T = m
        c = np.zeros(m + 1)
        c[-1] = -1.0
        A_ub = np.hstack([-np.eye(m), np.ones((m, 1))])
        A_eq = np.vstack(
            [np.hstack([Rn.T, np.zeros((self.n_joints, 1))]), np.append(np.ones(m), 0.0)]
        )
        b_eq = np.append(np.zeros(self.n_joints), float(m))
        res = scipy.optimize.linprog(
            c,
            A_ub=A_ub,
            b_ub=np.zeros(m),
            A_eq=A_eq,
            b_eq=b_eq,
            bounds=[(0.0, None)] * m + [(None, 1.0)],
            method="highs",
        )
        if res.status != 0 or res.x[-1] <= 0:
            raise ConvergenceError(f"CouplingMatrix: no positive null vector: {res.message}")
        p = np.asarray(res.x[:m], dtype=float)
        return np.asarray(p / np.max(p), dtype=float)

    def minimum_norm_tensions(self, tau: ArrayLike) -> FloatArray:
        """The least-norm tensions that produce joint torques τ: T = −(Rᵀ)⁺ τ [N].

        tau: joint torques [N m], shape (n,) or (k, n)
        Returns T [N], shape (m,) or (k, m); entries may be negative (add pretension).
        """
        tau_a = np.asarray(tau, dtype=float)
        return np.asarray(-(tau_a @ np.linalg.pinv(self.R.T).T), dtype=float)

    def least_pretension(self, tau_demand: ArrayLike, t_min: float = 0.0) -> FloatArray:
        """The least tensions (minimum Σ T) giving joint torques τ with every T ≥ t_min.

        Solves the LP  min 1ᵀ T  s.t.  −Rᵀ T = τ,  T ≥ t_min  (scipy HiGHS).
        tau_demand: required joint torques τ [N m], shape (n,)
        t_min: least tension every tendon must keep [N], ≥ 0
        Returns T [N], shape (m,).
        """
        if not np.isfinite(t_min) or t_min < 0:
            raise ParameterError(f"least_pretension: t_min must be >= 0, got {t_min!r} [N]")
        tau = np.asarray(tau_demand, dtype=float).reshape(-1)
        if tau.shape != (self.n_joints,):
            raise ParameterError(
                f"least_pretension: tau_demand must have shape ({self.n_joints},), got "
                f"{np.shape(tau_demand)}"
            )
        res = scipy.optimize.linprog(
            np.ones(self.n_tendons),
            A_eq=-self.R.T,
            b_eq=tau,
            bounds=(float(t_min), None),
            method="highs",
        )
        if res.status != 0:
            raise ConvergenceError(f"least_pretension: LP failed: {res.message}")
        return np.asarray(res.x, dtype=float)

    def least_pretension_scale(self, tau_demands: ArrayLike, t_min: float = 0.0) -> float:
        """The least uniform pretension λ [N] along :attr:`positive_null_vector` p.

        For each demand τ_j the tensions are T_j = T_p(τ_j) + λ p with the least-norm
        T_p = −(Rᵀ)⁺ τ_j (:meth:`minimum_norm_tensions`); λ is the least value with every
        T_j ≥ t_min:  λ = max_j max_i (t_min − T_p,ji)/p_i.
        tau_demands: joint torque demands [N m], shape (k, n) or (n,)
        t_min: least tension every tendon must keep [N], ≥ 0
        Returns λ [N] (≥ t_min, since T_p ⟂ p has an entry ≤ 0).
        """
        if not np.isfinite(t_min) or t_min < 0:
            raise ParameterError(f"least_pretension_scale: t_min must be >= 0, got {t_min!r} [N]")
        tau = np.atleast_2d(np.asarray(tau_demands, dtype=float))
        if tau.shape[1] != self.n_joints:
            raise ParameterError(
                f"least_pretension_scale: tau_demands must have {self.n_joints} columns, "
                f"got shape {np.shape(tau_demands)}"
            )
        Tp = self.minimum_norm_tensions(tau)
        return float(np.max((t_min - Tp) / self.positive_null_vector))

    # -- identity -------------------------------------------------------------------------

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CouplingMatrix):
            return NotImplemented
        return (
            self.joint_names == other.joint_names
            and self.tendon_names == other.tendon_names
            and self.drives == other.drives
            and np.array_equal(self.R, other.R)
        )

    def __hash__(self) -> int:
        return hash((self.joint_names, self.tendon_names, self.drives, self.R.tobytes()))


def coupling_matrix(
    R: ArrayLike, joint_names: Sequence[str], tendon_names: Sequence[str]
) -> CouplingMatrix:
    """Convenience constructor: ``CouplingMatrix(np.asarray(R), tuple(...), tuple(...))``.

    R: m × n coupling matrix [m/rad]
    joint_names: n joint names
    tendon_names: m tendon names
    """
    return CouplingMatrix(np.asarray(R, dtype=float), tuple(joint_names), tuple(tendon_names))
