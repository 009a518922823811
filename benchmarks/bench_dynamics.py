"""Time one forward-dynamics evaluation of a rig by several routes (µs per call).

    python benchmarks/bench_dynamics.py [--json FILE] [--repeat N] [--rig NAME]

Routes, on the same URDF and the same state (q, v, τ):
  no-op call         ``functools.partial(int)()``: the floor of calling anything from Python
                     (the buffer trigger is such a partial); quoted, not subtracted
  pin.aba            Pinocchio's articulated-body algorithm called from Python
  casadi plain       the CasADi forward_dynamics (SX Function) called with numpy arrays
  compiled plain     the same, code-generated + gcc (wristdyn.codegen), numpy arrays
  compiled buffer    the compiled one through Function.buffer() (bare trigger)
  BufferedCall()     the same through wristdyn.codegen.BufferedCall.__call__
  mj_forward         MuJoCo's mj_forward on the model built from the URDF (does more than
                     ABA: position/velocity stages, passive forces, constraint solver)

Measuring sub-µs calls: each route is timed by ``timeit`` over loops of many calls with
the statement unrolled ``UNROLL`` times per loop pass; the per-call time is the loop time
divided by the number of calls ("raw", includes the loop's share). The bare loop (the
same unrolled loop around ``pass``) is timed too and quoted as its own row; "net" is raw
minus that loop share. Each repeat times every route once, interleaved, and the ratio to
pin.aba is taken within the repeat; the table reports medians over repeats (these shared
machines are noisy). Target: compiled fixed-base forward dynamics ≤ 0.2 µs per
evaluation (through the buffer, raw time), i.e. about 5x faster than pin.aba from Python.
"""

from __future__ import annotations

import argparse
import functools
import gc
import json
import os
import platform
import sys
import tempfile
import timeit
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin

from wristdyn.codegen import BufferedCall, compile_function, library_path
from wristdyn.model import load_rig

UNROLL = 20  # statements per loop pass
TARGET_US = 0.2  # compiled forward dynamics per evaluation [µs]
TARGET_SPEEDUP = 5.0  # vs pin.aba from Python


def _timer(stmt: str, names: dict[str, object]) -> timeit.Timer:
    """A timeit.Timer whose statement sees ``names`` as locals (no global lookups)."""
    setup = "\n".join(f"{k} = _ns[{k!r}]" for k in names)
    body = "\n".join([stmt] * UNROLL)
    return timeit.Timer(body, setup=setup, globals={"_ns": names})


def _per_call_us(timer: timeit.Timer, loops: int) -> float:
    return timer.timeit(loops) / (loops * UNROLL) * 1e6


def build_routes(rig_name: str, seed: int = 0) -> tuple[dict[str, tuple[str, dict]], dict]:
    """The routes to time: name → (statement, locals), and facts about the setup."""
    rig = load_rig(rig_name)
    n = rig.nq
    rng = np.random.default_rng(seed)
    q = rng.uniform(rig.lower, rig.upper)
    v = rng.uniform(-2.0, 2.0, n)
    tau = rng.uniform(-0.5, 0.5, n)
    model, data = rig.model, rig.data()
    a_ref = pin.aba(model, data, q, v, tau).copy()

    fd = rig.casadi.forward_dynamics
    fdc = compile_function(fd)
    compiled = fdc is not fd
    call = BufferedCall(fdc)
    for buf, val in zip(call.inputs, (q, v, tau), strict=True):
        buf[:] = val
    call()
    checks = {
        "casadi plain": np.asarray(fd(q, v, tau)).ravel(),
        "compiled plain": np.asarray(fdc(q, v, tau)).ravel(),
        "compiled buffer": call.outputs[0].copy(),
    }
    routes: dict[str, tuple[str, dict]] = {
        "bare loop (pass)": ("pass", {}),
        "no-op call": ("noop()", dict(noop=functools.partial(int))),
        "pin.aba": (
            "aba(model, data, q, v, tau)",
            dict(aba=pin.aba, model=model, data=data, q=q, v=v, tau=tau),
        ),
        "casadi plain": ("f(q, v, tau)", dict(f=fd, q=q, v=v, tau=tau)),
        "compiled plain": ("f(q, v, tau)", dict(f=fdc, q=q, v=v, tau=tau)),
        "compiled buffer": ("ev()", dict(ev=call.evaluate)),
        "BufferedCall()": ("call()", dict(call=call)),
    }
    mj_note = "mujoco not installed"
    try:
        import mujoco

        from wristdyn.mujoco_model import load_mujoco
    except ImportError:
        pass
    else:
        mjr = load_mujoco(rig, limits=False)
        mjr.data.qpos[:] = mjr.to_mujoco_q(q)
        mjr.data.qvel[:] = mjr.to_mujoco_v(v)
        mjr.data.qfrc_applied[:] = mjr.to_mujoco_v(tau)
        mujoco.mj_forward(mjr.model, mjr.data)
        checks["mj_forward"] = mjr.from_mujoco_v(mjr.data.qacc)
        routes["mj_forward"] = (
            "fwd(m, d)",
            dict(fwd=mujoco.mj_forward, m=mjr.model, d=mjr.data),
        )
        mj_note = f"mujoco {mujoco.__version__}"
    scale = max(np.abs(a_ref).max(), 1e-12)
    facts = {
        "rig": rig_name,
        "nq": n,
        "compiled": compiled,
        "library": str(library_path(fd)) if compiled else None,
        "max_rel_diff_vs_aba": {
            k: float(np.abs(a - a_ref).max() / scale) for k, a in checks.items()
        },
        "mujoco": mj_note,
    }
    return routes, facts


