"""Measured and simulated time traces: loading, validation, unit conversion, saving.

A :class:`Trace` is a regularly sampled time axis ``time`` [s] with named channels
(``"input"``, ``"position"``, ``"reference"``, ...) in SI units. Each channel is 1-D with
one value per sample, or 2-D ``(N, k)`` for multi-joint quantities (the position of a
3-DOF wrist is ``(N, 3)``). A trace keeps where it came from (``source``) and the SI unit
of every channel (``units``); it checks itself when built, so a trace that exists is
usable: finite values, strictly increasing time, regular sampling within a tolerance,
one value per sample in every channel.

:func:`load_trace` reads the formats labs use and maps the names in the file to
wristdyn channel names:

* CSV: one header row of names, then one row per sample (``,`` ``;`` or tab separated).
  Leading lines starting with ``#`` are comments; a comment ``# name = value`` (or
  ``# name: value``) with a numeric value stores a scalar, e.g. ``# Kdrive = 2.5``.
* MATLAB ``.mat`` v4/v5/v7 through :func:`scipy.io.loadmat`, and v7.3 (an HDF5 file)
  through h5py. Column ``(N, 1)`` and row ``(1, N)`` vectors become 1-D channels, ``1x1``
  matrices are scalars, ``(N, k)`` matrices are multi-joint channels. Fields of a scalar
  struct are reached with a dot: ``"data.q"``.
* Parquet through pyarrow. Numeric columns, and list / fixed-size-list columns for
  multi-joint channels. Scalars are key-value entries of the schema metadata.

A multi-joint channel can also be assembled from several 1-D columns, either listed
(``position=("q1", "q2", "q3")``) or named ``q[0]``, ``q[1]``, ... and requested as ``"q"``
(the layout :meth:`Trace.save` writes to CSV and Parquet).

Values are converted at load time: ``value [SI] = raw × scale × factor(unit)``, where
``scale`` is a number or the name of a scalar stored in the file (a drive gain [N/V], a
sensor gain [rad/V]) and ``unit`` the unit the scaled values are in. The factor comes from
:mod:`wristdyn.units` (see :func:`unit_info`); the trace stores the SI unit.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import difflib
import io
import json
import math
import numbers
import os
import re
import secrets
import shutil
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import IO, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wristdyn import units as _units
from wristdyn.exceptions import TraceError, UnknownNameError
from wristdyn.params import require_positive

__all__ = [
    "SUPPORTED_EXTENSIONS",
    "Trace",
    "UnitInfo",
    "known_units",
    "load_trace",
    "resample",
    "sampling_irregularities",
    "to_si",
    "unit_info",
]

FloatArray = NDArray[np.floating[Any]]  # float64 once inside a Trace

#: file extensions :func:`load_trace` reads and :meth:`Trace.save` writes
SUPPORTED_EXTENSIONS = (".csv", ".mat", ".parquet")

_TIME = "time"
_META_KEY = "wristdyn"  # CSV comment / Parquet schema metadata key of a saved trace
_MAT_META_VAR = "wristdyn_meta"  # MATLAB char variable holding the same JSON
_MATLAB_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,62}$")
_INDEXED = re.compile(r"^(?P<base>.+)\[(?P<index>\d+)\]$")


# ----------------------------------------------------------------------------- units


@dataclass(frozen=True)
class UnitInfo:
    """A unit string known to traces.

    unit: the canonical spelling, e.g. ``"deg/s"``
    quantity: the physical quantity, e.g. ``"angular velocity"``
    si: the SI unit of that quantity, e.g. ``"rad/s"``
    factor: SI value per unit value [si/unit]; ``value_si = value × factor``
    """

    unit: str
    quantity: str
    si: str
    factor: float

    @property
    def is_si(self) -> bool:
        """True if the unit is the SI unit of its quantity (factor 1)."""
        return self.unit == self.si


def _build_unit_table() -> dict[str, UnitInfo]:
    deg = _units.deg2rad(1.0)  # [rad] per [deg]
    rpm = _units.rpm2rads(1.0)  # [rad/s] per [rpm]
    inch = _units.inch2m(1.0)  # [m] per [in]
    ozin = _units.ozin2nm(1.0)  # [N m] per [oz-in]
    rows = [
        ("1", "dimensionless", "1", 1.0),
        ("s", "time", "s", 1.0),
        ("rad", "angle", "rad", 1.0),
        ("deg", "angle", "rad", deg),
        ("rad/s", "angular velocity", "rad/s", 1.0),
        ("deg/s", "angular velocity", "rad/s", deg),
        ("rpm", "angular velocity", "rad/s", rpm),
        ("rad/s^2", "angular acceleration", "rad/s^2", 1.0),
        ("deg/s^2", "angular acceleration", "rad/s^2", deg),
        ("m", "length", "m", 1.0),
        ("in", "length", "m", inch),
        ("m/s", "velocity", "m/s", 1.0),
        ("in/s", "velocity", "m/s", inch),
        ("m/s^2", "acceleration", "m/s^2", 1.0),
        ("N", "force", "N", 1.0),
        ("N m", "torque", "N m", 1.0),
        ("oz-in", "torque", "N m", ozin),
        ("V", "voltage", "V", 1.0),
        ("A", "current", "A", 1.0),
    ]
    return {u: UnitInfo(u, q, si, f) for u, q, si, f in rows}


_UNIT_TABLE = _build_unit_table()
_UNIT_ALIASES = {
    "Nm": "N m",
    "N*m": "N m",
    "N.m": "N m",
    "N·m": "N m",
    "oz in": "oz-in",
    "rad/s2": "rad/s^2",
    "rad/s²": "rad/s^2",
    "deg/s2": "deg/s^2",
    "deg/s²": "deg/s^2",
    "m/s2": "m/s^2",
    "m/s²": "m/s^2",
    "°": "deg",
    "°/s": "deg/s",
}


def known_units() -> dict[str, tuple[str, ...]]:
    """The unit strings traces accept, grouped by physical quantity.

    Returns ``{quantity: (unit, ...)}``; the first unit of each group is SI. Aliases
    (``"Nm"`` for ``"N m"``, ``"rad/s2"`` for ``"rad/s^2"``, ...) are accepted too.
    """
    out: dict[str, list[str]] = {}
    for info in _UNIT_TABLE.values():
        out.setdefault(info.quantity, []).append(info.unit)
    return {q: tuple(us) for q, us in out.items()}


def _known_units_text() -> str:
    return "; ".join(f"{q}: {', '.join(us)}" for q, us in known_units().items())


def unit_info(unit: str) -> UnitInfo:
    """Look up a unit string (canonical or alias).

    unit: a unit string such as ``"deg"``, ``"N m"``, ``"rpm"``, ``"1"`` (dimensionless)
    Returns its :class:`UnitInfo` (quantity, SI unit, factor to SI [si/unit]).
    Raises :class:`TraceError` listing the known units if the string is unknown.
    """
    if not isinstance(unit, str):
        raise TraceError(f"unit must be a string, got {unit!r}; known: {_known_units_text()}")
    key = " ".join(unit.split())
    key = _UNIT_ALIASES.get(key, key)
    try:
        return _UNIT_TABLE[key]
    except KeyError:
        raise TraceError(f"unknown unit {unit!r}; known: {_known_units_text()}") from None


def to_si(values: ArrayLike, unit: str) -> tuple[FloatArray, str]:
    """Convert values from a known unit to SI.

    values: numbers in ``unit`` [unit]
    unit: their unit (see :func:`known_units`)
    Returns ``(values × factor [SI], SI unit string)``.
    """
    info = unit_info(unit)
    return np.asarray(values, dtype=np.float64) * info.factor, info.si


# ------------------------------------------------------------------------ validation


def sampling_irregularities(time: ArrayLike, dt_tolerance: float = 0.01) -> NDArray[np.intp]:
    """Indices of samples whose preceding interval is off the median sample period.

    time: strictly increasing sample times [s]
    dt_tolerance: allowed relative deviation of each interval from the median [1]
    Returns the indices ``i`` (≥ 1) with ``|t[i] - t[i-1] - median(dt)| > tol × median(dt)``;
    empty when the sampling is regular. A gap (a missing stretch of samples) shows up here.
    """
    t = np.asarray(time, dtype=np.float64).reshape(-1)
    if t.size < 2:
        return np.zeros(0, dtype=np.intp)
    d = np.diff(t)
    med = float(np.median(d))
    return np.flatnonzero(np.abs(d - med) > dt_tolerance * med) + 1


def _nonfinite_word(x: float) -> str:
    if math.isnan(x):
        return "NaN"
    return "inf" if x > 0 else "-inf"


def _as_numeric(label: str, values: Any) -> FloatArray:
    arr = np.asarray(values)
    if arr.dtype.kind == "c":
        raise TraceError(f"{label} is complex (dtype {arr.dtype}); traces hold real values")
    if arr.dtype.kind not in "biuf":
        raise TraceError(f"{label} is not numeric (dtype {arr.dtype})")
    return np.array(arr, dtype=np.float64, copy=True)


def _check_time(time: FloatArray, dt_tolerance: float, allow_irregular: bool) -> None:
    if time.ndim != 1:
        raise TraceError(f"time must be 1-D, got shape {time.shape}")
    if time.size < 2:
        raise TraceError(f"a trace needs at least 2 samples, time has {time.size}")
    bad = np.flatnonzero(~np.isfinite(time))
    if bad.size:
        i = int(bad[0])
        more = f" ({bad.size} non-finite time samples in all)" if bad.size > 1 else ""
        raise TraceError(f"time sample {i} is {_nonfinite_word(float(time[i]))}{more}")
    d = np.diff(time)
    bad = np.flatnonzero(d <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise TraceError(
            f"time is not increasing at sample {i}: t[{i - 1}]={float(time[i - 1])!r} s, "
            f"t[{i}]={float(time[i])!r} s"
        )
    if allow_irregular:
        return
    bad = sampling_irregularities(time, dt_tolerance)
    if bad.size:
        i = int(bad[0])
        med = float(np.median(d))
        dti = float(d[i - 1])
        kind = ""
        if dti > 1.5 * med:
            kind = f", a gap of about {round(dti / med) - 1} missing sample(s)"
        more = f"; {bad.size} intervals out of tolerance in all" if bad.size > 1 else ""
        raise TraceError(
            f"irregular sampling: sample {i} (t={float(time[i]):.6g} s) has dt={dti:.6g} s"
            f"{kind}, median {med:.6g} s, tolerance {dt_tolerance * 100:g} %{more} "
            "(pass allow_irregular=True to keep it, or resample)"
        )


def _check_channel(name: str, arr: FloatArray, time: FloatArray) -> None:
    label = f"channel {name!r}"
    n = time.size
    if arr.ndim not in (1, 2):
        raise TraceError(f"{label} must be 1-D (N,) or 2-D (N, k), got shape {arr.shape}")
    if arr.shape[0] != n:
        hint = ""
        if arr.ndim == 2 and arr.shape[1] == n:
            hint = f" (shape {arr.shape}: samples must run along the first axis; transpose it)"
        raise TraceError(f"length mismatch: {label} has {arr.shape[0]} samples, time has {n}{hint}")
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        i = int(bad[0][0])
        col = f", column {int(bad[0][1])}" if arr.ndim == 2 else ""
        value = float(arr[tuple(bad[0])])
        more = f" ({len(bad)} non-finite values in all)" if len(bad) > 1 else ""
        raise TraceError(
            f"{label} sample {i}{col} (t={float(time[i]):.6g} s) is {_nonfinite_word(value)}{more}"
        )


def _check_channel_name(name: Any) -> str:
    if not isinstance(name, str) or not name:
        raise TraceError(f"channel names must be non-empty strings, got {name!r}")
    if name == _TIME:
        raise TraceError("'time' is the time axis, not a channel; pass it as time=")
    return name


def _freeze(arr: FloatArray) -> FloatArray:
    arr.setflags(write=False)
    return arr


# ----------------------------------------------------------------------------- Trace


@dataclass(frozen=True, eq=False)
class Trace:
    """A regularly sampled trace with named channels in SI units.

    time: sample times, strictly increasing, 1-D (N,) [s]
    channels: name → values, each (N,) or (N, k) (k joints) [SI unit of the channel]
    units: name → SI unit string for every channel (``"rad"``, ``"N m"``, ``"1"``, ...);
        ``"time"`` may be given and must be ``"s"``; it is always added
    source: where the data came from: a file path, or ``"simulated: <how>"``
    meta: free-form provenance (file names, scales, declared units); read-only
    dt_tolerance: allowed relative deviation of each sample interval from the median [1]
    allow_irregular: skip the regular-sampling check (time must still increase)

    Arrays are copied to float64 and made read-only. Building a trace raises
    :class:`TraceError` naming the channel, the sample and the value for a non-finite value,
    a non-increasing time, an interval off the median by more than ``dt_tolerance``, or a
    channel whose length differs from ``time``.
    """

    time: FloatArray
    channels: Mapping[str, FloatArray]
    units: Mapping[str, str]
    source: str
    meta: Mapping[str, Any] = field(default_factory=dict)
    dt_tolerance: float = 0.01
    allow_irregular: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.source, str) or not self.source.strip():
            raise TraceError(
                f"a trace needs a source (file path or 'simulated: ...'), got {self.source!r}"
            )
        require_positive("Trace", dt_tolerance=self.dt_tolerance)
        time = _as_numeric("time", self.time)
        _check_time(time, self.dt_tolerance, self.allow_irregular)
        if not isinstance(self.channels, Mapping):
            raise TraceError(
                f"channels must be a mapping name -> array, got {type(self.channels).__name__}"
            )
        chans: dict[str, FloatArray] = {}
        for name, values in self.channels.items():
            _check_channel_name(name)
            arr = _as_numeric(f"channel {name!r}", values)
            _check_channel(name, arr, time)
            chans[name] = _freeze(arr)
        units = self._normalise_units(chans)
        object.__setattr__(self, "time", _freeze(time))
        object.__setattr__(self, "channels", MappingProxyType(chans))
        object.__setattr__(self, "units", MappingProxyType(units))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))

    def _normalise_units(self, chans: Mapping[str, FloatArray]) -> dict[str, str]:
        given = dict(self.units)
        extra = sorted(set(given) - set(chans) - {_TIME})
        if extra:
            raise TraceError(
                f"units given for {extra}, which are not channels; channels: "
                f"{', '.join(chans) or '(none)'}"
            )
        missing = [n for n in chans if n not in given]
        if missing:
            raise TraceError(
                f"no unit stated for channel(s) {missing}; known units: {_known_units_text()}"
            )
        out = {_TIME: "s"}
        for name, unit in given.items():
            info = unit_info(unit)
            if name == _TIME and info.unit != "s":
                raise TraceError(f"time is in s, got unit {unit!r}")
            if not info.is_si:
                raise TraceError(
                    f"channel {name!r}: unit {unit!r} is not SI; a Trace stores {info.si!r} "
                    "(convert with load_trace(units=...) or to_si)"
                )
            out[name] = info.unit
        return {_TIME: "s", **{n: out[n] for n in chans}}

    # -- access

    @property
    def dt(self) -> float:
        """Median sample period [s]."""
        return float(np.median(np.diff(self.time)))

    @property
    def channel_names(self) -> tuple[str, ...]:
        """Channel names, in order (without ``"time"``)."""
        return tuple(self.channels)

    @property
    def duration(self) -> float:
        """Last minus first sample time [s]."""
        return float(self.time[-1] - self.time[0])

    def __len__(self) -> int:
        """Number of samples N."""
        return int(self.time.size)

    def __contains__(self, name: object) -> bool:
        return name == _TIME or name in self.channels

    def __getitem__(self, name: str) -> FloatArray:
        """Values of channel ``name`` [its unit]; ``"time"`` gives the time axis [s].

        Raises :class:`UnknownNameError` listing the channel names.
        """
        if name == _TIME:
            return self.time
        try:
            return self.channels[name]
        except KeyError:
            raise UnknownNameError(
                f"unknown channel {name!r}; channels: time, {', '.join(self.channels)}"
            ) from None

    def __repr__(self) -> str:
        chans = ", ".join(
            f"{n}{'' if a.ndim == 1 else str(a.shape[1:])} [{self.units[n]}]"
            for n, a in self.channels.items()
        )
        return (
            f"Trace({len(self)} samples, t={self.time[0]:.6g}..{self.time[-1]:.6g} s, "
            f"dt={self.dt:.6g} s; {chans}; source={self.source!r})"
        )

    # -- derived traces

    def slice(self, t0: float | None = None, t1: float | None = None) -> Trace:
        """The samples with ``t0 <= time <= t1``, as a new trace.

        t0: start time, None for the first sample [s]
        t1: end time, None for the last sample [s]
        Raises :class:`TraceError` if fewer than 2 samples fall in the window.
        """
        lo = float(self.time[0]) if t0 is None else float(t0)
        hi = float(self.time[-1]) if t1 is None else float(t1)
        if not hi >= lo:
            raise TraceError(f"slice: t1={hi!r} s is before t0={lo!r} s")
        i0 = int(np.searchsorted(self.time, lo, side="left"))
        i1 = int(np.searchsorted(self.time, hi, side="right"))
        if i1 - i0 < 2:
            raise TraceError(
                f"slice [{lo:.6g}, {hi:.6g}] s holds {max(i1 - i0, 0)} sample(s); the trace "
                f"spans [{self.time[0]:.6g}, {self.time[-1]:.6g}] s"
            )
        return dataclasses.replace(
            self,
            time=self.time[i0:i1],
            channels={n: a[i0:i1] for n, a in self.channels.items()},
            meta={**self.meta, "slice": (float(self.time[i0]), float(self.time[i1 - 1]))},
        )

    def with_channels(
        self,
        channels: Mapping[str, ArrayLike] | None = None,
        units: Mapping[str, str] | None = None,
        *,
        drop: Iterable[str] = (),
    ) -> Trace:
        """A new trace with channels added, replaced or dropped.

        channels: name → values (N,) or (N, k) [SI unit]; replaces a channel of that name
        units: SI unit per new channel; a replaced channel keeps its unit unless given
        drop: names of channels to leave out
        """
        new = dict(channels or {})
        unit_map = dict(units or {})
        drop_set = set(drop)
        unknown = sorted(drop_set - set(self.channels))
        if unknown:
            raise UnknownNameError(
                f"cannot drop {unknown}: not channels; channels: {', '.join(self.channels)}"
            )
        chans: dict[str, Any] = {n: a for n, a in self.channels.items() if n not in drop_set}
        chans.update(new)
        out_units = {n: u for n, u in self.units.items() if n in chans}
        out_units.update(unit_map)
        return dataclasses.replace(self, channels=chans, units=out_units)

    # -- saving

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the trace to a file, atomically; the format follows the extension.

        path: ``.csv`` (header row, 2-D channels as columns ``name[j]``), ``.mat`` (MATLAB
            v5, channels as ``(N, 1)`` / ``(N, k)`` matrices) or ``.parquet``
        Returns the path. The data go to a temporary file in the same folder, which then
        replaces ``path`` (:func:`os.replace`); on any failure the temporary file is removed
        and an existing file at ``path`` is left as it was. Units, source and JSON-able
        meta are stored too, so ``load_trace(path)`` reads the trace back.
        """
        p = Path(path)
        ext = p.suffix.lower()
        writer = _WRITERS.get(ext)
        if writer is None:
            raise TraceError(
                f"cannot save {p}: unsupported extension {ext!r}; supported: "
                f"{', '.join(SUPPORTED_EXTENSIONS)}"
            )
        if not p.parent.is_dir():
            raise TraceError(f"cannot save {p}: folder {p.parent} does not exist")
        _atomic_write(p, lambda fh: writer(self, fh))
        return p

    def _save_metadata(self, layout: Mapping[str, str | list[str]]) -> str:
        doc = {
            "wristdyn_trace": 1,
            "time": _TIME,
            "channels": dict(layout),
            "units": dict(self.units),
            "source": self.source,
            "meta": dict(self.meta),
        }
        return json.dumps(doc, default=_json_default, sort_keys=False)


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Mapping):
        return dict(obj)
    if isinstance(obj, tuple | set | frozenset):
        return list(obj)
    return str(obj)


