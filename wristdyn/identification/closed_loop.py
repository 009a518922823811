"""Closed-loop output-error (CLOE) identification.

The trace was recorded under a known controller (:class:`CascadeController`). The model
and the controller are simulated together from the recorded reference (and known load),
and the free parameters θ minimise the weighted output error of the simulated command
(force) and position against the measured ones::

    min_θ  Σ_k Σ_c ‖(y_c[k] − ŷ_c[k](θ))/σ_c‖²,    c ∈ {position, input} (+ velocity)

by Levenberg–Marquardt (:mod:`wristdyn.identification.least_squares`) with the exact
Jacobian ∂ŷ/∂θ from forward sensitivities of the discrete closed loop
(:mod:`wristdyn.identification.loop`: mapaccum over samples, compiled C). The channel
scales σ_c start at the RMS of each measured channel and are re-estimated from the
residuals after the first convergence (then the fit restarts from the optimum), so the
Gauss–Newton covariance ``σ̂²(JᵀJ)⁻¹`` uses each channel's own noise level.

The simulated loop sees no measurement noise: with noise in the real loop the measured
command also holds the controller's response to that noise, which shows as (coloured)
residual; the estimate stays consistent because the noise does not depend on θ.
The plant starts at rest at the first measured position with the controller at rest.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any, TextIO

import numpy as np
from numpy.typing import NDArray

from wristdyn.identification.controller import CascadeController
from wristdyn.identification.least_squares import condition_number, gauss_newton_covariance
from wristdyn.identification.loop import LoopSimulator
from wristdyn.identification.models import IdentificationModel
from wristdyn.identification.problem import (
    channel_matrix,
    check_sampling,
    check_units,
    default_position_cutoff,
    fit_weighted_channels,
    require_channels,
    speed_estimate,
    split_parameters,
)
from wristdyn.identification.result import Comparison, IdentificationResult
from wristdyn.trace import Trace

FloatArray = NDArray[np.floating[Any]]

#: channels fitted by default
DEFAULT_CHANNELS = ("position", "input")


def _inputs(trace: Trace, model: IdentificationModel) -> tuple[FloatArray, FloatArray | None]:
    ref = channel_matrix(trace, "reference", model.n_q)
    load = channel_matrix(trace, "load", model.n_q) if "load" in trace else None
    return ref, load


def _x0(trace: Trace, model: IdentificationModel) -> FloatArray:
    q0 = channel_matrix(trace, "position", model.n_q)[0]
    return model.initial_state(q0, np.zeros(model.n_q))


def _out_slices(model: IdentificationModel) -> dict[str, slice]:
    n, nu = model.n_q, model.n_u
    return {
        "position": slice(0, n),
        "velocity": slice(n, 2 * n),
        "input": slice(2 * n, 2 * n + nu),
    }


def simulate_closed_loop(sim: LoopSimulator, trace: Trace, p: FloatArray) -> dict[str, FloatArray]:
    """Simulate the loop of ``sim`` from the trace's reference (and load) with full
    parameter vector p [SI]; returns position, velocity, input as (N, k) arrays [SI]."""
    ref, load = _inputs(trace, sim.model)
    out, _ = sim.run(ref, _x0(trace, sim.model), p, load=load)
    return {k: out[:, s] for k, s in _out_slices(sim.model).items()}


def compare(
    trace: Trace,
    model: IdentificationModel,
    simulated: Mapping[str, FloatArray],
    speed_cutoff: float | None = None,
) -> Comparison:
    """Measured vs simulated position, speed and force of a trace.

    The measured speed is the trace's ``velocity`` channel if present, else the
    :func:`~wristdyn.identification.problem.speed_estimate` of the measured position with
    cut-off ``speed_cutoff`` [Hz] (default :func:`default_position_cutoff`).
    """
    q = channel_matrix(trace, "position", model.n_q)
    if "velocity" in trace:
        v = channel_matrix(trace, "velocity", model.n_q)
    else:
        fc = speed_cutoff if speed_cutoff is not None else default_position_cutoff(q, trace.dt)
        v = speed_estimate(q, trace.dt, fc)
    u = channel_matrix(trace, "input", model.n_u)
    measured = {"position": q, "velocity": v, "force": u}
    mod = {
        "position": simulated["position"],
        "velocity": simulated["velocity"],
        "force": simulated["input"],
    }
    units = {
        "position": model.position_unit,
        "velocity": model.velocity_unit,
        "force": model.input_unit,
    }
    return Comparison(trace.time, measured, mod, units, trace.source)


def fit_closed_loop(
    trace: Trace,
    model: IdentificationModel,
    controller: CascadeController,
    *,
    free: Sequence[str] | None = None,
    initial: Mapping[str, float] | None = None,
    fixed: Mapping[str, float] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    channels: Sequence[str] = DEFAULT_CHANNELS,
    reweight: bool = True,
    n_sub: int | None = None,
    max_iter: int = 60,
    validate: Trace | None = None,
    progress: TextIO | None = None,
    compile: bool = True,
) -> IdentificationResult:
    """Closed-loop output-error fit (module doc).

    trace: channels time, position, input (force [N m or N], or motor voltages [V] for a
        rig), reference, optional load and velocity; sampled at ``controller.ts``
    model: the model; controller: the controller the trace was recorded under
    free, initial, fixed, bounds: see :func:`~wristdyn.identification.problem.
        split_parameters` [SI]
    channels: fitted channels among ``"position"``, ``"input"``, ``"velocity"``
    reweight: re-estimate the channel scales from the residuals and refit (module doc)
    n_sub: RK4 substeps per sample (default from the model's fastest rate)
    max_iter: Levenberg–Marquardt iteration limit (per pass)
    validate: a second trace (same controller) to compute validation errors on
    progress: stream for one line per iteration (None: silent)
    compile: compile the simulation (codegen)
    Raises :class:`TraceError` for a trace that lacks a channel or has the wrong sampling
    or units, :class:`ConvergenceError` (with the solver status) when the fit does not
    converge.
    """
    t_start = time.perf_counter()
    method = "closed-loop"
    allowed = {"position", "input", "velocity"}
    bad = sorted(set(channels) - allowed)
    if bad or not channels:
        from wristdyn.exceptions import SpecError

        raise SpecError(f"fitted channels must be among {sorted(allowed)}, got {list(channels)}")
    needed = ["position", "input", "reference", *(["velocity"] if "velocity" in channels else [])]
    require_channels(trace, needed, method)
    check_units(trace, model, [*needed, "load"])
    check_sampling(trace, controller.ts, "controller")
    if validate is not None:
        require_channels(validate, ["position", "input", "reference"], f"{method} validation")
        check_units(validate, model, ["position", "input", "reference", "load"])
        check_sampling(validate, controller.ts, "controller")
    split = split_parameters(model, free, initial, fixed, bounds)
    sim = LoopSimulator(
        model, controller.ts, controller, free=split.free, n_sub=n_sub, compile=compile
    )
    ref, load = _inputs(trace, model)
    x0 = _x0(trace, model)
    slices = _out_slices(model)
    measured = {
        c: channel_matrix(trace, c, model.n_u if c == "input" else model.n_q) for c in channels
    }

    def simulate(theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        out, dout = sim.run(ref, x0, split.full_array(theta), load=load, sensitivities=True)
        assert dout is not None
        return out, dout

    res, iterations, scales = fit_weighted_channels(
        simulate,
        split,
        measured,
        slices,
        reweight=reweight,
        max_iter=max_iter,
        progress=progress,
        label=f"{method} {model.name}",
    )
    passes = 2 if reweight else 1
    cov, s2 = gauss_newton_covariance(res.residual, res.jacobian)
    sigma = np.sqrt(np.diag(cov))
    p_fit = split.full_array(res.theta)
    plain = LoopSimulator(model, controller.ts, controller, n_sub=sim.n_sub, compile=compile)
    fit_cmp = compare(trace, model, simulate_closed_loop(plain, trace, p_fit))
    val_cmp = None
    if validate is not None:
        val_cmp = compare(validate, model, simulate_closed_loop(plain, validate, p_fit))
    wall = time.perf_counter() - t_start
    options: dict[str, Any] = {
        "controller": controller.to_dict(),
        "channels": list(channels),
        "channel_scales": dict(scales),
        "reweight": reweight,
        "n_sub": sim.n_sub,
        "integrator": "rk4",
        "max_iter": max_iter,
        "start": {n: float(split.full[n]) for n in split.free},
        "bounds": {
            n: [float(lo), float(hi)]
            for n, lo, hi in zip(split.free, split.lower, split.upper, strict=True)
        },
        "passes": passes,
    }
    return IdentificationResult(
        method=method,
        model=model.name,
        parameters=split.fitted(res.theta),
        sigma=sigma,
        covariance=cov,
        fixed=split.fixed(),
        relative_errors=fit_cmp.errors(),
        validation_errors=None if val_cmp is None else val_cmp.errors(),
        condition_number=condition_number(res.jacobian),
        residual_variance=s2,
        wall_time=wall,
        iterations=iterations,
        status=res.status,
        options=options,
        sources=(trace.source,) + (() if validate is None else (validate.source,)),
        fit=fit_cmp,
        validation=val_cmp,
        extra={"evaluations": res.evaluations, "cost": res.cost},
    )
