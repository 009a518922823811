"""Tests of the DC gearmotor model (wristdyn.drive): catalogue, laws, power, spread.

Every test compares two independent computations at a stated tolerance.
"""

from __future__ import annotations

import dataclasses
from decimal import Decimal
from typing import Any

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.stats import truncnorm

from wristdyn import units
from wristdyn.drive import (
    FEEDBACK_MS150,
    FEEDBACK_MS150_MOTOR,
    MS150_DISC_INERTIA,
    PITTMAN_14X02_12V,
    PITTMAN_GM14602D261,
    PITTMAN_GM14602D261_75,
    PITTMAN_LOCOG_6X12,
    DCMotor,
    Gearbox,
    GearMotor,
    calibrated_pair,
    feedback_ms150_motor,
    locog_6x12_gearmotor,
    random_spread,
    scaled_motor,
)
from wristdyn.drive import catalogue as cat
from wristdyn.exceptions import ParameterError, UnknownNameError
from wristdyn.params import describe

W12 = cat.PITTMAN_14X02_12V_ROWS
W24 = cat.PITTMAN_14X02_24V_ROWS
M14 = cat.PITTMAN_14X02_MOTOR_ROWS
G14 = cat.PITTMAN_GEARBOX_ROWS
L6 = cat.PITTMAN_LOCOG_6X12_ROWS

LOCOG_19 = locog_6x12_gearmotor(19.0, 0.8, source="test: arbitrary gearhead")
GEARMOTORS = {
    "GM14602D261": PITTMAN_GM14602D261,
    "GM14602D261_75": PITTMAN_GM14602D261_75,
    "LOCOG_19": LOCOG_19,
    "MS150": FEEDBACK_MS150,
}


def motor_from_24v_winding() -> DCMotor:
    """The 14X02 with the 24 V winding lines (for the motor-level cross-checks)."""
    return DCMotor(
        name="14X02 24 V",
        Kt=W24["Kt"].si,
        Ke=W24["Ke"].si,
        R=W24["R"].si,
        L=W24["L"].si,
        J_rotor=M14["inertia"].si,
        coulomb=M14["friction"].si,
        viscous=M14["viscous"].si,
        rated_voltage=W24["voltage"].si,
    )


# --- catalogue conversions ------------------------------------------------------------


def test_units_against_definitions() -> None:
    # independent: 1 ozf = 0.028349523125 kg x 9.80665 m/s² (NIST), 1 in = 25.4 mm,
    # 1 krpm = 1000 x 2π/60 rad/s; tolerance 1e-12 relative (floating point).
    oz_in = 0.028349523125 * 9.80665 * 0.0254
    assert units.ozin2nm(1.0) == pytest.approx(oz_in, rel=1e-12)
    assert units.ozin_per_a2nm_per_a(3.0) == pytest.approx(3 * oz_in, rel=1e-12)
    assert units.ozin_per_sqrtw2nm_per_sqrtw(2.0) == pytest.approx(2 * oz_in, rel=1e-12)
    assert units.v_per_krpm2vs(1.0) == pytest.approx(60.0 / (2000.0 * np.pi), rel=1e-12)
    assert units.mh2h(0.63) == pytest.approx(0.63e-3, rel=1e-12)
    assert units.ms2s(1.47) == pytest.approx(1.47e-3, rel=1e-12)
    assert units.mm2m(34.87) == pytest.approx(0.03487, rel=1e-12)
    assert units.percent2fraction(66.0) == pytest.approx(0.66, rel=1e-12)


@pytest.mark.parametrize(
    "row", [r for r in cat.ALL_ROWS if r.printed_si], ids=lambda r: f"{r.catalogue}-{r.line}"
)
def test_conversion_matches_printed_si_column(row: cat.CatalogueRow) -> None:
    # tolerance: one unit of the last digit of the printed SI value (the catalogue
    # truncates as well as rounds: line 17 prints 62.1 rpm = 6.50 rad/s as "6") plus half a
    # unit of the last digit of the catalogue-unit value. For 3-digit values that is
    # 0.3-1 %, tighter than the 1.5 % the brief allows.
    tol = 2 * cat.printed_precision(row.printed_si or "") + cat.printed_precision(row.printed)
    printed = float(row.printed_si or "nan")
    assert row.si == pytest.approx(printed, rel=tol), row.cite


