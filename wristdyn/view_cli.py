"""``wristdyn view``: the rig in Meshcat, optionally playing a trace.

    wristdyn view RIG [--trace FILE] [--speed X] [--fps F] [--html FILE] [--max-mb MB]
                      [--pose DEG ...] [--png FILE] [--open] [--hold S]

Starts a Meshcat server (prints its URL) and keeps it up until Ctrl-C or ``--hold``
seconds. With ``WRISTDYN_NO_VIEWER=1`` no server is started; the scene is still built
and ``--html`` / ``--png`` still written. ``--trace`` takes a file written by
:meth:`wristdyn.trace.Trace.save` (channels ``q`` or ``q.<joint>``, and optionally the
tensions or the motor angles, :mod:`wristdyn.viewer.playback`). ``--html`` writes a
self-contained page of the scene and its animation (refused, with nothing written, if
it would exceed ``--max-mb``).

Wire it into the main parser with :func:`add_parser`.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from wristdyn.units import deg2rad

HELP = "show a rig (and play a trace) in Meshcat, or write it as a static page"


def _cmd_view(args: argparse.Namespace) -> int:
    from wristdyn.trace import load_trace
    from wristdyn.viewer import RigViewer
    from wristdyn.viewer.playback import n_frames

    trace = load_trace(args.trace) if args.trace else None
    viewer = RigViewer(args.rig, mode="offline" if args.offline else "auto", open_browser=args.open)
    try:
        max_bytes = int(args.max_mb * 1e6)
        if args.pose:
            viewer.show_pose([deg2rad(float(a)) for a in args.pose])
        if trace is not None:
            if args.html:
                # refuse a page that would be too large before loading anything
                viewer.check_static_export(n_frames(trace.duration, args.fps), max_bytes)
            pb = viewer.play(trace, speed=args.speed, fps=args.fps)
            print(
                f"playing {args.trace}: {pb.n_frames} frames at {pb.fps:g} frames/s, speed "
                f"{pb.speed:g}, tensions from {pb.tension_origin} (full scale {pb.t_max:.3g} N)"
            )
        if args.html:
            path = viewer.save_html(args.html, max_bytes=max_bytes)
            print(f"wrote {path}")
        if args.png:
            from wristdyn.viewer.screenshot import screenshot_viewer

            print(f"wrote {screenshot_viewer(viewer, Path(args.png))}")
        if viewer.live:
            print(f"meshcat viewer: {viewer.url}")
            _hold(args.hold)
        else:
            print("WRISTDYN_NO_VIEWER is set (or --offline): no Meshcat server started")
    finally:
        viewer.close()
    return 0


def _hold(seconds: float | None) -> None:
    try:
        if seconds is None:
            print("press Ctrl-C to stop the server")
            while True:
                time.sleep(1.0)
        elif seconds > 0:
            time.sleep(seconds)
    except KeyboardInterrupt:
        pass


def add_parser(
    subparsers: argparse._SubParsersAction[argparse.ArgumentParser],
) -> argparse.ArgumentParser:
    """Add the ``view`` subcommand to the ``wristdyn`` parser's subparsers.

    subparsers: what ``ArgumentParser.add_subparsers()`` returned
    Returns the new subparser (its ``func`` default runs the command, returning the exit
    status).
    """
    v = subparsers.add_parser("view", help=HELP, description=HELP)
    v.add_argument("rig", help="rig name (tendon_rig_1dof, spherical_wrist_3dof) or URDF path")
    v.add_argument("--trace", help="trace file (.csv, .mat, .parquet) written by Trace.save")
    v.add_argument("--speed", type=float, default=1.0, help="playback speed factor (default 1)")
    v.add_argument(
        "--fps", type=float, default=30.0, help="display frame rate [frames/s] (default 30)"
    )
    v.add_argument("--html", help="write a self-contained static page to this file")
    v.add_argument(
        "--max-mb",
        type=float,
        default=50.0,
        help="largest static page --html writes [MB] (default 50)",
    )
    v.add_argument("--pose", nargs="+", metavar="DEG", help="joint angles to show [deg]")
    v.add_argument("--png", help="write a screenshot (headless Chromium) to this file")
    v.add_argument("--open", action="store_true", help="open the viewer in a browser")
    v.add_argument(
        "--hold",
        type=float,
        default=None,
        help="keep the server up this long [s] (default: until Ctrl-C)",
    )
    v.add_argument("--offline", action="store_true", help="no server, as with WRISTDYN_NO_VIEWER=1")
    v.set_defaults(func=_cmd_view)
    return v
