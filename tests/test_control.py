"""Tests of wristdyn.control: each compares two independent computations at a stated
tolerance (scipy/python-control vs own, closed form vs simulation, numpy vs CasADi)."""

from __future__ import annotations

import math
import zlib

import casadi as ca
import control
import numpy as np
import pytest
import scipy.signal as sig

from wristdyn.control import (
    ADC,
    PID,
    ButterworthLowpass,
    CascadeController,
    DeadZone,
    FrictionFeedforward,
    IncrementalEncoder,
    LuenbergerObserver,
    ObserverController,
    Potentiometer,
    Saturation,
    Tachogenerator,
    bass_gura_feedback,
    bass_gura_observer,
    continuous_critical_gain,
    dead_zone_smooth,
    gaussian_noise,
    motor_plant,
    routh_array,
    sampled_critical_gain,
    sampled_loop,
    saturation,
    saturation_smooth,
    thesis_gains,
    ziegler_nichols,
    zoh,
)
from wristdyn.control.reference_values import reference_rows
from wristdyn.exceptions import ParameterError, StabilityError
from wristdyn.units import rpm2rads

TS = 1e-3

# 1-DOF rig observer plant (thesis 3.8): alpha = KtKe/(J R), beta = Kt/(J R)
ALPHA_1DOF = 27.5e-3**2 / (1.62e-5 * 0.45)
BETA_1DOF = 27.5e-3 / (1.62e-5 * 0.45)


# ---------------------------------------------------------------------------- helpers


def _sym_step(model, n_inputs, input_sizes=None, p_sym=None):
    """CasADi Function (x, inputs...) -> (x_next, y) of a step map."""
    x = ca.SX.sym("x", model.n_states)
    sizes = input_sizes or [1] * n_inputs
    us = [ca.SX.sym(f"u{i}", s) for i, s in enumerate(sizes)]
    xn, y = model.step(x, *us, p=p_sym)
    args = [x, *us] + ([p_sym] if p_sym is not None else [])
    return ca.Function("f", args, [ca.vertcat(xn), ca.vertcat(y)])


def _numpy_vs_casadi(model, inputs, x0=None, input_sizes=None):
    """Run the numpy step map and its CasADi compilation over the same inputs.

    Returns the max abs difference of states and outputs, and the output scale.
    """
    f = _sym_step(model, len(inputs), input_sizes)
    x_np = model.init_state() if x0 is None else np.asarray(x0, float)
    x_ca = x_np.copy()
    dx, dy, scale = 0.0, 0.0, 1.0
    for k in range(len(inputs[0])):
        uk = [inp[k] for inp in inputs]
        x_np, y_np = model.step(x_np, *uk)
        xc, yc = f(x_ca, *uk)
        x_ca = np.asarray(xc).reshape(-1)
        y_ca = np.asarray(yc).reshape(-1)
        dx = max(dx, float(np.max(np.abs(x_np - x_ca), initial=0.0)))
        dy = max(dy, float(np.max(np.abs(np.asarray(y_np).reshape(-1) - y_ca))))
        scale = max(scale, float(np.max(np.abs(y_ca))), float(np.max(np.abs(x_ca), initial=0.0)))
    return dx, dy, scale


def _ackermann(a, b, poles):
    """Ackermann's formula g' = e_n' Q^{-1} Delta(A), written here independently."""
    n = a.shape[0]
    q = np.column_stack([np.linalg.matrix_power(a, k) @ b for k in range(n)])
    coeffs = np.real(np.poly(poles))
    delta = sum(c * np.linalg.matrix_power(a, n - i) for i, c in enumerate(coeffs))
    e_n = np.zeros(n)
    e_n[-1] = 1.0
    return e_n @ np.linalg.solve(q, delta)


# -------------------------------------------------------------------------------- PID

PID_CASES = [
    dict(method="backward", derivative_on="error", ti=0.05),
    dict(method="backward", derivative_on="measurement", ti=0.05),
    dict(method="backward", derivative_on="error", ti=math.inf),
    dict(method="tustin", derivative_on="error", ti=0.05),
    dict(method="tustin", derivative_on="measurement", ti=math.inf),
]


@pytest.mark.parametrize("case", PID_CASES)
def test_pid_matches_python_control_discretisation(case):
    """Unsaturated PID step map == python-control sample_system of the continuous PID
    (backward_diff / tustin), on impulse, step and a random signal, to 1e-10."""
    kp, td, tf = 2.0, 0.01, 0.002
    pid = PID(kp=kp, td=td, tf=tf, ts=TS, anti_windup="none", **case)
    s = control.tf("s")
    c = kp * (1 + td * s / (tf * s + 1))
    if math.isfinite(case["ti"]):
        c = c + kp / (case["ti"] * s)
    method = "backward_diff" if case["method"] == "backward" else "tustin"
    cd = control.sample_system(c, TS, method=method)
    num = np.asarray(cd.num[0][0], float)
    den = np.asarray(cd.den[0][0], float)
    rng = np.random.default_rng(1)
    n = 400
    signals = {
        "impulse": np.r_[1.0, np.zeros(n - 1)],
        "step": np.ones(n),
        "random": rng.standard_normal(n),
    }
    for name, e in signals.items():
        ref = sig.lfilter(num, den, e)
        if case["derivative_on"] == "error":
            _, u = pid.simulate(e, np.zeros(n))
        else:  # constant reference 0: e = -y, the derivative acts on -y = e
            _, u = pid.simulate(np.zeros(n), -e)
        assert np.max(np.abs(u - ref)) < 1e-10 * max(1.0, np.max(np.abs(ref))), name


