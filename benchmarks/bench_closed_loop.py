"""Time the closed-loop 3-DOF wrist over 10 s: wristdyn (compiled) against the same rig
generated in MuJoCo, each at its step size, with its accuracy against a tight reference.

    python benchmarks/bench_closed_loop.py [--quick] [--json FILE] [--repeat N]

Scenario (the same for every route): the spherical wrist with its drive train as built
by ``rig_plant("spherical_wrist_3dof")`` (six LO-COG gearmotors with armature inductance,
coupling matrix R with the idler terms, 5 N pretension), every tendon given a lost
length (slack) of ``LOST_LENGTH`` = 0.2 mm after pretensioning, so the slack deadband is
entered and left throughout the run; joint and motor Coulomb + viscous friction; the
joint cascade (:func:`wristdyn.closed_loop.cascade_controller`) at 1 kHz tracking
q_ref = (0.15 sin ωt, 0.4 sin(ωt + 1), −0.4 sin(ωt + 2)) rad, ω = 2π·0.2 rad/s, for
10 s (10 000 ticks) from rest at home.

Routes
  wristdyn simulate()   ``ClosedLoop.simulate``: the whole run as one compiled CasADi
                        Function (mapaccum over the ticks), called through bound
                        buffers, plus building the Trace. Plant: the CasADi plant of
                        :class:`wristdyn.plant.Plant` with the parameters that are not
                        varied (friction, damping) folded into the code; tendon k and
                        slack stay parameters (the batch varies them).
  wristdyn run Function the same compiled run Function called alone (what simulate()
                        spends in C), inputs bound once; for RK4 with 1 and 2 substeps
                        per tick and symplectic Euler with 2 (the first is the headline),
                        and once with every plant parameter symbolic (not --quick).
  wristdyn tick chain   diagnostic: the engine's own tick Function chained by a
                        two-level mapaccum that keeps only the final state and the
                        logged outputs (since the engine's run does the same in blocks
                        of 100 ticks, the two should now time alike).
  wristdyn batch        ``ClosedLoop.simulate_batch`` over ``BATCH`` parameter sets
                        (tendon slack U(0, 0.4 mm) and stiffness × U(0.5, 2) per tendon,
                        seeded), serial and with 2 threads (--quick: threads only); and
                        the batch Function alone.
  MuJoCo closed loop    :func:`wristdyn.mujoco_wrist.build_mujoco_wrist` (dcmotor
                        actuators, fixed tendons with a two-value springlength deadband,
                        joint friction loss and damping), the controller's compiled CasADi
                        step called from Python once per tick, then ``mj_step`` with
                        ``nstep`` = Ts / timestep, per integrator and timestep.
  MuJoCo physics alone  ``mj_step(m, d, N)`` in one call at constant ±5 V, no controller
                        and no Python per tick: the floor of any MuJoCo closed loop at
                        that timestep.

Accuracy: the largest joint-angle difference over the 10 s [rad].
  wristdyn: against the same plant and controller with RK4 at n_sub = 50 (20 with
  --quick) substeps per tick (uncompiled); its own convergence is quoted (n_sub/2 vs n_sub).
  MuJoCo: against the same MuJoCo model with RK4 at 1e-4 s (2.5e-4 s with --quick):
  the integration error of each MuJoCo route, and against the wristdyn reference
  (integration + modelling differences, see :mod:`wristdyn.mujoco_wrist`).
  A tight cvodes reference on the smooth plant is not used: its tanh friction and
  smooth tension (width 10 µm) move the stick phases by ~1e-3 rad within 1 s, more than
  the integration errors compared here (checked when writing this benchmark).
  "Equal accuracy": for a wristdyn route with error ε, the fastest MuJoCo route whose
  integration error is ≤ ε (if none reaches ε, the most accurate one, flagged).

Timing: wall time of one call (every route called once untimed first, so libraries are
loaded and buffers touched), gc off. The single-run and MuJoCo routes are timed
``--repeat`` times interleaved, and MuJoCo/wristdyn ratios are taken within each repeat
(median reported); the batches are timed afterwards, ``--batch-repeat`` times, on their
own (they move gigabytes of memory, which would disturb the other routes). Tables report
medians and minima. The machine's load average is recorded: these shared machines are
noisy, the absolute numbers move with load, the ratios less.

Targets (issue text): wristdyn ≥ 1000x real time on one core (10 s in ≤ 10 ms); a batch
of 100 runs with different parameters in ≤ 2 s; faster than MuJoCo at equal accuracy.
Each is printed MET or NOT MET with the measured number.
"""