def resample(trace: Trace, dt: float | None = None) -> Trace:
    """Linear interpolation of a trace onto a regular grid.

    trace: the trace, possibly built with ``allow_irregular=True``
    dt: new sample period, None for the median period of ``trace`` [s]
    Returns a regular trace on ``t_k = t_0 + k dt`` for every ``t_k <= t_end`` [s], each
    channel column interpolated linearly (``numpy.interp``).
    """
    step = trace.dt if dt is None else float(dt)
    require_positive("resample", dt=step)
    t0 = float(trace.time[0])
    n = math.floor((float(trace.time[-1]) - t0) / step * (1.0 + 1e-12)) + 1
    t = np.asarray(t0 + step * np.arange(n), dtype=np.float64)
    chans: dict[str, FloatArray] = {}
    for name, a in trace.channels.items():
        if a.ndim == 1:
            chans[name] = np.interp(t, trace.time, a)
        else:
            chans[name] = np.column_stack(
                [np.interp(t, trace.time, a[:, j]) for j in range(a.shape[1])]
            )
    return dataclasses.replace(
        trace,
        time=t,
        channels=chans,
        meta={**trace.meta, "resampled_dt": step},
        allow_irregular=False,
    )


# ------------------------------------------------------------------ atomic file save


def _atomic_write(path: Path, write: Callable[[IO[bytes]], None]) -> None:
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(tmp, flags, 0o666)
    except OSError as exc:
        raise TraceError(f"cannot save {path}: {exc}") from exc
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        if path.exists():
            shutil.copymode(path, tmp)
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, Exception) and not isinstance(exc, TraceError):
            raise TraceError(f"cannot save {path}: {type(exc).__name__}: {exc}") from exc
        raise
    with contextlib.suppress(OSError):  # make the rename durable where the OS allows it
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)