def test_pid_unfiltered_derivative_is_backward_difference():
    """Tf = 0: u = Kp(e + Ts/Ti cumsum e + Td (e[k]-e[k-1])/Ts), written with lfilter."""
    kp, ti, td = 0.02, 0.032, 0.008  # thesis 3.7 final gains
    pid = PID(kp=kp, ti=ti, td=td, ts=TS, anti_windup="none")
    e = np.random.default_rng(2).standard_normal(300)
    ref = kp * (e + sig.lfilter([TS / ti], [1, -1], e) + sig.lfilter([td / TS, -td / TS], [1.0], e))
    _, u = pid.simulate(e, np.zeros_like(e))
    assert np.max(np.abs(u - ref)) < 1e-12


def test_pid_derivative_on_measurement_has_no_setpoint_kick():
    """A setpoint step with constant y: the first output is Kp(1 + Ts/Ti)·Δr exactly with
    derivative on measurement, plus Kp·Td/(Tf+Ts)·Δr with derivative on error."""
    kp, ti, td, tf = 1.5, 0.1, 0.02, 0.004
    kw = dict(kp=kp, ti=ti, td=td, tf=tf, ts=TS)
    meas, err = PID(derivative_on="measurement", **kw), PID(derivative_on="error", **kw)
    _, u_m = meas.step(meas.init_state(), 1.0, 0.0)
    _, u_e = err.step(err.init_state(), 1.0, 0.0)
    assert u_m == pytest.approx(kp * (1 + TS / ti), abs=1e-14)
    assert u_e - u_m == pytest.approx(kp * td / (tf + TS), abs=1e-12)


def test_pid_back_calculation_bounds_integrator_at_closed_form_fixed_point():
    """Constant error into a saturated PID: without anti-windup the integral grows like
    Kp·Ts/Ti·k; with back-calculation it converges to the fixed point of the sampled law
    i* = u_max − Kp·e + Kp·e·(Tt − Ts)/Ti (closed form) to 1e-9."""
    kp, ti, e, umax = 1.0, 0.01, 1.0, 1.0
    n = 3000
    free = PID(kp=kp, ti=ti, ts=TS, u_max=umax, u_min=-umax, anti_windup="none")
    bc = PID(kp=kp, ti=ti, ts=TS, u_max=umax, u_min=-umax, anti_windup="back_calculation")
    xs_free, u_free = free.simulate(np.full(n, e), np.zeros(n))
    xs_bc, u_bc = bc.simulate(np.full(n, e), np.zeros(n))
    assert xs_free[-1, 0] == pytest.approx(kp * TS / ti * e * (n - 1), rel=1e-12)
    i_star = umax - kp * e + kp * e * (bc.tracking_time - TS) / ti
    assert np.max(np.abs(xs_bc[:, 0])) <= i_star + 1e-12
    assert xs_bc[-1, 0] == pytest.approx(i_star, abs=1e-9)
    assert np.all(np.abs(u_bc) <= umax) and np.all(np.abs(u_free) <= umax)


def test_pid_clamping_holds_integrator_and_recovers_immediately():
    """Conditional integration: the integral never leaves 0 while saturated, so the output
    leaves the limit on the first sample of reversed error; without it, it stays there."""
    kw = dict(kp=1.0, ti=0.01, ts=TS, u_max=1.0, u_min=-1.0)
    clamp, free = PID(anti_windup="clamping", **kw), PID(anti_windup="none", **kw)
    e = np.r_[np.full(1000, 1.0), np.full(50, -0.5)]
    xs_c, u_c = clamp.simulate(e, np.zeros_like(e))
    _, u_f = free.simulate(e, np.zeros_like(e))
    assert np.max(np.abs(xs_c[:1000, 0])) == 0.0
    assert u_c[1000] < 1.0 - 0.4
    assert np.all(u_f[1000:1050] == 1.0)


def test_pid_without_integral_action_keeps_zero_integral():
    """Ti = inf with back-calculation under saturation: the integral state stays 0 and the
    output is sat(Kp·e) (P only, Td = 0)."""
    pid = PID(kp=3.0, ts=TS, u_max=2.0, u_min=-2.0)
    e = np.random.default_rng(3).uniform(-2, 2, 200)
    xs, u = pid.simulate(e, np.zeros_like(e))
    assert np.all(xs[:, 0] == 0.0)
    assert np.max(np.abs(u - np.clip(3.0 * e, -2, 2))) < 1e-15


def test_pid_symbolic_parameter_vector_matches_numeric():
    """Gains passed as a CasADi parameter vector give the same step as the frozen values."""
    pid = PID(kp=0.8, ti=0.04, td=0.006, n=8.0, ts=TS, u_min=-1, u_max=1, method="tustin")
    p = ca.SX.sym("p", len(pid.param_names()))
    f = _sym_step(pid, 2, p_sym=p)
    pv = np.array([pid.defaults()[k] for k in pid.param_names()])
    rng = np.random.default_rng(4)
    x = pid.init_state()
    for _ in range(50):
        r, y = rng.standard_normal(2)
        xn, u = pid.step(x, r, y)
        xc, uc = f(x, r, y, pv)
        assert np.max(np.abs(np.asarray(xc).ravel() - xn)) < 1e-12
        assert abs(float(uc) - u) < 1e-12
        x = xn


