"""Named signal layouts (states, inputs, outputs, references) and their checks.

A layout is a tuple of ``(name, unit)`` pairs, one per entry of a CasADi column vector,
in order: ``(("q", "rad"), ("v", "rad/s"))``. Units are SI strings (``"1"`` for
dimensionless). The helpers here check layouts against CasADi Function signatures and turn
user values (arrays, mappings by name, :class:`~wristdyn.params.NamedVector`) into flat
float arrays in layout order, naming the offending entry when something is wrong.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import ParameterError, UnknownNameError
from wristdyn.params import NamedVector

#: one signal: (name, SI unit)
Signal = tuple[str, str]
#: a layout: one signal per vector entry, in order
Layout = tuple[Signal, ...]

FloatArray = NDArray[np.float64]


def as_layout(owner: str, what: str, signals: Sequence[Sequence[str]]) -> Layout:
    """Check and normalise a layout.

    owner: who owns it, for messages (e.g. ``"Plant 'motor'"``)
    what: which layout (``"states"``), for messages
    signals: ``(name, unit)`` pairs
    Returns the layout as a tuple of ``(str, str)`` tuples; raises :class:`ParameterError`
    for a malformed pair, an empty name or unit, or a duplicate name.
    """
    out: list[Signal] = []
    for s in signals:
        if isinstance(s, str) or len(s) != 2:
            raise ParameterError(f"{owner}: each of {what} must be a (name, unit) pair, got {s!r}")
        name, unit = s
        if not isinstance(name, str) or not name or not isinstance(unit, str) or not unit:
            raise ParameterError(
                f"{owner}: {what} entry {s!r} needs a non-empty name and unit ('1' if none)"
            )
        out.append((name, unit))
    names = [n for n, _ in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ParameterError(f"{owner}: duplicate names in {what}: {dup}")
    return tuple(out)


def names(layout: Layout) -> tuple[str, ...]:
    """The names of a layout, in order."""
    return tuple(n for n, _ in layout)


def check_signature(
    owner: str,
    fun: Any,
    inputs: Sequence[tuple[str, int | None]],
    outputs: Sequence[tuple[str, int | None]],
) -> None:
    """Raise :class:`ParameterError` unless a CasADi Function has the expected signature.

    owner: for messages
    fun: a casadi.Function
    inputs, outputs: expected ``(role, length)`` of each column-vector argument, in order;
        a length of None is not checked here (checked later against another layout)
    """
    if not isinstance(fun, ca.Function):
        raise ParameterError(f"{owner}: need a casadi.Function, got {type(fun).__name__}")
    if fun.n_in() != len(inputs) or fun.n_out() != len(outputs):
        raise ParameterError(
            f"{owner}: {fun.name()!r} must take {len(inputs)} inputs "
            f"({', '.join(r for r, _ in inputs)}) and return {len(outputs)} "
            f"({', '.join(r for r, _ in outputs)}); got {fun}"
        )
    for i, (role, n) in enumerate(inputs):
        check_column(owner, fun, "input", i, role, n)
    for i, (role, n) in enumerate(outputs):
        check_column(owner, fun, "output", i, role, n)


def check_column(owner: str, fun: Any, kind: str, i: int, role: str, n: int | None) -> None:
    """Raise :class:`ParameterError` unless argument i of ``fun`` is a column of length n.

    owner: for messages; fun: a casadi.Function; kind: ``"input"`` or ``"output"``;
    i: argument index; role: what it holds, for messages; n: expected length (None: any)
    """
    if n is None:
        return
    rows, cols = fun.size_in(i) if kind == "input" else fun.size_out(i)
    if (rows, cols) != (n, 1) and not (n == 0 and rows * cols == 0):
        raise ParameterError(
            f"{owner}: {kind} {i} ({role}) of {fun.name()!r} must be a column of length {n}, "
            f"got {rows}x{cols}; {fun}"
        )


def require_finite(
    owner: str, what: str, values: FloatArray, labels: Sequence[str], allow_inf: bool = False
) -> None:
    """Raise :class:`ParameterError` naming the first non-finite entry of ``values``.

    owner, what: for the message; values: 1-D array; labels: one name per entry
    allow_inf: accept ±inf (only NaN is rejected), e.g. for a limit that is off
    """
    bad = np.flatnonzero(np.isnan(values) if allow_inf else ~np.isfinite(values))
    if bad.size:
        i = int(bad[0])
        need = "not NaN" if allow_inf else "finite"
        raise ParameterError(
            f"{owner}: {what} {labels[i]!r} is {float(values[i])!r}; all entries must be {need}"
        )


def vector_from(owner: str, what: str, layout: Layout, value: Any) -> FloatArray:
    """A flat float array in layout order from an array or a complete name → value mapping.

    owner, what: for messages; layout: the expected layout
    value: array-like of the layout's length, or a mapping with every name [layout units]
    Raises :class:`ParameterError` (wrong length, missing name, non-finite entry) or
    :class:`UnknownNameError` (a name not in the layout).
    """
    keys = names(layout)
    if value is None:
        raise ParameterError(f"{owner}: {what} is required ({', '.join(keys) or 'empty'})")
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - set(keys))
        if unknown:
            raise UnknownNameError(f"{owner}: unknown {what} {unknown}; known: {', '.join(keys)}")
        missing = [k for k in keys if k not in value]
        if missing:
            raise ParameterError(f"{owner}: {what} missing values for {missing}")
        arr = np.array([float(value[k]) for k in keys], dtype=np.float64)
    else:
        arr = np.asarray(value, dtype=np.float64).reshape(-1)
        if arr.size != len(keys):
            raise ParameterError(
                f"{owner}: {what} needs {len(keys)} values ({', '.join(keys)}), got {arr.size}"
            )
    require_finite(owner, what, arr, keys)
    return arr.copy()


def params_from(owner: str, what: str, default: NamedVector, value: Any) -> FloatArray:
    """A parameter array in the order of ``default`` [its units].

    owner, what: for messages
    default: the declared parameter vector (names, units, default values)
    value: None (the defaults), a :class:`NamedVector` with the same names and units (any
        order), a partial mapping name → value overriding defaults, or a full array
    NaN is rejected (naming the parameter); ±inf is accepted (e.g. a limit that is off).
    """
    if value is None:
        arr = np.array(default.array, dtype=np.float64)
    elif isinstance(value, NamedVector):
        if set(value.names) != set(default.names):
            raise ParameterError(
                f"{owner}: {what} names {list(value.names)} differ from the declared "
                f"{list(default.names)}"
            )
        for n in default.names:
            if value.unit(n) != default.unit(n):
                raise ParameterError(
                    f"{owner}: {what} {n!r} is in {value.unit(n)!r}, declared {default.unit(n)!r}"
                )
        arr = np.array([value[n] for n in default.names], dtype=np.float64)
    elif isinstance(value, Mapping):
        arr = np.array(default.replace(**{k: float(v) for k, v in value.items()}).array)
    else:
        arr = np.asarray(value, dtype=np.float64).reshape(-1).copy()
        if arr.size != len(default):
            raise ParameterError(
                f"{owner}: {what} needs {len(default)} values ({', '.join(default.names)}), "
                f"got {arr.size}"
            )
    require_finite(owner, what, arr, default.names, allow_inf=True)
    return arr
