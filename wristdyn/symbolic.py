"""One numpy / CasADi backend, so every model law is written once for numbers and symbols.

A law calls :func:`ops` on its inputs and uses the elementwise functions of the returned
namespace: numpy for floats and arrays, CasADi as soon as one input is a CasADi ``SX``,
``MX`` or ``DM``. Both namespaces compute the same values (``sign(0) = 0`` on both; a
numpy result that is a 0-d array comes back as a Python scalar). The same law therefore
serves simulation (numpy), code generation and gradient-based fitting (CasADi).

On top of the namespaces:

* smooth and piecewise building blocks: :func:`clip`, :func:`sign_or_tanh`,
  :func:`softplus`, :func:`sigmoid`;
* vectors: :func:`vertcat`, :func:`hstack`, :func:`entries`, :func:`parameter_entries`,
  :func:`matvec`;
* conversions: :func:`as_casadi`, :func:`as_numeric`;
* :func:`with_fields`, which puts symbols into a validated frozen parameter dataclass.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeAlias, TypeVar

import casadi as ca
import numpy as np

from wristdyn.exceptions import ParameterError

Value: TypeAlias = Any
"""A float, a numpy array, or a CasADi SX/MX/DM expression (CasADi ships no type stubs)."""

T = TypeVar("T")

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)

_Unary = Callable[[Value], Value]
_Binary = Callable[[Value, Value], Value]


def is_symbolic(*xs: Any) -> bool:
    """True if any argument is a CasADi matrix (SX, MX or DM)."""
    return any(isinstance(x, _CASADI_TYPES) for x in xs)


@dataclass(frozen=True)
class Ops:
    """The elementwise functions of one backend (numpy or CasADi), called as in numpy.

    ``sign`` (sign(0) = 0), ``tanh``, ``exp``, ``log1p``, ``fabs``, ``sqrt``, ``floor``,
    ``ones_like``, ``power(x, y)``, ``fmin``/``fmax(a, b)``, ``logical_and``/``or(a, b)``
    and ``where(cond, a, b)`` (both branches are evaluated; a 0-d numpy result comes back
    as a Python scalar). Units follow the math: ``fabs``, ``fmin``, ``fmax``, ``where``
    keep the unit of their arguments, the transcendental functions take and give [1].
    ``symbolic`` is True for the CasADi namespace.
    """

    symbolic: bool
    sign: _Unary
    tanh: _Unary
    exp: _Unary
    log1p: _Unary
    fabs: _Unary
    sqrt: _Unary
    floor: _Unary
    ones_like: _Unary
    power: _Binary
    fmin: _Binary
    fmax: _Binary
    logical_and: _Binary
    logical_or: _Binary
    where: Callable[[Value, Value, Value], Value]


def _np_where(cond: Value, a: Value, b: Value) -> Value:
    out = np.asarray(np.where(cond, a, b))
    return out.item() if out.ndim == 0 else out


#: name -> (numpy function, CasADi function); both give the same values
_FUNCTIONS: dict[str, tuple[Any, Any]] = {
    "sign": (np.sign, ca.sign),
    "tanh": (np.tanh, ca.tanh),
    "exp": (np.exp, ca.exp),
    "log1p": (np.log1p, ca.log1p),
    "fabs": (np.abs, ca.fabs),
    "sqrt": (np.sqrt, ca.sqrt),
    "floor": (np.floor, ca.floor),
    "ones_like": (lambda x: np.ones_like(x, dtype=float), lambda x: 0 * x + 1),
    "power": (np.power, ca.power),
    "fmin": (np.minimum, ca.fmin),
    "fmax": (np.maximum, ca.fmax),
    "logical_and": (np.logical_and, ca.logic_and),
    "logical_or": (np.logical_or, ca.logic_or),
    "where": (_np_where, ca.if_else),
}

NUMPY = Ops(symbolic=False, **{name: f[0] for name, f in _FUNCTIONS.items()})
CASADI = Ops(symbolic=True, **{name: f[1] for name, f in _FUNCTIONS.items()})


def ops(*xs: Any) -> Ops:
    """The namespace for these inputs: :data:`CASADI` if any is a CasADi matrix, else
    :data:`NUMPY`."""
    return CASADI if is_symbolic(*xs) else NUMPY


# --- building blocks ----------------------------------------------------------------------


def clip(x: Value, lo: Value, hi: Value) -> Value:
    """``min(max(x, lo), hi)`` [unit of x]. lo, hi: limits [unit of x] (±inf allowed)."""
    o = ops(x, lo, hi)
    return o.fmin(o.fmax(x, lo), hi)


def sign_or_tanh(x: Value, smooth: bool, eps: Value) -> Value:
    """``sign(x)`` (with sign(0) = 0) or, if smooth, ``tanh(x/eps)``: the direction factor
    of a Coulomb-like law, in [-1, 1] [1], with the sign of x in both forms.

    x: argument (a speed [rad/s] for friction); eps: smoothing width [unit of x], > 0,
    used only when smooth (the caller validates it)
    """
    o = ops(x, eps)
    return o.tanh(x / eps) if smooth else o.sign(x)


def softplus(x: Value, eps: Value = 1.0) -> Value:
    """Smooth ``max(x, 0)``: ``eps·log(1 + exp(x/eps))``, written overflow-free as
    ``max(x, 0) + eps·log1p(exp(−|x|/eps))`` [unit of x].

    x: argument [any unit]
    eps: smoothing width [unit of x], > 0; the error against ``max(x, 0)`` is at most
        ``eps·log 2`` (at x = 0) and decays like ``eps·exp(−|x|/eps)``
    """
    o = ops(x, eps)
    return o.fmax(x, 0.0) + eps * o.log1p(o.exp(-o.fabs(x) / eps))


def sigmoid(x: Value) -> Value:
    """Logistic function ``1/(1 + e^(−x)) = (1 + tanh(x/2))/2`` [1]. x: argument [1]."""
    return 0.5 * (1.0 + ops(x).tanh(0.5 * x))


# --- vectors ------------------------------------------------------------------------------


def vertcat(*xs: Value) -> Value:
    """All entries of the arguments, one after the other, as one vector [their unit].

    xs: scalars or vectors (numpy, sequences, CasADi); CasADi matrices are flattened
        column-major, numpy ones row-major (pass vectors)
    Returns a 1-D float array, or a CasADi column if any argument is a CasADi matrix.
    """
    if is_symbolic(*xs):
        return ca.vertcat(*(ca.vec(x) if is_symbolic(x) else x for x in xs))
    if not xs:
        return np.zeros(0)
    return np.concatenate([np.asarray(x, dtype=float).reshape(-1) for x in xs])


def hstack(columns: Sequence[Value]) -> Value:
    """Columns of equal length side by side: an (N, k) float array or CasADi matrix.

    columns: k vectors of N entries each (numpy 1-D arrays or CasADi columns)
    """
    if is_symbolic(*columns):
        return ca.horzcat(*columns)
    return np.stack(columns, axis=-1)


def entries(x: Value, n: int | None = None, what: str = "state") -> list[Value]:
    """The scalar entries of a vector, as a list.

    x: a CasADi matrix (``x[i]``, column-major), a sequence or object array holding
        CasADi symbols (entries kept as given), or numbers (flattened, entries as floats)
    n: the number of entries x must have (None: any)
    what: what x is, for the :class:`ParameterError` raised on a wrong count
    """
    if is_symbolic(x):
        items = [x[i] for i in range(int(x.numel()))]
    elif isinstance(x, np.ndarray) and x.dtype == object:
        items = list(x.reshape(-1))
    elif isinstance(x, list | tuple) and is_symbolic(*x):
        items = list(x)
    else:
        arr = np.asarray(x, dtype=float).reshape(-1)
        items = [arr[i] for i in range(arr.size)]
    if n is not None and len(items) != n:
        raise ParameterError(f"{what} has {len(items)} entries, expected {n}")
    return items


def parameter_entries(p: Value, names: Sequence[str], owner: str) -> list[Value]:
    """The entries of a full parameter vector, in ``names`` order [SI units of each].

    p: numpy array, sequence of floats or symbols, or a CasADi column (e.g.
        ``ca.SX.sym("p", len(names))``: the parameters as decision variables)
    names: the parameter names; p must have exactly one entry per name
    owner: the law or element the parameters belong to, for the :class:`ParameterError`
    """
    items = entries(p)
    if len(items) != len(names):
        raise ParameterError(
            f"{owner}: parameter vector has {len(items)} entries, expected {len(names)} "
            f"({', '.join(names)})"
        )
    return items


def matvec(a: Any, x: Value) -> Value:
    """``a @ x`` for a constant float matrix a and a numpy or CasADi vector x.

    a: (m, n) matrix [any unit]; x: n-vector. Returns an m-vector (CasADi column for
    CasADi x) [unit of a · unit of x].
    """
    if is_symbolic(x):
        return ca.mtimes(ca.DM(np.asarray(a, dtype=float)), x)
    return np.asarray(a, dtype=float) @ np.asarray(x, dtype=float)


# --- conversions ---------------------------------------------------------------------------


def as_casadi(x: Value) -> Value:
    """x unchanged if it is a CasADi matrix, else the CasADi DM of its float values
    [unit of x] (so numeric samples combine with symbolic parameters)."""
    return x if is_symbolic(x) else ca.DM(np.asarray(x, dtype=float))


def as_numeric(x: Any) -> Any:
    """x as a Python float (one value) or a float array, for numpy-only helpers [unit of x]."""
    arr = np.asarray(x, dtype=float)
    return float(arr) if arr.ndim == 0 else arr


def with_fields(obj: T, **fields: Any) -> T:
    """A shallow copy of a frozen parameter dataclass with some fields replaced, without
    re-running its validation.

    Used to put CasADi symbols (decision variables of a fit, entries of a plant's
    parameter vector) into a law whose numeric values were validated when ``obj`` was
    built. obj: a dataclass instance; fields: field name → value or symbol.
    """
    if not dataclasses.is_dataclass(obj):
        raise TypeError(f"with_fields needs a dataclass instance, got {type(obj).__name__}")
    names = {f.name for f in dataclasses.fields(obj)}
    unknown = set(fields) - names
    if unknown:
        raise TypeError(f"{type(obj).__name__} has no field(s) {sorted(unknown)}")
    new = copy.copy(obj)
    for k, v in fields.items():
        object.__setattr__(new, k, v)
    return new
