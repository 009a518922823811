"""Luenberger observer, state feedback and friction feedforward (thesis ch. 2, 3.8, 5.7).

Plant (thesis 2.3, eq. 12-13, the MS150 motor and later each rig joint)::

    θ̇ = ω,   ω̇ = −α·ω + β·u,   y = θ          α = K1·K2/(J·R),  β = K1/(J·R)
    A = [[0, 1], [0, −α]],  b = [0, β]ᵀ,  c = [1, 0]

Bass–Gura (thesis eq. 17 and 31, after Friedland). With the open-loop characteristic
polynomial ``|sI − A| = sⁿ + a1·sⁿ⁻¹ + … + an``, the desired one
``sⁿ + â1·sⁿ⁻¹ + … + ân`` and the upper-triangular Toeplitz matrix
``W = [[1, a1, …, a_{n−1}], [0, 1, …, a_{n−2}], …, [0, …, 0, 1]]``::

    state feedback  u = −gᵀx:    g = [(Q·W)ᵀ]⁻¹ (â − a),   Q = [b, A b, …, Aⁿ⁻¹ b]
    observer gain   k:           k = [(N·W)ᵀ]⁻¹ (â − a),   N = [cᵀ, Aᵀcᵀ, …, (Aᵀ)ⁿ⁻¹cᵀ]

so that ``eig(A − b gᵀ)`` and ``eig(A − k c)`` are the desired poles. For the 2-state
plant this gives the closed forms (thesis eq. 24 and 32)::

    k1 = â1 − α,   k2 = â2 − α(â1 − α),   g1 = â2/β,   g2 = (â1 − α)/β

and with the thesis's double pole at −α/3 (â1 = 2α/3, â2 = α²/9):
``k1 = −α/3, k2 = 4α²/9, g1 = α²/(9β), g2 = −α/(3β)``.

Sampled-data realisation (what :class:`ObserverController` runs): the plant is
discretised exactly with a zero-order hold, ``Φ = e^{A·Ts}``, ``Γ = ∫₀^{Ts} e^{Aτ}dτ·b``
(one ``scipy.linalg.expm`` of ``[[A, b], [0, 0]]·Ts``), the continuous poles s_i are mapped
to ``z_i = e^{s_i·Ts}``, and the same Bass–Gura formula is applied to ``(Φ, Γ, c)``. The
observer is the one-step *predictor*::

    x̂[k+1] = Φ·x̂[k] + Γ·u_obs[k] + l·(y[k] − c·x̂[k])

(eigenvalues of ``Φ − l c`` are the mapped observer poles; ``u[k]`` uses ``x̂[k]`` only, so
the step map has no direct feed-through from y).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Literal

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from wristdyn.control.base import StepMap
from wristdyn.exceptions import ParameterError, StabilityError
from wristdyn.params import require_nonnegative, require_positive
from wristdyn.symbolic import clip, entries, sign_or_tanh, vertcat

FrictionLaw = Literal["sign", "linear"]


# ----------------------------------------------------------------------------- plant


def motor_plant(
    alpha: float, beta: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Matrices of ``θ̇ = ω, ω̇ = −αω + βu, y = θ`` (thesis 2.3 eq. 10-13).

    alpha: velocity pole α [1/s] (K1K2/(JR); the thesis prints it negative)
    beta: input gain β [rad/(V s²)] (K1/(JR)), nonzero
    Returns ``(A, b, c)`` with shapes (2, 2), (2,), (2,).
    """
    if not math.isfinite(alpha):
        raise ParameterError(f"motor_plant: alpha must be finite, got {alpha!r}")
    if not math.isfinite(beta) or beta == 0:
        raise ParameterError(f"motor_plant: beta must be finite and nonzero, got {beta!r}")
    a = np.array([[0.0, 1.0], [0.0, -alpha]])
    return a, np.array([0.0, beta]), np.array([1.0, 0.0])


