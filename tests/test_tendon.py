"""Tendon transmission: coupling algebra, routings, tension laws, cross-coupling.

Every test compares two independent computations at the tolerance it states: finite
differences of the stored energy vs the tension law, numpy vs CasADi, LP vs brute-force
vertex enumeration, closed-form radius ratios derived by hand vs the numerical
equilibrium.
"""

from __future__ import annotations

import itertools
import math

import casadi as ca
import numpy as np
import pytest

from wristdyn.exceptions import ParameterError
from wristdyn.tendon import (
    CouplingMatrix,
    PulleyRouting,
    TendonParams,
    TSASTendon,
    Wrap,
    antagonistic_pair_1dof,
    coupling_sweep,
    joint_stiffness,
    kinematic_coupling,
    locked_motor_equilibrium,
    offsets,
    pair_kinematic_coupling,
    spherical_wrist_routing,
    static_coupling,
    tensions,
    total_energy,
)

R_JOINT = {"Y": 0.020, "Z": 0.012, "X": 0.010}
R_IDLER = {"Y": 0.008, "Z": 0.006}
R_M = np.array([0.010, 0.011, 0.009, 0.010, 0.012, 0.008])  # motor pulley radii [m]


def wrist() -> CouplingMatrix:
    return spherical_wrist_routing(R_JOINT, R_IDLER).coupling_matrix()


def random_laws(rng: np.random.Generator, m: int, pretension: float) -> list[TendonParams]:
    """Tendons with random k, c, s, all pretensioned to ``pretension`` [N] at home."""
    return [
        TendonParams(
            k=float(rng.uniform(1e4, 5e4)),
            c=float(rng.uniform(0.0, 30.0)),
            s=float(rng.uniform(0.0, 1e-3)),
        ).with_pretension(pretension)
        for _ in range(m)
    ]


