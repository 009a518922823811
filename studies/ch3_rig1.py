"""Study: rig 1 (the 1-DOF tendon rig, thesis 3.3-3.8) — PID cascade vs observer, tendon
slack, and the Routh / Ziegler–Nichols numbers of thesis 3.5.

* **Position PID by Ziegler–Nichols on the model** (thesis 3.7 tuned the position PID by
  ZN on the rig: P only, raise Kp to sustained oscillation, read Kcr and Pcr). The
  linearised sampled cascade (joint model θ̇ = ω, ω̇ = −αω + βu of
  :func:`wristdyn.closed_loop.joint_motor_model`, ZOH at 1 kHz, per-motor velocity PI of
  :func:`wristdyn.closed_loop.default_cascade` on the 5th-order Butterworth-filtered tach,
  outer P on the pot; dead zone, saturation and friction left out) has the
  characteristic polynomial

      P(z) = D·D_c·D_F + N_c·N_ω·N_F + Kp·N_c·N_q·D_F,

  with G_q = N_q/D and G_ω = N_ω/D the ZOH plant (u → θ, u → ω), C = N_c/D_c the
  velocity PI and F = N_F/D_F the filter. Kcr is the smallest Kp with a root on |z| = 1,
  Pcr = 2π·Ts/|arg z_cr|, and ZN (thesis table 3.5.2) gives Kp = 0.6 Kcr, Ti = Pcr/2,
  Td = Pcr/8. The thesis's final Ti = .032 s and Td = .008 s are exactly ZN for
  Pcr = 0.064 s; its Kp = .02 is in unstated units.
* **PID vs observer** on the 45° step (thesis 3.7-3.8): the ZN cascade (dead zone ±0.25°,
  ±10 V) against the observer + state feedback with poles at −α/3 of the physical joint
  model, with and without friction feedforward (CLM sign law sized to the Coulomb torque
  the joint sees: joint kinetic friction + Σ η N T_c of the two gearmotors).
* **Tendon slack** (thesis 3.3, 3.7): a residual slack s per tendon (slack that appears
  after pretensioning: the plant is built pretensioned, s enters through the parameter
  vector) is swept without and with the TSAS spring, for the end-anchored pair (2
  tendons, 4 pulleys, free length L) and for the conventional single tendon over the main
  pulley. The conventional routing is modelled (assumption) as a tendon whose stretching
  length is the whole run motor pulley → main pulley → motor pulley, L_c = 2L + π r_j:
  stiffness k·L/L_c and slack s·L_c/L (slack from creep and settling grows with the free
  length); slipping over the main pulley is not modelled.

Run alone: ``python studies/ch3_rig1.py --out results [--short]``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import scipy.signal as sig

from wristdyn.closed_loop import (
    CascadeGains,
    cascade_controller,
    default_cascade,
    joint_motor_model,
    rig_plant,
    sensed_plant,
    step_reference,
)
from wristdyn.control import ButterworthLowpass, ObserverController
from wristdyn.control.observer import FrictionFeedforward, motor_plant, zoh
from wristdyn.control.tuning import SampledLoop, routh_array, ziegler_nichols
from wristdyn.exceptions import ConvergenceError
from wristdyn.friction._rig1 import RIG1_KINETIC
from wristdyn.params import NamedVector
from wristdyn.plant import Plant
from wristdyn.response_metrics import (
    first_time,
    inside_band,
    overshoot_percent,
    rise_time,
    settling_time,
)
from wristdyn.rigs import get_rig
from wristdyn.simulation import ClosedLoop, Controller, SimOptions
from wristdyn.study import Report, save_figure
from wristdyn.units import deg2rad, rad2deg

RIG = "tendon_rig_1dof"
#: the step of thesis 3.7-3.8 and 4.5 [deg]
STEP_DEG = 45.0
#: derivative-gain limit N of the position PID [1] — assumption (Tf = Td/N)
DERIVATIVE_LIMIT = 10.0
#: smoothing speed of the observer's friction-feedforward sign [rad/s] (the value of
#: :func:`wristdyn.closed_loop.observer_controller`)
FF_WIDTH = 1e-2
#: thesis 3.7 position PID: Kp (unstated units), Ti [s], Td [s]
THESIS_KP, THESIS_TI, THESIS_TD = 0.02, 0.032, 0.008
#: band around the target that counts as "reached" [deg]
REACHED_DEG = 1.0
#: step-response window for the PID/observer comparison [s]
STEP_WINDOW = 2.0


# ----------------------------------------------------------------------------- tuning


@dataclasses.dataclass(frozen=True)
class PositionLoopZN:
    """Ziegler–Nichols on the linearised sampled position loop.

    kcr: critical gain [(rad/s)/rad]; pcr: critical period [s]
    kp [(rad/s)/rad], ti [s], td [s]: the ZN PID settings
    """

    kcr: float
    pcr: float
    kp: float
    ti: float
    td: float


def position_loop(plant: Plant, gains: CascadeGains, ts: float = 1e-3) -> SampledLoop:
    """``P(z) = P0(z) + Kp·P1(z)`` of the linearised cascade (module docstring), as a
    :class:`~wristdyn.control.tuning.SampledLoop` with num = P1, den = P0.

    plant: rig-1 plant; gains: its cascade (the velocity PI of the first motor stands for
    the pair); ts: sample time [s]
    """
    mdl = joint_motor_model(plant, plant.joint_names[0])
    a, b, _ = motor_plant(mdl.alpha, mdl.beta)
    phi, gam = zoh(a, b, ts)
    n_q, den = sig.ss2tf(phi, gam.reshape(2, 1), np.array([[1.0, 0.0]]), np.zeros((1, 1)))
    n_w, _ = sig.ss2tf(phi, gam.reshape(2, 1), np.array([[0.0, 1.0]]), np.zeros((1, 1)))
    vel = gains.velocity[0]
    # backward-Euler PI: C(z) = Kp_v [(1 + Ts/Ti) z − 1]/(z − 1)
    n_c = vel.kp * np.array([1.0 + ts / vel.ti, -1.0])
    d_c = np.array([1.0, -1.0])
    b_f, a_f = ButterworthLowpass(fs=1.0 / ts).transfer_function()
    p0 = np.polyadd(np.polymul(np.polymul(den, d_c), a_f), np.polymul(np.polymul(n_c, n_w[0]), b_f))
    p1 = np.polymul(np.polymul(n_c, n_q[0]), a_f)
    return SampledLoop(num=np.asarray(p1, dtype=float), den=np.asarray(p0, dtype=float), ts=ts)


def position_loop_zn(plant: Plant, gains: CascadeGains | None = None) -> PositionLoopZN:
    """Kcr, Pcr of :func:`position_loop` by scan and bisection on max|z|, and ZN PID.

    The loop has a root at z = 1 for Kp = 0 (the position integrator); the scan starts at
    the first gain where all roots are strictly inside the unit circle.
    """
    loop = position_loop(plant, gains or default_cascade(plant))
    ks = np.geomspace(1e-2, 1e5, 1500)
    rho = np.array([loop.spectral_radius(float(k)) for k in ks])
    inside = rho < 1.0
    if not inside.any():
        raise ConvergenceError("position_loop_zn: the linearised loop is never stable")
    first = int(np.argmax(inside))
    rest = np.flatnonzero(~inside[first:])
    if rest.size == 0:
        raise ConvergenceError("position_loop_zn: no critical gain below 1e5")
    lo, hi = float(ks[first + rest[0] - 1]), float(ks[first + rest[0]])
    while hi - lo > 1e-10 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if loop.spectral_radius(mid) >= 1.0 else (mid, hi)
    z = np.roots(loop.closed_loop_poly(hi))
    zc = z[np.argmin(np.abs(np.abs(z) - 1.0))]
    pcr = 2.0 * math.pi * loop.ts / abs(float(np.angle(zc)))
    zn = ziegler_nichols(hi, pcr)
    return PositionLoopZN(kcr=hi, pcr=pcr, kp=zn.kp, ti=zn.ti, td=zn.td)


def zn_cascade(plant: Plant, zn: PositionLoopZN | None = None) -> CascadeGains:
    """The default cascade with its position PID replaced by the ZN settings (derivative
    filter N = :data:`DERIVATIVE_LIMIT`; output limit of the default kept)."""
    base = default_cascade(plant)
    zn = zn or position_loop_zn(plant, base)
    pos = tuple(
        dataclasses.replace(p, kp=zn.kp, ti=zn.ti, td=zn.td, n=DERIVATIVE_LIMIT)
        for p in base.position
    )
    return dataclasses.replace(base, position=pos)


# ------------------------------------------------------------------------- observer


def pair_tendons(plant: Plant) -> list[int]:
    """Indices of the antagonistic pair anchored on the (single) joint's pulley."""
    joint = plant.joint_names[0]
    drives = plant.drive.coupling.drives or ()
    return [t for t, d in enumerate(drives) if d == joint]