def _column_layout(trace: Trace) -> tuple[list[str], list[FloatArray], dict[str, str | list[str]]]:
    names = [_TIME]
    cols = [trace.time]
    layout: dict[str, str | list[str]] = {}
    for n, a in trace.channels.items():
        if a.ndim == 1:
            names.append(n)
            cols.append(a)
            layout[n] = n
        else:
            sub = [f"{n}[{j}]" for j in range(a.shape[1])]
            names.extend(sub)
            cols.extend(a[:, j] for j in range(a.shape[1]))
            layout[n] = sub
    return names, cols, layout


def _write_csv(trace: Trace, fh: IO[bytes]) -> None:
    names, cols, layout = _column_layout(trace)
    text = io.TextIOWrapper(fh, encoding="utf-8", newline="")
    try:
        text.write(f"# {_META_KEY}: {trace._save_metadata(layout)}\n")
        w = csv.writer(text, lineterminator="\n")
        w.writerow(names)
        table = np.column_stack(cols)
        for row in table.tolist():
            w.writerow([repr(x) for x in row])
        text.flush()
    finally:
        text.detach()


def _write_mat(trace: Trace, fh: IO[bytes]) -> None:
    import scipy.io as sio

    bad = [n for n in trace.channels if not _MATLAB_NAME.match(n) or n == _MAT_META_VAR]
    if bad:
        raise TraceError(
            f"cannot save as .mat: channel names {bad} are not MATLAB variable "
            f"names (letter first, then letters, digits, _; max 63; not "
            f"{_MAT_META_VAR!r})"
        )
    variables: dict[str, Any] = {_TIME: trace.time.reshape(-1, 1)}
    layout: dict[str, str | list[str]] = {}
    for n, a in trace.channels.items():
        variables[n] = a.reshape(-1, 1) if a.ndim == 1 else a
        layout[n] = n
    variables[_MAT_META_VAR] = trace._save_metadata(layout)
    sio.savemat(fh, variables, appendmat=False, oned_as="column", do_compression=True)


