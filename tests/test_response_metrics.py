"""wristdyn.response_metrics against closed forms of a first-order lag and a damped
second-order step response."""

from __future__ import annotations

import math

import numpy as np

from wristdyn.response_metrics import (
    first_time,
    inside_band,
    overshoot_percent,
    rise_time,
    settling_time,
)

TS = 1e-5


def test_first_order_rise_and_settling_match_closed_form() -> None:
    """q = A(1 − e^{−t/τ}): rise 10→90 % = τ ln 9, entry into the ±2 % band at τ ln 50
    (one sample tolerance), no overshoot."""
    tau, a = 0.2, 3.0
    t = np.arange(0.0, 2.0, TS)
    q = a * (1 - np.exp(-t / tau))
    assert abs(rise_time(t, q, a) - tau * math.log(9)) <= 2 * TS
    inside = inside_band(q, a, 0.02 * a)
    assert abs(settling_time(t, inside) - tau * math.log(50)) <= 2 * TS
    assert abs(first_time(t, inside) - tau * math.log(50)) <= 2 * TS
    assert overshoot_percent(q, a) == 0.0


def test_second_order_overshoot_matches_closed_form() -> None:
    """Underdamped step: overshoot 100·exp(−ζπ/√(1−ζ²)) % within 1e-4 %; a response that
    ends outside the band has no settling time; a level never reached gives nan."""
    zeta, wn = 0.3, 10.0
    wd = wn * math.sqrt(1 - zeta**2)
    t = np.arange(0.0, 3.0, TS)
    phi = math.acos(zeta)
    q = 1 - np.exp(-zeta * wn * t) * np.sin(wd * t + phi) / math.sqrt(1 - zeta**2)
    expected = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert abs(overshoot_percent(q, 1.0) - expected) < 1e-4
    assert math.isnan(settling_time(t, inside_band(q, 2.0, 0.1)))
    assert math.isnan(rise_time(t, q, 2.0))
