"""Closed-loop engine: convergence to a cvodes reference and to the exact ZOH recursion,
compiled vs uncompiled, disk cache, compiler fallback, batches, noise, post_step, checks.

Toy plant (defined here, not from the rig modules): a DC motor (current i, speed ω_m,
angle θ_m) drives a load inertia (q, v) through a gear N and a torsion spring k, c::

    τ_s = k (θ_m/N − q) + c (ω_m/N − v)
    J_L v̇ = τ_s − b_L v − F_c tanh(v / v_s)
    J_m ω̇_m = K_t i − τ_s / N − b_m ω_m
    L di/dt = u − R i − K_t ω_m

sensors y = [q (pot), ω_m / N (tach at the gear output)], under a discrete PID at 1 kHz:
``u = sat(Kp e + I − Kd w_meas)``, ``I⁺ = I + Ts Ki e``, ``e = r − q_meas``.
"""

from __future__ import annotations

import dataclasses
import re
import shutil
import warnings

import casadi as ca
import numpy as np
import pytest
import scipy.linalg

from wristdyn import codegen
from wristdyn.codegen import CodegenWarning
from wristdyn.exceptions import ParameterError, StabilityError
from wristdyn.params import NamedVector
from wristdyn.simulation import (
    ClosedLoop,
    Controller,
    SimOptions,
    measurement_noise,
    plant_from_expressions,
    simulate,
    simulate_reference,
)
from wristdyn.trace import Trace

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc")

TS = 1e-3
STATES = (("q", "rad"), ("v", "rad/s"), ("theta_m", "rad"), ("omega_m", "rad/s"), ("i", "A"))
X_NAMES = tuple(n for n, _ in STATES)
PARAMS = NamedVector.from_items(
    [
        ("J_L", 4e-4, "kg m^2"),
        ("b_L", 1e-4, "N m s/rad"),
        ("k", 5.0, "N m/rad"),
        ("c", 5e-3, "N m s/rad"),
        ("N", 65.5, "1"),
        ("J_m", 1.62e-5, "kg m^2"),
        ("b_m", 1.15e-5, "N m s/rad"),
        ("K_t", 27.5e-3, "N m/A"),
        ("R", 0.45, "Ohm"),
        ("L", 0.63e-3, "H"),
        ("F_c", 2e-3, "N m"),
        ("v_s", 0.05, "rad/s"),
        ("F_s", 0.03, "N m"),
    ]
)


def motor_rhs(x, u, p, tanh):
    """ẋ of the toy plant as a list; works on CasADi symbols and on floats."""
    P = dict(zip(PARAMS.names, [p[i] for i in range(len(PARAMS))], strict=True))
    q, v, th, w, i = (x[j] for j in range(5))
    tau_s = P["k"] * (th / P["N"] - q) + P["c"] * (w / P["N"] - v)
    return [
        v,
        (tau_s - P["b_L"] * v - P["F_c"] * tanh(v / P["v_s"])) / P["J_L"],
        w,
        (P["K_t"] * i - tau_s / P["N"] - P["b_m"] * w) / P["J_m"],
        (u - P["R"] * i - P["K_t"] * w) / P["L"],
    ]


def spring_torque(x, p):
    """τ_s [N m] on floats or symbols."""
    k, c, n = p[PARAMS.index("k")], p[PARAMS.index("c")], p[PARAMS.index("N")]
    return k * (x[2] / n - x[0]) + c * (x[3] / n - x[1])


def stick_rule(v_next, v, tau_s, f_s, where):
    """Stiction projection: a load velocity that changed sign while |τ_s| < F_s is zeroed."""
    return where((v_next * v <= 0) * (abs(tau_s) < f_s), 0.0, v_next)


