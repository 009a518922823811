"""Output-error (OE) identification by multiple shooting, solved by IPOPT with exact
derivatives.

The model is simulated from the measured input (zero-order hold, RK4 with ``n_sub``
substeps per sample) and its position (and speed, if the trace has a measured ``velocity``
channel) is fitted to the measured one. Multiple shooting splits the trace into intervals
of ``interval`` samples; the state s_i at the start of each interval is a decision variable
next to the free parameters θ, and continuity constraints close the gaps::

    min_{θ, s_0..s_{K−1}}  ½ Σ_i Σ_k Σ_c ((y_c[k] − ŷ_c[k](s_i, θ))/σ_c)²
    s.t.  F_M(s_i, u_i, θ) − s_{i+1} = 0,   bounds on θ

At the solution the constraints hold, so the fitted trajectory is one simulation from s_0
with θ: multiple shooting changes the path of the solver (it starts on the measured
trajectory and does not lose an unstable or marginally stable model), not the optimum.
IPOPT (``casadi.nlpsol("ipopt")``) gets the exact gradient and constraint Jacobian from
CasADi's algorithmic differentiation, and as Hessian either the Gauss–Newton matrix
JᵀJ of the weighted residual (default) or the exact Hessian of the Lagrangian.

Channel scales σ_c start at the RMS of each measured channel and are re-estimated from the
residuals once (warm restart), as in :mod:`wristdyn.identification.closed_loop`.
Covariance: the constrained Gauss–Newton Hessian — with J the weighted-residual Jacobian and
C the constraint Jacobian over all decision variables, cov = σ̂²·[JᵀJ Cᵀ; C 0]⁻¹ (top-left
block), σ̂² = ‖r‖²/(n_r − p − n_x) (the parameters and the initial state are fitted).
"""

from __future__ import annotations

import contextlib
import io
import math
import time
from collections.abc import Mapping, Sequence
from typing import Any, TextIO

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import ConvergenceError, SpecError, TraceError
from wristdyn.identification.least_squares import condition_number
from wristdyn.identification.loop import LoopSimulator, rk4_step, substeps_for
from wristdyn.identification.models import IdentificationModel
from wristdyn.identification.problem import (
    channel_matrix,
    channel_scale,
    check_units,
    default_position_cutoff,
    fit_weighted_channels,
    require_channels,
    reweighted_scales,
    speed_estimate,
    split_parameters,
)
from wristdyn.identification.result import Comparison, IdentificationResult
from wristdyn.trace import Trace

FloatArray = NDArray[np.floating[Any]]


def _rk4_sample(model: IdentificationModel, ts: float, n_sub: int) -> ca.Function:
    """One sample: (x, u, w, p) -> (x(t_k+Ts), [q; v](t_k))."""
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.n_u)
    w = ca.SX.sym("w", model.n_q)
    p = ca.SX.sym("p", len(model.parameters()))
    xs = x
    for _ in range(n_sub):
        xs = rk4_step(model, xs, u, p, w, ts / n_sub)
    y = ca.vertcat(model.position(x), model.velocity(x))
    return ca.Function("oe_sample", [x, u, w, p], [xs, y], ["x", "u", "w", "p"], ["xn", "y"])


def _initial_nodes(
    model: IdentificationModel, q: FloatArray, v: FloatArray, nodes: Sequence[int]
) -> FloatArray:
    return np.column_stack([model.initial_state(q[k], v[k]) for k in nodes])


