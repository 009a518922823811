"""Friction laws: exact vs smooth, numpy vs CasADi, regressors, LuGre steady state vs Stribeck,
Karnopp stiction in a fixed-step simulation, limits, round trips and parameter errors.

Every expected value below is computed in the test from the physics (closed forms written out
here, scipy integration), never copied from the code's output.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wristdyn.exceptions import ParameterError, UnknownNameError
from wristdyn.friction import (
    RIG1_KINETIC,
    RIG1_STATIC,
    AsymmetricCoulombViscous,
    CoulombViscous,
    FrictionLaw,
    KarnoppStiction,
    LinearFrictionLaw,
    LuGre,
    Stribeck,
)
from wristdyn.params import NamedVector, describe

EPS = 1e-3  # smoothing velocity used in these tests [rad/s]

LUGRE = LuGre(
    sigma0=3.0,
    sigma1=0.05,
    sigma2=1.2e-5,
    coulomb=2.3e-3,
    static=3.0e-3,
    stribeck_velocity=0.02,
    stribeck_exponent=2.0,
)
KARNOPP = KarnoppStiction(viscous=1.2e-5, coulomb=2.3e-3, static=3.0e-3)

LAWS: dict[str, FrictionLaw] = {
    "coulomb_viscous": CoulombViscous(viscous=1.2e-5, coulomb=2.3e-3, offset=1.5e-4),
    "asymmetric": AsymmetricCoulombViscous(
        viscous_pos=1.1e-5,
        viscous_neg=2.0e-5,
        coulomb_pos=2.3e-3,
        coulomb_neg=1.7e-3,
        offset=-2e-4,
    ),
    "stribeck": Stribeck(
        viscous=1.2e-5,
        coulomb=2.3e-3,
        static=3.0e-3,
        stribeck_velocity=0.02,
        stribeck_exponent=1.5,
    ),
    "lugre": LUGRE,
    "karnopp": KARNOPP,
}


def _velocities(seed: int, n: int = 400, scale: float = 0.2) -> np.ndarray:
    """Random velocities over ±scale [rad/s] with some exact zeros and tiny values."""
    rng = np.random.default_rng(seed)
    v = rng.uniform(-scale, scale, n)
    v[:5] = [0.0, 1e-9, -1e-9, EPS, -EPS]
    return v


# --------------------------------------------------------------------------------------
# sign convention


@pytest.mark.parametrize("name", list(LAWS))
@pytest.mark.parametrize("smooth", [False, True])
def test_friction_opposes_motion(name: str, smooth: bool) -> None:
    """τ_f·v <= 0 once the constant offset is removed (exact tolerance: 0)."""
    law = LAWS[name]
    v = _velocities(1)
    tau = law.torque(v, smooth=smooth, eps=EPS)
    if "offset" in law.parameter_names:
        tau = tau + law.parameters()["offset"]  # offset enters as −offset
    assert np.all(tau * v <= 0.0)
    assert np.all(tau[v > 0.05] < 0) and np.all(tau[v < -0.05] > 0)
    assert law.torque(0.0) + (law.parameters().get("offset", 0.0)) == 0.0


# --------------------------------------------------------------------------------------
# exact vs smooth


def _smooth_bound(law: FrictionLaw, v: np.ndarray, eps: float) -> np.ndarray:
    """Analytic bound on |exact − smooth| [N m] per sample, for |v| > 0.

    With d = 1 − tanh(|v|/eps) = |sign(v) − tanh(v/eps)|:
    * Coulomb terms move by coulomb·d; for the asymmetric weights |Δc⁺| <= 1.5 d,
      |Δc⁻| <= 0.5 d and |Δw±| = d/2;
    * Stribeck level: |a_eps − |v|| <= (|v| + 2 eps)·d and g is Lipschitz in |v| with
      L = (static − coulomb)·(δ/vs)·q^q·e^(−q), q = (δ − 1)/δ (max slope of e^(−x^δ)).
    """
    d = 1.0 - np.tanh(np.abs(v) / eps)
    p = law.parameters()
    if isinstance(law, CoulombViscous | KarnoppStiction):
        return p["coulomb"] * d
    if isinstance(law, AsymmetricCoulombViscous):
        c = max(p["coulomb_pos"], p["coulomb_neg"])
        return 2.0 * c * d + 0.5 * (p["viscous_pos"] + p["viscous_neg"]) * np.abs(v) * d
    expo, vs = p["stribeck_exponent"], p["stribeck_velocity"]
    q = (expo - 1.0) / expo
    slope = (expo / vs) * (q**q if q > 0 else 1.0) * math.exp(-q)
    lipschitz = (p["static"] - p["coulomb"]) * slope
    return p["static"] * d + lipschitz * (np.abs(v) + 2 * eps) * d


@pytest.mark.parametrize("name", list(LAWS))
def test_exact_and_smooth_agree_outside_band(name: str) -> None:
    """|exact − smooth| <= analytic bound (+ 1e-15 relative rounding) for |v| > 10 eps;
    at 10 eps the bound is < 1e-8 of the friction level (1 − tanh 10 = 4.1e-9)."""
    law = LAWS[name]
    rng = np.random.default_rng(2)
    mag = 10 * EPS * np.exp(rng.uniform(0.0, np.log(200.0), 300))
    v = np.concatenate([mag, -mag, [10 * EPS * (1 + 1e-12), -10 * EPS * (1 + 1e-12)]])
    exact = law.torque(v)
    smooth = law.torque(v, smooth=True, eps=EPS)
    bound = _smooth_bound(law, v, EPS)
    assert np.all(np.abs(exact - smooth) <= bound + 1e-15 * np.abs(exact) + 1e-19)
    level = np.abs(exact[-1])
    assert bound[-1] / level < 1e-8  # at the band edge: tanh-level agreement
    # inside the band the two forms differ a lot, so the band matters
    inside = np.array([EPS, -EPS])
    diff = np.abs(law.torque(inside) - law.torque(inside, smooth=True, eps=EPS))
    assert np.all(diff > 1e-4)


def test_smooth_stribeck_gradients_finite_at_rest() -> None:
    """Smooth Stribeck/LuGre: the Jacobian w.r.t. all parameters (exponent included) and v
    is finite at v = 0 exactly (the exact |v|^δ has a NaN δ-derivative there)."""
    for law in (LAWS["stribeck"], LAWS["lugre"]):
        p = ca.SX.sym("p", len(law.parameter_names))
        v = ca.SX.sym("v")
        tau = law.torque_p(v, p, smooth=True, eps=EPS)
        jac = ca.Function("j", [v, p], [ca.jacobian(tau, ca.vertcat(v, p))])
        val = np.asarray(jac(0.0, law.parameter_values()))
        assert np.all(np.isfinite(val))
        exact = ca.Function("je", [v, p], [ca.jacobian(law.torque_p(v, p), p)])
        assert not np.all(np.isfinite(np.asarray(exact(0.0, law.parameter_values()))))


# --------------------------------------------------------------------------------------
# numpy vs CasADi


@pytest.mark.parametrize("name", list(LAWS))
@pytest.mark.parametrize("sym", [ca.SX, ca.MX])
@pytest.mark.parametrize("smooth", [False, True])
def test_numpy_and_casadi_agree(name: str, sym: Any, smooth: bool) -> None:
    """CasADi Function of torque_p(v_sym, p_sym) vs numpy torque(v), rel 1e-12; also the
    fitting case (numeric samples, symbolic parameters)."""
    law = LAWS[name]
    v = _velocities(3, n=64)
    vs = sym.sym("v", v.size)
    ps = sym.sym("p", len(law.parameter_names))
    f = ca.Function("f", [vs, ps], [law.torque_p(vs, ps, smooth=smooth, eps=EPS)])
    ref = law.torque(v, smooth=smooth, eps=EPS)
    got = np.asarray(f(v, law.parameter_values())).ravel()
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-18)
    mixed = ca.Function("m", [ps], [law.torque_p(v, ps, smooth=smooth, eps=EPS)])
    np.testing.assert_allclose(
        np.asarray(mixed(law.parameter_values())).ravel(), ref, rtol=1e-12, atol=1e-18
    )
    # scalar float input gives a float-like result equal to the array entry
    assert float(law.torque(float(v[7]), smooth=smooth, eps=EPS)) == pytest.approx(
        ref[7], rel=1e-15, abs=1e-20
    )


def test_casadi_agrees_for_state_and_stick_laws() -> None:
    """LuGre z_dot / dynamic_torque and Karnopp torque / step: numpy vs CasADi, rel 1e-12."""
    rng = np.random.default_rng(4)
    n = 50
    v = rng.uniform(-0.05, 0.05, n)
    v[:4] = [0.0, 2e-4, -2e-4, 0.0]
    applied = rng.uniform(-0.005, 0.005, n)
    z = rng.uniform(-1e-3, 1e-3, n)
    vs, zs, us = ca.SX.sym("v", n), ca.SX.sym("z", n), ca.SX.sym("u", n)

    lug = LUGRE
    zd = lug.z_dot(vs, zs)
    f = ca.Function("f", [vs, zs], [zd, lug.dynamic_torque(vs, zs, zd)])
    zd_ca, tau_ca = (np.asarray(x).ravel() for x in f(v, z))
    zd_np = lug.z_dot(v, z)
    np.testing.assert_allclose(zd_ca, zd_np, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(tau_ca, lug.dynamic_torque(v, z, zd_np), rtol=1e-12, atol=1e-18)

    kar = KARNOPP
    step = kar.stick_slip_step(vs, us, 1e-4, 1e-3)
    g = ca.Function("g", [vs, us], [kar.karnopp_torque(vs, us), *step])
    out = [np.asarray(x).ravel() for x in g(v, applied)]
    ref_step = kar.stick_slip_step(v, applied, 1e-4, 1e-3)
    np.testing.assert_allclose(out[0], kar.karnopp_torque(v, applied), rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(out[1], ref_step.velocity, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(out[2], ref_step.friction, rtol=1e-12, atol=1e-18)
    np.testing.assert_array_equal(out[3].astype(bool), ref_step.stuck)
    assert ref_step.stuck.any() and not ref_step.stuck.all()


# --------------------------------------------------------------------------------------
# regressors


@pytest.mark.parametrize("name", ["coulomb_viscous", "asymmetric"])
@pytest.mark.parametrize("smooth", [False, True])
def test_regressor_times_parameters_is_torque(name: str, smooth: bool) -> None:
    """Y(v) @ p == torque_p(v, p) for the law's and for random parameters (rel 1e-13)."""
    law = LAWS[name]
    assert isinstance(law, LinearFrictionLaw)
    v = _velocities(5)
    y = law.regressor(v, smooth=smooth, eps=EPS)
    assert y.shape == (v.size, len(law.parameter_names))
    np.testing.assert_allclose(
        y @ law.parameters().array, law.torque(v, smooth=smooth, eps=EPS), rtol=1e-13, atol=1e-19
    )
    p_rand = np.random.default_rng(6).uniform(0, 1e-2, len(law.parameter_names))
    np.testing.assert_allclose(
        y @ p_rand, law.torque_p(v, p_rand, smooth=smooth, eps=EPS), rtol=1e-13, atol=1e-19
    )
    v_sym = ca.SX.sym("v", v.size)
    fy = ca.Function("y", [v_sym], [law.regressor(v_sym, smooth=smooth, eps=EPS)])
    # entries are O(1) (weights) or O(v); (t − t²)/2 cancels near |t| = 1: a few ulp of 1
    np.testing.assert_allclose(np.asarray(fy(v)), y, rtol=1e-12, atol=1e-15)


