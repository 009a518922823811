"""Tiny numpy/CasADi dispatch used by every step map in :mod:`wristdyn.control`.

Each helper looks at its arguments: if any is a CasADi ``SX``/``MX``/``DM`` it calls the
CasADi function, otherwise the numpy one. The same controller code therefore runs on
floats (fast simulation, tests) and on symbols (code-generated closed loops, fitting).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np

from wristdyn.exceptions import ParameterError, UnknownNameError

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def is_symbolic(*args: Any) -> bool:
    """True if any argument is a CasADi matrix (SX, MX or DM)."""
    return any(isinstance(a, _CASADI_TYPES) for a in args)


def fmin(a: Any, b: Any) -> Any:
    """Element-wise minimum [units of a, b]."""
    return ca.fmin(a, b) if is_symbolic(a, b) else np.minimum(a, b)


def fmax(a: Any, b: Any) -> Any:
    """Element-wise maximum [units of a, b]."""
    return ca.fmax(a, b) if is_symbolic(a, b) else np.maximum(a, b)


def clip(v: Any, lo: Any, hi: Any) -> Any:
    """``min(max(v, lo), hi)`` [units of v]."""
    return fmin(fmax(v, lo), hi)


def fabs(a: Any) -> Any:
    """Absolute value [units of a]."""
    return ca.fabs(a) if is_symbolic(a) else np.abs(a)


def sign(a: Any) -> Any:
    """Sign, with ``sign(0) = 0`` (both backends) [1]."""
    return ca.sign(a) if is_symbolic(a) else np.sign(a)


def tanh(a: Any) -> Any:
    """Hyperbolic tangent [1]."""
    return ca.tanh(a) if is_symbolic(a) else np.tanh(a)


def exp(a: Any) -> Any:
    """Exponential [1]."""
    return ca.exp(a) if is_symbolic(a) else np.exp(a)


def log1p(a: Any) -> Any:
    """``log(1 + a)``, accurate for small a [1]."""
    return ca.log1p(a) if is_symbolic(a) else np.log1p(a)


def floor(a: Any) -> Any:
    """Largest integer not above a (as a float) [1]."""
    return ca.floor(a) if is_symbolic(a) else np.floor(a)


def round_half_up(a: Any) -> Any:
    """``floor(a + 1/2)``: round to the nearest integer, halves upwards [1]."""
    return floor(a + 0.5)


def if_else(cond: Any, a: Any, b: Any) -> Any:
    """``a`` where ``cond`` holds, else ``b`` (both are evaluated)."""
    if is_symbolic(cond, a, b):
        return ca.if_else(cond, a, b)
    out = np.where(cond, a, b)
    return float(out) if out.ndim == 0 else out


def softplus(x: Any, eps: float) -> Any:
    """Smooth ``max(x, 0)``: ``eps·log(1 + exp(x/eps))``, written overflow-free.

    x: argument [any unit]
    eps: smoothing width [unit of x], > 0; the error against ``max(x, 0)`` is at most
        ``eps·log 2`` (at x = 0) and decays like ``eps·exp(-|x|/eps)``
    """
    return fmax(x, 0.0) + eps * log1p(exp(-fabs(x) / eps))


def stack(items: Sequence[Any]) -> Any:
    """Column of scalars: ``np.ndarray`` (float) for numbers, ``vertcat`` for CasADi."""
    if is_symbolic(*items):
        return ca.vertcat(*items)
    return np.array([float(np.asarray(v).reshape(())) for v in items], dtype=float)


def entries(x: Any, n: int) -> list[Any]:
    """The first ``n`` scalar entries of a state vector (numpy array or CasADi column)."""
    if is_symbolic(x):
        if x.numel() != n:
            raise ParameterError(f"state has {x.numel()} entries, expected {n}")
        return [x[i] for i in range(n)]
    arr = np.asarray(x, dtype=float).reshape(-1)
    if arr.size != n:
        raise ParameterError(f"state has {arr.size} entries, expected {n}")
    return [arr[i] for i in range(n)]


def resolve(defaults: Mapping[str, Any], p: Any, owner: str) -> dict[str, Any]:
    """Parameter values for one step: the defaults, overridden by ``p``.

    defaults: name -> value of the frozen parameter set [SI units]
    p: ``None`` (use defaults); a mapping ``name -> value`` (partial override, values may
        be CasADi symbols); or a vector (numpy, list, CasADi column) of all values in the
        order of ``defaults`` (e.g. ``ca.SX.sym("p", n)`` for a symbolic parameter vector)
    owner: name of the controller, for error messages
    Returns a new dict name -> value.
    """
    out = dict(defaults)
    if p is None:
        return out
    names = list(defaults)
    if isinstance(p, Mapping):
        for k, v in p.items():
            if k not in out:
                raise UnknownNameError(
                    f"{owner}: unknown parameter {k!r}; known: {', '.join(names)}"
                )
            out[k] = v
        return out
    n = int(p.numel()) if is_symbolic(p) else int(np.asarray(p).size)
    if n != len(names):
        raise ParameterError(
            f"{owner}: parameter vector has {n} entries, expected {len(names)} ({', '.join(names)})"
        )
    vals = entries(p, n)
    for k, v in zip(names, vals, strict=True):
        out[k] = v
    return out