def toy_plant(*, stiction=False, name="motor_spring_load"):
    x, u, p = ca.SX.sym("x", 5), ca.SX.sym("u", 1), ca.SX.sym("p", len(PARAMS))
    xdot = ca.vertcat(*motor_rhs(x, u[0], p, ca.tanh))
    y = ca.vertcat(x[0], x[3] / p[PARAMS.index("N")])
    post = None
    if stiction:
        xn, xo = ca.SX.sym("x_next", 5), ca.SX.sym("x_prev", 5)
        f_s = p[PARAMS.index("F_s")]
        v_new = stick_rule(
            xn[1], xo[1], spring_torque(xn, p), f_s, lambda c, a, b: ca.if_else(c, a, b)
        )
        x_proj = ca.vertcat(xn[0], v_new, xn[2], xn[3], xn[4])
        post = ca.Function("stick", [xn, xo, u, p], [x_proj])
    return plant_from_expressions(
        x,
        u,
        p,
        xdot,
        y,
        states=STATES,
        inputs=[("u", "V")],
        outputs=[("q_pot", "rad"), ("w_tach", "rad/s")],
        params=PARAMS,
        post_step=post,
        positions=("q", "theta_m"),
        name=name,
    )


def pid(kp=20.0, ki=5.0, kd=0.2, u_max=10.0, ts=TS):
    xc, y, r = ca.SX.sym("xc", 1), ca.SX.sym("y", 2), ca.SX.sym("r", 1)
    gains = NamedVector(
        ["Kp", "Ki", "Kd", "u_max"], [kp, ki, kd, u_max], ["V/rad", "V/(rad s)", "V s/rad", "V"]
    )
    pc = ca.SX.sym("pc", 4)
    e = r[0] - y[0]
    u = ca.fmin(ca.fmax(pc[0] * e + xc[0] - pc[2] * y[1], -pc[3]), pc[3])
    step = ca.Function("pid", [xc, y, r, pc], [xc + ts * pc[1] * e, u])
    return Controller(
        step=step, states=[("I", "V")], references=[("q_ref", "rad")], params=gains, ts=ts
    )


def pid_numpy(xc, y_meas, r, pc, ts=TS):
    kp, ki, kd, u_max = pc
    e = r - y_meas[0]
    u = min(max(kp * e + xc - kd * y_meas[1], -u_max), u_max)
    return xc + ts * ki * e, u


def step_reference(n_ticks, amplitude=0.5):
    return np.full(n_ticks, amplitude)


def state_error(trace, ref):
    """max over states of max_k |x − x_ref| / max_k |x_ref| [1]."""
    return max(np.abs(trace[s] - ref[s]).max() / np.abs(ref[s]).max() for s in X_NAMES)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("simcache")


@pytest.fixture(scope="module")
def reference_run():
    """cvodes (rtol 1e-12) reference of a 0.3 s, 0.5 rad step with saturation active."""
    r = step_reference(300)
    return r, simulate_reference(toy_plant(), pid(), np.zeros(5), r, rtol=1e-12, atol=1e-14)


# ------------------------------------------------------------------ accuracy


def test_reference_and_rk4_match_exact_zoh_recursion():
    """Linear plant (F_c = 0): the sampled loop is exactly x⁺ = Φ x + Γ u with
    [[Φ, Γ], [0, 1]] = expm([[A, B], [0, 0]] Ts); A, B written out by hand here."""
    p = PARAMS.replace(F_c=0.0)
    P = dict(p)
    kN, cN = P["k"] / P["N"], P["c"] / P["N"]
    A = np.array(
        [
            [0, 1, 0, 0, 0],
            [-P["k"] / P["J_L"], -(P["c"] + P["b_L"]) / P["J_L"], kN / P["J_L"], cN / P["J_L"], 0],
            [0, 0, 0, 1, 0],
            [
                kN / P["J_m"],
                cN / P["J_m"],
                -kN / P["N"] / P["J_m"],
                -(cN / P["N"] + P["b_m"]) / P["J_m"],
                P["K_t"] / P["J_m"],
            ],
            [0, 0, 0, -P["K_t"] / P["L"], -P["R"] / P["L"]],
        ]
    )
    B = np.array([0, 0, 0, 0, 1 / P["L"]])
    M = scipy.linalg.expm(np.block([[A, B[:, None]], [np.zeros((1, 6))]]) * TS)
    Phi, Gamma = M[:5, :5], M[:5, 5]
    K = 300
    r = step_reference(K)
    pc = pid().params.array
    x, xc = np.zeros(5), 0.0
    X = np.empty((K, 5))
    for k in range(K):
        X[k] = x
        xc, u = pid_numpy(xc, np.array([x[0], x[3] / P["N"]]), r[k], pc)
        x = Phi @ x + Gamma * u
    exact = {s: X[:, j] for j, s in enumerate(X_NAMES)}
    ref = simulate_reference(toy_plant(), pid(), np.zeros(5), r, p=p)
    fixed = ClosedLoop(toy_plant(), pid(), SimOptions(compile=False)).simulate(np.zeros(5), r, p=p)
    assert state_error(ref, exact) < 1e-9  # cvodes at rtol 1e-12 vs matrix exponential
    assert state_error(fixed, exact) < 1e-6  # RK4, 10 substeps of 0.1 ms