def test_printed_precision() -> None:
    # independent: half a unit of the last digit by hand
    assert cat.printed_precision("27.5e-3") == pytest.approx(0.05e-3 / 27.5e-3, rel=1e-12)
    assert cat.printed_precision("4087") == pytest.approx(0.5 / 4087, rel=1e-12)
    assert cat.printed_precision(".76") == pytest.approx(0.005 / 0.76, rel=1e-12)
    assert float(Decimal("2.3e-3")) == 2.3e-3


def test_thesis_tables_against_catalogue() -> None:
    t3 = cat.THESIS_TABLE_3_5_1
    t5 = cat.THESIS_TABLE_5_3_1
    # agreeing values, to printed precision (2 digits of the thesis + catalogue rounding)
    for thesis, row in ((t3["Kt"], W12["Kt"]), (t3["J"], M14["inertia"]), (t3["R"], W12["R"])):
        tol = cat.printed_precision(thesis.printed) + cat.printed_precision(row.printed)
        assert thesis.si == pytest.approx(row.si, rel=tol)
    for thesis, row in ((t5["J"], L6["inertia"]), (t5["b"], L6["viscous"])):
        tol = cat.printed_precision(thesis.printed) + cat.printed_precision(row.printed)
        assert thesis.si == pytest.approx(row.si, rel=tol)
    # the recorded discrepancies of table 3.5.1: Ke 27.3e-3 vs 2.88 V/krpm (0.7 %, beyond
    # both printed precisions, 0.35 %), L 5.5e-3 vs 0.63 mH (8.7x)
    tol_ke = cat.printed_precision("27.3e-3") + cat.printed_precision(W12["Ke"].printed)
    assert abs(t3["Ke"].si / W12["Ke"].si - 1) > tol_ke
    assert t3["L"].si / W12["L"].si == pytest.approx(8.73, rel=0.01)
    # the data set uses the catalogue
    assert PITTMAN_14X02_12V.Ke == W12["Ke"].si
    assert PITTMAN_14X02_12V.L == W12["L"].si


def test_every_data_set_field_has_unit_and_source() -> None:
    for obj in (*GEARMOTORS.values(), PITTMAN_LOCOG_6X12, FEEDBACK_MS150_MOTOR):
        infos = describe(obj)
        assert infos
        for f in infos:
            assert f.unit and f.source, f
    # the physical fields of the catalogue data sets cite a line, the thesis or an assumption
    for obj in (PITTMAN_GM14602D261, PITTMAN_LOCOG_6X12, FEEDBACK_MS150):
        for f in describe(obj):
            if isinstance(f.value, float):
                assert any(k in f.source for k in ("line", "thesis", "assumption")), f


# --- no-load speed and stall torque against the catalogue ---------------------------------


def test_no_load_speed_against_catalogue() -> None:
    # 3 % (the brief). Model: steady state of the circuit and rotor with the winding lines;
    # catalogue: the printed no-load speeds.
    u = PITTMAN_14X02_12V.rated_voltage
    assert PITTMAN_14X02_12V.no_load_speed(u) == pytest.approx(M14["no_load_speed"].si, rel=0.03)
    # the 24 V winding reaches the same line-21 speed (4087 rpm is winding-independent)
    m24 = motor_from_24v_winding()
    assert m24.no_load_speed(24.0) == pytest.approx(M14["no_load_speed"].si, rel=0.03)
    # no-load current, line 38
    assert PITTMAN_14X02_12V.no_load_current(u) == pytest.approx(W12["no_load_current"].si, 0.03)
    # gearmotor at the output: line 17, GM14902 (14X02 motor), 65.5:1 column
    out = PITTMAN_GM14602D261.no_load_speed(u)
    assert out == pytest.approx(G14["no_load_speed_14X02@65.5"].si, rel=0.03)
    # and the other ratio columns: the catalogue speeds are the motor speed over N
    for n in ("5.9", "19.7"):
        speed = PITTMAN_14X02_12V.no_load_speed(u) / float(n)
        assert speed == pytest.approx(G14[f"no_load_speed_14X02@{n}"].si, rel=0.03)
    # the thesis text's 75:1 misses line 17 by 12 % (why 65.5:1 is the default)
    off = PITTMAN_GM14602D261_75.no_load_speed(u) / G14["no_load_speed_14X02@65.5"].si - 1
    assert off == pytest.approx(-0.12, abs=0.01)
    # LO-COG 6X12 at the 12 V assumed reference voltage: line 4 (8260 rpm)
    assert PITTMAN_LOCOG_6X12.no_load_speed(12.0) == pytest.approx(L6["no_load_speed"].si, 0.03)
    # a gearhead divides it by its ratio
    assert LOCOG_19.no_load_speed(12.0) == pytest.approx(L6["no_load_speed"].si / 19.0, 0.03)


