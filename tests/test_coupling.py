"""Checks of the cross-coupling analysis (wristdyn.coupling), each against an independent
computation: closed forms of the routing, finite differences of Pinocchio's dynamics, and
a slow dynamic simulation of the plant for the backlash loop."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from wristdyn.coupling import (
    centrifugal_matrix,
    drive_inertia,
    free_acceleration_coupling,
    free_play,
    hysteresis_loop,
    inertial_maps,
    load_coupling,
    locked_motor_coupling,
    lost_length_laws,
    mass_matrix,
    normalized_coupling,
    servoed_coupling,
    velocity_torques,
    with_payload,
    workspace_grid,
)
from wristdyn.model import RigModel
from wristdyn.params import NamedVector
from wristdyn.rigs import SphericalWrist3Dof
from wristdyn.tendon import TendonParams, spherical_wrist_routing

JOINTS = ("Y", "Z", "X")


def _routing(r_joint: dict[str, float], r_idler: dict[str, float] | None):
    return spherical_wrist_routing(r_joint, r_idler, order=JOINTS).coupling_matrix()


def _laws(k: float, slack: float, pretension: float) -> tuple[TendonParams, ...]:
    base = TendonParams(k=k, c=0.0, s=0.0)
    return lost_length_laws((base,) * 6, slack, pretension=pretension)


# --------------------------------------------------------------- transmission


def test_no_idlers_no_slack_means_no_transmission_coupling() -> None:
    """R block-diagonal (no idler terms) and taut, slack-free tendons: every transmission
    coupling measure is the identity (tolerance 1e-12)."""
    cm = _routing({"Y": 0.068, "Z": 0.0195, "X": 0.0195}, None)
    assert all(np.count_nonzero(row) == 1 for row in cm.R)  # no idler terms
    r_m = 0.003
    laws = _laws(2.6e4, 0.0, 5.0)
    eye = np.eye(3)
    assert np.allclose(locked_motor_coupling(cm, r_m), eye, atol=1e-12)
    assert np.allclose(load_coupling(cm, laws, r_m), eye, atol=1e-12)
    assert np.allclose(servoed_coupling(cm, r_m, 3.0), eye, atol=1e-12)
    for moved in JOINTS:
        loop = hysteresis_loop(cm, laws, r_m, moved, np.radians(15.0), n=8)
        others = [JOINTS.index(j) for j in JOINTS if j != moved]
        assert np.max(np.abs(loop.q[:, others])) < 1e-9
        assert free_play(cm, laws, r_m, moved) == 0.0


def test_static_coupling_is_the_ratio_of_radii() -> None:
    """Opposite-side idlers: with the motors locked a taut distal tendon keeps its length,
    a_P q_P + … + r_j q_j = const, so C_ZY = −aY/rZ, C_XZ = −aZ/rX,
    C_XY = −(aY/rX)(1 − aZ/rZ), no coupling towards the base; a proportional servo of
    gain κ divides the first-neighbour terms by (1 + κ). Seeded random radii, tol 1e-10."""
    rng = np.random.default_rng(7)
    for _ in range(5):
        rY, rZ, rX = rng.uniform(0.01, 0.08, 3)
        aY, aZ = rng.uniform(0.002, 0.009, 2)
        cm = _routing({"Y": rY, "Z": rZ, "X": rX}, {"Y": aY, "Z": aZ})
        r_m = rng.uniform(0.002, 0.005)
        want = np.array(
            [[1.0, 0.0, 0.0], [-aY / rZ, 1.0, 0.0], [-(aY / rX) * (1 - aZ / rZ), -aZ / rX, 1.0]]
        )
        assert np.allclose(locked_motor_coupling(cm, r_m), want, rtol=0, atol=1e-10)
        # the same slope from a quasi-static sweep of the exact (nonlinear) laws
        loop = hysteresis_loop(cm, _laws(2e4, 0.0, 5.0), r_m, "Y", 0.2, n=6, cycles=0.25)
        # motors locked, joint Y imposed from outside: Y's own tendons are what moves
        # nothing else, the Z and X pairs keep their lengths
        slope_z = np.polyfit(loop.path, loop.q[:, 1], 1)[0]
        assert slope_z == pytest.approx(-aY / rZ, abs=1e-6)
        kappa = rng.uniform(0.5, 20.0)
        c = servoed_coupling(cm, r_m, kappa)
        cz = -aY / rZ / (1 + kappa)
        cx = (-(aY / rX) * (1 - aZ / rZ) - kappa * (-aZ / rX) * cz) / (1 + kappa)
        assert c[1, 0] == pytest.approx(cz, abs=1e-10)
        assert c[2, 0] == pytest.approx(cx, abs=1e-10)
        assert np.allclose(servoed_coupling(cm, r_m, np.inf), np.eye(3), atol=1e-12)


def test_hysteresis_width_equals_the_pair_slack_quasi_static() -> None:
    """A pair of tendons that lost a length b after a pretension T0 has the free play
    2 (b − T0/k)/r_j (each tendon slack by b − T0/k). Sweeping Y back and forth with the
    motors locked drags Z over its idler; Z's loop is that free play wide, X's is its own
    free play less the part Z's lag shifts it, w_X − (aZ/rX) w_Z (tol 1e-7 rad);
    b ≤ T0/k leaves no loop."""
    rY, rZ, rX, aY, aZ = 0.068, 0.0195, 0.0195, 0.006, 0.006
    cm = _routing({"Y": rY, "Z": rZ, "X": rX}, {"Y": aY, "Z": aZ})
    k, t0 = 2.6e4, 5.0
    for b in (0.3e-3, 0.8e-3):
        laws = _laws(k, b, t0)
        wz = 2 * (b - t0 / k) / rZ
        wx = 2 * (b - t0 / k) / rX
        assert free_play(cm, laws, 0.003, "Z") == pytest.approx(wz, abs=1e-12)
        loop = hysteresis_loop(cm, laws, 0.003, "Y", np.radians(25.0), n=30)
        assert loop.width("Z") == pytest.approx(wz, abs=1e-7)
        assert loop.width("X") == pytest.approx(wx - aZ / rX * wz, abs=1e-7)
    tight = _laws(k, 0.9 * t0 / k, t0)
    assert free_play(cm, tight, 0.003, "Z") == 0.0
    assert hysteresis_loop(cm, tight, 0.003, "Y", 0.3, n=10).width("Z") < 1e-9


def test_hysteresis_width_in_a_slow_simulation_of_the_plant(wrist: RigModel) -> None:
    """The dynamic plant (exact laws, RK4), gravity off, Y swept slowly back and forth by a
    P loop on its own (taut) pair, the other motors at 0 V: Z's loop width against Y matches
    the quasi-static free play 2 (b − T0/k)/r_Z within 3 %."""
    from wristdyn.closed_loop import sensed_plant
    from wristdyn.coupling.servo import LinkDynamicsPlant
    from wristdyn.simulation import ClosedLoop, Controller, SimOptions

    params = SphericalWrist3Dof()
    drive = params.drive_train()
    plant = LinkDynamicsPlant(wrist, drive, gravity=False)
    sim = sensed_plant(plant, name="wrist_nograv_test")
    iy = plant.tendon_names.index
    xc = ca.SX.sym("xc", 1)
    y = ca.SX.sym("y", plant.n + plant.m)
    r = ca.SX.sym("r", plant.n)
    pc = ca.SX.sym("pc", 1)
    u_y = ca.fmin(ca.fmax(400.0 * (r[0] - y[0]), -10.0), 10.0)
    u = ca.SX.zeros(plant.m)
    u[iy("Y+")] = u_y
    u[iy("Y-")] = -u_y
    step = ca.Function("sweep_y", [xc, y, r, pc], [xc, u], ["xc", "y", "r", "pc"], ["xc_next", "u"])
    ctl = Controller(
        step,
        (("unused", "1"),),
        (("q_ref.Y", "rad"), ("q_ref.Z", "rad"), ("q_ref.X", "rad")),
        NamedVector(["unused"], [0.0], ["1"]),
        name="sweep_y",
    )
    loop = ClosedLoop(sim, ctl, SimOptions(n_sub=5, log=("states",)))
    amp, period = np.radians(8.0), 16.0
    t = np.arange(round(1.25 * period / ctl.ts)) * ctl.ts
    tri = amp * (2 / np.pi) * np.arcsin(np.sin(2 * np.pi * t / period))
    ref = np.zeros((t.size, 3))
    ref[:, 0] = tri
    b = 0.6e-3
    # slack on the dragged pairs only: a slack Y pair under a stiff P loop chatters in its
    # own backlash, and its impacts kick the free joints inertially (not quasi-static)
    p = plant.parameters().replace(
        **{f"tendon.{t}.slack": b for t in plant.tendon_names if not t.startswith("Y")}
    )
    tr = loop.simulate(plant.initial_state(), ref, p=p.array)
    qy, qz = np.asarray(tr.channels["q.Y"]), np.asarray(tr.channels["q.Z"])
    # the last rising branch (t in [0.75, 1.25] period) and falling one ([0.25, 0.75])
    rise = (t > 0.8 * period) & (t < 1.2 * period)
    fall = (t > 0.3 * period) & (t < 0.7 * period)
    zr = np.interp(0.0, *_sorted(qy[rise], qz[rise]))
    zf = np.interp(0.0, *_sorted(qy[fall], qz[fall]))
    k = drive.tendons[0].k  # type: ignore[attr-defined]
    want = 2 * (b - params.pretension / k) / params.joint_pulley_radius
    assert abs(zf - zr) == pytest.approx(want, rel=0.03)


def _sorted(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    o = np.argsort(x)
    return x[o], y[o]


# --------------------------------------------------------------- inertial


def _aba_jacobian_tau(model: pin.Model, q: np.ndarray, h: float = 1e-4) -> np.ndarray:
    data = model.createData()
    n = model.nv
    v = np.zeros(n)
    J = np.zeros((n, n))
    for i in range(n):
        d = np.zeros(n)
        d[i] = h
        J[:, i] = (pin.aba(model, data, q, v, d) - pin.aba(model, data, q, v, -d)) / (2 * h)
    return J


def _christoffel(model: pin.Model, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Γ[j, i, k] = ½ (∂M_ji/∂q_k + ∂M_jk/∂q_i − ∂M_ik/∂q_j) by central differences of CRBA."""
    data = model.createData()
    n = model.nv

    def M(qq: np.ndarray) -> np.ndarray:
        m = pin.crba(model, data, qq)
        return np.triu(m) + np.triu(m, 1).T

    dM = np.zeros((n, n, n))  # dM[:, :, k] = ∂M/∂q_k
    for k in range(n):
        d = np.zeros(n)
        d[k] = h
        dM[:, :, k] = (M(q + d) - M(q - d)) / (2 * h)
    G = np.zeros((n, n, n))
    for j in range(n):
        for i in range(n):
            for k in range(n):
                G[j, i, k] = 0.5 * (dM[j, i, k] + dM[j, k, i] - dM[i, k, j])
    return G