@pytest.mark.parametrize(
    ("method", "n_subs", "order", "band"),
    [
        ("rk4", (2, 4, 8, 16), 4, 0.4),
        # first-order schemes reach their asymptotic range at smaller steps (h·R/L = 0.09
        # at n_sub 8; at n_sub 4 the observed order is still 1.17)
        ("euler", (8, 16, 32, 64), 1, 0.12),
        ("symplectic_euler", (8, 16, 32, 64), 1, 0.12),
    ],
)
def test_fixed_step_converges_to_cvodes_with_its_order(reference_run, method, n_subs, order, band):
    r, ref = reference_run
    errors = []
    for n in n_subs:
        loop = ClosedLoop(toy_plant(), pid(), SimOptions(method=method, n_sub=n, compile=False))
        errors.append(state_error(loop.simulate(np.zeros(5), r), ref))
    errors_a = np.array(errors)
    orders = np.log2(errors_a[:-1] / errors_a[1:])  # substep halves each time
    assert np.all(np.abs(orders - order) < band), (errors_a, orders)


def test_default_substep_error_below_tolerance(reference_run):
    """Default RK4 with 10 substeps of 0.1 ms: every state within 1e-7 of its peak (the
    load angle within 0.05 µrad on a 0.5 rad step)."""
    r, ref = reference_run
    loop = ClosedLoop(toy_plant(), pid(), SimOptions(compile=False))
    assert (loop.n_sub, loop.substep) == (10, pytest.approx(1e-4))
    assert state_error(loop.simulate(np.zeros(5), r), ref) < 1e-7


def test_symplectic_euler_keeps_oscillator_energy_bounded():
    """Undamped oscillator q̈ = −ω² q, h ω = 0.02, 4000 steps: explicit Euler multiplies
    the energy by (1 + h²ω²)^n ≈ e^1.6, semi-implicit Euler keeps it within ~h ω."""
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
    plant = plant_from_expressions(
        x,
        u,
        p,
        ca.vertcat(x[1], -p[0] * x[0] + u[0]),
        x[0],
        states=[("q", "rad"), ("v", "rad/s")],
        inputs=[("tau", "N m")],
        outputs=[("q_meas", "rad")],
        params=NamedVector(["omega2"], [400.0], ["1/s^2"]),
        positions=("q",),
        name="oscillator",
    )
    xc, y, r, pc = ca.SX.sym("xc", 0), ca.SX.sym("y", 1), ca.SX.sym("r", 0), ca.SX.sym("pc", 0)
    off = Controller(
        step=ca.Function("off", [xc, y, r, pc], [xc, 0 * y[0]]),
        states=(),
        references=(),
        params=NamedVector([], [], []),
        name="off",
    )
    ratios = {}
    for method in ("euler", "symplectic_euler"):
        loop = ClosedLoop(plant, off, SimOptions(method=method, n_sub=1, compile=False))
        tr = loop.simulate([1.0, 0.0], np.zeros((4000, 0)))
        energy = 0.5 * tr["v"] ** 2 + 0.5 * 400.0 * tr["q"] ** 2
        ratios[method] = energy / energy[0]
    assert ratios["euler"][-1] == pytest.approx((1 + 0.02**2) ** 3999, rel=1e-9)
    assert np.all(np.abs(ratios["symplectic_euler"] - 1) < 0.021)


# ------------------------------------------------------------------ compile, cache, fallback


