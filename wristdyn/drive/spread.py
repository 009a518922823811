"""Motor-to-motor spread: "identical" motors that are not.

The thesis measured its two GM14602D261 motors (thesis 3.3, figs. 3.3.6-3.3.7): over
0-10 V their current differs by 0.0296 A on average (0.05 A max) and their output speed by
3.8 rpm on average (8 rpm max). Two ways to make such motors from a nominal one:

* :func:`random_spread` — N motors with seeded, independent relative deviations per
  parameter (truncated Gaussian), for Monte-Carlo studies;
* :func:`calibrated_pair` — two motors with deterministic, opposite offsets ±δ/2 of the
  motor constant K (Kt and Ke together: the magnet flux) and of the Coulomb friction T_c,
  solved so that their mean no-load current and output-speed differences over the voltage
  grid equal the measured ones. (No-load speed depends on Ke almost alone, the current on
  T_c/Kt: two measurements, two parameters.)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import fsolve

from wristdyn import units
from wristdyn.drive.gearmotor import GearMotor
from wristdyn.drive.motor import DCMotor
from wristdyn.exceptions import ConvergenceError, ParameterError, UnknownNameError
from wristdyn.params import NamedVector

#: parameters a spread may act on; "K" scales Kt and Ke together
SPREAD_PARAMETERS = ("K", "Kt", "Ke", "R", "L", "J_rotor", "coulomb", "viscous")

#: measured mean current difference of the two rig-1 motors over 0-10 V [A] (thesis 3.3)
THESIS_CURRENT_DIFFERENCE = 0.0296
#: measured mean output-speed difference over 0-10 V [rad/s] (thesis 3.3: 3.8 rpm)
THESIS_SPEED_DIFFERENCE = units.rpm2rads(3.8)
#: voltage grid of the comparison [V] (assumption: the sampling of figs. 3.3.6-3.3.7 is
#: not printed; 1 V steps over the 0-10 V range the thesis states)
THESIS_VOLTAGES: NDArray[np.float64] = np.arange(0.0, 10.5, 1.0)


def scaled_motor(
    motor: DCMotor, factors: Mapping[str, float], name: str | None = None, source: str = ""
) -> DCMotor:
    """A copy of ``motor`` with parameters multiplied by the given factors.

    motor: nominal motor
    factors: parameter name -> factor [1]; names from :data:`SPREAD_PARAMETERS` ("K"
        multiplies Kt and Ke together)
    name: name of the new motor (default: the nominal one with "(scaled)")
    source: provenance string stored in the new motor
    Returns a plain :class:`DCMotor` (its fields no longer carry the catalogue citations).
    """
    values: dict[str, float] = {}
    for key, factor in factors.items():
        if key not in SPREAD_PARAMETERS:
            raise UnknownNameError(
                f"scaled_motor: unknown parameter {key!r}; valid: {', '.join(SPREAD_PARAMETERS)}"
            )
        targets = ("Kt", "Ke") if key == "K" else (key,)
        for t in targets:
            values[t] = values.get(t, getattr(motor, t)) * float(factor)
    return motor.plain_copy(
        **values,
        name=name if name is not None else f"{motor.name} (scaled)",
        source=source or f"{motor.name} scaled by {dict(factors)}",
    )


def random_spread(
    motor: DCMotor, n: int, sigma: Mapping[str, float], seed: int
) -> tuple[DCMotor, ...]:
    """``n`` motors with independent random relative deviations from ``motor``.

    motor: nominal motor
    n: number of motors, >= 1
    sigma: parameter name -> relative standard deviation σ [1], 0 <= σ < 1/3
        (names from :data:`SPREAD_PARAMETERS`)
    seed: seed of ``np.random.default_rng``
    Each parameter p becomes p (1 + σ z), z standard normal truncated to |z| <= 3 (so the
    factor stays positive). Returns the motors, named ``"<nominal> #k"``.
    """
    if n < 1:
        raise ParameterError(f"random_spread: n must be >= 1, got {n!r}")
    for key, s in sigma.items():
        if key not in SPREAD_PARAMETERS:
            raise UnknownNameError(
                f"random_spread: unknown parameter {key!r}; valid: {', '.join(SPREAD_PARAMETERS)}"
            )
        if not (np.isfinite(s) and 0.0 <= s < 1.0 / 3.0):
            raise ParameterError(f"random_spread: sigma[{key!r}] must be in [0, 1/3), got {s!r}")
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        factors = {}
        for key in sigma:  # the order of ``sigma`` fixes the draws
            z = rng.standard_normal()
            while abs(z) > 3.0:
                z = rng.standard_normal()
            factors[key] = 1.0 + sigma[key] * z
        out.append(
            scaled_motor(
                motor,
                factors,
                name=f"{motor.name} #{k + 1}",
                source=f"random spread of {motor.name}: seed {seed}, sigma {dict(sigma)}, "
                f"factors { {key: round(v, 6) for key, v in factors.items()} }",
            )
        )
    return tuple(out)


def mean_differences(
    a: GearMotor, b: GearMotor, voltages: ArrayLike = THESIS_VOLTAGES
) -> tuple[float, float]:
    """Mean |difference| of the no-load current [A] and output speed [rad/s] of two drives.

    a, b: the two gearmotors
    voltages: applied voltages [V] at which the steady no-load states are compared
    Returns ``(mean |i_a - i_b| [A], mean |ω_a - ω_b| [rad/s])`` over the grid.
    """
    u = np.asarray(voltages, dtype=float)
    di = np.abs(a.no_load_current(u) - b.no_load_current(u))
    dw = np.abs(a.no_load_speed(u) - b.no_load_speed(u))
    return float(np.mean(di)), float(np.mean(dw))


@dataclass(frozen=True)
class CalibratedPair:
    """Two gearmotors offset from a nominal one, and the offsets.

    motors: (motor 1, motor 2); motor 1 has K (1 + δ_K/2), T_c (1 + δ_c/2), motor 2 the
        opposite signs
    offsets: ``NamedVector`` with ``delta_K`` and ``delta_coulomb`` [1]
    current_difference: target mean no-load current difference [A]
    speed_difference: target mean no-load output-speed difference [rad/s]
    voltages: the voltage grid [V]
    """

    motors: tuple[GearMotor, GearMotor]
    offsets: NamedVector
    current_difference: float
    speed_difference: float
    voltages: tuple[float, ...]


def _pair(nominal: GearMotor, d_k: float, d_c: float) -> tuple[GearMotor, GearMotor]:
    out = []
    for k, sgn in ((1, 1.0), (2, -1.0)):
        m = scaled_motor(
            nominal.motor,
            {"K": 1.0 + sgn * d_k / 2.0, "coulomb": 1.0 + sgn * d_c / 2.0},
            name=f"{nominal.motor.name} #{k}",
            source=f"calibrated spread of {nominal.motor.name}: delta_K {d_k:+.6g}, "
            f"delta_coulomb {d_c:+.6g} (motor {k}: {'+' if sgn > 0 else '-'}delta/2; thesis 3.3)",
        )
        out.append(GearMotor(motor=m, gearbox=nominal.gearbox, voltage_limit=nominal.voltage_limit))
    return out[0], out[1]


def calibrated_pair(
    nominal: GearMotor,
    current_difference: float = THESIS_CURRENT_DIFFERENCE,
    speed_difference: float = THESIS_SPEED_DIFFERENCE,
    voltages: Sequence[float] | NDArray[np.float64] = THESIS_VOLTAGES,
) -> CalibratedPair:
    """Two motors whose mean no-load differences match the measured ones.

    nominal: the nominal gearmotor
    current_difference: mean |Δi| over the grid [A] (default 0.0296 A, thesis 3.3)
    speed_difference: mean |Δω| at the output over the grid [rad/s] (default 3.8 rpm)
    voltages: grid of applied voltages [V] (default 0, 1, ..., 10 V)
    Solves for δ_K > 0 and δ_c in (-2, 2) with :func:`scipy.optimize.fsolve`; raises
    ConvergenceError if the targets cannot be met.
    """
    u = np.asarray(voltages, dtype=float)
    for name, v in (("current_difference", current_difference),
                    ("speed_difference", speed_difference)):  # fmt: skip
        if not (np.isfinite(v) and v > 0):
            raise ParameterError(f"calibrated_pair: {name} must be positive, got {v!r}")
    target = np.array([current_difference, speed_difference])

    def residual(x: NDArray[np.float64]) -> NDArray[np.float64]:
        a, b = _pair(nominal, float(x[0]), float(x[1]))
        return np.asarray(mean_differences(a, b, u)) / target - 1.0

    # first guess: the speed difference alone fixes δ_K (ω_nl ∝ 1/K)
    mean_speed = float(np.mean(np.abs(nominal.no_load_speed(u))))
    x0 = np.array([speed_difference / max(mean_speed, 1e-12), 0.0])
    sol, _info, ier, msg = fsolve(residual, x0, full_output=True, xtol=1e-13)
    res = residual(sol)
    if ier != 1 or not np.all(np.abs(res) < 1e-9) or not (0 < sol[0] < 2 and abs(sol[1]) < 2):
        raise ConvergenceError(
            f"calibrated_pair: no offsets match current {current_difference!r} A and speed "
            f"{speed_difference!r} rad/s (fsolve: {msg.strip()}; x = {sol}, residual = {res})"
        )
    d_k, d_c = float(sol[0]), float(sol[1])
    return CalibratedPair(
        motors=_pair(nominal, d_k, d_c),
        offsets=NamedVector(["delta_K", "delta_coulomb"], [d_k, d_c], ["1", "1"]),
        current_difference=float(current_difference),
        speed_difference=float(speed_difference),
        voltages=tuple(float(v) for v in u),
    )
