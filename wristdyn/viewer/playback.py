"""What a trace gives the viewer: joint angles and tendon tensions over time.

Joint angles [rad] are taken from, in this order of preference:

* one 1-D channel per joint, ``"q.<joint>"`` (what a simulation logs), every joint of
  the rig and no other;
* a channel ``"q"`` (or ``"position"``) of shape (N, n), columns in the rig's joint
  order (1-D for a one-joint rig).

Tendon tensions [N] are taken from a channel ``"tension"`` (N, m), or one 1-D channel
per tendon ``"tension.<t>"`` (or ``"T.<t>"``). Without them they are computed from the
plant state when the trace holds every motor angle ``"theta_m.<t>"`` [rad], with the
drive train's own laws (:mod:`wristdyn.tendon`):

    e = R q − r_m θ_m − e0,   ė = R v − r_m ω_m (zero unless every "v.<j>" and
    "omega_m.<t>" is present),   T = T(e, ė)

and otherwise the tendons are shown at rest, θ_m = R q / r_m, so e = −e0 and each
tendon carries its pretension.

For display the trace is resampled at a fixed frame rate by linear interpolation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from wristdyn.drivetrain import DriveTrain
from wristdyn.exceptions import TraceError
from wristdyn.params import require_positive
from wristdyn.tendon.tendon import tensions as tension_law_values
from wristdyn.trace import Trace

FloatArray = NDArray[np.float64]


def _names(names: Sequence[str]) -> str:
    return ", ".join(names) if names else "(none)"


def _unit(trace: Trace, channel: str, expected: str) -> None:
    unit = trace.units.get(channel, "")
    if unit != expected:
        raise TraceError(f"trace channel {channel!r} is in {unit!r}; the viewer needs {expected!r}")


def _per_name(
    trace: Trace, prefixes: Sequence[str], names: Sequence[str], what: str, unit: str
) -> FloatArray | None:
    """Stack 1-D channels "<prefix><name>" for every name, None if none is present."""
    for prefix in prefixes:
        present = [c for c in trace.channel_names if c.startswith(prefix)]
        if not present:
            continue
        given = [c[len(prefix) :] for c in present]
        unknown = [g for g in given if g not in names]
        missing = [n for n in names if n not in given]
        if unknown or missing:
            raise TraceError(
                f"trace {what} channels {prefix}* name {_names(given)}; the rig's "
                f"{what} are {_names(names)}"
                + (f" (unknown: {_names(unknown)})" if unknown else "")
                + (f" (missing: {_names(missing)})" if missing else "")
            )
        cols = []
        for n in names:
            ch = f"{prefix}{n}"
            arr = trace[ch]
            if arr.ndim != 1:
                raise TraceError(f"trace channel {ch!r} has shape {arr.shape}; expected (N,)")
            _unit(trace, ch, unit)
            cols.append(arr)
        return np.column_stack(cols).astype(float)
    return None


def _matrix(
    trace: Trace, channels: Sequence[str], names: Sequence[str], what: str, unit: str
) -> FloatArray | None:
    for ch in channels:
        if ch not in trace:
            continue
        arr = np.asarray(trace[ch], dtype=float)
        if arr.ndim == 1:
            arr = arr[:, None]
        if arr.shape[1] != len(names):
            raise TraceError(
                f"trace channel {ch!r} has {arr.shape[1]} column(s); the rig has "
                f"{len(names)} {what} ({_names(names)})"
            )
        _unit(trace, ch, unit)
        return arr
    return None


def joint_angles(trace: Trace, joint_names: Sequence[str]) -> FloatArray:
    """Joint angles of a trace in the rig's joint order [rad], shape (N, n).

    trace: the trace; joint_names: the rig's joints, in the order of q
    Raises :class:`TraceError` naming the trace's and the rig's joints when they differ
    in names or count, or when no joint-angle channel exists.
    """
    names = tuple(joint_names)
    q = _per_name(trace, ("q.",), names, "joints", "rad")
    if q is None:
        q = _matrix(trace, ("q", "position"), names, "joints", "rad")
    if q is None:
        raise TraceError(
            f"trace has no joint-angle channel: expected 'q.<joint>' for joints "
            f"{_names(names)}, or 'q' / 'position' of shape (N, {len(names)}); "
            f"it has {_names(trace.channel_names)}"
        )
    return q


@dataclass(frozen=True)
class TensionSource:
    """Tendon tensions of a trace and where they came from.

    tension: T [N], shape (N, m)
    origin: "trace" (a tension channel), "plant state" (computed from θ_m) or "rest"
    """

    tension: FloatArray
    origin: str


def rest_tension(drive: DriveTrain) -> FloatArray:
    """Tensions at rest, T(−e0) (each tendon's pretension) [N], shape (m,)."""
    e = -drive.e0
    return np.asarray(tension_law_values(drive.tendons, e), dtype=float).reshape(-1)


def tendon_tensions(trace: Trace, drive: DriveTrain, q: FloatArray) -> TensionSource:
    """Tendon tensions over a trace (module docstring) [N], shape (N, m).

    trace: the trace; drive: the rig's drive train; q: the trace's joint angles [rad],
    shape (N, n), from :func:`joint_angles`
    """
    tendons = tuple(drive.coupling.tendon_names)
    joints = tuple(drive.coupling.joint_names)
    t = _per_name(trace, ("tension.", "T."), tendons, "tendons", "N")
    if t is None:
        t = _matrix(trace, ("tension",), tendons, "tendons", "N")
    if t is not None:
        return TensionSource(t, "trace")
    theta = _per_name(trace, ("theta_m.",), tendons, "tendons", "rad")
    n = q.shape[0]
    if theta is None:
        return TensionSource(np.tile(rest_tension(drive), (n, 1)), "rest")
    R = drive.coupling.R
    r_m = drive.r_m
    e = q @ R.T - theta * r_m - drive.e0
    e_dot = np.zeros_like(e)
    has_v = all(f"v.{j}" in trace for j in joints)
    has_w = all(f"omega_m.{k}" in trace for k in tendons)
    if has_v and has_w:
        v = _per_name(trace, ("v.",), joints, "joints", "rad/s")
        w = _per_name(trace, ("omega_m.",), tendons, "tendons", "rad/s")
        assert v is not None and w is not None
        e_dot = v @ R.T - w * r_m
    out = np.column_stack(
        [
            np.broadcast_to(np.asarray(law.tension(e[:, k], e_dot[:, k]), dtype=float), (n,))
            for k, law in enumerate(drive.tendons)
        ]
    )
    return TensionSource(out, "plant state")


def frame_times(trace: Trace, fps: float) -> FloatArray:
    """Display frame times t_k = t_0 + k / fps up to the trace's end [s].

    trace: the trace; fps: display frame rate [1/s]
    """
    require_positive("frame_times", fps=fps)
    return trace.time[0] + np.arange(n_frames(trace.duration, fps)) / fps


def n_frames(duration: float, fps: float) -> int:
    """Number of display frames of a trace, floor(duration·fps) + 1 [1].

    duration: trace duration [s]; fps: frame rate [1/s]
    """
    require_positive("n_frames", fps=fps)
    return int(np.floor(duration * fps + 1e-9)) + 1


def resample(time: FloatArray, values: FloatArray, at: FloatArray) -> FloatArray:
    """Linear interpolation of each column of ``values`` (N, k) at times ``at`` [s]."""
    return np.column_stack([np.interp(at, time, values[:, j]) for j in range(values.shape[1])])