def test_inertial_maps_agree_with_finite_differences_of_pinocchio(wrist: RigModel) -> None:
    """At every point of a small workspace grid: the free-joint acceleration ratios
    (M⁻¹)_ji/(M⁻¹)_ii equal the ratios of finite differences of aba in τ (rel 1e-6), the
    centrifugal map from rnea equals Γ_jii w_i² from finite differences of CRBA (abs
    1e-9 N m), and velocity products at seeded random speeds equal Σ Γ_jik v_i v_k."""
    model = wrist.model
    grid = workspace_grid(wrist, (2, 3, 3), margin=0.2)
    speeds = {"w": np.array([0.6, 1.1, 1.3])}
    maps = inertial_maps(model, grid, speeds)
    rng = np.random.default_rng(3)
    data = model.createData()
    for g, q in enumerate(grid.points):
        J = _aba_jacobian_tau(model, q)
        want = J / np.diag(J)[None, :]
        assert np.allclose(maps.free_acceleration[g], want, rtol=1e-6, atol=1e-9)
        G = _christoffel(model, q)
        w = speeds["w"]
        cent = np.array([[G[j, i, i] * w[i] ** 2 for i in range(3)] for j in range(3)])
        assert np.allclose(maps.centrifugal["w"][g], cent, rtol=0, atol=1e-9)
        v = rng.uniform(-2.0, 2.0, 3)
        assert np.allclose(
            velocity_torques(model, data, q, v), np.einsum("jik,i,k->j", G, v, v), atol=1e-9
        )
        assert np.allclose(np.diag(maps.normalized[g]), 1.0)