def test_regressor_columns_by_hand() -> None:
    """Regressor rows written out from the physics (exact form), equality to 1 ulp."""
    v = np.array([0.3, -0.2, 0.0])
    y = CoulombViscous().regressor(v)
    expected = -np.array([[0.3, 1.0, 1.0], [-0.2, -1.0, 1.0], [0.0, 0.0, 1.0]])
    np.testing.assert_array_equal(y, expected)
    ya = AsymmetricCoulombViscous().regressor(v)
    # columns: viscous_pos, viscous_neg, coulomb_pos, coulomb_neg, offset
    expected_a = -np.array(
        [[0.3, 0.0, 1.0, 0.0, 1.0], [0.0, -0.2, 0.0, -1.0, 1.0], [0.0, 0.0, 0.0, 0.0, 1.0]]
    )
    np.testing.assert_array_equal(ya, expected_a)
    law = AsymmetricCoulombViscous(
        viscous_pos=1e-5, viscous_neg=3e-5, coulomb_pos=2e-3, coulomb_neg=1e-3, offset=0.0
    )
    # v > 0: −(1e-5·v + 2e-3); v < 0: −(3e-5·v − 1e-3)
    assert law.torque(0.3) == pytest.approx(-(1e-5 * 0.3 + 2e-3), rel=1e-15)
    assert law.torque(-0.2) == pytest.approx(-(3e-5 * -0.2 - 1e-3), rel=1e-15)


