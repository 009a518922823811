"""How a tendon's tension is drawn: a colour map, a width map and a slack style.

With the fraction f = clip(T / T_max, 0, 1) of the full-scale tension T_max [N]:

    colour(T) = c_0 + f (c_max − c_0)          (grey at 0 N, red at T_max)
    width(T)  = w_min + f (w_max − w_min)      [m]

both non-decreasing in T. A tendon whose tension is at most ``slack_tension`` is slack:
it is drawn as a thin dashed line in ``slack_colour`` instead of the solid rod.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wristdyn.exceptions import ParameterError
from wristdyn.params import require_nonnegative, require_positive

RGB = tuple[float, float, float]


def _check_rgb(name: str, rgb: RGB) -> None:
    if len(rgb) != 3 or not all(0.0 <= float(c) <= 1.0 for c in rgb):
        raise ParameterError(f"TensionStyle.{name} must be three numbers in [0, 1], got {rgb!r}")


def rgb_to_int(rgb: RGB) -> int:
    """A colour as the 0xRRGGBB integer three.js materials take. rgb: each in [0, 1] [1]."""
    r, g, b = (round(255 * float(np.clip(c, 0.0, 1.0))) for c in rgb)
    return (r << 16) | (g << 8) | b


@dataclass(frozen=True)
class TensionStyle:
    """Colour and width of a tendon as functions of its tension.

    t_max: full-scale tension T_max [N]; None lets the viewer choose it (twice the
        largest rest tension, or the largest tension of the trace if higher)
    zero_colour: colour at 0 N (and below), RGB in [0, 1] [1]
    max_colour: colour at T_max (and above), RGB in [0, 1] [1]
    slack_colour: colour of a slack tendon's dashed line, RGB in [0, 1] [1]
    width_min: drawn diameter at 0 N [m]
    width_max: drawn diameter at T_max [m]
    slack_tension: a tendon whose tension is at most this is drawn slack [N]
    """

    t_max: float | None = None
    zero_colour: RGB = (0.62, 0.62, 0.62)
    max_colour: RGB = (0.86, 0.05, 0.05)
    slack_colour: RGB = (0.00, 0.78, 0.82)
    width_min: float = 0.8e-3
    width_max: float = 3.5e-3
    slack_tension: float = 1e-9

    def __post_init__(self) -> None:
        if self.t_max is not None:
            require_positive("TensionStyle", t_max=self.t_max)
        require_positive("TensionStyle", width_min=self.width_min, width_max=self.width_max)
        require_nonnegative("TensionStyle", slack_tension=self.slack_tension)
        if self.width_max < self.width_min:
            raise ParameterError(
                f"TensionStyle: width_max {self.width_max} m is below width_min {self.width_min} m"
            )
        for name in ("zero_colour", "max_colour", "slack_colour"):
            _check_rgb(name, getattr(self, name))

    def fraction(self, tension: ArrayLike, t_max: float) -> NDArray[np.float64]:
        """f = clip(T / T_max, 0, 1) [1]. tension: T [N]; t_max: T_max [N]."""
        require_positive("TensionStyle.fraction", t_max=t_max)
        return np.clip(np.asarray(tension, dtype=float) / t_max, 0.0, 1.0)

    def colour(self, tension: ArrayLike, t_max: float) -> NDArray[np.float64]:
        """Colour of a taut tendon, RGB in [0, 1], shape (..., 3).

        tension: T [N]; t_max: T_max [N]
        """
        f = self.fraction(tension, t_max)[..., None]
        c0 = np.asarray(self.zero_colour, dtype=float)
        c1 = np.asarray(self.max_colour, dtype=float)
        return c0 + f * (c1 - c0)

    def width(self, tension: ArrayLike, t_max: float) -> NDArray[np.float64]:
        """Drawn diameter of a taut tendon [m]. tension: T [N]; t_max: T_max [N]."""
        f = self.fraction(tension, t_max)
        return self.width_min + f * (self.width_max - self.width_min)

    def is_slack(self, tension: ArrayLike) -> NDArray[np.bool_]:
        """True where the tendon is slack (T ≤ slack_tension). tension: T [N]."""
        return np.asarray(tension, dtype=float) <= self.slack_tension

    def resolve_t_max(
        self, rest_tension: ArrayLike, data_tension: ArrayLike | None = None
    ) -> float:
        """The full-scale tension T_max [N] to draw with.

        rest_tension: tensions at rest (pretension) [N]
        data_tension: tensions to be shown [N], or None
        Returns ``t_max`` if set, else max(2 max(rest), max(data)), at least 1 N.
        """
        if self.t_max is not None:
            return float(self.t_max)
        top = 2.0 * float(np.max(rest_tension, initial=0.0))
        if data_tension is not None:
            top = max(top, float(np.max(data_tension, initial=0.0)))
        return top if top > 0.0 else 1.0