def test_stall_torque_against_catalogue() -> None:
    # 3 % (the brief). The catalogue's "peak torque (stall)" is theoretical, T_PK = K_T I_P.
    m = PITTMAN_14X02_12V
    u = m.rated_voltage
    # Line 19 prints 107 oz-in (0.756 N m), inconsistent with the 12 V winding by 3.9 %:
    # K_T I_P = 3.90 oz-in/A x 26.4 A = 103 oz-in (lines 34, 39), K_T E/R = 104 oz-in.
    # Line 19 is the 24 V winding's value (7.80 x 13.9 = 108 oz-in), like the other
    # motor-level lines (see test_motor_level_lines_belong_to_24v_winding). The 12 V model
    # is tested against K_T I_P of its own winding lines:
    kt_ip = W12["Kt"].si * W12["peak_current"].si
    assert abs(M14["peak_torque"].si / kt_ip - 1) > 0.03  # the inconsistency, documented
    assert m.peak_torque(u) == pytest.approx(kt_ip, rel=0.03)
    assert motor_from_24v_winding().peak_torque(24.0) == pytest.approx(
        M14["peak_torque"].si, rel=0.03
    )
    # gearmotor at the output: η N (T_PK - T_F) from the catalogue lines 4, 34, 39, 22
    eta = G14["efficiency@65.5"].si
    expected = eta * 65.5 * (kt_ip - M14["friction"].si)
    assert PITTMAN_GM14602D261.stall_torque(u) == pytest.approx(expected, rel=0.03)
    # LO-COG 6X12: line 2 prints 2.70 oz-in (19.07e-3 N m) but Kt u/R at 12 V is 20.1e-3
    # (+5.5 %): inconsistent with table 5.3.1 at the voltage that reproduces line 4. The
    # consistent catalogue value is line 14: T_PK = K_M² u / K_T (K_M = K_T/√R).
    lc = PITTMAN_LOCOG_6X12
    assert abs(lc.peak_torque(12.0) / L6["peak_torque"].si - 1) > 0.03  # documented
    km = L6["motor_constant"].si
    assert lc.peak_torque(12.0) == pytest.approx(km**2 * 12.0 / lc.Kt, rel=0.03)


def test_stall_torque_is_the_limit_of_the_output_torque() -> None:
    # second computation: the torque law at ω → 0 in the direction of u with i = u/R;
    # tolerance 1e-9 relative (the viscous term at ω = ±1e-12 rad/s).
    for gm in GEARMOTORS.values():
        for u in (-7.0, 3.0, 12.0):
            i = u / gm.motor.R
            limit = gm.output_torque(i, np.sign(u) * 1e-12)
            assert gm.stall_torque(u) == pytest.approx(limit, rel=1e-9)


def test_motor_level_lines_belong_to_24v_winding() -> None:
    # lines 20, 24, 25, 27 are reproduced by the 24 V winding to 1 % and missed by the 12 V
    # winding by 2-4.8 % (more than 1.5 % and more than twice the 24 V error each): why the
    # 12 V data set takes only the winding-independent motor lines
    m24, m12 = motor_from_24v_winding(), PITTMAN_14X02_12V

    def derived(m: DCMotor) -> dict[str, float]:
        return {
            "motor_constant": m.motor_constant,
            "tau_e": m.electrical_time_constant,
            "tau_m": m.mechanical_time_constant,
            "damping_zero_impedance": m.Kt * m.Ke / m.R + m.viscous,
        }

    err24 = {k: v / M14[k].si - 1 for k, v in derived(m24).items()}
    err12 = {k: v / M14[k].si - 1 for k, v in derived(m12).items()}
    for key in err24:
        assert abs(err24[key]) < 0.01, key
        assert abs(err12[key]) > max(0.015, 2 * abs(err24[key])), key


