"""The plant ODE of both rigs: CasADi vs the Pinocchio reference, power balance, slack,
the rigid limit, and the no-load calibration against thesis 5.7."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from wristdyn.calibration import THESIS_NO_LOAD_DEG_S, calibrated_radii, no_load_speeds
from wristdyn.drivetrain import DriveTrain
from wristdyn.exceptions import ParameterError
from wristdyn.model import load_rig
from wristdyn.plant import Plant
from wristdyn.rigs import RIGS, get_rig
from wristdyn.tendon import TendonParams

N_STATES = 100


def _plant(name: str, smooth: bool = False, **drive_changes: object) -> Plant:
    drive = get_rig(name).drive_train()
    if drive_changes:
        drive = dataclasses.replace(drive, **drive_changes)
    return Plant(load_rig(name), drive, smooth=smooth)


def _random_state(pl: Plant, rng: np.random.Generator) -> np.ndarray:
    """Near the home stretch (tendons taut or slack at random), random speeds/currents."""
    x = pl.initial_state(rng.uniform(-0.4, 0.4, pl.n))
    x[pl.n : 2 * pl.n] = rng.normal(0.0, 1.0, pl.n)
    x[2 * pl.n : 2 * pl.n + pl.m] += rng.normal(0.0, 2e-3, pl.m)
    x[2 * pl.n + pl.m : 2 * pl.n + 2 * pl.m] = rng.normal(0.0, 3.0, pl.m)
    if pl.has_current:
        x[2 * pl.n + 2 * pl.m :] = rng.normal(0.0, 0.5, pl.m)
    return x


@pytest.mark.parametrize("smooth", [False, True], ids=["exact", "smooth"])
@pytest.mark.parametrize("name", list(RIGS))
def test_casadi_rhs_equals_pinocchio_reference(name: str, smooth: bool) -> None:
    """ẋ from the CasADi ODE (adam terms) vs the numpy RHS on pin.aba: relative 1e-10 of
    each state's derivative scale, at 100 seeded states."""
    pl = _plant(name, smooth)
    f = pl.ode()
    p = pl.parameters().array
    rng = np.random.default_rng(10)
    for _ in range(N_STATES):
        x = _random_state(pl, rng)
        u = rng.uniform(-12.0, 12.0, pl.m)
        a = np.array(f(x, u, p)).ravel()
        b = pl.rhs_numpy(x, u, p)
        assert np.allclose(a, b, rtol=1e-10, atol=1e-10 * np.max(np.abs(b))), a - b


@pytest.mark.parametrize("name", list(RIGS))
def test_power_balance(name: str) -> None:
    """Electrical power in = copper + conversion + motor friction + gearbox + joint
    friction + tendon damping + dE/dt, with dE/dt = ∇E·f by automatic differentiation of
    the stored energy (an expression built apart from the ODE). Relative 1e-9 of the
    largest flow, 100 seeded states."""
    pl = _plant(name)
    energy, flows, f = pl.energy(), pl.power_flows(), pl.ode()
    x = ca.SX.sym("x", pl.nx)
    u = ca.SX.sym("u", pl.m)
    p = ca.SX.sym("p", len(pl.parameters()))
    de_dt = ca.Function("dE", [x, u, p], [ca.jtimes(energy(x, p), x, f(x, u, p))])
    pv = pl.parameters().array
    rng = np.random.default_rng(11)
    for _ in range(N_STATES):
        xx = _random_state(pl, rng)
        uu = rng.uniform(-12.0, 12.0, pl.m)
        fl = [float(v) for v in flows(xx, uu, pv)]
        assert all(v >= -1e-15 for v in fl[3:]), fl  # friction and damping losses dissipate
        balance = fl[0] - sum(fl[1:])
        assert balance == pytest.approx(float(de_dt(xx, uu, pv)), abs=1e-9 * max(map(abs, fl)))


def test_slack_deadband_decouples_joint_and_motor() -> None:
    """Rig 1 with 1 mm slack and no pretension: anywhere inside the deadband the tension is
    exactly zero, so the joint moves as if no tendon were there (gravity and friction
    only) whatever the motors do; past the slack the tension is k (e − s) + c ė."""
    params = get_rig("tendon_rig_1dof")
    cable = TendonParams(k=1.3e5, c=50.0, s=1e-3, e0=0.0)
    drive = dataclasses.replace(params.drive_train(), tendons=(cable, cable))
    pl = Plant(load_rig("tendon_rig_1dof"), drive)
    out = pl.outputs()
    p = pl.parameters().array
    r_m = params.motor_pulley_radius
    rng = np.random.default_rng(12)
    for _ in range(20):
        x = pl.initial_state([0.3])
        x[2:4] += rng.uniform(-0.9e-3, 0.9e-3, 2) / r_m  # |stretch| < 0.9 mm < slack
        x[4:6] = rng.normal(0, 1e-3, 2)  # motors creeping: ė ≠ 0 but still slack
        x[6:8] = rng.normal(0, 1.0, 2)
        tension = np.array(out(x, np.zeros(2), p)[0]).ravel()
        assert np.all(tension == 0.0)
        a1 = pl.rhs_numpy(x, rng.uniform(-10, 10, 2), p)[1]
        tau_f = drive.joint_friction[0].torque(x[1])
        a2 = pin.aba(pl.rig.model, pl.rig.data(), x[:1], x[1:2], np.array([tau_f]))[0]
        assert a1 == pytest.approx(a2, rel=1e-12)
    # past the slack: stretch 2 mm on tendon +, stretch rate 0.01 m/s
    x = pl.initial_state([0.0])
    x[2] = -2e-3 / r_m
    x[4] = -0.01 / r_m
    tension = np.array(out(x, np.zeros(2), p)[0]).ravel()
    assert tension[0] == pytest.approx(1.3e5 * (2e-3 - 1e-3) + 50.0 * 0.01, rel=1e-12)
    assert tension[1] == 0.0