def _fit_single_shooting(
    trace: Trace,
    model: IdentificationModel,
    split: Any,
    channels: Sequence[str],
    n_sub: int,
    reweight: bool,
    max_iter: int,
    progress: TextIO | None,
) -> dict[str, Any]:
    """Single-shooting OE: LM on the open-loop simulation from rest at the first measured
    position, exact sensitivities from :class:`LoopSimulator` (compiled)."""
    n = model.n_q
    sim = LoopSimulator(model, trace.dt, None, free=split.free, n_sub=n_sub)
    u = channel_matrix(trace, "input", model.n_u)
    load = channel_matrix(trace, "load", n) if "load" in trace else None
    q = channel_matrix(trace, "position", n)
    x0 = model.initial_state(q[0], np.zeros(n))
    meas = {"position": q}
    if "velocity" in channels:
        meas["velocity"] = channel_matrix(trace, "velocity", n)
    rows = {"position": slice(0, n), "velocity": slice(n, 2 * n)}

    def simulate(theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        out, dout = sim.run(u, x0, split.full_array(theta), load=load, sensitivities=True)
        assert dout is not None
        return out, dout

    res, iters, scales = fit_weighted_channels(
        simulate,
        split,
        meas,
        rows,
        reweight=reweight,
        max_iter=max_iter,
        progress=progress,
        label=f"output-error (single shooting) {model.name}",
    )
    out, _ = sim.run(u, x0, split.full_array(res.theta), load=load)
    return {
        "res": res,
        "iterations": iters,
        "scales": scales,
        "y": out[:, : 2 * n],
        "meas": meas,
        "x0": x0,
    }


def fit_output_error(
    trace: Trace,
    model: IdentificationModel,
    *,
    free: Sequence[str] | None = None,
    initial: Mapping[str, float] | None = None,
    fixed: Mapping[str, float] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    channels: Sequence[str] | None = None,
    interval: int = 50,
    n_sub: int | None = None,
    reweight: bool = True,
    max_iter: int = 300,
    tol: float = 1e-10,
    hessian: str = "gauss-newton",
    shooting: str = "auto",
    speed_cutoff: float | None = None,
    validate: Trace | None = None,
    progress: TextIO | None = None,
) -> IdentificationResult:
    """Output-error fit by multiple shooting with IPOPT (module doc).

    trace: channels time, position, input (force [N m or N], or motor voltages [V]),
        optional load and velocity
    model: the model; free, initial, fixed, bounds: see
        :func:`~wristdyn.identification.problem.split_parameters` [SI]
    channels: fitted channels, ``"position"`` and optionally ``"velocity"`` (default: both
        if the trace has a velocity channel, else position)
    interval: samples per shooting interval (≥ 2); the last ``N mod interval`` samples are
        not fitted
    n_sub: RK4 substeps per sample (default from the model's fastest rate)
    reweight: re-estimate the channel scales and re-solve once (module doc)
    max_iter, tol: IPOPT iteration limit and tolerance
    hessian: ``"gauss-newton"`` (JᵀJ of the weighted residual, exact first derivatives;
        the default, fast and positive semi-definite) or ``"exact"`` (CasADi's exact
        Hessian of the Lagrangian)
    shooting: ``"multiple"`` (IPOPT, module doc), ``"single"`` (Levenberg–Marquardt on
        one open-loop simulation from rest at the first measured position, exact
        sensitivities; the plant must not drift away over the trace), or ``"auto"``:
        multiple for a drive, single for a rig plant (whose stiff tendon and current
        states, invisible in the position, make the multiple-shooting NLP converge poorly)
    speed_cutoff: cut-off of the speed estimate used for the initial node velocities and
        the speed errors [Hz] (default :func:`default_position_cutoff`)
    validate: a second trace; its initial state is fitted with θ held at the optimum, then
        the errors are computed on it
    progress: stream for IPOPT's iteration log (None: silent)
    Raises :class:`TraceError` (missing channel, units, too short), :class:`SpecError`
    (bad options) and :class:`ConvergenceError` with IPOPT's return status.
    """
    t_start = time.perf_counter()
    method = "output-error"
    if channels is None:
        channels = ("position", "velocity") if "velocity" in trace else ("position",)
    bad = sorted(set(channels) - {"position", "velocity"})
    if bad or "position" not in channels:
        raise SpecError(
            f"{method}: channels must be 'position' and optionally 'velocity', got {list(channels)}"
        )
    require_channels(trace, ["position", "input", *channels], method)
    check_units(trace, model, ["position", "input", "velocity", "load"])
    if hessian not in ("gauss-newton", "exact"):
        raise SpecError(f"{method}: hessian must be 'gauss-newton' or 'exact', got {hessian!r}")
    if interval < 2:
        raise SpecError(f"{method}: interval must be >= 2 samples, got {interval}")
    split = split_parameters(model, free, initial, fixed, bounds)
    ts = trace.dt
    n_sub_v = int(n_sub) if n_sub is not None else substeps_for(model, ts)
    if shooting not in ("auto", "multiple", "single"):
        raise SpecError(f"{method}: shooting must be auto, multiple or single, got {shooting!r}")
    if shooting == "auto":
        from wristdyn.identification.models import PlantModel

        shooting = "single" if isinstance(model, PlantModel) else "multiple"
    if shooting == "single":
        return _single_result(
            trace,
            model,
            split,
            channels,
            n_sub_v,
            reweight,
            max_iter,
            progress,
            validate,
            speed_cutoff,
            t_start,
        )
    step = _rk4_sample(model, ts, n_sub_v)
    solver_log = io.StringIO()

    def solve(
        tr: Trace,
        theta0: FloatArray,
        fit_theta: bool,
        scales: dict[str, float] | None,
    ) -> dict[str, Any]:
        n_k = len(tr)
        n_int = n_k // interval
        if n_int < 1:
            raise TraceError(
                f"{method}: trace {tr.source!r} has {n_k} samples, fewer than one shooting "
                f"interval ({interval})"
            )
        used = n_int * interval
        q = channel_matrix(tr, "position", model.n_q)
        fc = speed_cutoff if speed_cutoff is not None else default_position_cutoff(q, tr.dt)
        v_est = speed_estimate(q, tr.dt, fc)
        meas = {"position": q}
        if "velocity" in channels:
            meas["velocity"] = channel_matrix(tr, "velocity", model.n_q)
        u = channel_matrix(tr, "input", model.n_u)[:used]
        w = (
            channel_matrix(tr, "load", model.n_q)[:used]
            if "load" in tr
            else np.zeros((used, model.n_q))
        )
        sc = dict(scales) if scales is not None else {c: channel_scale(meas[c]) for c in meas}
        acc = step.mapaccum("oe_interval", interval, 1)
        f_all = acc.map(n_int)
        nx, npf = model.nx, len(split.free)
        th_scale = np.where(np.abs(theta0) > 0, np.abs(theta0), 1.0)
        z_th = ca.MX.sym("th", npf)  # scaled parameters
        nodes = list(range(0, used, interval))
        x_guess = _initial_nodes(model, q, v_est, nodes)
        x_max = np.max(np.abs(x_guess), axis=1)
        x_scale = np.where(x_max > 1e-9, x_max, 1.0)
        z_s = ca.MX.sym("s", nx, n_int)  # scaled node states
        s = z_s * ca.DM(x_scale)
        theta = z_th * ca.DM(th_scale)
        p_full: Any = ca.DM(split.full.array)
        if npf:
            parts = [p_full[i] for i in range(p_full.numel())]
            for j, i in enumerate(split.free_index):
                parts[i] = theta[j]
            p_full = ca.vertcat(*parts)
        u_blocks = ca.DM(u.T.reshape(model.n_u, n_int * interval, order="F"))
        w_blocks = ca.DM(w.T.reshape(model.n_q, n_int * interval, order="F"))
        # map over intervals: inputs are horizontally stacked per interval
        res = f_all(s, u_blocks, w_blocks, p_full)
        x_end, y_sim = res[0], res[1]  # x_end: nx x (interval*n_int), y: 2n_q x (...)
        ends = x_end[:, [interval * (i + 1) - 1 for i in range(n_int)]]
        g = ca.vec(ends[:, :-1] - s[:, 1:]) / ca.repmat(ca.DM(x_scale), n_int - 1, 1)
        n = model.n_q
        resid = []
        for c, rows in (("position", slice(0, n)), ("velocity", slice(n, 2 * n))):
            if c in meas:
                ym = ca.DM(meas[c][:used].T)
                resid.append(ca.vec((ym - y_sim[rows, :]) / sc[c]))
        r = ca.vertcat(*resid)
        r_names = list(range(r.numel()))
        obj = 0.5 * ca.sumsqr(r)
        z = ca.vertcat(z_th, ca.vec(z_s))
        lbz = np.concatenate([split.lower / th_scale, np.full(nx * n_int, -np.inf)])
        ubz = np.concatenate([split.upper / th_scale, np.full(nx * n_int, np.inf)])
        th0s = theta0 / th_scale
        if not fit_theta:
            lbz[:npf] = th0s
            ubz[:npf] = th0s
        z0 = np.concatenate([th0s, (x_guess / x_scale[:, None]).reshape(-1, order="F")])
        opts = {
            "ipopt.max_iter": max_iter,
            "ipopt.tol": tol,
            "ipopt.acceptable_tol": 1e-8,
            "ipopt.print_level": 5 if progress is not None else 0,
            "print_time": False,
            "ipopt.sb": "yes",
        }
        nlp = {"x": z, "f": obj, "g": g}
        if hessian == "gauss-newton":
            lam_f = ca.MX.sym("lam_f")
            lam_g = ca.MX.sym("lam_g", g.numel())
            jr = ca.jacobian(r, z)
            # a small proximal term keeps the steps bounded in directions the outputs do not
            # see (states fixed only by the continuity constraints); it changes the steps,
            # not the solution
            prox = 1e-8 * float(len(r_names)) * ca.DM.eye(z.numel())
            hgn = lam_f * ca.triu(ca.mtimes(jr.T, jr) + prox)
            opts["hess_lag"] = ca.Function(
                "nlp_hess_l",
                [z, ca.MX(0, 1), lam_f, lam_g],
                [hgn],
                ["x", "p", "lam_f", "lam_g"],
                ["triu_hess_gamma_x_x"],
            )
        solver = ca.nlpsol("oe", "ipopt", nlp, opts)
        out = io.StringIO()
        with contextlib.redirect_stdout(out) if progress is None else contextlib.nullcontext():
            sol = solver(x0=z0, lbx=lbz, ubx=ubz, lbg=0.0, ubg=0.0)
        stats = solver.stats()
        solver_log.write(out.getvalue())
        status = str(stats.get("return_status", "unknown"))
        if not stats.get("success", False):
            raise ConvergenceError(
                f"{method} {model.name}: IPOPT did not converge on {tr.source!r}: status "
                f"{status!r} after {stats.get('iter_count', '?')} iterations"
            )
        zs = np.array(sol["x"]).reshape(-1)
        th = zs[:npf] * th_scale
        s_opt = zs[npf:].reshape(nx, n_int, order="F") * x_scale[:, None]
        # residual and Jacobians at the optimum, for the covariance
        jac_fn = ca.Function("oe_jac", [z], [r, ca.jacobian(r, z), g, ca.jacobian(g, z)])
        r_v, j_v, _, c_v = (np.array(a) for a in jac_fn(zs))
        y_fn = ca.Function("oe_y", [z], [y_sim])
        y_opt = np.array(y_fn(zs)).T
        return {
            "theta": th,
            "s": s_opt,
            "r": r_v.reshape(-1),
            "J": j_v,
            "C": c_v,
            "scales": sc,
            "status": status,
            "iterations": int(stats.get("iter_count", 0)),
            "used": used,
            "y": y_opt,
            "v_est": v_est[:used],
            "th_scale": th_scale,
            "x_scale": x_scale,
            "meas": meas,
        }

    sol = solve(trace, split.theta0, True, None)
    iterations = sol["iterations"]
    if reweight:
        sizes = {c: sol["used"] * model.n_q for c in sol["meas"]}
        scales = reweighted_scales(sol["r"], sol["scales"], sizes)
        sol = solve(trace, sol["theta"], True, scales)
        iterations += sol["iterations"]
    npf = len(split.free)
    nx = model.nx
    r_v, j_v, c_v = sol["r"], sol["J"], sol["C"]
    n_r = r_v.size
    dof = max(n_r - npf - nx, 1)
    s2 = float(r_v @ r_v) / dof
    h = j_v.T @ j_v
    kkt = np.block([[h, c_v.T], [c_v, np.zeros((c_v.shape[0], c_v.shape[0]))]])
    try:
        kinv = np.linalg.pinv(kkt, rcond=1e-14, hermitian=True)
    except np.linalg.LinAlgError:  # pragma: no cover - pinv's SVD failing
        kinv = np.full_like(kkt, np.nan)
    cov_s = s2 * kinv[:npf, :npf]
    th_scale = sol["th_scale"]
    cov = cov_s * np.outer(th_scale, th_scale)
    sigma = np.sqrt(np.maximum(np.diag(cov), 0.0))
    # condition number of the reduced Jacobian of the free parameters (null space of C)
    try:
        _, sv, vt = np.linalg.svd(c_v, full_matrices=True)
        rank = int(np.sum(sv > sv.max() * 1e-12)) if sv.size else 0
        zbasis = vt[rank:].T
        j_red = j_v @ zbasis
        cond = condition_number(j_red)
    except np.linalg.LinAlgError:  # pragma: no cover
        cond = math.inf
    used = sol["used"]
    n = model.n_q
    y = sol["y"]
    q_meas = channel_matrix(trace, "position", n)[:used]
    u_meas = channel_matrix(trace, "input", model.n_u)[:used]
    v_meas = sol["meas"]["velocity"][:used] if "velocity" in sol["meas"] else sol["v_est"]
    fit_cmp = Comparison(
        trace.time[:used],
        {"position": q_meas, "velocity": v_meas},
        {"position": y[:, :n], "velocity": y[:, n : 2 * n]},
        {"position": model.position_unit, "velocity": model.velocity_unit},
        trace.source,
    )
    val_cmp = None
    if validate is not None:
        require_channels(validate, ["position", "input", *channels], f"{method} validation")
        check_units(validate, model, ["position", "input", "velocity", "load"])
        vsol = solve(validate, sol["theta"], False, sol["scales"])
        vu = vsol["used"]
        vq = channel_matrix(validate, "position", n)[:vu]
        vv = vsol["meas"]["velocity"][:vu] if "velocity" in vsol["meas"] else vsol["v_est"]
        val_cmp = Comparison(
            validate.time[:vu],
            {"position": vq, "velocity": vv},
            {"position": vsol["y"][:, :n], "velocity": vsol["y"][:, n : 2 * n]},
            {"position": model.position_unit, "velocity": model.velocity_unit},
            validate.source,
        )
    del u_meas
    # free-run check: one simulation from the fitted initial state (continuity holds)
    x0 = sol["s"][:, 0]
    sim = LoopSimulator(model, ts, None, n_sub=n_sub_v)
    u_all = channel_matrix(trace, "input", model.n_u)[:used]
    load = channel_matrix(trace, "load", n)[:used] if "load" in trace else None
    out, _ = sim.run(u_all, x0, split.full_array(sol["theta"]), load=load)
    free_run_gap = float(np.max(np.abs(out[:, :n] - y[:, :n])))
    options: dict[str, Any] = {
        "channels": list(sol["meas"]),
        "channel_scales": dict(sol["scales"]),
        "interval": interval,
        "intervals": used // interval,
        "samples_used": used,
        "n_sub": n_sub_v,
        "integrator": "rk4 (zero-order-hold input)",
        "shooting": "multiple",
        "solver": f"ipopt (casadi nlpsol), {hessian} Hessian, exact first derivatives",
        "max_iter": max_iter,
        "tol": tol,
        "reweight": reweight,
        "start": {nm: float(split.full[nm]) for nm in split.free},
    }
    return IdentificationResult(
        method=method,
        model=model.name,
        parameters=split.fitted(sol["theta"]),
        sigma=sigma,
        covariance=cov,
        fixed=split.fixed(),
        relative_errors=fit_cmp.errors(),
        validation_errors=None if val_cmp is None else val_cmp.errors(),
        condition_number=cond,
        residual_variance=s2,
        wall_time=time.perf_counter() - t_start,
        iterations=iterations,
        status=sol["status"],
        options=options,
        sources=(trace.source,) + (() if validate is None else (validate.source,)),
        fit=fit_cmp,
        validation=val_cmp,
        extra={
            "initial_state": sol["s"][:, 0].tolist(),
            "free_run_max_position_gap": free_run_gap,
        },
    )


def _single_result(
    trace: Trace,
    model: IdentificationModel,
    split: Any,
    channels: Sequence[str],
    n_sub: int,
    reweight: bool,
    max_iter: int,
    progress: TextIO | None,
    validate: Trace | None,
    speed_cutoff: float | None,
    t_start: float,
) -> IdentificationResult:
    from wristdyn.identification.least_squares import gauss_newton_covariance

    n = model.n_q
    sol = _fit_single_shooting(trace, model, split, channels, n_sub, reweight, max_iter, progress)
    res = sol["res"]
    cov, s2 = gauss_newton_covariance(res.residual, res.jacobian)

    def comparison(tr: Trace, y: FloatArray) -> Comparison:
        q = channel_matrix(tr, "position", n)
        if "velocity" in tr:
            v = channel_matrix(tr, "velocity", n)
        else:
            fc = speed_cutoff if speed_cutoff is not None else default_position_cutoff(q, tr.dt)
            v = speed_estimate(q, tr.dt, fc)
        return Comparison(
            tr.time,
            {"position": q, "velocity": v},
            {"position": y[:, :n], "velocity": y[:, n : 2 * n]},
            {"position": model.position_unit, "velocity": model.velocity_unit},
            tr.source,
        )

    fit_cmp = comparison(trace, sol["y"])
    val_cmp = None
    if validate is not None:
        require_channels(validate, ["position", "input"], "output-error validation")
        check_units(validate, model, ["position", "input", "velocity", "load"])
        vsim = LoopSimulator(model, validate.dt, None, n_sub=n_sub)
        vq = channel_matrix(validate, "position", n)
        vload = channel_matrix(validate, "load", n) if "load" in validate else None
        vout, _ = vsim.run(
            channel_matrix(validate, "input", model.n_u),
            model.initial_state(vq[0], np.zeros(n)),
            split.full_array(res.theta),
            load=vload,
        )
        val_cmp = comparison(validate, vout[:, : 2 * n])
    options: dict[str, Any] = {
        "shooting": "single",
        "channels": list(sol["meas"]),
        "channel_scales": dict(sol["scales"]),
        "n_sub": n_sub,
        "integrator": "rk4 (zero-order-hold input)",
        "solver": "Levenberg-Marquardt, exact sensitivities (compiled mapaccum)",
        "max_iter": max_iter,
        "reweight": reweight,
        "start": {nm: float(split.full[nm]) for nm in split.free},
    }
    return IdentificationResult(
        method="output-error",
        model=model.name,
        parameters=split.fitted(res.theta),
        sigma=np.sqrt(np.diag(cov)),
        covariance=cov,
        fixed=split.fixed(),
        relative_errors=fit_cmp.errors(),
        validation_errors=None if val_cmp is None else val_cmp.errors(),
        condition_number=condition_number(res.jacobian),
        residual_variance=s2,
        wall_time=time.perf_counter() - t_start,
        iterations=sol["iterations"],
        status=res.status,
        options=options,
        sources=(trace.source,) + (() if validate is None else (validate.source,)),
        fit=fit_cmp,
        validation=val_cmp,
        extra={"initial_state": np.asarray(sol["x0"]).tolist()},
    )