# --------------------------------------------------------------------------------------
# Stribeck and LuGre


def _stribeck_by_hand(v: float, fv: float, fc: float, fs: float, vs: float, d: float) -> float:
    """Stribeck curve, written independently: −((Fc + (Fs−Fc)e^(−|v/vs|^d))·sgn v + Fv v)."""
    sgn = 0.0 if v == 0 else math.copysign(1.0, v)
    return -((fc + (fs - fc) * math.exp(-((abs(v) / vs) ** d))) * sgn + fv * v)


def test_stribeck_limits() -> None:
    """v → 0+: −τ → static within (static−coulomb)·(v/vs)^δ + viscous·v; large v:
    −τ → coulomb + viscous·v within (static−coulomb)·e^(−(v/vs)^δ)."""
    law = Stribeck(
        viscous=2e-5,
        coulomb=RIG1_KINETIC,
        static=RIG1_STATIC,
        stribeck_velocity=0.01,
        stribeck_exponent=1.0,
    )
    for v in (1e-6, 1e-8, 1e-10):
        tol = (RIG1_STATIC - RIG1_KINETIC) * (v / 0.01) + 2e-5 * v + 1e-18
        assert abs(-law.torque(v) - RIG1_STATIC) <= tol
        assert abs(law.torque(-v) - RIG1_STATIC) <= tol
    for v in (0.2, 0.5, 2.0):
        tol = (RIG1_STATIC - RIG1_KINETIC) * math.exp(-v / 0.01) + 1e-18
        assert abs(-law.torque(v) - (RIG1_KINETIC + 2e-5 * v)) <= tol
    vv = np.linspace(-0.1, 0.1, 41)
    hand = [_stribeck_by_hand(x, 2e-5, RIG1_KINETIC, RIG1_STATIC, 0.01, 1.0) for x in vv]
    np.testing.assert_allclose(law.torque(vv), hand, rtol=1e-14, atol=1e-19)


