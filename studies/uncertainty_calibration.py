"""Study: is a reported 1σ really 1σ? Friction identified from many noisy synthetic
traces of rig 1 and the 3-DOF wrist, spread of the estimates vs the σ each fit reports.

Each rig runs a Monte-Carlo sweep (``studies/specs/uncertainty_{rig1,wrist}.toml``): the
same closed-loop experiment (cascade, sine references) repeated with independent pot
noise (seed per run from the spec seed), each trace identified per joint (effective
Coulomb and viscous friction, least-squares covariance σ̂²(WᵀW)⁻¹; see
:mod:`wristdyn.sweep.identify`). The reference value of each parameter is the fit of the
noise-free run of the same experiment (the pseudo-true value of this model structure;
the plant's own friction, ``nominal``, differs by the structural error of the 2-state
model). Reported per parameter:

* ratio = std(estimates) / mean(reported σ) (1 if the σ is right);
* coverage of θ_ref ± 1σ and ± 2σ (68.3 % and 95.4 % if right and unbiased), and the
  same around the ensemble mean (the σ calibration alone, bias removed).

The fits: the IDIM-LS of :mod:`wristdyn.identification.idim` (identifier ``idim_ls``: each
joint as a 1-DOF drive, parallel filtering and decimation) at its default decimation,
and, on rig 1, at decimations 1 and 5, plus the sweep's built-in joint IDIM as a cross-
check. The filtered regression rows are correlated over about one filter period, which
least squares ignores; the decimation decides how much.

Run alone: ``python studies/uncertainty_calibration.py --out results``.
Short mode: 48 rig-1 runs per fit variant, 24 wrist runs with the primary fit, run
serially; full mode: the specs' sample counts on a local Dask cluster of all cores.
"""

from __future__ import annotations

import copy
import math
import tomllib
from contextlib import nullcontext
from pathlib import Path
from typing import Any

import numpy as np

from wristdyn.study import Report, save_figure
from wristdyn.sweep import read_results, run_sweep, spec_from_dict

SPECS = Path(__file__).resolve().parent / "specs"
RIGS = {"rig1": "uncertainty_rig1.toml", "wrist": "uncertainty_wrist.toml"}
DECIMATIONS = (1, 5, 20)
DEFAULT_DECIMATION = 5


def variant(
    raw: dict[str, Any], *, decimate: int | None, samples: int, noisy: bool, method: str
) -> Any:
    """The spec with another identifier / decimation / sample count, with or without
    noise (decimate None: the identifier's default)."""
    r = copy.deepcopy(raw)
    if method == "joint_idim":
        r["scenario"]["identify"] = {
            "method": method,
            "cutoff": 15.0,
            "decimate": decimate or DEFAULT_DECIMATION,
        }
    else:
        r["scenario"]["identify"] = {"method": method, "position_cutoff": 15.0}
        if decimate is not None:
            r["scenario"]["identify"]["decimation"] = decimate
    r["sweep"]["samples"] = samples
    if not noisy:
        r["scenario"].pop("noise", None)
        r["sweep"]["name"] += "_noise_free"
    r["sweep"]["name"] += f"_{method}_d{decimate or 'default'}"
    return spec_from_dict(r)


def _decimation_of(label: str) -> int:
    """The row decimation a label stands for (IDIM-LS's default resolved at 1 kHz, 15 Hz)."""
    d = label.rsplit("_d", 1)[1]
    if d != "default":
        return int(d)
    import importlib

    return int(
        importlib.import_module("wristdyn.identification.idim").default_decimation(1e3, 15.0)
    )


def _has_idim_ls() -> bool:
    try:
        import wristdyn.identification.idim  # noqa: F401
    except ImportError:
        return False
    return True


def calibration(est: Any, sigma: Any, ref: float) -> dict[str, float]:
    """Spread vs reported σ of a set of estimates [their unit] around ``ref``."""
    est, sigma = np.asarray(est, dtype=float), np.asarray(sigma, dtype=float)
    std = float(np.std(est, ddof=1))
    z = (est - ref) / sigma
    zm = (est - float(np.mean(est))) / sigma
    return {
        "n": int(est.size),
        "mean": float(np.mean(est)),
        "std": std,
        "mean_sigma": float(np.mean(sigma)),
        "ratio": std / float(np.mean(sigma)),
        "reference": ref,
        "bias_over_std": (float(np.mean(est)) - ref) / std if std > 0 else math.nan,
        "coverage_1sigma": float(np.mean(np.abs(z) <= 1.0)),
        "coverage_2sigma": float(np.mean(np.abs(z) <= 2.0)),
        "coverage_1sigma_about_mean": float(np.mean(np.abs(zm) <= 1.0)),
        "coverage_2sigma_about_mean": float(np.mean(np.abs(zm) <= 2.0)),
    }


