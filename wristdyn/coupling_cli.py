"""``wristdyn coupling RIG``: one-off cross-coupling analyses, printed as tables.

Register with :func:`add_parser` on the ``wristdyn`` subparsers. Prints the deg/deg
table per axis pair of each requested part (inertial, transmission, closed loop) and,
with the inertial part, the verdict on thesis 5.5's "inertial coupling is not a factor
below 10 rpm". Units at this edge: slack in mm, angles in degrees, everything else SI.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

PARTS = ("inertial", "transmission", "closed-loop")


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``coupling`` subcommand to an argparse subparsers object; returns it."""
    from wristdyn.coupling.servo import CONTROLLERS

    p = subparsers.add_parser(
        "coupling",
        help="cross-coupling of a rig: inertial, transmission (slack), closed loop",
        description=__doc__.split("\n")[0],
    )
    p.add_argument("rig", help="rig name, e.g. spherical_wrist_3dof")
    p.add_argument(
        "--parts",
        default="inertial,transmission",
        help=f"comma-separated parts from {', '.join(PARTS)} or 'all' "
        "(default: inertial,transmission; closed-loop compiles and simulates)",
    )
    p.add_argument("--grid", type=int, default=13, help="workspace points per distal joint")
    p.add_argument("--slack-mm", type=float, default=0.5, help="lost tendon length [mm]")
    p.add_argument(
        "--pretension", type=float, default=None, help="home pretension [N] (default: rig's)"
    )
    p.add_argument(
        "--controller",
        action="append",
        choices=CONTROLLERS,
        help="closed-loop controller (repeatable; default all)",
    )
    p.add_argument("--duration", type=float, default=6.0, help="closed-loop run length [s]")
    p.add_argument("--step-deg", type=float, default=45.0, help="closed-loop step [deg]")
    p.add_argument("--sine-deg", type=float, default=10.0, help="closed-loop sine amplitude [deg]")
    p.add_argument("--sine-omega", type=float, default=1.0, help="closed-loop sine ω [rad/s]")
    p.add_argument("--percent", action="store_true", help="print %% instead of deg/deg")
    p.set_defaults(func=run_cli)
    return p


def run_cli(args: argparse.Namespace) -> int:
    """Run the analyses named by ``args`` and print their tables; returns 0."""
    from wristdyn.coupling.report import (
        AnalysisSettings,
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
    from wristdyn.exceptions import ParameterError
    from wristdyn.model import load_rig
    from wristdyn.rigs import get_rig
    from wristdyn.units import deg2rad, mm2m, rad2deg

    text = args.parts.strip()
    parts = PARTS if text == "all" else tuple(s.strip() for s in text.split(","))
    unknown = [s for s in parts if s not in PARTS]
    if unknown:
        raise ParameterError(f"coupling: unknown parts {unknown}; choose from {PARTS} or 'all'")
    params = get_rig(args.rig)
    if args.pretension is not None:
        if not hasattr(params, "pretension"):
            raise ParameterError(f"coupling: rig {args.rig!r} has no pretension parameter")
        params = dataclasses.replace(params, pretension=float(args.pretension))
    rig = load_rig(args.rig)
    if rig.nq < 2:
        raise ParameterError(
            f"coupling: rig {args.rig!r} has {rig.nq} joint; cross-coupling needs at least 2"
        )
    drive = params.drive_train()
    st = dataclasses.replace(
        AnalysisSettings(),
        grid=int(args.grid),
        slack=mm2m(float(args.slack_mm)),
        duration=float(args.duration),
        step_amplitude=deg2rad(float(args.step_deg)),
        sine_amplitude=deg2rad(float(args.sine_deg)),
        sine_omega=float(args.sine_omega),
        controllers=tuple(args.controller or AnalysisSettings().controllers),
        payloads=(0.0,),
        stiffness_factors=(1.0,),
        slack_values=(mm2m(float(args.slack_mm)),),
    )
    inertial = analyse_inertial(rig, drive, st) if "inertial" in parts else None
    trans = analyse_transmission(rig, drive, st) if "transmission" in parts else None
    closed = analyse_closed_loop(rig, drive, st) if "closed-loop" in parts else None
    cols = summary_columns(inertial, trans, closed, omega=st.sine_omega)
    unit = "%" if args.percent else "deg/deg"
    for part, columns in cols.items():
        title = part.replace("_", " ")
        print(f"\n## {title} coupling [{unit}]: motion of j per motion of i\n")
        print(markdown_pair_table(pair_table(rig.joint_names, columns), percent=args.percent))
    if trans is not None:
        print(
            f"\nslack: lost length {args.slack_mm:g} mm per tendon, "
            f"pretension {trans.pretension:g} N"
        )
        for j, w in trans.free_play.items():
            print(f"  free play of joint {j}'s pair: {rad2deg(w):.4g} deg")
        W = loop_width_matrix(trans, rig.joint_names)
        print("\nquasi-static hysteresis loop widths [deg], motors locked, no load:")
        rows = pair_table(rig.joint_names, {"loop width": rad2deg(1.0) * W})
        print(markdown_pair_table(rows, fmt=".4g", unit="deg"))
    if inertial is not None:
        print()
        spreads = None if closed is None else perturbation_spreads(rig, drive, closed, st)
        print(inertial_verdict(inertial, closed, st.slack, spreads).text())
    return 0