@pytest.mark.parametrize("v", [1e-3, -1e-3, 5e-3, -0.01, 0.02, 0.05, -0.2, 1.0])
def test_lugre_steady_state_is_stribeck(v: float) -> None:
    """Integrate dz/dt (scipy LSODA, rtol 1e-11) at constant v to equilibrium (40 time
    constants g/(σ0|v|)); the dynamic torque there equals the Stribeck curve (rel 1e-7)."""
    law = LUGRE
    p = law.parameters()
    g_v = p["coulomb"] + (p["static"] - p["coulomb"]) * math.exp(
        -((abs(v) / p["stribeck_velocity"]) ** p["stribeck_exponent"])
    )
    t_end = 40.0 * g_v / (p["sigma0"] * abs(v))
    sol = solve_ivp(
        lambda t, z: [float(law.z_dot(v, z[0]))],
        (0.0, t_end),
        [0.0],
        method="LSODA",
        rtol=1e-11,
        atol=1e-15,
    )
    assert sol.success
    z_end = float(sol.y[0, -1])
    tau = float(law.dynamic_torque(v, z_end, law.z_dot(v, z_end)))
    expected = _stribeck_by_hand(
        v, p["sigma2"], p["coulomb"], p["static"], p["stribeck_velocity"], p["stribeck_exponent"]
    )
    assert tau == pytest.approx(expected, rel=1e-7)
    assert tau == pytest.approx(float(law.as_stribeck().torque(v)), rel=1e-7)
    assert z_end == pytest.approx(math.copysign(g_v / p["sigma0"], v), rel=1e-7)
    assert float(law.steady_state_z(v)) == pytest.approx(z_end, rel=1e-7)


# --------------------------------------------------------------------------------------
# stiction in a fixed-step simulation

J = 1e-4  # inertia [kg m²]
DT = 1e-3  # step [s] (1 kHz)
N_10S = 10_000  # steps in 10 s


