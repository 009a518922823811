"""Levenberg–Marquardt for small nonlinear least-squares fits with exact Jacobians, and
the Gauss–Newton covariance at the optimum.

Problem: minimise ½‖r(θ)‖² over θ within box bounds, given r and J = ∂r/∂θ. Each
iteration solves the damped, column-scaled normal equations (Moré's MINPACK scaling:
D = diag of the largest column norms of J seen so far)::

    (JᵀJ + μ·D²) δ = −Jᵀr,      θ⁺ = clip(θ + δ, lower, upper)

(parameters on a bound whose descent direction points out of the box are held for the
step, so a bound does not stall the iteration),
accepts the step if the cost decreases (μ ← μ/3), otherwise rejects it (μ ← 4μ), and stops
when the relative cost decrease, the scaled step and the scaled gradient are all small.

Covariance (Gauss–Newton Hessian): with p free parameters and r residuals,
``σ̂² = ‖r‖²/(n_r − p)`` and ``cov(θ) = σ̂²·(JᵀJ)⁻¹``; for residuals weighted by their noise
standard deviation σ̂² ≈ 1.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TextIO

import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import ConvergenceError, WristdynError

FloatArray = NDArray[np.floating[Any]]
ResidualFn = Callable[[FloatArray], tuple[FloatArray, FloatArray]]


@dataclass(frozen=True)
class LSQResult:
    """Outcome of :func:`levenberg_marquardt`.

    theta: the solution [parameter units]
    residual: r(theta) [weighted units]
    jacobian: J(theta) [weighted units / parameter units]
    cost: ½‖r‖²
    iterations: accepted + rejected iterations
    evaluations: residual/Jacobian evaluations
    status: why it stopped (``"ftol"``, ``"xtol"``, ``"gtol"``)
    """

    theta: FloatArray
    residual: FloatArray
    jacobian: FloatArray
    cost: float
    iterations: int
    evaluations: int
    status: str


def levenberg_marquardt(
    fun: ResidualFn,
    theta0: FloatArray,
    lower: FloatArray | None = None,
    upper: FloatArray | None = None,
    *,
    max_iter: int = 100,
    ftol: float = 1e-10,
    xtol: float = 1e-9,
    gtol: float = 1e-9,
    progress: TextIO | None = None,
    label: str = "LM",
) -> LSQResult:
    """Minimise ½‖r(θ)‖² by Levenberg–Marquardt (module doc).

    fun: θ → (r (n_r,), J (n_r, p)) [weighted units]
    theta0: start [parameter units]; lower, upper: bounds (default ±inf)
    max_iter: iteration limit; ftol: relative cost decrease; xtol: scaled step relative to
        the scaled θ; gtol: scaled gradient ‖D⁻¹Jᵀr‖∞ relative to the cost
    progress: stream for one line per iteration (e.g. ``sys.stdout``), or None
    label: prefix of the progress lines
    Raises :class:`ConvergenceError` with the status when the iteration limit is reached,
    the residual turns non-finite, or the simulation fails at the start.
    """
    theta = np.asarray(theta0, dtype=float).copy()
    p = theta.size
    lo = np.full(p, -np.inf) if lower is None else np.asarray(lower, dtype=float)
    hi = np.full(p, np.inf) if upper is None else np.asarray(upper, dtype=float)
    theta = np.clip(theta, lo, hi)
    try:
        r, J = fun(theta)
    except WristdynError as exc:
        raise ConvergenceError(
            f"{label}: the model cannot be evaluated at the start ({exc})"
        ) from exc
    n_eval = 1
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(J))):
        raise ConvergenceError(f"{label}: status 'nonfinite_start': residual not finite at θ0")
    cost = 0.5 * float(r @ r)
    d = np.linalg.norm(J, axis=0)
    d[d == 0] = 1.0
    mu = 1e-3
    status = "max_iter"
    it = 0
    for it in range(1, max_iter + 1):
        g = J.T @ r
        g_free = np.where(
            ((theta <= lo) & (g > 0)) | ((theta >= hi) & (g < 0)), 0.0, g
        )  # projected gradient
        if np.max(np.abs(g_free / d)) <= gtol * max(cost, 1e-300) ** 0.5:
            status = "gtol"
            break
        a = J.T @ J
        # active bounds: a parameter on a bound whose descent direction points outside
        # is held for this step (the reduced system is solved for the others)
        active = ((theta <= lo) & (g > 0)) | ((theta >= hi) & (g < 0))
        act = ~active
        accepted = False
        while not accepted:
            lhs = a[np.ix_(act, act)] + mu * np.diag(d[act] ** 2)
            delta = np.zeros(p)
            try:
                delta[act] = np.linalg.solve(lhs, -g[act])
            except np.linalg.LinAlgError:
                mu *= 4.0
                continue
            trial = np.clip(theta + delta, lo, hi)
            step = trial - theta
            try:
                r_t, J_t = fun(trial)
                ok = bool(np.all(np.isfinite(r_t)) and np.all(np.isfinite(J_t)))
            except WristdynError:
                ok = False
            n_eval += 1
            cost_t = 0.5 * float(r_t @ r_t) if ok else math.inf
            if ok and cost_t < cost:
                accepted = True
                rel = (cost - cost_t) / max(cost, 1e-300)
                theta, r, J = trial, r_t, J_t
                small_step = np.linalg.norm(d * step) <= xtol * (np.linalg.norm(d * theta) + xtol)
                cost = cost_t
                d = np.maximum(d, np.linalg.norm(J, axis=0))
                mu = max(mu / 3.0, 1e-12)
                if progress is not None:
                    print(
                        f"{label} iter {it:3d}  cost {cost:.6e}  mu {mu:.1e}  "
                        f"rel.decrease {rel:.2e}",
                        file=progress,
                    )
                if rel <= ftol:
                    status = "ftol"
                elif small_step:
                    status = "xtol"
            else:
                mu *= 4.0
                if mu > 1e16:
                    status = "stalled"
                    accepted = True  # leave the loop
                    if progress is not None:
                        print(f"{label} iter {it:3d}  no decrease possible", file=progress)
        if status in ("ftol", "xtol"):
            break
        if status == "stalled":
            # the cost cannot be decreased further: a (local) minimum at machine precision
            status = "stalled_at_minimum"
            break
    if status == "max_iter":
        raise ConvergenceError(
            f"{label}: status 'max_iter': no convergence in {max_iter} iterations "
            f"(cost {cost:.6e}, θ = {theta.tolist()})"
        )
    if progress is not None:
        print(f"{label} stopped: {status} after {it} iterations", file=progress)
        if progress is sys.stdout:
            sys.stdout.flush()
    return LSQResult(theta, r, J, cost, it, n_eval, status)


def gauss_newton_covariance(residual: FloatArray, jacobian: FloatArray) -> tuple[FloatArray, float]:
    """``(σ̂²·(JᵀJ)⁻¹, σ̂²)`` with ``σ̂² = ‖r‖²/(n_r − p)`` (module doc).

    residual: r at the optimum (n_r,); jacobian: J at the optimum (n_r, p)
    The inverse is taken through the SVD of the column-scaled J (pseudo-inverse for a
    singular J: an unidentifiable direction shows as a huge σ).
    """
    n_r, p = jacobian.shape
    dof = max(n_r - p, 1)
    s2 = float(residual @ residual) / dof
    scale = np.linalg.norm(jacobian, axis=0)
    scale[scale == 0] = 1.0
    js = jacobian / scale
    _, sv, vt = np.linalg.svd(js, full_matrices=False)
    tiny = sv.max() * 1e-14 if sv.size else 0.0
    inv = np.where(sv > tiny, 1.0 / np.maximum(sv, tiny) ** 2, 1e300)
    cov_s = (vt.T * inv) @ vt
    cov = cov_s / np.outer(scale, scale)
    return s2 * cov, s2


def condition_number(jacobian: FloatArray) -> float:
    """Condition number of J with its columns scaled to unit norm [1] (invariant to the
    parameter units; inf for a rank-deficient J)."""
    scale = np.linalg.norm(jacobian, axis=0)
    if np.any(scale == 0):
        return math.inf
    return float(np.linalg.cond(jacobian / scale))
