"""What every fit shares: checking a trace against a model, splitting the parameter vector
into free and fixed entries with bounds, the speed estimate of a measured position, and the
per-channel weights of a multi-output residual.

Speed estimate (used by IDIM-LS and for the speed errors when a trace has no measured
speed): zero-phase Butterworth low-pass of the position (``sosfiltfilt``, order 4, cut-off
``fc``), then central differences ``v[k] = (q[k+1] − q[k−1])/(2Ts)`` (one-sided at the
ends).

Weights: a residual stacks channels of different units (position [rad], force [N m]);
each channel c is divided by a scale σ_c, first the RMS of the measured channel, then (after
a first convergence) the RMS of its own residual, so that the weighted residual has unit
variance in every channel and the Gauss–Newton covariance uses each channel's noise level.
:func:`fit_weighted_channels` runs that two-pass Levenberg–Marquardt fit of simulated
channels with exact sensitivities.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TextIO

import numpy as np
import scipy.signal as sig
from numpy.typing import NDArray

from wristdyn.exceptions import SpecError, TraceError, UnknownNameError
from wristdyn.identification.least_squares import LSQResult, levenberg_marquardt
from wristdyn.identification.models import IdentificationModel
from wristdyn.params import NamedVector
from wristdyn.trace import Trace

FloatArray = NDArray[np.floating[Any]]

#: smallest value of a strictly positive parameter in a fit [SI]
POSITIVE_FLOOR = 1e-12


def require_channels(trace: Trace, names: Iterable[str], method: str) -> None:
    """Raise :class:`TraceError` naming the first channel ``method`` needs that ``trace``
    lacks, and the channels it has."""
    for n in names:
        if n not in trace:
            raise TraceError(
                f"{method}: trace {trace.source!r} has no channel {n!r} (needed by {method}); "
                f"channels: time, {', '.join(trace.channel_names)}"
            )


def channel_matrix(trace: Trace, name: str, k: int) -> FloatArray:
    """Channel ``name`` as an (N, k) array; :class:`TraceError` if its width is not k."""
    a = np.asarray(trace[name], dtype=float)
    a = a.reshape(-1, 1) if a.ndim == 1 else a
    if a.shape[1] != k:
        raise TraceError(
            f"trace {trace.source!r}: channel {name!r} has {a.shape[1]} column(s), the model "
            f"needs {k}"
        )
    return a


def check_units(trace: Trace, model: IdentificationModel, names: Iterable[str]) -> None:
    """Raise :class:`TraceError` if a channel's SI unit differs from the model's."""
    expected = {
        "position": model.position_unit,
        "reference": model.position_unit,
        "velocity": model.velocity_unit,
        "input": model.input_unit,
        "load": model.load_unit,
    }
    for n in names:
        if n in trace and n in expected and trace.units[n] != expected[n]:
            raise TraceError(
                f"trace {trace.source!r}: channel {n!r} is in {trace.units[n]!r}, the model "
                f"{model.name} needs {expected[n]!r} (set the channel's unit or scale)"
            )


def check_sampling(trace: Trace, ts: float, what: str) -> None:
    """Raise :class:`TraceError` if the trace's sample time is not ``ts`` [s] (1e-6 rel.)."""
    if not math.isclose(trace.dt, ts, rel_tol=1e-6):
        raise TraceError(
            f"trace {trace.source!r} is sampled at dt = {trace.dt:.9g} s, the {what} at {ts:.9g} s"
        )


def default_bounds(name: str) -> tuple[float, float]:
    """Bounds of a parameter by its name [SI]: offsets free, inertia and Stribeck
    velocity/bristle stiffness strictly positive, every other coefficient ≥ 0."""
    base = name.rsplit(".", 1)[-1]
    if base == "offset":
        return -math.inf, math.inf
    if base in ("inertia", "stribeck_velocity", "stribeck_exponent", "sigma0", "k"):
        return POSITIVE_FLOOR, math.inf
    return 0.0, math.inf


@dataclass(frozen=True)
class ParameterSplit:
    """The full parameter vector of a fit, its free names, start values and bounds.

    full: every parameter at its start (free) or held (fixed) value [SI]
    free: names of the fitted parameters, in the model's order
    lower, upper: bounds of the free parameters [SI]
    """

    full: NamedVector
    free: tuple[str, ...]
    lower: FloatArray
    upper: FloatArray

    @property
    def free_index(self) -> list[int]:
        """Positions of the free parameters in the full vector."""
        return [self.full.index(n) for n in self.free]

    @property
    def theta0(self) -> FloatArray:
        """Start values of the free parameters [SI]."""
        return self.full.array[self.free_index].copy()

    def full_array(self, theta: FloatArray) -> FloatArray:
        """The full vector with the free entries set to theta [SI]."""
        p = self.full.array.copy()
        p[self.free_index] = theta
        return p

    def fitted(self, theta: FloatArray) -> NamedVector:
        """The free parameters with values theta, as a named vector [SI]."""
        return self.full.subset(self.free).with_values(theta)

    def fixed(self) -> NamedVector:
        """The parameters held fixed, with their values [SI]."""
        return self.full.subset([n for n in self.full.names if n not in self.free])


