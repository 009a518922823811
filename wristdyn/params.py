"""Sourced parameter fields and named parameter vectors.

Two tools keep parameters honest:

* :func:`sourced` declares a field of a frozen parameter dataclass together with its
  SI unit and its source (a thesis section, a catalogue table line, or
  ``"assumption: <reason>"``). :func:`describe` lists them; tests check that every
  field of every rig has both.
* :class:`NamedVector` is a parameter vector whose entries travel with their names and
  units, so nothing is ever looked up by position.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wristdyn.exceptions import ParameterError, UnknownNameError


def sourced(value: Any, unit: str, source: str) -> Any:
    """A dataclass field with a default value, its unit and its source.

    value: default value, in SI [unit]
    unit: SI unit of the value, e.g. ``"kg m^2"``; ``"1"`` for dimensionless
    source: where the number comes from ("thesis 4.3", "Pittman 14X02 table line 23",
        or "assumption: <reason>")
    """
    if not unit or not source:
        raise ParameterError(f"sourced field needs a unit and a source, got {unit!r}, {source!r}")
    kwargs: dict[str, Any] = {"metadata": {"unit": unit, "source": source}}
    if isinstance(value, list | dict | np.ndarray):
        kwargs["default_factory"] = lambda: value
    else:
        kwargs["default"] = value
    return field(**kwargs)


@dataclass(frozen=True)
class FieldInfo:
    """One documented parameter: its name, value, unit and source."""

    name: str
    value: Any
    unit: str
    source: str


def describe(obj: Any, prefix: str = "") -> list[FieldInfo]:
    """List every sourced field of a parameter dataclass, recursing into nested ones.

    obj: a dataclass instance
    prefix: prepended to the field names (used for nesting, ``"motor."``)
    Returns the fields in declaration order; a nested dataclass contributes its own
    fields under ``"<name>."``. A field without unit or source is listed with empty ones,
    so a test can catch it.
    """
    out: list[FieldInfo] = []
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            out.extend(describe(value, prefix=f"{prefix}{f.name}."))
            continue
        if isinstance(value, tuple) and value and all(dataclasses.is_dataclass(v) for v in value):
            for i, v in enumerate(value):
                out.extend(describe(v, prefix=f"{prefix}{f.name}[{i}]."))
            continue
        out.append(
            FieldInfo(
                name=prefix + f.name,
                value=value,
                unit=f.metadata.get("unit", ""),
                source=f.metadata.get("source", ""),
            )
        )
    return out


def require_positive(owner: str, **values: float) -> None:
    """Raise :class:`ParameterError` unless every value is finite and > 0.

    owner: what the values belong to, for the message (e.g. ``"DCMotor 'LO-COG 6X12'"``)
    values: name=value pairs, in SI units
    """
    for name, v in values.items():
        if not np.isfinite(v) or v <= 0:
            raise ParameterError(f"{owner}: {name} must be positive and finite, got {v!r}")


def require_nonnegative(owner: str, **values: float) -> None:
    """Raise :class:`ParameterError` unless every value is finite and >= 0.

    owner: what the values belong to, for the message
    values: name=value pairs, in SI units
    """
    for name, v in values.items():
        if not np.isfinite(v) or v < 0:
            raise ParameterError(f"{owner}: {name} must be non-negative and finite, got {v!r}")


class NamedVector(Mapping[str, float]):
    """An immutable vector of named scalar parameters with units.

    names: parameter names, unique
    values: one value per name, SI [units]
    units: one SI unit string per name

    Behaves as a read-only mapping ``name -> value``; ``.array`` gives the values as a
    float array in declared order, for solvers. ``with_values`` / ``replace`` return
    new vectors.
    """

    __slots__ = ("_array", "_index", "_names", "_units")

    def __init__(self, names: Sequence[str], values: ArrayLike, units: Sequence[str]) -> None:
        names_t = tuple(str(n) for n in names)
        units_t = tuple(str(u) for u in units)
        arr = np.asarray(values, dtype=float).reshape(-1).copy()
        if len(set(names_t)) != len(names_t):
            dup = sorted({n for n in names_t if names_t.count(n) > 1})
            raise ParameterError(f"NamedVector: duplicate names {dup}")
        if not (len(names_t) == len(units_t) == arr.size):
            raise ParameterError(
                f"NamedVector: {len(names_t)} names, {len(units_t)} units, {arr.size} values"
            )
        arr.setflags(write=False)
        self._names = names_t
        self._units = units_t
        self._array = arr
        self._index = {n: i for i, n in enumerate(names_t)}

    @classmethod
    def from_items(cls, items: Iterable[tuple[str, float, str]]) -> NamedVector:
        """Build from ``(name, value [unit], unit)`` triples."""
        rows = list(items)
        return cls([r[0] for r in rows], [r[1] for r in rows], [r[2] for r in rows])

    @property
    def names(self) -> tuple[str, ...]:
        """Parameter names, in order."""
        return self._names

    @property
    def units(self) -> tuple[str, ...]:
        """SI unit of each parameter, in order."""
        return self._units

    @property
    def array(self) -> NDArray[np.float64]:
        """Values as a read-only float array, in order [units]."""
        return self._array

    def unit(self, name: str) -> str:
        """SI unit of parameter ``name``."""
        return self._units[self.index(name)]

    def index(self, name: str) -> int:
        """Position of ``name``; raises :class:`UnknownNameError` listing the known names."""
        try:
            return self._index[name]
        except KeyError:
            raise UnknownNameError(
                f"unknown parameter {name!r}; known: {', '.join(self._names)}"
            ) from None

    def __getitem__(self, name: str) -> float:
        return float(self._array[self.index(name)])

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def with_values(self, values: ArrayLike) -> NamedVector:
        """Same names and units, new values (in the same order) [units]."""
        return NamedVector(self._names, values, self._units)

    def replace(self, **changes: float) -> NamedVector:
        """A copy with some values replaced by name [units]."""
        arr = self._array.copy()
        for k, v in changes.items():
            arr[self.index(k)] = v
        return NamedVector(self._names, arr, self._units)

    def subset(self, names: Sequence[str]) -> NamedVector:
        """The named entries only, in the order given."""
        idx = [self.index(n) for n in names]
        return NamedVector(
            [self._names[i] for i in idx], self._array[idx], [self._units[i] for i in idx]
        )

    def to_dict(self) -> dict[str, dict[str, float | str]]:
        """``{name: {"value": v, "unit": u}}``, for JSON output."""
        return {
            n: {"value": float(v), "unit": u}
            for n, v, u in zip(self._names, self._array, self._units, strict=True)
        }

    def __repr__(self) -> str:
        body = ", ".join(
            f"{n}={v:.6g} [{u}]"
            for n, v, u in zip(self._names, self._array, self._units, strict=True)
        )
        return f"NamedVector({body})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, NamedVector):
            return NotImplemented
        return (
            self._names == other._names
            and self._units == other._units
            and np.array_equal(self._array, other._array)
        )

    def __hash__(self) -> int:
        return hash((self._names, self._units, self._array.tobytes()))
