"""Study: the 3-DOF wrist under its controllers, thesis 5.6-5.7.

(a) 10 V open-loop joint speeds, each axis alone (the calibration) and all three pairs at
    once ("common input", thesis fig. 5.6.1); (b) joint cascade (the thesis's "PID") vs
    observer on a 45° step per axis; (c) 90°-amplitude sinusoids at 1 rad/s and
    0.261 rad/s on all three axes at once, tracking errors per axis, and the Y axis's
    speed saturation; (d) the chapter 5 numbers that do not follow from their formulas.

Run alone: ``python studies/ch5_wrist.py --out results [--short]`` or
``wristdyn study ch5_wrist``. Short mode runs every closed loop for 20 s instead of 50 s
(one compiled run per controller either way).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from wristdyn.calibration import THESIS_NO_LOAD_DEG_S, no_load_speeds
from wristdyn.closed_loop import (
    cascade_controller,
    joint_motor_model,
    observer_controller,
    rig_plant,
    sensed_plant,
    sine_reference,
    step_reference,
)
from wristdyn.control.observer import ObserverController
from wristdyn.control.reference_values import reference_rows
from wristdyn.plant import Plant
from wristdyn.response_metrics import first_time, inside_band, settling_time
from wristdyn.simulation import ClosedLoop, SimOptions
from wristdyn.study import Report, save_figure
from wristdyn.trace import Trace
from wristdyn.units import deg2rad, rad2deg

RIG = "spherical_wrist_3dof"
#: thesis order of the axes
AXES = ("X", "Z", "Y")
#: closed-loop horizon [s]: one length for every run, so each controller compiles once
HORIZON = {True: 20.0, False: 50.0}
#: 45° step (thesis 5.6, 5.7) [rad]
STEP = deg2rad(45.0)
#: "reached": first time within this fraction of the step (2 % of 45° = 0.9°)
BAND = 0.02
#: 90° sinusoid amplitude (thesis 5.7) [rad] and its frequencies [rad/s]
SINE_AMPLITUDE = deg2rad(90.0)
OMEGAS = (1.0, 0.261)
#: the "adjusted" observer (thesis 5.7: "with some slight adjusting of the values"):
#: poles at −α/2 instead of −α/3, plus the friction feedforward from the velocity estimate
ADJUSTED_POLE_SCALE = 0.5
#: thesis 5.7, 0.261 rad/s sinusoid: mean and max |error| [deg]
THESIS_SINE_MEAN = {"X": 2.8297, "Z": 3.0723, "Y": 11.4602}
THESIS_SINE_MAX = {"X": 4.5726, "Z": 4.5726, "Y": 30.9458}
THESIS_SINE_PERCENT = {"X": 0.79, "Z": 0.85, "Y": 3.18}
#: thesis 5.7: the observer reaches the 45° step about 0.35 s before the PID (X axis)
THESIS_STEP_GAIN = 0.35

FloatArray = NDArray[np.float64]


def _progress(text: str) -> None:
    print(f"[ch5_wrist] {text}", flush=True)


# ---------------------------------------------------------------- (a) open loop


@dataclass(frozen=True)
class OpenLoopRun:
    """Open-loop run from rest: time (K,) [s], joint speeds (K, 3) [rad/s] in plant joint
    order, the mean speed over the second half [rad/s] and the first time each joint
    reaches 63.2 % of that mean [s] (the joint speeds carry the tendons' elastic mode)."""

    time: FloatArray
    speed: FloatArray
    mean_speed: dict[str, float]
    rise_time: dict[str, float]


def open_loop_run(
    plant: Plant,
    driven: tuple[str, ...],
    voltage: float = 10.0,
    duration: float = 0.6,
    start: float = -0.3,
) -> OpenLoopRun:
    """The ``+`` motors of the ``driven`` joints at +voltage, their ``−`` motors at
    −voltage [V], every other motor at 0 V; all joints from rest at ``start`` [rad];
    CVODES (rtol 1e-8) on the smooth plant, as :func:`wristdyn.calibration.no_load_speeds`.
    All three joints driven is the thesis's "common input" (fig. 5.6.1)."""
    f = plant.ode()
    x = ca.SX.sym("x", plant.nx)
    u = ca.SX.sym("u", plant.m)
    dae = {"x": x, "p": u, "ode": f(x, u, ca.DM(plant.parameters().array))}
    grid = np.linspace(0.0, duration, 601)
    sim = ca.integrator("ol", "cvodes", dae, 0.0, grid[1:], {"reltol": 1e-8, "abstol": 1e-10})
    uu = np.zeros(plant.m)
    for k, (t, d) in enumerate(zip(plant.tendon_names, plant.drive.coupling.drives, strict=True)):
        if d in driven:
            uu[k] = voltage if t.endswith("+") else -voltage
    xs = np.array(sim(x0=plant.initial_state(np.full(plant.n, start)), p=uu)["xf"])
    v = np.vstack([np.zeros((1, plant.n)), xs[plant.n : 2 * plant.n, :].T])
    half = grid >= duration / 2
    mean = {j: float(np.mean(v[half, k])) for k, j in enumerate(plant.joint_names)}
    rise = {}
    for k, j in enumerate(plant.joint_names):
        hit = np.flatnonzero(v[:, k] >= (1 - math.exp(-1)) * mean[j])
        rise[j] = float(grid[hit[0]]) if hit.size and j in driven else math.nan
    return OpenLoopRun(grid, v, mean, rise)


def rigid_tendon_speeds(plant: Plant, voltage: float = 10.0) -> dict[str, float]:
    """Joint speeds [rad/s] if every motor turned at its no-load output speed with the
    sign of the common input and the tendons were rigid: the least-squares solution of
    R v = r_m ω_m (exact here: the pairs are antagonistic)."""
    d = plant.drive
    w = np.array(
        [
            float(gm.no_load_speed(voltage if t.endswith("+") else -voltage))
            for gm, t in zip(d.motors, plant.tendon_names, strict=True)
        ]
    )
    v, *_ = np.linalg.lstsq(np.asarray(d.coupling.R), np.asarray(d.r_m) * w, rcond=None)
    return dict(zip(plant.joint_names, v.tolist(), strict=True))


# ---------------------------------------------------------------- (b) steps


@dataclass(frozen=True)
class StepMetrics:
    """A step response's timing [s] and errors [deg].

    reached: first time within BAND of the target (nan: never)
    rise95: first time at 95 % of the target (nan: never)
    settled: time after which it stays within BAND (nan: not at the end)
    overshoot: max(q) − target [deg]; final_error: q(end) − target [deg]
    """

    reached: float
    rise95: float
    settled: float
    overshoot: float
    final_error: float


def step_metrics(t: FloatArray, q: FloatArray, target: float, band: float = BAND) -> StepMetrics:
    """Metrics of a step response q(t) [rad] to ``target`` [rad] (definitions above and in
    :mod:`wristdyn.response_metrics`; the band is ``band`` × |target|)."""
    inside = inside_band(q, target, band * abs(target))
    return StepMetrics(
        first_time(t, inside),
        first_time(t, q >= 0.95 * target),
        settling_time(t, inside),
        float(rad2deg(np.max(q) - target)),
        float(rad2deg(q[-1] - target)),
    )


# ---------------------------------------------------------------- (c) sinusoids


@dataclass(frozen=True)
class SineMetrics:
    """Tracking of one axis: mean and max |q_ref − q| [deg], time of the max [s], peak
    joint speed [deg/s], fraction of the run with the pair voltage at its limit [1], the
    mean |speed| over those samples [deg/s] (nan: never at the limit), the tendon the pair
    has paid out by the end [mm] and the largest backlash it opened [deg at the joint]
    (see :func:`pair_payout`)."""

    mean_error: float
    max_error: float
    max_error_time: float
    peak_speed: float
    saturated_fraction: float
    saturated_speed: float
    payout_end: float
    backlash_max: float


def pair_payout(plant: Plant, tr: Trace, joint: str) -> tuple[FloatArray, FloatArray]:
    """Common mode of a joint's antagonistic pair: the tendon both motors have paid out,
    p = r_m (θ_m+ + θ_m−) [m] (the pair's total stretch is e+ + e− = −p − e0+ − e0−,
    whatever the joints do), and the backlash it opens once the pretension stretch is used
    up, b = max(0, p + e0+ + e0− + s+ + s−)/|R_jj| [rad at the joint] (a tendon is slack
    for e ≤ s, so both are inside a band of width b)."""
    d = plant.drive
    j = plant.joint_names.index(joint)
    tp, tm = plant.tendon_names.index(f"{joint}+"), plant.tendon_names.index(f"{joint}-")
    payout = d.r_m[tp] * tr[f"theta_m.{joint}+"] + d.r_m[tm] * tr[f"theta_m.{joint}-"]
    cables = [getattr(d.tendons[t], "tendon", d.tendons[t]) for t in (tp, tm)]
    offset = sum(float(c.e0) + float(c.s) for c in cables)
    backlash = np.maximum(0.0, payout + offset) / abs(float(d.coupling.R[tp, j]))
    return payout, backlash


def _pretension_stretch(plant: Plant, joint: str) -> float:
    """The pretension stretch −e0 − s of the joint's ``+`` tendon at home [m]."""
    t = plant.tendon_names.index(f"{joint}+")
    cable = getattr(plant.drive.tendons[t], "tendon", plant.drive.tendons[t])
    return -float(cable.e0) - float(cable.s)


def sine_metrics(plant: Plant, tr: Trace, joint: str, u_limit: float) -> SineMetrics:
    """:class:`SineMetrics` of ``joint`` in a closed-loop trace; u_limit [V]."""
    payout, backlash = pair_payout(plant, tr, joint)
    e = np.abs(rad2deg(tr[f"q_ref.{joint}"] - tr[f"q.{joint}"]))
    k = int(np.argmax(e))
    sat = np.abs(tr[f"u.{joint}+"]) >= u_limit * (1 - 1e-6)
    speed = np.abs(rad2deg(tr[f"v.{joint}"]))
    return SineMetrics(
        float(np.mean(e)),
        float(e[k]),
        float(tr.time[k]),
        float(np.max(speed)),
        float(np.mean(sat)),
        float(np.mean(speed[sat])) if sat.any() else math.nan,
        float(1000.0 * payout[-1]),
        float(rad2deg(np.max(backlash))),
    )


# ---------------------------------------------------------------- controllers


def controllers(plant: Plant) -> dict[str, Any]:
    """The three controllers compared: the joint cascade, the observer as the thesis
    designed it (poles at −α/3, no friction feedforward) and the adjusted observer
    (poles at −α/2, friction feedforward of the motors' Coulomb torque)."""
    gm = plant.drive.motors[0]
    u_coulomb = gm.motor.coulomb * gm.motor.R / gm.motor.Kt  # [V] breakaway voltage
    mx = joint_motor_model(plant, "X")
    # observer_controller takes one joint torque for all joints; this one gives X and Z
    # their motors' breakaway voltage (Y, with 3.5x the ratio, gets 1/3.5 of it)
    tau_ff = u_coulomb * mx.beta * mx.inertia
    return {
        "cascade": cascade_controller(plant),
        "observer_thesis": observer_controller(plant),
        "observer_adjusted": observer_controller(
            plant, friction_feedforward=tau_ff, pole_scale=ADJUSTED_POLE_SCALE
        ),
    }


LABELS = {
    "cascade": "PID cascade",
    "observer_thesis": "observer (thesis design)",
    "observer_adjusted": "observer (adjusted)",
}


# ---------------------------------------------------------------- the study


def run(out: Path, short: bool = False) -> dict[str, Any]:
    """All four parts; figures and the thesis-vs-wristdyn table into ``out``."""
    import matplotlib.pyplot as plt

    t_start = time.perf_counter()
    out = Path(out)
    rep = Report("3-DOF wrist: open loop, PID vs observer, sinusoids (thesis 5.6-5.7)")
    plant = rig_plant(RIG)
    smooth = rig_plant(RIG, smooth=True)
    u_lim = float(plant.drive.motors[0].voltage_limit)
    horizon = HORIZON[short]

    # (a) ------------------------------------------------------------------ open loop
    t0 = time.perf_counter()
    calib = {r.joint: r for r in no_load_speeds()}
    alone = {j: open_loop_run(smooth, (j,), voltage=u_lim) for j in AXES}
    common = open_loop_run(smooth, AXES, voltage=u_lim)
    rigid = rigid_tendon_speeds(plant, voltage=u_lim)
    _progress(f"open loop: alone and common input in {time.perf_counter() - t0:.1f} s")
    for j in AXES:
        rep.add(
            f"no_load_alone_{j}_deg_s",
            calib[j].model_deg_s,
            THESIS_NO_LOAD_DEG_S[j],
            f"deg/s; this axis's pair at ±10 V, others at 0 V (calibration.no_load_speeds; "
            f"the same run here: {rad2deg(alone[j].mean_speed[j]):.2f}); "
            f"63 % rise {1000 * alone[j].rise_time[j]:.0f} ms",
            label=f"10 V speed {j}, axis alone [deg/s]",
        )
    for j in AXES:
        rep.add(
            f"no_load_common_{j}_deg_s",
            rad2deg(common.mean_speed[j]),
            THESIS_NO_LOAD_DEG_S[j],
            f"deg/s; all pairs at ±10 V at once; rigid-tendon kinematics "
            f"{rad2deg(rigid[j]):.2f}; 63 % rise {1000 * common.rise_time[j]:.0f} ms",
            label=f"10 V speed {j}, common input [deg/s]",
        )
        rep.metrics[f"no_load_common_{j}_rigid_deg_s"] = rad2deg(rigid[j])
        rep.metrics[f"no_load_alone_{j}_rise_s"] = alone[j].rise_time[j]
    r_mat = np.asarray(plant.drive.coupling.R)
    rep.paragraph(
        "**Open loop.** Driven alone, each axis turns at the calibrated speed. Driven all at "
        "once (the thesis's 'common input', fig. 5.6.1) the distal axes change speed: the "
        "Z and X tendons pass over idlers on the proximal axes (coupling rows Z±: "
        f"{r_mat[2].tolist()}, X±: {r_mat[4].tolist()} m), so with rigid tendons a joint's "
        "speed is its motors' speed less the idler terms of the axes below it, "
        "v = R⁺ r_m ω_m (Y, the base, is unchanged). The thesis saw X and Z 'very similar' "
        "under common input, which needs routings without idler terms (tendons through the "
        "axes). Every axis reaches its speed within a few tens of ms (1/α = "
        f"{1000 / joint_motor_model(plant, 'X').alpha:.0f} ms, plus the tendons' elastic "
        "ringing): the motors' rotor inertia reflected through 107:1 and the pulleys is "
        "> 99.9 % of every joint's inertia (J_eq below), so neither Y's speed nor its lag "
        "comes from the link's inertia (thesis 5.6)."
    )

    # controllers, one compiled run each
    ctl = controllers(plant)
    sp = sensed_plant(plant)
    loops = {name: ClosedLoop(sp, c, SimOptions(n_sub=10)) for name, c in ctl.items()}
    x0 = plant.initial_state()

    # (b) ------------------------------------------------------------------ steps
    steps: dict[str, dict[str, Trace]] = {name: {} for name in loops}
    step_m: dict[str, dict[str, StepMetrics]] = {name: {} for name in loops}
    for name, loop in loops.items():
        for j in AXES:
            t0 = time.perf_counter()
            tr = loop.simulate(x0, step_reference(plant, {j: STEP}, horizon))
            steps[name][j] = tr
            m = step_metrics(tr.time, tr[f"q.{j}"], STEP)
            step_m[name][j] = m
            _progress(
                f"step 45° {j} {name}: reached {m.reached:.3f} s, settled {m.settled:.3f} s, "
                f"final error {m.final_error:+.2f}° ({time.perf_counter() - t0:.1f} s)"
            )
    band_deg = rad2deg(BAND * STEP)
    for j in AXES:
        for name in loops:
            m = step_m[name][j]
            rep.add(
                f"step_reached_{j}_{name}_s",
                m.reached,
                note=f"s; first time within {band_deg:.2f}° (2 %) of 45°; "
                f"95 % rise {m.rise95:.3f} s, settled {m.settled:.3f} s, "
                f"overshoot {m.overshoot:+.2f}°, final error {m.final_error:+.2f}°",
                label=f"45° step {j}: reached, {LABELS[name]} [s]",
            )
            rep.metrics[f"step_rise95_{j}_{name}_s"] = m.rise95
            rep.metrics[f"step_settled_{j}_{name}_s"] = m.settled
            rep.metrics[f"step_overshoot_{j}_{name}_deg"] = m.overshoot
            rep.metrics[f"step_final_error_{j}_{name}_deg"] = m.final_error
        pid, obs = step_m["cascade"][j], step_m["observer_adjusted"][j]
        rep.add(
            f"step_gain_reached_{j}_s",
            pid.reached - obs.reached,
            THESIS_STEP_GAIN if j == "X" else None,
            "s; t_reached(PID) − t_reached(adjusted observer); > 0: observer sooner",
            label=f"45° step {j}: observer sooner by (reached) [s]",
        )
        rep.add(
            f"step_gain_settled_{j}_s",
            pid.settled - obs.settled,
            THESIS_STEP_GAIN if j == "X" else None,
            "s; t_settled(PID) − t_settled(adjusted observer)",
            label=f"45° step {j}: observer sooner by (settled) [s]",
        )
    mx = joint_motor_model(plant, "X")
    rep.paragraph(
        "**45° step.** 'Reached' is the first time within 2 % (0.9°) of 45°; 'settled' the "
        "time after which the joint stays in that band. Both controllers saturate the pair "
        "at 10 V for most of the step, so the rise is set by the no-load speed (45° at "
        "58.5 °/s takes ≥ 0.77 s on X/Z, at 16.8 °/s ≥ 2.7 s on Y) and no controller can "
        "gain much there. The cascade's outer P gain and slow integral overshoot and creep "
        "back through the band; the observer has no integral. As the thesis designed it "
        f"(poles at −α/3 = {-mx.alpha / 3:.1f} 1/s, g1 = (α/3)²/β) it stalls short of the "
        "target on X and Z: the motors' Coulomb friction needs "
        f"{plant.drive.motors[0].motor.coulomb * plant.drive.motors[0].motor.R / plant.drive.motors[0].motor.Kt:.2f}"  # noqa: E501
        " V before they turn, which the small g1 only delivers a few degrees from the "
        "target, and the model-based estimate is biased by the same unmodelled friction. "
        "The adjusted observer (poles at −α/2, friction feedforward from ω̂, the thesis's "
        "'slight adjusting' and 'estimate of velocity ... used for the friction value') "
        "enters the band later than the cascade's overshooting first pass but settles much "
        "sooner; the thesis's 0.35 s lies between the two readings."
    )

    # (c) ------------------------------------------------------------------ sinusoids
    sines: dict[tuple[str, float], Trace] = {}
    sine_m: dict[tuple[str, float], dict[str, SineMetrics]] = {}
    for name, loop in loops.items():
        for w in OMEGAS:
            t0 = time.perf_counter()
            ref = sine_reference(plant, dict.fromkeys(AXES, SINE_AMPLITUDE), w, horizon)
            tr = loop.simulate(x0, ref)
            sines[(name, w)] = tr
            sine_m[(name, w)] = {j: sine_metrics(plant, tr, j, u_lim) for j in AXES}
            s = ", ".join(
                f"{j} {sine_m[(name, w)][j].mean_error:.2f}/{sine_m[(name, w)][j].max_error:.2f}°"
                for j in AXES
            )
            _progress(
                f"sine 90° at {w} rad/s {name}: mean/max |e| {s} ({time.perf_counter() - t0:.1f} s)"
            )
    # the coupling check: X and Z alone under the adjusted observer
    alone_sine: dict[str, SineMetrics] = {}
    for j in ("X", "Z"):
        ref = sine_reference(plant, {j: SINE_AMPLITUDE}, 0.261, horizon)
        tr = loops["observer_adjusted"].simulate(x0, ref)
        alone_sine[j] = sine_metrics(plant, tr, j, u_lim)
        _progress(
            f"sine 90° at 0.261 rad/s, {j} alone, observer_adjusted: mean/max |e| "
            f"{alone_sine[j].mean_error:.2f}/{alone_sine[j].max_error:.2f}°"
        )
    demand = rad2deg(SINE_AMPLITUDE * 0.261)
    for name in ("cascade", "observer_adjusted", "observer_thesis"):
        m = sine_m[(name, 0.261)]
        for j in AXES:
            rep.add(
                f"sine_0.261_mean_error_{j}_{name}_deg",
                m[j].mean_error,
                THESIS_SINE_MEAN[j],
                "deg; mean |q_ref − q| over the run",
                label=f"sine 0.261 rad/s mean |e| {j}, {LABELS[name]} [deg]",
            )
        for j in AXES:
            rep.add(
                f"sine_0.261_max_error_{j}_{name}_deg",
                m[j].max_error,
                THESIS_SINE_MAX[j],
                f"deg; at t = {m[j].max_error_time:.2f} s",
                label=f"sine 0.261 rad/s max |e| {j}, {LABELS[name]} [deg]",
            )
    for name in ("cascade", "observer_adjusted"):
        m = sine_m[(name, 0.261)]
        for j in AXES:
            rep.add(
                f"sine_0.261_percent_{j}_{name}",
                100 * m[j].mean_error / 360.0,
                THESIS_SINE_PERCENT[j],
                f"%; mean |e| / 360° as the thesis; of the 180° actually swept: "
                f"{100 * m[j].mean_error / 180.0:.2f} %",
                label=f"sine 0.261 rad/s mean |e| {j} as % of 360°, {LABELS[name]}",
            )
    for name in ("cascade", "observer_adjusted"):
        m = sine_m[(name, 1.0)]
        for j in AXES:
            rep.add(
                f"sine_1_mean_error_{j}_{name}_deg",
                m[j].mean_error,
                note=f"deg; max {m[j].max_error:.2f}°; demand 90 °/s exceeds every axis's "
                f"no-load speed; pair at 10 V {100 * m[j].saturated_fraction:.0f} % of the run",
                label=f"sine 1 rad/s mean |e| {j}, {LABELS[name]} [deg]",
            )
    for name in ("cascade", "observer_adjusted"):
        for j in AXES:
            m = sine_m[(name, 0.261)][j]
            rep.add(
                f"sine_0.261_peak_speed_{j}_{name}_deg_s",
                m.peak_speed,
                THESIS_NO_LOAD_DEG_S[j],
                f"deg/s (thesis: no-load speed); demand peak {demand:.1f} °/s; pair at 10 V "
                f"{100 * m.saturated_fraction:.0f} % of the run"
                + (
                    f", mean speed while at 10 V {m.saturated_speed:.2f} °/s (the peak is a "
                    "transient)"
                    if m.saturated_fraction > 0
                    else ""
                ),
                label=f"sine 0.261 rad/s peak speed {j}, {LABELS[name]} [deg/s]",
            )
    for j in ("X", "Z"):
        rep.add(
            f"sine_0.261_alone_mean_error_{j}_observer_adjusted_deg",
            alone_sine[j].mean_error,
            note=f"deg; {j} alone (other references 0), max {alone_sine[j].max_error:.2f}°, "
            f"backlash opened {alone_sine[j].backlash_max:.2f}°; all axes at once: "
            f"{sine_m[('observer_adjusted', 0.261)][j].mean_error:.2f}°",
            label=f"sine 0.261 rad/s mean |e| {j} driven alone, observer (adjusted) [deg]",
        )
    for name in loops:
        for j in AXES:
            m = sine_m[(name, 0.261)][j]
            rep.add(
                f"sine_0.261_backlash_{j}_{name}_deg",
                m.backlash_max,
                note=f"deg at the joint; the pair paid out {m.payout_end:+.3f} mm of tendon "
                f"(pretension stretch {2000 * abs(_pretension_stretch(plant, j)):.2f} mm per pair)",
                label=f"sine 0.261 rad/s backlash opened {j}, {LABELS[name]} [deg]",
            )
    for key, m in sine_m.items():
        for j in AXES:
            rep.metrics[f"sine_{key[1]:g}_saturated_fraction_{j}_{key[0]}"] = m[
                j
            ].saturated_fraction
            rep.metrics[f"sine_{key[1]:g}_saturated_speed_{j}_{key[0]}_deg_s"] = m[
                j
            ].saturated_speed
            rep.metrics[f"sine_{key[1]:g}_mean_error_{j}_{key[0]}_deg"] = m[j].mean_error
            rep.metrics[f"sine_{key[1]:g}_max_error_{j}_{key[0]}_deg"] = m[j].max_error
            rep.metrics[f"sine_{key[1]:g}_payout_{j}_{key[0]}_mm"] = m[j].payout_end
            rep.metrics[f"sine_{key[1]:g}_backlash_{j}_{key[0]}_deg"] = m[j].backlash_max
    rep.paragraph(
        f"**Sinusoids.** At 0.261 rad/s the 90° sinusoid asks for {demand:.1f} °/s at its "
        "zero crossings: below X's and Z's 58.5 °/s, above Y's 16.8 °/s, so Y's pair sits "
        "at 10 V around every zero crossing, Y falls behind at its no-load speed and "
        "catches up only after the reference turns (its largest error comes a few seconds "
        "after a zero crossing) - the thesis's explanation holds, as a speed limit rather "
        "than an inertia effect. X and Z track to a few degrees. Under the cascade their "
        "largest error comes right at the start, when the reference starts at full speed "
        "from rest: the outer loop's velocity lag v/Kp before its integral catches up (the "
        "thesis also found its 4.57° 'at the beginning of the simulation before the "
        "manipulator begins to move'; its 't = .4234 milliseconds' can only be seconds). "
        "Under the per-joint observer X and Z also carry the coupling of the axes below "
        "them: the idler terms move a distal joint when a proximal one turns, and the "
        "observer, unlike the cascade's motor references, does not compensate it (X driven "
        "alone tracks like Z alone; X gets Z's and Y's terms, Z only Y's). The observer "
        "also loses the pretension: it drives a pair with +u and −u, and the motor reeling "
        "in against the tension turns slower than the unloaded one paying out, so the pair "
        "pays out tendon every time it moves until both tendons go slack around the joint "
        "(backlash rows); the cascade's per-motor speed loops keep the two motors' travel "
        "equal and hold it, except where the pair is saturated (Y). "
        "At 1 rad/s (90 °/s) every axis saturates, and X is slower than Z: in phase with "
        "Y and Z, X's motors also pay out the idler terms of both axes below it (as under "
        "the common input), so even the cascade, which commands those terms, runs out of "
        "voltage. The thesis's percentages divide the mean error by 360°, though the "
        "sinusoid sweeps 180°."
    )

    # (d) ------------------------------------------------------------------ chapter 5 numbers
    models = {j: joint_motor_model(plant, j) for j in AXES}
    gm = plant.drive.motors[0]
    for j in AXES:
        mdl = models[j]
        rep.add(
            f"alpha_{j}_per_s",
            mdl.alpha,
            -42.34,
            f"1/s; 2ηN²KtKe/(Rρ²J_eq), J_eq {mdl.inertia:.4g} kg m² of which the links "
            f"{100 * (1 - 2 * plant.drive.output_inertia[0] / mdl.ratio**2 / mdl.inertia):.3f}"
            " %; thesis: KtKe/(J_rotor R) = 42.34, printed negative (unstable open loop), "
            f"no gearhead efficiency (η = {gm.gearbox.efficiency:g})",
            label=f"α {j} [1/s]",
        )
    for j in AXES:
        mdl = models[j]
        rotor = mdl.beta * gm.ratio / mdl.ratio
        rep.add(
            f"beta_{j}",
            mdl.beta,
            3257.1,
            f"rad/(V s²) at the joint; referred to a motor rotor (× N/ρ) {rotor:.1f} = "
            f"η·Kt/(J_rotor R); the thesis's 3257.1 is the bare rotor's Kt/(J R), "
            "in rotor coordinates",
            label=f"β {j} [rad/(V s²)]",
        )
    obs = ObserverController.design(
        mx.alpha, mx.beta, [-mx.alpha / 3] * 2, [-mx.alpha / 3] * 2, ts=1e-3
    )
    to_rotor = mx.ratio / gm.ratio  # joint rad per rotor rad
    rep.add(
        "g1_X",
        obs.feedback_gain[0],
        0.0611,
        "V/rad (joint); thesis design (double pole −α/3) on X's model, (α/3)²/β; per "
        f"rotor radian {obs.feedback_gain[0] * to_rotor:.4f} = η x the printed "
        "(42.34/3)²/3257.1",
        label="g1 X [V/rad]",
    )
    rep.add(
        "g2_X",
        obs.feedback_gain[1],
        -0.008,
        f"V s/rad (joint); (â1 − α)/β = −α/(3β): per rotor radian "
        f"{obs.feedback_gain[1] * to_rotor:.4f}; the printed −0.008 ≈ â1/β = −0.0087 with "
        "the printed α < 0. g2 < 0 is positive speed feedback: the design slows the "
        "open-loop pole −α to −α/3",
        label="g2 X [V s/rad]",
    )
    a2, a1, a0 = 6.9e-4, 1.3382, 57.641
    # Routh on a2 s² + a1 s + (a0 + Kp): first column a2, a1, a0 + Kp, all > 0 for Kp > 0
    kps = np.logspace(0, 7, 50)
    stable = all(np.all(np.roots([a2, a1, a0 + k]).real < 0) for k in kps)
    k_complex = a1**2 / (4 * a2) - a0
    rows = {r.name: r for r in reference_rows()}
    sampled = rows["ch5 sampled Kcr (printed plant)"]
    rep.add(
        "routh_kcr_continuous",
        math.inf if stable else math.nan,
        57.64,
        "V s/rad; 6.9e-4 s² + 1.3382 s + 57.641 + Kp: Routh column 6.9e-4, 1.3382, "
        f"57.641 + Kp > 0 for every Kp > 0 (roots checked for Kp up to 1e7; complex above "
        f"Kp = {k_complex:.0f}, always damped); the printed s⁰ entry "
        "(1.3382·57.641 − 6.9e-5 Kp)/1.3382 is not a Routh entry and 57.64 is just the "
        "constant coefficient (then 57.641 + 57.64 = 115.28)",
        label="Routh critical gain Kcr, continuous",
    )
    rep.add(
        "routh_kcr_sampled",
        sampled.recomputed,
        57.64,
        "V s/rad; a finite Kcr exists only with the 1 kHz ZOH and the 5th-order "
        "Butterworth tach filter in the loop (wristdyn.control.reference_values)",
        label="critical gain Kcr, sampled loop",
    )
    s2 = rows["ch5 motor TF s^2 coefficient tau_a*tau_m"]
    rep.add(
        "tf_s2_coefficient",
        s2.recomputed,
        "6.9e-4 / 6.9e-5",
        "s²; the equation prints 6.9e-4, the Routh array 6.9e-5; τaτm from table 5.3.1 "
        f"(b = 4.85e-7) is {s2.recomputed:.3g}, with b = 3.85e-7 (which reproduces every "
        "printed coefficient) 6.99e-4",
        label="motor TF s² coefficient τaτm [s²]",
    )
    rep.add(
        "ziegler_nichols_ti",
        0.5 * 0.0031,
        0.00165,
        "s; Ti = 0.5 Pcr with the printed Pcr = 0.0031 (0.5·2π/2000 = "
        f"{0.5 * 2 * math.pi / 2000:.5f}); 0.00165 is 0.5·0.0033. Pcr itself comes from a "
        "real root of the characteristic polynomial, not an oscillation",
        label="ZN Ti = 0.5 Pcr [s]",
        fmt=".4g",
    )
    rep.paragraph(
        "**Chapter 5 numbers.** The thesis's α = −42.34 and β = 3257.1 are KtKe/(JR) and "
        "Kt/(JR) of the bare LO-COG rotor in rotor coordinates, with the sign of chapter 2 "
        "(a negative α is an unstable open loop). The joint model of wristdyn works at the "
        "joint: the rotor inertia is reflected through the gearhead and the pulley ratio "
        "(and dominates), the gearhead efficiency scales both α and β, and β is divided by "
        "N/ρ. The Routh 'critical gain' of a 2nd-order polynomial does not exist; "
        "Ziegler-Nichols then has nothing to tune on, and the printed PID gains (Kp "
        "34.58, Ti .00165, Td 3.875e-4) cannot be used as such: the cascade here is "
        "designed on the model (wristdyn.closed_loop.default_cascade)."
    )

    # ------------------------------------------------------------------ figures
    _plot_open_loop(plt, out, common, alone, plant.joint_names)
    _plot_steps(plt, out, steps, min(horizon, 6.0))
    for w in OMEGAS:
        _plot_sine(plt, out, sines, w)
    _plot_y_saturation(plt, out, sines, u_lim)
    rep.metrics["horizon_s"] = horizon
    rep.metrics["runtime_s"] = time.perf_counter() - t_start
    _progress(f"done in {rep.metrics['runtime_s']:.1f} s")
    return rep.write(out)


COLORS = {"cascade": "C0", "observer_thesis": "C2", "observer_adjusted": "C3"}


def _plot_open_loop(
    plt: Any, out: Path, common: OpenLoopRun, alone: dict[str, OpenLoopRun], names: tuple[str, ...]
) -> None:
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for k, j in enumerate(names):
        ax.plot(common.time, rad2deg(common.speed[:, k]), color=f"C{k}", label=f"{j} common input")
        ax.plot(
            alone[j].time, rad2deg(alone[j].speed[:, k]), color=f"C{k}", ls=":", label=f"{j} alone"
        )
    ax.set_xlabel("time [s]")
    ax.set_ylabel("joint speed [deg/s]")
    ax.set_title("10 V open loop: all pairs at once (solid), one axis alone (dotted)")
    ax.legend(fontsize=8)
    save_figure(fig, out / "open_loop_10V.png")


def _plot_steps(plt: Any, out: Path, steps: dict[str, dict[str, Trace]], t_end: float) -> None:
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), sharey=True)
    for ax, j in zip(axes, AXES, strict=True):
        for name, trs in steps.items():
            tr = trs[j]
            keep = tr.time <= t_end
            ax.plot(
                tr.time[keep], rad2deg(tr[f"q.{j}"][keep]), color=COLORS[name], label=LABELS[name]
            )
        ax.axhspan(45 * (1 - BAND), 45 * (1 + BAND), color="0.85")
        ax.axhline(45.0, color="k", lw=0.8)
        ax.set_title(f"45° step, axis {j}")
        ax.set_xlabel("time [s]")
    axes[0].set_ylabel("joint angle [deg]")
    axes[0].legend(fontsize=8, loc="lower right")
    save_figure(fig, out / "step_responses.png")