# ------------------------------------------------------------------------- nonlinear


def test_dead_zone_passes_zero_inside_quarter_degree():
    """Exact dead zone: exactly 0 inside ±0.25° = ±0.25·π/180 rad, v ∓ w outside
    (against np.where), smooth form within ε·log 2 of it."""
    w = 0.25 * math.pi / 180
    dz = DeadZone()
    assert dz.width == pytest.approx(w, rel=1e-15)
    v = np.random.default_rng(5).uniform(-3 * w, 3 * w, 2000)
    inside = np.abs(v) <= w
    out = dz(v)
    assert np.all(out[inside] == 0.0)
    ref = np.where(v > w, v - w, np.where(v < -w, v + w, 0.0))
    assert np.max(np.abs(out - ref)) < 1e-16
    eps = 1e-5
    assert np.max(np.abs(dead_zone_smooth(v, w, eps) - ref)) <= eps * math.log(2) + 1e-15
    assert dead_zone_smooth(0.0, w, eps) == 0.0


def test_saturation_exact_and_smooth():
    """Exact saturation == np.clip; smooth form within ε·log 2 and converging as ε → 0."""
    v = np.random.default_rng(6).uniform(-20, 20, 2000)
    assert np.array_equal(saturation(v, -10.0, 10.0), np.clip(v, -10, 10))
    errs = [
        np.max(np.abs(saturation_smooth(v, -10, 10, e) - np.clip(v, -10, 10)))
        for e in (1e-1, 1e-2, 1e-3)
    ]
    for e, err in zip((1e-1, 1e-2, 1e-3), errs, strict=True):
        assert err <= e * math.log(2) + 1e-12
    assert errs[2] < errs[1] < errs[0]
    assert Saturation(smooth=True)(0.0) == pytest.approx(0.0, abs=1e-300)


# ----------------------------------------------------------------------- Butterworth


def test_butterworth_step_equals_sosfilt():
    """Step map == scipy.signal.sosfilt of an independent butter() design on a seeded
    random signal, from rest and from a settled state, to 1e-12."""
    bw = ButterworthLowpass()
    sos = sig.butter(5, 50.0, fs=1000.0, output="sos")
    x = np.random.default_rng(7).standard_normal(2000)
    _, y = bw.simulate(x)
    assert np.max(np.abs(y - sig.sosfilt(sos, x))) < 1e-12
    x0 = 0.7
    _, y2 = bw.simulate(x, x0=bw.init_state(x0))
    ref2, _ = sig.sosfilt(sos, x, zi=sig.sosfilt_zi(sos) * x0)
    assert np.max(np.abs(y2 - ref2)) < 1e-12
    b, a = sig.butter(5, 50.0, fs=1000.0)
    assert np.max(np.abs(y - sig.lfilter(b, a, x))) < 1e-10


def test_butterworth_magnitude_minus_3db_at_fc():
    """|H| at Fc is −3.0103 dB: (a) bilinear-Butterworth closed form
    1/sqrt(1 + (tan(πf/fs)/tan(πfc/fs))^{2n}) vs the SOS response at several f (1e-9);
    (b) steady-state amplitude of a 50 Hz sine through the step map (1e-4 dB)."""
    bw = ButterworthLowpass()
    f = np.array([5.0, 20.0, 50.0, 100.0, 300.0])
    closed = 1 / np.sqrt(1 + (np.tan(np.pi * f / 1000) / np.tan(np.pi * 50 / 1000)) ** 10)
    assert np.max(np.abs(np.abs(bw.frequency_response(f)) - closed)) < 1e-9
    assert 20 * np.log10(abs(bw.frequency_response(50.0)[0])) == pytest.approx(-3.0103, abs=1e-4)
    t = np.arange(4000) * bw.ts
    _, y = bw.simulate(np.sin(2 * np.pi * 50 * t))
    tail = slice(2000, None)
    basis = np.column_stack([np.sin(2 * np.pi * 50 * t[tail]), np.cos(2 * np.pi * 50 * t[tail])])
    coef, *_ = np.linalg.lstsq(basis, y[tail], rcond=None)
    assert 20 * np.log10(np.hypot(*coef)) == pytest.approx(-10 * np.log10(2), abs=1e-4)


# --------------------------------------------------------------------------- sensors


def test_tach_gain_is_20_8_volts_per_krpm():
    """20.8 V at 1000 rpm (rpm converted by wristdyn.units) and 48.08 rpm per volt."""
    tach = Tachogenerator()
    assert tach.voltage(rpm2rads(1000.0)) == pytest.approx(20.8, rel=1e-12)
    assert tach.speed_from_voltage(1.0) / rpm2rads(1.0) == pytest.approx(1000 / 20.8, rel=1e-12)


