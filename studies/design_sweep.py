"""Study: cross-coupling and tracking error of the 3-DOF wrist vs tendon slack, tendon
stiffness and pretension (a parameter sweep on wristdyn.sweep).

The cascade tracks a sine on X while Y and Z hold zero; the sweep
(``studies/specs/wrist_design.toml``) varies the slack of all six tendons, a scale on
their stiffness and the pretension (a build-time rig parameter: one plant per value).
Coupling is deg of the held joint per deg of X (:mod:`wristdyn.sweep.metrics`). The thesis
(5.5) names slack ("backlash") as a coupling source but could not simulate it.

Run alone: ``python studies/design_sweep.py --out results`` or ``wristdyn study design_sweep``.
Short mode: a 2 x 3 x 3 grid run serially (starting a cluster costs more than the runs);
full mode: the spec's 4 x 6 x 5 grid on a local Dask cluster of all cores.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from wristdyn.study import Report, save_figure
from wristdyn.sweep import read_results, run_sweep, spec_from_dict
from wristdyn.units import rad2deg

SPEC = Path(__file__).resolve().parent / "specs" / "wrist_design.toml"


def design_spec(short: bool) -> dict[str, Any]:
    """The sweep spec (as a table), reduced in short mode."""
    raw = tomllib.loads(SPEC.read_text())
    if short:
        raw["parameter"][0]["values"] = [2.0, 8.0]
        raw["parameter"][1]["linspace"] = {"start": 0.0, "stop": 0.5, "num": 3}
        raw["parameter"][2]["values"] = [0.5, 1.0, 2.0]
        raw["sweep"]["chunk_size"] = 9
        raw["scenario"]["options"] = {"flags": ["-O1"]}
    return raw


def run(out: Path, short: bool = False) -> dict[str, Any]:
    """Run the sweep into ``out/sweep``, then tabulate and plot the trade-off."""
    import matplotlib.pyplot as plt

    spec = spec_from_dict(design_spec(short), default_name="wrist_design")
    res = run_sweep(spec, out / "sweep", serial=short, progress=None)
    t = {k: np.asarray(v) for k, v in read_results(out / "sweep").to_pydict().items()}
    ok = t["status"] == "ok"
    held = [c for c in t if c.startswith("coupling.")]
    coupling = np.max(np.column_stack([t[c] for c in held]), axis=1)  # rad/rad = deg/deg
    err = t["rms_error.X"]
    pre, slack, scale = t["pretension"], t["slack"], t["stiffness_scale"]
    rep = Report("Wrist cross-coupling and tracking vs tendon slack, stiffness and pretension")
    rep.add(
        "runs",
        int(res.n_runs),
        note=f"{len(set(pre))} pretensions x {len(set(slack))} "
        f"slacks x {len(set(scale))} stiffness scales; unstable runs: {int((~ok).sum())}",
    )
    rep.add("runs_per_second", res.runs_per_second, note="sweep throughput [1/s]")
    nominal = ok & (slack == 0.0) & (scale == 1.0)
    rep.add(
        "coupling_no_slack_max",
        float(np.max(coupling[nominal])),
        note="deg/deg, taut tendons, nominal k (inertial and transmission coupling only)",
    )
    worst = int(np.nanargmax(np.where(ok, coupling, -np.inf)))
    rep.add(
        "coupling_max",
        float(coupling[worst]),
        note=f"deg/deg, worst case over the grid (slack {1e3 * slack[worst]:.2f} mm, "
        f"pretension {pre[worst]:g} N, stiffness x{scale[worst]:g})",
    )
    for p in sorted(set(pre)):
        sel = ok & (pre == p) & (scale == 1.0)
        s_sorted = np.argsort(slack[sel])
        s_vals, c_vals = slack[sel][s_sorted], coupling[sel][s_sorted]
        base = c_vals[0]
        onset = next((s for s, c in zip(s_vals, c_vals, strict=True) if c > 2 * base + 1e-4), None)
        rep.add(
            f"slack_onset_mm_pretension_{p:g}N",
            float("nan") if onset is None else 1e3 * onset,
            note="smallest slack on the grid where coupling exceeds twice the taut value "
            "(NaN: none) [mm]",
        )
        rep.add(
            f"rms_error_X_deg_pretension_{p:g}N_max_slack",
            rad2deg(float(err[sel][s_sorted][-1])),
            note="rms tracking error of X at the largest slack, nominal k [deg]",
        )
    rep.add(
        "rms_error_X_deg_nominal",
        rad2deg(float(np.mean(err[nominal]))),
        note="deg, taut tendons, nominal k (thesis 5.7 reports 2.83 deg mean |error| for a "
        "90 deg, 0.261 rad/s sine; the reference here is the spec's)",
    )
    taut = ok & (slack == 0.0)
    k_lo, k_hi = float(np.min(scale)), float(np.max(scale))
    c_lo = float(np.mean(coupling[taut & (scale == k_lo)]))
    c_hi = float(np.mean(coupling[taut & (scale == k_hi)]))
    rep.add(f"coupling_taut_stiffness_x{k_lo:g}", c_lo, note="deg/deg, mean over pretensions")
    rep.add(f"coupling_taut_stiffness_x{k_hi:g}", c_hi, note="deg/deg, mean over pretensions")
    rep.paragraph(
        "A tendon pair stays taut while its pretension stretch T0/k exceeds the slack, so "
        "the coupling stays at its taut value up to a slack that grows with the pretension "
        "and shrinks with the stiffness (the onset rows above); beyond it the slack is a "
        "backlash in the held joints' transmissions and the coupling grows with it. "
        f"With taut tendons the coupling is {c_lo:.3g} deg/deg at stiffness x{k_lo:g} and "
        f"{c_hi:.3g} deg/deg at x{k_hi:g}: that part comes from tendon stretch and the "
        "inertia of the moving links, the part the thesis could simulate."
    )
    _plots(plt, out, pre, slack, scale, coupling, err, ok)
    return rep.write(out)


def _plots(
    plt: Any, out: Path, pre: Any, slack: Any, scale: Any, coupling: Any, err: Any, ok: Any
) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for p in sorted(set(pre)):
        sel = ok & (pre == p) & (scale == 1.0)
        o = np.argsort(slack[sel])
        axes[0].plot(1e3 * slack[sel][o], coupling[sel][o], "o-", label=f"pretension {p:g} N")
        axes[1].plot(1e3 * slack[sel][o], rad2deg(1.0) * err[sel][o], "o-", label=f"{p:g} N")
    axes[0].set_xlabel("tendon slack [mm]")
    axes[0].set_ylabel("coupling into Y/Z (max) [deg/deg]")
    axes[0].legend()
    axes[1].set_xlabel("tendon slack [mm]")
    axes[1].set_ylabel("rms tracking error of X [deg]")
    axes[0].set_title("nominal stiffness")
    save_figure(fig, out / "coupling_vs_slack.png")

    fig, ax = plt.subplots(figsize=(6, 4.5))
    sc = ax.scatter(
        rad2deg(1.0) * err[ok],
        coupling[ok],
        c=1e3 * slack[ok],
        s=20 + 25 * np.log2(scale[ok] * 4),
        cmap="viridis",
    )
    fig.colorbar(sc, ax=ax, label="slack [mm]")
    ax.set_xlabel("rms tracking error of X [deg]")
    ax.set_ylabel("coupling into Y/Z [deg/deg]")
    ax.set_title("trade-off (marker size: stiffness scale)")
    save_figure(fig, out / "tradeoff.png")


if __name__ == "__main__":
    from wristdyn.study import study_main

    study_main(__file__, __doc__)
