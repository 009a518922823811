"""The MuJoCo wrist generated from the rig parameters against wristdyn's plant.

Two independent simulators of the same parameters: MuJoCo (its dcmotor actuators, fixed
tendons with a springlength deadband, joint damping and friction loss, its RK4) and the
wristdyn plant ODE under the wristdyn engine (RK4), both at steps whose integration
error is far below the tolerances stated per test. Where the two models are the same
law (gearbox without loss, taut tendons) they must agree closely; with the gearbox loss
the back-driven motor differs by design (see :mod:`wristdyn.mujoco_wrist`) and the
tolerance is wider.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

pytest.importorskip("mujoco")

from wristdyn.closed_loop import cascade_controller, rig_plant, sensed_plant, sine_reference
from wristdyn.exceptions import ParameterError
from wristdyn.mujoco_wrist import MujocoClosedLoop, build_mujoco_wrist
from wristdyn.params import NamedVector
from wristdyn.simulation import ClosedLoop, Controller, SimOptions

RIG = "spherical_wrist_3dof"
#: ±10 V on each pair: the "+" motor of a pair +10 V, the "−" one −10 V
PAIR_VOLTS = np.array([10.0, -10.0, 10.0, -10.0, 10.0, -10.0])
H_MJ = 1e-4  # MuJoCo RK4 step [s]
N_SUB = 10  # wristdyn RK4 substeps per 1 ms tick (h = 1e-4 s)


def hold_controller(plant) -> Controller:
    """A 'controller' that applies its reference as the motor voltages [V]."""
    xc = ca.SX.sym("xc", 0)
    y = ca.SX.sym("y", plant.n + plant.m)
    r = ca.SX.sym("r", plant.m)
    pc = ca.SX.sym("pc", 0)
    return Controller(
        step=ca.Function("hold", [xc, y, r, pc], [xc, r]),
        states=(),
        references=tuple((f"u.{t}", "V") for t in plant.tendon_names),
        params=NamedVector([], [], []),
        name="hold",
    )


def wristdyn_open_loop(plant, u, duration, p=None):
    """Plant states (K, nx) at 1 ms ticks under constant voltages u [V] (engine, RK4)."""
    k = round(duration / 1e-3) + 1
    loop = ClosedLoop(
        sensed_plant(plant),
        hold_controller(plant),
        SimOptions(method="rk4", n_sub=N_SUB, compile=False, log=("states",)),
    )
    tr = loop.simulate(plant.initial_state(), np.tile(u, (k, 1)), p=p)
    return np.stack([tr[n] for n in plant.state_names], axis=1)


def elastic_tension(plant, x, p):
    """k (e − s)⁺ [N] of every tendon at plant state x, from the plant's laws."""
    n, m = plant.n, plant.m
    drive = plant.drive
    e = drive.coupling.R @ x[:n] - drive.r_m * x[2 * n : 2 * n + m] - drive.e0
    out = []
    for i, (t, law) in enumerate(zip(plant.tendon_names, drive.tendons, strict=True)):
        cable = dataclasses.replace(law, k=p[f"tendon.{t}.k"], c=0.0, s=p[f"tendon.{t}.slack"])
        out.append(float(cable.tension(e[i], 0.0)))
    return np.array(out)


@pytest.fixture(scope="module")
def lossless():
    """The wrist with a lossless gearhead: then the two motor laws are the same."""
    return rig_plant(RIG, gearhead_efficiency=1.0)


def test_generated_model_couples_joints_and_motors_by_R_and_r_m(lossless):
    mw = build_mujoco_wrist(lossless, timestep=H_MJ)
    m = mw.model
    assert (m.nv, m.ntendon, m.nu, m.na) == (9, 6, 6, 6)
    rng = np.random.default_rng(3)
    x = lossless.initial_state()
    x[:3] = rng.uniform(-0.5, 0.5, 3)
    x[6:12] = rng.uniform(-5, 5, 6)
    mw.set_state(x)
    # MuJoCo's tendon Jacobian dL/d(q, θ) is [R, −diag(r_m)] (exact coefficients)
    jac = mw.tendon_jacobian()
    np.testing.assert_allclose(jac[:, :3], lossless.drive.coupling.R, rtol=0, atol=0)
    np.testing.assert_allclose(jac[:, 3:], -np.diag(lossless.drive.r_m), rtol=0, atol=0)
    # and the lengths are e + e0 of the plant's stretch at the same state
    e = lossless.drive.coupling.R @ x[:3] - lossless.drive.r_m * x[6:12]
    np.testing.assert_allclose(mw.tendon_length(), e, rtol=0, atol=1e-15)
    # state round trip in the plant's layout (current included)
    x[18:] = rng.uniform(-0.1, 0.1, 6)
    mw.set_state(x)
    np.testing.assert_allclose(mw.state(), x, rtol=1e-14, atol=1e-15)


