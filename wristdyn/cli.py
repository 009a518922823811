"""The ``wristdyn`` command line.

Subcommands:
  urdf build [--out DIR]     regenerate the rigs' URDFs from their dataclasses
  urdf check FILE...         validate URDF files (mass, inertia, axes, spherical rigs)
  summary [--out DIR]        dynamics summary of both rigs (the quick-start main job)
  params RIG                 every parameter of a rig with its unit and source
  calibrate                  the wrist's 10 V no-load joint speeds vs thesis 5.7
  view RIG [--trace FILE] [--html FILE]
                             Meshcat viewer with tendons (tension colour, slack)
  identify TRACE --method {idim-ls,output-error,closed-loop} --out DIR
                             friction identification from a trace file
  coupling RIG               cross-coupling tables (inertial, transmission, closed loop)
  sweep SPEC.toml --out DIR  parameter sweeps / Monte Carlo on Dask, resumable
  study NAME|all [--out DIR] [--short]
                             thesis reproduction and analysis studies (studies/*.py)
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from wristdyn.exceptions import WristdynError


def _cmd_urdf_build(args: argparse.Namespace) -> int:
    from wristdyn.rigs import RIGS, get_rig
    from wristdyn.urdf_writer import write_urdf

    out = Path(args.out)
    for name in RIGS:
        path = write_urdf(get_rig(name).description(), out / f"{name}.urdf")
        print(f"wrote {path}")
    return 0


def _cmd_urdf_check(args: argparse.Namespace) -> int:
    from wristdyn.model import load_rig

    for f in args.files:
        rig = load_rig(Path(f))
        print(f"{f}: ok ({rig.name}, {rig.kind}, joints {', '.join(rig.joint_names)})")
    return 0


def _cmd_summary(args: argparse.Namespace) -> int:
    from wristdyn.summary import write_summary

    md, _ = write_summary(Path(args.out))
    print(md)
    print(f"wrote {Path(args.out) / 'summary.json'} and summary.md")
    return 0


def _cmd_params(args: argparse.Namespace) -> int:
    from wristdyn.params import describe
    from wristdyn.rigs import get_rig

    for f in describe(get_rig(args.rig)):
        print(f"{f.name:28s} {f.value!s:28s} [{f.unit}]  {f.source}")
    return 0


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from wristdyn.calibration import format_no_load_table, no_load_speeds

    print(format_no_load_table(no_load_speeds(voltage=args.voltage)))
    return 0


def _cmd_study(args: argparse.Namespace) -> int:
    from wristdyn.study import available_studies, run_study

    names = available_studies() if args.name == "all" else [args.name]
    for k, name in enumerate(names, 1):
        print(f"study {k}/{len(names)}: {name}", flush=True)
        run_study(name, Path(args.out), short=args.short, log=lambda s: print(s, flush=True))
    print(f"results in {Path(args.out).resolve()}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``wristdyn`` command."""
    p = argparse.ArgumentParser(prog="wristdyn", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    urdf = sub.add_parser("urdf", help="generate or check URDF files")
    usub = urdf.add_subparsers(dest="urdf_command", required=True)
    b = usub.add_parser("build", help="regenerate urdf/*.urdf from the rig dataclasses")
    b.add_argument("--out", default="urdf", help="output folder (default: urdf)")
    b.set_defaults(func=_cmd_urdf_build)
    c = usub.add_parser("check", help="validate URDF files")
    c.add_argument("files", nargs="+")
    c.set_defaults(func=_cmd_urdf_check)
    s = sub.add_parser("summary", help="dynamics summary of both rigs")
    s.add_argument("--out", default="results", help="output folder (default: results)")
    s.set_defaults(func=_cmd_summary)
    pr = sub.add_parser("params", help="list a rig's parameters with units and sources")
    pr.add_argument("rig")
    pr.set_defaults(func=_cmd_params)
    cal = sub.add_parser("calibrate", help="wrist no-load joint speeds vs thesis 5.7")
    cal.add_argument("--voltage", type=float, default=10.0, help="motor voltage [V]")
    cal.set_defaults(func=_cmd_calibrate)
    st = sub.add_parser("study", help="run a study, or all of them")
    st.add_argument("name", help="study name (file in studies/) or 'all'")
    st.add_argument("--out", default="results", help="results folder (default: results)")
    st.add_argument("--short", action="store_true", help="short mode (CI)")
    st.set_defaults(func=_cmd_study)
    from wristdyn.coupling_cli import add_parser as add_coupling
    from wristdyn.identify_cli import add_parser as add_identify
    from wristdyn.sweep_cli import add_parser as add_sweep
    from wristdyn.view_cli import add_parser as add_view

    for add in (add_view, add_identify, add_coupling, add_sweep):
        add(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point. Returns the exit status; a WristdynError prints one line and exits 2."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except WristdynError as exc:
        print(f"wristdyn: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
