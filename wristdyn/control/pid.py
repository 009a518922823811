"""Discrete PID controller with derivative filter and anti-windup, as a step map.

Continuous law (ideal/ISA form, the thesis's ``Kp(1 + 1/(Ti s) + Td s)`` with a
first-order filter on the derivative, thesis 3.5 and 3.7)::

    U(s) = Kp·[ E(s) + E(s)/(Ti·s) + Td·s/(1 + Tf·s)·W(s) ],      E = R − Y

where ``W = E`` (derivative on error) or ``W = −Y`` (derivative on measurement: no
derivative kick on setpoint steps; identical to the error form when R is constant).
``Tf = Td/N`` (N the derivative-gain limit) or given directly; ``Tf = 0`` is the
unfiltered derivative. ``Ti = inf`` removes the integral action.

Discretisation at sample time Ts (``method``), term by term, which is the same as
substituting s in the whole transfer function:

* ``"backward"`` (backward Euler, ``s → (1 − z⁻¹)/Ts``)::

      I[k] = I[k−1] + Kp·Ts/Ti·e[k]
      D[k] = (Tf·D[k−1] + Kp·Td·(w[k] − w[k−1])) / (Tf + Ts)

* ``"tustin"`` (bilinear, ``s → (2/Ts)(1 − z⁻¹)/(1 + z⁻¹)``; needs Tf > 0 if Td > 0,
  otherwise the derivative has a pole at z = −1)::

      I[k] = I[k−1] + Kp·Ts/(2Ti)·(e[k] + e[k−1])
      D[k] = ((2Tf − Ts)·D[k−1] + 2Kp·Td·(w[k] − w[k−1])) / (2Tf + Ts)

then ``v = Kp·e[k] + I[k] + D[k]`` and ``u = sat(v, u_min, u_max)``.

Anti-windup against the output limit (``anti_windup``):

* ``"back_calculation"``: the stored integral is ``I[k] + (Ts/Tt)·(u − v)`` (tracking
  time Tt, default ``sqrt(Ti·Td)``, or ``Ti`` when Td = 0 — Åström & Hägglund);
  unsaturated (u = v) this is exactly the law above.
* ``"clamping"`` (conditional integration): the integral increment of this sample is
  dropped when the output is saturated and the increment pushes further into the limit.
* ``"none"``.

State layout ``x_c = [i, d, w_prev, e_prev]``: integral part I [output unit], filtered
derivative part D [output unit], previous derivative input w [input unit], previous error
[input unit].
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from wristdyn.control.base import StepMap
from wristdyn.exceptions import ParameterError
from wristdyn.params import require_nonnegative, require_positive
from wristdyn.symbolic import clip, entries, is_symbolic, ops, vertcat

PIDMethod = Literal["backward", "tustin"]
DerivativeOn = Literal["error", "measurement"]
AntiWindup = Literal["back_calculation", "clamping", "none"]

_METHODS = ("backward", "tustin")
_DERIV = ("error", "measurement")
_AW = ("back_calculation", "clamping", "none")


def _choice(owner: str, name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ParameterError(f"{owner}: {name} must be one of {choices}, got {value!r}")


@dataclass(frozen=True)
class PID(StepMap):
    """Sampled PID ``Kp(1 + 1/(Ti s) + Td s/(1 + Tf s))`` with output limit and anti-windup.

    kp: proportional gain Kp [output unit / input unit], ≥ 0
    ti: integral time Ti [s], > 0; ``math.inf`` for no integral action
    td: derivative time Td [s], ≥ 0
    n: derivative gain limit N [1], > 0 (``inf``: no filter); gives ``Tf = Td/N``
    tf: derivative filter time constant Tf [s], ≥ 0; overrides ``n`` when given
    ts: sample time Ts [s], > 0 (thesis 3.4: 1 kHz control)
    u_min, u_max: output limits [output unit] (±inf: unlimited)
    method: ``"backward"`` or ``"tustin"`` (see module docstring)
    derivative_on: ``"error"`` or ``"measurement"``
    anti_windup: ``"back_calculation"``, ``"clamping"`` or ``"none"``
    tt: back-calculation tracking time Tt [s], ≥ Ts; default ``sqrt(Ti·Td)`` (Ti if Td = 0)
    """

    kp: float
    ti: float = math.inf
    td: float = 0.0
    n: float = math.inf
    tf: float | None = None
    ts: float = 1e-3
    u_min: float = -math.inf
    u_max: float = math.inf
    method: PIDMethod = "backward"
    derivative_on: DerivativeOn = "error"
    anti_windup: AntiWindup = "back_calculation"
    tt: float | None = None

    state_names = ("i", "d", "w_prev", "e_prev")

    def __post_init__(self) -> None:
        owner = "PID"
        require_positive(owner, ts=self.ts)
        require_nonnegative(owner, kp=self.kp, td=self.td)
        if math.isnan(self.ti) or self.ti <= 0:
            raise ParameterError(f"{owner}: ti must be positive (inf allowed), got {self.ti!r}")
        if math.isnan(self.n) or self.n <= 0:
            raise ParameterError(f"{owner}: n must be positive (inf allowed), got {self.n!r}")
        if self.tf is not None:
            require_nonnegative(owner, tf=self.tf)
        if math.isnan(self.u_min) or math.isnan(self.u_max) or not self.u_min < self.u_max:
            raise ParameterError(
                f"{owner}: need u_min < u_max, got u_min={self.u_min!r}, u_max={self.u_max!r}"
            )
        _choice(owner, "method", self.method, _METHODS)
        _choice(owner, "derivative_on", self.derivative_on, _DERIV)
        _choice(owner, "anti_windup", self.anti_windup, _AW)
        if self.method == "tustin" and self.td > 0 and self.filter_time == 0:
            raise ParameterError(
                f"{owner}: method 'tustin' with td={self.td!r} needs a derivative filter "
                f"(tf > 0 or finite n), got tf={self.tf!r}, n={self.n!r}"
            )
        if self.tt is not None and (not math.isfinite(self.tt) or self.tt < self.ts):
            raise ParameterError(
                f"{owner}: tt must be finite and >= ts={self.ts!r} (else the back-calculation "
                f"loop oscillates), got {self.tt!r}"
            )

    @property
    def filter_time(self) -> float:
        """Derivative filter time constant Tf [s] (``tf``, else ``Td/N``, else 0)."""
        if self.tf is not None:
            return float(self.tf)
        return self.td / self.n if math.isfinite(self.n) else 0.0

    @property
    def tracking_time(self) -> float:
        """Back-calculation tracking time Tt [s] (inf when there is no integral action)."""
        if self.tt is not None:
            return float(self.tt)
        if not math.isfinite(self.ti):
            return math.inf
        tt = math.sqrt(self.ti * self.td) if self.td > 0 else self.ti
        return max(tt, self.ts)

    def defaults(self) -> dict[str, Any]:
        """Overridable parameters: kp [out/in], ti, td, tf, tt [s], u_min, u_max [out]."""
        return {
            "kp": self.kp,
            "ti": self.ti,
            "td": self.td,
            "tf": self.filter_time,
            "tt": self.tracking_time,
            "u_min": self.u_min,
            "u_max": self.u_max,
        }

    def init_state(self, r0: float = 0.0, y0: float = 0.0) -> NDArray[np.float64]:
        """Rest state for constant reference r0 and measurement y0 (no derivative kick).

        r0: reference [input unit]
        y0: measurement [input unit]
        """
        e0 = r0 - y0
        w0 = e0 if self.derivative_on == "error" else -y0
        return np.array([0.0, 0.0, w0, e0])

    def step(self, x_c: Any, *inputs: Any, p: Any = None) -> tuple[Any, Any]:
        """One sample of the PID.

        x_c: state ``[i, d, w_prev, e_prev]``
        inputs: ``(r, y)``: reference and measurement [input unit]
        p: optional parameter override (see :class:`~wristdyn.control.base.StepMap`)
        Returns ``(x_c_next, u)`` with u the limited output [output unit].
        """
        r, y = inputs
        q = self._params(p)
        kp, ti, td, tf, tt = q["kp"], q["ti"], q["td"], q["tf"], q["tt"]
        ts = self.ts
        i_prev, d_prev, w_prev, e_prev = entries(x_c, 4)
        e = r - y
        w = e if self.derivative_on == "error" else -y
        if self.method == "backward":
            di = kp * ts / ti * e
            d = (tf * d_prev + kp * td * (w - w_prev)) / (tf + ts)
        else:
            di = kp * ts / (2.0 * ti) * (e + e_prev)
            d = ((2.0 * tf - ts) * d_prev + 2.0 * kp * td * (w - w_prev)) / (2.0 * tf + ts)
        pe = kp * e
        i_new = i_prev + di
        v = pe + i_new + d
        if self.anti_windup == "clamping":
            hi = (v > q["u_max"]) * (di > 0)
            lo = (v < q["u_min"]) * (di < 0)
            held = hi + lo > 0
            i_new = ops(held, i_prev, i_new).where(held, i_prev, i_new)
            v = pe + i_new + d
        u = clip(v, q["u_min"], q["u_max"])
        if self.anti_windup == "back_calculation":
            no_integral = not is_symbolic(ti) and math.isinf(float(ti))
            kb = 0.0 if no_integral else ts / tt
            i_new = i_new + kb * (u - v)
        return vertcat(i_new, d, w, e), u

    def continuous_tf(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Continuous transfer function E → U of the unsaturated law (error form).

        ``C(s) = Kp[(Ti(Tf + Td))s² + (Ti + Tf)s + 1] / (Ti·s·(Tf·s + 1))`` (Ti finite), or
        ``Kp[(Tf + Td)s + 1]/(Tf·s + 1)`` (Ti = inf).
        Returns ``(num, den)`` coefficient arrays in descending powers of s [out/in].
        """
        kp, ti, td, tf = self.kp, self.ti, self.td, self.filter_time
        if math.isinf(ti):
            return kp * np.array([tf + td, 1.0]), np.array([tf, 1.0])
        return kp * np.array([ti * (tf + td), ti + tf, 1.0]), np.array([ti * tf, ti, 0.0])