def test_stiff_tendons_approach_rigid_gear_train() -> None:
    """Rig 1 with k = 1e7 N/m tendons, no slack and no TSAS, both motors at ±8 V from
    rest: the joint trajectory approaches the rigid model in which both motor shafts turn
    at ±(r_j/r_m) q̇, J_eff q̈ = ρ (τ_out,+ − τ_out,−) − friction − gravity."""
    params = get_rig("tendon_rig_1dof")
    cable = TendonParams(k=1e7, c=200.0, s=0.0).with_pretension(20.0)
    drive = dataclasses.replace(params.drive_train(), tendons=(cable, cable))
    rig = load_rig("tendon_rig_1dof")
    pl = Plant(rig, drive, smooth=True)
    x = ca.SX.sym("x", pl.nx)
    u = np.array([8.0, -8.0])
    t_end = 0.3
    sim = ca.integrator(
        "s",
        "cvodes",
        {"x": x, "ode": pl.ode()(x, u, pl.parameters().array)},
        0.0,
        t_end,
        {"reltol": 1e-10, "abstol": 1e-12},
    )
    q_full = float(sim(x0=pl.initial_state())["xf"][0])

    # rigid model: state (q, v, i+, i-), written independently of the plant code
    gm = drive.motors[0]
    rho = params.pulley_pitch_radius / params.motor_pulley_radius
    j_eff = float(
        rig.model.inertias[1].inertia[1, 1]
        + rig.model.inertias[1].mass
        * (rig.model.inertias[1].lever[0] ** 2 + rig.model.inertias[1].lever[2] ** 2)
    )
    j_eff += 2 * rho**2 * drive.output_inertia[0]
    fr = drive.joint_friction[0]
    mass, lever = rig.model.inertias[1].mass, rig.model.inertias[1].lever

    def rigid(_t: float, s: np.ndarray) -> np.ndarray:
        q, v, ip, im = s
        w = rho * v
        tp = gm.output_torque(ip, w, smooth=True)
        tm = gm.output_torque(im, -w, smooth=True)
        grav = -mass * 9.81 * (-lever[2] * np.sin(q) - lever[0] * np.cos(q))
        acc = (rho * (tp - tm) + fr.torque(v, smooth=True) + grav) / j_eff
        return np.array(
            [v, acc, gm.current_derivative(u[0], ip, w), gm.current_derivative(u[1], im, -w)]
        )

    from scipy.integrate import solve_ivp

    ref = solve_ivp(rigid, (0.0, t_end), np.zeros(4), method="LSODA", rtol=1e-10, atol=1e-12)
    q_rigid = ref.y[0, -1]
    assert q_rigid > 0.5
    assert q_full == pytest.approx(q_rigid, rel=2e-3)


def test_wrist_no_load_speeds_match_thesis() -> None:
    """Thesis 5.7: 58.5 °/s (X, Z) and 16.8 °/s (Y) at 10 V, within 5 % on the full plant."""
    rows = no_load_speeds()
    assert [r.joint for r in rows] == ["X", "Z", "Y"]
    for r in rows:
        assert abs(r.error_percent) < 5.0, r
    radii = calibrated_radii()
    assert radii["X"] == pytest.approx(
        get_rig("spherical_wrist_3dof").joint_pulley_radius, rel=0.01
    )
    assert set(THESIS_NO_LOAD_DEG_S) == {"X", "Y", "Z"}


def test_bad_drive_train_is_rejected() -> None:
    drive = get_rig("spherical_wrist_3dof").drive_train()
    with pytest.raises(ParameterError, match="motors has 5 entries"):
        dataclasses.replace(drive, motors=drive.motors[:5])
    with pytest.raises(ParameterError, match="motor_pulley_radius must be positive"):
        dataclasses.replace(drive, motor_pulley_radius=(0.003,) * 5 + (-0.001,))
    with pytest.raises(ParameterError, match="joint_friction has 2 laws"):
        DriveTrain(
            drive.coupling,
            drive.motors,
            drive.motor_pulley_radius,
            drive.motor_pulley_inertia,
            drive.tendons,
            drive.joint_friction[:2],
        )
    rig1 = load_rig("tendon_rig_1dof")
    with pytest.raises(ParameterError, match="differ from the rig"):
        Plant(rig1, drive)
