"""Static nonlinearities of the thesis control loops: dead zone and saturation.

Each has an exact form (simulation, the Simulink blocks of thesis 3.4) and a smooth form
(gradient-based fitting) built from the softplus ``sp_ε(x) = ε·log(1 + e^{x/ε})``, which
tends to ``max(x, 0)`` as ε → 0 with error ≤ ε·log 2:

* dead zone of half-width w (Simulink "Dead Zone" semantics, output shifted so the map is
  continuous)::

      dz(v) = v − w   (v >  w)
              0       (|v| ≤ w)
              v + w   (v < −w)
      dz_ε(v) = sp_ε(v − w) − sp_ε(−v − w)        (odd, dz_ε(0) = 0)

* saturation to [lo, hi]::

      sat(v) = min(max(v, lo), hi)
      sat_ε(v) = v − sp_ε(v − hi) + sp_ε(lo − v)

All functions accept numpy floats/arrays and CasADi symbols.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wristdyn.control.base import StepMap
from wristdyn.exceptions import ParameterError
from wristdyn.params import require_nonnegative, require_positive
from wristdyn.symbolic import clip, ops, softplus
from wristdyn.units import deg2rad


def dead_zone(v: Any, width: Any) -> Any:
    """Exact dead zone: ``v − w`` above w, ``v + w`` below −w, 0 in between.

    v: input [any unit]
    width: half-width w of the zone [unit of v], ≥ 0
    Returns the output [unit of v].
    """
    o = ops(v, width)
    return o.fmax(v - width, 0.0) + o.fmin(v + width, 0.0)


def dead_zone_smooth(v: Any, width: Any, eps: float) -> Any:
    """Smooth dead zone ``sp_ε(v − w) − sp_ε(−v − w)``; ``|dz_ε − dz| ≤ ε·log 2``.

    v: input [any unit]
    width: half-width w [unit of v], ≥ 0
    eps: smoothing width ε [unit of v], > 0
    Returns the output [unit of v].
    """
    return softplus(v - width, eps) - softplus(-v - width, eps)


def saturation(v: Any, lower: Any, upper: Any) -> Any:
    """Exact saturation ``min(max(v, lower), upper)``.

    v: input [any unit]
    lower, upper: limits [unit of v], lower < upper (±inf allowed)
    Returns the output [unit of v].
    """
    return clip(v, lower, upper)


def saturation_smooth(v: Any, lower: Any, upper: Any, eps: float) -> Any:
    """Smooth saturation ``v − sp_ε(v − upper) + sp_ε(lower − v)``.

    v: input [any unit]
    lower, upper: limits [unit of v], lower < upper (±inf allowed)
    eps: smoothing width ε [unit of v], > 0; error ≤ ε·log 2 when the limits are more than
        a few ε apart
    Returns the output [unit of v].
    """
    return v - softplus(v - upper, eps) + softplus(lower - v, eps)


class StaticNonlinearity(StepMap):
    """A memoryless map with an exact and a smooth form (a step map with no state)."""

    state_names = ()
    smooth: bool
    eps: float

    @abstractmethod
    def exact(self, v: Any, p: Any = None) -> Any:
        """Exact form [unit of v]."""

    @abstractmethod
    def smoothed(self, v: Any, p: Any = None) -> Any:
        """Smooth form [unit of v]."""

    def __call__(self, v: Any, p: Any = None) -> Any:
        """The form selected by ``self.smooth`` [unit of v]."""
        return self.smoothed(v, p) if self.smooth else self.exact(v, p)

    def init_state(self) -> NDArray[np.float64]:
        """Empty state."""
        return np.zeros(0)

    def step(self, x_c: Any, *inputs: Any, p: Any = None) -> tuple[Any, Any]:
        """``(x_c, f(v))`` with ``v = inputs[0]`` (no state)."""
        return x_c, self(inputs[0], p)


@dataclass(frozen=True)
class DeadZone(StaticNonlinearity):
    """Dead zone in front of the position PID (thesis 3.4: ±0.25°).

    width: half-width of the zone [rad] (default 0.25° in rad)
    smooth: use the smooth form in ``__call__``/``step``
    eps: smoothing width of the smooth form [rad]
    """

    width: float = deg2rad(0.25)
    smooth: bool = False
    eps: float = 1e-5

    def __post_init__(self) -> None:
        require_nonnegative("DeadZone", width=self.width)
        require_positive("DeadZone", eps=self.eps)

    def defaults(self) -> dict[str, Any]:
        """Overridable parameters: ``width`` [rad]."""
        return {"width": self.width}

    def exact(self, v: Any, p: Any = None) -> Any:
        """Exact dead zone [rad]."""
        return dead_zone(v, self._params(p)["width"])

    def smoothed(self, v: Any, p: Any = None) -> Any:
        """Smooth dead zone [rad]."""
        return dead_zone_smooth(v, self._params(p)["width"], self.eps)


@dataclass(frozen=True)
class Saturation(StaticNonlinearity):
    """Output limit (thesis 3.4: ±10 V to protect the DAQ).

    lower, upper: limits [V] (default ∓10 V)
    smooth: use the smooth form in ``__call__``/``step``
    eps: smoothing width of the smooth form [V]
    """

    lower: float = -10.0
    upper: float = 10.0
    smooth: bool = False
    eps: float = 1e-3

    def __post_init__(self) -> None:
        if math.isnan(self.lower) or math.isnan(self.upper) or not self.lower < self.upper:
            raise ParameterError(
                f"Saturation: need lower < upper, got lower={self.lower!r}, upper={self.upper!r}"
            )
        require_positive("Saturation", eps=self.eps)

    def defaults(self) -> dict[str, Any]:
        """Overridable parameters: ``lower``, ``upper`` [V]."""
        return {"lower": self.lower, "upper": self.upper}

    def exact(self, v: Any, p: Any = None) -> Any:
        """Exact saturation [V]."""
        q = self._params(p)
        return saturation(v, q["lower"], q["upper"])

    def smoothed(self, v: Any, p: Any = None) -> Any:
        """Smooth saturation [V]."""
        q = self._params(p)
        return saturation_smooth(v, q["lower"], q["upper"], self.eps)
