"""Units a sweep spec may use, and their conversion to the plant's SI units.

A spec gives every number with a unit (``unit = "mm"``); the value is converted once,
when the spec is read, to the SI unit of the parameter it sets (``tendon.<t>.slack`` is
in m). A unit converts to an SI unit when both measure the same quantity; the factors
come from :mod:`wristdyn.units` (the one place conversions live). The table holds every
unit of the plant parameter vector (:meth:`wristdyn.plant.Plant.parameters`), of the
rig dataclasses' scalar fields, and the user units a sweep commonly needs.
"""

from __future__ import annotations

from dataclasses import dataclass

from wristdyn import units as _units
from wristdyn.exceptions import SpecError

_MILLI = _units.mm2m(1.0)  # the milli prefix: [m] per [mm]
_DEG = _units.deg2rad(1.0)  # [rad] per [deg]


@dataclass(frozen=True)
class Unit:
    """A unit known to sweep specs.

    name: its spelling, e.g. ``"mm"``; si: the SI unit of its quantity, e.g. ``"m"``;
    factor: SI value per unit value [si/unit] (``value_si = value × factor``)
    """

    name: str
    si: str
    factor: float


def _table() -> dict[str, Unit]:
    rows = [
        ("1", "1", 1.0),
        ("%", "1", _units.percent2fraction(1.0)),
        ("s", "s", 1.0),
        ("ms", "s", _units.ms2s(1.0)),
        ("m", "m", 1.0),
        ("mm", "m", _MILLI),
        ("in", "m", _units.inch2m(1.0)),
        ("rad", "rad", 1.0),
        ("deg", "rad", _DEG),
        ("rad/s", "rad/s", 1.0),
        ("deg/s", "rad/s", _DEG),
        ("rpm", "rad/s", _units.rpm2rads(1.0)),
        ("Hz", "Hz", 1.0),
        ("N", "N", 1.0),
        ("N m", "N m", 1.0),
        ("mN m", "N m", _MILLI),
        ("oz-in", "N m", _units.ozin2nm(1.0)),
        ("N m s/rad", "N m s/rad", 1.0),
        ("mN m s/rad", "N m s/rad", _MILLI),
        ("N/m", "N/m", 1.0),
        ("N/mm", "N/m", 1.0 / _MILLI),
        ("kN/m", "N/m", 1.0 / _MILLI),
        ("N s/m", "N s/m", 1.0),
        ("V", "V", 1.0),
        ("A", "A", 1.0),
        ("kg", "kg", 1.0),
        ("kg m^2", "kg m^2", 1.0),
    ]
    return {n: Unit(n, si, f) for n, si, f in rows}


UNITS: dict[str, Unit] = _table()
_ALIASES = {"Nm": "N m", "N*m": "N m", "mNm": "mN m", "°": "deg", "percent": "%"}


def lookup(unit: object, where: str) -> Unit:
    """The :class:`Unit` of a spelling; raises :class:`SpecError` naming ``where`` and the
    known units. where: the spec field, e.g. ``"parameter[0] 'slack'.unit"``."""
    if not isinstance(unit, str):
        raise SpecError(f"{where}: unit must be a string, got {unit!r}")
    key = " ".join(unit.split())
    key = _ALIASES.get(key, key)
    try:
        return UNITS[key]
    except KeyError:
        raise SpecError(f"{where}: unknown unit {unit!r}; known: {', '.join(UNITS)}") from None


def conversion(unit: object, si: str, where: str) -> float:
    """The factor [si/unit] taking values in ``unit`` to the SI unit ``si``.

    unit: the spec's unit string; si: the SI unit the value must end in (the target's);
    where: the spec field, for the message. Raises :class:`SpecError` when the unit is
    unknown or measures another quantity (e.g. ``"deg"`` for a parameter in m).
    """
    u = lookup(unit, where)
    if u.si != si:
        same = [n for n, v in UNITS.items() if v.si == si]
        raise SpecError(
            f"{where}: unit {unit!r} ({u.si}) does not convert to {si!r}; "
            f"use one of {', '.join(same) or si!r}"
        )
    return u.factor


def quantity(value: object, si: str, where: str, default_unit: str | None = None) -> float:
    """A number from a spec, in SI [si].

    value: a number (already in ``default_unit``, SI when None) or a table
        ``{value = <number>, unit = "<unit>"}``
    si: the SI unit of the quantity; where: the spec field, for messages
    """
    if isinstance(value, dict):
        extra = sorted(set(value) - {"value", "unit"})
        if extra or "value" not in value:
            raise SpecError(f"{where}: a quantity is {{value = ..., unit = ...}}, got {value!r}")
        return number(value["value"], f"{where}.value") * conversion(
            value.get("unit", si), si, f"{where}.unit"
        )
    factor = 1.0 if default_unit is None else conversion(default_unit, si, f"{where}.unit")
    return number(value, where) * factor


def number(value: object, where: str) -> float:
    """A finite float from a spec value; raises :class:`SpecError` naming ``where``."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SpecError(f"{where}: expected a number, got {value!r}")
    v = float(value)
    if v != v or v in (float("inf"), float("-inf")):
        raise SpecError(f"{where}: expected a finite number, got {value!r}")
    return v
