"""A tiny numpy / CasADi dispatch, so each tendon law is written once.

``ops(*xs)`` returns the numpy namespace for floats and arrays and a CasADi one as
soon as one argument is a CasADi ``SX``, ``MX`` or ``DM``. Both offer the same few
elementwise functions (``fmax``, ``fmin``, ``fabs``, ``exp``, ``log1p``, ``tanh``,
``where``), so a law built from them gives the same numbers on either path.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import casadi as ca
import numpy as np

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def is_casadi(*xs: Any) -> bool:
    """True when any argument is a CasADi matrix (SX, MX or DM)."""
    return any(isinstance(x, _CASADI_TYPES) for x in xs)


_NUMPY = SimpleNamespace(
    fmax=np.maximum,
    fmin=np.minimum,
    fabs=np.abs,
    exp=np.exp,
    log1p=np.log1p,
    tanh=np.tanh,
    where=np.where,
)

_CASADI = SimpleNamespace(
    fmax=ca.fmax,
    fmin=ca.fmin,
    fabs=ca.fabs,
    exp=ca.exp,
    log1p=ca.log1p,
    tanh=ca.tanh,
    where=ca.if_else,
)


def ops(*xs: Any) -> Any:
    """The elementwise function namespace that fits the arguments (numpy or CasADi)."""
    return _CASADI if is_casadi(*xs) else _NUMPY


def softplus(x: Any) -> Any:
    """Overflow-free softplus log(1 + e^x) = max(x, 0) + log1p(e^(−|x|)), numpy or CasADi."""
    o = ops(x)
    return o.fmax(x, 0.0) + o.log1p(o.exp(-o.fabs(x)))


def sigmoid(x: Any) -> Any:
    """Logistic function 1/(1 + e^(−x)) = (1 + tanh(x/2))/2, numpy or CasADi."""
    o = ops(x)
    return 0.5 * (1.0 + o.tanh(0.5 * x))


def matvec(a: np.ndarray, x: Any) -> Any:
    """a @ x for a constant float matrix a and a numpy or CasADi vector x."""
    if is_casadi(x):
        return ca.mtimes(ca.DM(a), x)
    return np.asarray(a, dtype=float) @ np.asarray(x, dtype=float)