def _write_parquet(trace: Trace, fh: IO[bytes]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    names, cols, layout = _column_layout(trace)
    table = pa.table({n: pa.array(c) for n, c in zip(names, cols, strict=True)})
    table = table.replace_schema_metadata({_META_KEY: trace._save_metadata(layout)})
    pq.write_table(table, fh)


_WRITERS: dict[str, Callable[[Trace, IO[bytes]], None]] = {
    ".csv": _write_csv,
    ".mat": _write_mat,
    ".parquet": _write_parquet,
}


# ---------------------------------------------------------------------- file reading


@dataclass
class _Entry:
    """One numeric array in a file: its shape and how to get it."""

    shape: tuple[int, ...]
    get: Callable[[], NDArray[Any]]


@dataclass
class _FileData:
    path: Path
    format: str
    arrays: dict[str, _Entry]
    scalars: dict[str, float] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)  # name -> why it is unusable
    texts: dict[str, str] = field(default_factory=dict)  # MATLAB char variables
    saved: dict[str, Any] | None = None  # metadata written by Trace.save
    header: str | None = None

    def fail(self, msg: str) -> TraceError:
        return TraceError(f"{self.path}: {msg}")


def _parse_saved(text: str) -> dict[str, Any] | None:
    try:
        doc = json.loads(text)
    except ValueError:
        return None
    if isinstance(doc, dict) and doc.get("wristdyn_trace") == 1:
        return doc
    return None