from __future__ import annotations

import argparse
import fnmatch
import gc
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from wristdyn.closed_loop import cascade_controller, rig_plant, sensed_plant
from wristdyn.codegen import BufferedCall, compile_function
from wristdyn.plant import Plant
from wristdyn.simulation import ClosedLoop, Controller, SimOptions, plant_from_expressions
from wristdyn.simulation import Plant as SimPlant

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_dynamics import write_json_atomic

RIG = "spherical_wrist_3dof"
DURATION = 10.0  # simulated time [s]
TS = 1e-3  # controller sample time [s]
LOST_LENGTH = 2e-4  # tendon slack after pretensioning [m]
OMEGA = 2 * np.pi * 0.2  # reference frequency [rad/s]
AMPLITUDE = (0.15, 0.4, -0.4)  # reference amplitudes Y, Z, X [rad]
PHASE = (0.0, 1.0, 2.0)  # reference phases [rad]
BATCH = 100
BATCH_SEED = 20240611
SLACK_RANGE = (0.0, 4e-4)  # batch: tendon slack [m]
STIFFNESS_FACTOR = (0.5, 2.0)  # batch: tendon stiffness factor [1]
FREE_PARAMETERS = ("tendon.*.k", "tendon.*.slack")
FLAGS = ("-O3", "-march=native")
#: (method, n_sub) of the wristdyn routes; the first is the headline
WD_ROUTES = (("rk4", 1), ("rk4", 2), ("symplectic_euler", 2))
MJ_ROUTES = (
    ("euler", 1e-3),
    ("euler", 5e-4),
    ("implicitfast", 1e-3),
    ("implicitfast", 5e-4),
    ("rk4", 1e-3),
    ("rk4", 5e-4),
    ("rk4", 2.5e-4),
)
MJ_ROUTES_QUICK = (("euler", 1e-3), ("implicitfast", 1e-3), ("rk4", 1e-3))
TARGET_RUN_S = 10e-3  # 10 s simulated in ≤ 10 ms (1000x real time)
TARGET_BATCH_S = 2.0


# --------------------------------------------------------------------------------------
# the scenario
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Scenario:
    """Everything a route needs: plant, sensed (folded) plant, controller, x0, reference,
    parameters."""

    plant: Plant
    sim_plant: SimPlant
    controller: Controller
    x0: np.ndarray
    reference: np.ndarray
    p: np.ndarray  # sim_plant parameters [SI]
    p_full: Any  # the plant's full NamedVector with the same values


def folded_plant(plant: Plant, free: Sequence[str]) -> SimPlant:
    """The sensed plant (outputs pot.<joint> [rad], tach.<tendon> [rad/s]) with every
    parameter not matching a pattern in ``free`` folded into the expressions."""
    pv = plant.parameters()
    names = [n for n in pv.names if any(fnmatch.fnmatch(n, pat) for pat in free)]
    x = ca.SX.sym("x", plant.nx)
    u = ca.SX.sym("u", plant.m)
    pf = ca.SX.sym("p", len(names))
    full = ca.vertcat(*[pf[names.index(n)] if n in names else ca.SX(pv[n]) for n in pv.names])
    q, _, _, om, _ = plant.split(x)
    return plant_from_expressions(
        x,
        u,
        pf,
        plant.xdot_expr(x, u, full),
        ca.vertcat(q, om),
        states=tuple(zip(plant.state_names, plant.state_units, strict=True)),
        inputs=tuple((n, "V") for n in plant.input_names),
        outputs=tuple((f"pot.{j}", "rad") for j in plant.joint_names)
        + tuple((f"tach.{t}", "rad/s") for t in plant.tendon_names),
        params=pv.subset(names),
        positions=tuple(n for n in plant.state_names if n.startswith(("q.", "theta_m."))),
        name="wrist_bench",
    )


