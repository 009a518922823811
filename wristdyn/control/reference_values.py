"""Thesis control numbers (ch. 2, 3.5, 3.8, 5.3, 5.7) recomputed from the printed formulas.

:func:`reference_rows` returns one :class:`ReferenceRow` per printed number: the value
as printed, the value recomputed from the printed formula and the printed parameter
table, and a note explaining any difference (see the "known inconsistencies" of the
design digest). The physical convention here is the thesis's own model
``ω̇ = −αω + βu`` with ``α = K1K2/(JR) > 0``; the thesis prints α negative.

Formulas used (derived in :mod:`wristdyn.control.observer`): for the double pole at
−α/3, ``â1 = 2α/3, â2 = α²/9, k1 = â1 − α = −α/3, k2 = â2 − α(â1 − α) = 4α²/9,
g1 = â2/β, g2 = (â1 − α)/β = −α/(3β)``; the motor transfer function of thesis 3.5
``(Kt/(Rb)) / (τaτm s² + (τa + τm)s + KeKt/(Rb) + 1)`` with ``τa = L/R, τm = J/b``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wristdyn.control.butterworth import ButterworthLowpass
from wristdyn.control.observer import thesis_gains
from wristdyn.control.tuning import (
    continuous_critical_gain,
    motor_velocity_tf,
    sampled_critical_gain,
    ziegler_nichols,
)
from wristdyn.params import sourced
from wristdyn.units import rads2rpm, v_per_krpm2vs


@dataclass(frozen=True)
class MS150Table:
    """Feedback Instruments MS150 values of thesis table 2.2.2 (SI)."""

    j_motor: float = sourced(30e-6, "kg m^2", "thesis 2.3 table 2.2.2")
    j_disc: float = sourced(412e-6, "kg m^2", "thesis 2.3 table 2.2.2")
    k2: float = sourced(60e-3, "V s/rad", "thesis 2.3 table 2.2.2 (back emf)")
    k2_effective: float = sourced(100e-3, "V s/rad", "thesis 2.3 table 2.2.2 (effective back emf)")
    r: float = sourced(3.2, "ohm", "thesis 2.3 table 2.2.2")
    k1: float = sourced(17e-3, "N m/A", "thesis 2.3 table 2.2.2")


@dataclass(frozen=True)
class MotorTable:
    """A motor parameter table as printed in the thesis (SI)."""

    kt: float = sourced(27.5e-3, "N m/A", "thesis 3.5 table 3.5.1")
    ke: float = sourced(27.3e-3, "V s/rad", "thesis 3.5 table 3.5.1")
    j: float = sourced(1.62e-5, "kg m^2", "thesis 3.5 table 3.5.1")
    r: float = sourced(0.45, "ohm", "thesis 3.5 table 3.5.1")
    ind: float = sourced(5.5e-3, "H", "thesis 3.5 table 3.5.1")
    b: float = sourced(1e-4, "N m s/rad", "thesis 3.5 table 3.5.1")


#: table 5.3.1, Pittman LO-COG 6X12
LOCOG_TABLE = MotorTable(kt=0.013, ke=0.013, j=5.15e-7, r=7.75, ind=4.05e-3, b=4.85e-7)


@dataclass(frozen=True)
class ReferenceRow:
    """One printed number next to its recomputation.

    name: what the number is (with the formula)
    thesis: value as printed (nan: not printed) [unit]
    recomputed: value from the printed formula and table (inf: does not exist, nan:
        undefined) [unit]
    unit: SI unit of both values
    source: thesis section / equation
    note: why they differ (empty if they agree to the printed digits)
    """

    name: str
    thesis: float
    recomputed: float
    unit: str
    source: str
    note: str = ""


def _obs_rows(
    ch: str, alpha: float, beta: float, printed: dict[str, float], src: str
) -> list[ReferenceRow]:
    g = thesis_gains(alpha, beta)
    notes = {
        "3.8": {
            "k1": "printed sign agrees with the physical alpha > 0; with the printed alpha < 0 "
            "eq. 24 gives +34.58",
            "k2": "184.67 = beta - alpha^2/3 (a2_hat replaced by beta, and the ch. 2 sign slip); "
            "the thesis's own "
            "-(2/9)alpha^2 would give -2391",
            "g1": "agrees to 0.05 % (rounding of alpha)",
            "g2": ".3333 = K1/alpha: divided by alpha instead of beta",
        },
        "5.7": {
            "k1": "printed value is a1_hat = 2alpha/3 (with alpha < 0), not a1_hat - alpha",
            "k2": "printed value is a2_hat = alpha^2/9, not a2_hat - alpha(a1_hat - alpha)",
            "g1": "",
            "g2": "printed ~ a1_hat/beta = -0.0087 truncated, not (a1_hat - alpha)/beta",
        },
    }[ch]
    return [
        ReferenceRow(
            f"ch{ch} K1 = k1 = a1_hat - alpha", printed["k1"], g["k1"], "1/s", src, notes["k1"]
        ),
        ReferenceRow(
            f"ch{ch} K2 = k2 = a2_hat - alpha(a1_hat - alpha)",
            printed["k2"],
            g["k2"],
            "1/s^2",
            src,
            notes["k2"],
        ),
        ReferenceRow(f"ch{ch} g1 = a2_hat/beta", printed["g1"], g["g1"], "V/rad", src, notes["g1"]),
        ReferenceRow(
            f"ch{ch} g2 = (a1_hat - alpha)/beta",
            printed["g2"],
            g["g2"],
            "V s/rad",
            src,
            notes["g2"],
        ),
    ]


def _tf_rows(
    ch: str,
    printed: tuple[float, float, float, float],
    num: float,
    den: np.ndarray,
    src: str,
    notes: tuple[str, str, str, str],
) -> list[ReferenceRow]:
    return [
        ReferenceRow(
            f"ch{ch} motor TF s^2 coefficient tau_a*tau_m",
            printed[0],
            float(den[0]),
            "s^2",
            src,
            notes[0],
        ),
        ReferenceRow(
            f"ch{ch} motor TF s coefficient tau_a + tau_m",
            printed[1],
            float(den[1]),
            "s",
            src,
            notes[1],
        ),
        ReferenceRow(
            f"ch{ch} motor TF constant KeKt/(Rb) + 1", printed[2], float(den[2]), "1", src, notes[2]
        ),
        ReferenceRow(
            f"ch{ch} motor TF numerator Kt/(Rb)", printed[3], num, "rad/(V s)", src, notes[3]
        ),
    ]


def _sampled_rows(
    ch: str,
    label: str,
    num: np.ndarray,
    den: np.ndarray,
    k_printed: float,
    p_printed: float,
    src: str,
) -> list[ReferenceRow]:
    bw = ButterworthLowpass()
    cg = sampled_critical_gain(num, den, 1e-3, bw)
    note = (
        f"{label} plant behind a 1 kHz ZOH with the 5th-order Butterworth (50 Hz) in the "
        "feedback, unity gain; bisection on max|z|"
    )
    rows = [
        ReferenceRow(
            f"ch{ch} sampled Kcr ({label} plant)", k_printed, cg.kcr, "V s/rad", src, note
        ),
        ReferenceRow(f"ch{ch} sampled Pcr ({label} plant)", p_printed, cg.pcr, "s", src, note),
    ]
    zn = ziegler_nichols(cg.kcr, cg.pcr)
    rows += [
        ReferenceRow(
            f"ch{ch} ZN Kp = 0.6 Kcr from sampled loop ({label})", math.nan, zn.kp, "V s/rad", src
        ),
        ReferenceRow(
            f"ch{ch} ZN Ti = 0.5 Pcr from sampled loop ({label})", math.nan, zn.ti, "s", src
        ),
        ReferenceRow(
            f"ch{ch} ZN Td = 0.125 Pcr from sampled loop ({label})", math.nan, zn.td, "s", src
        ),
    ]
    return rows


def reference_rows() -> list[ReferenceRow]:
    """All rows: chapter 2 (MS150 observer), 3.5/3.6 (1-DOF velocity loop), 3.8 (1-DOF
    observer), 5.3 (LO-COG velocity loop) and 5.7 (3-DOF observer)."""
    rows: list[ReferenceRow] = []
    ms = MS150Table()
    jt = ms.j_motor + ms.j_disc
    a60 = ms.k1 * ms.k2 / (jt * ms.r)
    a100 = ms.k1 * ms.k2_effective / (jt * ms.r)
    beta = ms.k1 / (jt * ms.r)
    g = thesis_gains(a100, beta)
    s2 = "thesis 2.3 eq. 27-32"
    rows += [
        ReferenceRow("ch2 J_T = J_m + J_d", 442e-6, jt, "kg m^2", "thesis 2.3"),
        ReferenceRow(
            "ch2 alpha = K1K2/(JR), K2 = 60e-3",
            -1.2,
            a60,
            "1/s",
            s2,
            "eq. 28 substitutes 60e-3 but prints -1.2; the printed minus sign (eq. 27) makes the "
            "open-loop pole +1.2 (unstable)",
        ),
        ReferenceRow(
            "ch2 alpha = K1K2/(JR), effective K2 = 100e-3",
            -1.2,
            a100,
            "1/s",
            s2,
            "printed magnitude matches the effective back-emf constant; sign as above",
        ),
        ReferenceRow(
            "ch2 beta = K1/(JR)", 12.01, beta, "rad/(V s^2)", s2, "printed value truncated"
        ),
        ReferenceRow("ch2 a1_hat = 2 alpha/3", -0.8, g["a1_hat"], "1/s", s2, "sign follows alpha"),
        ReferenceRow("ch2 a2_hat = alpha^2/9", 0.16, g["a2_hat"], "1/s^2", s2),
        ReferenceRow(
            "ch2 observer/feedback double pole -alpha/3",
            0.4,
            -a100 / 3,
            "1/s",
            "thesis 2.3 eq. 26",
            "with the printed alpha = -1.2 the chosen poles lie at +0.4: observer and loop "
            "unstable",
        ),
        ReferenceRow(
            "ch2 k1 = a1_hat - alpha",
            0.4,
            g["k1"],
            "1/s",
            "thesis 2.3 eq. 24",
            "sign follows alpha (printed arithmetic is right for alpha = -1.2)",
        ),
        ReferenceRow(
            "ch2 k2 = a2_hat - alpha(a1_hat - alpha)",
            -0.48,
            g["k2"],
            "1/s^2",
            "thesis 2.3 eq. 24",
            "exact form is 4 alpha^2/9; the thesis simplifies to -(2/9)alpha^2 "
            "(= -0.32, sign slip: "
            "-alpha(2alpha/3 - alpha) = +alpha^2/3) and prints -0.48 = -alpha^2/3",
        ),
        ReferenceRow(
            "ch2 g1 = a2_hat/beta",
            0.01332,
            g["g1"],
            "V/rad",
            "thesis 2.3 eq. 32",
            "printed is 0.16/12.01 (rounded alpha, beta)",
        ),
        ReferenceRow(
            "ch2 g2 = (a1_hat - alpha)/beta",
            4.804,
            g["g2"],
            "V s/rad",
            "thesis 2.3 eq. 32",
            "4.804 = 0.4 x 12.01: multiplied by beta instead of divided; 0.4/12.01 = 0.0333 "
            "(sign follows alpha)",
        ),
        ReferenceRow(
            "ch2 friction feedforward coefficient",
            0.0004,
            math.nan,
            "V/(V/s)",
            "thesis 2.5",
            "estimated on the rig, no formula; multiplies the velocity estimate in pot volts/s",
        ),
    ]

    # ---- chapter 3.5: 1-DOF motor velocity loop
    t3 = MotorTable()
    s35 = "thesis 3.5"
    n_used, d_used = motor_velocity_tf(t3.kt, t3.ke, t3.j, t3.r, 1e-3, t3.b)
    _, d_table = motor_velocity_tf(t3.kt, t3.ke, t3.j, t3.r, t3.ind, t3.b)
    rows += _tf_rows(
        "3",
        (3.5e-5, 0.1622, 17.68, 61111.0),
        float(n_used[0]),
        d_used,
        s35,
        (
            "with L = 1e-3 H as substituted in the text "
            f"(table 3.5.1: 5.5e-3 H gives {d_table[0]:.4g})",
            "printed value omits tau_a = L/R",
            "",
            "printed value 100x too large (the substitution line also shows 45 for R = .45)",
        ),
    )
    cc3 = continuous_critical_gain(n_used, d_used)
    rows += [
        ReferenceRow(
            "ch3 Routh critical gain Kcr (continuous)",
            0.02,
            cc3.kcr,
            "V s/rad",
            s35,
            "2nd-order polynomial with positive coefficients: stable for every Kp > 0. The printed "
            "s^0 entry (2.867 - 3.5e-5 Kp)/0.1622 is not a Routh entry (which is 17.68 + Kp)",
        ),
        ReferenceRow(
            "ch3 Kp = 0.6 Kcr for Kcr = 0.02", 0.12, 0.6 * 0.02, "V s/rad", s35, "arithmetic slip"
        ),
    ]
    r3 = np.sort(np.roots([3.5e-5, 0.1622, 17.7]).real)
    rows += [
        ReferenceRow(
            "ch3 fast root of 3.5e-5 s^2 + 0.1622 s + 17.7",
            -3480.0,
            float(r3[0]),
            "1/s",
            s35,
            "printed 'omega'; the roots are real, so there is no sustained oscillation",
        ),
        ReferenceRow(
            "ch3 slow root of 3.5e-5 s^2 + 0.1622 s + 17.7",
            8114.28,
            float(r3[1]),
            "1/s",
            s35,
            "printed 'omega'; real root",
        ),
        ReferenceRow(
            "ch3 Pcr", -0.0018, math.nan, "s", s35, "no imaginary-axis crossing: Pcr undefined"
        ),
        ReferenceRow(
            "ch3 Ti = 0.5 Pcr (printed Pcr)",
            -0.0009,
            0.5 * -0.0018,
            "s",
            s35,
            "arithmetic consistent, a negative Ti is meaningless",
        ),
        ReferenceRow(
            "ch3 Td = 0.125 Pcr (printed Pcr)",
            -2.25e-4,
            0.125 * -0.0018,
            "s",
            s35,
            "arithmetic consistent, a negative Td is meaningless",
        ),
    ]
    rows += _sampled_rows(
        "3", "printed", np.array([61111.0]), np.array([3.5e-5, 0.1622, 17.68]), 0.02, -0.0018, s35
    )
    rows += _sampled_rows("3", "recomputed", n_used, d_used, 0.02, -0.0018, s35)
    rows.append(
        ReferenceRow(
            "ch3 tach: rpm per volt (20.8 V/krpm)",
            48.07,
            rads2rpm(1.0 / v_per_krpm2vs(20.8)),
            "rpm/V",
            "thesis 3.6",
            "printed value truncated",
        )
    )

    # ---- chapter 3.8: 1-DOF observer (14X02 motor, rotor inertia only)
    a38 = 27.5e-3 * 27.5e-3 / (t3.j * t3.r)
    b38 = 27.5e-3 / (t3.j * t3.r)
    s38 = "thesis 3.8"
    rows += [
        ReferenceRow(
            "ch3.8 alpha = KtKe/(J R)",
            -103.74,
            a38,
            "1/s",
            s38,
            f"Kt = Ke = 27.5e-3 (catalogue), J = rotor only; with table 3.5.1 Ke = 27.3e-3: "
            f"{t3.kt * t3.ke / (t3.j * t3.r):.5g}; printed negative as in ch. 2",
        ),
        ReferenceRow("ch3.8 beta = Kt/(J R)", 3772.0, b38, "rad/(V s^2)", s38),
    ]
    rows += _obs_rows(
        "3.8", a38, b38, {"k1": -34.58, "k2": 184.67, "g1": 0.31688, "g2": 0.3333}, s38
    )

    # ---- chapter 5.3: LO-COG velocity loop
    t5 = LOCOG_TABLE
    s53 = "thesis 5.3"
    n5, d5 = motor_velocity_tf(t5.kt, t5.ke, t5.j, t5.r, t5.ind, t5.b)
    n5b, d5b = motor_velocity_tf(t5.kt, t5.ke, t5.j, t5.r, t5.ind, 3.85e-7)
    rows += _tf_rows(
        "5",
        (6.9e-4, 1.3382, 57.641, 435.69),
        float(n5[0]),
        d5,
        s53,
        (
            f"b = 3.85e-7 gives {d5b[0]:.4g}; the Routh array prints 6.9e-5",
            f"b = 3.85e-7 gives {d5b[1]:.5g}",
            f"b = 3.85e-7 gives {d5b[2]:.5g}",
            f"b = 3.85e-7 gives {n5b[0]:.5g} (printed is 1/10 of it); "
            "every printed coefficient follows from "
            "b = 3.85e-7, not the table's 4.85e-7",
        ),
    )
    cc5 = continuous_critical_gain([435.69], [6.9e-4, 1.3382, 57.641])
    r5 = np.sort(np.roots([6.9e-4, 1.3382, 115.28]).real)
    rows += [
        ReferenceRow(
            "ch5 Routh critical gain Kcr (continuous)",
            57.64,
            cc5.kcr,
            "V s/rad",
            s53,
            "2nd-order polynomial: no finite critical gain",
        ),
        ReferenceRow("ch5 Kp = 0.6 Kcr", 34.58, 0.6 * 57.64, "V s/rad", s53),
        ReferenceRow(
            "ch5 fast root of 6.9e-4 s^2 + 1.3382 s + 115.28",
            -2e3,
            float(r5[0]),
            "1/s",
            s53,
            "printed 'omega = 2e3'; real root, no oscillation",
        ),
        ReferenceRow("ch5 Pcr = 2 pi/omega, omega = 2e3", 0.0031, 2 * math.pi / 2e3, "s", s53),
        ReferenceRow(
            "ch5 Ti = 0.5 Pcr",
            0.00165,
            0.5 * 2 * math.pi / 2e3,
            "s",
            s53,
            "0.00165 = 0.5 x 0.0033, not 0.5 x 0.0031",
        ),
        ReferenceRow(
            "ch5 Td = 0.125 Pcr",
            3.875e-4,
            0.125 * 2 * math.pi / 2e3,
            "s",
            s53,
            "printed uses the rounded Pcr 0.0031",
        ),
    ]
    rows += _sampled_rows(
        "5", "printed", np.array([435.69]), np.array([6.9e-4, 1.3382, 57.641]), 57.64, 0.0031, s53
    )
    rows += _sampled_rows("5", "recomputed", n5, d5, 57.64, 0.0031, s53)

    # ---- chapter 5.7: 3-DOF observer (LO-COG rotor only)
    a57 = t5.kt * t5.ke / (t5.j * t5.r)
    b57 = t5.kt / (t5.j * t5.r)
    s57 = "thesis 5.7"
    rows += [
        ReferenceRow(
            "ch5.7 alpha = KtKe/(J R)", -42.34, a57, "1/s", s57, "J = rotor only; printed negative"
        ),
        ReferenceRow("ch5.7 beta = Kt/(J R)", 3257.1, b57, "rad/(V s^2)", s57),
    ]
    rows += _obs_rows("5.7", a57, b57, {"k1": -28.22, "k2": 199.2, "g1": 0.0611, "g2": -0.008}, s57)
    return rows


def format_table(rows: list[ReferenceRow] | None = None) -> str:
    """Plain-text table of :func:`reference_rows` (name, thesis, recomputed, unit, note)."""
    rows = reference_rows() if rows is None else rows
    lines = [f"{'quantity':58s} {'thesis':>12s} {'recomputed':>12s}  unit  note"]
    for r in rows:
        lines.append(f"{r.name:58s} {r.thesis:12.5g} {r.recomputed:12.5g}  {r.unit}  {r.note}")
    return "\n".join(lines)