def _simulate_step_helper(
    law: KarnoppStiction, applied: float, v0: float, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """Semi-implicit Euler with the stick-slip step helper, as the stiction module says."""
    theta, v = np.zeros(n + 1), np.zeros(n + 1)
    v[0] = v0
    for k in range(n):
        v[k + 1] = law.stick_slip_step(v[k], applied, J, DT).velocity
        theta[k + 1] = theta[k] + DT * v[k + 1]
    return theta, v


def _simulate_torque(fric, applied: float, v0: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Plain fixed-step explicit (semi-implicit Euler) J dv/dt = applied + fric(v)."""
    theta, v = np.zeros(n + 1), np.zeros(n + 1)
    v[0] = v0
    for k in range(n):
        v[k + 1] = v[k] + DT * (applied + float(fric(v[k]))) / J
        theta[k + 1] = theta[k] + DT * v[k + 1]
    return theta, v


@pytest.mark.parametrize("applied", [0.002, -0.002, 0.0028, -0.0029])
def test_karnopp_holds_with_zero_drift_and_tanh_creeps(applied: float) -> None:
    """Below the static limit (0.003 N m) for 10 s at 1 kHz: Karnopp position == 0 exactly
    (tolerance 0), with the step helper and with the law alone; the tanh law moves."""
    law = KarnoppStiction()  # rig-1 defaults: static 0.003, kinetic 0.0023 [N m]
    assert (law.static, law.coulomb) == (RIG1_STATIC, RIG1_KINETIC)
    theta, v = _simulate_step_helper(law, applied, 0.0, N_10S)
    assert np.all(theta == 0.0) and np.all(v == 0.0)
    theta2, v2 = _simulate_torque(lambda x: law.karnopp_torque(x, applied), applied, 0.0, N_10S)
    assert np.all(theta2 == 0.0) and np.all(v2 == 0.0)

    eps = 0.01  # a regularisation that is stable with explicit Euler here [rad/s]
    smooth = CoulombViscous(viscous=0.0, coulomb=RIG1_KINETIC)
    theta_s, _ = _simulate_torque(
        lambda x: smooth.torque(x, smooth=True, eps=eps), applied, 0.0, N_10S
    )
    assert abs(theta_s[-1]) > 1e-2  # measurable creep [rad]
    if abs(applied) < RIG1_KINETIC:
        # creep at the velocity where coulomb·tanh(v/eps) balances the load; lag ~2 ms
        v_eq = eps * math.atanh(applied / RIG1_KINETIC)
        assert theta_s[-1] == pytest.approx(v_eq * N_10S * DT, rel=1e-3)


@pytest.mark.parametrize("applied", [0.004, -0.0045, 0.0031])
def test_karnopp_breaks_away_above_static(applied: float) -> None:
    """Above the static limit the body accelerates at (applied − kinetic·sgn)/J from the
    first step (rel 1e-9 per step); position after 1 s matches a·T²/2 (rel 1/N + 1e-9)."""
    law = KarnoppStiction()
    n = 1000
    theta, v = _simulate_step_helper(law, applied, 0.0, n)
    a = (applied - math.copysign(RIG1_KINETIC, applied)) / J
    np.testing.assert_allclose(np.diff(v) / DT, a, rtol=1e-9)
    t_end = n * DT
    assert theta[-1] == pytest.approx(0.5 * a * t_end**2, rel=1.0 / n + 1e-9)


def test_karnopp_breakaway_with_viscous_matches_closed_form() -> None:
    """With viscous b: v(t) = (a0 J/b)(1 − e^(−b t/J)); Euler at 1 kHz within 1e-3 rel."""
    b = 2e-5
    law = KarnoppStiction(viscous=b)
    applied = 0.004
    n = 2000
    _, v = _simulate_step_helper(law, applied, 0.0, n)
    t = np.arange(n + 1) * DT
    exact = (applied - RIG1_KINETIC) / b * (1 - np.exp(-b * t / J))
    np.testing.assert_allclose(v[1:], exact[1:], rtol=1e-3)


@pytest.mark.parametrize(("v0", "applied"), [(0.5, 0.001), (-0.5, 0.001), (0.3, -0.0025)])
def test_karnopp_slip_then_stick(v0: float, applied: float) -> None:
    """Sliding body decelerates at (applied − kinetic·sgn v0)/J, stops at v0²/(2|a|) (within
    |v0|·dt) and then stays exactly still (v == 0, position constant, tolerance 0)."""
    law = KarnoppStiction()
    theta, v = _simulate_step_helper(law, applied, v0, N_10S)
    a = (applied - math.copysign(RIG1_KINETIC, v0)) / J
    assert a * v0 < 0
    stop = int(np.argmax(v == 0.0))
    assert stop > 0 and np.all(v[stop:] == 0.0)
    assert np.all(theta[stop:] == theta[stop])
    assert theta[stop] == pytest.approx(-(v0**2) / (2 * a), abs=abs(v0) * DT)
    assert stop * DT == pytest.approx(-v0 / a, abs=DT)


# --------------------------------------------------------------------------------------
# parameters: round trip, sources, errors


@pytest.mark.parametrize("name", list(LAWS))
def test_parameters_round_trip(name: str) -> None:
    """from_parameters(parameters()) == law; names/units as documented; reorder accepted."""
    law = LAWS[name]
    p = law.parameters()
    assert type(law).from_parameters(p) == law
    rev = p.subset(list(reversed(p.names)))
    assert type(law).from_parameters(rev) == law
    units = dict(zip(p.names, p.units, strict=True))
    torque_names = {"coulomb", "offset", "static", "coulomb_pos", "coulomb_neg"}
    for n, u in units.items():
        if n in torque_names:
            assert u == "N m"
        if n.startswith("viscous") or n in ("sigma1", "sigma2"):
            assert u == "N m s/rad"
        if n == "stribeck_velocity":
            assert u == "rad/s"
    for info in describe(law):
        assert info.unit and info.source


def test_from_parameters_settings_and_name_errors() -> None:
    law = KarnoppStiction(velocity_band=5e-3)
    back = KarnoppStiction.from_parameters(law.parameters(), velocity_band=5e-3)
    assert back == law
    bad = NamedVector(["viscous", "coulomb"], [0.0, 1e-3], ["N m s/rad", "N m"])
    with pytest.raises(UnknownNameError, match="static"):
        KarnoppStiction.from_parameters(bad)
    wrong_unit = NamedVector(["viscous", "coulomb", "offset"], [0, 1e-3, 0], ["N m", "N m", "N m"])
    with pytest.raises(ParameterError, match="viscous"):
        CoulombViscous.from_parameters(wrong_unit)


@pytest.mark.parametrize(
    ("make", "name", "value"),
    [
        (lambda: CoulombViscous(coulomb=-1e-3), "coulomb", -1e-3),
        (lambda: CoulombViscous(viscous=-2e-5), "viscous", -2e-5),
        (lambda: CoulombViscous(offset=math.nan), "offset", math.nan),
        (lambda: AsymmetricCoulombViscous(coulomb_neg=-1e-4), "coulomb_neg", -1e-4),
        (lambda: AsymmetricCoulombViscous(viscous_pos=-1e-6), "viscous_pos", -1e-6),
        (lambda: Stribeck(static=0.002), "static", 0.002),
        (lambda: Stribeck(stribeck_velocity=0.0), "stribeck_velocity", 0.0),
        (lambda: Stribeck(stribeck_velocity=-0.01), "stribeck_velocity", -0.01),
        (lambda: Stribeck(stribeck_exponent=0.0), "stribeck_exponent", 0.0),
        (lambda: Stribeck(coulomb=-1e-3, static=1e-3), "coulomb", -1e-3),
        (lambda: LuGre(sigma0=0.0), "sigma0", 0.0),
        (lambda: LuGre(sigma0=-3.0), "sigma0", -3.0),
        (lambda: LuGre(sigma1=-0.1), "sigma1", -0.1),
        (lambda: LuGre(static=0.001), "static", 0.001),
        (lambda: KarnoppStiction(static=0.002), "static", 0.002),
        (lambda: KarnoppStiction(velocity_band=0.0), "velocity_band", 0.0),
        (lambda: CoulombViscous().torque(0.1, smooth=True, eps=0.0), "eps", 0.0),
        (lambda: Stribeck().torque(0.1, smooth=True, eps=-1e-3), "eps", -1e-3),
        (lambda: KarnoppStiction().stick_slip_step(0.0, 0.0, 1e-4, 0.0), "dt", 0.0),
        (lambda: KarnoppStiction().stick_slip_step(0.0, 0.0, -1e-4, 1e-3), "inertia", -1e-4),
    ],
)
def test_bad_parameters_raise(make, name: str, value: float) -> None:
    """Each bad value raises ParameterError (a ValueError) naming the parameter and value."""
    with pytest.raises(ParameterError) as info:
        make()
    msg = str(info.value)
    assert name in msg and repr(value) in msg
    assert isinstance(info.value, ValueError)


def test_parameter_vector_length_checked() -> None:
    with pytest.raises(ParameterError, match="expected 3"):
        CoulombViscous().torque_p(0.1, [1.0, 2.0])
