"""The arguments of a friction law: its parameter vector, its variables, its settings.

A fit evaluates a law on numeric samples ``v`` with symbolic parameters ``p``;
:func:`backend` picks the :mod:`wristdyn.symbolic` namespace for that mix and turns the
numeric variables into CasADi DM, so every law evaluates on floats, numpy arrays and
CasADi SX/MX/DM with the same code.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from wristdyn.exceptions import ParameterError
from wristdyn.params import NamedVector, require_positive
from wristdyn.symbolic import Ops, Value, as_casadi, ops, parameter_entries


def param_list(p: Any, names: Sequence[str], owner: str) -> list[Value]:
    """Split a parameter vector into its entries, in ``names`` order.

    p: a :class:`NamedVector` (matched by name), a CasADi column (SX/MX/DM), a numpy
        array or a sequence of floats/symbols, in ``names`` order [SI units of the law]
    names: the law's parameter names
    owner: law name, for error messages
    """
    if isinstance(p, NamedVector):
        return [float(x) for x in p.subset(list(names)).array]
    return parameter_entries(p, names, owner)


def backend(values: Sequence[Value], params: Sequence[Value]) -> tuple[Ops, list[Value]]:
    """Pick the operations for these inputs and convert the inputs to match.

    values: the law's variables (velocity [rad/s], torque [N m], state, ...)
    params: parameter entries from :func:`param_list`
    Returns the :mod:`wristdyn.symbolic` namespace and the values: all CasADi (numeric
    ones as DM) when any input is a CasADi object, so numeric samples combine with
    symbolic parameters; otherwise floats and float arrays.
    """
    o = ops(*values, *params)
    if o.symbolic:
        return o, [as_casadi(x) for x in values]
    out = [
        x if isinstance(x, float | int | np.floating) else np.asarray(x, dtype=float)
        for x in values
    ]
    return o, out


def require_finite(owner: str, **values: float) -> None:
    """Raise :class:`ParameterError` unless every value is finite (any sign allowed).

    owner: what the values belong to, for the message; values: name=value pairs [SI]
    """
    for name, v in values.items():
        if not np.isfinite(v):
            raise ParameterError(f"{owner}: {name} must be finite, got {v!r}")


def check_eps(owner: str, eps: float) -> None:
    """Raise :class:`ParameterError` unless the smoothing velocity eps [rad/s] is > 0."""
    require_positive(owner, eps=eps)
