"""IDIM-LS: inverse dynamic identification model, least squares (Gautier's method).

For a 1-DOF drive the measured force obeys (sign convention of
:mod:`wristdyn.friction.base`)::

    y = u + w = inertia·a + r(v; θ_f),        r = −τ_f

with u the actuator force [N m or N] (for a zero-order-hold input, the mean of the two
samples around t_k, see ``input_timing``), w a known load, v and a the speed and acceleration.
For a friction law linear in its parameters (Coulomb + viscous + offset, asymmetric),
``y = W θ`` with W = [a, −Y(v)] (Y the law's regressor).

Data processing, in this order:

1. zero-phase Butterworth low-pass of the measured position (``sosfiltfilt``, order
   ``position_order``, cut-off ``position_cutoff``; default 10 × the motion bandwidth of
   :func:`~wristdyn.identification.problem.motion_bandwidth`, at most 0.4 × Nyquist — the
   usual "5-10 × the motion bandwidth" rule at its upper end);
2. central differences: ``v[k] = (q[k+1] − q[k−1])/(2Ts)``,
   ``a[k] = (q[k+1] − 2q[k] + q[k−1])/Ts²``;
3. parallel filtering and decimation of every column of W and of y alike: zero-phase
   Butterworth low-pass (order ``parallel_order``) at ``0.8·fs/(2·nd)`` then keeping every
   nd-th sample; default ``nd = max(1, floor(0.8·(fs/2)/position_cutoff))`` so that the
   parallel filter passes the band the position filter kept; ``trim`` samples are dropped at
   each end (filter transients; at least 1, the ends have no central difference);
4. least squares ``θ = argmin ‖y − Wθ‖`` (QR through ``numpy.linalg.lstsq``) with::

       σ̂² = ‖y − Wθ‖²/(r − p),   cov = σ̂²(WᵀW)⁻¹,   σ_i % = 100·σ_i/|θ_i|,
       relative error = 100·‖y − Wθ‖/‖y‖,   cond(W) (columns scaled to unit norm; raw too)

A law that is nonlinear in its parameters (Stribeck) is fitted by Gauss–Newton on the same
filtered and decimated residual (IDIM-NLS; exact Jacobian by CasADi); LuGre has an internal
state and needs the output-error method.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Any, TextIO

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import SpecError
from wristdyn.friction import LinearFrictionLaw
from wristdyn.identification.least_squares import (
    condition_number,
    gauss_newton_covariance,
    levenberg_marquardt,
)
from wristdyn.identification.models import DriveModel, IdentificationModel
from wristdyn.identification.problem import (
    ParameterSplit,
    channel_matrix,
    check_units,
    default_position_cutoff,
    require_channels,
    split_parameters,
    zero_phase_lowpass,
)
from wristdyn.identification.result import Comparison, IdentificationResult, relative_error
from wristdyn.trace import Trace

FloatArray = NDArray[np.floating[Any]]


def derivatives(q: FloatArray, ts: float) -> tuple[FloatArray, FloatArray]:
    """Central differences of a position (N,) [rad or m], ts [s]: (v, a) [/s, /s²]; the end
    samples repeat their neighbours (they are trimmed by IDIM)."""
    v = np.empty_like(q)
    a = np.empty_like(q)
    v[1:-1] = (q[2:] - q[:-2]) / (2 * ts)
    a[1:-1] = (q[2:] - 2 * q[1:-1] + q[:-2]) / ts**2
    v[0], v[-1] = v[1], v[-2]
    a[0], a[-1] = a[1], a[-2]
    return v, a


def default_decimation(fs: float, position_cutoff: float) -> int:
    """``max(1, floor(0.8·(fs/2)/position_cutoff))`` [1] (fs, cut-off [Hz])."""
    return max(1, math.floor(0.8 * (fs / 2) / position_cutoff))


def parallel_decimate(x: FloatArray, nd: int, ts: float, order: int, trim: int) -> FloatArray:
    """Zero-phase low-pass at 0.8·fs/(2·nd) (none for nd = 1), drop ``trim`` samples at
    each end, keep every nd-th sample (axis 0)."""
    y = zero_phase_lowpass(x, ts, 0.8 / (2 * nd * ts), order) if nd > 1 else np.array(x)
    n = y.shape[0]
    if 2 * trim >= n:
        raise SpecError(f"IDIM: trim={trim} removes every one of the {n} samples")
    return y[trim : n - trim : nd]


def _inverse_model(model: DriveModel, split: ParameterSplit) -> tuple[ca.Function, int]:
    """``g(v, a, θ_free) -> (ŷ, ∂ŷ/∂θ_free)`` per sample (SX), ŷ = inertia·a + r(v)."""
    v = ca.SX.sym("v")
    a = ca.SX.sym("a")
    th = ca.SX.sym("th", len(split.free))
    p = ca.SX(split.full.array)
    for j, i in enumerate(split.free_index):
        p[i] = th[j]
    pf = ca.vertcat(*[p[i] for i in range(1, p.numel())])
    tau, _ = model.friction_torque(v, pf)
    yhat = p[0] * a - tau
    f = ca.Function("idim_model", [v, a, th], [yhat, ca.jacobian(yhat, th)])
    return f, len(split.free)


def fit_idim(
    trace: Trace,
    model: IdentificationModel,
    *,
    free: Sequence[str] | None = None,
    initial: Mapping[str, float] | None = None,
    fixed: Mapping[str, float] | None = None,
    position_cutoff: float | None = None,
    filter_position: bool = True,
    position_order: int = 4,
    decimation: int | None = None,
    parallel_order: int = 8,
    trim: int | None = None,
    input_timing: str = "zoh",
    validate: Trace | None = None,
    max_iter: int = 100,
    progress: TextIO | None = None,
) -> IdentificationResult:
    """IDIM-LS fit of a 1-DOF drive (module doc).

    trace: channels time, position [rad or m], input (force [N m or N]), optional load
    model: a :class:`DriveModel` (its friction law sets the regressor)
    free: parameters to fit (default all but the Stribeck exponent); fixed: values of the
        others [SI]; initial: start values (nonlinear laws only) [SI]
    position_cutoff: position filter cut-off [Hz] (default: module doc)
    filter_position: False skips step 1 (e.g. noise-free data)
    position_order: Butterworth order of the position filter
    decimation: nd (default: module doc); 1 disables parallel filtering and decimation
    parallel_order: Butterworth order of the parallel filter
    trim: samples dropped at each end before decimation (default
        ``max(1, 3·nd + 3·ceil(1/(position_cutoff·Ts)))`` with filtering, else 1)
    input_timing: ``"zoh"`` — input sample k is applied over [t_k, t_k+1) (the wristdyn
        simulation convention, and a DAQ writing its output at each tick): the central
        differences at t_k see the mean ``(u[k−1] + u[k])/2``, which is used as y;
        ``"sampled"`` — the input is an instantaneous sample at t_k, used as it is
    validate: a second trace on which the identified inverse model is evaluated
    max_iter, progress: Gauss–Newton settings (nonlinear laws)
    Raises :class:`SpecError` for a model IDIM cannot fit (a rig plant, LuGre),
    :class:`TraceError` for a missing channel or wrong units.
    """
    t_start = time.perf_counter()
    method = "idim-ls"
    if not isinstance(model, DriveModel):
        raise SpecError(
            f"{method} fits a 1-DOF drive model ('drive' or 'prismatic-drive'), not "
            f"{model.name}; use output-error or closed-loop for a rig plant"
        )
    if model.is_lugre:
        raise SpecError(
            f"{method}: LuGre friction has an internal state; use output-error or closed-loop"
        )
    require_channels(trace, ["position", "input"], method)
    check_units(trace, model, ["position", "input", "load"])
    if input_timing not in ("zoh", "sampled"):
        raise SpecError(f"{method}: input_timing must be 'zoh' or 'sampled', got {input_timing!r}")
    split = split_parameters(model, free, initial, fixed)
    ts = trace.dt
    fs = 1.0 / ts
    q_raw = channel_matrix(trace, "position", 1)[:, 0]
    fc = position_cutoff if position_cutoff is not None else default_position_cutoff(q_raw, ts)
    if filter_position and not 0 < fc < fs / 2:
        raise SpecError(f"{method}: position_cutoff {fc!r} Hz must lie in (0, {fs / 2:g}) Hz")
    nd = int(decimation) if decimation is not None else default_decimation(fs, fc)
    if nd < 1:
        raise SpecError(f"{method}: decimation must be >= 1, got {nd}")
    if trim is None:
        trim = max(1, 3 * nd + 3 * math.ceil(1.0 / (fc * ts))) if filter_position else 1
    trim = max(1, int(trim))
    linear = isinstance(model.friction, LinearFrictionLaw)

    def columns(tr: Trace) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        q = channel_matrix(tr, "position", 1)[:, 0]
        qf = zero_phase_lowpass(q, tr.dt, fc, position_order) if filter_position else q
        v, a = derivatives(qf, tr.dt)
        y = channel_matrix(tr, "input", 1)[:, 0].copy()
        if "load" in tr:
            y = y + channel_matrix(tr, "load", 1)[:, 0]
        if input_timing == "zoh":
            y[1:] = 0.5 * (y[1:] + y[:-1])
        return q, qf, v, a, y

    _, _, v, a, y = columns(trace)
    names = split.full.names
    all_idx = list(range(len(names)))
    fixed_idx = [i for i in all_idx if i not in split.free_index]

    def regressor(v_: FloatArray, a_: FloatArray) -> FloatArray:
        assert isinstance(model.friction, LinearFrictionLaw)
        fric = -np.asarray(model.friction.regressor(v_, smooth=model.smooth, eps=model.eps))
        return np.column_stack([a_, fric.reshape(len(v_), -1)])

    def decim(x: FloatArray) -> FloatArray:
        return parallel_decimate(x, nd, ts, parallel_order, trim)

    iterations = 0
    status = "least_squares"
    if linear:
        w_full = regressor(v, a)
        y_adj = y - w_full[:, fixed_idx] @ split.full.array[fixed_idx]
        wd = decim(w_full[:, split.free_index])
        yd = decim(y_adj)
        theta, *_ = np.linalg.lstsq(wd, yd, rcond=None)
        resid = yd - wd @ theta
        jac = wd
        yhat_d = yd - resid
        y_meas_d = yd
    else:
        g, _ = _inverse_model(model, split)
        gm = g.map(len(v))

        def residual(theta_: FloatArray) -> tuple[FloatArray, FloatArray]:
            yh, jh = gm(v, a, theta_)
            yh = np.asarray(yh).reshape(-1)
            jh = np.asarray(jh).reshape(len(theta_), -1, order="F").T
            return decim(y) - decim(yh), -decim(jh)

        res = levenberg_marquardt(
            residual,
            split.theta0,
            split.lower,
            split.upper,
            max_iter=max_iter,
            progress=progress,
            label=f"{method} (nonlinear) {model.name}",
        )
        theta, resid, jac = res.theta, res.residual, -res.jacobian
        iterations, status = res.iterations, res.status
        y_meas_d = decim(y)
        yhat_d = y_meas_d - resid
    n_r, n_p = jac.shape
    cov, s2 = gauss_newton_covariance(resid, jac)
    sigma = np.sqrt(np.diag(cov))
    p_fit = split.full_array(theta)
    t_d = decim(trace.time)
    fit_cmp = Comparison(
        t_d,
        {"force": y_meas_d[:, None]},
        {"force": yhat_d[:, None]},
        {"force": model.input_unit},
        trace.source,
    )
    val_cmp = None
    if validate is not None:
        require_channels(validate, ["position", "input"], f"{method} validation")
        check_units(validate, model, ["position", "input", "load"])
        _, _, vv, av, yv = columns(validate)
        if linear:
            yhat_v = regressor(vv, av) @ p_fit
        else:
            gfull, _ = _inverse_model(model, split)
            yhat_v = np.asarray(gfull.map(len(vv))(vv, av, theta)[0]).reshape(-1)
        vt = validate.dt
        trim_v = min(trim, (len(validate) - 1) // 2)
        yv_d = parallel_decimate(yv, nd, vt, parallel_order, trim_v)
        yh_d = parallel_decimate(yhat_v, nd, vt, parallel_order, trim_v)
        val_cmp = Comparison(
            parallel_decimate(validate.time, nd, vt, parallel_order, trim_v),
            {"force": yv_d[:, None]},
            {"force": yh_d[:, None]},
            {"force": model.input_unit},
            validate.source,
        )
    col_norm = np.linalg.norm(jac, axis=0)
    raw_cond = float(np.linalg.cond(jac)) if np.all(col_norm > 0) else math.inf
    options: dict[str, Any] = {
        "position_filter": {
            "enabled": filter_position,
            "type": "butterworth, zero-phase (sosfiltfilt)",
            "order": position_order,
            "cutoff_hz": fc,
        },
        "derivatives": "central differences",
        "input_timing": input_timing,
        "parallel_filter": {
            "type": "butterworth, zero-phase (sosfiltfilt), then downsampling",
            "order": parallel_order,
            "cutoff_hz": 0.8 * fs / (2 * nd) if nd > 1 else None,
            "decimation": nd,
        },
        "trim": trim,
        "friction_form": f"smooth, eps={model.eps}" if model.smooth else "exact",
        "solver": "numpy.linalg.lstsq" if linear else "Levenberg-Marquardt (IDIM-NLS)",
        "samples_used": n_r,
    }
    return IdentificationResult(
        method=method,
        model=model.name,
        parameters=split.fitted(theta),
        sigma=sigma,
        covariance=cov,
        fixed=split.fixed(),
        relative_errors={"force": relative_error(y_meas_d, yhat_d)},
        validation_errors=None if val_cmp is None else val_cmp.errors(),
        condition_number=condition_number(jac),
        residual_variance=s2,
        wall_time=time.perf_counter() - t_start,
        iterations=iterations,
        status=status,
        options=options,
        sources=(trace.source,) + (() if validate is None else (validate.source,)),
        fit=fit_cmp,
        validation=val_cmp,
        extra={
            "condition_number_raw": raw_cond,
            "rows": n_r,
            "columns": n_p,
            "motion_bandwidth_hz": fc / 10.0 if position_cutoff is None else None,
        },
    )