def test_potentiometer_quantisation_error_within_half_lsb():
    """Noise-free measurement over the 90° travel (0-10 V on a 12-bit ±10 V ADC):
    quantised error ≤ LSB/2 / gain below the top code, the top clips at 10 V − 1 LSB;
    the unquantised (smooth) model is the identity to 1e-12."""
    pot = Potentiometer()
    lsb = 20.0 / 2**12
    lsb_rad = lsb / (10.0 / (math.pi / 2))
    th = np.linspace(0, math.pi / 2 - lsb_rad, 5001)
    assert np.max(np.abs(pot.measure(th) - th)) <= lsb_rad / 2 + 1e-12
    assert pot.measure(math.pi / 2) == pytest.approx(math.pi / 2 - lsb_rad, rel=1e-12)
    assert np.max(np.abs(pot.measure(th, quantise=False) - th)) < 1e-12
    assert ADC().code(100.0) == 2**12 - 1 and ADC().code(-100.0) == 0


def test_sensor_noise_seeded_and_sized():
    """Same seed → same sequence; sample std within 3 % of σ for 20000 samples."""
    tach = Tachogenerator(noise_sigma=0.05)
    a, b = tach.noise(20000, seed=11), tach.noise(20000, seed=11)
    assert np.array_equal(a, b)
    assert np.std(a) == pytest.approx(0.05, rel=0.03)
    pot = Potentiometer()
    n = pot.noise(10, seed=np.random.default_rng(3))
    assert np.array_equal(n, pot.noise_sigma * np.random.default_rng(3).standard_normal(10))
    assert np.array_equal(gaussian_noise(0.0, 5, 1), np.zeros(5))


def test_encoder_quadrature_counts():
    """500 lines ×4 → 2000 counts/rev; at θ = 2πk/N + δ the reading is 2πk/N exactly."""
    enc = IncrementalEncoder(lines=500, quadrature=True)
    assert enc.counts_per_rev == 2000
    assert IncrementalEncoder(lines=500, quadrature=False).counts_per_rev == 500
    k = np.arange(-3000, 3000)
    th = 2 * np.pi * k / 2000 + 1e-6
    assert np.array_equal(enc.count(th), k.astype(float))
    err = enc.measure(th) - th
    assert np.all(err <= 0) and np.all(err > -2 * np.pi / 2000)


# -------------------------------------------------------------------------- observer


def test_bass_gura_matches_place_poles_and_ackermann():
    """Bass–Gura feedback and observer gains == scipy place_poles (distinct poles) and
    Ackermann (repeated poles), to 1e-9 relative, for the motor plant and random systems."""
    rng = np.random.default_rng(8)
    systems = [motor_plant(ALPHA_1DOF, BETA_1DOF), motor_plant(1.2019, 12.019)]
    for n in (2, 3, 4):
        systems.append(
            (rng.standard_normal((n, n)), rng.standard_normal(n), rng.standard_normal(n))
        )
    for a, b, c in systems:
        n = a.shape[0]
        scale = max(1.0, float(np.max(np.abs(np.linalg.eigvals(a)))))
        distinct = -scale * np.linspace(1.0, 2.0, n)
        g = bass_gura_feedback(a, b, distinct)
        g_ref = sig.place_poles(a, b.reshape(n, 1), distinct).gain_matrix.ravel()
        assert np.allclose(g, g_ref, rtol=1e-9, atol=1e-9 * np.max(np.abs(g_ref)))
        k = bass_gura_observer(a, c, distinct)
        k_ref = sig.place_poles(a.T, c.reshape(n, 1), distinct).gain_matrix.ravel()
        assert np.allclose(k, k_ref, rtol=1e-9, atol=1e-9 * np.max(np.abs(k_ref)))
        double = np.full(n, -scale / 3)
        g2 = bass_gura_feedback(a, b, double)
        assert np.allclose(g2, _ackermann(a, b, double), rtol=1e-9, atol=1e-9 * np.max(np.abs(g2)))
        k2 = bass_gura_observer(a, c, double)
        k_acker = np.asarray(control.acker(a.T, c.reshape(n, 1), double)).ravel()
        assert np.allclose(k2, k_acker, rtol=1e-9, atol=1e-9 * np.max(np.abs(k2)))


@pytest.mark.parametrize("alpha,beta", [(1.2019, 12.019), (ALPHA_1DOF, BETA_1DOF), (-1.2, 12.01)])
def test_thesis_closed_form_gains_match_bass_gura(alpha, beta):
    """Thesis eq. 24/32 closed forms (k1 = −α/3, k2 = 4α²/9, g1 = α²/(9β), g2 = −α/(3β)
    for the double pole −α/3) == general Bass–Gura on the continuous plant, 1e-9."""
    a, b, c = motor_plant(alpha, beta)
    g = thesis_gains(alpha, beta)
    poles = [-alpha / 3, -alpha / 3]
    k = bass_gura_observer(a, c, poles)
    gg = bass_gura_feedback(a, b, poles)
    assert [g["k1"], g["k2"]] == pytest.approx([-alpha / 3, 4 * alpha**2 / 9], rel=1e-12)
    assert np.allclose(k, [g["k1"], g["k2"]], rtol=1e-9)
    assert np.allclose(gg, [g["g1"], g["g2"]], rtol=1e-9)