@needs_gcc
def test_compiled_equals_uncompiled_and_second_run_hits_cache(cache):
    K = 1000
    r = step_reference(K)
    noise = measurement_noise(toy_plant(), K, {"q_pot": 1e-4, "w_tach": 1e-2}, seed=3)
    opts = SimOptions(cache=cache)
    before = codegen.compile_count()
    compiled = simulate(toy_plant(), pid(), np.zeros(5), r, noise=noise, options=opts)
    assert compiled.meta["compiled"] and codegen.compile_count() == before + 1
    libs = {f.name: f.stat().st_mtime_ns for f in cache.glob("*.so")}
    plain = simulate(
        toy_plant(), pid(), np.zeros(5), r, noise=noise, options=SimOptions(compile=False)
    )
    assert not plain.meta["compiled"]
    for name in compiled.channel_names:
        scale = max(np.abs(plain[name]).max(), 1.0)
        assert np.abs(compiled[name] - plain[name]).max() <= 1e-12 * scale, name
    # a new plant and controller built from scratch: same serialized run, same library
    again = simulate(toy_plant(), pid(), np.zeros(5), r, noise=noise, options=opts)
    assert codegen.compile_count() == before + 1
    assert {f.name: f.stat().st_mtime_ns for f in cache.glob("*.so")} == libs
    for name in compiled.channel_names:
        np.testing.assert_array_equal(again[name], compiled[name])


