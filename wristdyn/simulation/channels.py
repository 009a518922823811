"""Which signals a closed-loop run logs, under which trace channel names and units.

Each logged scalar becomes a 1-D trace channel. Groups and channel names:

=====================  ===============================  =====================
group                  what (at t_k, sample k)          channel name
=====================  ===============================  =====================
``states``             plant state x(t_k)               state name
``inputs``             held plant input u[k]            input name
``outputs``            sensors y = h(x(t_k), p)         output name
``measurements``       y + noise[k] (what the           ``<output name>_meas``
                       controller saw)
``references``         reference r[k]                   reference name
``controller_states``  controller state x_c[k]          controller state name
=====================  ===============================  =====================
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import ParameterError, TraceError
from wristdyn.simulation.layout import Layout
from wristdyn.trace import Trace, unit_info

if TYPE_CHECKING:
    from wristdyn.simulation.controller import Controller
    from wristdyn.simulation.plant import Plant

#: loggable groups, in their canonical order
LOG_GROUPS = ("states", "inputs", "outputs", "measurements", "references", "controller_states")
#: groups logged by default
DEFAULT_LOG = ("states", "inputs", "measurements", "references")


@dataclass(frozen=True)
class Channel:
    """One logged scalar.

    name: trace channel name; unit: its SI unit; group: one of :data:`LOG_GROUPS`;
    index: position of the scalar in its group's vector
    """

    name: str
    unit: str
    group: str
    index: int


def group_layouts(plant: Plant, controller: Controller) -> dict[str, Layout]:
    """The layout of every loggable group, channel names already applied."""
    return {
        "states": plant.states,
        "inputs": plant.inputs,
        "outputs": plant.outputs,
        "measurements": tuple((f"{n}_meas", u) for n, u in plant.outputs),
        "references": controller.references,
        "controller_states": controller.states,
    }


def log_channels(
    plant: Plant, controller: Controller, groups: Sequence[str]
) -> tuple[Channel, ...]:
    """The channels logged for ``groups``, in order.

    Raises :class:`ParameterError` for a duplicate channel name across groups or a unit
    a :class:`~wristdyn.trace.Trace` cannot hold (unknown or not SI), naming the signal.
    """
    layouts = group_layouts(plant, controller)
    out: list[Channel] = []
    for g in groups:
        for i, (name, unit) in enumerate(layouts[g]):
            try:
                info = unit_info(unit)
            except TraceError as exc:
                raise ParameterError(f"cannot log {g} {name!r}: {exc}") from None
            if not info.is_si:
                raise ParameterError(
                    f"cannot log {g} {name!r}: unit {unit!r} is not SI (use {info.si!r})"
                )
            out.append(Channel(name, info.unit, g, i))
    seen: dict[str, str] = {}
    for c in out:
        if c.name in seen:
            raise ParameterError(
                f"channel name {c.name!r} is used by both {seen[c.name]} and {c.group}; "
                "rename one of the signals or log fewer groups"
            )
        seen[c.name] = c.group
    return tuple(out)


def logged_values(
    channels: Sequence[Channel], *, x: Any, u: Any, y: Any, y_meas: Any, r: Any, xc: Any
) -> list[Any]:
    """The values of ``channels`` at one sample (module doc), numbers or CasADi symbols.

    x: plant state [state units]; u: held plant input [input units]; y: sensors, y_meas:
    sensors plus noise [output units]; r: reference [ref units]; xc: controller state
    Returns one scalar per channel, in order [channel units].
    """
    groups = {
        "states": x,
        "inputs": u,
        "outputs": y,
        "measurements": y_meas,
        "references": r,
        "controller_states": xc,
    }
    return [groups[c.group][c.index] for c in channels]


def build_trace(
    time: NDArray[np.floating[Any]],
    columns: NDArray[np.float64],
    channels: Sequence[Channel],
    source: str,
    meta: Mapping[str, Any],
) -> Trace:
    """A :class:`Trace` from a ``(N, len(channels))`` array of logged values.

    time: sample times (N,) [s]; columns: one column per channel [channel units];
    channels: the logged channels; source: ``"simulated: ..."``; meta: provenance
    """
    chans = {c.name: columns[:, j] for j, c in enumerate(channels)}
    units = {c.name: c.unit for c in channels}
    return Trace(time=time, channels=chans, units=units, source=source, meta=dict(meta))


def checked_trace(
    time: NDArray[np.float64],
    columns: NDArray[np.float64],
    channels: Sequence[Channel],
    source: str,
    meta: Mapping[str, Any],
) -> Trace:
    """The :class:`Trace` :func:`build_trace` would give, assembled without re-running
    its checks, for data the engine has already checked (a batch's later sets).

    time: read-only sample times (N,) [s] of a trace already built (validated, shared);
    columns: ``(N, len(channels))`` values, all finite (checked by the caller) [channel
    units]; channels, source, meta: as for :func:`build_trace` (units SI, names distinct:
    :func:`log_channels` checked them)
    """
    if time.flags.writeable or columns.shape != (time.size, len(channels)):
        raise TraceError(  # pragma: no cover - engine misuse
            f"checked_trace needs a validated read-only time axis and ({time.size}, "
            f"{len(channels)}) columns, got {columns.shape}"
        )
    rows = np.array(columns.T, dtype=np.float64, order="C")
    rows.setflags(write=False)
    chans = {c.name: rows[j] for j, c in enumerate(channels)}
    units = {"time": "s", **{c.name: c.unit for c in channels}}
    given = {
        "time": time,
        "channels": MappingProxyType(chans),
        "units": MappingProxyType(units),
        "source": source,
        "meta": MappingProxyType(dict(meta)),
    }
    trace = object.__new__(Trace)
    for f in fields(Trace):  # the other fields (tolerances) keep their defaults
        object.__setattr__(trace, f.name, given[f.name] if f.name in given else f.default)
    return trace