def test_open_loop_at_10_V_matches_the_plant_with_a_lossless_gearhead(lossless):
    p = lossless.parameters()
    mw = build_mujoco_wrist(lossless, timestep=H_MJ, integrator="rk4")
    _, xm = mw.simulate_open_loop(PAIR_VOLTS, 1.0)
    xw = wristdyn_open_loop(lossless, PAIR_VOLTS, 1.0)
    xm_ticks = xm[::10]  # MuJoCo samples every 0.1 ms, the engine every 1 ms
    assert xm_ticks.shape == xw.shape
    n, m = lossless.n, lossless.m
    v_w, v_m = xw[:, n : 2 * n], xm_ticks[:, n : 2 * n]
    w_w, w_m = xw[:, 2 * n + m : 2 * n + 2 * m], xm_ticks[:, 2 * n + m : 2 * n + 2 * m]
    i_w, i_m = xw[:, 2 * n + 2 * m :], xm_ticks[:, 2 * n + 2 * m :]
    # moving at speed (the joints reach ~0.3-0.9 rad/s): the same laws, integration and
    # start-up (Coulomb at rest) differences only — 1e-4 of the speeds and of the travel
    assert np.max(np.abs(v_m[-1] - v_w[-1]) / np.abs(v_w[-1])) < 1e-4
    assert np.max(np.abs(w_m[-1] - w_w[-1]) / np.abs(w_w[-1])) < 1e-4
    assert np.max(np.abs(i_m[-1] - i_w[-1]) / np.abs(i_w[-1])) < 1e-3
    assert np.max(np.abs(xm_ticks[:, :n] - xw[:, :n])) < 1e-4  # [rad], ~0.3-0.9 rad travel
    # whole run [rad/s]: the first milliseconds differ most, where the joints start from
    # rest (friction loss is a soft constraint in MuJoCo, the exact sign in the plant)
    assert np.max(np.abs(v_m - v_w)) < 5e-3
    # steady joint speeds are those of the free gearmotors through the routing
    assert np.all(np.abs(v_w[-1]) > 0.25)
    # tensions at the end, where every tendon is taut in both (elastic part k (e − s))
    mw.set_state(xm[-1])
    t_m = mw.spring_tension()
    t_w = elastic_tension(lossless, xw[-1], p)
    assert np.all(t_w > 0.5) and np.all(t_m > 0.5)
    np.testing.assert_allclose(t_m, t_w, rtol=2e-3)


def test_open_loop_at_10_V_with_the_gearbox_loss():
    plant = rig_plant(RIG)  # η = 0.7
    mw = build_mujoco_wrist(plant, timestep=H_MJ, integrator="rk4")
    _, xm = mw.simulate_open_loop(PAIR_VOLTS, 1.0)
    xw = wristdyn_open_loop(plant, PAIR_VOLTS, 1.0)
    n = plant.n
    # the driving motor of each pair is the same law; its antagonist is back-driven,
    # where MuJoCo transmits η N Kt i instead of N Kt i / η: the joint speeds (set by
    # the motors' speed–torque lines near no load) agree to 1 %
    v_w, v_m = xw[-1, n : 2 * n], xm[-1, n : 2 * n]
    assert np.max(np.abs(v_m - v_w) / np.abs(v_w)) < 1e-2


def test_slack_deadband_gives_no_tension_inside_and_k_beyond():
    plant = rig_plant(RIG)
    slack = 1e-3
    p = plant.parameters().replace(**{f"tendon.{t}.slack": slack for t in plant.tendon_names})
    mw = build_mujoco_wrist(plant, p, timestep=H_MJ)
    k = p["tendon.Z+.k"]
    b = plant.drive.e0[2] + slack
    np.testing.assert_allclose(mw.taut_length[2], b, rtol=0, atol=1e-18)
    r_m = plant.drive.r_m[2]
    # tendon Z+ length L = −r_m θ at q = 0: sweep from deep compression (0.9 m below the
    # taut length, far beyond any motion of the rig) through the deadband to taut
    lengths = np.concatenate(
        [b - np.array([0.9, 0.1, 1e-3, 1e-6, 0.0]), b + np.array([1e-6, 2e-4])]
    )
    for length in lengths:
        x = plant.initial_state()
        x[6:12] = 0.0
        x[6 + 2] = -length / r_m
        mw.set_state(x)
        tension = mw.spring_tension()[2]
        expected = k * max(length - b, 0.0)
        assert tension == pytest.approx(expected, rel=1e-9, abs=1e-12), length


def _slack_runs(plant, p, duration):
    """(MuJoCo, wristdyn) states with X+ winding at 3 V and with no voltage at all."""
    wind = np.zeros(6)
    wind[4] = 3.0  # X+ winds its tendon: its length falls further into the deadband
    mw = build_mujoco_wrist(plant, p, timestep=H_MJ, integrator="rk4")
    runs = {}
    for name, u in (("wind", wind), ("off", np.zeros(6))):
        _, xm = mw.simulate_open_loop(u, duration)
        runs[name] = (xm[::10], wristdyn_open_loop(plant, u, duration, p=p))
    return mw, runs


