"""Routh–Hurwitz and Ziegler–Nichols from the real critical gain of the sampled loop.

The thesis (3.5, 5.3) applies the Routh array to a 2nd-order characteristic polynomial
``a2 s² + a1 s + a0 + Kp``; with positive coefficients that polynomial is stable for
every Kp > 0, so it has no finite critical gain. A real one exists once the loop is
sampled (ZOH), filtered (the 5th-order Butterworth on the tach) or delayed. This module
computes both:

* :func:`routh_array` — the array and the number of first-column sign changes (= number
  of right-half-plane roots); a zero leading entry is replaced by a small ε, a zero row by
  the derivative of the auxiliary polynomial.
* :func:`continuous_critical_gain` — for ``1 + K·n(s)/d(s) = 0``, the smallest K > 0 at
  which a root crosses the imaginary axis (solving ``Im[d(jω)·conj n(jω)] = 0``).
* :func:`sampled_critical_gain` — the plant ``n(s)/d(s)`` behind a ZOH at Ts
  (``scipy.signal.cont2discrete``), times an optional discrete feedback filter F(z) and
  ``z^{−delay}``; the closed-loop characteristic polynomial is
  ``D_G(z)·D_F(z)·z^d + K·N_G(z)·N_F(z)``. Kcr is found by bracketing and bisection on the
  spectral radius ``ρ(K) = max|z_i(K)|`` (ρ(Kcr) = 1), and
  ``Pcr = 2π·Ts/|arg z_cr|`` from the critical root.
* :func:`ziegler_nichols` — the closed-loop ZN table (thesis table 3.5.2):
  P: 0.5Kcr; PI: 0.45Kcr, Pcr/1.2; PID: 0.6Kcr, 0.5Pcr, 0.125Pcr.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import scipy.signal as sig
from numpy.typing import ArrayLike, NDArray

from wristdyn.control.butterworth import ButterworthLowpass
from wristdyn.control.pid import PID
from wristdyn.exceptions import ConvergenceError, ParameterError, StabilityError
from wristdyn.params import require_nonnegative, require_positive


def _poly(c: ArrayLike, what: str) -> NDArray[np.float64]:
    arr = np.atleast_1d(np.asarray(c, dtype=float)).reshape(-1)
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{what}: coefficients must be finite, got {arr.tolist()}")
    arr = np.trim_zeros(arr, "f")
    if arr.size == 0:
        raise ParameterError(f"{what}: the zero polynomial has no roots to test")
    return arr


def routh_array(coeffs: ArrayLike, eps: float = 1e-9) -> tuple[NDArray[np.float64], int]:
    """Routh array of ``c0 sⁿ + c1 sⁿ⁻¹ + … + cn`` and its first-column sign changes.

    coeffs: polynomial coefficients, descending powers (leading zeros dropped)
    eps: relative value substituted for a zero leading entry (times the row's scale)
    Returns ``(table, changes)``: table (n+1, ⌊n/2⌋+1), row i belongs to s^{n−i};
    ``changes`` = number of roots with positive real part (roots on the imaginary axis,
    which make a row vanish, are not counted).
    """
    c = _poly(coeffs, "routh_array")
    n = c.size - 1
    m = n // 2 + 1
    t = np.zeros((n + 1, m))
    t[0, : len(c[0::2])] = c[0::2]
    if n >= 1:
        t[1, : len(c[1::2])] = c[1::2]
    scale = float(np.max(np.abs(c)))
    for i in range(1, n + 1):
        row_scale = max(float(np.max(np.abs(t[i - 1]))), scale * 1e-300)
        if np.all(np.abs(t[i]) <= 1e-12 * row_scale):
            # zero row: derivative of the auxiliary polynomial of the row above
            power = n - (i - 1)
            t[i] = [t[i - 1, j] * (power - 2 * j) if power - 2 * j > 0 else 0.0 for j in range(m)]
        if abs(t[i, 0]) <= 1e-12 * max(float(np.max(np.abs(t[i]))), row_scale):
            t[i, 0] = eps * row_scale
        if i == n:
            break
        for j in range(m - 1):
            t[i + 1, j] = (t[i, 0] * t[i - 1, j + 1] - t[i - 1, 0] * t[i, j + 1]) / t[i, 0]
    s = np.sign(t[:, 0])
    s = s[s != 0]
    return t, int(np.count_nonzero(s[1:] != s[:-1]))


@dataclass(frozen=True)
class CriticalGain:
    """Critical (ultimate) gain of a loop and its oscillation.

    kcr: critical proportional gain Kcr [controller unit] (inf: none exists)
    pcr: period of the sustained oscillation Pcr [s] (inf for a real crossing, nan if none)
    wcr: its angular frequency [rad/s]
    """

    kcr: float
    pcr: float
    wcr: float

    @property
    def exists(self) -> bool:
        """True when the loop has a finite critical gain."""
        return math.isfinite(self.kcr)


def _char_poly(den: NDArray[np.float64], num: NDArray[np.float64], k: float) -> NDArray[np.float64]:
    n = max(den.size, num.size)
    return np.pad(den, (n - den.size, 0)) + k * np.pad(num, (n - num.size, 0))


def continuous_critical_gain(num: ArrayLike, den: ArrayLike) -> CriticalGain:
    """Smallest K > 0 at which ``d(s) + K·n(s)`` gets a root on the imaginary axis.

    num, den: open-loop transfer function n(s)/d(s), descending powers of s
    Returns :class:`CriticalGain`; ``kcr = inf`` when the loop is stable for every K > 0.
    Raises StabilityError when the loop is already unstable for small K > 0.
    """
    n_ = _poly(num, "continuous_critical_gain num")
    d_ = _poly(den, "continuous_critical_gain den")
    k_small = 1e-9 / max(1.0, float(np.max(np.abs(n_))) / float(np.max(np.abs(d_))))
    if routh_array(_char_poly(d_, n_, k_small))[1] > 0:
        raise StabilityError("continuous_critical_gain: the loop is unstable for small K > 0")

    # evaluate on s = jω: polynomials in ω with complex coefficients (ascending powers)
    def on_axis(p: NDArray[np.float64]) -> NDArray[np.complex128]:
        asc = p[::-1].astype(complex)
        return asc * (1j ** np.arange(asc.size))

    dn, nn = on_axis(d_), on_axis(n_)
    prod = np.polynomial.polynomial.polymul(dn, np.conj(nn))
    im = np.imag(prod)
    cands: list[tuple[float, float]] = []
    roots = np.polynomial.polynomial.polyroots(im) if np.any(im != 0) else np.array([])
    for w in np.concatenate([roots, [0.0]]):
        if abs(np.imag(w)) > 1e-9 * max(1.0, abs(w)) or np.real(w) < 0:
            continue
        wr = float(np.real(w))
        nv = complex(np.polynomial.polynomial.polyval(wr, nn))
        if nv == 0:
            continue
        kc = -complex(np.polynomial.polynomial.polyval(wr, dn)) / nv
        if abs(kc.imag) <= 1e-8 * max(1.0, abs(kc)) and kc.real > 0:
            cands.append((kc.real, wr))
    for kr, wr in sorted(cands):
        if routh_array(_char_poly(d_, n_, kr * (1 + 1e-7)))[1] > 0:
            return CriticalGain(kcr=kr, pcr=2 * math.pi / wr if wr > 0 else math.inf, wcr=wr)
    return CriticalGain(kcr=math.inf, pcr=math.nan, wcr=math.nan)


def _filter_tf(filt: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    if filt is None:
        return np.array([1.0]), np.array([1.0])
    if isinstance(filt, ButterworthLowpass):
        b, a = filt.transfer_function()
    else:
        b, a = (np.asarray(v, dtype=float).reshape(-1) for v in filt)
    n = max(b.size, a.size)  # coefficients in z^-1: pad at the end to get powers of z
    return np.pad(b, (0, n - b.size)), np.pad(a, (0, n - a.size))


@dataclass(frozen=True)
class SampledLoop:
    """Discrete open loop ``L(z) = N(z)/D(z)`` of ZOH plant · filter · z^{−delay}.

    num, den: coefficients in descending powers of z
    ts: sample time [s]
    """

    num: NDArray[np.float64]
    den: NDArray[np.float64]
    ts: float

    def closed_loop_poly(self, k: float) -> NDArray[np.float64]:
        """``D(z) + K·N(z)`` (descending powers of z)."""
        return _char_poly(self.den, self.num, k)

    def spectral_radius(self, k: float) -> float:
        """``max|z|`` over the closed-loop poles at gain k [1]."""
        return float(np.max(np.abs(np.roots(self.closed_loop_poly(k)))))


def sampled_loop(
    num: ArrayLike,
    den: ArrayLike,
    ts: float,
    feedback_filter: ButterworthLowpass | tuple[ArrayLike, ArrayLike] | None = None,
    delay_samples: int = 0,
) -> SampledLoop:
    """Open loop of a continuous plant behind a ZOH, a discrete filter and a delay.

    num, den: plant transfer function, descending powers of s [output unit/input unit]
    ts: sample time [s], > 0
    feedback_filter: discrete filter in the loop (a :class:`ButterworthLowpass`, or
        ``(b, a)`` in powers of z⁻¹ at the same ts)
    delay_samples: whole samples of extra delay d ≥ 0 (computation/transport)
    """
    require_positive("sampled_loop", ts=ts)
    if int(delay_samples) != delay_samples or delay_samples < 0:
        raise ParameterError(
            f"sampled_loop: delay_samples must be an integer >= 0, got {delay_samples!r}"
        )
    if isinstance(feedback_filter, ButterworthLowpass) and not math.isclose(feedback_filter.ts, ts):
        raise ParameterError(
            f"sampled_loop: filter sample time {feedback_filter.ts!r} differs from ts={ts!r}"
        )
    n_ = _poly(num, "sampled_loop num")
    d_ = _poly(den, "sampled_loop den")
    if n_.size > d_.size:
        raise ParameterError("sampled_loop: plant must be proper (deg num <= deg den)")
    numd, dend, _ = sig.cont2discrete((n_, d_), ts, method="zoh")
    gn = np.trim_zeros(np.asarray(numd, dtype=float).reshape(-1), "f")
    gd = np.asarray(dend, dtype=float).reshape(-1)
    fb, fa = _filter_tf(feedback_filter)
    nl = np.asarray(np.polymul(gn, fb), dtype=float)
    dl = np.asarray(
        np.polymul(np.polymul(gd, fa), np.r_[1.0, np.zeros(int(delay_samples))]), dtype=float
    )
    return SampledLoop(num=nl, den=dl, ts=ts)


def sampled_critical_gain(
    num: ArrayLike,
    den: ArrayLike,
    ts: float,
    feedback_filter: ButterworthLowpass | tuple[ArrayLike, ArrayLike] | None = None,
    delay_samples: int = 0,
    k_range: tuple[float, float] = (1e-9, 1e12),
    rtol: float = 1e-13,
) -> CriticalGain:
    """Critical proportional gain and period of the sampled loop (see :func:`sampled_loop`).

    Scans K over ``k_range`` (log grid, ×1.05) for the first K with ``ρ(K) ≥ 1``, then
    bisects to relative width ``rtol``. The oscillation period comes from the critical
    pole ``z_cr`` (the one nearest the unit circle): ``Pcr = 2π·Ts/|arg z_cr|`` (2·Ts for
    z = −1, inf for z = +1).

    num, den: plant n(s)/d(s) [output unit/input unit]
    ts: sample time [s]
    feedback_filter, delay_samples: as in :func:`sampled_loop`
    k_range: (K_lo, K_hi) > 0 searched [controller unit]
    rtol: relative bisection tolerance on Kcr [1]
    Returns :class:`CriticalGain` (kcr = inf if the loop stays stable up to K_hi).
    Raises StabilityError if the loop is unstable already at K_lo.
    """
    require_positive("sampled_critical_gain", k_lo=k_range[0], k_hi=k_range[1], rtol=rtol)
    loop = sampled_loop(num, den, ts, feedback_filter, delay_samples)
    ks = np.geomspace(
        k_range[0], k_range[1], int(math.log(k_range[1] / k_range[0]) / math.log(1.05)) + 2
    )
    if loop.spectral_radius(float(ks[0])) >= 1.0:
        raise StabilityError(
            f"sampled_critical_gain: the sampled loop is unstable already at K={ks[0]!r}"
        )
    hi = None
    for j in range(1, ks.size):
        if loop.spectral_radius(float(ks[j])) >= 1.0:
            lo, hi = float(ks[j - 1]), float(ks[j])
            break
    if hi is None:
        return CriticalGain(kcr=math.inf, pcr=math.nan, wcr=math.nan)
    for _ in range(400):
        mid = 0.5 * (lo + hi)
        if loop.spectral_radius(mid) >= 1.0:
            hi = mid
        else:
            lo = mid
        if hi - lo <= rtol * hi:
            break
    else:  # pragma: no cover - 400 halvings always reach rtol >= 1e-16
        raise ConvergenceError("sampled_critical_gain: bisection did not converge")
    kcr = 0.5 * (lo + hi)
    z = np.roots(loop.closed_loop_poly(kcr))
    zc = z[np.argmin(np.abs(np.abs(z) - 1.0))]
    theta = abs(float(np.angle(zc)))
    w = theta / ts
    return CriticalGain(kcr=kcr, pcr=2 * math.pi / w if w > 0 else math.inf, wcr=w)


@dataclass(frozen=True)
class ZieglerNichols:
    """Ziegler–Nichols closed-loop (ultimate-gain) settings.

    kp: proportional gain [controller unit]
    ti: integral time [s] (inf: none)
    td: derivative time [s]
    """

    kp: float
    ti: float
    td: float

    def pid(self, **kwargs: Any) -> PID:
        """A :class:`~wristdyn.control.pid.PID` with these gains (kwargs: other fields)."""
        return PID(kp=self.kp, ti=self.ti, td=self.td, **kwargs)


def ziegler_nichols(
    kcr: float, pcr: float, kind: Literal["P", "PI", "PID"] = "PID"
) -> ZieglerNichols:
    """ZN table (thesis table 3.5.2): P 0.5Kcr; PI 0.45Kcr, Pcr/1.2; PID 0.6Kcr, Pcr/2, Pcr/8.

    kcr: critical gain [controller unit], > 0 finite
    pcr: critical period [s], > 0 finite
    kind: ``"P"``, ``"PI"`` or ``"PID"``
    """
    require_positive("ziegler_nichols", kcr=kcr, pcr=pcr)
    if kind == "P":
        return ZieglerNichols(0.5 * kcr, math.inf, 0.0)
    if kind == "PI":
        return ZieglerNichols(0.45 * kcr, pcr / 1.2, 0.0)
    if kind == "PID":
        return ZieglerNichols(0.6 * kcr, 0.5 * pcr, 0.125 * pcr)
    raise ParameterError(f"ziegler_nichols: kind must be one of ('P', 'PI', 'PID'), got {kind!r}")


def motor_velocity_tf(
    kt: float, ke: float, j: float, r: float, ind: float, b: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """DC-motor voltage → speed transfer function as printed in thesis 3.5.

    ``ω/U = (Kt/(R b)) / (τm τa s² + (τa + τm) s + (Ke Kt/(R b) + 1))``, τa = L/R, τm = J/b
    (equal to ``Kt/((Ls + R)(Js + b) + Ke Kt)`` divided through by R·b).

    kt: torque constant [N m/A]; ke: back-emf constant [V s/rad]; j: rotor inertia
    [kg m²]; r: resistance [Ω]; ind: inductance [H]; b: viscous friction [N m s/rad]
    Returns ``(num, den)`` [rad/(V s)] in descending powers of s.
    """
    require_positive("motor_velocity_tf", kt=kt, ke=ke, j=j, r=r, b=b)
    require_nonnegative("motor_velocity_tf", ind=ind)
    ta, tm = ind / r, j / b
    return np.array([kt / (r * b)]), np.array([ta * tm, ta + tm, ke * kt / (r * b) + 1.0])
