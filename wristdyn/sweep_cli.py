"""The ``wristdyn sweep`` subcommand: run or resume a parameter sweep / Monte-Carlo study.

    wristdyn sweep SPEC.toml --out DIR [--scheduler ADDRESS] [--workers N] [--serial] [--quiet]

Runs on a local Dask cluster (processes, one per core) unless ``--scheduler`` names an
existing cluster (used as it is) or ``--serial`` runs everything in this process. A
rerun with the same spec and DIR computes only the chunks not yet written. Ctrl-C or
SIGTERM stop it cleanly (tasks cancelled, the local cluster closed); a SIGKILL loses at
most the chunks in flight. Wire it into
the main parser with :func:`add_parser`.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from typing import Any


def _terminate(signum: int, frame: Any) -> None:
    """SIGTERM ends the sweep like Ctrl-C: futures cancelled, the local cluster closed;
    the partitions written so far stay, and a rerun resumes."""
    raise KeyboardInterrupt(f"signal {signum}")


def _cmd_sweep(args: argparse.Namespace) -> int:
    from wristdyn.sweep import load_spec, run_sweep

    signal.signal(signal.SIGTERM, _terminate)
    spec = load_spec(args.spec)
    out = Path(args.out) if args.out else Path("results") / "sweeps" / spec.name
    try:
        res = run_sweep(
            spec,
            out,
            scheduler=args.scheduler,
            workers=args.workers,
            serial=args.serial,
            progress=None if args.quiet else sys.stderr,
        )
    except KeyboardInterrupt:
        print(
            f"\nsweep {spec.name}: interrupted; finished chunks are in {out.resolve()}, "
            "run the same command again to resume",
            file=sys.stderr,
        )
        return 130
    where = "serial" if args.serial else (args.scheduler or f"local cluster, {res.workers} workers")
    if not res.computed:
        where = "nothing left to compute"
    print(
        f"sweep {spec.name}: {res.n_runs} runs in {res.n_chunks} chunks; computed "
        f"{len(res.computed)} chunks ({res.runs_computed} runs, {res.runs_per_second:.1f} runs/s, "
        f"{where}), skipped {len(res.skipped)} finished; results in {out.resolve()}"
    )
    return 0


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {n}")
    return n


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand to the main parser's subparsers; returns it.

    subparsers: the object ``ArgumentParser.add_subparsers()`` returned
    """
    p: argparse.ArgumentParser = subparsers.add_parser(
        "sweep",
        help="run or resume a parameter sweep / Monte-Carlo study (TOML spec) on Dask",
        description=__doc__.split("\n")[0],
    )
    p.add_argument("spec", help="sweep spec (TOML), e.g. studies/specs/wrist_design.toml")
    p.add_argument("--out", help="results folder (default: results/sweeps/<sweep name>)")
    p.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://h:8786")
    p.add_argument(
        "--workers", type=_positive_int, help="local cluster processes (default: all cores)"
    )
    p.add_argument("--serial", action="store_true", help="run in this process, without Dask")
    p.add_argument("--quiet", action="store_true", help="no progress line")
    p.set_defaults(func=_cmd_sweep)
    return p