# -- coupling algebra: virtual work ----------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_joint_and_motor_torques_are_minus_energy_gradient(seed: int) -> None:
    """τ_q = −Rᵀ T and τ_m = r_m T vs central differences of V = Σ V_i(e_i), rel 1e-6."""
    rng = np.random.default_rng(seed)
    cm = wrist()
    laws = random_laws(rng, cm.n_tendons, pretension=40.0)
    e0 = offsets(laws)
    q = rng.uniform(-0.02, 0.02, cm.n_joints)
    th = rng.uniform(-0.02, 0.02, cm.n_tendons)
    e = cm.stretch(q, th, R_M, e0)
    slack = np.array([law.s for law in laws])
    assert np.all(e - slack > 1e-4), "state must keep every tendon taut"

    T = tensions(laws, e)
    tau_q = cm.joint_torque(T)
    tau_m = cm.motor_torque(T, R_M)

    def V(qq: np.ndarray, tt: np.ndarray) -> float:
        return float(total_energy(laws, cm.stretch(qq, tt, R_M, e0)))

    h = 1e-7
    fd_q = np.array([-(V(q + h * d, th) - V(q - h * d, th)) / (2 * h) for d in np.eye(cm.n_joints)])
    fd_m = np.array(
        [-(V(q, th + h * d) - V(q, th - h * d)) / (2 * h) for d in np.eye(cm.n_tendons)]
    )
    np.testing.assert_allclose(tau_q, fd_q, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(tau_m, fd_m, rtol=1e-6, atol=1e-9)
    # and −Rᵀ T by an explicit sum over the tendons
    explicit = -sum(T[t] * cm.R[t] for t in range(cm.n_tendons))
    np.testing.assert_allclose(tau_q, explicit, rtol=1e-12, atol=1e-14)


def test_power_balance_dissipation_is_nonnegative() -> None:
    """T ė − dV/dt (dV/dt by central differences along ė) is c ė² taut, ≥ 0 always."""
    rng = np.random.default_rng(3)
    law = TendonParams(k=3e4, c=25.0, s=5e-4)
    e = rng.uniform(-1e-3, 3e-3, 400)
    ed = rng.uniform(-0.5, 0.5, 400)
    h = 1e-6  # V is piecewise quadratic: central differences are exact off the kink
    T = law.tension(e, ed)
    dVdt = (law.energy(e + h * ed) - law.energy(e - h * ed)) / (2 * h)
    D = T * ed - dVdt
    assert np.all(D >= -1e-9)
    taut = (e - law.s > 1e-5) & (law.k * (e - law.s) + law.c * ed > 0)
    np.testing.assert_allclose(D[taut], law.c * ed[taut] ** 2, rtol=1e-5, atol=1e-9)


# -- tension laws --------------------------------------------------------------------


def _casadi_eval(fun_of_sym, e: np.ndarray, ed: np.ndarray) -> np.ndarray:
    es, eds = ca.SX.sym("e"), ca.SX.sym("ed")
    f = ca.Function("f", [es, eds], [fun_of_sym(es, eds)])
    return np.array([float(f(a, b)) for a, b in zip(e, ed, strict=True)])


@pytest.mark.parametrize(
    "law",
    [
        TendonParams(k=2.6e4, c=20.0, s=4e-4, width=2e-5),
        TSASTendon(TendonParams(k=2.6e4, c=20.0, s=4e-3, width=2e-5), 500.0, 1.0, 5e-3),
    ],
    ids=["cable", "tsas"],
)
def test_numpy_and_casadi_laws_agree(law) -> None:
    """Exact and smooth laws, and energy: numpy vs CasADi SX to 1e-12."""
    rng = np.random.default_rng(4)
    e = rng.uniform(-1e-2, 1.5e-2, 300)
    ed = rng.uniform(-1.0, 1.0, 300)
    for name in ("tension", "tension_smooth"):
        f = getattr(law, name)
        np.testing.assert_allclose(
            f(e, ed), _casadi_eval(f, e, ed), rtol=1e-12, atol=1e-12, err_msg=name
        )
    np.testing.assert_allclose(
        law.energy(e), _casadi_eval(lambda a, b: law.energy(a), e, ed), rtol=1e-12, atol=1e-15
    )


def test_coupling_algebra_numpy_and_casadi_agree() -> None:
    """stretch and joint_torque on CasADi SX vs numpy, 1e-12."""
    rng = np.random.default_rng(5)
    cm = wrist()
    q, th, T = rng.normal(size=3), rng.normal(size=6), rng.uniform(0, 50, 6)
    e0 = rng.normal(size=6) * 1e-3
    qs, ths, Ts = ca.SX.sym("q", 3), ca.SX.sym("th", 6), ca.SX.sym("T", 6)
    f = ca.Function("f", [qs, ths, Ts], [cm.stretch(qs, ths, R_M, e0), cm.joint_torque(Ts)])
    e_ca, tau_ca = f(q, th, T)
    np.testing.assert_allclose(np.array(e_ca).ravel(), cm.stretch(q, th, R_M, e0), atol=1e-12)
    np.testing.assert_allclose(np.array(tau_ca).ravel(), cm.joint_torque(T), atol=1e-12)


def test_smooth_law_agrees_with_exact_outside_band() -> None:
    """|T_w − T| ≤ (|z| + 2 k w) e^(−n) where |e − s| ≥ n w and |z| ≥ n k w, n = 12."""
    rng = np.random.default_rng(6)
    law = TendonParams(k=3e4, c=15.0, s=3e-4, width=1e-5)
    n, w, k = 12.0, law.width, law.k
    e = rng.uniform(-2e-3, 3e-3, 5000)
    ed = rng.uniform(-1.0, 1.0, 5000)
    z = k * (e - law.s) + law.c * ed
    out = (np.abs(e - law.s) >= n * w) & (np.abs(z) >= n * k * w)
    assert out.sum() > 1000
    err = np.abs(law.tension_smooth(e, ed) - law.tension(e, ed))
    assert np.all(err[out] <= (np.abs(z[out]) + 2 * k * w) * math.exp(-n))
    # inside the band they do differ: at e = s the smooth law is k w ln2 / 2 > 0
    assert law.tension(law.s) == 0.0
    assert law.tension_smooth(law.s) == pytest.approx(k * w * math.log(2) / 2, rel=1e-12)


def test_slack_deadband_zero_tension_then_slope_k() -> None:
    """Inside the deadband T = 0 exactly (any ė); joint and motor move freely; beyond it,
    tension rises with slope k; damping never pulls negative."""
    r, rm, s, k = 0.02, 0.01, 1e-3, 2e4
    cm = antagonistic_pair_1dof(r).coupling_matrix()
    laws = [TendonParams(k=k, c=30.0, s=s), TendonParams(k=k, c=30.0, s=s)]
    rng = np.random.default_rng(7)
    # joint and motors move independently inside the deadband: |r q − r_m θ| < s
    for _ in range(50):
        q = rng.uniform(-0.02, 0.02)
        th = (r * q - rng.uniform(-0.9, 0.9) * s) / rm * np.ones(2) * np.array([1.0, -1.0])
        e = cm.stretch(np.array([q]), th, rm)
        assert np.all(np.abs(e) < s)
        T = tensions(laws, e, rng.uniform(-2.0, 2.0, 2))
        assert np.all(T == 0.0)
        assert cm.joint_torque(T)[0] == 0.0
    law = laws[0]
    assert law.tension(s, 5.0) == 0.0  # the boundary belongs to the deadband
    e1, e2 = s + 2e-4, s + 7e-4
    assert (law.tension(e2) - law.tension(e1)) / (e2 - e1) == pytest.approx(k, rel=1e-12)
    assert law.tension(e1) == pytest.approx(k * 2e-4, rel=1e-12)
    assert law.tension(e1, -10.0) == 0.0  # shortening fast while taut: no push
    assert law.tension(e1, 0.01) == pytest.approx(k * 2e-4 + 30.0 * 0.01, rel=1e-12)


def test_from_cable_stiffness_is_EA_over_L() -> None:
    """k = E π d²/4 / L, by hand for a 0.5 mm, 0.3 m braided Dyneema line (40 GPa)."""
    law = TendonParams.from_cable(40e9, 0.5e-3, 0.3)
    area = math.pi * 0.25e-3**2  # [m²]
    assert law.k == pytest.approx(40e9 * area / 0.3, rel=1e-12)
    assert law.k == pytest.approx(26179.94, rel=1e-6)


def test_with_pretension_gives_home_tension() -> None:
    law = TendonParams(k=2e4, s=3e-4).with_pretension(12.0)
    assert law.tension(-law.e0) == pytest.approx(12.0, rel=1e-12)


# -- TSAS ----------------------------------------------------------------------------


def test_tsas_regions_slopes_and_energy() -> None:
    """Series-spring absorber: deadband shrinks by u_max; slopes k (A), k k_s/(k + k_s)
    (B), k (C) by finite differences; ∂V/∂e = T_el by central differences, rel 1e-6."""
    k, ks, fp, um, s = 2e4, 600.0, 1.5, 4e-3, 6e-3
    law = TSASTendon(TendonParams(k=k, s=s), k_s=ks, preload=fp, take_up=um)
    x_ab = fp / k - um  # end of region A (x = e − s)
    x_bc = (fp + ks * um) / k  # start of region C
    h = 1e-8

    def slope(x: float) -> float:
        return (law.tension(s + x + h) - law.tension(s + x - h)) / (2 * h)

    assert law.tension(s - um) == 0.0 and law.tension(s - um - 1e-4, 1.0) == 0.0
    assert law.tension(s - um + 1e-5) == pytest.approx(k * 1e-5, rel=1e-9)
    assert slope(0.5 * (-um + x_ab)) == pytest.approx(k, rel=1e-6)
    assert slope(0.5 * (x_ab + x_bc)) == pytest.approx(k * ks / (k + ks), rel=1e-6)
    assert slope(x_bc + 1e-3) == pytest.approx(k, rel=1e-6)
    # the absorber force matches at the kinks (continuity): F_p and F_p + k_s u_max
    assert law.tension(s + x_ab) == pytest.approx(fp, rel=1e-9)
    assert law.tension(s + x_bc) == pytest.approx(fp + ks * um, rel=1e-9)
    # energy gradient = tension everywhere away from the kinks
    rng = np.random.default_rng(8)
    xs = rng.uniform(-um - 2e-3, x_bc + 3e-3, 300)
    xs = xs[np.min(np.abs(xs[:, None] - np.array([-um, x_ab, x_bc])), axis=1) > 1e-6]
    hE = 1e-9
    dV = (law.energy(s + xs + hE) - law.energy(s + xs - hE)) / (2 * hE)
    np.testing.assert_allclose(dV, law.elastic_tension(s + xs), rtol=1e-6, atol=1e-6)
    # the stiffness method reports the same slopes
    np.testing.assert_allclose(
        law.stiffness(
            s + np.array([-um - 1e-4, 0.5 * (-um + x_ab), 0.5 * (x_ab + x_bc), x_bc + 1e-3])
        ),
        [0.0, k, k * ks / (k + ks), k],
        rtol=1e-12,
    )


def test_tsas_without_travel_is_the_bare_cable() -> None:
    """take_up = 0: the TSAS law equals the cable law (exact and energy), 1e-12."""
    cable = TendonParams(k=2.2e4, c=12.0, s=5e-4)
    law = TSASTendon(cable, k_s=300.0, preload=2.0, take_up=0.0)
    rng = np.random.default_rng(9)
    e, ed = rng.uniform(-2e-3, 3e-3, 500), rng.uniform(-1, 1, 500)
    np.testing.assert_allclose(law.tension(e, ed), cable.tension(e, ed), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(law.energy(e), cable.energy(e), rtol=1e-12, atol=1e-15)


def test_tsas_smooth_agrees_away_from_kinks() -> None:
    """Smooth TSAS vs exact where x = e − s is ≥ n = 30 widths w from every kink and
    T is 0 or ≥ n k w (the force width of the tension-only clip): |ΔT| ≤ 1e-6 (T + k w)."""
    k, ks, fp, um, s, w = 2e4, 600.0, 1.5, 4e-3, 6e-3, 1e-6
    law = TSASTendon(TendonParams(k=k, c=0.0, s=s, width=w), k_s=ks, preload=fp, take_up=um)
    kinks = np.array([-um, fp / k - um, (fp + ks * um) / k])
    xs = np.linspace(-um - 2e-3, kinks[-1] + 2e-3, 4001)
    xs = xs[np.min(np.abs(xs[:, None] - kinks), axis=1) > 30 * w]
    T = law.tension(s + xs)
    keep = (T == 0.0) | (T >= 30 * k * w)
    in_b = (xs > kinks[1]) & (xs < kinks[2])
    assert keep.sum() > 3000 and (keep & in_b).sum() > 1000
    err = np.abs(law.tension_smooth(s + xs) - T)[keep]
    assert np.all(err <= 1e-6 * (T[keep] + k * w))


# -- pretension: null space and least tensions ----------------------------------------


def test_null_space_gives_no_joint_torque() -> None:
    cm = wrist()
    N = cm.null_space_basis()
    assert N.shape == (6, 3)
    np.testing.assert_allclose(N.T @ N, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(cm.joint_torque(N.T), 0.0, atol=1e-14)
    p = cm.positive_null_vector
    assert np.all(p > 0) and np.max(p) == pytest.approx(1.0)
    np.testing.assert_allclose(cm.joint_torque(p), 0.0, atol=1e-14)


def _brute_force_least_tensions(R: np.ndarray, tau: np.ndarray, t_min: float) -> float:
    """min Σ T s.t. −Rᵀ T = τ, T ≥ t_min by enumerating the LP vertices: m − n tensions
    at t_min, the rest solved from the equality."""
    m, n = R.shape
    best = math.inf
    for active in itertools.combinations(range(m), m - n):
        rest = [i for i in range(m) if i not in active]
        A = -R.T[:, rest]
        if abs(np.linalg.det(A)) < 1e-14:
            continue
        b = tau + R.T[:, list(active)] @ np.full(m - n, t_min)
        Tr = np.linalg.solve(A, b)
        if np.all(Tr >= t_min - 1e-12):
            best = min(best, float(Tr.sum() + (m - n) * t_min))
    return best


@pytest.mark.parametrize("seed", [10, 11, 12])
def test_least_pretension_matches_vertex_enumeration(seed: int) -> None:
    rng = np.random.default_rng(seed)
    cm = wrist()
    tau = rng.uniform(-0.5, 0.5, 3)
    t_min = 2.0
    T = cm.least_pretension(tau, t_min)
    np.testing.assert_allclose(cm.joint_torque(T), tau, atol=1e-9)
    assert np.all(T >= t_min - 1e-9)
    assert T.sum() == pytest.approx(_brute_force_least_tensions(cm.R, tau, t_min), rel=1e-9)


def test_least_pretension_rig1_closed_form() -> None:
    """Rig 1: τ = r (T2 − T1); the least tensions are t_min and t_min + |τ|/r."""
    r = 0.0222
    cm = antagonistic_pair_1dof(r).coupling_matrix()
    np.testing.assert_allclose(cm.least_pretension([0.3], 1.0), [1.0, 1.0 + 0.3 / r], rtol=1e-9)
    np.testing.assert_allclose(cm.least_pretension([-0.3], 1.0), [1.0 + 0.3 / r, 1.0], rtol=1e-9)


def test_least_pretension_scale_by_bisection() -> None:
    """λ from the closed form vs bisection on 'all T_p + λ p ≥ t_min', T_p by lstsq."""
    rng = np.random.default_rng(13)
    cm = wrist()
    demands = rng.uniform(-0.4, 0.4, (20, 3))
    t_min = 1.5
    lam = cm.least_pretension_scale(demands, t_min)
    p = cm.positive_null_vector
    Tp = np.array([np.linalg.lstsq(cm.R.T, -tau, rcond=None)[0] for tau in demands])

    def ok(x: float) -> bool:
        return bool(np.all(Tp + x * p >= t_min))

    lo, hi = 0.0, 1e4
    assert not ok(lo) and ok(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    assert lam == pytest.approx(hi, rel=1e-9)
    np.testing.assert_allclose(cm.joint_torque(Tp + lam * p), demands, atol=1e-12)


# -- routing -------------------------------------------------------------------------


def test_spherical_wrist_routing_matrix() -> None:
    """Lower-triangular R, entries by hand for base → Y → Z → X, opposite-side idlers."""
    cm = wrist()
    rY, rZ, rX = R_JOINT["Y"], R_JOINT["Z"], R_JOINT["X"]
    iY, iZ = R_IDLER["Y"], R_IDLER["Z"]
    expected = np.array(
        [
            [rY, 0, 0],
            [-rY, 0, 0],
            [iY, rZ, 0],
            [-iY, -rZ, 0],
            [iY, iZ, rX],
            [-iY, -iZ, -rX],
        ]
    )
    assert cm.joint_names == ("Y", "Z", "X")
    assert cm.tendon_names == ("Y+", "Y-", "Z+", "Z-", "X+", "X-")
    np.testing.assert_array_equal(cm.R, expected)
    same = spherical_wrist_routing(R_JOINT, R_IDLER, idler_side="same").coupling_matrix()
    np.testing.assert_array_equal(same.R[:, 0], [rY, -rY, iY, iY, iY, iY])


def test_rig1_routing() -> None:
    cm = antagonistic_pair_1dof(0.0222).coupling_matrix()
    np.testing.assert_array_equal(cm.R, [[0.0222], [-0.0222]])


# -- cross-coupling -----------------------------------------------------------------------


def _two_joint_idler(r1: float, r2: float, ri: float, side: int) -> CouplingMatrix:
    """Joint a proximal, b distal; b's pair crosses a over an idler of radius ri."""
    return PulleyRouting.from_wraps(
        ["a", "b"],
        {
            "a+": [("a", r1, +1)],
            "a-": [("a", r1, -1)],
            "b+": [("b", r2, +1), ("a", ri, +1)],
            "b-": [("b", r2, -1), ("a", ri, side)],
        },
    ).coupling_matrix()


def test_static_coupling_equals_ratio_of_radii() -> None:
    """Crossed idler (b− passes a's idler on the other side), equal stiffness k.

    By hand: R = [[r1, 0], [−r1, 0], [ri, r2], [−ri, −r2]] and
    K_q = Rᵀ k R = 2k [[r1² + ri², ri r2], [ri r2, r2²]], so with motors locked
    δq_b/δq_a = −K_ba/K_bb = −ri/r2 and δq_a/δq_b = −K_ab/K_aa = −ri r2/(r1² + ri²).
    """
    r1, r2, ri, k = 0.02, 0.012, 0.007, 3e4
    cm = _two_joint_idler(r1, r2, ri, side=-1)
    np.testing.assert_array_equal(cm.R, [[r1, 0], [-r1, 0], [ri, r2], [-ri, -r2]])
    np.testing.assert_allclose(
        joint_stiffness(cm, k),
        2 * k * np.array([[r1**2 + ri**2, ri * r2], [ri * r2, r2**2]]),
        rtol=1e-12,
    )
    C = static_coupling(cm, k)
    assert C[1, 0] == pytest.approx(-ri / r2, rel=1e-12)
    assert C[0, 1] == pytest.approx(-ri * r2 / (r1**2 + ri**2), rel=1e-12)
    # the nonlinear equilibrium with the exact law and pretension gives the same ratio
    laws = [TendonParams(k=k, s=2e-4).with_pretension(20.0) for _ in range(4)]
    sweep = coupling_sweep(cm, laws, 0.01, "a", np.linspace(0.0, 0.05, 6))
    np.testing.assert_allclose(sweep[:, 1], -ri / r2 * sweep[:, 0], rtol=1e-6, atol=1e-10)
    # and moving a's motor pair: the kinematic coupling is the same ratio
    Ck = pair_kinematic_coupling(cm, np.array([0.01, 0.012, 0.01, 0.009]))
    np.testing.assert_allclose(Ck, [[1.0, 0.0], [-ri / r2, 1.0]], atol=1e-12)


def test_no_idlers_no_slack_no_coupling() -> None:
    """Tendons routed along the axes (R diagonal blocks), zero slack: identity coupling,
    and the exact equilibrium keeps the other joints at zero while Y moves."""
    cm = spherical_wrist_routing(R_JOINT, None).coupling_matrix()
    rng = np.random.default_rng(14)
    k = rng.uniform(1e4, 4e4, 6)
    np.testing.assert_allclose(static_coupling(cm, k), np.eye(3), atol=1e-15)
    np.testing.assert_allclose(pair_kinematic_coupling(cm, R_M), np.eye(3), atol=1e-12)
    J = kinematic_coupling(cm, R_M, k)  # joint j responds only to its own pair's motors
    own = np.kron(np.eye(3), np.ones((1, 2))).astype(bool)
    np.testing.assert_allclose(J[~own], 0.0, atol=1e-12)
    assert np.all(np.abs(J[own]) > 0.1)
    laws = [TendonParams(k=float(ki), s=0.0).with_pretension(10.0) for ki in k]
    sweep = coupling_sweep(cm, laws, R_M, "Y", np.linspace(-0.1, 0.1, 5))
    np.testing.assert_allclose(sweep[:, 1:], 0.0, atol=1e-12)


def test_slack_makes_static_coupling_piecewise() -> None:
    """Same-side idler: both tendons of b stretch equally when a moves.

    Without slack (equal k) b does not move. With slack s on b− only (b+ just taut,
    no pretension): b+ pulls b along, q_b = −(ri/r2) q_a, until b− has taken up its slack
    at q_a = s/(2 ri); then the two balance, T_b+ = T_b−, and q_b = −s/(2 r2) stays.
    """
    r1, r2, ri, k, s = 0.02, 0.012, 0.007, 3e4, 6e-4
    cm = _two_joint_idler(r1, r2, ri, side=+1)
    qa = np.linspace(0.0, 0.1, 41)
    pre = [TendonParams(k=k).with_pretension(20.0), TendonParams(k=k).with_pretension(20.0)]
    no_slack = [*pre, TendonParams(k=k), TendonParams(k=k)]
    sweep0 = coupling_sweep(cm, no_slack, 0.01, "a", qa)
    np.testing.assert_allclose(sweep0[:, 1], 0.0, atol=1e-12)
    with_slack = [*pre, TendonParams(k=k), TendonParams(k=k, s=s)]
    sweep = coupling_sweep(cm, with_slack, 0.01, "a", qa)
    expected = np.where(qa < s / (2 * ri), -ri / r2 * qa, -s / (2 * r2))
    np.testing.assert_allclose(sweep[:, 1], expected, rtol=0, atol=1e-8)
    # the linearised coupling in each piece: −ri/r2 with b− slack, 0 with both taut
    C_slack = static_coupling(cm, [k, k, k, 1e-9 * k])
    assert C_slack[1, 0] == pytest.approx(-ri / r2, rel=1e-6)
    assert static_coupling(cm, k)[1, 0] == pytest.approx(0.0, abs=1e-15)


def test_equilibrium_balances_torques() -> None:
    """locked_motor_equilibrium: −Rᵀ T(e) + τ_ext = 0 at the solution (1e-9 N m)."""
    rng = np.random.default_rng(15)
    cm = wrist()
    laws = random_laws(rng, 6, pretension=15.0)
    th = rng.uniform(-0.05, 0.05, 6)
    tau_ext = rng.uniform(-0.1, 0.1, 3)
    q = locked_motor_equilibrium(cm, laws, R_M, th, tau_ext=tau_ext)
    T = tensions(laws, cm.stretch(q, th, R_M, offsets(laws)))
    np.testing.assert_allclose(cm.joint_torque(T) + tau_ext, 0.0, atol=1e-9)


# -- validation ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [({"k": 0.0}, "k"), ({"k": -5.0}, "k"), ({"s": -1e-4}, "s"), ({"c": -1.0}, "c")],
)
def test_tendon_params_reject_bad_values(kwargs: dict, needle: str) -> None:
    with pytest.raises(ParameterError, match=needle) as err:
        TendonParams(**kwargs)
    assert repr(next(iter(kwargs.values()))) in str(err.value)


@pytest.mark.parametrize("radius", [0.0, -0.01])
def test_routing_rejects_bad_radius(radius: float) -> None:
    with pytest.raises(ParameterError, match="radius") as err:
        Wrap("Z", radius, 1)
    assert "'Z'" in str(err.value) and repr(radius) in str(err.value)
    with pytest.raises(ParameterError, match=r"'Z'.*radius"):
        spherical_wrist_routing({"Y": 0.02, "Z": radius, "X": 0.01}, R_IDLER)


def test_tsas_and_motor_radius_validation() -> None:
    with pytest.raises(ParameterError, match="k_s"):
        TSASTendon(k_s=-1.0)
    with pytest.raises(ParameterError, match="take_up"):
        TSASTendon(take_up=-1e-3)
    cm = wrist()
    with pytest.raises(ParameterError, match=r"r_m\['Z\+'\].*0\.0"):
        cm.stretch(np.zeros(3), np.zeros(6), [0.01, 0.01, 0.0, 0.01, 0.01, 0.01])


def test_coupling_matrix_rejects_wrong_shape() -> None:
    with pytest.raises(ParameterError, match=r"shape.*\(2, 3\)"):
        CouplingMatrix(np.ones((2, 3)), ("a",), ("t1", "t2"))


@pytest.mark.parametrize(
    "R",
    [
        [[0.02, 0.0], [-0.02, 0.0], [0.0, 0.01], [0.0, 0.01]],  # b pulled one way only
        [[0.02, 0.0], [-0.02, 0.0], [0.0, 0.0], [0.0, 0.0]],  # b not driven (rank 1)
        [[0.02, 0.0], [-0.02, 0.0], [0.005, 0.01], [0.0, 0.01]],  # b one-sided, via idler
    ],
    ids=["one-sided", "undriven", "one-sided-idler"],
)
def test_joint_without_antagonistic_pair_is_named(R: list) -> None:
    with pytest.raises(ParameterError, match=r"joint 'b' has no antagonistic pair"):
        CouplingMatrix(np.array(R), ("a", "b"), ("t1", "t2", "t3", "t4"))


def test_rank_deficient_duplicate_columns_named() -> None:
    R = np.array([[0.02, 0.02], [-0.02, -0.02]])
    with pytest.raises(ParameterError, match=r"rank R = 1 < 2.*joint 'b'"):
        CouplingMatrix(R, ("a", "b"), ("t1", "t2"))


@pytest.mark.parametrize("slack", [0.0, 1e-5, 4e-5, 1e-3])
def test_pretension_stretch_is_eaten_by_slack(slack: float) -> None:
    """with_pretension_stretch(T0): home stretch −e0 = T0/k, so the home tension is
    k·max(0, T0/k − s) (worked by hand here), unlike with_pretension, which gives T0."""
    k, t0 = 1.3e5, 5.0
    cable = TendonParams(k=k, c=0.0, s=slack)
    eaten = cable.with_pretension_stretch(t0)
    home = -eaten.e0
    assert home == pytest.approx(t0 / k, rel=1e-15)
    assert eaten.tension(home) == pytest.approx(max(0.0, t0 - k * slack), rel=1e-12, abs=1e-12)
    assert cable.with_pretension(t0).tension(-cable.with_pretension(t0).e0) == pytest.approx(t0)
