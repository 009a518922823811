"""The outcome of an identification: parameters with σ, errors, and what produced them.

Relative error of a channel (position, velocity, force) over its samples::

    e_rel = 100·‖y_meas − y_model‖ / ‖y_meas‖   [%]

(2-norms over every sample and joint). ``sigma_percent = 100·σ/|value|``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wristdyn.params import NamedVector

FloatArray = NDArray[np.floating[Any]]


def relative_error(measured: Any, model: Any) -> float:
    """``100·‖measured − model‖/‖measured‖`` [%] (inf if the measured signal is zero)."""
    y = np.asarray(measured, dtype=float).reshape(-1)
    yh = np.asarray(model, dtype=float).reshape(-1)
    ny = float(np.linalg.norm(y))
    if ny == 0:
        return math.inf
    return 100.0 * float(np.linalg.norm(y - yh)) / ny


@dataclass(frozen=True)
class Comparison:
    """Measured and model signals of one trace, for errors and figures.

    time: sample times [s]
    measured, model: channel name → (N, k) arrays [channel SI unit]
    units: channel name → SI unit
    source: the trace's source
    """

    time: FloatArray
    measured: Mapping[str, FloatArray]
    model: Mapping[str, FloatArray]
    units: Mapping[str, str]
    source: str

    def errors(self) -> dict[str, float]:
        """Relative error per channel [%] (module doc)."""
        return {k: relative_error(self.measured[k], self.model[k]) for k in self.model}


@dataclass(frozen=True, eq=False)
class IdentificationResult:
    """Parameters ± σ and fit quality of one identification.

    method: ``"idim-ls"``, ``"output-error"`` or ``"closed-loop"``
    model: model name (e.g. ``"drive(coulomb-viscous)"``)
    parameters: the fitted (free) parameters [SI]
    sigma: standard deviation of each fitted parameter [same units]
    covariance: their covariance matrix [products of units]
    fixed: parameters held at given values [SI]
    relative_errors: channel → relative error on the fitted trace [%]
    validation_errors: channel → relative error on the validation trace [%], or None
    condition_number: of the column-scaled regressor or Jacobian [1]
    residual_variance: σ̂² of the (weighted) residual [1 or force unit²]
    wall_time: seconds spent in the fit [s]
    iterations: solver iterations (0 for least squares)
    status: solver status
    options: method options actually used (cut-offs, decimation, weights, ...)
    sources: the files (or ``"simulated: ..."``) fitted and validated
    fit: measured-vs-model signals of the fitted trace (not in JSON)
    validation: the same for the validation trace, or None
    extra: further method-specific numbers (JSON-serialisable)
    """

    method: str
    model: str
    parameters: NamedVector
    sigma: FloatArray
    covariance: FloatArray
    fixed: NamedVector
    relative_errors: dict[str, float]
    validation_errors: dict[str, float] | None
    condition_number: float
    residual_variance: float
    wall_time: float
    iterations: int
    status: str
    options: dict[str, Any] = field(default_factory=dict)
    sources: tuple[str, ...] = ()
    fit: Comparison | None = None
    validation: Comparison | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> float:
        """Fitted value of a parameter [SI]."""
        return self.parameters[name]

    def sigma_of(self, name: str) -> float:
        """σ of a fitted parameter [SI]."""
        return float(self.sigma[self.parameters.index(name)])

    def sigma_percent(self, name: str) -> float:
        """100·σ/|value| [%] (inf for a zero value)."""
        v = abs(self[name])
        return math.inf if v == 0 else 100.0 * self.sigma_of(name) / v

    def table(self, true: Mapping[str, float] | None = None) -> str:
        """A plain-text table: name, value, σ, σ %, unit (and true value, error/σ)."""
        rows = []
        head = f"{'parameter':28s} {'value':>13s} {'sigma':>11s} {'sigma%':>8s}  unit"
        if true is not None:
            head += f"{'':10s}{'true':>13s} {'(v-t)/s':>8s}"
        rows.append(head)
        for n, v, u in zip(
            self.parameters.names, self.parameters.array, self.parameters.units, strict=True
        ):
            s = self.sigma_of(n)
            line = f"{n:28s} {v:13.6g} {s:11.3g} {self.sigma_percent(n):8.3g}  {u:12s}"
            if true is not None and n in true:
                z = (v - true[n]) / s if s > 0 else math.inf
                line += f"{true[n]:13.6g} {z:8.2f}"
            rows.append(line)
        errs = ", ".join(f"{k} {e:.4g} %" for k, e in self.relative_errors.items())
        rows.append(f"relative errors (fit): {errs}")
        if self.validation_errors is not None:
            v = ", ".join(f"{k} {e:.4g} %" for k, e in self.validation_errors.items())
            rows.append(f"relative errors (validation): {v}")
        rows.append(
            f"condition number {self.condition_number:.4g}; {self.iterations} iterations; "
            f"status {self.status}; wall time {self.wall_time:.3f} s"
        )
        return "\n".join(rows)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: parameters (value, sigma, sigma_percent, unit), fixed ones,
        errors, condition number, wall time, method, options, sources."""
        params = {
            n: {
                "value": float(v),
                "sigma": float(self.sigma_of(n)),
                "sigma_percent": _finite(self.sigma_percent(n)),
                "unit": u,
            }
            for n, v, u in zip(
                self.parameters.names, self.parameters.array, self.parameters.units, strict=True
            )
        }
        corr = self.correlation()
        return {
            "method": self.method,
            "model": self.model,
            "parameters": params,
            "fixed": self.fixed.to_dict(),
            "correlation": {"names": list(self.parameters.names), "matrix": corr.tolist()},
            "relative_errors_percent": {k: _finite(v) for k, v in self.relative_errors.items()},
            "validation_errors_percent": None
            if self.validation_errors is None
            else {k: _finite(v) for k, v in self.validation_errors.items()},
            "condition_number": _finite(self.condition_number),
            "residual_variance": self.residual_variance,
            "wall_time_s": self.wall_time,
            "iterations": self.iterations,
            "status": self.status,
            "options": _jsonable(self.options),
            "sources": list(self.sources),
            "extra": _jsonable(self.extra),
        }

    def to_json(self) -> str:
        """:meth:`to_dict` as indented JSON text."""
        return json.dumps(self.to_dict(), indent=2, sort_keys=False) + "\n"

    def correlation(self) -> FloatArray:
        """Correlation matrix of the fitted parameters [1]."""
        s = np.sqrt(np.maximum(np.diag(self.covariance), 1e-300))
        return np.asarray(self.covariance / np.outer(s, s), dtype=float)


def _finite(x: float) -> float | str:
    """JSON has no inf/NaN: keep finite floats, spell the others."""
    return float(x) if math.isfinite(x) else str(x)


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return _jsonable(obj.item())
    if isinstance(obj, float):
        return _finite(obj)
    if obj is None or isinstance(obj, bool | int | str):
        return obj
    return str(obj)
