"""Study: is a reported 1σ really 1σ? Friction identified from many noisy synthetic
traces of rig 1 and the 3-DOF wrist, spread of the estimates vs the σ each fit reports.

Each rig runs a Monte-Carlo sweep (``studies/specs/uncertainty_{rig1,wrist}.toml``): the
same closed-loop experiment (cascade, sine references) repeated with independent pot
noise (seed per run from the spec seed), each trace identified by the joint IDIM-LS of
:mod:`wristdyn.sweep.identify` (effective Coulomb and viscous friction per joint, OLS
covariance σ̂²(AᵀA)⁻¹). The reference value of each parameter is the fit of the
noise-free run of the same experiment (the pseudo-true value of this model structure;
the plant's own friction, ``nominal``, differs by the structural error of the 2-state
model). Reported per parameter:

* ratio = std(estimates) / mean(reported σ) (1 if the σ is right);
* coverage of θ_ref ± 1σ and ± 2σ (68.3 % and 95.4 % if right and unbiased), and the
  same around the ensemble mean (the σ calibration alone, bias removed).

The row decimation of the fit is varied (1, 5, 20 rows per ms-sample): the filtered
regression rows are correlated over about one filter period, which OLS ignores.

Run alone: ``python studies/uncertainty_calibration.py --out results``.
Short mode: 48 rig-1 runs per decimation, 24 wrist runs at the default decimation, run
serially; full mode: the specs' sample counts on a local Dask cluster of all cores.
"""

from __future__ import annotations

import argparse
import copy
import math
import tomllib
from contextlib import nullcontext
from pathlib import Path
from typing import Any

import numpy as np

from wristdyn.study import Report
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
        r["scenario"]["identify"]["decimate"] = decimate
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


