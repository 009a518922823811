"""Elementwise operations that work on floats, numpy arrays and CasADi expressions.

The drive laws are written once against :func:`ops`; it returns the numpy namespace
below for floats and arrays and the CasADi one as soon as any argument is a CasADi
``SX``/``MX``/``DM``, so the same law code serves simulation (numpy), code generation
and fitting (CasADi).
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any, TypeAlias

import casadi as ca
import numpy as np

Value: TypeAlias = Any
"""A float, a numpy array, or a CasADi SX/MX/DM expression (CasADi ships no type stubs)."""

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def is_casadi(x: Any) -> bool:
    """True if ``x`` is a CasADi SX, MX or DM object."""
    return isinstance(x, _CASADI_TYPES)


def _np_scalar(x: Any) -> Any:
    return x[()] if isinstance(x, np.ndarray) and x.ndim == 0 else x


NUMPY = SimpleNamespace(
    symbolic=False,
    sign=lambda x: _np_scalar(np.sign(x)),
    tanh=lambda x: _np_scalar(np.tanh(x)),
    fabs=lambda x: _np_scalar(np.abs(x)),
    sqrt=lambda x: _np_scalar(np.sqrt(x)),
    fmax=lambda a, b: _np_scalar(np.maximum(a, b)),
    fmin=lambda a, b: _np_scalar(np.minimum(a, b)),
)

CASADI = SimpleNamespace(
    symbolic=True,
    sign=ca.sign,
    tanh=ca.tanh,
    fabs=ca.fabs,
    sqrt=ca.sqrt,
    fmax=ca.fmax,
    fmin=ca.fmin,
)


def ops(*values: Any) -> SimpleNamespace:
    """The operation namespace for ``values``: CasADi if any is a CasADi object, else numpy."""
    return CASADI if any(is_casadi(v) for v in values) else NUMPY


def as_numeric(x: Any) -> Any:
    """``x`` as a float or float array, for the numpy-only helpers (steady states)."""
    arr = np.asarray(x, dtype=float)
    return float(arr) if arr.ndim == 0 else arr