def test_locog_table_5_3_1_reproduces_appendix_iv() -> None:
    # table 5.3.1's Kt, R, L against the appendix-IV lines derived from them; 3 %
    m = PITTMAN_LOCOG_6X12
    assert m.electrical_time_constant == pytest.approx(L6["tau_e"].si, rel=0.03)
    assert m.mechanical_time_constant == pytest.approx(L6["tau_m"].si, rel=0.03)
    assert m.motor_constant == pytest.approx(L6["motor_constant"].si, rel=0.03)
    kd = m.Kt * m.Ke / m.R + m.viscous
    assert kd == pytest.approx(L6["damping_zero_impedance"].si, rel=0.03)


def test_ms150_reproduces_thesis_alpha_beta() -> None:
    # thesis eq. 28 prints α = -1.2 (magnitude), β = 12.01 with J_T = 442e-6. Model: CasADi
    # derivatives of dω/dt = τ_out(i_qs(u, ω), ω)/J_T. Tolerance: printed precision
    # (1.2 → 4.2 %, 12.01 → 0.05 %) plus 0.2 % for the rounding of table 2.2.2.
    gm = FEEDBACK_MS150
    j_t = gm.reflected_inertia + MS150_DISC_INERTIA
    assert j_t == pytest.approx(442e-6, rel=1e-12)
    u, w = ca.SX.sym("u"), ca.SX.sym("w")
    acc = gm.output_torque(gm.quasi_static_current(u, w), w) / j_t
    jac = ca.Function("plant_jacobian", [u, w], [ca.jacobian(acc, ca.vertcat(u, w))])
    beta, minus_alpha = np.asarray(jac(1.0, 1.0)).ravel()
    assert beta == pytest.approx(12.01, rel=0.0005 + 0.002)
    assert -minus_alpha == pytest.approx(1.2, rel=0.042 + 0.002)
    # with K2 = 60e-3 (as eq. 28 is written) |α| would be 0.721, not the printed 1.2
    k2 = GearMotor(feedback_ms150_motor("K2"), gm.gearbox, gm.voltage_limit)
    alpha_k2 = k2.motor.Kt * k2.motor.Ke / (k2.motor.R * j_t)
    assert alpha_k2 == pytest.approx(0.721, rel=0.001)


# --- dynamics: steady state, quasi-static current ----------------------------------------------