def test_wrist_dynamics_do_not_depend_on_the_base_angle(wrist: RigModel) -> None:
    """The grids hold q_Y fixed: M, C v and g are unchanged by q_Y (vertical base axis),
    checked at seeded random poses and speeds (abs 1e-12)."""
    model = wrist.model
    data = model.createData()
    rng = np.random.default_rng(11)
    for _ in range(5):
        q = rng.uniform(wrist.lower, wrist.upper)
        v = rng.uniform(-2, 2, 3)
        q2 = q.copy()
        q2[0] = rng.uniform(wrist.lower[0], wrist.upper[0])
        assert np.allclose(mass_matrix(model, data, q), mass_matrix(model, data, q2), atol=1e-12)
        assert np.allclose(
            centrifugal_matrix(model, data, q, v),
            centrifugal_matrix(model, data, q2, v),
            atol=1e-12,
        )
        g1 = pin.computeGeneralizedGravity(model, data, q).copy()
        assert np.allclose(g1, pin.computeGeneralizedGravity(model, data, q2), atol=1e-12)


def test_drive_inertia_is_the_motors_kinetic_energy() -> None:
    """½ q̇ᵀ M_drive q̇ equals Σ ½ J_out θ̇_m² with θ̇_m = R q̇ / r_m (rigid tendons) at
    seeded random speeds (rel 1e-12), and the normalised coupling of M + M_drive is
    bounded by 1."""
    drive = SphericalWrist3Dof().drive_train()
    Md = drive_inertia(drive)
    rng = np.random.default_rng(5)
    for _ in range(5):
        qd = rng.normal(size=3)
        th = drive.coupling.R @ qd / drive.r_m
        assert 0.5 * qd @ Md @ qd == pytest.approx(
            0.5 * np.sum(drive.output_inertia * th**2), rel=1e-12
        )
    N = normalized_coupling(Md)
    assert np.all(np.abs(N) <= 1 + 1e-12)


