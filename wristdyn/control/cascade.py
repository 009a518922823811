"""Cascade position/velocity controller of the 1-DOF tendon rig (thesis 3.4-3.6).

Signal flow per sample (thesis figs. 3.4.3-3.4.6)::

    e_θ   = dz(θ_ref − θ_meas)                     dead zone ±0.25°
    v_pos = sat(PID_θ(e_θ), ±10 V)                 position PID, ±10 V saturation
    for each motor j (antagonistic pair):
        ω_ref,j  = s_j · v_pos                     command scaling (sign per motor)
        ω_f,j    = Butterworth(ω_meas,j)           5th-order, Fc 50 Hz, Fs 1 kHz (tach)
        u_j      = PID_ω,j(ω_ref,j, ω_f,j)         velocity PID, limited ±10 V

The position PID acts on the dead-zoned error (reference input ``e_θ``, measurement 0),
so its derivative is on that error. The thesis does not state how the position-loop
output is scaled into a speed reference; ``ref_scale`` makes that an explicit,
documented choice.

State layout: ``[pid_θ (4) | filter_0 (2·sections), pid_ω,0 (4) | filter_1, pid_ω,1 | …]``.
``step(x, θ_ref, θ_meas, ω_meas)`` with ``ω_meas`` one entry per motor [rad/s] returns
``(x⁺, u)`` with u one voltage per motor [V].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wristdyn.control.base import StepMap
from wristdyn.control.butterworth import ButterworthLowpass
from wristdyn.control.nonlinear import DeadZone, Saturation
from wristdyn.control.pid import PID
from wristdyn.exceptions import ParameterError
from wristdyn.symbolic import entries, vertcat


def _thesis_position_pid() -> PID:
    return PID(kp=0.02, ti=0.032, td=0.008, ts=1e-3)


def _thesis_velocity_pid() -> PID:
    return PID(kp=0.0278, ti=0.019, td=0.0047, n=10.0, ts=1e-3, u_min=-10.0, u_max=10.0)


@dataclass(frozen=True)
class CascadeController(StepMap):
    """Dead zone → position PID → saturation → per-motor velocity PID on filtered tach.

    position: outer PID [V/rad] (default thesis 3.7 final gains Kp .02, Ti .032, Td .008;
        the thesis's units for these gains are not stated)
    velocity: one inner PID per motor [V s/rad] (default: ZN from the sampled critical
        gain of the recomputed thesis-3.5 loop, see :mod:`wristdyn.control.reference_values`)
    ref_scale: speed reference per volt of position-loop output, one per motor [rad/(V s)]
        (assumption: ±1, opposite signs for the antagonistic pair)
    dead_zone: error dead zone (thesis 3.4: ±0.25°)
    saturation: limit on the position-loop output (thesis 3.4: ±10 V)
    tach_filter: low-pass on each tach signal (thesis 3.6)
    """

    position: PID = field(default_factory=_thesis_position_pid)
    velocity: tuple[PID, ...] = field(default_factory=lambda: (_thesis_velocity_pid(),) * 2)
    ref_scale: tuple[float, ...] = (1.0, -1.0)
    dead_zone: DeadZone = field(default_factory=DeadZone)
    saturation: Saturation = field(default_factory=Saturation)
    tach_filter: ButterworthLowpass = field(default_factory=ButterworthLowpass)

    def __post_init__(self) -> None:
        if len(self.velocity) != len(self.ref_scale) or not self.velocity:
            raise ParameterError(
                f"CascadeController: need one velocity PID per ref_scale entry, got "
                f"{len(self.velocity)} PIDs and ref_scale={self.ref_scale!r}"
            )
        if not all(math.isfinite(s) for s in self.ref_scale):
            raise ParameterError(
                f"CascadeController: ref_scale must be finite, got {self.ref_scale!r}"
            )
        ts = self.position.ts
        for pid in self.velocity:
            if not math.isclose(pid.ts, ts):
                raise ParameterError(
                    f"CascadeController: velocity PID ts={pid.ts!r} differs from {ts!r}"
                )
        if not math.isclose(self.tach_filter.ts, ts):
            raise ParameterError(
                f"CascadeController: filter sample time {self.tach_filter.ts!r} differs from {ts!r}"
            )

    @property
    def n_motors(self) -> int:
        """Number of motors (inner loops)."""
        return len(self.velocity)

    @property
    def state_names(self) -> tuple[str, ...]:  # type: ignore[override]
        """Names of the concatenated states (see module docstring)."""
        names = [f"pos.{n}" for n in self.position.state_names]
        for j, pid in enumerate(self.velocity):
            names += [f"m{j}.filter.{n}" for n in self.tach_filter.state_names]
            names += [f"m{j}.pid.{n}" for n in pid.state_names]
        return tuple(names)

    def defaults(self) -> dict[str, Any]:
        """No overridable parameters at this level (override the parts instead)."""
        return {}

    def init_state(self, omega0: float = 0.0) -> NDArray[np.float64]:
        """Rest state; filters settled at the tach speed omega0 [rad/s]."""
        parts = [self.position.init_state()]
        for pid in self.velocity:
            parts += [self.tach_filter.init_state(omega0), pid.init_state(0.0, omega0)]
        return np.concatenate(parts)

    def step(self, x_c: Any, *inputs: Any, p: Any = None) -> tuple[Any, Any]:
        """One sample: ``inputs = (θ_ref [rad], θ_meas [rad], ω_meas [rad/s] per motor)``."""
        theta_ref, theta_meas, omega_meas = inputs
        nx = self.n_states
        x = entries(x_c, nx)
        om = entries(omega_meas, self.n_motors, what="omega_meas")
        n_p = self.position.n_states
        n_f = self.tach_filter.n_states
        e = self.dead_zone(theta_ref - theta_meas)
        xp, v = self.position.step(vertcat(*x[:n_p]), e, 0.0)
        v = self.saturation(v)
        nxt = [xp]
        us = []
        k = n_p
        for j, pid in enumerate(self.velocity):
            xf, w_f = self.tach_filter.step(vertcat(*x[k : k + n_f]), om[j])
            k += n_f
            xv, u = pid.step(vertcat(*x[k : k + pid.n_states]), self.ref_scale[j] * v, w_f)
            k += pid.n_states
            nxt += [xf, xv]
            us.append(u)
        return vertcat(*nxt), vertcat(*us)