def _const(a: NDArray[Any]) -> Callable[[], NDArray[Any]]:
    return lambda: a


# CSV ------------------------------------------------------------------------------

_SCALAR_COMMENT = re.compile(r"^#\s*(?P<name>[^=:\s]+)\s*[=:]\s*(?P<value>.+?)\s*$")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _read_csv(path: Path) -> _FileData:
    with open(path, encoding="utf-8-sig", newline="") as fh:
        lines = fh.read().splitlines()
    data = _FileData(path, "csv", {})
    i = 0
    while i < len(lines) and (not lines[i].strip() or lines[i].lstrip().startswith("#")):
        line = lines[i].strip()
        meta_prefix = f"# {_META_KEY}:"
        if line.startswith(meta_prefix):
            data.saved = _parse_saved(line[len(meta_prefix) :])
        elif (m := _SCALAR_COMMENT.match(line)) is not None:
            with contextlib.suppress(ValueError):
                data.scalars[m["name"]] = float(m["value"])
        i += 1
    if i == len(lines):
        raise data.fail("no header row (the file holds only comments or nothing)")
    header_line = lines[i]
    delim = max([",", ";", "\t"], key=header_line.count)
    rows = csv.reader(lines[i:], delimiter=delim)
    header = [h.strip() for h in next(rows)]
    if header and all(_is_number(h) for h in header):
        raise data.fail(
            f"line {i + 1} looks like data, not a header row of names: {header_line[:80]!r}"
        )
    dup = sorted({h for h in header if header.count(h) > 1})
    if dup:
        raise data.fail(f"duplicate column names {dup} in the header")
    columns: list[list[str]] = [[] for _ in header]
    line_of_sample: list[int] = []
    for row in rows:
        lineno = i + rows.line_num  # 1-based line number in the file
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != len(header):
            raise data.fail(
                f"line {lineno} has {len(row)} fields, the header has "
                f"{len(header)} ({', '.join(header)})"
            )
        for col, cell in zip(columns, row, strict=True):
            col.append(cell)
        line_of_sample.append(lineno)

    def getter(name: str, cells: list[str]) -> Callable[[], NDArray[Any]]:
        def get() -> NDArray[Any]:
            try:
                return np.array(cells, dtype=np.float64)
            except ValueError:
                pass
            out = np.empty(len(cells))
            for k, c in enumerate(cells):
                try:
                    out[k] = float(c)
                except ValueError:
                    what = "is empty" if not c.strip() else f"is not a number: {c!r}"
                    raise data.fail(
                        f"column {name!r} sample {k} (line {line_of_sample[k]}) {what}"
                    ) from None
            return out

        return get

    for name, cells in zip(header, columns, strict=True):
        data.arrays[name] = _Entry((len(cells),), getter(name, cells))
    return data


# MATLAB ---------------------------------------------------------------------------


def _squeeze_matlab(a: NDArray[Any]) -> NDArray[Any]:
    """(N, 1) and (1, N) → (N,); 1x1 → 0-d; others unchanged."""
    if a.ndim == 2 and 1 in a.shape:
        return a.reshape(()) if a.size == 1 else a.reshape(-1)
    return a


