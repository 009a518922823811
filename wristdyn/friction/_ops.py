"""Array backends for the friction laws.

Each law is written once against a tiny set of elementwise operations (sign, tanh, exp,
abs, sqrt, power, where, and/or). :func:`backend` picks numpy or CasADi from the inputs, so
the same law code evaluates on floats, numpy arrays and CasADi SX/MX/DM expressions, and on
the mixed case a fit needs (numeric samples ``v``, symbolic parameters ``p``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, TypeAlias

import casadi as ca
import numpy as np

from wristdyn.exceptions import ParameterError
from wristdyn.params import NamedVector, require_positive

Value: TypeAlias = Any
"""A float, a numpy array, or a CasADi SX/MX/DM expression (CasADi ships no type stubs)."""

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def is_casadi(x: Any) -> bool:
    """True if ``x`` is a CasADi SX, MX or DM object."""
    return isinstance(x, _CASADI_TYPES)


class NumpyOps:
    """Elementwise operations on floats and numpy arrays; 0-d results come back as scalars."""

    symbolic = False

    @staticmethod
    def _scalar(x: Any) -> Any:
        return x[()] if isinstance(x, np.ndarray) and x.ndim == 0 else x

    @staticmethod
    def sign(x: Value) -> Value:
        return np.sign(x)

    @staticmethod
    def tanh(x: Value) -> Value:
        return np.tanh(x)

    @staticmethod
    def exp(x: Value) -> Value:
        return np.exp(x)

    @staticmethod
    def fabs(x: Value) -> Value:
        return np.abs(x)

    @staticmethod
    def sqrt(x: Value) -> Value:
        return np.sqrt(x)

    @staticmethod
    def power(x: Value, y: Value) -> Value:
        return np.power(x, y)

    @classmethod
    def where(cls, cond: Value, a: Value, b: Value) -> Value:
        return cls._scalar(np.where(cond, a, b))

    @classmethod
    def logical_and(cls, a: Value, b: Value) -> Value:
        return cls._scalar(np.logical_and(a, b))

    @classmethod
    def logical_or(cls, a: Value, b: Value) -> Value:
        return cls._scalar(np.logical_or(a, b))

    @staticmethod
    def ones_like(x: Value) -> Value:
        return np.ones_like(x, dtype=float)

    @staticmethod
    def column(x: Value) -> Value:
        return np.atleast_1d(np.asarray(x, dtype=float)).reshape(-1)

    @staticmethod
    def hstack(cols: Sequence[Value]) -> Value:
        return np.stack(cols, axis=-1)


class CasadiOps:
    """The same operations on CasADi SX/MX/DM (floats are accepted too)."""

    symbolic = True

    @staticmethod
    def sign(x: Value) -> Value:
        return ca.sign(x)

    @staticmethod
    def tanh(x: Value) -> Value:
        return ca.tanh(x)

    @staticmethod
    def exp(x: Value) -> Value:
        return ca.exp(x)

    @staticmethod
    def fabs(x: Value) -> Value:
        return ca.fabs(x)

    @staticmethod
    def sqrt(x: Value) -> Value:
        return ca.sqrt(x)

    @staticmethod
    def power(x: Value, y: Value) -> Value:
        return ca.power(x, y)

    @staticmethod
    def where(cond: Value, a: Value, b: Value) -> Value:
        return ca.if_else(cond, a, b)

    @staticmethod
    def logical_and(a: Value, b: Value) -> Value:
        return ca.logic_and(a, b)

    @staticmethod
    def logical_or(a: Value, b: Value) -> Value:
        return ca.logic_or(a, b)

    @staticmethod
    def ones_like(x: Value) -> Value:
        return 0 * x + 1

    @staticmethod
    def column(x: Value) -> Value:
        return ca.vec(x) if is_casadi(x) else ca.DM(x)

    @staticmethod
    def hstack(cols: Sequence[Value]) -> Value:
        return ca.horzcat(*cols)


Ops: TypeAlias = type[NumpyOps] | type[CasadiOps]


def param_list(p: Any, names: Sequence[str], owner: str) -> list[Value]:
    """Split a parameter vector into its entries, in ``names`` order.

    p: a :class:`NamedVector` (matched by name), a CasADi column (SX/MX/DM), a numpy
        array or a sequence of floats/symbols, in ``names`` order [SI units of the law]
    names: the law's parameter names
    owner: law name, for error messages
    """
    if isinstance(p, NamedVector):
        return [float(x) for x in p.subset(list(names)).array]
    if is_casadi(p):
        items = [p[i] for i in range(p.numel())]
    elif isinstance(p, np.ndarray):
        items = list(p.reshape(-1))
    else:
        items = list(p)
    if len(items) != len(names):
        raise ParameterError(
            f"{owner}: parameter vector has {len(items)} entries, expected {len(names)} "
            f"({', '.join(names)})"
        )
    return items


def backend(values: Sequence[Value], params: Sequence[Value]) -> tuple[Ops, list[Value]]:
    """Pick the operations for these inputs and convert the inputs to match.

    values: the law's variables (velocity [rad/s], torque [N m], state, ...)
    params: parameter entries from :func:`param_list`
    Returns the ops class and the values, with numpy arrays turned into CasADi DM columns
    when any input is a CasADi object (so numeric samples combine with symbolic parameters).
    """
    if any(is_casadi(x) for x in (*values, *params)):
        out = [
            ca.DM(np.asarray(x, dtype=float)) if isinstance(x, np.ndarray) else x for x in values
        ]
        return CasadiOps, out
    out = [
        x if isinstance(x, float | int | np.floating) else np.asarray(x, dtype=float)
        for x in values
    ]
    return NumpyOps, out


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


def sign_or_tanh(ops: Ops, v: Value, smooth: bool, eps: float) -> Value:
    """``sign(v)`` (with sign(0) = 0) or, if smooth, ``tanh(v/eps)``.

    v: velocity [rad/s]; eps: smoothing velocity [rad/s]. Returns a value in [-1, 1] [1].
    """
    return ops.tanh(v / eps) if smooth else ops.sign(v)