def simulate(
    gm: GearMotor, u: float, t_end: float, j_load: float = 0.0, n: int = 400
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate the drive from rest at constant voltage u [V] with scipy (Radau)."""
    j = gm.reflected_inertia + j_load
    t_eval = np.linspace(0.0, t_end, n)
    if gm.quasi_static:

        def rhs0(_t: float, x: np.ndarray) -> list[float]:
            i = gm.quasi_static_current(u, x[0])
            return [gm.output_torque(i, x[0]) / j]

        sol = solve_ivp(rhs0, (0, t_end), [0.0], "Radau", t_eval, rtol=1e-10, atol=1e-12)
        w = sol.y[0]
        return sol.t, gm.quasi_static_current(u, w), w

    def rhs(_t: float, x: np.ndarray) -> list[float]:
        i, w = x
        return [gm.current_derivative(u, i, w), gm.output_torque(i, w) / j]

    sol = solve_ivp(rhs, (0, t_end), [0.0, 0.0], "Radau", t_eval, rtol=1e-10, atol=1e-12)
    assert sol.success
    return sol.t, sol.y[0], sol.y[1]


def spin_up_time(gm: GearMotor, j_load: float = 0.0) -> float:
    """Mechanical time constant of the unloaded drive [s]: (J_refl + J_load) R/(η N² Kt Ke)."""
    m = gm.motor
    j = gm.reflected_inertia + j_load
    return j * m.R / (gm.gearbox.efficiency * gm.ratio**2 * m.Kt * m.Ke)


@pytest.mark.parametrize("name", list(GEARMOTORS))
@pytest.mark.parametrize("u", [8.0, -5.0])
def test_ode_steady_state_equals_no_load_speed(name: str, u: float) -> None:
    # integrate 30 spin-up time constants (residual e^-30); tolerance 1e-6 relative
    gm = GEARMOTORS[name]
    j_load = MS150_DISC_INERTIA if name == "MS150" else 0.0
    t_end = 30 * spin_up_time(gm, j_load) + 30 * gm.motor.electrical_time_constant
    _t, i, w = simulate(gm, u, t_end, j_load)
    assert w[-1] == pytest.approx(gm.no_load_speed(u), rel=1e-6)
    assert i[-1] == pytest.approx(gm.no_load_current(u), rel=1e-6)


def test_current_settles_with_time_constant_l_over_r() -> None:
    # rotor held at a fixed speed: i(t) = i_qs (1 - exp(-t R/L)) in closed form; scipy vs
    # closed form to 1e-8 relative of i_qs, and i(20 L/R) = quasi-static current.
    gm = PITTMAN_GM14602D261
    u, w = 6.0, 0.5 * gm.no_load_speed(6.0)
    tau_e = gm.motor.L / gm.motor.R
    i_qs = gm.quasi_static_current(u, w)
    t = np.linspace(0, 20 * tau_e, 50)
    sol = solve_ivp(
        lambda _t, x: [gm.current_derivative(u, x[0], w)],
        (0, t[-1]),
        [0.0],
        "Radau",
        t,
        rtol=1e-11,
        atol=1e-13,
    )
    assert np.allclose(sol.y[0], i_qs * (1 - np.exp(-t / tau_e)), rtol=0, atol=1e-8 * abs(i_qs))
    assert sol.y[0][-1] == pytest.approx(i_qs, rel=1e-8)


def test_quasi_static_current_equals_dynamic_current_after_transient() -> None:
    # the L > 0 and L = 0 drives from rest at 6 V. During the first τ_E the currents
    # differ by O(u/R) (L = 0 jumps to u/R); after 10 τ_E the difference is bounded by the
    # first-order singular-perturbation estimate 2 (τ_E/τ_M') u/R (factor 2: the current
    # lag and the speed lag it causes), and at the end it is below 1e-9 A.
    gm = PITTMAN_GM14602D261
    m0 = dataclasses.replace(PITTMAN_14X02_12V, L=0.0)
    gm0 = GearMotor(m0, gm.gearbox, gm.voltage_limit)
    u = 6.0
    tau_e, tau_m = gm.motor.electrical_time_constant, spin_up_time(gm)
    t_end = 30 * tau_m
    t1, i1, _w1 = simulate(gm, u, t_end, n=3000)
    t0, i0, _w0 = simulate(gm0, u, t_end, n=3000)
    assert np.array_equal(t0, t1)
    diff = np.abs(i1 - i0)
    assert diff[1] > 0.3 * u / gm.motor.R  # t = 0.16 τ_E: transient present
    after = t1 >= 10 * tau_e
    assert np.max(diff[after]) <= 2 * tau_e / tau_m * u / gm.motor.R
    assert diff[-1] < 1e-9


# --- power balance -----------------------------------------------------------------------------


def random_states(gm: GearMotor, rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    w_nl = gm.no_load_speed(gm.voltage_limit)
    u = rng.uniform(-1.2, 1.2, n) * gm.voltage_limit
    w = rng.uniform(-2.0, 2.0, n) * w_nl
    w[: n // 10] = 0.0  # at rest, exactly
    if gm.quasi_static:
        i = gm.quasi_static_current(u, w)
    else:
        i = rng.uniform(-1.0, 1.0, n) * gm.voltage_limit / gm.motor.R
    return u, i, w


@pytest.mark.parametrize("name", list(GEARMOTORS))
@pytest.mark.parametrize("smooth", [False, True])
def test_power_terms_balance(name: str, smooth: bool) -> None:
    # residual ≤ 1e-12 x (sum of |terms|) at 2000 seeded random states, a third of which
    # are back-driven (the load turns the gearbox against the motor torque)
    gm = GEARMOTORS[name]
    rng = np.random.default_rng(20240607)
    u, i, w = random_states(gm, rng, 2000)
    eps = 0.05
    p = gm.power_terms(u, i, w, smooth=smooth, eps=eps)
    assert np.all(np.abs(p.residual()) <= 1e-12 * p.scale())
    # dissipative terms never negative
    assert np.all(p.copper >= 0) and np.all(p.motor_friction >= 0) and np.all(p.gearbox >= 0)
    # independent: the magnetic term is L i di/dt from the armature equation
    if not gm.quasi_static:
        didt = gm.current_derivative(u, i, w)
        assert np.allclose(p.magnetic, gm.motor.L * i * didt, rtol=1e-12, atol=1e-12 * p.scale())
    else:
        assert np.all(np.abs(p.magnetic) <= 1e-12 * p.scale())
    # independent check of the gearbox law with the exact sign, by power direction:
    # driving, P_out = η P_in; back-driven, the motor receives η_b of the load's power
    if not smooth:
        t = gm.torques(i, w)
        p_in = t.gear_input * gm.rotor_speed(w)
        driving, back = p_in > 0, p_in < 0
        assert back.sum() > 200 and driving.sum() > 200
        eta, eta_b = gm.gearbox.efficiency, gm.gearbox.eta_back
        assert np.allclose(p.mechanical[driving], eta * p_in[driving], rtol=1e-12, atol=0)
        assert np.allclose(-p_in[back], eta_b * -p.mechanical[back], rtol=1e-12, atol=0)
        rest = w == 0
        assert np.allclose(t.output[rest], gm.ratio * gm.motor.Kt * i[rest], rtol=1e-14)


def test_power_terms_with_distinct_backdrive_efficiency() -> None:
    # η = 0.7, η_b = 0.4: same two checks as above, tolerance 1e-12
    box = Gearbox(ratio=30.0, efficiency=0.7, backdrive_efficiency=0.4, name="test")
    gm = GearMotor(PITTMAN_14X02_12V, box, 12.0)
    rng = np.random.default_rng(7)
    u, i, w = random_states(gm, rng, 1000)
    p = gm.power_terms(u, i, w)
    assert np.all(np.abs(p.residual()) <= 1e-12 * p.scale())
    t = gm.torques(i, w)
    p_in = t.gear_input * gm.rotor_speed(w)
    back = p_in < 0
    assert np.allclose(-p_in[back], 0.4 * -p.mechanical[back], rtol=1e-12, atol=0)
    assert np.allclose(p.mechanical[p_in > 0], 0.7 * p_in[p_in > 0], rtol=1e-12, atol=0)


# --- numpy vs CasADi ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(GEARMOTORS))
@pytest.mark.parametrize("sym", [ca.SX, ca.MX])
def test_numpy_and_casadi_agree(name: str, sym: Any) -> None:
    # the same law code on numpy arrays and on CasADi symbols; 1e-12 relative
    gm = GEARMOTORS[name]
    u, i, w = sym.sym("u"), sym.sym("i"), sym.sym("w")

    def laws(u: Any, i: Any, w: Any) -> list[Any]:
        out = [
            gm.saturate(u),
            gm.saturate(u, smooth=True, eps=0.2),
            gm.quasi_static_current(u, w),
            gm.output_torque(i, w),
            gm.output_torque(i, w, smooth=True, eps=0.01),
        ]
        if not gm.quasi_static:
            out.append(gm.current_derivative(u, i, w))
        p = gm.power_terms(u, i, w, smooth=True, eps=0.01)
        out += [p.electrical, p.copper, p.magnetic, p.conversion, p.motor_friction]
        out += [p.gearbox, p.mechanical]
        return out

    f = ca.Function("laws", [u, i, w], laws(u, i, w)).map(200)
    rng = np.random.default_rng(3)
    uu, ii, ww = random_states(gm, rng, 200)
    ref = laws(uu, ii, ww)
    got = f(uu[None, :], ii[None, :], ww[None, :])
    for k, (a, b) in enumerate(zip(ref, got, strict=True)):
        b = np.asarray(b).ravel()
        scale = np.max(np.abs(a)) + 1e-300
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12 * scale), k


# --- saturation, smooth forms ------------------------------------------------------------------


def test_voltage_saturation() -> None:
    gm = PITTMAN_GM14602D261
    lim = gm.voltage_limit
    u = np.linspace(-3 * lim, 3 * lim, 2001)
    exact = gm.saturate(u)
    # independent: numpy clip; exact to the bit
    assert np.array_equal(exact, np.clip(u, -lim, lim))
    eps = 0.1
    smooth = gm.saturate(u, smooth=True, eps=eps)
    assert np.all(np.abs(smooth) < lim)
    assert np.all(np.diff(smooth) > 0)
    assert np.allclose(smooth, -gm.saturate(-u, smooth=True, eps=eps), rtol=0, atol=1e-13)
    assert np.max(np.abs(smooth - exact)) <= eps / 2 + 1e-12  # worst case at the corner
    assert gm.saturate(0.0, smooth=True, eps=eps) == 0.0
    assert float(gm.saturate(3.0)) == 3.0


def test_smooth_forms_agree_with_exact_away_from_rest() -> None:
    # tanh(ω/eps) = sgn(ω) to 2e-9 for |ω| >= 10 eps: torques agree to 2e-9 x N T_c
    gm = PITTMAN_GM14602D261
    eps = 1e-3
    w = np.concatenate([np.linspace(-3, -10 * eps, 50), np.linspace(10 * eps, 3, 50)])
    i = np.linspace(-5, 5, 100)
    a = gm.output_torque(i, w)
    b = gm.output_torque(i, w, smooth=True, eps=eps)
    assert np.allclose(a, b, rtol=0, atol=2e-9 * gm.ratio * (gm.motor.Kt * 5 + gm.motor.coulomb))


# --- parameter errors --------------------------------------------------------------------------


def test_bad_parameters_raise_parameter_error_naming_the_value() -> None:
    base = dict(
        name="m",
        Kt=0.02,
        Ke=0.02,
        R=1.0,
        L=1e-3,
        J_rotor=1e-5,
        coulomb=1e-3,
        viscous=1e-6,
        rated_voltage=12.0,
    )
    for key, bad in [
        ("R", -0.45),
        ("R", 0.0),
        ("Kt", 0.0),
        ("Ke", -1.0),
        ("J_rotor", 0.0),
        ("L", -1e-3),
        ("coulomb", -1e-3),
        ("viscous", -1.0),
        ("rated_voltage", float("nan")),
    ]:
        with pytest.raises(ParameterError, match=rf"{key}.*{bad!r}"):
            DCMotor(**{**base, key: bad})  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match=r"efficiency.*1\.2"):
        Gearbox(ratio=10.0, efficiency=1.2)
    with pytest.raises(ParameterError, match=r"efficiency.*0\.0"):
        Gearbox(ratio=10.0, efficiency=0.0)
    with pytest.raises(ParameterError, match=r"backdrive_efficiency.*1\.5"):
        Gearbox(ratio=10.0, efficiency=0.5, backdrive_efficiency=1.5)
    with pytest.raises(ParameterError, match=r"ratio.*-3"):
        Gearbox(ratio=-3.0, efficiency=0.5)
    with pytest.raises(ParameterError, match=r"voltage_limit.*-1"):
        GearMotor(PITTMAN_14X02_12V, Gearbox(ratio=10.0, efficiency=0.5), -1.0)
    with pytest.raises(ParameterError, match=r"\[4, 107\].*200"):
        locog_6x12_gearmotor(200.0, 0.8)
    with pytest.raises(ParameterError, match="L = 0"):
        FEEDBACK_MS150.current_derivative(1.0, 0.0, 0.0)
    with pytest.raises(ParameterError, match="eps"):
        PITTMAN_GM14602D261.saturate(1.0, smooth=True, eps=0.0)
    with pytest.raises(UnknownNameError, match="effective, K2"):
        feedback_ms150_motor("nominal")
    with pytest.raises(UnknownNameError, match="valid: K, Kt"):
        random_spread(PITTMAN_14X02_12V, 2, {"Kq": 0.1}, seed=1)
    with pytest.raises(ParameterError, match=r"sigma\['R'\].*0\.5"):
        random_spread(PITTMAN_14X02_12V, 2, {"R": 0.5}, seed=1)


# --- per-motor spread --------------------------------------------------------------------------


def test_calibrated_pair_reproduces_thesis_differences() -> None:
    # model: steady states of the two motors' ODEs (scipy) at 0, 1, ..., 10 V; thesis 3.3:
    # mean current difference 0.0296 A, mean output-speed difference 3.8 rpm; 5 %.
    pair = calibrated_pair(PITTMAN_GM14602D261)
    a, b = pair.motors
    di, dw = [], []
    for u in pair.voltages:
        if u == 0.0:
            di.append(0.0)
            dw.append(0.0)
            continue
        t_end = 25 * max(spin_up_time(a), spin_up_time(b))
        _ta, ia, wa = simulate(a, u, t_end, n=2)
        _tb, ib, wb = simulate(b, u, t_end, n=2)
        di.append(abs(ia[-1] - ib[-1]))
        dw.append(abs(wa[-1] - wb[-1]))
    assert np.mean(di) == pytest.approx(0.0296, rel=0.05)
    assert units.rads2rpm(float(np.mean(dw))) == pytest.approx(3.8, rel=0.05)
    # the offsets are opposite and centred on the nominal motor
    k1, k2 = a.motor.Kt / PITTMAN_14X02_12V.Kt, b.motor.Kt / PITTMAN_14X02_12V.Kt
    assert k1 - k2 == pytest.approx(pair.offsets["delta_K"], rel=1e-12)
    assert (k1 + k2) / 2 == pytest.approx(1.0, rel=1e-12)
    assert a.gearbox == PITTMAN_GM14602D261.gearbox


def test_random_spread_statistics_and_seed() -> None:
    # sample std of the R factors vs the truncated-normal std (scipy), 3 % (sampling error
    # of a std from 4000 draws is 1.1 %); mean 1 within 4 sigma/sqrt(n)
    sigma = 0.05
    motors = random_spread(PITTMAN_14X02_12V, 4000, {"R": sigma, "K": 0.02}, seed=11)
    f = np.array([m.R for m in motors]) / PITTMAN_14X02_12V.R
    assert np.std(f, ddof=1) == pytest.approx(sigma * truncnorm(-3, 3).std(), rel=0.03)
    assert abs(np.mean(f) - 1) < 4 * sigma / np.sqrt(len(f))
    assert np.all(np.abs(f - 1) <= 3 * sigma + 1e-12)
    # "K" moves Kt and Ke together
    ratio = np.array([m.Kt / m.Ke for m in motors])
    assert np.allclose(ratio, PITTMAN_14X02_12V.Kt / PITTMAN_14X02_12V.Ke, rtol=1e-12)
    # seeded: same seed, same motors; another seed, others
    again = random_spread(PITTMAN_14X02_12V, 3, {"R": sigma, "K": 0.02}, seed=11)
    assert again == motors[:3]
    other = random_spread(PITTMAN_14X02_12V, 3, {"R": sigma, "K": 0.02}, seed=12)
    assert other[0].R != motors[0].R
    # untouched parameters stay nominal
    assert all(m.L == PITTMAN_14X02_12V.L for m in motors[:10])


def test_scaled_motor_and_locog_helper() -> None:
    m = scaled_motor(PITTMAN_14X02_12V, {"coulomb": 2.0, "Kt": 0.5}, name="x")
    assert m.coulomb == 2 * PITTMAN_14X02_12V.coulomb and m.Kt == 0.5 * PITTMAN_14X02_12V.Kt
    assert m.Ke == PITTMAN_14X02_12V.Ke and m.name == "x"
    g = locog_6x12_gearmotor(107.0, 0.6, source="test")
    assert g.reflected_inertia == pytest.approx(107.0**2 * L6["inertia"].si, rel=1e-12)
    assert g.gearbox.source == "test"