def test_fallback_without_compiler(cache):
    K = 200
    r = step_reference(K)
    opts = SimOptions(cache=cache, compiler="wristdyn-no-such-compiler")
    before = codegen.compile_count()
    with pytest.warns(CodegenWarning, match="wristdyn-no-such-compiler"):
        fallback = simulate(toy_plant(), pid(), np.zeros(5), r, options=opts)
    assert codegen.compile_count() == before and not fallback.meta["compiled"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plain = simulate(toy_plant(), pid(), np.zeros(5), r, options=SimOptions(compile=False))
    for name in plain.channel_names:
        np.testing.assert_array_equal(fallback[name], plain[name])


@needs_gcc
@pytest.mark.parametrize("parallelization", ["serial", "thread"])
def test_batch_equals_individual_runs(cache, parallelization):
    K = 400
    r = step_reference(K)
    P = [PARAMS, PARAMS.replace(k=2.0, J_L=8e-4), {"k": 12.0, "F_c": 0.0}]
    x0s = np.zeros((3, 5))
    x0s[1, 0] = 0.1
    noise = measurement_noise(toy_plant(), K, [2e-4, 1e-2], seed=11)
    loop = ClosedLoop(toy_plant(), pid(), SimOptions(cache=cache, parallelization=parallelization))
    before = codegen.compile_count()
    batch = loop.simulate_batch(x0s, r, P, noise=noise)
    assert codegen.compile_count() - before <= 1  # one batch library (or a cache hit)
    assert len(batch) == 3 and all(t.meta["compiled"] for t in batch)
    for j, (pj, x0) in enumerate(zip(P, x0s, strict=True)):
        single = loop.simulate(x0, r, p=pj, noise=noise)
        assert batch[j].meta["set_index"] == j
        for name in single.channel_names:
            np.testing.assert_array_equal(batch[j][name], single[name])
    assert not np.array_equal(batch[0]["q"], batch[2]["q"])  # the sets differ
    # the later sets' traces (assembled without re-validation) are like the first's
    for j, tr in enumerate(batch):
        single = loop.simulate(x0s[j], r, p=P[j], noise=noise)
        assert tr.units == single.units and tr.source == single.source
        assert tr.dt_tolerance == single.dt_tolerance and not tr.allow_irregular
        np.testing.assert_array_equal(tr.time, single.time)
        assert tr.meta["x_final"] == single.meta["x_final"]
        assert tr.meta["xc_final"] == single.meta["xc_final"]
        assert not tr.time.flags.writeable
        assert all(not tr[n].flags.writeable and tr[n].shape == (K,) for n in tr.channel_names)
        with pytest.raises(TypeError):
            tr.channels["q"] = tr["q"]  # type: ignore[index]
        rebuilt = Trace(
            time=tr.time, channels=dict(tr.channels), units=dict(tr.units), source=tr.source
        )
        assert rebuilt.channel_names == tr.channel_names


def _tick_by_tick(loop, x0, xc0, r, noise, p, pc):
    """(x_final, xc_final, OUT (K, nout)) by calling the uncompiled tick once per tick."""
    x, xc, outs = x0, xc0, []
    for rk, nk in zip(r, noise, strict=True):
        x, xc, out = (np.asarray(v, dtype=float).ravel() for v in loop.tick(x, xc, rk, nk, p, pc))
        outs.append(out)
    return x, xc, np.array(outs)


@pytest.mark.parametrize("n_ticks", [37, 100, 250])
def test_run_function_gives_final_states_and_per_tick_outputs(n_ticks):
    """Blocks of RUN_BLOCK ticks plus a remainder chain the tick like a Python loop."""
    K = n_ticks
    loop = ClosedLoop(toy_plant(), pid(), SimOptions(compile=False))
    r = 0.5 * np.sin(0.02 * np.arange(K))
    noise = measurement_noise(toy_plant(), K, [2e-4, 1e-2], seed=5)
    x0, xc0 = np.array([0.05, 0.0, 0.0, 0.0, 0.0]), np.array([0.1])
    pc = pid().params.array
    run = loop.run_function(K)
    assert run.name_out() == ["x_final", "xc_final", "OUT"]
    xf, xcf, OUT = (
        np.asarray(v, dtype=float)
        for v in run(x0, xc0, r.reshape(1, -1), noise.T, PARAMS.array, pc)
    )
    x_ref, xc_ref, out_ref = _tick_by_tick(loop, x0, xc0, r, noise, PARAMS.array, pc)
    assert OUT.shape == (len(loop.channels), K)
    scale = max(np.abs(out_ref).max(), 1.0)
    assert np.abs(OUT.T - out_ref).max() <= 1e-12 * scale
    assert np.abs(xf.ravel() - x_ref).max() <= 1e-12 * max(np.abs(x_ref).max(), 1.0)
    assert np.abs(xcf.ravel() - xc_ref).max() <= 1e-12 * max(np.abs(xc_ref).max(), 1.0)
    tr = loop.simulate(x0, r, xc0=xc0, noise=noise)
    final = np.array([tr.meta["x_final"][n] for n in X_NAMES])
    assert np.abs(final - x_ref).max() <= 1e-12 * max(np.abs(x_ref).max(), 1.0)
    assert tr.meta["xc_final"] == pytest.approx(xc_ref.tolist(), rel=1e-12, abs=1e-15)
    assert np.abs(tr["q"] - out_ref[:, 0]).max() <= 1e-12 * scale


def test_run_cache_key_is_compact_and_tells_loops_apart(monkeypatch):
    """Equal loops built again share the key; a different model, scheme, substeps,
    logging, sample time, horizon, set count, mapping, threads or flags changes it; the
    run itself is never serialized for it."""

    def loop(plant=None, ctrl=None, **opts):
        return ClosedLoop(plant or toy_plant(), ctrl or pid(), SimOptions(**opts))

    def funcs(lp, k=1000, n=1):
        return lp.run_function(k) if n == 1 else lp.batch_function(k, n)

    base = funcs(loop())
    variants = [
        funcs(loop(), k=1001),
        funcs(loop(), k=1100),
        funcs(loop(), n=2),
        funcs(loop(), n=3),
        funcs(loop(n_sub=5)),
        funcs(loop(method="euler")),
        funcs(loop(log=("states",))),
        funcs(loop(log=("inputs", "states", "measurements", "references"))),
        funcs(loop(plant=toy_plant(stiction=True))),
        funcs(loop(plant=toy_plant(name="other_toy"))),
        funcs(loop(ctrl=pid(ts=2e-3))),
        funcs(loop(parallelization="thread"), n=2),
        funcs(loop(parallelization="thread", n_threads=1), n=2),
        funcs(loop(parallelization="thread"), n=3),
    ]
    again = funcs(loop())
    batch_again = funcs(loop(), n=2)

    def no_serialize(self):
        raise AssertionError("the run Function was serialized for its key")

    monkeypatch.setattr(ca.Function, "serialize", no_serialize)
    keys = [codegen.function_key(f) for f in [base, *variants]]
    keys.append(codegen.function_key(base, flags=("-O1",)))
    keys.append(codegen.function_key(base, compiler="cc"))
    assert len(set(keys)) == len(keys)
    assert codegen.function_key(again) == keys[0]
    assert codegen.function_key(batch_again) == keys[3]


# ------------------------------------------------------------------ noise, hooks, traces


def test_noise_is_seeded_and_added_before_the_controller():
    K = 300
    plant = toy_plant()
    r = step_reference(K)
    sigma = {"q_pot": 1e-3, "w_tach": 0.05}
    opts = SimOptions(compile=False, log=("states", "inputs", "outputs", "measurements"))
    loop = ClosedLoop(plant, pid(), opts)
    runs = [
        loop.simulate(np.zeros(5), r, noise=measurement_noise(plant, K, sigma, s))
        for s in (7, 7, 8)
    ]
    for name in runs[0].channel_names:
        np.testing.assert_array_equal(runs[0][name], runs[1][name])
    assert np.abs(runs[0]["u"] - runs[2]["u"]).max() > 1e-3  # the controller saw the noise
    noise = measurement_noise(plant, K, sigma, 7)
    np.testing.assert_allclose(runs[0]["q_pot_meas"] - runs[0]["q_pot"], noise[:, 0], atol=1e-15)
    np.testing.assert_allclose(
        runs[0]["w_tach_meas"] - runs[0]["w_tach"], noise[:, 1], rtol=1e-12, atol=1e-13
    )
    np.testing.assert_allclose(noise.std(axis=0), [1e-3, 0.05], rtol=0.15)


def test_post_step_projection_matches_numpy_loop():
    """Stiction projection per substep, engine vs a numpy RK4 loop of the same model."""
    K, n_sub = 300, 10
    t = TS * np.arange(K)
    r = 0.05 * np.sin(2 * np.pi * 5 * t)
    plant = toy_plant(stiction=True, name="stick")
    loop = ClosedLoop(plant, pid(), SimOptions(compile=False, n_sub=n_sub))
    tr = loop.simulate(np.zeros(5), r)
    p = PARAMS.array
    pc = pid().params.array
    h = TS / n_sub

    def rhs(x, u):
        return np.array(motor_rhs(x, u, p, np.tanh))

    x, xc, sticks = np.zeros(5), 0.0, 0
    X = np.empty((K, 5))
    for k in range(K):
        X[k] = x
        xc, u = pid_numpy(xc, np.array([x[0], x[3] / PARAMS["N"]]), r[k], pc)
        for _ in range(n_sub):
            k1 = rhs(x, u)
            k2 = rhs(x + h / 2 * k1, u)
            k3 = rhs(x + h / 2 * k2, u)
            k4 = rhs(x + h * k3, u)
            xn = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            v = stick_rule(xn[1], x[1], spring_torque(xn, p), PARAMS["F_s"], np.where)
            sticks += int(v == 0.0 and xn[1] != 0.0)
            xn[1] = v
            x = xn
    assert sticks > 5  # the projection acted
    for j, s in enumerate(X_NAMES):
        assert np.abs(tr[s] - X[:, j]).max() <= 1e-10 * np.abs(X[:, j]).max(), s
    free = ClosedLoop(toy_plant(), pid(), SimOptions(compile=False, n_sub=n_sub))
    assert np.abs(free.simulate(np.zeros(5), r)["v"] - tr["v"]).max() > 1e-3
    with pytest.raises(ParameterError, match="post_step"):
        simulate_reference(plant, pid(), np.zeros(5), r)


def test_trace_layout_and_continuation():
    """Channels, units and time axis; a run split in two (continuing from x_final,
    xc_final at t_final) equals the whole run."""
    K = 200
    r = step_reference(K)
    loop = ClosedLoop(toy_plant(), pid(), SimOptions(compile=False))
    whole = loop.simulate(np.zeros(5), r, t0=0.5)
    assert whole.channel_names == (*X_NAMES, "u", "q_pot_meas", "w_tach_meas", "q_ref")
    assert whole.units["omega_m"] == "rad/s" and whole.units["u"] == "V"
    assert whole.units["i"] == "A" and whole.units["time"] == "s"
    np.testing.assert_allclose(whole.time, 0.5 + TS * np.arange(K), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(whole["q_ref"], r)
    first = loop.simulate(np.zeros(5), r[:120], t0=0.5)
    second = loop.simulate(
        first.meta["x_final"], r[120:], xc0=first.meta["xc_final"], t0=first.meta["t_final"]
    )
    for name in whole.channel_names:
        joined = np.concatenate([first[name], second[name]])
        np.testing.assert_allclose(joined, whole[name], rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(np.concatenate([first.time, second.time]), whole.time, atol=1e-12)


# ------------------------------------------------------------------ validation


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: ClosedLoop(toy_plant(), pid(), SimOptions(substep=3e-4)), r"Ts = 0\.001.*0\.0003"),
        (lambda: SimOptions(n_sub=0), r"n_sub.*got 0"),
        (lambda: SimOptions(method="rk5"), r"'rk5'"),
        (
            lambda: ClosedLoop(toy_plant(), pid(ts=1e-3), SimOptions(n_sub=4, substep=1e-4)),
            r"n_sub = 4 disagrees",
        ),
    ],
)
def test_bad_rates_raise_naming_the_value(make, match):
    with pytest.raises(ParameterError, match=match):
        make()