def scenario() -> Scenario:
    """The benchmark scenario of the module docstring."""
    plant = rig_plant(RIG)
    sim = folded_plant(plant, FREE_PARAMETERS)
    slack = {f"tendon.{t}.slack": LOST_LENGTH for t in plant.tendon_names}
    k = round(DURATION / TS)
    t = np.arange(k) * TS
    ref = np.stack(
        [a * np.sin(OMEGA * t + ph) for a, ph in zip(AMPLITUDE, PHASE, strict=True)], axis=1
    )
    return Scenario(
        plant=plant,
        sim_plant=sim,
        controller=cascade_controller(plant),
        x0=plant.initial_state(),
        reference=ref,
        p=sim.params.replace(**slack).array,
        p_full=plant.parameters().replace(**slack),
    )


def batch_parameters(sc: Scenario, n: int, seed: int) -> np.ndarray:
    """n parameter sets of the sim plant: per tendon slack U(SLACK_RANGE) [m] and
    stiffness = nominal × U(STIFFNESS_FACTOR)."""
    rng = np.random.default_rng(seed)
    names = sc.sim_plant.params.names
    base = sc.sim_plant.params.array
    sets = np.tile(base, (n, 1))
    for i, name in enumerate(names):
        if name.endswith(".slack"):
            sets[:, i] = rng.uniform(*SLACK_RANGE, n)
        elif name.endswith(".k"):
            sets[:, i] = base[i] * rng.uniform(*STIFFNESS_FACTOR, n)
    return sets


def joint_angles(trace: Any, plant: Plant) -> np.ndarray:
    """(K, n) joint angles [rad] from a trace logging outputs or states."""
    names = [f"pot.{j}" if f"pot.{j}" in trace else f"q.{j}" for j in plant.joint_names]
    return np.stack([trace[n] for n in names], axis=1)


# --------------------------------------------------------------------------------------
# wristdyn routes
# --------------------------------------------------------------------------------------


def run_inputs(sc: Scenario, p: np.ndarray | None = None) -> list[np.ndarray]:
    """Flat inputs of the engine's run Function (x0, xc0, R, Noise, p, pc)."""
    k = sc.reference.shape[0]
    ny = sc.sim_plant.ny
    pc = sc.controller.params.array
    return [
        np.ascontiguousarray(a, dtype=float).ravel()
        for a in (
            sc.x0,
            sc.controller.state0(),
            sc.reference,
            np.zeros((k, ny)),
            sc.p if p is None else p,
            pc if pc.size else np.zeros(1),
        )
    ]


#: the bound calls whose bare triggers are timed: a trigger does not keep its buffers alive
_ALIVE: list[BufferedCall] = []


def bound_call(fun: Any, inputs: Sequence[np.ndarray], flags: Sequence[str]) -> BufferedCall:
    """fun compiled (disk cache) and bound to buffers holding ``inputs`` (kept alive for
    the process: the timed trigger ``call.evaluate`` does not hold them)."""
    call = BufferedCall(compile_function(fun, flags=tuple(flags)))
    for buf, a in zip(call.inputs, inputs, strict=True):
        buf[:] = a
    _ALIVE.append(call)
    return call


