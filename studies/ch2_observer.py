"""Study: the Luenberger observer on the MS150 bench (thesis 2.2-2.5), redone with the
physical α > 0.

Plant (thesis 2.3 eq. 9, the Feedback MS150 motor driving its brake disc, direct drive,
L = 0; data set :data:`wristdyn.drive.FEEDBACK_MS150`)::

    u_a = sat(u, ±10 V),  i = (u_a − Ke ω)/R,  τ_m = K1 i
    J ω̇ = τ_m + τ_f(ω, τ_m),   θ̇ = ω,   J = J_motor + J_disc = 442e-6 kg m²

with Karnopp stiction τ_f (:class:`wristdyn.friction.KarnoppStiction`, Coulomb level
T_c, static level T_s) and a per-substep stick projection (``post_step``: a body whose
speed is in the stick band or changes sign during a substep, under a drive torque below
T_s, is held at rest). The Coulomb torque is not printed in the thesis: it is an
assumption chosen so that the friction effects of figure 2.5.1 are visible at the very
low loop gains of the thesis's pole choice (see :data:`COULOMB`).

Controller (thesis eq. 18-21 and 26-32): observer in error coordinates e = θ − θ_D,
u = −g1 ê − g2 ω̂, observer and feedback double poles at −α/3 with the physical
α = K1 Ke/(J R) = +1.202 1/s (Ke the effective 100e-3 V s/rad that reproduces the
printed |α| = 1.2), Bass–Gura on the zero-order-hold plant at 1 kHz
(:meth:`wristdyn.control.ObserverController.design`); friction feedforward by the CLM
scheme (thesis 2.5): u_ff = c·sign(ω̂) with c = T_c R/K1, the voltage whose torque
cancels the Coulomb friction.

Run alone: ``python studies/ch2_observer.py --out results [--short]``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from wristdyn.control import ObserverController
from wristdyn.control.observer import FrictionFeedforward, motor_plant, thesis_gains
from wristdyn.drive import FEEDBACK_MS150, MS150_DISC_INERTIA
from wristdyn.friction import KarnoppStiction
from wristdyn.params import NamedVector
from wristdyn.response_metrics import overshoot_percent, rise_time
from wristdyn.simulation import ClosedLoop, Controller, SimOptions, plant_from_expressions
from wristdyn.simulation import Plant as SimPlant
from wristdyn.study import Report, save_figure
from wristdyn.units import deg2rad, rad2deg

#: Coulomb (kinetic) friction of the MS150 motor + disc [N m] — assumption: not printed.
#: At the thesis's poles (−α/3 = −0.4 1/s) the loop stiffness is g1·K1/R ≈ 7.1e-5 N m/rad,
#: so a 45° error drives only 5.6e-5 N m; 3e-6 N m (5 % of it) leaves a break-away band of
#: about 2.4°, the size of the effects in thesis figures 2.5.1 / 2.5.5. A catalogue-like
#: 1e-3 N m would stall this loop 14 rad from its target (the loop could not move at all).
COULOMB = 3e-6
#: static (break-away) friction [N m] — assumption: 1.3 × Coulomb, the ratio of the rig-1
#: levels of thesis 4.5 (0.003/0.0023).
STATIC = 1.3 * COULOMB
#: stick band of the Karnopp law [rad/s] — numerical setting, ≪ the ≈ 0.1 rad/s peak speed
STICK_BAND = 1e-5
#: smoothing speed of the sign in the friction feedforward [rad/s] — assumption
FF_WIDTH = 1e-3
#: the step of thesis 2.5 [deg]
STEP_DEG = 45.0
#: controller sample time [s] (xPC Target at 1 kHz, thesis 2.2/3.4)
TS = 1e-3


def physical_model(back_emf: float | None = None) -> tuple[float, float, float]:
    """(α [1/s], β [rad/(V s²)], J [kg m²]) of thesis eq. 11 from the MS150 data set.

    back_emf: Ke [V s/rad] (default the data set's effective 100e-3)
    """
    mo = FEEDBACK_MS150.motor
    j = FEEDBACK_MS150.reflected_inertia + MS150_DISC_INERTIA
    ke = mo.Ke if back_emf is None else back_emf
    return mo.Kt * ke / (j * mo.R), mo.Kt / (j * mo.R), j


def ms150_plant() -> SimPlant:
    """The MS150 motor + disc with Karnopp friction, as a simulation plant.

    States θ [rad], ω [rad/s]; input u [V]; output ``pot.motor`` θ [rad]; parameters
    ``coulomb`` [N m] and ``static`` [N m] of the friction.
    """
    gm = FEEDBACK_MS150
    _, _, j = physical_model()
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 2)
    law = KarnoppStiction(viscous=0.0, coulomb=COULOMB, static=STATIC, velocity_band=STICK_BAND)
    fp = ca.vertcat(0.0, p[0], p[1])

    def drive(om: Any) -> Any:
        ua = gm.saturate(u[0])
        return gm.output_torque(gm.quasi_static_current(ua, om), om)

    om = x[1]
    tau = drive(om)
    xdot = ca.vertcat(om, (tau + law.karnopp_torque(om, tau, fp)) / j)
    # stick projection after each substep
    xn = ca.SX.sym("xn", 2)
    xo = ca.SX.sym("xo", 2)
    held = ca.fabs(drive(0.0)) < p[1]
    near_rest = ca.logic_or(ca.fabs(xn[1]) < STICK_BAND, xn[1] * xo[1] <= 0)
    stuck = ca.logic_and(held, near_rest)
    post = ca.Function(
        "ms150_stick",
        [xn, xo, u, p],
        [ca.vertcat(ca.if_else(stuck, xo[0], xn[0]), ca.if_else(stuck, 0.0, xn[1]))],
        ["x_new", "x", "u", "p"],
        ["x_next"],
    )
    return plant_from_expressions(
        x,
        u,
        p,
        xdot,
        x[0],
        states=(("theta", "rad"), ("omega", "rad/s")),
        inputs=(("u", "V"),),
        outputs=(("pot.motor", "rad"),),
        params=NamedVector(["coulomb", "static"], [COULOMB, STATIC], ["N m", "N m"]),
        post_step=post,
        name="ms150",
    )


def observer_loop(ctl: ObserverController, name: str) -> Controller:
    """ObserverController as a simulation Controller; the feedforward coefficient c_ff
    [V] is the controller parameter (0 switches the feedforward off).

    References: ``theta_ref`` [rad]."""
    xc = ca.SX.sym("xc", 2)
    y = ca.SX.sym("y", 1)
    r = ca.SX.sym("r", 1)
    pc = ca.SX.sym("pc", 1)
    x_next, u = ctl.step(xc, r[0], y[0], p={"c_ff": pc[0]})
    step = ca.Function(name, [xc, y, r, pc], [x_next, u], ["xc", "y", "r", "pc"], ["xc_next", "u"])
    c0 = 0.0 if ctl.friction is None else ctl.friction.gain
    return Controller(
        step=step,
        states=(("e_hat", "rad"), ("omega_hat", "rad/s")),
        references=(("theta_ref", "rad"),),
        params=NamedVector(["c_ff"], [c0], ["V"]),
        ts=ctl.ts,
        name=name,
    )


def step_metrics(t: np.ndarray, q: np.ndarray, target: float, tail: float) -> dict[str, float]:
    """Step-response figures of a trace.

    t: time [s]; q: response [deg]; target: step size [deg] (from 0); tail: length of the
    final window for the steady-state error [s]
    Returns rise_time (10→90 % of target) [s] (nan if not reached), overshoot [% of
    target], steady_state_error = mean |q − target| over the tail [deg], final [deg]
    (definitions: :mod:`wristdyn.response_metrics`).
    """
    tail_mask = t >= t[-1] - tail
    return {
        "rise_time": rise_time(t, q, target),
        "overshoot": overshoot_percent(q, target),
        "steady_state_error": float(np.mean(np.abs(q[tail_mask] - target))),
        "final": float(q[-1]),
    }


def closed_loop_matrix(
    a_plant: float, b_plant: float, a_model: float, b_model: float, k: Any, g: Any
) -> np.ndarray:
    """Continuous 4×4 matrix of plant + observer + state feedback (regulation of e).

    ẋ = A_p x − b_p gᵀx̂,   x̂˙ = A_m x̂ − b_m gᵀx̂ + k c (x − x̂)
    a_*: α [1/s]; b_*: β [rad/(V s²)] of the true plant (p) and of the observer model (m);
    k: observer gain [1/s, 1/s²]; g: feedback gain [V/rad, V s/rad]
    """
    ap, bp, c = motor_plant(a_plant, b_plant)
    am, bm, _ = motor_plant(a_model, b_model)
    kk = np.asarray(k, dtype=float).reshape(2, 1)
    gg = np.asarray(g, dtype=float).reshape(1, 2)
    top = np.hstack([ap, -bp.reshape(2, 1) @ gg])
    bot = np.hstack([kk @ c.reshape(1, 2), am - bm.reshape(2, 1) @ gg - kk @ c.reshape(1, 2)])
    return np.vstack([top, bot])


def run(out: Path, short: bool = False) -> dict[str, Any]:
    """Simulate the thesis's 45° step with and without friction feedforward, the
    printed-α design, and tabulate the ch. 2 numbers against their recomputation."""
    import matplotlib.pyplot as plt

    out = Path(out)
    rep = Report("MS150 observer bench (thesis 2.2-2.5): 45° step, friction feedforward, α sign")
    alpha, beta, _ = physical_model()
    mo = FEEDBACK_MS150.motor
    duration = 40.0  # four loop poles at −0.4 1/s: a 45° step takes ~30 s to settle
    tail = 5.0
    pole = -alpha / 3.0
    c_ff = FrictionFeedforward.from_coulomb_torque(COULOMB, mo.Kt, mo.R, FF_WIDTH)
    ctl = ObserverController.design(
        alpha, beta, [pole, pole], [pole, pole], ts=TS, friction=c_ff, error_coordinates=False
    )
    plant = ms150_plant()
    loop = ClosedLoop(plant, observer_loop(ctl, "ms150_observer"), SimOptions(n_sub=10))
    k = round(duration / TS)
    ref = np.full((k, 1), deg2rad(STEP_DEG))
    # one batch: frictionless, then (no feedforward, feedforward) per Coulomb level
    scales = (0.3, 1.0, 3.0) if short else (0.1, 0.3, 0.5, 1.0, 2.0, 3.0)
    sets: list[dict[str, float]] = [{"coulomb": 0.0, "static": 0.0}]
    gains: list[dict[str, float]] = [{"c_ff": 0.0}]
    for sc in scales:
        tc = sc * COULOMB
        ff_gain = FrictionFeedforward.from_coulomb_torque(tc, mo.Kt, mo.R).gain
        sets += [{"coulomb": tc, "static": tc * STATIC / COULOMB}] * 2
        gains += [{"c_ff": 0.0}, {"c_ff": ff_gain}]
    t0 = time.perf_counter()
    runs = loop.simulate_batch(np.zeros(2), ref, sets, PC=gains)
    print(
        f"[ch2_observer] 45° step, {len(runs)} runs (frictionless, Coulomb x {scales} "
        f"without/with feedforward): {time.perf_counter() - t0:.1f} s"
    )
    lin = runs[0]
    main = 1 + 2 * scales.index(1.0)
    traces = runs[main : main + 2]
    res = {"linear": step_metrics(lin.time, rad2deg(lin["theta"]), STEP_DEG, tail)}
    for label, tr in zip(("no_ff", "ff"), traces, strict=True):
        res[label] = step_metrics(tr.time, rad2deg(tr["theta"]), STEP_DEG, tail)
        print(f"[ch2_observer]   T_c = {COULOMB:g} N m, {label}: {res[label]}")
    sweep = []
    for i, sc in enumerate(scales):
        a, b = runs[1 + 2 * i], runs[2 + 2 * i]
        sweep.append(
            (
                sc * COULOMB,
                step_metrics(a.time, rad2deg(a["theta"]), STEP_DEG, tail)["steady_state_error"],
                step_metrics(b.time, rad2deg(b["theta"]), STEP_DEG, tail)["steady_state_error"],
            )
        )

    # ---- eq. 20-21 taken literally: the observer runs on e = θ − θ_D and is not told of the
    # reference step, so the step enters as a 45° estimation error
    literal = ObserverController.design(
        alpha, beta, [pole, pole], [pole, pole], ts=TS, friction=c_ff, error_coordinates=True
    )
    t0 = time.perf_counter()
    lit_loop = ClosedLoop(plant, observer_loop(literal, "ms150_literal"), SimOptions(n_sub=10))
    lit = lit_loop.simulate_batch(
        np.zeros(2), ref, [{"coulomb": 0.0, "static": 0.0}, plant.params], PC=[{"c_ff": 0.0}] * 2
    )
    res["literal"] = step_metrics(lit[0].time, rad2deg(lit[0]["theta"]), STEP_DEG, tail)
    res["literal_friction"] = step_metrics(lit[1].time, rad2deg(lit[1]["theta"]), STEP_DEG, tail)
    wrong_way = float(np.min(rad2deg(lit[0]["theta"])))
    print(
        f"[ch2_observer] error-coordinate observer without reset: {time.perf_counter() - t0:.1f} s"
    )

    # ---- the printed design: α = −1.2, β = 12.01, poles at −α/3 = +0.4
    a_pr, b_pr = -1.2, 12.01
    printed = ObserverController.design(
        a_pr, b_pr, [-a_pr / 3] * 2, [-a_pr / 3] * 2, ts=TS, error_coordinates=False
    )
    t0 = time.perf_counter()
    bad = ClosedLoop(plant, observer_loop(printed, "ms150_printed"), SimOptions(n_sub=10))
    k_bad = round(20.0 / TS)
    tr_bad = bad.simulate(np.zeros(2), np.full((k_bad, 1), deg2rad(STEP_DEG)))
    q_bad = rad2deg(tr_bad["theta"])
    leave = np.flatnonzero(np.abs(q_bad) > 4 * STEP_DEG)
    peaks = np.flatnonzero((q_bad[1:-1] > q_bad[:-2]) & (q_bad[1:-1] >= q_bad[2:]))
    peaks = peaks[q_bad[peaks + 1] > 0.5 * STEP_DEG] + 1
    first_peak = float(q_bad[peaks[0]]) if peaks.size else math.nan
    print(f"[ch2_observer] printed-alpha design run: {time.perf_counter() - t0:.1f} s")

    # ---- pole locations (continuous)
    eig_open_printed = np.linalg.eigvals(motor_plant(a_pr, b_pr)[0])
    eig_open_phys = np.linalg.eigvals(motor_plant(alpha, beta)[0])
    g_pr = thesis_gains(a_pr, b_pr)
    k_printed, g_printed = (0.4, -0.48), (0.01332, 4.804)
    eig_printed = np.linalg.eigvals(
        closed_loop_matrix(alpha, beta, a_pr, b_pr, k_printed, g_printed)
    )
    g_ph = thesis_gains(alpha, beta)
    eig_phys = np.linalg.eigvals(
        closed_loop_matrix(
            alpha, beta, alpha, beta, (g_ph["k1"], g_ph["k2"]), (g_ph["g1"], g_ph["g2"])
        )
    )
    eig_formula_printed_alpha = np.linalg.eigvals(
        closed_loop_matrix(
            alpha, beta, a_pr, b_pr, (g_pr["k1"], g_pr["k2"]), (g_pr["g1"], g_pr["g2"])
        )
    )

    # ---- table
    rep.add(
        "alpha_physical",
        alpha,
        -1.2,
        "1/s; K1 Ke/(J R), Ke effective 100e-3; the printed minus sign is a slip of eq. 27",
        label="α [1/s]",
    )
    rep.add("beta", beta, 12.01, "rad/(V s²); K1/(J R)", label="β [rad/(V s²)]")
    rep.add(
        "design_pole",
        pole,
        0.4,
        "1/s; −α/3 (double, observer and feedback); printed α < 0 puts it at +0.4",
        label="design pole −α/3 [1/s]",
    )
    rep.add(
        "open_loop_pole_printed_alpha",
        float(np.max(eig_open_printed.real)),
        None,
        "1/s; eig of A = [[0, 1], [0, −α]] with α = −1.2: {0, +1.2}, unstable",
        label="open-loop pole, printed α [1/s]",
    )
    rep.add(
        "open_loop_pole_physical_alpha",
        float(np.min(eig_open_phys.real)),
        None,
        "1/s; with α = +1.202: {0, −1.202}, stable",
        label="open-loop pole, physical α [1/s]",
    )
    rep.add(
        "closed_loop_max_re_printed_gains",
        float(np.max(eig_printed.real)),
        None,
        "1/s; physical plant, observer model α = −1.2, printed k = (0.4, −0.48), "
        "g = (0.01332, 4.804): unstable",
        label="max Re closed-loop pole, printed numbers [1/s]",
    )
    rep.add(
        "closed_loop_max_re_printed_alpha_formulas",
        float(np.max(eig_formula_printed_alpha.real)),
        None,
        "1/s; physical plant, eq. 24/32 gains evaluated with α = −1.2",
        label="max Re closed-loop pole, formulas at printed α [1/s]",
    )
    rep.add(
        "closed_loop_max_re_physical",
        float(np.max(eig_phys.real)),
        None,
        "1/s; eq. 24/32 at the physical α: four poles at −α/3 (separation principle)",
        label="max Re closed-loop pole, physical α [1/s]",
    )
    rep.add(
        "printed_design_time_to_4x_step",
        float(tr_bad.time[leave[0]]) if leave.size else math.nan,
        None,
        "s; simulated: observer/feedback designed at α = −1.2 (poles +0.4) on the physical "
        "plant runs away past 180°",
        label="printed design: time to abs(θ) > 180° [s]",
    )
    rep.add(
        "printed_design_first_peak",
        first_peak,
        "significant overshoot (fig. 2.5.1)",
        "deg; first peak of the printed design's 45° step (continuous closed-loop poles "
        + ", ".join(f"{e:.2f}" for e in eig_formula_printed_alpha if e.imag >= 0)
        + ")",
        label="printed design: first peak [deg]",
    )
    thesis_overshoot = {"no_ff": "significant (fig. 2.5.1)", "ff": "much improved (fig. 2.5.5)"}
    for label, key in (
        ("linear", "frictionless"),
        ("no_ff", "Coulomb, no feedforward"),
        ("ff", "Coulomb + CLM feedforward"),
        ("literal", "eq. 20-21 literal (ê not shifted at the step), frictionless"),
        ("literal_friction", "eq. 20-21 literal, Coulomb, no feedforward"),
    ):
        m = res[label]
        rep.add(
            f"rise_time_{label}",
            m["rise_time"],
            None,
            f"s; 10→90 % of 45°, {key}",
            label=f"rise time, {key} [s]",
        )
        rep.add(
            f"overshoot_{label}",
            m["overshoot"],
            thesis_overshoot.get(label),
            f"% of 45°, {key}",
            label=f"overshoot, {key} [%]",
        )
        rep.add(
            f"steady_state_error_{label}",
            m["steady_state_error"],
            None,
            f"deg; mean abs(θ − 45°) over the last {tail:g} s of {duration:g} s, {key}",
            label=f"steady-state error, {key} [deg]",
        )
    for tc, e0, e1 in sweep:
        rep.add(
            f"sse_no_ff_coulomb_{tc:.2g}",
            e0,
            None,
            f"deg; steady-state error at T_c = {tc:.2g} N m without feedforward",
            label=f"steady-state error, T_c {tc:.2g} N m, no ff [deg]",
        )
        rep.add(
            f"sse_ff_coulomb_{tc:.2g}",
            e1,
            None,
            "deg; same with the CLM feedforward sized to that T_c",
            label=f"steady-state error, T_c {tc:.2g} N m, ff [deg]",
        )
    rep.metrics["coulomb_sweep"] = [
        {"coulomb": tc, "sse_no_ff": e0, "sse_ff": e1} for tc, e0, e1 in sweep
    ]
    rep.add(
        "literal_wrong_way_deg",
        wrong_way,
        None,
        "deg; most negative angle of the literal error-coordinate loop: with ê(0) = 0 the step "
        "is a −45° estimation error, and k1 = −α/3 < 0 first drives ê and u the wrong way",
        label="eq. 20-21 literal: wrong-way excursion [deg]",
    )
    rep.add(
        "ff_coefficient",
        c_ff.gain,
        0.0004,
        "V; c = T_c R/K1 on sign(ω̂) (CLM scheme). The thesis's .0004 multiplies ω̂ in pot "
        "volts/s (a linear law, unit V/(V/s)); the MS150 pot gain is not printed, so it "
        "cannot be converted",
        label="friction feedforward coefficient",
    )
    rep.add(
        "coulomb_assumed",
        COULOMB,
        None,
        "N m; assumption (not printed), see the module docstring",
        label="Coulomb friction T_c [N m]",
    )
    discrete = ctl.defaults()
    rep.add(
        "discrete_gain_l1",
        discrete["l1"],
        None,
        "1; discrete predictor gain used (ZOH, 1 kHz)",
        label="discrete observer gain l1",
    )
    rep.add("discrete_gain_l2", discrete["l2"], None, "1/s", label="discrete observer gain l2")
    rep.add(
        "discrete_gain_g1",
        discrete["g1"],
        None,
        "V/rad; discrete feedback gain used",
        label="discrete feedback gain g1",
    )
    rep.add("discrete_gain_g2", discrete["g2"], None, "V s/rad", label="discrete feedback gain g2")
    rep.add_reference_rows("ch2")
    rep.paragraph(
        "**Sign of α.** Eq. 27 writes α = −K1K2/(JR) and eq. 28 prints α = −1.2, although the "
        "model of eq. 13 (ω̇ = −αω + βu) already carries the minus sign: with the printed value "
        "the open loop has a pole at +1.2 1/s and the chosen poles −α/3 lie at +0.4 1/s, so "
        "observer and loop are unstable by design (simulated: the printed design runs away). "
        "The magnitude 1.2 matches the effective back-emf 100e-3 V s/rad, not the K2 = 60e-3 "
        "substituted in eq. 28 (0.721). With the physical α = +1.202 all four closed-loop poles "
        "sit at −0.401 1/s."
    )
    rep.paragraph(
        "**Observer coordinates.** Eq. 18-21 run the observer on e = θ − θ_D. A reference step "
        "changes e at once while the estimate ê does not, unless it is shifted with the "
        "reference; the runs here use the observer in output coordinates (θ̂, the reference "
        "through N_r = g1), which is the error-coordinate observer with ê shifted at the step. "
        "Taken literally (ObserverController with error_coordinates=True, which does not shift "
        "ê), the 45° step is a −45° estimation error, and because k1 = −α/3 < 0 the disc first "
        f"runs {abs(wrong_way):.0f}° the wrong way (rows 'eq. 20-21 literal')."
    )
    rep.paragraph(
        "**Overshoot.** Thesis fig. 2.5.1 shows a significant overshoot that the thesis blames "
        "on friction. In the designed loop Coulomb friction can only stop the disc short of "
        "the target (overshoot 0 with and without feedforward, above); a loop built from the "
        f"printed α = −1.2 overshoots (first peak {first_peak:.0f}°) and then diverges. The "
        "feedforward's benefit is the steady-state error, which drops by an order of magnitude "
        "at every friction level of the sweep."
    )
    rep.paragraph(
        "**Friction feedforward.** The CLM sign law cancels the Coulomb torque while the "
        "velocity estimate is of the sign of the motion, so the motor keeps moving closer to the "
        "target before it sticks. Because the model has no friction state, a motor that sticks "
        "short of the target makes the observer's velocity estimate drift to the opposite sign "
        "(for poles at −α/3 the steady estimate is ω̂ ≈ −3βu/α), and the feedforward then pulls "
        "back; it stays stuck only because the pull is below the static level. The thesis's "
        "poles are very slow (time constant 2.5 s, 10→90 % rise ≈ 8 s), and the loop stiffness "
        "is so small that any realistic friction would stall the disc: the Coulomb level here is "
        "an assumption, sized to the effects of thesis figures 2.5.1/2.5.5."
    )

    # ---- figures
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    ax.plot(lin.time, rad2deg(lin["theta"]), "k:", label="frictionless (design)")
    ax.plot(traces[0].time, rad2deg(traces[0]["theta"]), label="Coulomb, no feedforward")
    ax.plot(traces[1].time, rad2deg(traces[1]["theta"]), label="Coulomb + CLM feedforward")
    ax.plot(
        lit[0].time, rad2deg(lit[0]["theta"]), "--", lw=0.9, label="eq. 20-21 literal, frictionless"
    )
    ax.axhline(STEP_DEG, color="0.6", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("motor angle [deg]")
    ax.set_title("MS150, observer + state feedback, poles at −α/3, 45° step")
    ax.legend()
    save_figure(fig, out / "ms150_step.png")

    fig, ax = plt.subplots(figsize=(5, 3.4))
    tcs = [1e6 * v[0] for v in sweep]
    ax.plot(tcs, [v[1] for v in sweep], "o-", label="no feedforward")
    ax.plot(tcs, [v[2] for v in sweep], "s-", label="CLM feedforward")
    ax.set_xlabel("Coulomb friction T_c [µN m]")
    ax.set_ylabel("steady-state error [deg]")
    ax.legend()
    save_figure(fig, out / "ms150_friction_sweep.png")

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    a1.plot(tr_bad.time, q_bad, "r")
    a1.set_ylim(-4 * STEP_DEG, 4 * STEP_DEG)
    a1.axhline(STEP_DEG, color="0.6", lw=0.8)
    a1.set_xlabel("time [s]")
    a1.set_ylabel("motor angle [deg]")
    a1.set_title("design at the printed α = −1.2")
    for eig, mk, lab in (
        (eig_open_printed, "rx", "open loop, printed α"),
        (eig_open_phys, "bx", "open loop, physical α"),
        (eig_printed, "r^", "closed loop, printed numbers"),
        (eig_phys, "bo", "closed loop, physical α"),
    ):
        ev = np.where(np.abs(eig.imag) < 1e-3, eig.real + 0j, eig)  # split repeated roots
        inside = np.abs(ev.real) <= 1.5
        a2.plot(ev.real[inside], ev.imag[inside], mk, label=lab, ms=7, mfc="none")
        for e in ev[~inside]:
            a2.annotate(
                f"{lab}: {e.real:.3g}",
                (np.sign(e.real) * 1.45, 0.0),
                fontsize=6,
                ha="right" if e.real > 0 else "left",
                va="bottom",
            )
    a2.set_xlim(-1.55, 1.55)
    a2.axvline(0.0, color="k", lw=0.8)
    a2.set_xlabel("Re s [1/s]")
    a2.set_ylabel("Im s [1/s]")
    a2.set_title("poles (continuous)")
    a2.legend(fontsize=7)
    save_figure(fig, out / "alpha_sign_poles.png")
    return rep.write(out)


if __name__ == "__main__":
    from wristdyn.study import study_main

    study_main(__file__, __doc__)