def _plot_sine(plt: Any, out: Path, sines: dict[tuple[str, float], Trace], w: float) -> None:
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for row, j in enumerate(AXES):
        ref_tr = sines[("cascade", w)]
        axes[row, 0].plot(
            ref_tr.time, rad2deg(ref_tr[f"q_ref.{j}"]), "k", lw=0.8, label="reference"
        )
        for name in ("cascade", "observer_adjusted"):
            tr = sines[(name, w)]
            axes[row, 0].plot(
                tr.time, rad2deg(tr[f"q.{j}"]), color=COLORS[name], label=LABELS[name]
            )
            axes[row, 1].plot(
                tr.time,
                rad2deg(tr[f"q_ref.{j}"] - tr[f"q.{j}"]),
                color=COLORS[name],
                label=LABELS[name],
            )
        axes[row, 0].set_ylabel(f"{j} [deg]")
        axes[row, 1].set_ylabel(f"error {j} [deg]")
    axes[0, 0].legend(fontsize=8)
    axes[0, 0].set_title(f"90° sinusoid at {w} rad/s, all axes at once")
    axes[0, 1].set_title("error q_ref − q")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    save_figure(fig, out / f"sine_{str(w).replace('.', 'p')}.png")


def _plot_y_saturation(
    plt: Any, out: Path, sines: dict[tuple[str, float], Trace], u_lim: float
) -> None:
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    tr = sines[("cascade", 0.261)]
    demand = rad2deg(np.gradient(tr["q_ref.Y"], tr.time))
    a1.plot(tr.time, demand, "k", lw=0.8, label="reference speed")
    for name in ("cascade", "observer_adjusted"):
        t2 = sines[(name, 0.261)]
        a1.plot(t2.time, rad2deg(t2["v.Y"]), color=COLORS[name], label=LABELS[name])
        a2.plot(t2.time, t2["u.Y+"], color=COLORS[name], label=LABELS[name])
    for s in (-1, 1):
        a1.axhline(s * THESIS_NO_LOAD_DEG_S["Y"], color="0.5", ls="--", lw=0.8)
        a2.axhline(s * u_lim, color="0.5", ls="--", lw=0.8)
    a1.set_ylabel("Y speed [deg/s]")
    a1.set_title("Y at 0.261 rad/s: demand 23.5 °/s vs no-load 16.8 °/s (dashed)")
    a1.legend(fontsize=8)
    a2.set_ylabel("u Y+ [V]")
    a2.set_xlabel("time [s]")
    save_figure(fig, out / "sine_Y_saturation.png")


if __name__ == "__main__":
    from wristdyn.study import study_main

    study_main(__file__, __doc__)