def test_payload_adds_its_inertia_at_the_hand(wrist: RigModel) -> None:
    """A point-like payload m at the hand-frame point c: M_XX grows by the payload's
    inertia about the X axis, m (c_y² + c_z²) + 2/5 m ρ² (sphere), rel 1e-12."""
    m, c, rho = 0.3, np.array([0.0, 0.06, 0.01]), 0.02
    heavy = with_payload(wrist.model, "X", m, c, radius=rho)
    q = np.array([0.2, -0.4, 0.7])
    d0, d1 = wrist.model.createData(), heavy.createData()
    dXX = mass_matrix(heavy, d1, q)[2, 2] - mass_matrix(wrist.model, d0, q)[2, 2]
    assert dXX == pytest.approx(m * (c[1] ** 2 + c[2] ** 2) + 0.4 * m * rho**2, rel=1e-12)
    assert np.isclose(free_acceleration_coupling(mass_matrix(heavy, d1, q))[2, 2], 1.0)


def test_fast_cable_equilibrium_matches_the_tendon_package_solver() -> None:
    """The damped-Newton locked-motor equilibrium used by the sweeps equals
    wristdyn.tendon.analysis.locked_motor_equilibrium (trust-region) at seeded random
    motor angles, loads, start points and slack (abs 1e-10 rad)."""
    from wristdyn.coupling.transmission import cable_equilibrium
    from wristdyn.tendon.analysis import locked_motor_equilibrium

    drive = SphericalWrist3Dof().drive_train()
    rng = np.random.default_rng(21)
    for slack in (0.0, 0.4e-3, 1.0e-3):
        laws = lost_length_laws(drive.tendons, slack)
        for _ in range(4):
            th = rng.uniform(-0.02, 0.02, 6)
            tau = rng.uniform(-0.05, 0.05, 3)
            q0 = rng.uniform(-0.3, 0.3, 3)
            fixed = {str(rng.choice(JOINTS)): float(rng.uniform(-0.3, 0.3))}
            a = cable_equilibrium(drive.coupling, laws, drive.r_m, th, fixed, tau, q0)
            b = locked_motor_equilibrium(drive.coupling, laws, drive.r_m, th, fixed, tau, q0)
            assert np.allclose(a, b, rtol=0, atol=1e-10)