def test_zoh_matches_cont2discrete_and_closed_form():
    """expm ZOH == scipy cont2discrete and the closed form of the motor plant, 1e-12."""
    a, b, c = motor_plant(ALPHA_1DOF, BETA_1DOF)
    phi, gam = zoh(a, b, TS)
    ad, bd, *_ = sig.cont2discrete(
        (a, b.reshape(2, 1), c.reshape(1, 2), np.zeros((1, 1))), TS, "zoh"
    )
    assert np.max(np.abs(phi - ad)) < 1e-12 and np.max(np.abs(gam - bd.ravel())) < 1e-12
    e = math.exp(-ALPHA_1DOF * TS)
    f = (1 - e) / ALPHA_1DOF
    assert np.allclose(phi, [[1, f], [0, e]], rtol=0, atol=1e-13)
    assert np.allclose(gam, BETA_1DOF * np.array([(TS - f) / ALPHA_1DOF, f]), rtol=1e-10)


def _closed_loop_matrix(ctrl):
    """Linear closed loop [x; x̂] of the ZOH plant and the controller (r = 0), column by
    column from the step map."""
    phi, gam = zoh(*motor_plant(ctrl.alpha, ctrl.beta)[:2], ctrl.ts)
    m = np.zeros((4, 4))
    for j in range(4):
        z = np.eye(4)[j]
        xp, xc = z[:2], z[2:]
        xc_n, u = ctrl.step(xc, 0.0, xp[0])
        m[:2, j] = phi @ xp + gam * u
        m[2:, j] = xc_n
    return m


def test_observer_controller_separation_and_dc_gain():
    """Closed-loop characteristic polynomial == Π(z − e^{p Ts}) over observer and feedback
    poles (separation principle), coefficients to 1e-9; the simulated step settles at r
    (1e-9) with N_r == g1."""
    ctrl = ObserverController.thesis_design(ALPHA_1DOF, BETA_1DOF, TS, u_min=-1e9, u_max=1e9)
    z = np.exp(-ALPHA_1DOF / 3 * TS)
    assert np.allclose(np.poly(_closed_loop_matrix(ctrl)), np.poly([z] * 4), rtol=0, atol=1e-9)
    assert ctrl.dc_reference_gain() == pytest.approx(ctrl.feedback_gain[0], rel=1e-9)
    other = ObserverController.design(
        ALPHA_1DOF, BETA_1DOF, [-200, -250], [-40 + 30j, -40 - 30j], TS, u_min=-1e9, u_max=1e9
    )
    want = np.poly(np.exp(np.array([-200, -250, -40 + 30j, -40 - 30j]) * TS)).real
    assert np.allclose(np.poly(_closed_loop_matrix(other)), want, rtol=0, atol=1e-9)
    phi, gam = ctrl.matrices()
    for ec in (False, True):
        c2 = ObserverController.thesis_design(ALPHA_1DOF, BETA_1DOF, TS, error_coordinates=ec)
        x, xc, r = np.zeros(2), c2.init_state(), math.radians(45)
        for _ in range(3000):
            xc, u = c2.step(xc, r, x[0])
            x = phi @ x + gam * u
        assert x[0] == pytest.approx(r, abs=1e-9)


def test_luenberger_observer_converges_to_plant_state():
    """Open-loop plant driven by a random input: the estimation error decays like the
    designed observer poles (|e_k| ≤ C·ρ^k with ρ = e^{-100 Ts}, checked at k = 300)."""
    obs = LuenbergerObserver.design(ALPHA_1DOF, BETA_1DOF, [-100, -120], TS)
    phi, gam = obs.matrices()
    rng = np.random.default_rng(9)
    x, xh = np.array([0.3, 2.0]), obs.init_state()
    e0 = np.linalg.norm(x - xh)
    for _ in range(300):
        u = rng.uniform(-1, 1)
        xh, _ = obs.step(xh, u, x[0])
        x = phi @ x + gam * u
    assert np.linalg.norm(x - xh) < 50 * e0 * math.exp(-100 * TS * 300)


def test_friction_feedforward_laws():
    """Sign law c·sign(ω̂) with c = τ_c R/K1; linear law c·ω̂; tanh smoothing → sign."""
    ff = FrictionFeedforward.from_coulomb_torque(8.5e-3, 27.5e-3, 0.45)
    assert ff.gain == pytest.approx(8.5e-3 * 0.45 / 27.5e-3, rel=1e-15)
    assert (
        ff(2.0) == pytest.approx(ff.gain) and ff(-2.0) == pytest.approx(-ff.gain) and ff(0.0) == 0
    )
    assert FrictionFeedforward(0.0004, law="linear")(3.0) == pytest.approx(0.0012, rel=1e-15)
    sm = FrictionFeedforward(1.0, width=1e-3)
    assert sm(0.05) == pytest.approx(math.tanh(50.0), rel=1e-15)


def test_thesis_negative_alpha_design_is_rejected():
    """Poles at −α/3 with the printed α < 0 are unstable: StabilityError names α."""
    with pytest.raises(StabilityError, match=r"-1\.2"):
        ObserverController.thesis_design(-1.2, 12.01)


# ---------------------------------------------------------------------------- tuning


def test_routh_sign_changes_count_rhp_roots():
    """Routh sign changes == number of numpy.roots with Re > 0, 300 seeded polynomials."""
    rng = np.random.default_rng(10)
    checked = 0
    for _ in range(300):
        deg = int(rng.integers(1, 9))
        c = rng.standard_normal(deg + 1)
        roots = np.roots(c)
        if np.min(np.abs(roots.real)) < 1e-6:
            continue
        assert routh_array(c)[1] == int(np.sum(roots.real > 0)), c
        checked += 1
    assert checked > 250


