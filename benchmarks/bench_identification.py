"""Closed-loop output-error benchmark: 25 s at 1 kHz (25 000 samples) of a 1-DOF drive
under a cascade PID, noisy and encoder-quantised, 6 parameters (inertia and asymmetric
Coulomb + viscous + offset; ``--friction coulomb-viscous`` for 4).

Compared on the same synthetic problem, same start (truth × 1.5), same weighted residual:

* wristdyn: :func:`wristdyn.identification.fit_closed_loop` — compiled mapaccum closed
  loop with exact forward sensitivities, Levenberg–Marquardt (target ≤ 5 s wall);
* peer: ``mujoco.sysid`` if it can be imported with its optimiser. In mujoco 4.0.1 the
  module exists but its package imports nothing unless the ``mujoco[sysid]`` extra
  (absl-py, tabulate, ...) is installed; then the LABELLED FALLBACK is
  ``scipy.optimize.least_squares`` (trf, finite-difference '2-point' Jacobian) on the same
  compiled residual, and, as a second fallback, ``mujoco.minimize.least_squares`` (the
  Levenberg–Marquardt that mujoco.sysid drives, finite-difference Jacobian), both
  without sensitivities.

Prints per-parameter errors and σ side by side and the ratios (peer / wristdyn) of wall
time, parameter error and σ; ``--json FILE`` writes the same numbers.

    python benchmarks/bench_identification.py [--friction asymmetric] [--json out.json]
"""

from __future__ import annotations

import argparse
import io
import json
import time
from typing import Any

import numpy as np