def _read_mat(path: Path) -> _FileData:
    import h5py

    if h5py.is_hdf5(str(path)):
        return _read_mat73(path)
    import scipy.io as sio
    from scipy.io.matlab import matfile_version

    try:
        with open(path, "rb") as fh:
            major, _minor = matfile_version(fh)
        raw = sio.loadmat(str(path), squeeze_me=False, struct_as_record=True, chars_as_strings=True)
    except Exception as exc:  # scipy raises several types for corrupt files
        raise TraceError(f"{path}: cannot read MATLAB file: {type(exc).__name__}: {exc}") from exc
    data = _FileData(path, "mat-v4" if major == 0 else "mat-v5", {})
    hdr = raw.get("__header__")
    if isinstance(hdr, bytes):
        data.header = hdr.decode("latin-1").strip()
    for name, value in raw.items():
        if not name.startswith("__"):
            _flatten_mat5(data, name, value)
    _take_mat_meta(data)
    return data


def _flatten_mat5(data: _FileData, name: str, value: Any) -> None:
    if not isinstance(value, np.ndarray):
        data.skipped[name] = f"a {type(value).__name__} (sparse or unsupported MATLAB type)"
        return
    if value.dtype.names:  # struct
        if value.size != 1:
            data.skipped[name] = f"a struct array of shape {value.shape} (only 1x1 structs)"
            return
        rec = value.reshape(-1)[0]
        for fname in value.dtype.names:
            _flatten_mat5(data, f"{name}.{fname}", rec[fname])
        return
    kind = value.dtype.kind
    if kind in "US":
        data.skipped[name] = "a char array"
        data.texts[name] = "\n".join(str(x) for x in value.reshape(-1).tolist())
        return
    if kind == "O":
        data.skipped[name] = "a cell array"
        return
    if kind in "biufc":
        a = _squeeze_matlab(value)
        data.arrays[name] = _Entry(a.shape, _const(a))
        return
    data.skipped[name] = f"of unsupported dtype {value.dtype}"


def _take_mat_meta(data: _FileData) -> None:
    """Pick up the JSON char variable written by Trace.save, if present."""
    text = data.texts.get(_MAT_META_VAR)
    if text is not None:
        data.saved = _parse_saved(text)


def _read_mat73(path: Path) -> _FileData:
    import h5py

    data = _FileData(path, "mat-v7.3", {})
    with open(path, "rb") as fh:
        head = fh.read(128)
    if head.startswith(b"MATLAB"):
        data.header = head[:116].decode("latin-1").strip()
    try:
        with h5py.File(path, "r") as f:
            _walk_h5(data, f, "")
    except TraceError:
        raise
    except Exception as exc:
        raise TraceError(
            f"{path}: cannot read MATLAB v7.3 (HDF5) file: {type(exc).__name__}: {exc}"
        ) from exc
    _take_mat_meta(data)
    return data


def _h5_attr_str(obj: Any, key: str) -> str | None:
    v = obj.attrs.get(key)
    if v is None:
        return None
    if isinstance(v, np.ndarray):
        v = v.reshape(-1)[0] if v.size else b""
    if isinstance(v, bytes | np.bytes_):
        return bytes(v).decode("ascii", "replace")
    return str(v)


def _walk_h5(data: _FileData, group: Any, prefix: str) -> None:
    import h5py

    for key in group:
        if key.startswith("#"):  # "#refs#", "#subsystem#": MATLAB internals
            continue
        obj = group[key]
        name = prefix + key
        cls = _h5_attr_str(obj, "MATLAB_class")
        if isinstance(obj, h5py.Group):
            if obj.attrs.get("MATLAB_sparse") is not None:
                data.skipped[name] = "a sparse matrix"
            elif cls in (None, "struct"):
                _walk_h5(data, obj, name + ".")
            else:
                data.skipped[name] = f"of MATLAB class {cls!r}"
            continue
        if not isinstance(obj, h5py.Dataset):
            continue
        if obj.attrs.get("MATLAB_empty") is not None and int(
            np.asarray(obj.attrs["MATLAB_empty"]).reshape(-1)[0]
        ):
            a0 = np.zeros((0,))
            data.arrays[name] = _Entry(a0.shape, _const(a0))
            continue
        if cls == "char":
            codes = np.asarray(obj[()]).T.reshape(-1)
            text = "".join(chr(int(c)) for c in codes)
            data.skipped[name] = "a char array"
            data.texts[name] = text
            continue
        if cls == "cell" or obj.dtype.kind == "O" or h5py.check_dtype(ref=obj.dtype):
            data.skipped[name] = "a cell array"
            continue
        dtype = obj.dtype
        if dtype.names and {"real", "imag"} <= set(dtype.names):
            raw = obj[()]
            a = np.asarray(raw["real"] + 1j * raw["imag"]).T
        elif dtype.kind in "biuf":
            a = np.asarray(obj[()]).T  # HDF5 holds MATLAB's column-major data transposed
        else:
            data.skipped[name] = f"of unsupported dtype {dtype}"
            continue
        a = _squeeze_matlab(a)
        data.arrays[name] = _Entry(a.shape, _const(a))


# Parquet --------------------------------------------------------------------------


def _read_parquet(path: Path) -> _FileData:
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except Exception as exc:
        raise TraceError(f"{path}: cannot read Parquet file: {type(exc).__name__}: {exc}") from exc
    data = _FileData(path, "parquet", {})
    for k, v in (table.schema.metadata or {}).items():
        key = k.decode("utf-8", "replace")
        text = v.decode("utf-8", "replace")
        if key == _META_KEY:
            data.saved = _parse_saved(text)
        elif key not in ("pandas", "ARROW:schema"):
            with contextlib.suppress(ValueError):
                data.scalars[key] = float(text)

    def getter(name: str, col: Any) -> Callable[[], NDArray[Any]]:
        def get() -> NDArray[Any]:
            if col.null_count:
                mask = np.asarray(col.is_null().to_numpy(zero_copy_only=False), dtype=bool)
                k = int(np.flatnonzero(mask)[0])
                raise data.fail(
                    f"column {name!r} sample {k} is null (missing); "
                    f"{col.null_count} nulls in the column"
                )
            t = col.type
            if pa.types.is_list(t) or pa.types.is_large_list(t) or pa.types.is_fixed_size_list(t):
                rows = col.to_pylist()
                lens = {len(r) for r in rows}
                if len(lens) > 1:
                    raise data.fail(
                        f"column {name!r} has lists of lengths {sorted(lens)}; a "
                        "multi-joint channel needs the same length in every row"
                    )
                return np.array(rows, dtype=np.float64)
            if not (pa.types.is_integer(t) or pa.types.is_floating(t) or pa.types.is_boolean(t)):
                raise data.fail(f"column {name!r} is not numeric (type {t})")
            return np.asarray(col.to_numpy())

        return get

    for name in table.column_names:
        col = table.column(name)
        shape: tuple[int, ...] = (table.num_rows,)
        if pa.types.is_fixed_size_list(col.type):
            shape = (table.num_rows, col.type.list_size)
        data.arrays[name] = _Entry(shape, getter(name, col))
    return data