def split_parameters(
    model: IdentificationModel,
    free: Sequence[str] | None = None,
    initial: Mapping[str, float] | None = None,
    fixed: Mapping[str, float] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
) -> ParameterSplit:
    """Assemble a :class:`ParameterSplit`.

    model: the model; free: names to fit (default :meth:`IdentificationModel.default_free`)
    initial: start values of free parameters (default the model's nominal values) [SI]
    fixed: values of parameters held fixed (default nominal) [SI]; a name in both free and
        fixed is an error
    bounds: per-name (lower, upper) overriding :func:`default_bounds` [SI]
    Raises :class:`UnknownNameError` for unknown names and :class:`SpecError` for
    contradictions (a name free and fixed, a start value outside its bounds).
    """
    nominal = model.parameters()
    names = nominal.names
    free_t = tuple(model.default_free() if free is None else free)
    if not free_t:
        raise SpecError(f"no free parameters; known: {', '.join(names)}")
    for n in (*free_t, *(initial or {}), *(fixed or {}), *(bounds or {})):
        if n not in names:
            raise UnknownNameError(f"unknown parameter {n!r}; known: {', '.join(names)}")
    both = sorted(set(free_t) & set(fixed or {}))
    if both:
        raise SpecError(f"parameter(s) {both} are both free and fixed")
    bad_init = sorted(set(initial or {}) - set(free_t))
    if bad_init:
        raise SpecError(f"start values given for {bad_init}, which are not free; free: {free_t}")
    full = nominal.replace(**{**dict(fixed or {}), **dict(initial or {})})
    ordered = tuple(n for n in names if n in set(free_t))
    lo, hi = [], []
    for n in ordered:
        b = (bounds or {}).get(n, default_bounds(n))
        lo.append(float(b[0]))
        hi.append(float(b[1]))
        v = full[n]
        if not b[0] <= v <= b[1]:
            if n in (initial or {}):
                raise SpecError(f"start value {n}={v!r} is outside its bounds {tuple(b)}")
            # a nominal value on the bound's wrong side (e.g. 0 for a positive quantity)
            full = full.replace(**{n: min(max(v, b[0]), b[1])})
    return ParameterSplit(full, ordered, np.array(lo), np.array(hi))


def speed_estimate(q: FloatArray, ts: float, fc: float | None, order: int = 4) -> FloatArray:
    """Speed from a measured position (module doc): zero-phase low-pass then central
    differences.

    q: positions (N,) or (N, k) [rad or m]; ts: sample time [s]
    fc: low-pass cut-off [Hz] (None: no filtering); order: Butterworth order
    Returns (N,) or (N, k) [rad/s or m/s].
    """
    qa = np.asarray(q, dtype=float)
    qf = zero_phase_lowpass(qa, ts, fc, order)
    return np.gradient(qf, ts, axis=0)


def zero_phase_lowpass(x: FloatArray, ts: float, fc: float | None, order: int = 4) -> FloatArray:
    """``sosfiltfilt`` Butterworth low-pass along axis 0 (fc [Hz], None: copy of x)."""
    xa = np.asarray(x, dtype=float)
    if fc is None:
        return xa.copy()
    nyq = 0.5 / ts
    if not 0 < fc < nyq:
        raise SpecError(f"filter cut-off {fc!r} Hz must lie in (0, {nyq:g}) Hz (Nyquist)")
    sos = sig.butter(order, fc, btype="low", fs=1.0 / ts, output="sos")
    padlen = min(3 * (2 * len(sos) + 1), xa.shape[0] - 1)
    return np.asarray(sig.sosfiltfilt(sos, xa, axis=0, padlen=padlen), dtype=float)


def channel_scale(x: FloatArray) -> float:
    """RMS of a signal, or 1 for an all-zero signal [signal unit]."""
    s = float(np.sqrt(np.mean(np.square(x))))
    return s if s > 0 and math.isfinite(s) else 1.0


