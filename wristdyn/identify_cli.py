"""``wristdyn identify``: fit a drive or rig model to a trace and write the result folder.

    wristdyn identify run1.csv --method closed-loop --model drive \\
        --channel time=t --channel position=q --channel input=u --channel reference=r \\
        --unit position=deg --scale input=Kdrive --unit input="N m" \\
        --friction coulomb-viscous --controller ctl.toml --validate run2.csv --out results/run1

writes ``results/run1/identification.json`` (parameters with value, σ and unit, relative
errors, condition number, wall time, method, options, source files) and the figures
``fit.png`` / ``validation.png`` — atomically: a failed fit leaves earlier results intact.
The controller of a closed-loop trace comes from a TOML file (layout in
:mod:`wristdyn.identification.controller`) or from the inline options ``--pos-kp`` ...
``--drive-gain``. Iterations are printed unless ``--quiet``.

Wire it into the main parser with :func:`add_parser`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from wristdyn.exceptions import SpecError


def _pairs(items: Sequence[str] | None, what: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise SpecError(f"{what} must be NAME=VALUE, got {item!r}")
        out[name.strip()] = value.strip()
    return out


def _floats(items: Sequence[str] | None, what: str) -> dict[str, float]:
    out = {}
    for k, v in _pairs(items, what).items():
        try:
            out[k] = float(v)
        except ValueError:
            raise SpecError(f"{what} {k}={v!r}: the value must be a number") from None
    return out


def _channels(items: Sequence[str] | None) -> dict[str, str | tuple[str, ...]] | None:
    pairs = _pairs(items, "--channel")
    if not pairs:
        return None
    return {
        k: (tuple(c.strip() for c in v.split(",")) if "," in v else v) for k, v in pairs.items()
    }


def _scales(items: Sequence[str] | None) -> dict[str, float | str] | None:
    out: dict[str, float | str] = {}
    for k, v in _pairs(items, "--scale").items():
        try:
            out[k] = float(v)
        except ValueError:
            out[k] = v  # the name of a scalar stored in the file
    return out or None


_INLINE = ("pos_kp", "pos_ki", "pos_kd", "pos_tf", "vel_kp", "vel_ki", "vel_kd", "vel_tf")


def _controller(args: argparse.Namespace) -> Any:
    from wristdyn.identification.controller import (
        controller_from_mapping,
        controller_from_toml,
    )

    inline = {k: getattr(args, k) for k in _INLINE if getattr(args, k) is not None}
    others = [args.fir_taps, args.u_limit, args.u_min, args.u_max, args.drive_gain, args.ts]
    if args.controller:
        if inline or any(o is not None for o in others):
            raise SpecError("give the controller as --controller FILE or inline options, not both")
        return controller_from_toml(args.controller)
    if not inline:
        return None
    d: dict[str, Any] = {}
    pos = {k[4:]: v for k, v in inline.items() if k.startswith("pos_")}
    vel = {k[4:]: v for k, v in inline.items() if k.startswith("vel_")}
    if pos:
        d["position"] = pos
    if vel:
        d["velocity"] = vel
    if args.fir_taps is not None:
        try:
            d["fir_taps"] = [float(t) for t in args.fir_taps.split(",")]
        except ValueError:
            raise SpecError(
                f"--fir-taps must be comma-separated numbers, got {args.fir_taps!r}"
            ) from None
    for key in ("u_limit", "u_min", "u_max", "drive_gain", "ts"):
        if getattr(args, key) is not None:
            d[key] = getattr(args, key)
    return controller_from_mapping(d, "inline controller options")


def run_identify(args: argparse.Namespace) -> int:
    """Run the ``identify`` subcommand from parsed arguments. Returns the exit status."""
    from wristdyn.identification.identify import identify, write_results

    options: dict[str, Any] = {}
    if args.method == "idim-ls":
        if args.position_cutoff is not None:
            options["position_cutoff"] = args.position_cutoff
        if args.no_position_filter:
            options["filter_position"] = False
        if args.decimation is not None:
            options["decimation"] = args.decimation
        if args.input_timing is not None:
            options["input_timing"] = args.input_timing
    else:
        if args.n_sub is not None:
            options["n_sub"] = args.n_sub
    if args.method == "output-error" and args.interval is not None:
        options["interval"] = args.interval
    if args.max_iter is not None and args.method != "idim-ls":
        options["max_iter"] = args.max_iter
    model_options: dict[str, Any] = {}
    if args.inertia is not None:
        model_options["inertia"] = args.inertia
    if args.eps is not None:
        model_options["eps"] = args.eps
    free = [s.strip() for s in args.free.split(",") if s.strip()] if args.free else None
    controller = _controller(args)
    progress = None if args.quiet else sys.stdout
    result = identify(
        args.trace,
        method=args.method,
        model=args.model,
        friction=args.friction,
        controller=controller,
        validate=args.validate,
        channels=_channels(args.channel),
        scales=_scales(args.scale),
        units=_pairs(args.unit, "--unit") or None,
        free=free,
        initial=_floats(args.init, "--init") or None,
        fixed=_floats(args.fix, "--fix") or None,
        model_options=model_options,
        options=options,
        progress=progress,
    )
    path = write_results(
        result,
        args.out,
        figures=not args.no_figures,
        extra={"command": ["wristdyn", "identify", *getattr(args, "_argv", [])]},
    )
    print(result.table())
    print(f"wrote {path}")
    return 0


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``identify`` subcommand to an ``argparse`` subparsers object (the result of
    ``ArgumentParser.add_subparsers``); it dispatches through ``args.func(args)``.
    Returns the new subparser."""
    from wristdyn.identification.identify import METHODS
    from wristdyn.identification.models import FRICTION_VARIANTS

    p = subparsers.add_parser(
        "identify",
        help="identify drive/plant parameters from a trace (IDIM-LS, output-error, closed-loop)",
        description=(__doc__ or "").split("\n\n")[0],
    )
    p.add_argument("trace", help="trace file (.csv, .mat, .parquet)")
    p.add_argument("--method", required=True, choices=METHODS)
    p.add_argument(
        "--model",
        default="drive",
        help="drive | prismatic-drive | tendon_rig_1dof | spherical_wrist_3dof (default drive)",
    )
    p.add_argument("--friction", default="coulomb-viscous", choices=tuple(FRICTION_VARIANTS))
    p.add_argument("--validate", metavar="TRACE2", help="second trace for cross-validation")
    p.add_argument("--out", required=True, metavar="DIR", help="result folder")
    g = p.add_argument_group("trace reading")
    g.add_argument(
        "--channel",
        action="append",
        metavar="NAME=COLUMN",
        help="channel map, e.g. time=t position=q input=u reference=r load=w "
        "(COLUMN may be a comma list for multi-joint channels)",
    )
    g.add_argument(
        "--scale",
        action="append",
        metavar="NAME=FACTOR",
        help="scale factor: a number or the name of a scalar in the file",
    )
    g.add_argument(
        "--unit",
        action="append",
        metavar="NAME=UNIT",
        help="unit of the scaled values, e.g. position=deg",
    )
    g = p.add_argument_group("model and parameters")
    g.add_argument("--free", help="comma-separated names of the fitted parameters")
    g.add_argument("--init", action="append", metavar="NAME=VALUE", help="start value [SI]")
    g.add_argument("--fix", action="append", metavar="NAME=VALUE", help="held value [SI]")
    g.add_argument("--inertia", type=float, help="nominal inertia [kg m^2] or mass [kg]")
    g.add_argument("--eps", type=float, help="friction smoothing speed [rad/s or m/s]")
    g = p.add_argument_group("controller (closed-loop)")
    g.add_argument("--controller", metavar="CTL.toml", help="controller TOML file")
    for loop, unit in (("pos", "velocity per position error"), ("vel", "command per speed error")):
        for gain in ("kp", "ki", "kd", "tf"):
            g.add_argument(
                f"--{loop}-{gain}",
                dest=f"{loop}_{gain}",
                type=float,
                help=f"{'position' if loop == 'pos' else 'velocity'} loop {gain} ({unit})"
                if gain != "tf"
                else "derivative filter time [s]",
            )
    g.add_argument("--fir-taps", help="FIR prefilter taps, comma-separated")
    g.add_argument("--u-limit", type=float, help="symmetric command saturation")
    g.add_argument("--u-min", type=float)
    g.add_argument("--u-max", type=float)
    g.add_argument("--drive-gain", type=float, help="force per command unit")
    g.add_argument("--ts", type=float, help="controller sample time [s] (default 1e-3)")
    g = p.add_argument_group("method options")
    g.add_argument("--position-cutoff", type=float, help="IDIM position filter cut-off [Hz]")
    g.add_argument("--no-position-filter", action="store_true", help="IDIM: no position filter")
    g.add_argument("--decimation", type=int, help="IDIM decimation factor (1: none)")
    g.add_argument("--input-timing", choices=("zoh", "sampled"), help="IDIM input timing")
    g.add_argument("--interval", type=int, help="output-error shooting interval [samples]")
    g.add_argument("--n-sub", type=int, help="RK4 substeps per sample")
    g.add_argument("--max-iter", type=int, help="solver iteration limit")
    g.add_argument("--no-figures", action="store_true", help="write the JSON only")
    g.add_argument("--quiet", action="store_true", help="no iteration output")
    p.set_defaults(func=run_identify)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Stand-alone entry (``python -m wristdyn.identify_cli``), same arguments."""
    from wristdyn.exceptions import WristdynError

    parser = argparse.ArgumentParser(prog="wristdyn")
    sub = parser.add_subparsers(dest="command", required=True)
    add_parser(sub)
    argv_l = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv_l)
    args._argv = argv_l[1:]
    try:
        return int(args.func(args))
    except WristdynError as exc:
        print(f"wristdyn: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
