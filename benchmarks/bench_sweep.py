"""Throughput of wristdyn sweeps (runs per second) and their overhead over the compiled
batch called directly.

    python benchmarks/bench_sweep.py [--json FILE] [--runs N] [--chunk N] [--rig NAME]
                                     [--duration S]

Routes, on the same closed-loop runs (cascade, sine reference, pot/tach noise, metrics
rms/max error):
  direct      ``ClosedLoop.simulate_batch`` on chunk-size parameter sets with
              pre-generated noise, in this process: the compiled batch alone
  serial      ``run_sweep(serial=True)``: the same through the sweep machinery (plan,
              per-run seeded noise, metrics, Parquet partitions), no Dask
  dask 1      ``run_sweep`` on a local Dask cluster of 1 worker process
  dask 2      the same with 2 worker processes
Direct and serial are measured ``--repeat`` times, interleaved with the Dask routes, and
their medians reported. Dask workers are warmed first (each builds the loop and loads the
compiled library), so the rates are steady-state; the cold wall time (cluster start,
worker imports and builds) is reported beside them. Ratios are taken within one run of
the script (these shared machines are noisy): overhead = direct rate / route rate,
speedup = dask 2 / dask 1.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any


def bench_spec(rig: str, runs: int, chunk: int, duration: float) -> Any:
    from wristdyn.closed_loop import rig_plant
    from wristdyn.sweep import spec_from_dict

    joint = rig_plant(rig).joint_names[0]
    return spec_from_dict(
        {
            "sweep": {
                "name": "bench",
                "rig": rig,
                "seed": 5,
                "chunk_size": chunk,
                "samples": runs,
            },
            "scenario": {
                "kind": "closed_loop",
                "controller": "cascade",
                "duration": duration,
                "reference": {
                    "kind": "sine",
                    "unit": "deg",
                    "amplitude": {joint: 20.0},
                    "omega": 2.0,
                },
                "noise": {"pot": {"value": 0.05, "unit": "deg"}, "tach": 0.05},
            },
            "parameter": [
                {
                    "name": "coulomb",
                    "target": f"joint.{joint}.coulomb",
                    "unit": "mN m",
                    "distribution": {"kind": "uniform", "low": 0.1, "high": 3.0},
                }
            ],
            "metrics": {"record": ["rms_error", "max_error"]},
        }
    )


def direct_rate(spec: Any) -> float:
    """Runs/s of the compiled batch called directly (module doc)."""
    from wristdyn.sweep import make_plan
    from wristdyn.sweep.scenario import ChunkTask, scenario_for

    plan = make_plan(spec)
    sc = scenario_for(spec, 0, plan.groups[0])
    sc.warm()
    tasks = [ChunkTask.from_plan(plan, c) for c in plan.chunks]
    inputs = [(sc.parameter_sets(t.values), sc.noise(t.seed_noise)) for t in tasks]
    sc.loop.simulate_batch(sc.x0, sc.reference, inputs[0][0], noise=inputs[0][1])
    t0 = time.perf_counter()
    for P, nz in inputs:
        sc.loop.simulate_batch(sc.x0, sc.reference, P, noise=nz)
    return plan.n_runs / (time.perf_counter() - t0)


def _warm_worker(spec: Any) -> str:
    from wristdyn.sweep import make_plan
    from wristdyn.sweep.scenario import scenario_for

    plan = make_plan(spec)
    scenario_for(spec, 0, plan.groups[0]).warm()
    return "ok"


def sweep_rate(spec: Any, workers: int | None) -> dict[str, float]:
    """Runs/s of run_sweep, serial (workers None) or on a local cluster (warmed)."""
    from wristdyn.sweep import run_sweep

    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    try:
        t0 = time.perf_counter()
        if workers is None:
            run_sweep(spec, tmp / "warm", serial=True, progress=None)  # builds + loads once
            res = run_sweep(spec, tmp / "timed", serial=True, progress=None)
            return {"runs_per_second": res.runs_per_second}
        from distributed import Client

        from wristdyn.sweep import local_cluster

        cluster = local_cluster(workers)
        client = Client(cluster)
        try:
            client.run(_warm_worker, spec)
            cold = time.perf_counter() - t0
            res = run_sweep(spec, tmp / "timed", client=client, progress=None)
        finally:
            client.close()
            cluster.close()
        return {
            "runs_per_second": res.runs_per_second,
            "startup_seconds": cold,
            "task_seconds_per_run": res.compute_seconds / res.runs_computed,
        }
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", type=Path, help="also write the numbers to this JSON file")
    p.add_argument("--runs", type=int, default=256, help="runs per route (default 256)")
    p.add_argument("--chunk", type=int, default=16, help="runs per task (default 16)")
    p.add_argument("--rig", default="tendon_rig_1dof")
    p.add_argument("--duration", type=float, default=1.0, help="run length [s] (default 1)")
    p.add_argument("--repeat", type=int, default=3, help="repeats of direct/serial (median)")
    a = p.parse_args()
    spec = bench_spec(a.rig, a.runs, a.chunk, a.duration)
    # direct and serial interleaved, medians over repeats; each Dask route once, between
    directs, serials = [], []
    d1 = d2 = {}
    for r in range(a.repeat):
        directs.append(direct_rate(spec))
        serials.append(sweep_rate(spec, None)["runs_per_second"])
        if r == 0:
            d1 = sweep_rate(spec, 1)
            directs.append(direct_rate(spec))
            d2 = sweep_rate(spec, 2)
    direct = statistics.median(directs)
    serial = {"runs_per_second": statistics.median(serials)}
    res: dict[str, Any] = {
        "rig": a.rig,
        "runs": a.runs,
        "chunk_size": a.chunk,
        "duration_s": a.duration,
        "ticks_per_run": round(a.duration / 1e-3),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "direct_runs_per_second": direct,
        "direct_runs_per_second_all": directs,
        "serial_runs_per_second": serial["runs_per_second"],
        "dask1_runs_per_second": d1["runs_per_second"],
        "dask2_runs_per_second": d2["runs_per_second"],
        "dask1_startup_seconds": d1["startup_seconds"],
        "dask2_startup_seconds": d2["startup_seconds"],
        "dask1_task_seconds_per_run": d1["task_seconds_per_run"],
        "overhead_serial_vs_direct": direct / serial["runs_per_second"],
        "overhead_dask1_vs_direct": direct / d1["runs_per_second"],
        "overhead_dask2_vs_direct_per_worker": 2 * direct / d2["runs_per_second"],
        "speedup_dask2_vs_dask1": d2["runs_per_second"] / d1["runs_per_second"],
        # share of the 1-worker wall time not spent inside the tasks (scheduling, transfer)
        "dask1_outside_task_share": 1.0 - d1["task_seconds_per_run"] * d1["runs_per_second"],
    }
    print(
        f"sweep throughput, {a.rig}, {a.runs} runs of {a.duration:g} s "
        f"({res['ticks_per_run']} ticks), chunk {a.chunk}, {os.cpu_count()} cores"
    )
    print(f"{'route':28s} {'runs/s':>9s} {'vs direct':>10s}")
    for label, key in (
        ("direct compiled batch", "direct_runs_per_second"),
        ("run_sweep serial", "serial_runs_per_second"),
        ("run_sweep dask, 1 worker", "dask1_runs_per_second"),
        ("run_sweep dask, 2 workers", "dask2_runs_per_second"),
    ):
        print(f"{label:28s} {res[key]:9.1f} {res[key] / direct:10.2f}")
    print(
        f"overhead (direct/route): serial {res['overhead_serial_vs_direct']:.2f}x, dask 1 "
        f"worker {res['overhead_dask1_vs_direct']:.2f}x, dask 2 workers per worker "
        f"{res['overhead_dask2_vs_direct_per_worker']:.2f}x; speedup 2 vs 1 worker "
        f"{res['speedup_dask2_vs_dask1']:.2f}x; cluster start + warm-up "
        f"{res['dask1_startup_seconds']:.1f} s (1 worker), {res['dask2_startup_seconds']:.1f} s "
        "(2 workers)"
    )
    print(
        f"dask 1 worker: {1e3 * res['dask1_task_seconds_per_run']:.2f} ms per run inside the "
        f"tasks vs {1e3 / direct:.2f} ms direct; time outside the tasks (scheduling, "
        f"transfer, writing) {100 * res['dask1_outside_task_share']:.1f} % of the wall time"
    )
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        tmp = a.json.with_name(f".{a.json.name}.tmp")
        tmp.write_text(json.dumps(res, indent=2) + "\n")
        os.replace(tmp, a.json)
        print(f"wrote {a.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
