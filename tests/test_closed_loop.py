"""Checks of wristdyn.closed_loop: the joint motor model, the cascade's dead zone, the
observer's estimate and the compiled loop, each against an independent computation.

Runtime: three compiled runs (rig 1 exact and smooth, the wrist with its observer),
a few CVODES integrations; well under a minute with a cold compile cache.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import curve_fit

from wristdyn.closed_loop import (
    cascade_controller,
    joint_motor_model,
    observer_controller,
    rig_plant,
    sensed_plant,
    step_reference,
)
from wristdyn.control.observer import ObserverController
from wristdyn.simulation import ClosedLoop, SimOptions, simulate_reference
from wristdyn.units import deg2rad

WRIST = "spherical_wrist_3dof"
RIG1 = "tendon_rig_1dof"
ALL_LOGS = ("states", "inputs", "measurements", "references", "controller_states")


def _pair_voltage(plant, joint: str, u: float) -> np.ndarray:
    """Motor voltages [V] putting pair voltage u on ``joint``'s own two motors (signs of
    their pulley wraps), 0 V on the others."""
    j = plant.joint_names.index(joint)
    uu = np.zeros(plant.m)
    for t, d in enumerate(plant.drive.coupling.drives):
        if d == joint:
            uu[t] = u * np.sign(plant.drive.coupling.R[t, j])
    return uu


def _open_loop_angle(plant, u: np.ndarray, grid: np.ndarray, joint: str) -> np.ndarray:
    """Joint angle q(t) [rad] on ``grid`` [s] from rest at home under constant motor
    voltages u [V]; CVODES on the plant (rtol 1e-9)."""
    x = ca.SX.sym("x", plant.nx)
    us = ca.SX.sym("u", plant.m)
    dae = {"x": x, "p": us, "ode": plant.ode()(x, us, ca.DM(plant.parameters().array))}
    sim = ca.integrator("ol", "cvodes", dae, 0.0, grid[1:], {"reltol": 1e-9, "abstol": 1e-11})
    xs = np.array(sim(x0=plant.initial_state(), p=u)["xf"])
    return np.concatenate([[0.0], xs[plant.joint_names.index(joint)]])


@pytest.mark.parametrize("rig, joint", [(WRIST, "X"), (WRIST, "Z"), (WRIST, "Y"), (RIG1, "shaft")])
def test_joint_motor_model_matches_first_order_fit_of_the_plant(rig, joint):
    """α, β of joint_motor_model (closed form from the drive train) against a first-order
    fit of the full plant's open-loop response to pair-voltage steps of 4 V and 8 V.

    The fit is on the joint ANGLE, q(t) = v∞ (t − τ(1 − e^{−t/τ})) over 0.3 s (integrating
    once averages out the tendons' elastic mode, ≈ 37 Hz with ζ ≈ 0.1 on the wrist);
    α_fit = 1/τ (mean of both steps) and β_fit = α_fit Δv∞/ΔU, the difference of the two
    steps cancelling the motors' Coulomb friction (a voltage offset of τ_c R/Kt).
    Tolerance 10 %. What the 2-state model leaves out: tendon elasticity (the elastic mode
    and the stretch under load), the armature inductance (τ_a = L/R ≈ 0.5 ms vs 34 ms),
    the motors' viscous friction (≈ 2 % of the back-emf damping on the wrist), the joint
    friction and gravity (Z tilts the hand), and the gearhead efficiency law: the model's
    η holds while the motors drive the load; a back-driven gearhead (the load driving the
    motors) loses differently, so α, β describe the motoring (accelerating) phase only,
    which is what a step from rest is.
    """
    plant = rig_plant(rig, smooth=True)
    model = joint_motor_model(plant, joint)
    grid = np.linspace(0.0, 0.3, 301)

    def ramp(t, v_inf, tau):
        return v_inf * (t - tau * (1.0 - np.exp(-t / tau)))

    fits = {}
    for volts in (4.0, 8.0):
        q = _open_loop_angle(plant, _pair_voltage(plant, joint, volts), grid, joint)
        (v_inf, tau), _ = curve_fit(ramp, grid, q, p0=[q[-1] / grid[-1], 0.03])
        # the first-order shape itself fits (2 % of the final angle)
        assert np.max(np.abs(ramp(grid, v_inf, tau) - q)) < 0.02 * abs(q[-1])
        fits[volts] = (v_inf, tau)
    alpha_fit = float(np.mean([1.0 / tau for _, tau in fits.values()]))
    beta_fit = alpha_fit * (fits[8.0][0] - fits[4.0][0]) / 4.0
    assert alpha_fit == pytest.approx(model.alpha, rel=0.10)
    assert beta_fit == pytest.approx(model.beta, rel=0.10)


@pytest.fixture(scope="module")
def rig1_cascade():
    plant = rig_plant(RIG1)
    return plant, ClosedLoop(sensed_plant(plant), cascade_controller(plant), SimOptions(n_sub=10))


@pytest.mark.parametrize("step_deg", [2.0, 5.0, -3.0, 10.0])
def test_rig1_cascade_settles_at_the_dead_zone(rig1_cascade, step_deg):
    """Rig 1 under the default cascade, a small step: 5 s later the joint is within the
    ±0.25° dead zone (thesis 3.4) plus a margin of 0.05°, over the whole last 0.5 s.

    Margin: the position PID sees only the error beyond the dead-zone edge, so after an
    overshoot the joint returns to the edge from outside as its integral (Ti = 1.25 s)
    unwinds; 5 s leaves an excess below 0.05° for steps up to 10°.
    """
    plant, loop = rig1_cascade
    target = deg2rad(step_deg)
    tr = loop.simulate(plant.initial_state(), step_reference(plant, {"shaft": target}, 5.0))
    err = tr["q.shaft"] - target
    assert abs(tr["q.shaft"][-1]) > 0.5 * abs(target)  # it moved
    assert np.max(np.abs(err[tr.time >= 4.5])) <= deg2rad(0.25 + 0.05)


def test_rig1_cascade_ignores_a_step_inside_the_dead_zone(rig1_cascade):
    """A 0.2° step lies inside the ±0.25° dead zone: the position PID sees a zero error,
    so the run equals, sample for sample, the run with no step at all, and the joint
    stays at home (below 1e-9 rad).

    (The two runs are not motionless: at the plant's "rest" state the tendon pretension
    back-drives the motors, whose exact Coulomb law gives no holding torque at zero speed;
    the motor shafts creep and the velocity loops answer with a few 10 mV.)"""
    plant, loop = rig1_cascade
    runs = [
        loop.simulate(plant.initial_state(), step_reference(plant, {"shaft": deg2rad(a)}, 5.0))
        for a in (0.2, 0.0)
    ]
    for name in ("q.shaft", "v.shaft", "u.shaft+", "u.shaft-", "omega_m.shaft+"):
        assert np.array_equal(runs[0][name], runs[1][name]), name
    assert np.max(np.abs(runs[0]["q.shaft"])) < 1e-9


@pytest.fixture(scope="module")
def wrist_observer_runs():
    """The wrist under the thesis-design observer (poles at −α/3), one joint stepped at a
    time, controller states logged."""
    plant = rig_plant(WRIST)
    loop = ClosedLoop(sensed_plant(plant), observer_controller(plant), SimOptions(log=ALL_LOGS))
    runs = {}
    for joint, step_deg in (("X", 45.0), ("Y", 20.0), ("Z", -10.0)):
        ref = step_reference(plant, {joint: deg2rad(step_deg)}, 3.0)
        runs[joint] = loop.simulate(plant.initial_state(), ref)
    return plant, runs


def _observer_matrices(plant, joint: str):
    """Φ, Γ, l of the joint's observer as observer_controller designs it (thesis poles)."""
    mdl = joint_motor_model(plant, joint)
    pole = -mdl.alpha / 3.0
    oc = ObserverController.design(mdl.alpha, mdl.beta, [pole, pole], [pole, pole], ts=1e-3)
    phi, gam = oc.matrices()
    return np.asarray(phi), np.asarray(gam).reshape(2), np.asarray(oc.observer_gain)


def _pair_input(plant, tr, joint: str) -> np.ndarray:
    """The joint's pair voltage u[k] [V] from its first motor's applied voltage."""
    j = plant.joint_names.index(joint)
    t = list(plant.drive.coupling.drives).index(joint)
    return tr[f"u.{plant.tendon_names[t]}"] * np.sign(plant.drive.coupling.R[t, j])


@pytest.mark.parametrize("joint", ["X", "Y", "Z"])
def test_observer_error_obeys_the_error_recursion(wrist_observer_runs, joint):
    """The estimation error ε = x − x̂ of the in-loop observer (trace channels θ̂, ω̂ vs the
    plant's q, v) equals, to 1e-10 rad and 1e-9 rad/s, the Luenberger error recursion
    ε[k+1] = (Φ − l c) ε[k] + d[k] driven by the true plant's one-step model residual
    d[k] = x[k+1] − Φ x[k] − Γ u[k] (numpy, from the trace's states and applied
    voltages). This holds only if the observer sees the applied (saturated) pair voltage
    with the right sign and the pot of its own joint."""
    plant, runs = wrist_observer_runs
    tr = runs[joint]
    phi, gam, ell = _observer_matrices(plant, joint)
    x = np.stack([tr[f"q.{joint}"], tr[f"v.{joint}"]], axis=1)
    xh = np.stack([tr[f"theta_hat.{joint}"], tr[f"omega_hat.{joint}"]], axis=1)
    u = _pair_input(plant, tr, joint)
    d = x[1:] - x[:-1] @ phi.T - np.outer(u[:-1], gam)
    f = phi - np.outer(ell, [1.0, 0.0])
    eps = np.zeros_like(x)
    for k in range(len(x) - 1):
        eps[k + 1] = f @ eps[k] + d[k]
    err = x - xh
    assert np.max(np.abs(eps[:, 0] - err[:, 0])) < 1e-10
    assert np.max(np.abs(eps[:, 1] - err[:, 1])) < 1e-9


@pytest.mark.parametrize("joint", ["X", "Y", "Z"])
def test_observer_estimate_tracks_the_joint(wrist_observer_runs, joint):
    """θ̂ and ω̂ track the true joint angle and speed.

    Tolerances: |θ̂ − θ| ≤ 2.5°, |ω̂ − ω| ≤ 0.4 rad/s (40 % of X's 1.02 rad/s no-load
    speed) over the whole run. The thesis's observer poles (−α/3 ≈ −9.9 1/s) are slow: the
    model lacks the motors' Coulomb friction (a 0.55 V offset), which biases θ̂ by about
    1° at rest (2x that while the friction reverses), and the 10 V switching transients
    (inductance, tendon stretch) are followed with a lag of ~0.1 s.
    At rest the bias is the observer's fixed point for the voltage the friction holds:
    ε_ss = (I − Φ + l c)⁻¹ (−Γ u_ss), checked to 2 % (closed form vs the run's end).
    """
    plant, runs = wrist_observer_runs
    tr = runs[joint]
    e_th = tr[f"theta_hat.{joint}"] - tr[f"q.{joint}"]
    e_om = tr[f"omega_hat.{joint}"] - tr[f"v.{joint}"]
    assert np.max(np.abs(e_th)) <= deg2rad(2.5)
    assert np.max(np.abs(e_om)) <= 0.4
    assert abs(tr[f"v.{joint}"][-1]) < 1e-3  # at rest at the end
    phi, gam, ell = _observer_matrices(plant, joint)
    u_ss = _pair_input(plant, tr, joint)[-1]
    eps_ss = np.linalg.solve(np.eye(2) - phi + np.outer(ell, [1.0, 0.0]), -gam * u_ss)
    assert -e_th[-1] == pytest.approx(eps_ss[0], rel=0.02)
    assert -e_om[-1] == pytest.approx(eps_ss[1], rel=0.02)
    assert abs(eps_ss[0]) > deg2rad(0.1)  # the bias is real, not a trivially zero check


def test_compiled_loop_equals_cvodes_reference():
    """Rig 1 (smooth laws) under the cascade, 5° step, 0.3 s: the compiled fixed-step run
    (RK4, 10 substeps of 0.1 ms) equals the reference loop (same controller ticks, CVODES
    at rtol 1e-10 between ticks) to 1e-8 rad, 1e-5 rad/s and 1e-6 V: the RK4 error at
    h = 0.1 ms on the stiffest mode (the tendons) and nothing else."""
    plant = rig_plant(RIG1, smooth=True)
    sp = sensed_plant(plant)
    ctl = cascade_controller(plant)
    ref = step_reference(plant, {"shaft": deg2rad(5.0)}, 0.3)
    fast = ClosedLoop(sp, ctl, SimOptions(n_sub=10)).simulate(plant.initial_state(), ref)
    slow = simulate_reference(sp, ctl, plant.initial_state(), ref, rtol=1e-10, atol=1e-12)
    assert fast.meta["compiled"]
    assert np.max(np.abs(slow["q.shaft"])) > deg2rad(4.0)  # the step happened
    assert np.max(np.abs(fast["q.shaft"] - slow["q.shaft"])) < 1e-8
    assert np.max(np.abs(fast["v.shaft"] - slow["v.shaft"])) < 1e-5
    for t in plant.tendon_names:
        assert np.max(np.abs(fast[f"u.{t}"] - slow[f"u.{t}"])) < 1e-6
        assert np.max(np.abs(fast[f"omega_m.{t}"] - slow[f"omega_m.{t}"])) < 1e-5