def motion_bandwidth(q: FloatArray, ts: float, energy: float = 0.99) -> float:
    """The motion bandwidth f_m of a position signal [Hz]: the frequency below which a
    fraction ``energy`` of the energy of the linearly detrended position lies (periodogram),
    clipped to [0.1 Hz, Nyquist/20].

    q: positions (N,) or (N, k) [rad or m] (the columns' spectra are summed); ts [s]
    """
    qa = np.asarray(q, dtype=float)
    qa = qa.reshape(qa.shape[0], -1)
    d = sig.detrend(qa, axis=0, type="linear")
    spec = np.sum(np.abs(np.fft.rfft(d, axis=0)) ** 2, axis=1)
    freqs = np.fft.rfftfreq(qa.shape[0], ts)
    total = float(spec[1:].sum())
    nyq = 0.5 / ts
    if total <= 0:
        return nyq / 20
    cum = np.cumsum(spec[1:]) / total
    f = float(freqs[1:][np.searchsorted(cum, energy)])
    return float(min(max(f, 0.1), nyq / 20))


def default_position_cutoff(q: FloatArray, ts: float) -> float:
    """Default position-filter cut-off [Hz]: 10 × :func:`motion_bandwidth`, at most 0.4 ×
    Nyquist (the rule "5-10 × the motion bandwidth", upper end)."""
    return float(min(10.0 * motion_bandwidth(q, ts), 0.4 * 0.5 / ts))


def reweighted_scale(residual_rms: float, scale: float) -> float:
    """New channel scale after a first fit: the residual RMS, but not below 1e-6 × the
    first scale (a noise-free fit would otherwise blow the weights up) [channel unit]."""
    return max(residual_rms, 1e-6 * scale)


def reweighted_scales(
    residual: FloatArray, scales: Mapping[str, float], sizes: Mapping[str, int]
) -> dict[str, float]:
    """New channel scales from a stacked weighted residual (module doc).

    residual: the weighted residual, the channels' blocks one after another in the order
        of ``sizes`` [1]
    scales: the scales the residual was weighted with, per channel [channel unit]
    sizes: entries of each channel's block, in stacking order
    Returns the :func:`reweighted_scale` of each block's unweighted RMS [channel unit].
    """
    new: dict[str, float] = {}
    off = 0
    for c, k in sizes.items():
        rc = residual[off : off + k] * scales[c]
        off += k
        new[c] = reweighted_scale(channel_scale(rc), scales[c])
    return new


#: θ → (simulated outputs (N, n_out), their sensitivities ∂out/∂θ (N, n_out, p)) [SI]
SimulateFn = Callable[[FloatArray], tuple[FloatArray, FloatArray]]


def fit_weighted_channels(
    simulate: SimulateFn,
    split: ParameterSplit,
    measured: Mapping[str, FloatArray],
    rows: Mapping[str, slice],
    *,
    reweight: bool,
    max_iter: int,
    progress: TextIO | None,
    label: str,
) -> tuple[LSQResult, int, dict[str, float]]:
    """Levenberg–Marquardt fit of simulated channels to measured ones (module doc)::

        r = vec((y_c − ŷ_c(θ))/σ_c) stacked over the channels c of ``measured``

    simulate: see :data:`SimulateFn` [SI]
    split: the free parameters, their start values and bounds [SI]
    measured: measured channels, (N, k_c) each [channel unit]
    rows: columns of each channel in the simulated output
    reweight: after the first convergence set σ_c from the residuals
        (:func:`reweighted_scales`) and refit from the optimum
    max_iter, progress, label: see :func:`~wristdyn.identification.least_squares.
        levenberg_marquardt` (per pass)
    Returns ``(result of the last pass, iterations of all passes, final scales σ_c)``.
    """
    scales = {c: channel_scale(measured[c]) for c in measured}
    n_free = len(split.free)

    def residual(theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        out, dout = simulate(theta)
        rs = [((measured[c] - out[:, rows[c]]) / scales[c]).reshape(-1) for c in measured]
        js = [(-dout[:, rows[c], :] / scales[c]).reshape(-1, n_free) for c in measured]
        return np.concatenate(rs), np.vstack(js)

    def solve(theta0: FloatArray, pass_label: str) -> LSQResult:
        return levenberg_marquardt(
            residual,
            theta0,
            split.lower,
            split.upper,
            max_iter=max_iter,
            progress=progress,
            label=pass_label,
        )

    res = solve(split.theta0, label)
    iterations = res.iterations
    if reweight:
        sizes = {c: measured[c].size for c in measured}
        scales.update(reweighted_scales(res.residual, scales, sizes))
        res = solve(res.theta, f"{label} (reweighted)")
        iterations += res.iterations
    return res, iterations, scales