def _loops_for(timer: timeit.Timer, budget_s: float = 0.04) -> int:
    """Loop passes that take about budget_s [s] (calibrated once)."""
    passes = 1
    while True:
        t = timer.timeit(passes)
        if t > budget_s / 8 or passes >= 1 << 20:
            return max(1, int(passes * budget_s / max(t, 1e-9)))
        passes *= 4


def run(rig_name: str, repeat: int) -> dict:
    """Time every route ``repeat`` times, interleaved; medians of per-call µs and ratios."""
    routes, facts = build_routes(rig_name)
    timers = {k: _timer(stmt, names) for k, (stmt, names) in routes.items()}
    loops = {k: _loops_for(t) for k, t in timers.items()}
    raw: dict[str, list[float]] = {k: [] for k in timers}
    gc_was = gc.isenabled()
    gc.disable()
    try:
        for _ in range(repeat):
            for k, t in timers.items():
                raw[k].append(_per_call_us(t, loops[k]))
    finally:
        if gc_was:
            gc.enable()
    loop_us = np.array(raw["bare loop (pass)"])
    aba_us = np.array(raw["pin.aba"])
    rows = []
    for k, vals in raw.items():
        arr = np.array(vals)
        rows.append(
            {
                "route": k,
                "raw_us": float(np.median(arr)),
                "net_us": float(np.median(arr - loop_us)),
                "min_raw_us": float(arr.min()),
                "ratio_to_aba": float(np.median(arr / aba_us)),
                "calls_per_repeat": loops[k] * UNROLL,
            }
        )
    by = {r["route"]: r for r in rows}
    buf = by["compiled buffer"]
    met_abs = buf["raw_us"] <= TARGET_US
    met_rel = buf["ratio_to_aba"] <= 1.0 / TARGET_SPEEDUP
    return {
        "facts": facts,
        "repeat": repeat,
        "unroll": UNROLL,
        "rows": rows,
        "target": {
            "compiled_buffer_max_us": TARGET_US,
            "speedup_vs_aba": TARGET_SPEEDUP,
            "compiled_buffer_raw_us": buf["raw_us"],
            "compiled_buffer_speedup": 1.0 / buf["ratio_to_aba"],
            "met_us": bool(met_abs),
            "met_speedup": bool(met_rel),
            "met": bool(met_abs and met_rel),
        },
        "environment": {
            "python": sys.version.split()[0],
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "numpy": np.__version__,
            "casadi": ca.__version__,
            "pinocchio": pin.__version__,
        },
    }


def print_table(res: dict) -> None:
    f = res["facts"]
    print(
        f"forward dynamics, {f['rig']} (nq={f['nq']}), medians over {res['repeat']} repeats, "
        f"{res['unroll']} calls unrolled per loop pass"
    )
    print(f"compiled: {f['compiled']} ({f['library']}); {f['mujoco']}")
    print(
        "agreement with pin.aba at the bench state (max rel): "
        + ", ".join(f"{k} {v:.1e}" for k, v in f["max_rel_diff_vs_aba"].items())
    )
    print()
    print(f"{'route':<18} {'raw µs':>9} {'net µs':>9} {'min µs':>9} {'vs aba':>8} {'calls':>9}")
    for r in res["rows"]:
        print(
            f"{r['route']:<18} {r['raw_us']:>9.3f} {r['net_us']:>9.3f} {r['min_raw_us']:>9.3f} "
            f"{r['ratio_to_aba']:>8.3f} {r['calls_per_repeat']:>9d}"
        )
    t = res["target"]
    print()
    print(
        f"target: compiled buffer ≤ {t['compiled_buffer_max_us']} µs and ≥ "
        f"{t['speedup_vs_aba']:.0f}x faster than pin.aba; "
        f"measured {t['compiled_buffer_raw_us']:.3f} µs "
        f"raw, {t['compiled_buffer_speedup']:.1f}x → "
        f"{'MET' if t['met'] else 'NOT MET'} (µs: {'yes' if t['met_us'] else 'no'}, "
        f"speed-up: {'yes' if t['met_speedup'] else 'no'})"
    )
    print("raw = loop time / calls (includes the loop's share); net = raw − bare loop share")


def write_json_atomic(path: Path, payload: dict) -> None:
    """Write payload as JSON to path via a temporary file in the same folder + rename."""
    path = path.resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(payload, fh, indent=2)
            fh.write("\n")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", type=Path, help="also write the numbers to this JSON file")
    p.add_argument("--repeat", type=int, default=9, help="repeats per route (default 9)")
    p.add_argument("--rig", default="spherical_wrist_3dof", help="rig name or URDF path")
    args = p.parse_args(argv)
    if args.repeat < 1:
        p.error("--repeat must be ≥ 1")
    res = run(args.rig, args.repeat)
    print_table(res)
    if args.json:
        write_json_atomic(args.json, res)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
