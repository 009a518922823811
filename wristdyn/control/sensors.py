"""Sensor models of the rigs: potentiometer, tachogenerator, incremental encoder.

Each sensor has a deterministic map (usable on numpy floats and CasADi symbols) and
takes its noise as an explicit input, so a compiled closed-loop simulation stays
deterministic given the noise sequence; :func:`gaussian_noise` draws that sequence from
a seeded generator (``np.random.default_rng(seed)``).

* ADC (NI PCI-6024E of thesis 2.2/3.4)::

      lsb = (v_hi − v_lo)/2^bits,   code = clip(round((v − v_lo)/lsb), 0, 2^bits − 1),
      v_q = v_lo + lsb·code

* potentiometer on the shaft (thesis 3.3: 90° of travel)::

      v = v_min + (θ − θ_min)·(v_max − v_min)/travel + n,   θ_meas = inverse map of ADC(v)

* tachogenerator on each motor output (thesis 3.3/3.6, Servo-Tek SB-740B-1, 20.8 V per
  1000 rpm)::

      v = K_tach·ω + n,   ω_meas = ADC(v)/K_tach

* incremental encoder with N lines, ×4 with quadrature decoding (no noise: it counts)::

      count = floor(θ·N_c/(2π)),  N_c = N·(4 if quadrature else 1),  θ_meas = 2π·count/N_c
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import ParameterError
from wristdyn.params import require_nonnegative, require_positive, sourced
from wristdyn.symbolic import clip, ops
from wristdyn.units import deg2rad, v_per_krpm2vs


def gaussian_noise(
    sigma: float, n: int, seed: int | np.random.Generator = 0
) -> NDArray[np.float64]:
    """A seeded sequence of n independent N(0, σ²) samples.

    sigma: standard deviation σ [signal unit], ≥ 0
    n: number of samples [1]
    seed: integer seed for ``np.random.default_rng`` or a Generator to draw from
    Returns shape (n,) [signal unit].
    """
    require_nonnegative("gaussian_noise", sigma=sigma)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    return sigma * rng.standard_normal(int(n))


@dataclass(frozen=True)
class ADC:
    """Uniform analogue-to-digital converter.

    bits: resolution [bit], integer ≥ 1
    v_lo, v_hi: input range [V], v_lo < v_hi; inputs outside are clipped
    """

    bits: int = sourced(12, "bit", "assumption: NI PCI-6024E (thesis 2.2) is a 12-bit DAQ")
    v_lo: float = sourced(-10.0, "V", "assumption: PCI-6024E ±10 V input range (thesis 3.4: ±10 V)")
    v_hi: float = sourced(10.0, "V", "assumption: PCI-6024E ±10 V input range (thesis 3.4: ±10 V)")

    def __post_init__(self) -> None:
        if isinstance(self.bits, bool) or int(self.bits) != self.bits or self.bits < 1:
            raise ParameterError(f"ADC: bits must be an integer >= 1, got {self.bits!r}")
        if not (math.isfinite(self.v_lo) and math.isfinite(self.v_hi) and self.v_lo < self.v_hi):
            raise ParameterError(
                f"ADC: need finite v_lo < v_hi, got v_lo={self.v_lo!r}, v_hi={self.v_hi!r}"
            )

    @property
    def lsb(self) -> float:
        """Quantisation step ``(v_hi − v_lo)/2^bits`` [V]."""
        return (self.v_hi - self.v_lo) / 2 ** int(self.bits)

    def code(self, v: Any) -> Any:
        """Integer code (as float) of voltage v [V] → [1], in 0 … 2^bits − 1."""
        x = (v - self.v_lo) / self.lsb
        nearest = ops(x).floor(x + 0.5)  # round half up
        return clip(nearest, 0.0, 2.0 ** int(self.bits) - 1.0)

    def quantise(self, v: Any) -> Any:
        """Voltage read back by the ADC [V] for input v [V]."""
        return self.v_lo + self.lsb * self.code(v)


@dataclass(frozen=True)
class Potentiometer:
    """Shaft potentiometer read by an ADC.

    travel: electrical travel [rad] over which the voltage spans v_min…v_max
    theta_min: angle at v_min [rad]
    v_min, v_max: output voltage at the ends of the travel [V]
    noise_sigma: standard deviation of the voltage noise [V]
    adc: the converter that reads it
    """

    travel: float = sourced(deg2rad(90.0), "rad", "thesis 3.3 (shaft limited to 90 degrees)")
    theta_min: float = sourced(0.0, "rad", "thesis 3.4 (angle command 0-90 degrees)")
    v_min: float = sourced(0.0, "V", "assumption: pot supplied from 0 V")
    v_max: float = sourced(10.0, "V", "assumption: pot supplied at 10 V (full ADC half-range)")
    noise_sigma: float = sourced(
        2e-3, "V", "assumption: a few LSB of pot fluctuation (thesis 3.4 dead zone motivation)"
    )
    adc: ADC = field(default_factory=ADC)

    def __post_init__(self) -> None:
        require_positive("Potentiometer", travel=self.travel)
        require_nonnegative("Potentiometer", noise_sigma=self.noise_sigma)
        if (
            not (math.isfinite(self.v_min) and math.isfinite(self.v_max))
            or self.v_min == self.v_max
        ):
            raise ParameterError(
                f"Potentiometer: need finite v_min != v_max, got {self.v_min!r}, {self.v_max!r}"
            )

    @property
    def gain(self) -> float:
        """Sensitivity ``(v_max − v_min)/travel`` [V/rad]."""
        return (self.v_max - self.v_min) / self.travel

    def voltage(self, theta: Any, noise: Any = 0.0) -> Any:
        """Analogue output [V] at shaft angle theta [rad] with additive noise [V]."""
        return self.v_min + (theta - self.theta_min) * self.gain + noise

    def angle_from_voltage(self, v: Any) -> Any:
        """Inverse map: angle [rad] for a voltage v [V]."""
        return self.theta_min + (v - self.v_min) / self.gain

    def measure(self, theta: Any, noise: Any = 0.0, quantise: bool = True) -> Any:
        """Measured angle [rad] for true angle theta [rad] and voltage noise [V].

        quantise: pass the voltage through the ADC (exact); False gives the smooth model
        """
        v = self.voltage(theta, noise)
        if quantise:
            v = self.adc.quantise(v)
        return self.angle_from_voltage(v)

    def noise(self, n: int, seed: int | np.random.Generator = 0) -> NDArray[np.float64]:
        """Seeded voltage-noise sequence of length n [V]."""
        return gaussian_noise(self.noise_sigma, n, seed)


@dataclass(frozen=True)
class Tachogenerator:
    """DC tachogenerator (Servo-Tek SB-740B-1) read by an ADC.

    gain: output constant K_tach [V s/rad] (20.8 V per 1000 rpm)
    noise_sigma: standard deviation of the voltage noise [V]
    adc: the converter that reads it
    """

    gain: float = sourced(
        v_per_krpm2vs(20.8), "V s/rad", "thesis 3.6 / appendix VII (SB-740B-1: 20.8 V/krpm)"
    )
    noise_sigma: float = sourced(
        0.05, "V", "assumption: thesis 3.6 fig. 3.6.2 shows a visibly noisy tach signal"
    )
    adc: ADC = field(default_factory=ADC)

    def __post_init__(self) -> None:
        require_positive("Tachogenerator", gain=self.gain)
        require_nonnegative("Tachogenerator", noise_sigma=self.noise_sigma)

    def voltage(self, omega: Any, noise: Any = 0.0) -> Any:
        """Output [V] at speed omega [rad/s] with additive noise [V]."""
        return self.gain * omega + noise

    def speed_from_voltage(self, v: Any) -> Any:
        """Speed [rad/s] for a voltage v [V]."""
        return v / self.gain

    def measure(self, omega: Any, noise: Any = 0.0, quantise: bool = True) -> Any:
        """Measured speed [rad/s] for true speed omega [rad/s] and voltage noise [V].

        quantise: pass the voltage through the ADC (exact); False gives the smooth model
        """
        v = self.voltage(omega, noise)
        if quantise:
            v = self.adc.quantise(v)
        return self.speed_from_voltage(v)

    def noise(self, n: int, seed: int | np.random.Generator = 0) -> NDArray[np.float64]:
        """Seeded voltage-noise sequence of length n [V]."""
        return gaussian_noise(self.noise_sigma, n, seed)


@dataclass(frozen=True)
class IncrementalEncoder:
    """Incremental optical encoder (thesis 5.3 and conclusions: a future option).

    lines: lines (cycles) per revolution [1], integer ≥ 1
    quadrature: count all four edges of the A/B channels (×4)
    """

    lines: int = sourced(500, "1", "assumption: typical Pittman encoder option, 500 CPR")
    quadrature: bool = sourced(True, "1", "assumption: ×4 quadrature decoding")

    def __post_init__(self) -> None:
        if isinstance(self.lines, bool) or int(self.lines) != self.lines or self.lines < 1:
            raise ParameterError(
                f"IncrementalEncoder: lines must be an integer >= 1, got {self.lines!r}"
            )

    @property
    def counts_per_rev(self) -> int:
        """Counts per revolution ``N·(4 if quadrature else 1)`` [1]."""
        return int(self.lines) * (4 if self.quadrature else 1)

    @property
    def resolution(self) -> float:
        """Angle per count ``2π/N_c`` [rad]."""
        return 2.0 * math.pi / self.counts_per_rev

    def count(self, theta: Any) -> Any:
        """Counter value (as float) at angle theta [rad] → [1] (zero at theta = 0)."""
        x = theta / self.resolution
        return ops(x).floor(x)

    def measure(self, theta: Any, quantise: bool = True) -> Any:
        """Measured angle [rad] for true angle theta [rad]; quantise=False is the identity."""
        if not quantise:
            return theta
        return self.resolution * self.count(theta)