def test_bad_inputs_raise_naming_the_value():
    loop = ClosedLoop(toy_plant(), pid(), SimOptions(compile=False))
    r = step_reference(50)
    with pytest.raises(ParameterError, match=r"x0 'v' is nan"):
        loop.simulate([0.0, np.nan, 0, 0, 0], r)
    with pytest.raises(ParameterError, match=r"p 'k' is nan"):
        loop.simulate(np.zeros(5), r, p={"k": np.nan})
    bad_r = r.copy()
    bad_r[7] = np.inf
    with pytest.raises(ParameterError, match=r"reference 'q_ref' is inf at sample 7"):
        loop.simulate(np.zeros(5), bad_r)
    with pytest.raises(ParameterError, match=r"noise has 10 samples, the reference 50"):
        loop.simulate(np.zeros(5), r, noise=np.zeros((10, 2)))
    with pytest.raises(ParameterError, match=r"x0 needs 5 values"):
        loop.simulate(np.zeros(4), r)
    with pytest.raises(ParameterError, match=r"reference has 1 samples; a run needs K >= 2"):
        loop.simulate(np.zeros(5), r[:1])
    # the controller expects 1 measurement, the plant has 2
    xc, y1, r1, pc = ca.SX.sym("xc"), ca.SX.sym("y"), ca.SX.sym("r"), ca.SX.sym("pc", 4)
    one = dataclasses.replace(
        pid(), step=ca.Function("p1", [xc, y1, r1, pc], [xc, pc[0] * (r1 - y1)])
    )
    with pytest.raises(ParameterError, match=r"y_meas.*length 2, got 1x1"):
        ClosedLoop(toy_plant(), one)
    with pytest.raises(ParameterError, match="positions"):
        ClosedLoop(
            dataclasses.replace(toy_plant(), positions=()),
            pid(),
            SimOptions(method="symplectic_euler"),
        )