_READERS: dict[str, Callable[[Path], _FileData]] = {
    ".csv": _read_csv,
    ".mat": _read_mat,
    ".parquet": _read_parquet,
}


# ------------------------------------------------------------------------ load_trace

Source = str | tuple[str, ...]


def _names_text(names: Iterable[str], limit: int = 40) -> str:
    ns = sorted(names)
    if not ns:
        return "(none)"
    if len(ns) > limit:
        return ", ".join(ns[:limit]) + f", ... ({len(ns) - limit} more)"
    return ", ".join(ns)


def _missing(data: _FileData, wname: str, fname: str) -> TraceError:
    msg = f"channel {wname!r}: {fname!r} not found in the file"
    if fname in data.skipped:
        msg = f"channel {wname!r}: {fname!r} in the file is {data.skipped[fname]}, not numeric"
    elif fname in data.scalars:
        msg = f"channel {wname!r}: {fname!r} in the file is a scalar, not a channel"
    close = [n for n in data.arrays if n.lower() == fname.lower()]
    close += [n for n in difflib.get_close_matches(fname, list(data.arrays), n=3) if n not in close]
    hint = f"; did you mean {', '.join(map(repr, close))}?" if close else ""
    return data.fail(f"{msg}; available: {_names_text(data.arrays)}{hint}")


def _fetch(data: _FileData, wname: str, src: Source) -> NDArray[Any]:
    if isinstance(src, str):
        if src in data.arrays:
            return data.arrays[src].get()
        if f"{src}[0]" not in data.arrays:
            raise _missing(data, wname, src)
        parts: list[str] = []
        while f"{src}[{len(parts)}]" in data.arrays:
            parts.append(f"{src}[{len(parts)}]")
        return _stack(data, wname, tuple(parts))
    return _stack(data, wname, src)


def _stack(data: _FileData, wname: str, names: tuple[str, ...]) -> NDArray[Any]:
    cols = []
    for n in names:
        if n not in data.arrays:
            raise _missing(data, wname, n)
        a = data.arrays[n].get()
        if a.ndim != 1:
            raise data.fail(
                f"channel {wname!r}: column {n!r} has shape {a.shape}; stacking needs 1-D columns"
            )
        cols.append(a)
    lengths = {c.size for c in cols}
    if len(lengths) > 1:
        sizes = ", ".join(f"{n}: {c.size}" for n, c in zip(names, cols, strict=True))
        raise data.fail(f"length mismatch: channel {wname!r} columns have {sizes} samples")
    return np.column_stack(cols)


def _as_source(wname: str, value: Any) -> Source:
    if isinstance(value, str) and value:
        return value
    if isinstance(value, Sequence) and value and all(isinstance(v, str) and v for v in value):
        return tuple(value)
    raise TraceError(
        f"channel {wname!r}: the name in the file must be a string or a list of "
        f"strings (one per column), got {value!r}"
    )


def _scalar_names(data: _FileData) -> list[str]:
    return [*data.scalars, *(n for n, e in data.arrays.items() if math.prod(e.shape) == 1)]


def _resolve_scale(data: _FileData, wname: str, scale: Any) -> tuple[float, str | None]:
    if isinstance(scale, str):
        if scale in data.scalars:
            value = data.scalars[scale]
        elif scale in data.arrays:
            entry = data.arrays[scale]
            if math.prod(entry.shape) != 1:
                raise data.fail(
                    f"scale for channel {wname!r}: {scale!r} in the file is not a "
                    f"scalar (shape {entry.shape})"
                )
            a = entry.get()
            if a.dtype.kind not in "biuf":
                raise data.fail(
                    f"scale for channel {wname!r}: {scale!r} is not real (dtype {a.dtype})"
                )
            value = float(a.reshape(-1)[0])
        else:
            why = f" ({scale!r} is {data.skipped[scale]})" if scale in data.skipped else ""
            raise data.fail(
                f"scale for channel {wname!r}: scalar {scale!r} not found in the "
                f"file{why}; scalars in the file: {_names_text(_scalar_names(data))}"
            )
        name: str | None = scale
    elif isinstance(scale, numbers.Real) and not isinstance(scale, bool):
        value, name = float(scale), None
    else:
        raise TraceError(
            f"scale for channel {wname!r} must be a number or the name of a "
            f"scalar in the file, got {scale!r}"
        )
    if not math.isfinite(value) or value == 0.0:
        src = f" (from {name!r} in the file)" if name else ""
        raise data.fail(
            f"scale for channel {wname!r} must be finite and non-zero, got {value!r}{src}"
        )
    return value, name


def _saved_unit(data: _FileData, src: Source) -> str | None:
    """The unit Trace.save recorded for the file column(s) ``src``, if any."""
    if data.saved is None:
        return None
    layout = data.saved.get("channels", {})
    units = data.saved.get("units", {})
    if src == data.saved.get("time"):
        return "s"
    for wname, cols in layout.items():
        by_base = isinstance(cols, list) and src == wname  # "position" for position[j]
        if cols == src or by_base or (isinstance(cols, list) and tuple(cols) == src):
            unit = units.get(wname)
            return unit if isinstance(unit, str) else None
    return None


