"""A short dynamics summary of each rig: masses, inertias at home, M(q) conditioning.

This is what ``wristdyn summary`` prints and writes (``summary.json``, ``summary.md``).
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from wristdyn.model import RigModel, load_rig
from wristdyn.urdf_writer import write_atomic


def rig_summary(rig: RigModel, grid_points: int = 9) -> dict[str, Any]:
    """Masses, home-pose joint-space inertia and M(q) condition range of a rig.

    rig: the loaded rig
    grid_points: points per joint on the workspace grid (within the joint limits)
    Returns a JSON-ready dict: link masses [kg], total moving mass [kg], M(0) [kg m²],
    gravity torque at home [N m], min/max condition number of M over the grid.
    """
    model, data = rig.model, rig.data()
    q0 = np.zeros(rig.nq)
    m0 = pin.crba(model, data, q0)
    m0 = np.triu(m0) + np.triu(m0, 1).T
    axes = [np.linspace(lo, hi, grid_points) for lo, hi in zip(rig.lower, rig.upper, strict=True)]
    conds = []
    for q in itertools.product(*axes):
        m = pin.crba(model, data, np.array(q))
        m = np.triu(m) + np.triu(m, 1).T
        conds.append(float(np.linalg.cond(m)))
    masses = {model.names[i]: float(model.inertias[i].mass) for i in range(1, model.njoints)}
    return {
        "rig": rig.name,
        "urdf": str(rig.urdf_path.name),
        "kind": rig.kind,
        "joints": list(rig.joint_names),
        "body_mass_kg": masses,
        "moving_mass_kg": float(sum(masses.values())),
        "mass_matrix_home_kgm2": m0.tolist(),
        "gravity_torque_home_Nm": pin.computeGeneralizedGravity(model, data, q0).tolist(),
        "mass_matrix_condition": {
            "min": min(conds),
            "max": max(conds),
            "grid_points_per_joint": grid_points,
        },
    }


def format_summary(s: dict[str, Any]) -> str:
    """A markdown section for one rig summary."""
    lines = [f"## {s['rig']} ({s['kind']}, joints {', '.join(s['joints'])})", ""]
    lines += [
        "| joint | body mass [kg] | M_ii at home [kg m²] | gravity at home [N m] |",
        "|---|---|---|---|",
    ]
    m0 = np.array(s["mass_matrix_home_kgm2"])
    for i, j in enumerate(s["joints"]):
        lines.append(
            f"| {j} | {s['body_mass_kg'][j]:.4f} | {m0[i, i]:.4e} | "
            f"{s['gravity_torque_home_Nm'][i]:+.3e} |"
        )
    c = s["mass_matrix_condition"]
    lines += [
        "",
        f"Moving mass {s['moving_mass_kg']:.4f} kg; cond M(q) over a "
        f"{c['grid_points_per_joint']}-point-per-joint grid: {c['min']:.3f} … {c['max']:.3f}",
        "",
    ]
    return "\n".join(lines)


def write_summary(
    out: Path, rigs: tuple[str, ...] = ("tendon_rig_1dof", "spherical_wrist_3dof")
) -> tuple[str, list[dict[str, Any]]]:
    """Compute the summary of each rig; write ``summary.json`` and ``summary.md`` in ``out``
    atomically. Returns (markdown text, list of summaries)."""
    summaries = [rig_summary(load_rig(r)) for r in rigs]
    md = "# wristdyn dynamics summary\n\n" + "\n".join(format_summary(s) for s in summaries)
    out = Path(out)
    write_atomic(out / "summary.json", json.dumps(summaries, indent=2) + "\n")
    write_atomic(out / "summary.md", md)
    return md, summaries