@pytest.mark.parametrize(
    "coeffs",
    [
        [1, 1, 2, 2, 3],  # zero leading entry in row s^2 (epsilon method)
        np.poly([3.0, -1.0, -2.0, -5.0]),  # ordinary
        np.polymul([1, 0, 4], np.poly([-1.0, 3.0])),  # zero row from ±2j; 1 RHP root
        np.polymul([1, 0, -4], [1, 2, 5]),  # zero row from ±2; 1 RHP root
    ],
)
def test_routh_special_cases(coeffs):
    """Special rows: sign changes == RHP roots from numpy.roots (axis roots excluded)."""
    roots = np.roots(coeffs)
    assert routh_array(coeffs)[1] == int(np.sum(roots.real > 1e-9))


def test_continuous_critical_gain_third_order():
    """1/(s+1)^3: Routh gives Kcr = 8 and ω = √3 exactly; the Routh array changes from 0
    to 2 sign changes across Kcr."""
    cg = continuous_critical_gain([1.0], [1, 3, 3, 1])
    assert cg.kcr == pytest.approx(8.0, rel=1e-12) and cg.wcr == pytest.approx(
        math.sqrt(3), rel=1e-12
    )
    assert routh_array([1, 3, 3, 1 + 8 * (1 - 1e-6)])[1] == 0
    assert routh_array([1, 3, 3, 1 + 8 * (1 + 1e-6)])[1] == 2


@pytest.mark.parametrize("delay,k_exact,p_exact", [(0, 2 / TS, 2 * TS), (1, 1 / TS, 6 * TS)])
def test_sampled_critical_gain_integrator_with_delay(delay, k_exact, p_exact):
    """ZOH integrator Ts/(z−1)·z^{−d}: z^d(z−1) + K·Ts = 0 has |z| = 1 at K = 2/Ts
    (z = −1, P = 2Ts) for d = 0 and K = 1/Ts (z = e^{±jπ/3}, P = 6Ts) for d = 1."""
    cg = sampled_critical_gain([1.0], [1.0, 0.0], TS, delay_samples=delay)
    assert cg.kcr == pytest.approx(k_exact, rel=1e-9)
    assert cg.pcr == pytest.approx(p_exact, rel=1e-9)


def test_sampled_critical_gain_approaches_continuous_for_short_ts():
    """1/(s+1)^3 at Ts = 1e-4: sampled Kcr, Pcr within 1e-3 of Routh's 8 and 2π/√3, and
    below the continuous value (ZOH phase lag)."""
    cg = sampled_critical_gain([1.0], [1, 3, 3, 1], 1e-4)
    assert cg.kcr == pytest.approx(8.0, rel=1e-3) and cg.kcr < 8.0
    assert cg.pcr == pytest.approx(2 * math.pi / math.sqrt(3), rel=1e-3)


def test_thesis_35_loop_no_continuous_but_finite_sampled_critical_gain():
    """Thesis 3.5 polynomial 3.5e-5 s² + 0.1622 s + 17.68 (+ Kp, or + 61111 Kp with its
    numerator): Routh shows no sign change for any Kp in 1e-6…1e9 and no finite critical
    gain; behind a 1 kHz ZOH with the Butterworth in the feedback the loop has a finite
    Kcr, where max|z| crosses 1, equal to python-control's smallest discrete gain margin
    (1e-6)."""
    den = np.array([3.5e-5, 0.1622, 17.68])
    for kp in np.geomspace(1e-6, 1e9, 61):
        assert routh_array(den + np.array([0, 0, kp]))[1] == 0
        assert routh_array(den + np.array([0, 0, 61111 * kp]))[1] == 0
    assert not continuous_critical_gain([61111.0], den).exists
    assert not continuous_critical_gain([1.0], den).exists
    bw = ButterworthLowpass()
    cg = sampled_critical_gain([61111.0], den, TS, bw)
    assert cg.exists and 0 < cg.pcr < 1
    loop = sampled_loop([61111.0], den, TS, bw)
    assert loop.spectral_radius(cg.kcr * (1 - 1e-6)) < 1 < loop.spectral_radius(cg.kcr * (1 + 1e-6))
    # all phase crossovers from python-control; the smallest gain margin is the first one
    gms, _, _, wpcs, _, _ = control.stability_margins(
        control.tf(loop.num, loop.den, TS), returnall=True
    )
    first = int(np.argmin(gms))
    assert cg.kcr == pytest.approx(gms[first], rel=1e-6)
    assert cg.wcr == pytest.approx(wpcs[first], rel=1e-6)
    # the filter is what makes the loop critical at low gain: without it Kcr is much larger
    assert sampled_critical_gain([61111.0], den, TS).kcr > 10 * cg.kcr


def test_ziegler_nichols_table():
    """Table 3.5.2: PID 0.6Kcr, 0.5Pcr, 0.125Pcr; PI 0.45Kcr, Pcr/1.2; P 0.5Kcr."""
    z = ziegler_nichols(2.0, 0.1)
    assert (z.kp, z.ti, z.td) == pytest.approx((1.2, 0.05, 0.0125), rel=1e-15)
    zi = ziegler_nichols(2.0, 0.1, "PI")
    assert (zi.kp, zi.ti, zi.td) == pytest.approx((0.9, 0.1 / 1.2, 0.0), rel=1e-15)
    assert ziegler_nichols(2.0, 0.1, "P").ti == math.inf
    assert z.pid(ts=TS).kp == pytest.approx(1.2)