def load_trace(
    path: str | os.PathLike[str],
    channels: Mapping[str, str | Sequence[str]] | None = None,
    *,
    time: str | None = None,
    scales: Mapping[str, float | str] | None = None,
    units: Mapping[str, str] | None = None,
    dt_tolerance: float = 0.01,
    allow_irregular: bool = False,
) -> Trace:
    """Read a trace from a CSV, MATLAB .mat (v4-v7.3) or Parquet file.

    path: the file; the format follows the extension (.csv, .mat, .parquet)
    channels: wristdyn channel name → name in the file, e.g.
        ``{"time": "t", "input": "u", "position": "q", "reference": "r"}``; a list of
        names stacks 1-D columns into an (N, k) channel. None reads back a file written by
        :meth:`Trace.save` with all its channels.
    time: name of the time variable in the file, if not given as ``channels["time"]``;
        default ``"t"`` (``"time"`` for a file written by :meth:`Trace.save`) [s after
        scaling]
    scales: wristdyn channel name → factor applied to the raw values: a number, or the name
        of a scalar stored in the file (e.g. ``"Kdrive"`` [N/V]) [unit/raw unit]
    units: wristdyn channel name → unit of the scaled values (``"deg"``, ``"N m"``, ...);
        converted to SI via :mod:`wristdyn.units`. Required for every channel unless the
        file was written by :meth:`Trace.save`; time defaults to ``"s"``.
    dt_tolerance: allowed relative deviation of each sample interval from the median [1]
    allow_irregular: accept irregular sampling (see :func:`resample`)
    Returns a :class:`Trace` with ``value_SI = raw × scale × factor(unit)``, source = path,
    and meta holding the format, the file names, the scales and the declared units.
    Raises :class:`TraceError` naming the file, the channel and the offending sample.
    """
    p = Path(path)
    ext = p.suffix.lower()
    reader = _READERS.get(ext)
    if reader is None:
        raise TraceError(
            f"{p}: unsupported trace file extension {ext!r}; supported: "
            f"{', '.join(SUPPORTED_EXTENSIONS)}"
        )
    require_positive("load_trace", dt_tolerance=dt_tolerance)
    if not p.is_file():
        raise TraceError(f"trace file not found: {p}")
    data = reader(p)

    if channels is None:
        if data.saved is None:
            raise data.fail(
                "no channel mapping given and the file was not written by "
                "Trace.save; pass channels={'time': ..., 'input': ..., ...}; "
                f"names in the file: {_names_text(data.arrays)}"
            )
        mapping: dict[str, Any] = dict(data.saved.get("channels", {}))
        mapping.setdefault(_TIME, data.saved.get("time", _TIME))
    else:
        mapping = dict(channels)
    if time is not None:
        if _TIME in mapping and mapping[_TIME] != time:
            raise TraceError(
                f"time given twice: time={time!r} and channels['time']={mapping[_TIME]!r}"
            )
        mapping[_TIME] = time
    mapping.setdefault(_TIME, data.saved.get("time", "t") if data.saved else "t")
    sources = {w: _as_source(w, f) for w, f in mapping.items()}
    for w in sources:
        if w != _TIME:
            _check_channel_name(w)

    scales = dict(scales or {})
    units = dict(units or {})
    for what, given in (("scales", scales), ("units", units)):
        extra = sorted(set(given) - set(sources))
        if extra:
            raise TraceError(
                f"{what} given for {extra}, which are not in channels; channels: "
                f"{', '.join(sources)}"
            )

    values: dict[str, FloatArray] = {}
    si_units: dict[str, str] = {}
    used_scales: dict[str, float] = {}
    scale_names: dict[str, str] = {}
    declared: dict[str, str] = {}
    for wname, src in sources.items():
        raw = _fetch(data, wname, src)
        arr = _as_numeric(f"{p}: channel {wname!r}", raw)
        scale, sname = _resolve_scale(data, wname, scales.get(wname, 1.0))
        unit = units.get(wname) or _saved_unit(data, src) or ("s" if wname == _TIME else None)
        if unit is None:
            raise TraceError(
                f"{p}: no unit stated for channel {wname!r}; pass units="
                f"{{{wname!r}: ...}}; known: {_known_units_text()}"
            )
        try:
            info = unit_info(unit)
        except TraceError as exc:
            raise TraceError(f"{p}: channel {wname!r}: {exc}") from None
        if wname == _TIME and info.quantity != "time":
            raise TraceError(f"{p}: time must be in s, got unit {unit!r}")
        if scale != 1.0:
            arr = arr * scale
        if info.factor != 1.0:
            arr = arr * info.factor
        values[wname] = arr
        si_units[wname] = info.si
        used_scales[wname] = scale
        declared[wname] = info.unit
        if sname is not None:
            scale_names[wname] = sname

    meta: dict[str, Any] = {
        "format": data.format,
        "file_names": {w: s if isinstance(s, str) else list(s) for w, s in sources.items()},
        "scales": used_scales,
        "scale_names": scale_names,
        "declared_units": declared,
    }
    if data.header:
        meta["header"] = data.header
    if data.saved is not None:
        meta["saved_source"] = data.saved.get("source")
        meta["saved_meta"] = data.saved.get("meta", {})
    time_arr = values.pop(_TIME)
    si_units.pop(_TIME)
    try:
        return Trace(
            time=time_arr,
            channels=values,
            units=si_units,
            source=str(p),
            meta=meta,
            dt_tolerance=dt_tolerance,
            allow_irregular=allow_irregular,
        )
    except TraceError as exc:
        raise TraceError(f"{p}: {exc}") from None