def coulomb_at_joint(plant: Plant) -> float:
    """Coulomb torque the joint sees while driven [N m]: joint kinetic friction plus
    Σ η N T_c of its gearmotors (motor friction through the gearbox, forward efficiency).
    """
    j = plant.joint_names[0]
    p = plant.parameters()
    total = p[f"joint.{j}.coulomb"]
    for t in pair_tendons(plant):
        gm = plant.drive.motors[t]
        total += gm.gearbox.efficiency * gm.ratio * gm.motor.coulomb
    return float(total)


def rig_observer(plant: Plant, coulomb: float) -> tuple[Controller, float]:
    """Observer + state feedback for the rig's joint (poles at −α/3 of the physical
    joint model), the feedforward coefficient c_ff [V] as the controller parameter.

    coulomb: Coulomb torque at the joint the feedforward cancels [N m]
    Returns the Controller (reference ``q_ref.<joint>`` [rad]) and c_ff [V] for it.
    """
    joint = plant.joint_names[0]
    mdl = joint_motor_model(plant, joint)
    c_ff = coulomb / (mdl.beta * mdl.inertia)  # β J_eq u is the torque of u at the joint
    pole = -mdl.alpha / 3.0
    ctl = ObserverController.design(
        mdl.alpha,
        mdl.beta,
        [pole, pole],
        [pole, pole],
        ts=1e-3,
        friction=FrictionFeedforward(gain=c_ff, law="sign", width=FF_WIDTH),
    )
    xc = ca.SX.sym("xc", 2)
    y = ca.SX.sym("y", plant.n + plant.m)
    r = ca.SX.sym("r", 1)
    pc = ca.SX.sym("pc", 1)
    x_next, uj = ctl.step(xc, r[0], y[0], p={"c_ff": pc[0]})
    u = [ca.SX(0)] * plant.m
    for t in pair_tendons(plant):
        u[t] = float(np.sign(plant.drive.coupling.R[t, 0])) * uj
    step = ca.Function(
        "rig1_observer",
        [xc, y, r, pc],
        [x_next, ca.vertcat(*u)],
        ["xc", "y", "r", "pc"],
        ["xc_next", "u"],
    )
    return (
        Controller(
            step=step,
            states=((f"theta_hat.{joint}", "rad"), (f"omega_hat.{joint}", "rad/s")),
            references=((f"q_ref.{joint}", "rad"),),
            params=NamedVector(["c_ff"], [c_ff], ["V"]),
            ts=1e-3,
            name="rig1_observer",
        ),
        c_ff,
    )