def run(out: Path, short: bool = False) -> dict[str, Any]:
    """Run the sweeps into ``out/<sweep name>``, then compare spreads and σ."""
    import matplotlib.pyplot as plt

    rep = Report("Reported vs observed uncertainty of friction identified by IDIM-LS")
    results: dict[str, dict[int, dict[str, dict[str, float]]]] = {}
    normalised: dict[str, Any] = {}
    other: dict[str, dict[str, dict[str, float]]] = {}
    ctx: Any = nullcontext(None)
    if not short:
        from distributed import Client

        from wristdyn.sweep import local_cluster

        ctx = Client(local_cluster())
    with ctx as client:
        for key, fname in RIGS.items():
            raw = tomllib.loads((SPECS / fname).read_text())
            samples = raw["sweep"]["samples"]
            decs: tuple[int, ...] = DECIMATIONS
            if short:
                samples = 48 if key == "rig1" else 24
                decs = DECIMATIONS if key == "rig1" else (DEFAULT_DECIMATION,)
                if key == "wrist":
                    raw["scenario"]["options"] = {"flags": ["-O1"]}
            results[key] = {}
            jobs: list[tuple[str, int | None]] = [("joint_idim", d) for d in decs]
            if key == "rig1" and _has_idim_ls():
                jobs += [("idim_ls", None), ("idim_ls", 1)]
            for method, d in jobs:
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
                    runs[noisy] = {
                        k: np.asarray(v)
                        for k, v in read_results(out / spec.name).to_pydict().items()
                    }
                noisy_t, truth_t = runs[True], runs[False]
                ok = noisy_t["status"] == "ok"
                stats = {}
                for col in (c for c in noisy_t if c.startswith("est.")):
                    name = col.removeprefix("est.")
                    stats[name] = calibration(
                        noisy_t[col][ok], noisy_t[f"sigma.{name}"][ok], float(truth_t[col][0])
                    )
                    stats[name]["nominal"] = float(noisy_t[f"nominal.{name}"][0])
                    if (
                        method == "joint_idim"
                        and d == DEFAULT_DECIMATION
                        and name.endswith(".coulomb")
                    ):
                        normalised[f"{key} {name}"] = (
                            noisy_t[col][ok] - np.mean(noisy_t[col][ok])
                        ) / noisy_t[f"sigma.{name}"][ok]
                if method == "joint_idim":
                    results[key][d] = stats
                else:
                    other[f"{key}_{method}_d{d or 'default'}"] = stats
    for key, by_d in results.items():
        for name, s in by_d[DEFAULT_DECIMATION].items():
            unit = "N m" if name.endswith("coulomb") else "N m s/rad"
            tag = f"{key}_{name.replace('.', '_')}"
            rep.add(
                f"{tag}_ratio",
                s["ratio"],
                note=f"std(est)/mean(σ), {s['n']} fits, decimation {DEFAULT_DECIMATION}",
            )
            rep.add(f"{tag}_coverage_1sigma", s["coverage_1sigma"], note="θ_ref ± 1σ (0.683)")
            rep.add(f"{tag}_coverage_2sigma", s["coverage_2sigma"], note="θ_ref ± 2σ (0.954)")
            rep.add(
                f"{tag}_coverage_1sigma_about_mean",
                s["coverage_1sigma_about_mean"],
                note="mean ± 1σ (0.683): σ calibration without bias",
            )
            rep.add(
                f"{tag}_estimate",
                s["mean"],
                note=f"{unit}; mean estimate (noise-free fit {s['reference']:.4g}, plant's "
                f"own {s['nominal']:.4g}; bias {s['bias_over_std']:+.2f} std)",
            )
        for d, stats in sorted(by_d.items()):
            for name, s in stats.items():
                if d != DEFAULT_DECIMATION and name.endswith(".coulomb"):
                    rep.add(
                        f"{key}_{name.replace('.', '_')}_ratio_decimation_{d}",
                        s["ratio"],
                        note=f"std(est)/mean(σ) at decimation {d}",
                    )
    for label, stats in other.items():
        s = stats["shaft.coulomb"]
        rep.add(
            f"{label}_shaft_coulomb_ratio",
            s["ratio"],
            note=f"wristdyn.identification IDIM-LS (parallel filter + decimation), "
            f"{s['n']} fits; coverage ±1σ {s['coverage_1sigma']:.2f}, ±2σ "
            f"{s['coverage_2sigma']:.2f}; mean {s['mean']:.4g} N m",
        )
    if not other:
        rep.paragraph(
            "wristdyn.identification.idim is not in this checkout: the comparison with its "
            "IDIM-LS (identifier 'idim_ls') was skipped."
        )
    rep.metrics["calibration_idim_ls"] = other
    rep.metrics["calibration"] = {k: {str(d): v for d, v in r.items()} for k, r in results.items()}
    r1 = results["rig1"]
    ratios = {d: r1[d]["shaft.coulomb"]["ratio"] for d in sorted(r1)}
    rep.paragraph(
        "Reading: a ratio above 1 means the fit claims more precision than it has. On rig 1 "
        "the Coulomb ratio is "
        + ", ".join(f"{v:.2f} at decimation {d}" for d, v in ratios.items())
        + ". Without decimation the rows of the regression are neighbours under one "
        "15 Hz filter period and their errors are correlated, so OLS counts many more "
        "independent residuals than there are and σ is too small; decimating by about the "
        "filter's correlation length restores it. With strong decimation the residual is "
        "dominated by the model's structural error (tendon compliance, armature, the "
        "gearbox's direction-dependent efficiency, cross-axis coupling on the wrist), which "
        "is the same in every run: it inflates σ̂² without adding spread, and σ becomes "
        "pessimistic. Coverage about the noise-free value also carries the noise-induced "
        "bias (noise in q̇ enters sgn(q̇) and the regressor: errors in variables); coverage "
        "about the ensemble mean isolates the σ calibration."
    )
    _plots(plt, out, results, normalised)
    return rep.write(out)


def _plots(plt: Any, out: Path, results: Any, normalised: dict[str, Any]) -> None:
    n = len(normalised)
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.2), squeeze=False)
    x = np.linspace(-4, 4, 200)
    for ax, (label, z) in zip(axes[0], normalised.items(), strict=True):
        ax.hist(z, bins=15, density=True, alpha=0.6, label="(est − mean)/σ")
        ax.plot(x, np.exp(-0.5 * x**2) / math.sqrt(2 * math.pi), "k-", label="N(0, 1)")
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("normalised error [1]")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "normalised_errors.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for key, by_d in results.items():
        ds = sorted(by_d)
        if len(ds) < 2:
            continue
        for name in by_d[ds[0]]:
            ax.plot(ds, [by_d[d][name]["ratio"] for d in ds], "o-", label=f"{key} {name}")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("row decimation of the IDIM fit [1]")
    ax.set_ylabel("std(estimates) / mean(reported σ) [1]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "ratio_vs_decimation.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="results")
    ap.add_argument("--short", action="store_true")
    a = ap.parse_args()
    from wristdyn.study import run_study

    run_study(Path(__file__).stem, Path(a.out), a.short)