def zoh(a: ArrayLike, b: ArrayLike, ts: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact zero-order-hold discretisation ``(Φ, Γ)`` via one matrix exponential.

    ``expm([[A, b], [0, 0]]·Ts) = [[Φ, Γ], [0, 1]]``.
    a: continuous system matrix [1/s] (n, n)
    b: input vector (n,) or matrix (n, m) [state unit/(input unit·s)]
    ts: sample time [s], > 0
    Returns ``Φ`` (n, n) [1] and ``Γ`` with the shape of b [state unit/input unit].
    """
    require_positive("zoh", ts=ts)
    a_ = np.atleast_2d(np.asarray(a, dtype=float))
    b_ = np.asarray(b, dtype=float)
    b2 = b_.reshape(a_.shape[0], -1)
    n, m = b2.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n] = a_
    big[:n, n:] = b2
    e = sla.expm(big * ts)
    return e[:n, :n], e[:n, n:].reshape(b_.shape)


# ----------------------------------------------------------------------- pole placement


def poly_coefficients(poles: Sequence[complex] | ArrayLike) -> NDArray[np.float64]:
    """Coefficients ``[a1, …, an]`` of ``Π(s − p_i) = sⁿ + a1 sⁿ⁻¹ + … + an``.

    poles: roots (complex ones in conjugate pairs) [1/s or 1]
    Returns real coefficients (n,).
    """
    c = np.poly(np.asarray(poles))
    if np.max(np.abs(np.imag(c))) > 1e-9 * max(1.0, float(np.max(np.abs(c)))):
        raise ParameterError(f"poles must come in conjugate pairs, got {list(np.asarray(poles))}")
    return np.real(c[1:]).astype(float)


def toeplitz_w(a: ArrayLike) -> NDArray[np.float64]:
    """Upper-triangular Toeplitz ``W`` with ones on the diagonal and ``W[i, i+k] = a_k``.

    a: open-loop coefficients ``[a1, …, an]``
    Returns W (n, n).
    """
    a_ = np.asarray(a, dtype=float).reshape(-1)
    n = a_.size
    w = np.eye(n)
    for k in range(1, n):
        w += np.diag(np.full(n - k, a_[k - 1]), k)
    return w


def _check_square(a: NDArray[np.float64], v: NDArray[np.float64], what: str) -> int:
    n = a.shape[0]
    if a.shape != (n, n) or v.size != n:
        raise ParameterError(
            f"{what}: need A (n, n) and a vector of n entries, got {a.shape}, {v.shape}"
        )
    return n


def _bass_gura(
    a: NDArray[np.float64],
    step: NDArray[np.float64],
    v: ArrayLike,
    poles: ArrayLike,
    owner: str,
    rank_failure: str,
) -> NDArray[np.float64]:
    """``[(M W)ᵀ]⁻¹ (â − a)`` with ``M = [v, S v, …, Sⁿ⁻¹ v]``: the feedback gain for
    ``S = A, v = b`` (M = Q) and the observer gain for ``S = Aᵀ, v = cᵀ`` (M = N)."""
    v_ = np.asarray(v, dtype=float).reshape(-1)
    n = _check_square(a, v_, owner)
    m = np.column_stack([np.linalg.matrix_power(step, k) @ v_ for k in range(n)])
    if np.linalg.matrix_rank(m) < n:
        raise ParameterError(f"{owner}: {rank_failure}")
    a_open = poly_coefficients(np.linalg.eigvals(a))
    a_hat = poly_coefficients(poles)
    if a_hat.size != n:
        raise ParameterError(f"{owner}: need {n} poles, got {a_hat.size}")
    return np.asarray(np.linalg.solve((m @ toeplitz_w(a_open)).T, a_hat - a_open), dtype=float)


def bass_gura_feedback(a: ArrayLike, b: ArrayLike, poles: ArrayLike) -> NDArray[np.float64]:
    """State-feedback gain by Bass–Gura: ``g = [(Q W)ᵀ]⁻¹ (â − a)``.

    a: system matrix (n, n) [1/s] (or Φ [1] for a discrete design)
    b: input vector (n,)
    poles: desired closed-loop poles of ``A − b gᵀ`` (n,)
    Returns g (n,) so that ``u = −gᵀx``. Raises ParameterError if (A, b) is not
    controllable.
    """
    a_ = np.asarray(a, dtype=float)
    return _bass_gura(a_, a_, b, poles, "bass_gura_feedback", "(A, b) is not controllable")


def bass_gura_observer(a: ArrayLike, c: ArrayLike, poles: ArrayLike) -> NDArray[np.float64]:
    """Observer gain by Bass–Gura (thesis eq. 17): ``k = [(N W)ᵀ]⁻¹ (â − a)``.

    a: system matrix (n, n) [1/s] (or Φ [1])
    c: output row (n,)
    poles: desired poles of ``A − k c`` (n,)
    Returns k (n,). Raises ParameterError if (A, c) is not observable.
    """
    a_ = np.asarray(a, dtype=float)
    return _bass_gura(a_, a_.T, c, poles, "bass_gura_observer", "(A, c) is not observable")


def thesis_gains(alpha: float, beta: float, pole: float | None = None) -> dict[str, float]:
    """Closed-form continuous gains of thesis eq. 24 and 32 for a double pole.

    alpha: α [1/s]
    beta: β [rad/(V s²)]
    pole: the double pole p [1/s] for observer and feedback (default −α/3, thesis 2.3)
    Returns ``{"a1_hat", "a2_hat", "k1", "k2", "g1", "g2"}`` with â1 = −2p, â2 = p²,
    k1 = â1 − α [1/s], k2 = â2 − α(â1 − α) [1/s²], g1 = â2/β [V/rad], g2 = (â1 − α)/β
    [V s/rad].
    """
    p = -alpha / 3.0 if pole is None else pole
    a1, a2 = -2.0 * p, p * p
    return {
        "a1_hat": a1,
        "a2_hat": a2,
        "k1": a1 - alpha,
        "k2": a2 - alpha * (a1 - alpha),
        "g1": a2 / beta,
        "g2": (a1 - alpha) / beta,
    }


# ---------------------------------------------------------------------- step maps


@dataclass(frozen=True)
class FrictionFeedforward:
    """Friction compensation from the velocity estimate (thesis 2.5, after CLM [18]).

    ``law="sign"``:   u_ff = c·sign(ω̂)  (Coulomb, the CLM scheme; ``width > 0`` smooths it
    to ``c·tanh(ω̂/width)``) — c [V]
    ``law="linear"``: u_ff = c·ω̂ (the thesis fed the velocity estimate, in pot volts per
    second, forward with a coefficient ≈ 0.0004) — c [V s/rad]

    gain: coefficient c [V] or [V s/rad], ≥ 0
    law: ``"sign"`` or ``"linear"``
    width: smoothing speed of the sign law [rad/s], ≥ 0 (0: exact sign)
    """

    gain: float
    law: FrictionLaw = "sign"
    width: float = 0.0

    def __post_init__(self) -> None:
        require_nonnegative("FrictionFeedforward", gain=self.gain, width=self.width)
        if self.law not in ("sign", "linear"):
            raise ParameterError(
                f"FrictionFeedforward: law must be one of ('sign', 'linear'), got {self.law!r}"
            )

    @classmethod
    def from_coulomb_torque(
        cls, tau_c: float, k1: float, r: float, width: float = 0.0
    ) -> FrictionFeedforward:
        """Sign law cancelling a Coulomb torque τ_c: ``c = τ_c·R/K1`` (= τ_c/(Jβ)).

        tau_c: Coulomb friction torque [N m]
        k1: torque constant [N m/A]
        r: armature resistance [Ω]
        width: smoothing speed [rad/s]
        """
        require_positive("FrictionFeedforward", k1=k1, r=r)
        return cls(gain=tau_c * r / k1, law="sign", width=width)

    def __call__(self, omega_hat: Any, gain: Any = None) -> Any:
        """Feedforward voltage [V] for velocity estimate omega_hat [rad/s]."""
        c = self.gain if gain is None else gain
        if self.law == "linear":
            return c * omega_hat
        return c * sign_or_tanh(omega_hat, self.width > 0, self.width)


class SampledMotorPredictor(StepMap):
    """Base of the step maps that run the one-step predictor on the ZOH motor plant.

    Subclasses are frozen dataclasses with the fields ``alpha`` [1/s], ``beta``
    [rad/(V s²)] and ``ts`` [s]; the plant matrices are computed once per instance.
    """

    alpha: float
    beta: float
    ts: float

    @cached_property
    def _zoh(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        a, b, _ = motor_plant(self.alpha, self.beta)
        return zoh(a, b, self.ts)

    def matrices(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(Φ, Γ)`` of the ZOH plant [1], [rad/V, rad/(V s)] (computed once)."""
        return self._zoh

    def predict(self, th: Any, om: Any, u: Any, innov: Any, l1: Any, l2: Any) -> Any:
        """The predicted estimate ``x̂⁺ = Φx̂ + Γu + l·innov`` as a vector [rad, rad/s].

        th, om: estimate θ̂ [rad], ω̂ [rad/s]; u: voltage the observer sees [V];
        innov: innovation y − θ̂ [rad]; l1 [1], l2 [1/s]: predictor gain
        """
        phi, gam = self.matrices()
        th_n = phi[0, 0] * th + phi[0, 1] * om + gam[0] * u + l1 * innov
        om_n = phi[1, 0] * th + phi[1, 1] * om + gam[1] * u + l2 * innov
        return vertcat(th_n, om_n)


@dataclass(frozen=True)
class LuenbergerObserver(SampledMotorPredictor):
    """Discrete predictor observer ``x̂⁺ = Φx̂ + Γu + l(y − c x̂)`` for the motor plant.

    alpha: α [1/s]
    beta: β [rad/(V s²)]
    gain: observer gain l (2,) for the *discrete* predictor [1/1, 1/s]
    ts: sample time [s]
    State layout ``[θ̂, ω̂]`` [rad, rad/s]; ``step(x, u, y)`` returns ``(x̂⁺, x̂)``.
    """

    alpha: float
    beta: float
    gain: tuple[float, float]
    ts: float = 1e-3

    state_names = ("theta_hat", "omega_hat")

    def __post_init__(self) -> None:
        require_positive("LuenbergerObserver", ts=self.ts)
        motor_plant(self.alpha, self.beta)
        if len(self.gain) != 2 or not all(math.isfinite(float(v)) for v in self.gain):
            raise ParameterError(
                f"LuenbergerObserver: gain must be 2 finite numbers, got {self.gain!r}"
            )

    @classmethod
    def design(
        cls, alpha: float, beta: float, poles: ArrayLike, ts: float = 1e-3
    ) -> LuenbergerObserver:
        """Observer with continuous poles ``poles`` [1/s], mapped to ``e^{p Ts}``."""
        phi, _ = zoh(*motor_plant(alpha, beta)[:2], ts)
        z = np.exp(np.asarray(poles, dtype=complex) * ts)
        l_ = bass_gura_observer(phi, [1.0, 0.0], z)
        return cls(alpha=alpha, beta=beta, gain=(float(l_[0]), float(l_[1])), ts=ts)

    def defaults(self) -> dict[str, Any]:
        """Overridable parameters: l1 [1], l2 [1/s]."""
        return {"l1": self.gain[0], "l2": self.gain[1]}

    def init_state(self, theta0: float = 0.0) -> NDArray[np.float64]:
        """Estimate at rest at angle theta0 [rad]."""
        return np.array([theta0, 0.0])

    def step(self, x_c: Any, *inputs: Any, p: Any = None) -> tuple[Any, Any]:
        """One sample: ``inputs = (u, y)`` [V, rad]; returns ``(x̂[k+1], x̂[k])``."""
        u, y = inputs
        q = self._params(p)
        th, om = entries(x_c, 2)
        return self.predict(th, om, u, y - th, q["l1"], q["l2"]), vertcat(th, om)


@dataclass(frozen=True)
class ObserverController(SampledMotorPredictor):
    """Observer-based position controller: observer + state feedback + reference gain
    + friction feedforward + output limit (thesis 2.3-2.5, 3.8, 5.7), sampled at Ts.

    Per sample k, with ``x̂ = [θ̂, ω̂]`` the observer state::

        u_fb = −g1·θ̂ − g2·ω̂ + N_r·r                 (output coordinates)
        u_fb = −g1·ê − g2·ω̂,  ê ≈ θ − r,  y_obs = y − r  (error coordinates, thesis eq. 18-21)
        u    = sat(u_fb + u_ff(ω̂), u_min, u_max)
        x̂⁺   = Φx̂ + Γ·u_obs + l·(y_obs − θ̂)

    with ``u_obs = u − u_ff`` (the feedforward is assumed to cancel the friction the linear
    model does not contain) or ``u_obs = u`` when ``ff_to_observer``. N_r makes the DC gain
    r → θ unity: ``N_r = 1/(c (I − Φ + Γgᵀ)⁻¹ Γ)`` (= g1 for this type-1 plant).

    alpha: α [1/s]
    beta: β [rad/(V s²)]
    observer_gain: discrete predictor gain l (2,) [1, 1/s]
    feedback_gain: discrete state-feedback gain g (2,) [V/rad, V s/rad]
    ts: sample time [s]
    reference_gain: N_r [V/rad] (default from the formula above)
    friction: optional :class:`FrictionFeedforward`
    u_min, u_max: output limits [V] (thesis 3.4: ±10 V)
    error_coordinates: run the observer on e = θ − r as the thesis does
    ff_to_observer: feed the total voltage (with u_ff) to the observer
    State layout ``[θ̂, ω̂]`` (or ``[ê, ω̂]``) [rad, rad/s]; ``step(x, r, y)`` → ``(x⁺, u)``.
    """

    alpha: float
    beta: float
    observer_gain: tuple[float, float]
    feedback_gain: tuple[float, float]
    ts: float = 1e-3
    reference_gain: float | None = None
    friction: FrictionFeedforward | None = None
    u_min: float = -10.0
    u_max: float = 10.0
    error_coordinates: bool = False
    ff_to_observer: bool = False

    state_names = ("theta_hat", "omega_hat")

    def __post_init__(self) -> None:
        owner = "ObserverController"
        require_positive(owner, ts=self.ts)
        motor_plant(self.alpha, self.beta)
        for name in ("observer_gain", "feedback_gain"):
            v = getattr(self, name)
            if len(v) != 2 or not all(math.isfinite(float(x)) for x in v):
                raise ParameterError(f"{owner}: {name} must be 2 finite numbers, got {v!r}")
        if math.isnan(self.u_min) or math.isnan(self.u_max) or not self.u_min < self.u_max:
            raise ParameterError(
                f"{owner}: need u_min < u_max, got u_min={self.u_min!r}, u_max={self.u_max!r}"
            )

    # -- design ------------------------------------------------------------------
    @classmethod
    def design(
        cls,
        alpha: float,
        beta: float,
        observer_poles: ArrayLike,
        feedback_poles: ArrayLike,
        ts: float = 1e-3,
        **kwargs: Any,
    ) -> ObserverController:
        """Discrete Bass–Gura design on the ZOH plant for continuous poles [1/s].

        alpha, beta: plant [1/s], [rad/(V s²)]
        observer_poles, feedback_poles: continuous poles (2 each) [1/s], mapped to e^{p Ts}
        ts: sample time [s]
        kwargs: the remaining fields (friction, u_min, u_max, error_coordinates, …)
        """
        a, b, c = motor_plant(alpha, beta)
        phi, gam = zoh(a, b, ts)
        zo = np.exp(np.asarray(observer_poles, dtype=complex) * ts)
        zf = np.exp(np.asarray(feedback_poles, dtype=complex) * ts)
        l_ = bass_gura_observer(phi, c, zo)
        g = bass_gura_feedback(phi, gam, zf)
        return cls(
            alpha=alpha,
            beta=beta,
            observer_gain=(float(l_[0]), float(l_[1])),
            feedback_gain=(float(g[0]), float(g[1])),
            ts=ts,
            **kwargs,
        )

    @classmethod
    def thesis_design(
        cls, alpha: float, beta: float, ts: float = 1e-3, **kwargs: Any
    ) -> ObserverController:
        """The thesis choice: observer and feedback poles both at −α/3 (double), α > 0.

        alpha: α [1/s], > 0 (with the printed negative α these poles are unstable)
        beta: β [rad/(V s²)]
        ts: sample time [s]
        """
        if not alpha > 0:
            raise StabilityError(
                "ObserverController.thesis_design: poles at -alpha/3 are unstable for "
                f"alpha={alpha!r}; "
                "use the physical alpha = K1*K2/(J*R) > 0"
            )
        p = [-alpha / 3.0, -alpha / 3.0]
        return cls.design(alpha, beta, p, p, ts, **kwargs)

    # -- matrices ----------------------------------------------------------------
    def dc_reference_gain(self) -> float:
        """``N_r = 1/(c (I − Φ + Γgᵀ)⁻¹ Γ)`` [V/rad] (or the given ``reference_gain``)."""
        return self._nr

    @cached_property
    def _nr(self) -> float:
        if self.reference_gain is not None:
            return float(self.reference_gain)
        phi, gam = self.matrices()
        g = np.asarray(self.feedback_gain, dtype=float)
        m = np.eye(2) - phi + np.outer(gam, g)
        dc = float(np.array([1.0, 0.0]) @ np.linalg.solve(m, gam))
        return 1.0 / dc

    def defaults(self) -> dict[str, Any]:
        """Overridable parameters: l1, l2, g1, g2, nr, c_ff, u_min, u_max."""
        return {
            "l1": self.observer_gain[0],
            "l2": self.observer_gain[1],
            "g1": self.feedback_gain[0],
            "g2": self.feedback_gain[1],
            "nr": self.dc_reference_gain(),
            "c_ff": 0.0 if self.friction is None else self.friction.gain,
            "u_min": self.u_min,
            "u_max": self.u_max,
        }

    def init_state(self, theta0: float = 0.0, r0: float = 0.0) -> NDArray[np.float64]:
        """Estimate at rest: ``[θ0, 0]`` (or ``[θ0 − r0, 0]`` in error coordinates) [rad, rad/s]."""
        return np.array([theta0 - r0 if self.error_coordinates else theta0, 0.0])

    def step(self, x_c: Any, *inputs: Any, p: Any = None) -> tuple[Any, Any]:
        """One sample: ``inputs = (r, y)`` reference and measured angle [rad].

        Returns ``(x_c_next, u)`` with u the limited voltage [V].
        """
        r, y = inputs
        q = self._params(p)
        th, om = entries(x_c, 2)
        if self.error_coordinates:
            y_obs = y - r
            u_fb = -q["g1"] * th - q["g2"] * om
        else:
            y_obs = y
            u_fb = -q["g1"] * th - q["g2"] * om + q["nr"] * r
        u_ff = 0.0 if self.friction is None else self.friction(om, q["c_ff"])
        u = clip(u_fb + u_ff, q["u_min"], q["u_max"])
        u_obs = u if self.ff_to_observer else u - u_ff
        return self.predict(th, om, u_obs, y_obs - th, q["l1"], q["l2"]), u
