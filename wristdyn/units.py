"""Unit conversions, in one place.

Everything inside wristdyn is SI. Catalogue and user units (degrees, rpm, inches,
oz-in, V/krpm, oz-in-s²) are converted here and nowhere else.
"""

from __future__ import annotations

import math

#: standard gravity [m/s²] (the value Pinocchio and MuJoCo use by default)
GRAVITY = 9.81

INCH = 0.0254  # [m] per inch (exact)
OUNCE_FORCE = 0.27801385095378125  # [N] per ounce-force (avoirdupois ounce × g0)
OUNCE_MASS = 0.028349523125  # [kg] per avoirdupois ounce (exact)
OZ_IN = OUNCE_FORCE * INCH  # [N m] per oz-in
RPM = 2.0 * math.pi / 60.0  # [rad/s] per rpm
DEG = math.pi / 180.0  # [rad] per degree


def deg2rad(x: float) -> float:
    """Degrees to radians. x: angle [deg]. Returns [rad]."""
    return x * DEG


def rad2deg(x: float) -> float:
    """Radians to degrees. x: angle [rad]. Returns [deg]."""
    return x / DEG


def rpm2rads(x: float) -> float:
    """Revolutions per minute to radians per second. x: speed [rpm]. Returns [rad/s]."""
    return x * RPM


def rads2rpm(x: float) -> float:
    """Radians per second to revolutions per minute. x: speed [rad/s]. Returns [rpm]."""
    return x / RPM


def ozin2nm(x: float) -> float:
    """Ounce-force inches to newton metres. x: torque [oz-in]. Returns [N m]."""
    return x * OZ_IN


def ozin_per_krpm2nms(x: float) -> float:
    """Viscous damping in oz-in/krpm to N m s/rad. x: [oz-in/krpm]. Returns [N m s/rad]."""
    return x * OZ_IN / (1000.0 * RPM)


def v_per_krpm2vs(x: float) -> float:
    """Back-emf constant in V/krpm to V s/rad. x: [V/krpm]. Returns [V s/rad]."""
    return x / (1000.0 * RPM)


def ozins2_2kgm2(x: float) -> float:
    """Rotor inertia in oz-in-s² to kg m². x: [oz-in s²]. Returns [kg m²]."""
    return x * OZ_IN


def inch2m(x: float) -> float:
    """Inches to metres. x: length [in]. Returns [m]."""
    return x * INCH


def oz2kg(x: float) -> float:
    """Avoirdupois ounces (mass) to kilograms. x: mass [oz]. Returns [kg]."""
    return x * OUNCE_MASS


def ozin_per_a2nm_per_a(x: float) -> float:
    """Torque constant in oz-in/A to N m/A. x: [oz-in/A]. Returns [N m/A]."""
    return x * OZ_IN


def ozin_per_sqrtw2nm_per_sqrtw(x: float) -> float:
    """Motor constant in oz-in/√W to N m/√W. x: [oz-in/√W]. Returns [N m/√W]."""
    return x * OZ_IN


def mh2h(x: float) -> float:
    """Millihenries to henries. x: inductance [mH]. Returns [H]."""
    return x * 1e-3


def ms2s(x: float) -> float:
    """Milliseconds to seconds. x: time [ms]. Returns [s]."""
    return x * 1e-3


def mm2m(x: float) -> float:
    """Millimetres to metres. x: length [mm]. Returns [m]."""
    return x * 1e-3


def percent2fraction(x: float) -> float:
    """Percent to a fraction. x: [%]. Returns [1]."""
    return x / 100.0