def test_link_dynamics_variants_match_pinocchio(wrist: RigModel) -> None:
    """The closed-loop plant's link variants against Pinocchio at seeded random states:
    'full' without gravity = aba on a zero-gravity model; 'decoupled' = (τ − g)/diag(M)
    from crba and computeGeneralizedGravity (abs 1e-9 rad/s²)."""
    from wristdyn.coupling.servo import LinkDynamicsPlant

    drive = SphericalWrist3Dof().drive_train()
    full = LinkDynamicsPlant(wrist, drive, gravity=False)
    dec = LinkDynamicsPlant(wrist, drive, inertia="decoupled")
    m0 = wrist.model.copy()
    m0.gravity.linear = np.zeros(3)
    d0, d = m0.createData(), wrist.model.createData()
    rng = np.random.default_rng(17)
    for _ in range(4):
        q, v, tau = rng.uniform(-1, 1, 3), rng.uniform(-2, 2, 3), rng.uniform(-0.05, 0.05, 3)
        a = np.array(full._casadi_fd(ca.DM(q), ca.DM(v), ca.DM(tau))).ravel()
        assert np.allclose(a, pin.aba(m0, d0, q, v, tau), atol=1e-9)
        b = np.array(dec._casadi_fd(ca.DM(q), ca.DM(v), ca.DM(tau))).ravel()
        M = mass_matrix(wrist.model, d, q)
        g = pin.computeGeneralizedGravity(wrist.model, d, q)
        assert np.allclose(b, (tau - g) / np.diag(M), atol=1e-9)


def test_closed_loop_measures_on_a_known_motion() -> None:
    """The range ratio and the end residual on a synthetic run with q_j = c q_i + an
    offset, after a settling transient that must be ignored (rel 1e-12), and the
    independent-joint view of the drive keeps only each tendon's own pulley."""
    from wristdyn.coupling.servo import ClosedLoopRun, Experiment, independent_drive

    e = Experiment("Y", "sine", 0.3, omega=2.0, settle=0.5)
    t = np.arange(3000) * 1e-3
    ref = e.reference(JOINTS, t.size, 1e-3)
    assert np.all(ref[t < 0.5] == 0) and np.all(ref[:, 1:] == 0)
    q = np.zeros((t.size, 3))
    q[:, 0] = ref[:, 0]
    q[:, 1] = -0.25 * ref[:, 0]
    q[:, 2] = 0.1 * ref[:, 0] + 0.02  # a constant offset does not count
    q[t < 0.5, 2] = 5.0  # a settling transient outside the window
    run = ClosedLoopRun(e, "test", "full", JOINTS, t, q, ref)
    assert run.coupling("Z") == pytest.approx(0.25, rel=1e-12)
    assert run.coupling("X") == pytest.approx(0.1, rel=1e-12)
    w = q[t >= 0.5]
    assert run.residual("X") == pytest.approx(
        abs(w[-1, 2] - w[0, 2]) / abs(w[-1, 0] - w[0, 0]), rel=1e-12
    )
    drive = SphericalWrist3Dof().drive_train()
    ind = independent_drive(drive).coupling
    for t_idx, joint in enumerate(ind.drives or ()):
        j = ind.joint_index(joint)
        assert ind.R[t_idx, j] == drive.coupling.R[t_idx, j]
        assert np.count_nonzero(ind.R[t_idx]) == 1


def test_cli_prints_the_routing_ratio(capsys: pytest.CaptureFixture[str]) -> None:
    """``wristdyn coupling spherical_wrist_3dof`` (inertial + transmission) prints the
    locked-motor Y → Z ratio −a_Y/r_Z of the rig's radii, and its help renders."""
    import argparse

    from wristdyn import coupling_cli

    parser = argparse.ArgumentParser(prog="wristdyn")
    sub = parser.add_subparsers(dest="command", required=True)
    coupling_cli.add_parser(sub)
    with pytest.raises(SystemExit):
        parser.parse_args(["coupling", "--help"])
    args = parser.parse_args(["coupling", "spherical_wrist_3dof", "--grid", "3"])
    assert args.func(args) == 0
    text = capsys.readouterr().out
    p = SphericalWrist3Dof()
    trans = text[text.index("## transmission") :]
    row = next(line for line in trans.splitlines() if line.startswith("| Y → Z |"))
    assert f"{-p.idler_radius / p.joint_pulley_radius:.4f}" in row
    assert "Verdict on thesis 5.5" in text