def _jobs(key: str, short: bool) -> list[tuple[str, int | None]]:
    """(identifier, decimation) fits of a rig; the first is the primary one (decimation
    None: the identifier's default)."""
    if _has_idim_ls():
        primary: list[tuple[str, int | None]] = [("idim_ls", None)]
        more: list[tuple[str, int | None]] = [("idim_ls", 1), ("idim_ls", 5), ("joint_idim", 5)]
    else:  # wristdyn.identification.idim absent: the built-in joint IDIM alone
        primary = [("joint_idim", DEFAULT_DECIMATION)]
        more = [("joint_idim", 1), ("joint_idim", 20)]
    return primary if (short and key == "wrist") else primary + more


def _label(method: str, d: int | None) -> str:
    return f"{method}_d{'default' if d is None else d}"


def run(out: Path, short: bool = False) -> dict[str, Any]:
    """Run the sweeps into ``out/<sweep name>``, then compare spreads and σ."""
    import matplotlib.pyplot as plt

    rep = Report("Reported vs observed uncertainty of friction identified by IDIM-LS")
    # results[rig][label][parameter] -> calibration numbers
    results: dict[str, dict[str, dict[str, dict[str, float]]]] = {}
    normalised: dict[str, Any] = {}
    ctx: Any = nullcontext(None)
    if not short:
        from distributed import Client

        from wristdyn.sweep import local_cluster

        ctx = Client(local_cluster())
    with ctx as client:
        for key, fname in RIGS.items():
            raw = tomllib.loads((SPECS / fname).read_text())
            samples = raw["sweep"]["samples"]
            if short:
                samples = 48 if key == "rig1" else 24
                if key == "wrist":
                    raw["scenario"]["options"] = {"flags": ["-O1"]}
            results[key] = {}
            for k, (method, d) in enumerate(_jobs(key, short)):
                runs = {}
                for noisy in (False, True):
                    spec = variant(
                        raw,
                        decimate=d,
                        samples=samples if noisy else 1,
                        noisy=noisy,
                        method=method,
                    )
                    run_sweep(spec, out / spec.name, client=client, serial=short, progress=None)
                    table = read_results(out / spec.name).to_pydict()
                    runs[noisy] = {c: np.asarray(v) for c, v in table.items()}
                noisy_t, truth_t = runs[True], runs[False]
                ok = noisy_t["status"] == "ok"
                stats = {}
                for col in (c for c in noisy_t if c.startswith("est.")):
                    name = col.removeprefix("est.")
                    est, sig = noisy_t[col][ok], noisy_t[f"sigma.{name}"][ok]
                    stats[name] = calibration(est, sig, float(truth_t[col][0]))
                    stats[name]["nominal"] = float(noisy_t[f"nominal.{name}"][0])
                    if k == 0 and name.endswith(".coulomb"):
                        normalised[f"{key} {name}"] = (est - np.mean(est)) / sig
                for col in (c for c in noisy_t if c.startswith("fit_rms.")):
                    joint = col.removeprefix("fit_rms.")
                    share = (float(truth_t[col][0]) / float(np.mean(noisy_t[col][ok]))) ** 2
                    for name in (n for n in stats if n.startswith(joint + ".")):
                        stats[name]["structural_residual_share"] = share
                results[key][_label(method, d)] = stats
    primary = {key: _label(*_jobs(key, short)[0]) for key in RIGS}
    rep.add("identifier", primary["rig1"], note="the primary fit (label: method, decimation)")
    for key, by_label in results.items():
        for name, s in by_label[primary[key]].items():
            unit = "N m" if name.endswith("coulomb") else "N m s/rad"
            tag = f"{key}_{name.replace('.', '_')}"
            rep.add(
                f"{tag}_ratio", s["ratio"], note=f"std(est)/mean(σ), {s['n']} fits (1 if right)"
            )
            rep.add(f"{tag}_coverage_1sigma", s["coverage_1sigma"], note="θ_ref ± 1σ (0.683)")
            rep.add(f"{tag}_coverage_2sigma", s["coverage_2sigma"], note="θ_ref ± 2σ (0.954)")
            rep.add(
                f"{tag}_coverage_1sigma_about_mean",
                s["coverage_1sigma_about_mean"],
                note="mean ± 1σ (0.683): σ calibration without bias",
            )
            if name.endswith(".coulomb") and "structural_residual_share" in s:
                rep.add(
                    f"{key}_{name.split('.')[0]}_structural_residual_share",
                    s["structural_residual_share"],
                    note="(rms residual of the noise-free fit / mean rms residual of the noisy "
                    "fits)²: the share of σ̂² that is model error, not noise",
                )
            rep.add(
                f"{tag}_estimate",
                s["mean"],
                note=f"{unit}; mean estimate (noise-free fit {s['reference']:.4g}, plant's "
                f"own {s['nominal']:.4g}; bias {s['bias_over_std']:+.2f} std)",
            )
        for label, stats in by_label.items():
            if label == primary[key]:
                continue
            for name, s in stats.items():
                if name.endswith(".coulomb"):
                    rep.add(
                        f"{key}_{name.replace('.', '_')}_ratio_{label}",
                        s["ratio"],
                        note=f"std(est)/mean(σ), {label}; coverage ±1σ "
                        f"{s['coverage_1sigma']:.2f}, ±2σ {s['coverage_2sigma']:.2f}",
                    )
    rep.metrics["calibration"] = results
    r1 = {lab: st["shaft.coulomb"]["ratio"] for lab, st in results["rig1"].items()}
    shares = {
        f"{key} {name.split('.')[0]}": st["structural_residual_share"]
        for key, by_label in results.items()
        for name, st in by_label[primary[key]].items()
        if name.endswith(".coulomb") and "structural_residual_share" in st
    }
    rep.paragraph(
        "Reading: a ratio above 1 means the fit claims more precision than it has, below 1 "
        "less. Rig 1, Coulomb friction: "
        + ", ".join(f"{v:.2f} ({lab})" for lab, v in r1.items())
        + ". Without decimation the rows of the regression are neighbours under one 15 Hz "
        "filter period and their errors are correlated, so least squares counts more "
        "independent residuals than there are and σ is too small. With decimation σ̂² "
        "counts every residual as independent white noise, but (1) part of the residual is "
        "model error that is the same in every run (tendon compliance, armature, the "
        "gearbox's direction-dependent efficiency, cross-axis coupling on the wrist) — its "
        "share of σ̂² (noise-free over noisy residual, squared) is "
        + ", ".join(f"{v:.2f} ({k})" for k, v in shares.items())
        + " — and (2), the likely reason where that share is small (not checked "
        "separately here), the noise left in the residual comes from differentiating the "
        "pot signal twice, so it sits at the top of the kept band, where the slowly varying "
        "regressors (sgn q̇, q̇) have little power and average it out better than the "
        "white-noise formula assumes. Both make σ pessimistic: read a reported σ of this "
        "IDIM-LS as an upper bound on the noise-induced spread at its default decimation, "
        "and as an underestimate without decimation. Coverage about the noise-free value "
        "also carries the noise-induced bias (noise in q̇ enters sgn(q̇) and the regressor: "
        "errors in variables); coverage about the ensemble mean isolates the σ calibration."
    )
    _plots(plt, out, results, normalised)
    return rep.write(out)


