"""Study: cross-coupling of the 3-DOF spherical wrist (thesis 5.5) — inertial,
transmission (routing, slack/backlash) and closed-loop — and the verdict on the thesis's
"inertial coupling is not a factor below 10 rpm".

Run alone: ``python studies/coupling.py --out results [--short]`` or
``wristdyn study coupling``. Writes PNG figures, ``metrics.json`` and ``summary.md`` into
``<out>/coupling`` atomically (through :func:`wristdyn.study.run_study`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from wristdyn.coupling.report import (
    THESIS_SPEED_RPM,
    AnalysisSettings,
    ClosedLoopResult,
    InertialResult,
    ShareCheck,
    TransmissionResult,
    analyse_closed_loop,
    analyse_inertial,
    analyse_transmission,
    inertial_verdict,
    loop_width_matrix,
    markdown_pair_table,
    pair_table,
    perturbation_spreads,
    summary_columns,
)
from wristdyn.model import load_rig
from wristdyn.rigs import SphericalWrist3Dof
from wristdyn.study import Report, save_figure
from wristdyn.units import rad2deg

RIG = "spherical_wrist_3dof"
DEG = rad2deg(1.0)  # [deg] per rad, for plot axes and tables


def run(out: Path, short: bool = False) -> dict[str, Any]:
    """Run the three analyses, write figures, metrics.json and summary.md into ``out``.

    out: a fresh folder; short: CI mode (coarse grids, 3 s closed-loop runs)
    Returns the metrics.
    """
    import matplotlib

    matplotlib.use("Agg")
    out = Path(out)
    st = AnalysisSettings.short() if short else AnalysisSettings()
    rig = load_rig(RIG)
    params = SphericalWrist3Dof()
    drive = params.drive_train()
    inertial = analyse_inertial(rig, drive, st)
    trans = analyse_transmission(rig, drive, st)
    closed = analyse_closed_loop(rig, drive, st)
    spreads = perturbation_spreads(rig, drive, closed, st)
    verdict = inertial_verdict(inertial, closed, st.slack, spreads)
    names = rig.joint_names

    _plot_inertial(out, inertial)
    _plot_budget(out, inertial)
    _plot_static_loops(out, trans)
    _plot_sensitivity(out, trans, inertial)
    _plot_closed_loop(out, closed, st.slack)
    _plot_closed_loops_hysteresis(out, closed, st.slack)

    rep = Report("Cross-coupling of the 3-DOF spherical wrist (thesis 5.5)")
    _metrics(rep, inertial, trans, closed, verdict.holds_taut, verdict.holds_slack, st)
    cols = summary_columns(inertial, trans, closed, omega=st.sine_omega)
    for part, columns in cols.items():
        rep.metrics[f"table_{part}"] = {
            r.label: {k: _num(v) for k, v in r.values.items()} for r in pair_table(names, columns)
        }
    rep.paragraph(verdict.text())
    rep.paragraph(_definitions(st, trans))
    for part, title in (
        ("inertial", "Inertial coupling"),
        ("transmission", "Transmission coupling (taut tendons)"),
        (
            "closed_loop",
            "Closed-loop coupling in simulation (thesis definition; net of the self-excited "
            "motion below, raw values in metrics.json)",
        ),
    ):
        rep.paragraph(
            f"### {title} [deg/deg]\n\n" + markdown_pair_table(pair_table(names, cols[part]))
        )
    W = DEG * loop_width_matrix(trans, names)
    rep.paragraph(
        f"### Slack: quasi-static hysteresis loops, motors locked, lost length "
        f"{1e3 * st.slack:g} mm after a {trans.pretension:g} N pretension\n\n"
        + markdown_pair_table(pair_table(names, {"loop width, no load": W}), fmt=".4g", unit="deg")
        + "\n\nFree play of each joint's own pair, 2 (b − T0/k)/r_j: "
        + ", ".join(f"{j} {DEG * w:.4g} deg" for j, w in trans.free_play.items())
    )
    rep.paragraph(_baseline_table(closed, st))
    rep.metrics["inertial_share_perturbation_check"] = {
        c: dataclasses.asdict(v) for c, v in spreads.items()
    }
    rep.paragraph(_findings(inertial, trans, closed, st, params, spreads))
    rep.paragraph(_undone())
    return rep.write(out)


# ---------------------------------------------------------------------------- text


def _num(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


def _baseline_table(closed: ClosedLoopResult, st: AnalysisSettings) -> str:
    names = closed.joint_names
    lines = [
        "### Self-excited motion with every reference at zero (after settling) [deg]",
        "",
        "Part of the closed-loop ranges above that no commanded axis causes "
        "(a slack limit cycle: the thesis's 'downward spiraling' of 3.3).",
        "",
        "| controller | tendons | " + " | ".join(f"range q_{j}" for j in names) + " |",
        "|---|---|" + "---|" * len(names),
    ]
    for (ctl, inertia, b), span in sorted(closed.baseline.items()):
        if inertia != "full":
            continue
        tag = "taut" if b == 0 else f"slack {1e3 * b:g} mm"
        cells = " | ".join(f"{DEG * v:.3g}" for v in span)
        lines.append(f"| {ctl} | {tag} | {cells} |")
    return "\n".join(lines)


def _definitions(st: AnalysisSettings, trans: TransmissionResult) -> str:
    return (
        "**Definitions.** Thesis 5.5: cross-coupling is the rotation of one joint caused by "
        "another's, in deg/deg or %. Here every table lists the ordered pair i → j = degrees "
        "of joint j per degree of joint i (the thesis words it both ways, 'n on n−1' and "
        "'n due to n−1'; both directions are listed). Chain base → Y → Z → X. "
        "Inertial: 'links, j free' = (M⁻¹)_ji/(M⁻¹)_ii, the acceleration an unheld joint j "
        "takes per unit acceleration of i (max over the workspace grid); 'normalised' = "
        "M_ji/√(M_jj M_ii); 'links + motors' adds the motors' inertia reflected through "
        "rigid tendons, Rᵀ diag(J_out/r_m²) R; 'j held' = max |M_ji| ω²/K_q,jj, the "
        "deflection of joint j on its locked-motor tendon stiffness per degree of a sinusoid "
        "of i at ω; 'closed-loop share' = |c(full links) − "
        "c(decoupled links, q̈_j = (τ_j − g_j)/M_jj)| in the same closed-loop runs. "
        "Transmission: joint i driven by its own motor pair (or loaded by a torque), every "
        "other motor locked; 'servoed' = the other joints' pairs follow φ_j = −κ q_j "
        "(κ = ∞: integral action). Closed loop: range of q_j over range of q_i while axis i "
        f"is commanded (step {DEG * st.step_amplitude:g}°, sine {DEG * st.sine_amplitude:g}° "
        f"at {st.sine_omega:.3g} rad/s, {st.duration:g} s after {st.settle:g} s of settling "
        "with every reference at zero, exact plant, RK4 "
        f"{st.n_sub}×{1 / st.n_sub:g} ms per 1 ms tick) and the others are held at zero; "
        f"'slack' = every tendon lost {1e3 * st.slack:g} mm after its {trans.pretension:g} N "
        "pretension. Controllers: 'cascade' = joint PID → motor speed references through "
        "r_m⁻¹ R (routing compensated) → motor velocity PIDs; 'cascade_independent' = the "
        "same with each joint's reference to its own pair only (independent joints, as the "
        "thesis describes); 'observer' = per-joint observer + state feedback (thesis 5.7), "
        "pair voltage to the joint's own motors."
    )


def _findings(
    inertial: InertialResult,
    trans: TransmissionResult,
    closed: ClosedLoopResult,
    st: AnalysisSettings,
    params: SphericalWrist3Dof,
    spreads: dict[str, ShareCheck],
) -> str:
    names = inertial.joint_names
    k = params.drive_train().tendons[0].k  # type: ignore[attr-defined]
    a_mm, r_mm = 1e3 * params.idler_radius, 1e3 * params.joint_pulley_radius
    L = trans.locked
    lines = ["### Findings", ""]
    lines.append(
        "- **The routing, not slack, makes the large coupling.** With the motors locked a "
        "distal tendon pair keeps its length over each proximal idler, so moving Y drags Z "
        f"by {L[1, 0]:+.3f} deg/deg and X by {L[2, 0]:+.3f}, moving Z drags X by "
        f"{L[2, 1]:+.3f} (−a/r_j = −{a_mm:g}/{r_mm:g} for the assumed {a_mm:g} mm idlers); "
        "nothing drags a "
        "proximal joint. It is exact geometry, independent of stiffness and pretension, and "
        "a controller removes it statically (κ = ∞) or by compensating the routing in the "
        "motor references (the 'cascade')."
    )
    lines.append(
        "- **Slack is lost motion, not a ratio.** A lost length b after pretension T0 gives "
        "each pair a free play 2 (b − T0/k)/r_j (zero while b ≤ T0/k = "
        f"{1e3 * trans.pretension / k:.3g} mm here); a joint dragged back and forth "
        "draws a hysteresis loop that wide, whatever the coupling slope. A load that keeps one "
        "tendon taut (gravity on Z at home) pins the joint to one edge and closes the loop "
        "into an offset; see sensitivity.png."
    )
    cl = closed.matrices
    for ctl in st.controllers:
        a = cl.get((ctl, "full", "step", 0.0))
        b = cl.get((ctl, "full", "step", float(st.slack)))
        if a is None or b is None:
            continue
        off = ~np.eye(len(names), dtype=bool)
        lines.append(
            f"- closed loop, {ctl}: largest step coupling {100 * np.nanmax(a[off]):.3g} % taut, "
            f"{100 * np.nanmax(b[off]):.3g} % with {1e3 * st.slack:g} mm slack."
        )
    y_cycle = {
        ctl: DEG * float(v[0])
        for (ctl, inertia, b), v in closed.baseline.items()
        if inertia == "full" and b == float(st.slack)
    }
    lines.append(
        "- **Inertia matters only inside the slack.** With taut tendons each joint is tied "
        "to its geared motors, whose reflected inertia is ~10³ times the links' and whose "
        "friction is ~10⁴ times the velocity-product torques at 10 rpm, so the links' "
        "inertia changes no closed-loop coupling by more than a few 1e-4 deg/deg. With "
        "slack two things change: a joint inside its free play is held by its bearing "
        "alone (0.2 mN m, below the 10 rpm velocity products), and the slack pairs chatter "
        "(self-excited range of q_Y with every reference at zero: "
        + ", ".join(f"{c} {v:.2g}°" for c, v in y_cycle.items())
        + "), whose tendon impacts are accelerations of tens of rad/s², not the 'low "
        "angular accelerations' the thesis assumed. Through M_XY (nonzero once Z has turned) "
        "those impacts push X across its free play. Largest change of a coupling by the "
        "links' inertia (full vs decoupled links) per controller, and the spread of the same "
        "run under 1e-9…1e-4 relative perturbations of its command (a chaotic limit cycle "
        "spreads as much as the share): "
        + "; ".join(
            f"{c}: {v.share:.3g} deg/deg ({v.pair}, {v.signal}), spread {v.spread:.2g}"
            + (" — robust" if v.robust else " — within the chaotic spread")
            for c, v in spreads.items()
        )
        + "."
    )
    lines.append(
        "- **Controllers.** The routing drag is what the closed loops must reject: the "
        "routing-compensated cascade leaves about 1 %, the independent-joint cascade (PID "
        "with integral action, no compensation) a transient of several %, and the observer "
        "(no integral action, no compensation, friction not fed forward) keeps a large part "
        "of the −0.31 drag as a standing error."
    )
    lines.append(
        f"- The thesis's speeds: the no-load joint speeds (58.5, 16.8 °/s) are both below "
        f"{THESIS_SPEED_RPM:g} rpm (60 °/s), so '10 rpm' is the rig's whole speed range."
    )
    return "\n".join(lines)


def _undone() -> str:
    return (
        "### Not done here\n\n"
        "- Payload in closed loop (the payload enters the Pinocchio maps and the quasi-static "
        "sweeps only; the plant is built from the committed URDF).\n"
        "- The idler radius (6 mm) and the slack are assumptions: the thesis's drawings did "
        "not survive and it gives no slack value; the tables scale with a/r_j and "
        "(b − T0/k)/r_j as stated.\n"
        "- No measured data: the thesis took its slack data from the 1-DOF experiment and "
        "printed no coupling numbers, so there is no thesis value to compare in the tables."
    )


def _metrics(
    rep: Report,
    inertial: InertialResult,
    trans: TransmissionResult,
    closed: ClosedLoopResult,
    holds_taut: bool,
    holds_slack: bool,
    st: AnalysisSettings,
) -> None:
    names = inertial.joint_names
    rep.add(
        "inertial_coupling_negligible_taut",
        holds_taut,
        "ignored below 10 rpm",
        "closed-loop inertial share < 0.005 deg/deg for every pair and controller",
        label="inertial coupling negligible, taut tendons",
    )
    rep.add(
        "inertial_coupling_negligible_slack",
        holds_slack,
        "ignored below 10 rpm",
        f"with {1e3 * st.slack:g} mm slack",
        label="inertial coupling negligible, slack tendons",
    )
    for b in inertial.budget:
        rep.add(
            f"velocity_torque_10rpm_{b.joint}_mNm",
            1e3 * b.velocity["thesis_10rpm"],
            None,
            f"mN m; bearing friction {1e3 * b.joint_friction:g}, motor-pair friction "
            f"{1e3 * b.motor_friction:.4g}, stall {b.motor_torque:.3g} N m",
            label=f"worst C(q,q̇)q̇ at 10 rpm on {b.joint} [mN m]",
        )
        rep.add(
            f"velocity_torque_no_load_{b.joint}_mNm",
            1e3 * b.velocity["no_load"],
            None,
            "mN m, at the thesis 5.7 no-load speeds",
            label=f"worst C(q,q̇)q̇ at no-load speeds on {b.joint} [mN m]",
        )
        rep.add(
            f"velocity_torque_limit_{b.joint}_mNm",
            1e3 * b.velocity["limit"],
            None,
            "mN m, at the URDF velocity limits (3 rad/s)",
            label=f"worst C(q,q̇)q̇ at the velocity limits on {b.joint} [mN m]",
        )
        rep.add(
            f"inertial_reaction_{b.joint}_mNm",
            1e3 * b.reaction,
            None,
            "mN m, max |M_ji| a_i at the drive-limited accelerations (joint j held)",
            label=f"inertial reaction on held {b.joint} [mN m]",
        )
    m = inertial.maps
    fa = m.peak(m.free_acceleration)
    for i, mi in enumerate(names):
        for j, mj in enumerate(names):
            if i == j:
                continue
            rep.add(
                f"transmission_locked_{mi}_to_{mj}",
                trans.locked[j, i],
                None,
                "deg/deg, motors locked, i by its pair",
                label=f"transmission {mi} → {mj} [deg/deg]",
            )
            rep.add(
                f"inertial_free_{mi}_to_{mj}",
                fa[j, i],
                None,
                "deg/deg, links alone, j free, max over workspace",
                label=f"inertial (j free) {mi} → {mj} [deg/deg]",
            )
            for ctl in st.controllers:
                for b in (0.0, st.slack):
                    C = closed.matrices.get((ctl, "full", "step", float(b)))
                    if C is None:
                        continue
                    tag = "taut" if b == 0 else "slack"
                    rep.metrics[f"closed_loop_{ctl}_step_{tag}_{mi}_to_{mj}"] = float(C[j, i])
                    C2 = closed.matrices.get((ctl, "full", "sine", float(b)))
                    if C2 is not None:
                        rep.metrics[f"closed_loop_{ctl}_sine_{tag}_{mi}_to_{mj}"] = float(C2[j, i])
    for j, w in trans.free_play.items():
        rep.add(
            f"free_play_{j}_deg",
            DEG * w,
            None,
            f"deg, lost length {1e3 * st.slack:g} mm, pretension {trans.pretension:g} N",
            label=f"free play of {j}'s pair [deg]",
        )
    rep.metrics["baseline_range_deg"] = {
        f"{c}|{i}|{b}": (DEG * v).tolist() for (c, i, b), v in closed.baseline.items()
    }
    rep.metrics["settings"] = {
        k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(st).items()
    }


# ---------------------------------------------------------------------------- figures


def _plot_inertial(out: Path, res: InertialResult) -> None:
    import matplotlib.pyplot as plt

    m = res.maps
    g = m.grid
    names = res.joint_names
    ax_i, ax_j = 1, 2  # the grid spans the distal joints
    xs, ys = DEG * g.axes[ax_i], DEG * g.axes[ax_j]
    panels = [
        ("normalised M_YZ/√(M_YY M_ZZ)", m.normalized[:, 1, 0]),
        ("normalised M_YX/√(M_YY M_XX)", m.normalized[:, 2, 0]),
        ("free Z per Y acceleration (M⁻¹)", m.free_acceleration[:, 1, 0]),
        ("free X per Y acceleration (M⁻¹)", m.free_acceleration[:, 2, 0]),
        ("worst C(q,q̇)q̇ on Z at 10 rpm [mN m]", 1e3 * m.worst_velocity["thesis_10rpm"][:, 1]),
        ("worst C(q,q̇)q̇ on X at 10 rpm [mN m]", 1e3 * m.worst_velocity["thesis_10rpm"][:, 2]),
    ]
    fig, axs = plt.subplots(2, 3, figsize=(13, 7.5))
    for ax, (title, vals) in zip(axs.ravel(), panels, strict=True):
        img = g.reshape(vals)[0]  # first joint (Y) held fixed
        pc = ax.pcolormesh(xs, ys, img.T, shading="auto", cmap="viridis")
        fig.colorbar(pc, ax=ax)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel(f"q_{names[ax_i]} [deg]")
        ax.set_ylabel(f"q_{names[ax_j]} [deg]")
    fig.suptitle("Inertial coupling over the workspace (links alone; independent of q_Y)")
    save_figure(fig, out / "inertial_maps.png", dpi=110)


def _plot_budget(out: Path, res: InertialResult) -> None:
    import matplotlib.pyplot as plt

    labels = [
        "C(q,q̇)q̇ 10 rpm",
        "C(q,q̇)q̇ no-load",
        "C(q,q̇)q̇ URDF limit",
        "reaction M_ji a_i",
        "bearing friction",
        "motor-pair friction",
        "motor-pair stall",
    ]
    fig, ax = plt.subplots(figsize=(9, 4))
    w = 0.12
    for k, b in enumerate(res.budget):
        vals = [
            b.velocity["thesis_10rpm"],
            b.velocity["no_load"],
            b.velocity["limit"],
            b.reaction,
            b.joint_friction,
            b.motor_friction,
            b.motor_torque,
        ]
        xs = k + w * (np.arange(len(vals)) - len(vals) / 2)
        for x, v, lab, c in zip(xs, vals, labels, plt.cm.tab10.colors, strict=False):
            ax.bar(x, v, w, color=c, label=lab if k == 0 else None)
    ax.set_yscale("log")
    ax.set_xticks(range(len(res.budget)), [b.joint for b in res.budget])
    ax.set_ylabel("torque at the joint [N m]")
    ax.set_title("Inertial torques against what holds each joint")
    ax.legend(fontsize=7, ncol=2)
    save_figure(fig, out / "inertial_budget.png", dpi=110)


def _plot_static_loops(out: Path, t: TransmissionResult) -> None:
    import matplotlib.pyplot as plt

    cases = [("Y", "Z"), ("Y", "X"), ("Z", "X")]
    fig, axs = plt.subplots(1, 3, figsize=(13, 4))
    for ax, (mv, rs) in zip(axs, cases, strict=True):
        for key, style, lab in ((mv, "-", "no load"), (f"{mv}+g", "--", "gravity")):
            lp = t.loops[key]
            j = lp.joint_names.index(rs)
            ax.plot(DEG * lp.path, DEG * lp.q[:, j], style, label=lab)
        ax.set_xlabel(f"q_{mv} [deg] (swept, motors locked)")
        ax.set_ylabel(f"q_{rs} [deg]")
        ax.set_title(f"{mv} → {rs}: width {DEG * t.loops[mv].width(rs):.3g} deg", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(
        f"Quasi-static backlash loops, lost length {1e3 * t.slack:g} mm, pretension "
        f"{t.pretension:g} N"
    )
    save_figure(fig, out / "hysteresis_static.png", dpi=110)


def _plot_sensitivity(out: Path, t: TransmissionResult, inertial: InertialResult) -> None:
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(2, 3, figsize=(14, 8))
    s = t.sensitivity["slack"]
    ax = axs[0, 0]
    for lab, vals in s.series.items():
        style = "o" if "loop" in lab else "-"
        ax.plot(1e3 * s.values, DEG * vals, style, label=lab)
    ax.set_xlabel("lost length b [mm]")
    ax.set_ylabel("width [deg]")
    ax.set_title("loop width vs slack", fontsize=10)
    ax.legend(fontsize=6)
    s = t.sensitivity["pretension"]
    ax = axs[0, 1]
    for lab, vals in s.series.items():
        ax.plot(s.values, DEG * vals, "-o", label=lab)
    ax.set_xlabel("pretension T0 [N]")
    ax.set_ylabel("free play [deg]")
    ax.set_title(f"free play vs pretension (b = {1e3 * t.slack:g} mm)", fontsize=10)
    ax.legend(fontsize=7)
    s = t.sensitivity["stiffness"]
    ax = axs[0, 2]
    ax2 = ax.twinx()
    for lab, vals in s.series.items():
        if "slope" in lab:
            ax.semilogx(s.values, vals, "-o", label=lab)
        else:
            ax2.semilogx(s.values, DEG * vals, ":", label=lab)
    ax.set_xlabel("tendon stiffness k [N/m]")
    ax.set_ylabel("gravity-loaded coupling slope [deg/deg]")
    ax2.set_ylabel("free play [deg] (dotted)")
    ax.set_title("stiffness: slope (taut) and free play", fontsize=10)
    ax.legend(fontsize=6, loc="center left")
    ax2.legend(fontsize=6, loc="lower right")
    s = t.sensitivity["payload"]
    ax = axs[1, 0]
    ax2 = ax.twinx()
    for lab, vals in s.series.items():
        if "width" in lab:
            ax.plot(s.values, DEG * vals, "-o", label=lab)
        else:
            ax2.plot(s.values, vals, "--s", label=lab)
    ax.set_xlabel("payload at the hand [kg]")
    ax.set_ylabel("loop width with slack, gravity [deg]")
    ax2.set_ylabel("slope, taut, gravity [deg/deg] (dashed)")
    ax.set_title("payload: loop width and slope", fontsize=10)
    ax.legend(fontsize=6, loc="center left")
    ax2.legend(fontsize=6, loc="lower right")
    ax = axs[1, 1]
    ks = sorted(k for k in t.servoed if np.isfinite(k))
    for (j, i), lab in (((1, 0), "Y → Z"), ((2, 0), "Y → X"), ((2, 1), "Z → X")):
        ax.semilogx(ks, [t.servoed[k][j, i] for k in ks], "-o", label=lab)
    ax.set_xlabel("servo gain κ [1]")
    ax.set_ylabel("static coupling [deg/deg]")
    ax.set_title("other axes servoed (proportional)", fontsize=10)
    ax.legend(fontsize=7)
    ax = axs[1, 2]
    ms = sorted(inertial.payload_free)
    for (j, i), lab in (((1, 0), "Y → Z"), ((2, 0), "Y → X"), ((2, 1), "Z → X")):
        ax.plot(
            ms, [inertial.payload_normalized[m][j, i] for m in ms], "-o", label=f"{lab} normalised"
        )
        ax.plot(ms, [inertial.payload_free[m][j, i] for m in ms], "--s", label=f"{lab} j free")
    ax.set_xlabel("payload [kg]")
    ax.set_ylabel("inertial coupling (max) [1]")
    ax.set_title("inertial coupling vs payload", fontsize=10)
    ax.legend(fontsize=6)
    save_figure(fig, out / "sensitivity.png", dpi=110)


def _plot_closed_loop(out: Path, closed: ClosedLoopResult, slack: float) -> None:
    import matplotlib.pyplot as plt

    names = closed.joint_names
    ctls = sorted({r.controller for r in closed.runs})
    fig, axs = plt.subplots(len(ctls), 2, figsize=(12, 3.2 * len(ctls)), squeeze=False)
    for row, ctl in enumerate(ctls):
        for col, moved in enumerate(names[:2]):
            ax = axs[row, col]
            for b, style in ((0.0, "-"), (slack, "--")):
                for r in closed.runs:
                    e = r.experiment
                    if (r.controller, r.inertia, e.signal, e.moved, e.slack) != (
                        ctl,
                        "full",
                        "step",
                        moved,
                        b,
                    ):
                        continue
                    for j, name in enumerate(names):
                        if name == moved:
                            continue
                        tag = "taut" if b == 0 else f"slack {1e3 * b:g} mm"
                        ax.plot(r.time, DEG * r.q[:, j], style, label=f"q_{name} ({tag})")
            ax.axvline(closed.runs[0].experiment.settle, color="0.6", lw=0.8)
            ax.set_title(f"{ctl}: step on {moved} (grey: command starts)", fontsize=10)
            ax.set_xlabel("t [s]")
            ax.set_ylabel("held joints [deg]")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    save_figure(fig, out / "closed_loop_steps.png", dpi=110)


def _plot_closed_loops_hysteresis(out: Path, closed: ClosedLoopResult, slack: float) -> None:
    import matplotlib.pyplot as plt

    names = closed.joint_names
    ctls = sorted({r.controller for r in closed.runs})
    cases = [("Y", "Z"), ("Z", "X"), ("X", "Z")]
    fig, axs = plt.subplots(len(ctls), 3, figsize=(13, 3.4 * len(ctls)), squeeze=False)
    for row, ctl in enumerate(ctls):
        for col, (mv, rs) in enumerate(cases):
            ax = axs[row, col]
            for b, style in ((0.0, "-"), (slack, "-")):
                for r in closed.runs:
                    e = r.experiment
                    key = (r.controller, r.inertia, e.signal, e.moved, e.slack)
                    if key != (ctl, "full", "sine", mv, b):
                        continue
                    i, j = names.index(mv), names.index(rs)
                    tag = "taut" if b == 0 else f"slack {1e3 * b:g} mm"
                    w = r.window
                    ax.plot(DEG * w[:, i], DEG * w[:, j], style, lw=0.8, label=tag)
            ax.set_title(f"{ctl}: sine on {mv}", fontsize=10)
            ax.set_xlabel(f"q_{mv} [deg]")
            ax.set_ylabel(f"q_{rs} [deg]")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    save_figure(fig, out / "hysteresis_closed_loop.png", dpi=110)


if __name__ == "__main__":
    from wristdyn.study import study_main

    study_main(__file__, __doc__)