def tick_chain(loop: ClosedLoop, n_ticks: int, block: int = 100) -> Any:
    """The loop's tick chained over n_ticks by two mapaccum levels that return only the
    final (x, xc) and the logged outputs of every tick (diagnostic route)."""
    if n_ticks % block:
        raise ValueError(f"n_ticks {n_ticks} is not a multiple of the block {block}")
    tick = loop.tick
    sizes = [(tick.size1_in(i), tick.size2_in(i)) for i in range(6)]

    def syms(cols: int) -> list[Any]:
        names = ["x", "xc", "r", "noise", "p", "pc"]
        return [
            ca.MX.sym(nm, r, cols if i in (2, 3) else c)
            for i, (nm, (r, c)) in enumerate(zip(names, sizes, strict=True))
        ]

    a = syms(block)
    xs, xcs, outs = tick.mapaccum(f"{tick.name()}_blk", block, 2)(*a)
    blk = ca.Function(f"{tick.name()}_blk{block}", a, [xs[:, -1], xcs[:, -1], outs])
    b = syms(n_ticks)
    xs, xcs, outs = blk.mapaccum(f"{blk.name()}_acc", n_ticks // block, 2)(*b)
    return ca.Function(f"chain{n_ticks}_{tick.name()}", b, [xs[:, -1], xcs[:, -1], outs])


# --------------------------------------------------------------------------------------
# timing
# --------------------------------------------------------------------------------------


def timed(fn: Callable[[], Any]) -> tuple[float, Any]:
    """(wall time [s], result) of one call with gc off."""
    was = gc.isenabled()
    gc.disable()
    try:
        t0 = time.perf_counter()
        out = fn()
        return time.perf_counter() - t0, out
    finally:
        if was:
            gc.enable()


def max_err(a: np.ndarray, b: np.ndarray) -> float:
    """Largest absolute difference [same unit]."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def run(quick: bool, repeat: int, batch_repeat: int, log: Callable[[str], None]) -> dict[str, Any]:
    """Build every route, compute the references, time the routes (see the module
    docstring); ``repeat`` repeats for the single runs, ``batch_repeat`` for the batches."""
    load_before = os.getloadavg()
    sc = scenario()
    plant, sim, ct = sc.plant, sc.sim_plant, sc.controller
    k = sc.reference.shape[0]
    facts: dict[str, Any] = {
        "rig": RIG,
        "duration_s": DURATION,
        "ticks": k,
        "controller_ts_s": TS,
        "lost_length_m": LOST_LENGTH,
        "states": plant.nx,
        "controller_states": ct.nxc,
        "free_parameters": list(sim.params.names),
        "flags": list(FLAGS),
        "batch": BATCH,
        "quick": quick,
    }

    # ---- references --------------------------------------------------------------------
    n_ref = 20 if quick else 50
    log(f"wristdyn reference: RK4, n_sub {n_ref} and {n_ref // 2}, uncompiled ...")
    ref_opts = {"log": ("outputs",), "compile": False}
    q_ref = joint_angles(
        ClosedLoop(sim, ct, SimOptions(method="rk4", n_sub=n_ref, **ref_opts)).simulate(
            sc.x0, sc.reference, p=sc.p
        ),
        plant,
    )
    q_ref_half = joint_angles(
        ClosedLoop(sim, ct, SimOptions(method="rk4", n_sub=n_ref // 2, **ref_opts)).simulate(
            sc.x0, sc.reference, p=sc.p
        ),
        plant,
    )
    tr_states = ClosedLoop(sim, ct, SimOptions(method="rk4", n_sub=8, log=("states",))).simulate(
        sc.x0, sc.reference, p=sc.p
    )
    xs = np.stack([tr_states[n] for n in plant.state_names], axis=1)
    n, m = plant.n, plant.m
    q_t, th_t = xs[:, :n], xs[:, 2 * n : 2 * n + m]
    stretch = q_t @ plant.drive.coupling.R.T - plant.drive.r_m * th_t - plant.drive.e0
    slack_share = np.mean(stretch <= LOST_LENGTH, axis=0)
    facts["reference"] = {
        "wristdyn": f"rk4 n_sub {n_ref} (h = {TS / n_ref:g} s), uncompiled",
        "wristdyn_self_check_rad": max_err(q_ref, q_ref_half),
        "slack_share_per_tendon": dict(zip(plant.tendon_names, slack_share.tolist(), strict=True)),
    }

    # ---- wristdyn routes -----------------------------------------------------------------
    routes: dict[str, Callable[[], Any]] = {}
    errors: dict[str, dict[str, float]] = {}
    kinds: dict[str, str] = {}
    inputs = run_inputs(sc)
    for method, n_sub in WD_ROUTES:
        tag = f"{method}/{n_sub} (h {TS / n_sub * 1e3:g} ms)"
        log(f"wristdyn {tag}: compiling run Function, tick chain ...")
        opts = SimOptions(method=method, n_sub=n_sub, log=("outputs",), flags=FLAGS)
        loop = ClosedLoop(sim, ct, opts)
        tr = loop.simulate(sc.x0, sc.reference, p=sc.p)
        err = max_err(joint_angles(tr, plant), q_ref)
        run_call = bound_call(loop.run_function(k), inputs, FLAGS)
        chain_call = bound_call(tick_chain(loop, k), inputs, FLAGS)
        chain_call()
        n_out = len(loop.channels)
        chain_q = chain_call.outputs[2].reshape(k, n_out)[:, : plant.n]
        run_call()
        run_q = run_call.outputs[2].reshape(k, n_out)[:, : plant.n]
        if max_err(chain_q, run_q) > 0 or max_err(run_q, joint_angles(tr, plant)) > 0:
            raise RuntimeError("tick chain / run Function differ from simulate()")
        for kind, fn in (
            ("simulate()", lambda loop=loop: loop.simulate(sc.x0, sc.reference, p=sc.p)),
            ("run Function", run_call.evaluate),
            ("tick chain", chain_call.evaluate),
        ):
            if kind == "simulate()" and (method, n_sub) != WD_ROUTES[0]:
                continue
            name = f"wristdyn {kind} {tag}"
            routes[name] = fn
            errors[name] = {"vs_own_reference_rad": err}
            kinds[name] = "wristdyn"
        facts.setdefault("tick_instructions", {})[tag] = int(loop.tick.n_instructions())
    if not quick:
        log("wristdyn rk4/1 with every parameter symbolic (sensed_plant) ...")
        full = sensed_plant(plant)
        loop_f = ClosedLoop(
            full, ct, SimOptions(method="rk4", n_sub=1, log=("outputs",), flags=FLAGS)
        )
        inputs_f = run_inputs(sc, sc.p_full.array)
        call_f = bound_call(loop_f.run_function(k), inputs_f, FLAGS)
        name = "wristdyn run Function rk4/1, all parameters symbolic"
        routes[name] = call_f.evaluate
        kinds[name] = "wristdyn"
        call_f()
        q_f = call_f.outputs[2].reshape(k, -1)[:, : plant.n]
        errors[name] = {"vs_own_reference_rad": max_err(q_f, q_ref)}

    # ---- batch -----------------------------------------------------------------------------
    P = batch_parameters(sc, BATCH, BATCH_SEED)
    batch_inputs = [
        np.ascontiguousarray(a).ravel()
        for a in (
            np.tile(sc.x0, (BATCH, 1)),
            np.tile(ct.state0(), (BATCH, 1)),
            np.broadcast_to(sc.reference, (BATCH, *sc.reference.shape)),
            np.zeros((BATCH, k, sim.ny)),
            P,
            np.zeros((BATCH, 1)),
        )
    ]
    method, n_sub = WD_ROUTES[0]
    for par in ("thread",) if quick else ("serial", "thread"):
        log(f"wristdyn batch of {BATCH}, {par}: compiling ...")
        opts = SimOptions(
            method=method, n_sub=n_sub, log=("outputs",), flags=FLAGS, parallelization=par
        )
        bloop = ClosedLoop(sim, ct, opts)
        bcall = bound_call(bloop.batch_function(k, BATCH), batch_inputs, FLAGS)
        label = f"{par}, {bloop.options.n_threads} threads" if par == "thread" else par
        name = f"wristdyn simulate_batch() x{BATCH} {label}"
        routes[name] = lambda bloop=bloop: bloop.simulate_batch(sc.x0, sc.reference, P)
        kinds[name] = "batch"
        name = f"wristdyn batch Function x{BATCH} {label}"
        routes[name] = bcall.evaluate
        kinds[name] = "batch"

    # ---- MuJoCo ------------------------------------------------------------------------------
    mj_version = None
    mj_routes = MJ_ROUTES_QUICK if quick else MJ_ROUTES
    try:
        import mujoco

        from wristdyn.mujoco_wrist import MujocoClosedLoop, build_mujoco_wrist
    except ImportError:
        log("mujoco not installed: MuJoCo routes skipped")
    else:
        mj_version = mujoco.__version__
        h_ref = 2.5e-4 if quick else 1e-4
        log(f"MuJoCo reference: rk4 at {h_ref:g} s ...")
        mw_ref = build_mujoco_wrist(plant, sc.p_full, timestep=h_ref, integrator="rk4")
        q_mj_ref = MujocoClosedLoop(mw_ref, ct).run(sc.reference)
        facts["reference"]["mujoco"] = f"rk4 at {h_ref:g} s"
        facts["reference"]["model_gap_rad"] = max_err(q_mj_ref, q_ref)
        if not quick:
            mw_2h = build_mujoco_wrist(plant, sc.p_full, timestep=2 * h_ref, integrator="rk4")
            facts["reference"]["mujoco_self_check_rad"] = max_err(
                MujocoClosedLoop(mw_2h, ct).run(sc.reference), q_mj_ref
            )
        for integ, h in mj_routes:
            mw = build_mujoco_wrist(plant, sc.p_full, timestep=h, integrator=integ)
            mloop = MujocoClosedLoop(mw, ct)
            name = f"MuJoCo closed loop {integ} {h * 1e3:g} ms"
            log(f"{name} ...")
            try:
                q = mloop.run(sc.reference)
            except Exception as exc:  # a diverging integrator is a result, not a crash
                log(f"  {name}: failed ({exc})")
                continue
            routes[name] = lambda mloop=mloop: mloop.run(sc.reference)
            kinds[name] = "mujoco"
            errors[name] = {
                "vs_own_reference_rad": max_err(q, q_mj_ref),
                "vs_wristdyn_reference_rad": max_err(q, q_ref),
            }
            steps = round(DURATION / h)
            volts = 5.0 * np.tile([1.0, -1.0], mw.m // 2)  # each pair drives its joint

            def physics(mw: Any = mw, steps: int = steps, volts: np.ndarray = volts) -> None:
                mw.reset()
                mw.data.ctrl[:] = volts
                mujoco.mj_step(mw.model, mw.data, steps)

            pname = f"MuJoCo physics alone {integ} {h * 1e3:g} ms"
            routes[pname] = physics
            kinds[pname] = "mujoco-physics"

    # ---- timing ----------------------------------------------------------------------------
    # single runs and MuJoCo interleaved (their ratios are taken within a repeat); the
    # batches afterwards, on their own (they move gigabytes, which would disturb the rest)
    groups = [
        ([r for r in routes if kinds[r] != "batch"], repeat),
        ([r for r in routes if kinds[r] == "batch"], batch_repeat),
    ]
    times: dict[str, list[float]] = {r: [] for r in routes}
    loads = []
    for names, reps in groups:
        log(f"timing {len(names)} routes: one warm-up call each, then {reps} repeats ...")
        for name in names:
            routes[name]()
        for i in range(reps):
            for name in names:
                dt, _ = timed(routes[name])
                times[name].append(dt)
            loads.append(os.getloadavg()[0])
            log(f"  repeat {i + 1}/{reps} done")
    load_after = os.getloadavg()

    rows = []
    for name, ts in times.items():
        arr = np.array(ts)
        rows.append(
            {
                "route": name,
                "kind": kinds[name],
                "median_s": float(np.median(arr)),
                "min_s": float(arr.min()),
                "real_time_factor": float(DURATION / np.median(arr))
                if kinds[name] != "batch"
                else float(BATCH * DURATION / np.median(arr)),
                **errors.get(name, {}),
            }
        )
    by = {r["route"]: r for r in rows}

    # ---- pairing at equal accuracy, ratios within repeats ------------------------------------
    pairs = []
    mj_names = [r["route"] for r in rows if r["kind"] == "mujoco"]
    for method, n_sub in WD_ROUTES:
        tag = f"{method}/{n_sub} (h {TS / n_sub * 1e3:g} ms)"
        wd = f"wristdyn run Function {tag}"
        eps = by[wd]["vs_own_reference_rad"]
        ok = [m for m in mj_names if by[m]["vs_own_reference_rad"] <= eps]
        if ok:
            mj_pick = min(ok, key=lambda m: by[m]["median_s"])
            equal = True
        elif mj_names:
            mj_pick = min(mj_names, key=lambda m: by[m]["vs_own_reference_rad"])
            equal = False
        else:
            continue
        ratio_run = np.median(np.array(times[mj_pick]) / np.array(times[wd]))
        entry = {
            "wristdyn": wd,
            "wristdyn_error_rad": eps,
            "mujoco": mj_pick,
            "mujoco_error_rad": by[mj_pick]["vs_own_reference_rad"],
            "mujoco_as_accurate": equal,
            "ratio_mujoco_over_run_function": float(ratio_run),
        }
        sim_name = f"wristdyn simulate() {tag}"
        if sim_name in times:
            entry["ratio_mujoco_over_simulate"] = float(
                np.median(np.array(times[mj_pick]) / np.array(times[sim_name]))
            )
        pairs.append(entry)

    head = f"{WD_ROUTES[0][0]}/{WD_ROUTES[0][1]} (h {TS / WD_ROUTES[0][1] * 1e3:g} ms)"
    t_run = by[f"wristdyn run Function {head}"]["median_s"]
    t_sim = by[f"wristdyn simulate() {head}"]["median_s"]
    batch_e2e = [r for r in rows if r["route"].startswith("wristdyn simulate_batch")]
    batch_fun = [r for r in rows if r["route"].startswith("wristdyn batch Function")]
    best_e2e = min(batch_e2e, key=lambda r: r["median_s"])
    best_fun = min(batch_fun, key=lambda r: r["median_s"])
    head_pair = pairs[0] if pairs else None
    per_route = []
    for method, n_sub in WD_ROUTES:
        tag = f"{method}/{n_sub} (h {TS / n_sub * 1e3:g} ms)"
        for kind in ("run Function", "tick chain"):
            r = by[f"wristdyn {kind} {tag}"]
            per_route.append(
                {
                    "route": r["route"],
                    "median_s": r["median_s"],
                    "error_rad": r["vs_own_reference_rad"],
                    "met": bool(r["median_s"] <= TARGET_RUN_S),
                }
            )
    targets = {
        "run_max_s": TARGET_RUN_S,
        "run_routes": per_route,
        "run_function_s": t_run,
        "simulate_s": t_sim,
        "met_run_function": bool(t_run <= TARGET_RUN_S),
        "met_simulate": bool(t_sim <= TARGET_RUN_S),
        "batch_max_s": TARGET_BATCH_S,
        "batch_simulate_route": best_e2e["route"],
        "batch_simulate_s": best_e2e["median_s"],
        "batch_function_route": best_fun["route"],
        "batch_function_s": best_fun["median_s"],
        "met_batch_simulate": bool(best_e2e["median_s"] <= TARGET_BATCH_S),
        "met_batch_function": bool(best_fun["median_s"] <= TARGET_BATCH_S),
        "faster_than_mujoco": None
        if head_pair is None
        else bool(head_pair["ratio_mujoco_over_run_function"] > 1.0),
        "faster_than_mujoco_simulate": None
        if head_pair is None
        else bool(head_pair.get("ratio_mujoco_over_simulate", 0.0) > 1.0),
        "mujoco_pair_as_accurate": None if head_pair is None else head_pair["mujoco_as_accurate"],
    }
    env = {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "cpus": os.cpu_count(),
        "numpy": np.__version__,
        "casadi": ca.__version__,
        "mujoco": mj_version,
        "load_average_before": list(load_before),
        "load_average_after": list(load_after),
        "load_average_1min_during_timing": loads,
    }
    return {
        "facts": facts,
        "repeat": repeat,
        "batch_repeat": batch_repeat,
        "rows": rows,
        "equal_accuracy": pairs,
        "target": targets,
        "environment": env,
    }


# --------------------------------------------------------------------------------------
# output
# --------------------------------------------------------------------------------------


def _ms(s: float) -> str:
    return f"{s * 1e3:10.2f}"


def _err(v: float | None) -> str:
    return f"{v:9.2e}" if v is not None else f"{'':9}"


def print_table(res: dict[str, Any]) -> None:
    f, env = res["facts"], res["environment"]
    ref = f["reference"]
    print(
        f"closed-loop {f['rig']}: {f['duration_s']:g} s = {f['ticks']} ticks of "
        f"{f['controller_ts_s'] * 1e3:g} ms, {f['states']} plant + {f['controller_states']} "
        f"controller states, tendon lost length {f['lost_length_m'] * 1e3:g} mm; medians "
        f"over {res['repeat']} repeats (batches {res['batch_repeat']})"
        f"{' (--quick)' if f['quick'] else ''}"
    )
    print(
        f"load average {env['load_average_before'][0]:.2f} → {env['load_average_after'][0]:.2f} "
        f"on {env['cpus']} cpus; casadi {env['casadi']}, mujoco {env['mujoco']}; "
        f"flags {' '.join(f['flags'])}"
    )
    share = ", ".join(f"{t} {100 * s:.0f}%" for t, s in ref["slack_share_per_tendon"].items())
    print(f"time spent slack (e ≤ s) per tendon: {share}")
    print(
        f"references: wristdyn {ref['wristdyn']} (vs n_sub/2: {ref['wristdyn_self_check_rad']:.1e}"
        f" rad)"
        + (
            f"; MuJoCo {ref['mujoco']}"
            + (
                f" (vs 2h: {ref['mujoco_self_check_rad']:.1e} rad)"
                if "mujoco_self_check_rad" in ref
                else ""
            )
            + f"; MuJoCo ref vs wristdyn ref (modelling gap): {ref['model_gap_rad']:.2e} rad"
            if "mujoco" in ref
            else ""
        )
    )
    print()
    print(
        f"{'route':<58} {'median ms':>10} {'min ms':>10} {'x real':>9} {'err own':>9} {'err wd':>9}"
    )
    for r in res["rows"]:
        print(
            f"{r['route']:<58} {_ms(r['median_s'])} {_ms(r['min_s'])} "
            f"{r['real_time_factor']:9.0f} {_err(r.get('vs_own_reference_rad'))} "
            f"{_err(r.get('vs_wristdyn_reference_rad'))}"
        )
    print(
        "x real: simulated time / wall time (batch: all runs); err own: max |Δq| [rad] vs the "
        "route's own model at a tight step; err wd: vs the wristdyn reference"
    )
    print()
    for p in res["equal_accuracy"]:
        acc = "as accurate" if p["mujoco_as_accurate"] else "NOT as accurate (its best)"
        extra = (
            f", {p['ratio_mujoco_over_simulate']:.1f}x vs simulate()"
            if "ratio_mujoco_over_simulate" in p
            else ""
        )
        print(
            f"equal accuracy: {p['wristdyn']} (err {p['wristdyn_error_rad']:.1e} rad) vs "
            f"{p['mujoco']} (err {p['mujoco_error_rad']:.1e} rad, {acc}): MuJoCo/wristdyn "
            f"time ratio {p['ratio_mujoco_over_run_function']:.1f}x{extra}"
        )
    t = res["target"]

    def verdict(ok: bool | None) -> str:
        return "n/a" if ok is None else ("MET" if ok else "NOT MET")

    print()
    print(
        f"target ≥ 1000x real time (10 s in ≤ {t['run_max_s'] * 1e3:g} ms), headline "
        f"{res['rows'][0]['route'].removeprefix('wristdyn simulate() ')}: run Function "
        f"{t['run_function_s'] * 1e3:.2f} ms → {verdict(t['met_run_function'])}; simulate() "
        f"incl. Trace {t['simulate_s'] * 1e3:.2f} ms → {verdict(t['met_simulate'])}"
    )
    for r in t["run_routes"]:
        print(
            f"    {r['route']:<52} {r['median_s'] * 1e3:7.2f} ms, err {r['error_rad']:.1e} rad"
            f" → {verdict(r['met'])}"
        )
    print(
        f"target batch of {res['facts']['batch']} in ≤ {t['batch_max_s']:g} s: "
        f"{t['batch_simulate_route']} {t['batch_simulate_s']:.2f} s → "
        f"{verdict(t['met_batch_simulate'])}; {t['batch_function_route']} "
        f"{t['batch_function_s']:.2f} s → {verdict(t['met_batch_function'])}"
    )
    if t["faster_than_mujoco"] is not None:
        cond = "" if t["mujoco_pair_as_accurate"] else " (MuJoCo did not reach equal accuracy)"
        print(
            f"target faster than MuJoCo at equal accuracy{cond}: run Function → "
            f"{verdict(t['faster_than_mujoco'])}; simulate() → "
            f"{verdict(t['faster_than_mujoco_simulate'])}"
        )
    else:
        print("target faster than MuJoCo: n/a (mujoco not installed)")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", type=Path, help="also write the numbers to this JSON file")
    p.add_argument("--repeat", type=int, default=None, help="repeats (default 5, quick 3)")
    p.add_argument(
        "--batch-repeat", type=int, default=None, help="batch repeats (default 3, quick 1)"
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="coarser references, three MuJoCo routes, fewer repeats",
    )
    args = p.parse_args(argv)
    repeat = args.repeat if args.repeat is not None else (3 if args.quick else 5)
    batch_repeat = args.batch_repeat
    if batch_repeat is None:
        batch_repeat = 1 if args.quick else 3
    if repeat < 1 or batch_repeat < 1:
        p.error("--repeat and --batch-repeat must be ≥ 1")

    t0 = time.perf_counter()

    def log(msg: str) -> None:
        print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    res = run(args.quick, repeat, batch_repeat, log)
    print_table(res)
    if args.json:
        write_json_atomic(args.json, res)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