def _plots(plt: Any, out: Path, results: Any, normalised: dict[str, Any]) -> None:
    n = len(normalised)
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.2), squeeze=False)
    x = np.linspace(-4, 4, 200)
    for ax, (label, z) in zip(axes[0], normalised.items(), strict=True):
        ax.hist(z, bins=np.linspace(-4, 4, 33), density=True, alpha=0.6, label="(est − mean)/σ")
        ax.plot(x, np.exp(-0.5 * x**2) / math.sqrt(2 * math.pi), "k-", label="N(0, 1)")
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("normalised error [1]")
    axes[0][0].legend(fontsize=7)
    save_figure(fig, out / "normalised_errors.png")

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for key, by_label in results.items():
        for method in ("idim_ls", "joint_idim"):
            pts = sorted(
                (_decimation_of(lab), lab) for lab in by_label if lab.startswith(method + "_d")
            )
            if len(pts) < 2:
                continue
            for name in by_label[pts[0][1]]:
                ax.plot(
                    [d for d, _ in pts],
                    [by_label[lab][name]["ratio"] for _, lab in pts],
                    "o-",
                    label=f"{key} {name} ({method})",
                )
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("row decimation of the IDIM fit [1]")
    ax.set_ylabel("std(estimates) / mean(reported σ) [1]")
    ax.legend(fontsize=7)
    save_figure(fig, out / "ratio_vs_decimation.png")


if __name__ == "__main__":
    from wristdyn.study import study_main

    study_main(__file__, __doc__)