# ------------------------------------------------------------------- reference values


def test_reference_rows_recompute_printed_formulas():
    """Spot checks of the recomputed column against hand arithmetic from the tables."""
    rows = {r.name: r for r in reference_rows()}
    assert rows["ch2 alpha = K1K2/(JR), K2 = 60e-3"].recomputed == pytest.approx(
        17e-3 * 60e-3 / (442e-6 * 3.2), rel=1e-12
    )
    a = 17e-3 * 100e-3 / (442e-6 * 3.2)
    assert rows["ch2 k2 = a2_hat - alpha(a1_hat - alpha)"].recomputed == pytest.approx(
        4 * a * a / 9
    )
    assert rows["ch2 g2 = (a1_hat - alpha)/beta"].thesis == pytest.approx(0.4 * 12.01, rel=1e-12)
    k2 = rows["ch3.8 K2 = k2 = a2_hat - alpha(a1_hat - alpha)"]
    assert k2.thesis == pytest.approx(3772 - 103.74**2 / 3, abs=0.01)  # the slip the note explains
    assert rows["ch3 Routh critical gain Kcr (continuous)"].recomputed == math.inf
    assert all(math.isfinite(r.recomputed) for n, r in rows.items() if "sampled Kcr" in n)


# --------------------------------------------------------------- numpy vs CasADi maps


def _models():
    ff = FrictionFeedforward(0.05, law="sign")
    return {
        "pid_backward_bc": (PID(kp=2, ti=0.05, td=0.01, n=10, u_min=-1, u_max=1), 2),
        "pid_tustin_clamp_meas": (
            PID(
                kp=2,
                ti=0.05,
                td=0.01,
                tf=0.002,
                u_min=-1,
                u_max=1,
                method="tustin",
                derivative_on="measurement",
                anti_windup="clamping",
            ),
            2,
        ),
        "pid_p_only": (PID(kp=0.5, u_min=-0.3, u_max=0.3), 2),
        "butterworth": (ButterworthLowpass(), 1),
        "dead_zone": (DeadZone(width=0.2), 1),
        "dead_zone_smooth": (DeadZone(width=0.2, smooth=True, eps=1e-2), 1),
        "saturation": (Saturation(-0.5, 0.5), 1),
        "saturation_smooth": (Saturation(-0.5, 0.5, smooth=True, eps=1e-2), 1),
        "luenberger": (LuenbergerObserver.design(ALPHA_1DOF, BETA_1DOF, [-100, -120]), 2),
        "observer_ctrl_ff_sat": (
            ObserverController.thesis_design(
                ALPHA_1DOF, BETA_1DOF, friction=ff, u_min=-0.5, u_max=0.5
            ),
            2,
        ),
        "observer_ctrl_error_smooth_ff": (
            ObserverController.thesis_design(
                ALPHA_1DOF,
                BETA_1DOF,
                error_coordinates=True,
                friction=FrictionFeedforward(0.05, width=0.5),
            ),
            2,
        ),
    }


@pytest.mark.parametrize("name", list(_models()))
def test_step_maps_numpy_equals_casadi(name):
    """Every step map: numpy iteration == compiled CasADi SX function over 300 seeded
    random samples, states and outputs to 1e-12 (relative to their scale)."""
    model, n_in = _models()[name]
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    inputs = [rng.uniform(-1, 1, 300) for _ in range(n_in)]
    dx, dy, scale = _numpy_vs_casadi(model, inputs)
    assert dx <= 1e-12 * scale and dy <= 1e-12 * scale


def test_cascade_numpy_equals_casadi():
    """Cascade controller (dead zone, PID, saturation, 2 × (Butterworth + PID)): numpy ==
    CasADi over 300 seeded samples to 1e-12 relative."""
    cc = CascadeController()
    rng = np.random.default_rng(12)
    n = 300
    th_ref = rng.uniform(-1, 1, n)
    th = rng.uniform(-1, 1, n)
    om = rng.uniform(-5, 5, (n, 2))
    dx, dy, scale = _numpy_vs_casadi(cc, [th_ref, th, om], input_sizes=[1, 1, 2])
    assert dx <= 1e-12 * scale and dy <= 1e-12 * scale


def test_sensors_numpy_equals_casadi():
    """Sensor maps with noise as an explicit input: numpy == CasADi to 1e-12."""
    rng = np.random.default_rng(13)
    th, n = ca.SX.sym("th"), ca.SX.sym("n")
    pot, tach, enc = Potentiometer(), Tachogenerator(), IncrementalEncoder()
    fs = {
        "pot": (ca.Function("p", [th, n], [pot.measure(th, n)]), pot.measure),
        "tach": (ca.Function("t", [th, n], [tach.measure(th, n)]), tach.measure),
        "enc": (ca.Function("e", [th, n], [enc.measure(th) + 0 * n]), lambda a, b: enc.measure(a)),
    }
    for x, noise in zip(rng.uniform(0, 1.5, 300), rng.normal(0, 0.01, 300), strict=True):
        for f_ca, f_np in fs.values():
            assert abs(float(f_ca(x, noise)) - f_np(x, noise)) < 1e-12