def test_motor_runs_free_inside_the_deadband():
    """Slack beyond the pretension stretch and no tendon damping: a motor winding its
    tendon slack feels no load. Its tension stays exactly zero, it spins up as the free
    gearmotor (the same law in both models), and the links (which sag under gravity onto
    the other tendons) move exactly as with that motor off — in both models."""
    plant = rig_plant(RIG)
    slack = 2e-3  # > T0/k = 0.19 mm: every tendon slack at home
    p = plant.parameters().replace(
        **{f"tendon.{t}.slack": slack for t in plant.tendon_names},
        **{f"tendon.{t}.c": 0.0 for t in plant.tendon_names},
    )
    mw, runs = _slack_runs(plant, p, 0.2)
    n, m = plant.n, plant.m
    xm, xw = runs["wind"]
    for x in xm[::10]:
        mw.set_state(x)
        assert mw.spring_tension()[4] == 0.0
        assert mw.tendon_length()[4] < mw.taut_length[4]
    w_m, w_w = xm[:, 2 * n + m + 4], xw[:, 2 * n + m + 4]
    assert w_w[-1] > 1.0  # the motor did spin up [rad/s]
    assert abs(w_m[-1] - w_w[-1]) / w_w[-1] < 1e-4
    # the spin-up (time constant J_out R/(η N² Kt Ke) ≈ 34 ms, sampled every 1 ms) is
    # the gearmotor driving its own inertia: η, the friction and the inductance all show.
    # Breakaway from rest differs by ~0.2 ms (friction loss as a soft constraint vs the
    # exact sign), 1.3e-3 of the final speed at worst; a missing η would be ~40 %
    assert np.max(np.abs(w_m - w_w)) < 5e-3 * w_w[-1]
    # the winding motor does not reach the links: exactly in the plant; in MuJoCo up to the
    # constraint solver's tolerance (the friction-loss rows of all dofs are solved together)
    for k, tol in ((0, 1e-7), (1, 1e-12)):
        assert np.max(np.abs(runs["wind"][k][:, : 2 * n] - runs["off"][k][:, : 2 * n])) < tol


def test_tendon_damping_acts_inside_the_deadband_in_mujoco_only():
    """The documented difference: MuJoCo's tendon damping is not gated by the deadband,
    so with c > 0 the winding motor drags the links through its slack tendon."""
    plant = rig_plant(RIG)
    p = plant.parameters().replace(**{f"tendon.{t}.slack": 2e-3 for t in plant.tendon_names})
    _, runs = _slack_runs(plant, p, 0.1)
    n = plant.n
    gap = {
        k: np.max(np.abs(runs["wind"][k][:, n : 2 * n] - runs["off"][k][:, n : 2 * n]))
        for k in (0, 1)
    }
    assert gap[1] < 1e-12  # plant: no force through a slack tendon [rad/s]
    assert gap[0] > 1e-3  # MuJoCo: c r ω_m acts on the links [rad/s]


def test_closed_loop_tracks_like_the_plant(lossless):
    """One second of the cascade on both simulators (lossless gearhead, taut tendons):
    the joint angles agree to 1e-3 rad (Coulomb friction: exact sign vs constraint)."""
    ct = cascade_controller(lossless)
    ref = sine_reference(lossless, {"Y": 0.1, "Z": 0.3, "X": -0.3}, 2 * np.pi * 0.5, 1.0)
    loop = ClosedLoop(
        sensed_plant(lossless), ct, SimOptions(method="rk4", n_sub=N_SUB, compile=False)
    )
    tr = loop.simulate(lossless.initial_state(), ref)
    q_w = np.stack([tr[f"q.{j}"] for j in lossless.joint_names], axis=1)
    mw = build_mujoco_wrist(lossless, timestep=H_MJ, integrator="rk4")
    q_m = MujocoClosedLoop(mw, ct, compile=False).run(ref)
    assert np.max(np.abs(q_w[:, 1])) > 0.2  # it does move Z towards its 0.3 rad amplitude
    assert np.max(np.abs(q_m - q_w)) < 1e-3


def test_bad_arguments_are_refused(lossless):
    with pytest.raises(ParameterError, match="integrator"):
        build_mujoco_wrist(lossless, integrator="rk45")
    with pytest.raises(ParameterError, match="unknown parameters"):
        build_mujoco_wrist(lossless, {"tendon.W.k": 1.0})
    mw = build_mujoco_wrist(lossless, timestep=3e-4)
    with pytest.raises(ParameterError, match="whole multiple"):
        MujocoClosedLoop(mw, cascade_controller(lossless))
