"""What a sweep parameter ranges over: a grid of values, or a distribution to draw from.

A grid (``values = [...]`` or ``linspace = {start, stop, num}``) is swept as one axis of
the Cartesian product of all grid parameters. A distribution is drawn once per run from
that run's random generator (seeded from the spec seed and the run index, see
:mod:`wristdyn.sweep.plan`), so a draw does not depend on chunking or scheduling.

Distributions (parameters in the spec's unit, converted to SI with the parameter):

* ``uniform``: ``low < high``, x ~ U(low, high)
* ``normal``: ``mean``, ``std > 0``, optional truncation ``low < high``; drawn by the
  inverse CDF, x = mean + std·Φ⁻¹(Φ(a) + w (Φ(b) − Φ(a))), w ~ U(0, 1),
  a = (low − mean)/std, b = (high − mean)/std
* ``lognormal``: ``median > 0``, ``log_std > 0`` [1]: x = median·exp(log_std·z), z ~ N(0, 1)
* ``loguniform``: ``0 < low < high``: log x ~ U(log low, log high)
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from scipy import special

from wristdyn.exceptions import SpecError
from wristdyn.sweep.quantities import number


class Distribution(ABC):
    """A distribution of one scalar parameter [SI unit of the parameter]."""

    kind: ClassVar[str]

    @abstractmethod
    def sample(self, rng: np.random.Generator) -> float:
        """One draw [SI] from the generator (exactly one uniform or normal variate)."""

    @abstractmethod
    def support(self) -> tuple[float, float]:
        """Lowest and highest value a draw can take [SI] (±inf when unbounded)."""

    def to_dict(self) -> dict[str, Any]:
        """The distribution as plain data (for the manifest) [SI]."""
        d: dict[str, Any] = {"kind": self.kind}
        d.update({k: v for k, v in vars(self).items()})
        return d


@dataclass(frozen=True)
class Uniform(Distribution):
    """x ~ U(low, high) [SI]."""

    low: float
    high: float
    kind: ClassVar[str] = "uniform"

    def sample(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.low, self.high))

    def support(self) -> tuple[float, float]:
        return self.low, self.high


@dataclass(frozen=True)
class Normal(Distribution):
    """x ~ N(mean, std²) truncated to [low, high] [SI] (module docstring)."""

    mean: float
    std: float
    low: float = -math.inf
    high: float = math.inf
    kind: ClassVar[str] = "normal"

    def sample(self, rng: np.random.Generator) -> float:
        w = float(rng.uniform())
        if math.isinf(self.low) and math.isinf(self.high):
            return self.mean + self.std * float(special.ndtri(w))
        fa = float(special.ndtr((self.low - self.mean) / self.std))
        fb = float(special.ndtr((self.high - self.mean) / self.std))
        x = self.mean + self.std * float(special.ndtri(fa + w * (fb - fa)))
        return min(max(x, self.low), self.high)

    def support(self) -> tuple[float, float]:
        return self.low, self.high


@dataclass(frozen=True)
class LogNormal(Distribution):
    """x = median·exp(log_std·z), z ~ N(0, 1) [SI]; log_std [1]."""

    median: float
    log_std: float
    kind: ClassVar[str] = "lognormal"

    def sample(self, rng: np.random.Generator) -> float:
        return self.median * math.exp(self.log_std * float(rng.standard_normal()))

    def support(self) -> tuple[float, float]:
        return 0.0, math.inf


@dataclass(frozen=True)
class LogUniform(Distribution):
    """log x ~ U(log low, log high) [SI]."""

    low: float
    high: float
    kind: ClassVar[str] = "loguniform"

    def sample(self, rng: np.random.Generator) -> float:
        return math.exp(float(rng.uniform(math.log(self.low), math.log(self.high))))

    def support(self) -> tuple[float, float]:
        return self.low, self.high


#: distribution kind -> (class, its fields, which fields carry the parameter's unit)
KINDS: dict[str, tuple[type[Distribution], tuple[str, ...], tuple[str, ...]]] = {
    "uniform": (Uniform, ("low", "high"), ("low", "high")),
    "normal": (Normal, ("mean", "std", "low", "high"), ("mean", "std", "low", "high")),
    "lognormal": (LogNormal, ("median", "log_std"), ("median",)),
    "loguniform": (LogUniform, ("low", "high"), ("low", "high")),
}


def distribution_from(table: object, factor: float, where: str) -> Distribution:
    """A distribution from its spec table.

    table: e.g. ``{kind = "uniform", low = 0.0, high = 0.2}`` [the parameter's spec unit]
    factor: SI per spec unit of the parameter [si/unit]
    where: the spec field, e.g. ``"parameter 'slack'.distribution"``
    Raises :class:`SpecError` naming the field for an unknown kind, missing or unknown
    keys, and invalid bounds (low ≥ high, std ≤ 0, a non-positive log bound).
    """
    if not isinstance(table, Mapping):
        raise SpecError(f"{where}: expected a table {{kind = ..., ...}}, got {table!r}")
    kind = table.get("kind")
    if kind not in KINDS:
        raise SpecError(f"{where}.kind: unknown distribution {kind!r}; known: {', '.join(KINDS)}")
    cls, fields, scaled = KINDS[str(kind)]
    unknown = sorted(set(table) - {"kind", *fields})
    if unknown:
        raise SpecError(f"{where}: unknown keys {unknown} for {kind!r}; allowed: {list(fields)}")
    optional = {"low", "high"} if kind == "normal" else set()
    missing = [f for f in fields if f not in table and f not in optional]
    if missing:
        raise SpecError(f"{where}: {kind!r} needs {missing}")
    vals = {
        f: number(table[f], f"{where}.{f}") * (factor if f in scaled else 1.0)
        for f in fields
        if f in table
    }
    _check(str(kind), vals, where)
    return cls(**vals)


def _check(kind: str, v: dict[str, float], where: str) -> None:
    if "low" in v and "high" in v and not v["low"] < v["high"]:
        raise SpecError(f"{where}: needs low < high, got low = {v['low']!r}, high = {v['high']!r}")
    if kind == "normal" and not v["std"] > 0:
        raise SpecError(f"{where}.std: must be > 0, got {v['std']!r}")
    if kind == "normal":
        lo, hi = v.get("low", -math.inf), v.get("high", math.inf)
        if lo >= hi:
            raise SpecError(f"{where}: needs low < high, got {lo!r}, {hi!r}")
    if kind == "lognormal":
        if not v["median"] > 0:
            raise SpecError(f"{where}.median: must be > 0, got {v['median']!r}")
        if not v["log_std"] > 0:
            raise SpecError(f"{where}.log_std: must be > 0, got {v['log_std']!r}")
    if kind == "loguniform" and not v["low"] > 0:
        raise SpecError(f"{where}.low: a log-uniform needs low > 0, got {v['low']!r}")