# ------------------------------------------------------------------- bad parameters


@pytest.mark.parametrize(
    "make,value",
    [
        (lambda: PID(kp=-1.0), "-1.0"),
        (lambda: PID(kp=1.0, ts=0.0), "0.0"),
        (lambda: PID(kp=1.0, ts=-1e-3), "-0.001"),
        (lambda: PID(kp=1.0, ti=-0.5), "-0.5"),
        (lambda: PID(kp=1.0, td=-0.01), "-0.01"),
        (lambda: PID(kp=1.0, u_min=2.0, u_max=1.0), "2.0"),
        (lambda: PID(kp=1.0, method="euler"), "euler"),
        (lambda: PID(kp=1.0, td=0.01, method="tustin"), "0.01"),
        (lambda: PID(kp=1.0, ti=0.1, tt=1e-4), "0.0001"),
        (lambda: ButterworthLowpass(fc=500.0), "500.0"),
        (lambda: ButterworthLowpass(fc=600.0, fs=1000.0), "600.0"),
        (lambda: ButterworthLowpass(order=0), "0"),
        (lambda: ButterworthLowpass(fs=-1.0), "-1.0"),
        (lambda: DeadZone(width=-0.1), "-0.1"),
        (lambda: Saturation(1.0, -1.0), "1.0"),
        (lambda: Tachogenerator(gain=-0.2), "-0.2"),
        (lambda: Potentiometer(noise_sigma=-1e-3), "-0.001"),
        (lambda: IncrementalEncoder(lines=0), "0"),
        (lambda: FrictionFeedforward(-0.1), "-0.1"),
        (lambda: LuenbergerObserver(1.0, 2.0, (1.0, 1.0), ts=0.0), "0.0"),
        (lambda: ObserverController(1.0, 0.0, (1.0, 1.0), (1.0, 1.0)), "0.0"),
        (lambda: sampled_critical_gain([1.0], [1.0, 1.0], -1e-3), "-0.001"),
        (lambda: ziegler_nichols(-1.0, 0.1), "-1.0"),
    ],
)
def test_bad_parameters_raise_parameter_error_naming_value(make, value):
    """Invalid parameters raise ParameterError whose message contains the bad value."""
    with pytest.raises(ParameterError) as info:
        make()
    assert value in str(info.value)


def test_parameter_override_rejects_unknown_name():
    """p with an unknown name names the known ones."""
    with pytest.raises(KeyError, match="kp"):
        PID(kp=1.0).step(PID(kp=1.0).init_state(), 0.0, 0.0, p={"kd": 1.0})
    with pytest.raises(ParameterError, match="7"):
        PID(kp=1.0).step(PID(kp=1.0).init_state(), 0.0, 0.0, p=np.zeros(3))


def test_zoh_rejects_bad_sample_time():
    """zoh names a non-positive Ts."""
    with pytest.raises(ParameterError, match=r"-0\.5"):
        zoh(np.eye(2), np.ones(2), -0.5)
    assert np.allclose(zoh(np.zeros((1, 1)), [1.0], 0.1)[1], 0.1)


def test_step_maps_accept_mx_symbols():
    """The same step code builds MX graphs: MX function == numpy step to 1e-12."""
    models = [
        (PID(kp=2, ti=0.05, td=0.01, n=10, u_min=-1, u_max=1, anti_windup="clamping"), 2),
        (ButterworthLowpass(), 1),
        (
            ObserverController.thesis_design(
                ALPHA_1DOF, BETA_1DOF, friction=FrictionFeedforward(0.05)
            ),
            2,
        ),
    ]
    rng = np.random.default_rng(14)
    for model, n_in in models:
        x = ca.MX.sym("x", model.n_states)
        us = [ca.MX.sym(f"u{i}") for i in range(n_in)]
        xn, y = model.step(x, *us)
        f = ca.Function("f", [x, *us], [xn, y])
        xv = model.init_state() + rng.uniform(-1, 1, model.n_states)
        uv = rng.uniform(-1, 1, n_in)
        xn_np, y_np = model.step(xv, *uv)
        xc, yc = f(xv, *uv)
        assert np.max(np.abs(np.asarray(xc).ravel() - xn_np)) < 1e-12 * max(
            1, np.max(np.abs(xn_np))
        )
        assert abs(float(yc) - float(y_np)) < 1e-12 * max(1, abs(float(y_np)))


def test_cascade_default_velocity_gains_follow_sampled_zn():
    """The cascade's default velocity PID (rounded) == ZN from the sampled critical gain
    of the recomputed thesis-3.5 loop with the Butterworth, to 1 %."""
    from wristdyn.control.tuning import motor_velocity_tf

    num, den = motor_velocity_tf(27.5e-3, 27.3e-3, 1.62e-5, 0.45, 1e-3, 1e-4)
    cg = sampled_critical_gain(num, den, TS, ButterworthLowpass())
    zn = ziegler_nichols(cg.kcr, cg.pcr)
    v = CascadeController().velocity[0]
    assert (v.kp, v.ti, v.td) == pytest.approx((zn.kp, zn.ti, zn.td), rel=1e-2)