_TIME = re.compile(r"at t = ([0-9.e+-]+) s \(sample (\d+) of")


def test_unstable_loop_raises_stability_error_with_the_time():
    plant, ctrl = toy_plant(), pid(kp=1e8, u_max=np.inf)
    loop = ClosedLoop(plant, ctrl, SimOptions(compile=False))
    with pytest.raises(StabilityError) as info:
        loop.simulate(np.zeros(5), step_reference(1000))
    match = _TIME.search(str(info.value))
    assert match, str(info.value)
    t_bad, sample = float(match.group(1)), int(match.group(2))
    assert t_bad == pytest.approx(sample * TS) and 0 < sample < 1000
    # the named sample is the first bad one: one tick fewer ends finite, at it raises
    ok = loop.simulate(np.zeros(5), step_reference(sample - 1))
    assert np.all(np.isfinite(ok["q"])) and np.all(np.isfinite(list(ok.meta["x_final"].values())))
    with pytest.raises(StabilityError, match=rf"t = {match.group(1)} s"):
        loop.simulate(np.zeros(5), step_reference(sample))
    # in a batch the message names the parameter set
    with pytest.raises(StabilityError, match=r"parameter set 1"):
        loop.simulate_batch(
            np.zeros(5), step_reference(600), [PARAMS, PARAMS], PC=[pid().params, ctrl.params]
        )
