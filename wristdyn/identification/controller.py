"""The known controller a closed-loop trace was recorded under: cascaded PID loops.

Per position coordinate (joint), sampled at Ts, from the reference r and the measured
position y::

    y_f[k] = Σ_i h_i·y[k−i]                        FIR prefilter (taps h, default (1,))
    v̂[k]   = (y_f[k] − y_f[k−1])/Ts                backward difference
    v_ref  = PID_pos(r − y)          (position loop; absent: r is a velocity reference)
    c      = PID_vel(v_ref − v̂)      (velocity loop; absent: c = v_ref)
    c_sat  = min(max(c, u_min), u_max)             command saturation [command unit]; the
                                                   last PID clamps its integral against it
    force  = drive_gain·c_sat                       [N m, N, or V for a rig plant]

Each PID is in parallel form with any gain zero, discretised by backward Euler::

    I[k] = I[k−1] + ki·Ts·e[k]                    (not integrated while the output is
                                                   clamped and e pushes further: clamping)
    D[k] = (tf·D[k−1] + kd·(e[k] − e[k−1]))/(tf + Ts)
    out  = clip(kp·e[k] + I[k] + D[k], out_min, out_max)

State per joint: ``[I_pos, D_pos, e_pos_prev, I_vel, D_vel, e_vel_prev, y[k−1] … y[k−L],
]`` with L = len(taps) (y_f[k−1] is recomputed from the history).

Specifications load from TOML (:func:`controller_from_toml`)::

    ts = 0.001            # [s]
    u_min = -10.0         # command limits [command unit]
    u_max = 10.0
    drive_gain = 0.05     # [force unit / command unit]
    fir_taps = [0.25, 0.25, 0.25, 0.25]
    [position]            # kp [1/s], ki [1/s²], kd [1] (velocity reference per error)
    kp = 20.0
    [velocity]            # kp, ki, kd [command/(rad/s)], tf [s]; or kp, ti, td (ISA)
    kp = 1.0
    ki = 20.0
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import SpecError
from wristdyn.params import require_nonnegative, require_positive

FloatArray = NDArray[np.floating[Any]]


@dataclass(frozen=True)
class PIDGains:
    """A parallel-form PID (module doc); any gain may be zero.

    kp: proportional gain [out/in]
    ki: integral gain [out/(in s)]
    kd: derivative gain [out s/in]
    tf: derivative filter time constant [s], ≥ 0 (0: plain backward difference)
    out_min, out_max: output limits [out] (±inf: none)
    """

    kp: float = 0.0
    ki: float = 0.0
    kd: float = 0.0
    tf: float = 0.0
    out_min: float = -math.inf
    out_max: float = math.inf

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            if not math.isfinite(getattr(self, name)):
                raise SpecError(f"PIDGains: {name} must be finite, got {getattr(self, name)!r}")
        require_nonnegative("PIDGains", tf=self.tf)
        if not self.out_min < self.out_max:
            raise SpecError(
                f"PIDGains: need out_min < out_max, got {self.out_min!r}, {self.out_max!r}"
            )

    @classmethod
    def from_mapping(cls, d: Mapping[str, Any], where: str) -> PIDGains:
        """From ``{kp, ki, kd, tf, out_min, out_max}`` or ISA ``{kp, ti, td}`` [SI].

        where: the table name, for messages
        """
        known = {"kp", "ki", "kd", "tf", "ti", "td", "n", "out_min", "out_max"}
        extra = sorted(set(d) - known)
        if extra:
            raise SpecError(f"controller [{where}]: unknown key(s) {extra}; known: {sorted(known)}")
        try:
            vals = {k: float(v) for k, v in d.items()}
        except (TypeError, ValueError) as exc:
            raise SpecError(f"controller [{where}]: every value must be a number ({exc})") from None
        kp = vals.get("kp", 0.0)
        ki, kd = vals.get("ki", 0.0), vals.get("kd", 0.0)
        if "ti" in vals:
            if "ki" in vals:
                raise SpecError(f"controller [{where}]: give ki or ti, not both")
            ki = 0.0 if math.isinf(vals["ti"]) else kp / vals["ti"]
        if "td" in vals:
            if "kd" in vals:
                raise SpecError(f"controller [{where}]: give kd or td, not both")
            kd = kp * vals["td"]
        tf = vals.get("tf", 0.0)
        if "n" in vals and "tf" not in vals and kp > 0 and kd > 0:
            tf = kd / kp / vals["n"]
        return cls(
            kp,
            ki,
            kd,
            tf,
            vals.get("out_min", -math.inf),
            vals.get("out_max", math.inf),
        )

    @property
    def is_zero(self) -> bool:
        """True if every gain is zero."""
        return self.kp == 0 and self.ki == 0 and self.kd == 0

    def step(
        self,
        state: Sequence[Any],
        e: Any,
        ts: float,
        limits: tuple[float, float] = (-math.inf, math.inf),
    ) -> tuple[list[Any], Any]:
        """One sample: state ``[I, D, e_prev]``, error e [in] → (new state, output [out]).

        limits: further output limits (the command saturation of the loop) [out]; the
            output is clipped to the tighter of these and (out_min, out_max), with clamping
            anti-windup against them
        """
        lo = max(self.out_min, limits[0])
        hi = min(self.out_max, limits[1])
        i_prev, d_prev, e_prev = state
        di = self.ki * ts * e
        d = (self.tf * d_prev + self.kd * (e - e_prev)) / (self.tf + ts)
        v = self.kp * e + i_prev + di + d
        i_new = i_prev + di
        if math.isfinite(hi) or math.isfinite(lo):
            pushing = ca.logic_or(ca.logic_and(v > hi, di > 0), ca.logic_and(v < lo, di < 0))
            i_new = ca.if_else(pushing, i_prev, i_new)
            v = self.kp * e + i_new + d
            v = ca.fmin(ca.fmax(v, lo), hi)
        return [i_new, d, e], v

    def to_dict(self) -> dict[str, float]:
        """The gains as a plain dict (JSON)."""
        return {
            "kp": self.kp,
            "ki": self.ki,
            "kd": self.kd,
            "tf": self.tf,
            "out_min": self.out_min,
            "out_max": self.out_max,
        }


@dataclass(frozen=True)
class CascadeController:
    """Position PID → velocity PID on a FIR + backward-difference speed estimate →
    saturation → drive gain (module doc). One instance is applied to every joint.

    ts: sample time [s], > 0
    position: outer loop gains [velocity per position error] or None (no outer loop: the
        reference is a velocity reference)
    velocity: inner loop gains [command per velocity error] or None (the outer loop output
        is the command)
    fir_taps: FIR prefilter taps on the measured position before differencing [1]; their
        sum should be 1 (unit DC gain)
    u_min, u_max: command saturation [command unit]
    drive_gain: force (torque, or voltage for a rig) per command unit [force/command]
    """

    ts: float = 1e-3
    position: PIDGains | None = field(default_factory=lambda: PIDGains(kp=20.0))
    velocity: PIDGains | None = field(default_factory=lambda: PIDGains(kp=1.0, ki=20.0))
    fir_taps: tuple[float, ...] = (1.0,)
    u_min: float = -math.inf
    u_max: float = math.inf
    drive_gain: float = 1.0

    def __post_init__(self) -> None:
        require_positive("CascadeController", ts=self.ts)
        if self.position is None and self.velocity is None:
            raise SpecError("CascadeController: need a position loop, a velocity loop or both")
        taps = tuple(float(t) for t in self.fir_taps)
        if not taps or not all(math.isfinite(t) for t in taps):
            raise SpecError(f"CascadeController: fir_taps must be finite numbers, got {taps!r}")
        object.__setattr__(self, "fir_taps", taps)
        if not self.u_min < self.u_max:
            raise SpecError(
                f"CascadeController: need u_min < u_max, got {self.u_min!r}, {self.u_max!r}"
            )
        if not math.isfinite(self.drive_gain) or self.drive_gain == 0:
            raise SpecError(
                f"CascadeController: drive_gain must be finite and non-zero, got "
                f"{self.drive_gain!r}"
            )

    @property
    def n_states(self) -> int:
        """States per joint: 3 per PID and len(fir_taps) position history."""
        return 6 + len(self.fir_taps)

    @property
    def reference_is_velocity(self) -> bool:
        """True without a position loop: the reference is a velocity [rad/s or m/s]."""
        return self.position is None

    def init_state(self, r0: float, y0: float) -> FloatArray:
        """At rest: history filled with y0 [position unit], integrators zero, previous
        errors set so the first derivative term is zero.

        r0: first reference [position or velocity unit]; y0: first measurement
        """
        e_pos = 0.0 if self.position is None else r0 - y0
        v_ref0 = r0 if self.position is None else 0.0
        state = [0.0, 0.0, e_pos, 0.0, 0.0, v_ref0]
        return np.array(state + [y0] * len(self.fir_taps), dtype=float)

    def step(self, xc: Any, r: Any, y: Any) -> tuple[Any, Any]:
        """One sample for one joint: (state, reference, measured position) → (state⁺,
        force [force unit]). Works on CasADi SX/MX (and DM)."""
        taps = self.fir_taps
        hist = [xc[6 + i] for i in range(len(taps))]  # y[k-1], ..., y[k-L]
        yf = taps[0] * y + sum((taps[i] * hist[i - 1] for i in range(1, len(taps))), 0.0)
        yf_prev = sum((taps[i] * hist[i] for i in range(len(taps))), 0.0)
        v_hat = (yf - yf_prev) / self.ts
        sat = (self.u_min, self.u_max)
        if self.position is not None:
            pos_lim = sat if self.velocity is None else (-math.inf, math.inf)
            s_pos, v_ref = self.position.step([xc[0], xc[1], xc[2]], r - y, self.ts, pos_lim)
        else:
            s_pos, v_ref = [xc[0], xc[1], xc[2]], r
        if self.velocity is not None:
            s_vel, c = self.velocity.step([xc[3], xc[4], xc[5]], v_ref - v_hat, self.ts, sat)
        else:
            s_vel, c = [xc[3], xc[4], xc[5]], v_ref
        c = ca.fmin(ca.fmax(c, self.u_min), self.u_max)
        new_hist = [y, *hist[:-1]]
        return ca.vertcat(*s_pos, *s_vel, *new_hist), self.drive_gain * c

    def to_dict(self) -> dict[str, Any]:
        """Plain-dict form (JSON, TOML-like)."""
        return {
            "ts": self.ts,
            "position": None if self.position is None else self.position.to_dict(),
            "velocity": None if self.velocity is None else self.velocity.to_dict(),
            "fir_taps": list(self.fir_taps),
            "u_min": self.u_min,
            "u_max": self.u_max,
            "drive_gain": self.drive_gain,
        }


def controller_from_mapping(d: Mapping[str, Any], where: str = "controller") -> CascadeController:
    """A :class:`CascadeController` from a mapping with the TOML layout (module doc).

    d: ``ts`` [s], ``u_min``/``u_max`` (or ``u_limit`` for ±) [command], ``drive_gain``,
        ``fir_taps``, tables ``position`` and ``velocity`` (a missing table: no such loop)
    where: file name, for messages
    Raises :class:`SpecError` naming the key and the value.
    """
    known = {"ts", "u_min", "u_max", "u_limit", "drive_gain", "fir_taps", "position", "velocity"}
    extra = sorted(set(d) - known)
    if extra:
        raise SpecError(f"{where}: unknown key(s) {extra}; known: {sorted(known)}")

    def num(key: str, default: float) -> float:
        try:
            return float(d.get(key, default))
        except (TypeError, ValueError):
            raise SpecError(f"{where}: {key} must be a number, got {d[key]!r}") from None

    lim = num("u_limit", math.inf)
    u_min = num("u_min", -lim)
    u_max = num("u_max", lim)
    taps = d.get("fir_taps", [1.0])
    if not isinstance(taps, list | tuple) or not taps:
        raise SpecError(f"{where}: fir_taps must be a non-empty list of numbers, got {taps!r}")
    try:
        taps_t = tuple(float(t) for t in taps)
    except (TypeError, ValueError):
        raise SpecError(f"{where}: fir_taps must be numbers, got {taps!r}") from None

    def table(key: str) -> PIDGains | None:
        t = d.get(key)
        if t is None:
            return None
        if not isinstance(t, Mapping):
            raise SpecError(f"{where}: [{key}] must be a table of gains, got {t!r}")
        g = PIDGains.from_mapping(t, key)
        return None if g.is_zero else g

    return CascadeController(
        ts=num("ts", 1e-3),
        position=table("position"),
        velocity=table("velocity"),
        fir_taps=taps_t,
        u_min=u_min,
        u_max=u_max,
        drive_gain=num("drive_gain", 1.0),
    )


def controller_from_toml(path: str | Path) -> CascadeController:
    """Read a :class:`CascadeController` from a TOML file (layout: module doc).

    Raises :class:`SpecError` for a missing or malformed file.
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SpecError(f"cannot read controller file {p}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"controller file {p} is not valid TOML: {exc}") from None
    return controller_from_mapping(data, str(p))