def _peer_status() -> str:
    try:
        import mujoco.sysid as sysid
    except ImportError as exc:
        return f"mujoco.sysid not importable ({exc})"
    if not hasattr(sysid, "optimize"):
        try:
            from mujoco.sysid._src import optimize  # noqa: F401
        except ImportError as exc:
            return (
                "mujoco.sysid exists in mujoco 4.0.1 but is unusable here: its optimiser "
                f"needs the mujoco[sysid] extra ({exc})"
            )
    return "available"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--friction", default="asymmetric", choices=("asymmetric", "coulomb-viscous"))
    ap.add_argument("--duration", type=float, default=25.0, help="trace length [s]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="write the results to this file")
    ap.add_argument("--skip-mujoco-minimize", action="store_true")
    args = ap.parse_args(argv)

    from scipy.optimize import least_squares

    from wristdyn.identification import LoopSimulator, fit_closed_loop
    from wristdyn.identification.least_squares import gauss_newton_covariance
    from wristdyn.identification.synthetic import drive_example

    ex = drive_example(args.friction, duration=args.duration, noisy=True, seed=args.seed)
    tr, model, ctl = ex.trace, ex.model, ex.controller
    free = model.default_free()
    start = {n: 1.5 * ex.true[n] for n in free}
    print(f"problem: {model.name}, {len(tr)} samples at {1 / tr.dt:g} Hz, {len(free)} parameters")

    # ---- wristdyn (first call compiles and caches; the timed call is the second)
    t0 = time.perf_counter()
    fit_closed_loop(tr, model, ctl, initial=start)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    ours = fit_closed_loop(tr, model, ctl, initial=start)
    t_ours = time.perf_counter() - t0
    print(f"wristdyn closed-loop OE: {t_ours:.3f} s wall (first call incl. compile {first:.2f} s)")

    # ---- the same weighted residual, simulation only (compiled), for the peers
    scales = ours.options["channel_scales"]
    sim = LoopSimulator(model, ctl.ts, ctl)
    ref = tr["reference"]
    x0 = model.initial_state([tr["position"][0]], [0.0])
    q_meas, u_meas = tr["position"], tr["input"]
    names = model.parameters().names
    idx = [names.index(n) for n in free]
    p_base = model.parameters().array.copy()
    n_calls = {"n": 0}

    def residual(theta: np.ndarray) -> np.ndarray:
        n_calls["n"] += 1
        p = p_base.copy()
        p[idx] = theta
        out, _ = sim.run(ref, x0, p)
        return np.concatenate(
            [(q_meas - out[:, 0]) / scales["position"], (u_meas - out[:, 2]) / scales["input"]]
        )

    theta0 = np.array([start[n] for n in free])
    lo = np.array([0.0 if n != "offset" else -np.inf for n in free])
    lo[free.index("inertia")] = 1e-12
    hi = np.full(len(free), np.inf)
    residual(theta0)  # compile outside the timing

    status = _peer_status()
    print(f"mujoco.sysid: {status}")
    peers: dict[str, dict[str, Any]] = {}
    n_calls["n"] = 0
    t0 = time.perf_counter()
    sp = least_squares(
        residual,
        theta0,
        jac="2-point",
        bounds=(lo, hi),
        method="trf",
        x_scale="jac",
        xtol=1e-10,
        ftol=1e-10,
        gtol=1e-10,
    )
    t_sp = time.perf_counter() - t0
    cov_sp, _ = gauss_newton_covariance(sp.fun, sp.jac)
    peers["scipy least_squares (fallback, FD Jacobian)"] = {
        "theta": sp.x,
        "sigma": np.sqrt(np.diag(cov_sp)),
        "wall_s": t_sp,
        "residual_evaluations": n_calls["n"],
        "status": str(sp.message),
    }
    if not args.skip_mujoco_minimize:
        from mujoco import minimize

        def vres(x: np.ndarray) -> np.ndarray:
            x2 = np.atleast_2d(x.T).T if x.ndim == 1 else x
            return np.column_stack([residual(x2[:, k]) for k in range(x2.shape[1])])

        n_calls["n"] = 0
        t0 = time.perf_counter()
        x_mj, _ = minimize.least_squares(
            theta0,
            vres,
            bounds=[np.maximum(lo, -1e3), np.full(len(free), 1e3)],
            verbose=0,
            max_iter=200,
            output=io.StringIO(),
            x_scale="jac",
        )
        t_mj = time.perf_counter() - t0
        r_mj = residual(x_mj)
        j_mj = np.column_stack(
            [
                (residual(x_mj + h) - r_mj) / h[k]
                for k, h in enumerate(np.diag(np.maximum(np.abs(x_mj), 1e-6) * 1e-7))
            ]
        )
        cov_mj, _ = gauss_newton_covariance(r_mj, j_mj)
        peers["mujoco.minimize.least_squares (fallback, FD Jacobian)"] = {
            "theta": x_mj,
            "sigma": np.sqrt(np.diag(cov_mj)),
            "wall_s": t_mj,
            "residual_evaluations": n_calls["n"],
            "status": "done",
        }

    true = np.array([ex.true[n] for n in free])
    err_ours = np.abs(ours.parameters.array - true)
    print()
    head = f"{'parameter':14s} {'true':>10s} {'wristdyn':>11s} {'sigma':>9s}"
    for k in peers:
        head += f" | {k.split(' ')[0]:>14s} {'sigma':>9s}"
    print(head)
    for i, n in enumerate(free):
        line = f"{n:14s} {true[i]:10.5g} {ours[n]:11.6g} {ours.sigma_of(n):9.2g}"
        for v in peers.values():
            line += f" | {v['theta'][i]:14.6g} {v['sigma'][i]:9.2g}"
        print(line)
    result: dict[str, Any] = {
        "problem": {
            "model": model.name,
            "samples": len(tr),
            "parameters": list(free),
            "true": dict(zip(free, true.tolist(), strict=True)),
            "start": start,
            "noise": dict(tr.meta),
        },
        "mujoco_sysid": status,
        "wristdyn": {
            "theta": ours.parameters.array.tolist(),
            "sigma": ours.sigma.tolist(),
            "wall_s": t_ours,
            "first_call_with_compile_s": first,
            "iterations": ours.iterations,
            "status": ours.status,
            "evaluations": ours.extra["evaluations"],
        },
        "peers": {},
    }
    print()
    for k, v in peers.items():
        err = np.abs(v["theta"] - true)
        ratios = {
            "wall_time": v["wall_s"] / t_ours,
            "max_rel_param_error": float(np.max(err / np.abs(true)))
            / max(float(np.max(err_ours / np.abs(true))), 1e-300),
            "sigma_mean": float(np.mean(v["sigma"] / ours.sigma)),
        }
        print(
            f"{k}: wall {v['wall_s']:.2f} s ({v['residual_evaluations']} simulations); ratios "
            f"peer/wristdyn: wall time {ratios['wall_time']:.1f}x, max rel. parameter error "
            f"{ratios['max_rel_param_error']:.2f}x, sigma {ratios['sigma_mean']:.2f}x"
        )
        result["peers"][k] = {
            "theta": np.asarray(v["theta"]).tolist(),
            "sigma": np.asarray(v["sigma"]).tolist(),
            "wall_s": v["wall_s"],
            "residual_evaluations": v["residual_evaluations"],
            "status": v["status"],
            "ratios_peer_over_wristdyn": ratios,
        }
    print(
        f"wristdyn: max rel. parameter error {float(np.max(err_ours / np.abs(true))):.3g}, "
        f"target wall <= 5 s: {'met' if t_ours <= 5.0 else 'MISSED'} ({t_ours:.2f} s)"
    )
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(result, fh, indent=2, default=str)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
