"""Step-response metrics of a sampled response q(t) to a step from 0 to ``target``.

Definitions (t the sample times, q the response, both in the caller's units)::

    first_time(mask)        = t[k] of the first sample k where mask holds (nan: never)
    rise_time(lo, hi)       = first_time(q ≥ hi·target) − first_time(q ≥ lo·target)
    overshoot_percent       = 100 · max(0, max q − target) / target
    inside band             : |q − target| ≤ band
    reach_time              = first_time(inside band)
    settling_time           = time of the last entry into the band, t[0] if q never leaves
                              it, nan if q is outside the band at the end

Crossings are read at the samples (no interpolation). The formulas assume a positive
``target``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.floating[Any]]


def first_time(t: FloatArray, mask: NDArray[np.bool_]) -> float:
    """Time of the first sample where ``mask`` holds [t unit] (nan: never).

    t: sample times [s]; mask: one boolean per sample
    """
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else math.nan


def rise_time(
    t: FloatArray, q: FloatArray, target: float, lo: float = 0.1, hi: float = 0.9
) -> float:
    """Rise time from ``lo`` to ``hi`` of the target (module doc) [t unit] (nan if a level
    is never reached).

    t: sample times [s]; q: response [q unit]; target: step size [q unit]; lo, hi: levels
    as fractions of the target [1]
    """
    return first_time(t, q >= hi * target) - first_time(t, q >= lo * target)


def overshoot_percent(q: FloatArray, target: float) -> float:
    """Overshoot above the target as a percentage of it [%] (0 without overshoot).

    q: response [q unit]; target: step size [q unit]
    """
    return max(0.0, float(np.max(q)) - target) / target * 100.0


def inside_band(q: FloatArray, target: float, band: float) -> NDArray[np.bool_]:
    """Samples within ±band of the target; q, target, band [q unit]."""
    return np.abs(q - target) <= band


def settling_time(t: FloatArray, inside: NDArray[np.bool_]) -> float:
    """Last entry into the band (module doc) [t unit]: t[0] if never outside, nan if
    outside at the end.

    t: sample times [s]; inside: :func:`inside_band` of the response
    """
    if not inside[-1]:
        return math.nan
    outside = np.flatnonzero(~inside)
    return float(t[outside[-1] + 1]) if outside.size else float(t[0])