# -------------------------------------------------------------------------- metrics


def step_metrics(t: np.ndarray, q: np.ndarray, target: float, band: float) -> dict[str, float]:
    """Step figures: rise time 10→90 % [s], overshoot [% of target], time to reach the
    band ±band around the target [s] (nan: never), settling time (last entry into the
    band) [s] (nan: not settled at the end), final error mean |q − target| over the last
    10 % of the window [deg].

    t: time [s]; q: response [deg]; target: step [deg]; band: [deg]
    (definitions: :mod:`wristdyn.response_metrics`)
    """
    inside = inside_band(q, target, band)
    n_tail = max(1, len(t) // 10)
    return {
        "rise_time": rise_time(t, q, target),
        "overshoot": overshoot_percent(q, target),
        "reach_time": first_time(t, inside),
        "settling_time": settling_time(t, inside),
        "final_error": float(np.mean(np.abs(q[-n_tail:] - target))),
    }


def tail_metrics(t: np.ndarray, q: np.ndarray, target: float, t_from: float) -> dict[str, float]:
    """Limit-cycle figures after t_from [s]: peak-to-peak of q [deg] and RMS of q − target
    [deg]. t: time [s]; q: response [deg]; target [deg]."""
    m = t >= t_from
    return {
        "p2p": float(np.ptp(q[m])),
        "rms_error": float(np.sqrt(np.mean((q[m] - target) ** 2))),
    }


# ---------------------------------------------------------------------------- sweep


def routing_sets(plant: Plant, slacks: list[float]) -> tuple[list[dict[str, float]], float]:
    """Parameter sets: end-anchored for each slack, then conventional for each slack.

    slacks: residual slack per tendon of the end-anchored pair [m]
    Returns the sets and the length ratio L_c/L [1].
    """
    rig = get_rig(RIG)
    r_j = rig.pulley_pitch_radius
    ratio = (2.0 * rig.tendon_free_length + math.pi * r_j) / rig.tendon_free_length
    p = plant.parameters()
    sets: list[dict[str, float]] = []
    for conventional in (False, True):
        for s in slacks:
            d: dict[str, float] = {}
            for t in plant.tendon_names:
                k = p[f"tendon.{t}.k"]
                d[f"tendon.{t}.k"] = k / ratio if conventional else k
                d[f"tendon.{t}.slack"] = s * ratio if conventional else s
            sets.append(d)
    return sets, ratio


# ------------------------------------------------------------------------------ run


def run(out: Path, short: bool = False) -> dict[str, Any]:
    """PID vs observer step, slack sweep (TSAS × routing), Routh/ZN tables."""
    import matplotlib.pyplot as plt

    out = Path(out)
    rep = Report("Rig 1 (thesis 3.3-3.8): PID vs observer, tendon slack, Routh/ZN")
    slacks_mm = [0.0, 0.5, 2.0] if short else [0.0, 0.1, 0.2, 0.5, 1.0, 2.0]
    horizon = 3.0 if short else 6.0
    t_tail = 1.0
    slacks = [1e-3 * s for s in slacks_mm]

    pl_tsas = rig_plant(RIG)
    pl_bare = rig_plant(RIG, tsas_take_up=0.0)
    t0 = time.perf_counter()
    zn = position_loop_zn(pl_tsas)
    gains = zn_cascade(pl_tsas, zn)
    print(
        f"[ch3_rig1] ZN on the linearised loop: Kcr {zn.kcr:.4g} (rad/s)/rad, "
        f"Pcr {zn.pcr:.4g} s ({time.perf_counter() - t0:.1f} s)"
    )
    joint = pl_tsas.joint_names[0]
    ref = step_reference(pl_tsas, {joint: deg2rad(STEP_DEG)}, horizon)
    opts = SimOptions(n_sub=10)

    # ---- slack sweep: one batch per plant (TSAS or not), anchored + conventional sets
    sweep: dict[tuple[bool, bool], list[dict[str, float]]] = {}
    traces_1mm: dict[tuple[bool, bool], Any] = {}
    step_pid = None
    for tsas, pl in ((False, pl_bare), (True, pl_tsas)):
        sets, ratio = routing_sets(pl, slacks)
        loop = ClosedLoop(sensed_plant(pl), cascade_controller(pl, gains), opts)
        t0 = time.perf_counter()
        trs = loop.simulate_batch(pl.initial_state(), ref, sets)
        print(
            f"[ch3_rig1] slack sweep, {'TSAS' if tsas else 'no TSAS'}: {len(trs)} runs of "
            f"{horizon:g} s in {time.perf_counter() - t0:.1f} s"
        )
        for conventional in (False, True):
            rows = []
            for i, s in enumerate(slacks):
                tr = trs[i + (len(slacks) if conventional else 0)]
                q = rad2deg(tr[f"q.{joint}"])
                m = tail_metrics(tr.time, q, STEP_DEG, t_tail)
                m["slack"] = s
                rows.append(m)
                if abs(s - slacks[-1]) < 1e-12:
                    traces_1mm[(tsas, conventional)] = tr
                if tsas and not conventional and s == 0.0:
                    step_pid = tr
                print(
                    f"[ch3_rig1]   {'TSAS' if tsas else 'bare'} "
                    f"{'conventional' if conventional else 'anchored'} slack {1e3 * s:g} mm: "
                    f"p2p {m['p2p']:.3f} deg, rms {m['rms_error']:.3f} deg"
                )
            sweep[(tsas, conventional)] = rows
    assert step_pid is not None

    # ---- observer runs (no feedforward, feedforward) on the default rig
    tau_c = coulomb_at_joint(pl_tsas)
    obs, c_ff = rig_observer(pl_tsas, tau_c)
    k_obs = round(STEP_WINDOW / 1e-3)
    t0 = time.perf_counter()
    obs_loop = ClosedLoop(sensed_plant(pl_tsas), obs, opts)
    obs_runs = obs_loop.simulate_batch(
        pl_tsas.initial_state(),
        ref[:k_obs],
        [pl_tsas.parameters()] * 2,
        PC=[{"c_ff": 0.0}, {"c_ff": c_ff}],
    )
    print(f"[ch3_rig1] observer, without/with feedforward: {time.perf_counter() - t0:.1f} s")
    k_win = k_obs
    step: dict[str, dict[str, float]] = {}
    curves: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for label, tr in (
        ("pid", step_pid),
        ("observer", obs_runs[0]),
        ("observer_ff", obs_runs[1]),
    ):
        t = tr.time[:k_win]
        q = rad2deg(tr[f"q.{joint}"][:k_win])
        step[label] = step_metrics(t, q, STEP_DEG, REACHED_DEG)
        curves[label] = (t, q)
        print(f"[ch3_rig1]   {label}: {step[label]}")

    # ---- table: ZN of the position loop
    rep.add(
        "position_kcr",
        zn.kcr,
        f"{THESIS_KP / 0.6:.4g} (implied: Kp/0.6)",
        "(rad/s)/rad; linearised sampled cascade (module docstring). Thesis: Kp .02 = 0.6 Kcr "
        "in unstated units",
        label="position loop Kcr",
    )
    rep.add(
        "position_pcr",
        zn.pcr,
        f"{THESIS_TI / 0.5:.4g} (implied)",
        "s; thesis value implied by its Ti = .032 = Pcr/2 and Td = .008 = Pcr/8",
        label="position loop Pcr [s]",
    )
    rep.add("position_kp", zn.kp, THESIS_KP, "(rad/s)/rad; 0.6 Kcr", label="position PID Kp")
    rep.add("position_ti", zn.ti, THESIS_TI, "s; 0.5 Pcr", label="position PID Ti [s]")
    rep.add("position_td", zn.td, THESIS_TD, "s; 0.125 Pcr", label="position PID Td [s]")
    # ---- PID vs observer
    mdl = joint_motor_model(pl_tsas, joint)
    rep.add(
        "joint_alpha",
        mdl.alpha,
        -103.74,
        "1/s; joint model 2ηN²KtKe/(Rρ²J_eq), J_eq with both reflected rotors; the thesis's "
        "value is the bare motor KtKe/(J_rotor R), printed negative",
        label="α of the joint [1/s]",
    )
    rep.add(
        "joint_beta",
        mdl.beta,
        3772.0,
        "rad/(V s²); 2ηNKt/(RρJ_eq) at the joint; the thesis's Kt/(J_rotor R) is at the motor "
        "shaft, before the 65.5:1 gearbox",
        label="β of the joint [rad/(V s²)]",
    )
    rep.add(
        "ff_torque",
        tau_c,
        None,
        f"N m; joint kinetic 0.0023 + Σ η N T_c of the gearmotors: the gearmotors' own friction "
        f"is {(tau_c - RIG1_KINETIC) / RIG1_KINETIC:.0f}x the shaft's",
        label="Coulomb torque at the joint (feedforward)",
    )
    names = {"pid": "PID (ZN cascade)", "observer": "observer", "observer_ff": "observer + ff"}
    thesis_text = {
        ("pid", "overshoot"): "fig. 3.8.3",
        ("observer", "overshoot"): "none (fig. 3.8.2)",
        ("observer_ff", "overshoot"): "small (fig. 3.8.3)",
        ("observer_ff", "reach_time"): "faster than PID",
    }
    for label, m in step.items():
        for key, unit in (
            ("rise_time", "s; 10→90 %"),
            ("overshoot", "% of 45°"),
            ("reach_time", f"s; first time within ±{REACHED_DEG:g}° of 45°"),
            ("settling_time", f"s; last entry into ±{REACHED_DEG:g}°"),
            ("final_error", f"deg; mean error over the last 10 % of {STEP_WINDOW:g} s"),
        ):
            rep.add(
                f"{label}_{key}",
                m[key],
                thesis_text.get((label, key)),
                unit,
                label=f"{names[label]}: {key.replace('_', ' ')}",
            )
    # ---- slack sweep
    cases = {
        (False, False): "anchored, no TSAS",
        (True, False): "anchored, TSAS",
        (False, True): "conventional, no TSAS",
        (True, True): "conventional, TSAS",
    }
    for case, name in cases.items():
        for m in sweep[case]:
            tag = f"{'tsas' if case[0] else 'bare'}_{'conv' if case[1] else 'anch'}"
            s_mm = 1e3 * m["slack"]
            rep.add(
                f"p2p_{tag}_{s_mm:g}mm",
                m["p2p"],
                "unstable for any slack (3.3)" if (not case[0] and s_mm > 0) else None,
                f"deg; peak-to-peak of the shaft angle after {t_tail:g} s",
                label=f"{name}, slack {s_mm:g} mm: limit cycle p2p [deg]",
            )
            rep.add(
                f"rms_{tag}_{s_mm:g}mm",
                m["rms_error"],
                None,
                "deg; RMS of θ − 45° after the transient",
                label=f"{name}, slack {s_mm:g} mm: RMS error [deg]",
            )
    rep.metrics["slack_sweep"] = {
        name: [{k: v for k, v in m.items()} for m in sweep[case]] for case, name in cases.items()
    }
    s_max = 1e3 * slacks[-1]
    help_tsas = sweep[(False, False)][-1]["p2p"] / sweep[(True, False)][-1]["p2p"]
    help_anchor = sweep[(False, True)][-1]["p2p"] / sweep[(False, False)][-1]["p2p"]
    rep.add(
        "tsas_reduction",
        help_tsas,
        "slack 'pulled out' (3.7)",
        f"1; limit-cycle p2p without / with the TSAS, anchored, at {s_max:g} mm",
        label=f"TSAS: p2p reduction factor at {s_max:g} mm",
    )
    rep.add(
        "anchoring_reduction",
        help_anchor,
        "'considerable' slack reduction (3.7)",
        f"1; limit-cycle p2p conventional / end-anchored, no TSAS, at {s_max:g} mm",
        label=f"end-anchoring: p2p reduction factor at {s_max:g} mm",
    )
    rep.add(
        "conventional_length_ratio",
        ratio,
        None,
        "1; L_c/L = (2L + π r_j)/L: conventional stiffness k/ratio, slack s·ratio (assumption)",
        label="conventional/anchored free-length ratio",
    )
    # ---- Routh / ZN of the velocity loop (thesis 3.5) and the 3.8 observer numbers
    _, changes = routh_array([3.5e-5, 0.1622, 17.68 + 1e6])
    rep.add(
        "routh_sign_changes_kp_1e6",
        changes,
        None,
        "Routh first-column sign changes of 3.5e-5 s² + 0.1622 s + 17.68 + Kp at Kp = 1e6: a "
        "2nd-order polynomial with positive coefficients never has RHP roots",
        label="velocity loop: Routh sign changes at Kp = 1e6",
    )
    rep.add_reference_rows("ch3")
    bare = sweep[(False, False)]
    rep.paragraph(
        "**Ziegler–Nichols.** The thesis's position PID (Ti = .032 s, Td = .008 s) is ZN for a "
        f"critical period of 0.064 s; the model's linearised cascade oscillates at Pcr = "
        f"{zn.pcr:.4f} s (Kcr = {zn.kcr:.4g} (rad/s)/rad), within "
        f"{100 * abs(zn.pcr / 0.064 - 1):.0f} % of it, so the model's ZN settings (used for "
        "every PID run here) reproduce the thesis's timing. The velocity-loop Routh analysis of "
        "thesis 3.5 has no finite critical gain (second-order polynomial); the real one of the "
        "sampled loop with the Butterworth is in the ch3 sampled rows."
    )
    rep.paragraph(
        "**Slack.** With the ZN gains a residual slack opens a backlash between motors and "
        "shaft; the loop then keeps a self-sustained oscillation (motors hunting across the "
        "slack) whose amplitude grows with the slack, from "
        f"{bare[0]['p2p']:.2f}° peak-to-peak at zero slack (dead-zone hunting) to "
        f"{bare[-1]['p2p']:.2f}° at {1e3 * slacks[-1]:g} mm, i.e. the rig never settles: "
        "the thesis's observation that any slack destabilised the rig. The TSAS spring takes "
        "the slack up (up to its 5 mm travel) and removes the effect; the conventional routing "
        "(longer, softer tendon with proportionally more slack) makes it worse. In the model the "
        "oscillation stays bounded by the ±10 V saturation: a limit cycle, not a divergence."
    )
    rep.paragraph(
        "**Observer.** The observer's linear model (no friction, forward gearbox efficiency) "
        "misses the deceleration: its velocity estimate turns negative while the shaft still "
        "creeps forward, and with k1 = −α/3 < 0 the steady estimate of a stalled shaft is "
        "ω̂ ≈ −3βu/α. The sign feedforward then brakes, so here it increases the final error "
        "instead of reducing it; without an integrator the observer loop keeps the error at "
        "which the drive torque falls below the gearmotors' friction."
    )

    # ---- figures
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for label, (t, q) in curves.items():
        ax.plot(t, q, label=names[label])
    ax.axhline(STEP_DEG, color="0.6", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("shaft angle [deg]")
    ax.set_title("rig 1, 45° step: ZN cascade vs observer")
    ax.legend()
    save_figure(fig, out / "pid_vs_observer.png")

    fig, ax = plt.subplots(figsize=(6, 3.8))
    for case, name in cases.items():
        ax.plot(slacks_mm, [m["p2p"] for m in sweep[case]], "o-", label=name)
    ax.set_xlabel("residual slack per tendon (anchored equivalent) [mm]")
    ax.set_ylabel("limit cycle peak-to-peak [deg]")
    ax.set_title("tendon slack under the ZN cascade")
    ax.legend()
    save_figure(fig, out / "slack_sweep.png")

    fig, axs = plt.subplots(2, 2, figsize=(9, 5.5), sharex=True, sharey=True)
    for ax, (case, name) in zip(axs.ravel(), cases.items(), strict=True):
        tr = traces_1mm[case]
        ax.plot(tr.time, rad2deg(tr[f"q.{joint}"]), lw=0.8)
        ax.axhline(STEP_DEG, color="0.6", lw=0.8)
        ax.set_title(f"{name}, slack {slacks_mm[-1]:g} mm", fontsize=9)
    for ax in axs[1]:
        ax.set_xlabel("time [s]")
    for ax in axs[:, 0]:
        ax.set_ylabel("shaft angle [deg]")
    save_figure(fig, out / "slack_traces.png")
    return rep.write(out)


if __name__ == "__main__":
    from wristdyn.study import study_main

    study_main(__file__, __doc__)
