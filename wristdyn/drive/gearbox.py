"""A speed-reducing gearbox with a power-flow-dependent efficiency.

Kinematics: ``ω_r = N ω_out`` (N > 0; the direction reversal of some gear trains, e.g.
the CCW 19.7:1 Pittman box, is a sign convention of the rig and is not modelled here).

Loss law (a Coulomb-like loss torque at the output that always dissipates). With
``τ_in`` the torque the rotor delivers to the gearbox input and ``s = sgn(ω_out)`` (or
its smooth form ``tanh(ω_out/eps)``), let ``a = s τ_in`` be the input torque along the
motion. Then::

    τ_loss = N s [ (1 - η) max(a, 0) + (1/η_b - 1) max(-a, 0) ]      [N m at the output]
    τ_out  = N τ_in - τ_loss

* driving (``a > 0``, power flows motor → load): ``τ_out = η N τ_in``, so the load
  receives ``η`` of the input power;
* back-driven (``a < 0``, the load turns the gearbox against the motor torque):
  ``τ_out = N τ_in / η_b``, i.e. the motor receives ``η_b`` of the power the load injects;
* at rest with the exact sign (``ω_out = 0``) there is no loss, ``τ_out = N τ_in``
  (self-locking / stiction of the gear train is not modelled).

The loss power ``τ_loss ω_out = N (s ω_out) [(1 - η) a⁺ + (1/η_b - 1) a⁻] >= 0`` for the
exact and the smooth sign alike, and ``τ_in ω_r = τ_out ω_out + τ_loss ω_out`` holds
identically, so an exact power balance can be written. ``τ_loss`` is continuous in
``τ_in``; its only jump is the sign of the speed, as for Coulomb friction.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from wristdyn.drive.motor import DEFAULT_EPS, arg, coulomb_sign
from wristdyn.exceptions import ParameterError
from wristdyn.params import require_positive
from wristdyn.symbolic import Value, ops


def _require_efficiency(owner: str, name: str, value: float) -> None:
    require_positive(owner, **{name: value})
    if value > 1.0:
        raise ParameterError(f"{owner}: {name} must be in (0, 1], got {value!r}")


@dataclass(frozen=True)
class Gearbox:
    """Gear reduction N with efficiency η (see the module docstring for the loss law).

    ratio: reduction N = ω_r/ω_out [1], > 0
    efficiency: forward efficiency η in (0, 1] [1] (power to the load / power from motor)
    backdrive_efficiency: η_b in (0, 1] [1] when the load drives the motor; None: = η
    name: label, e.g. ``"Pittman 65.5:1"``
    source: free-text provenance of an instance built by hand
    """

    ratio: float = arg("1")
    efficiency: float = arg("1")
    backdrive_efficiency: float | None = field(
        default=None, metadata={"unit": "1", "source": "None: same as efficiency"}
    )
    name: str = field(default="gearbox", metadata={"unit": "1", "source": "label"})
    source: str = field(default="given by the caller", metadata={"unit": "1", "source": "label"})

    def __post_init__(self) -> None:
        owner = f"Gearbox {self.name!r}"
        require_positive(owner, ratio=self.ratio)
        _require_efficiency(owner, "efficiency", self.efficiency)
        if self.backdrive_efficiency is not None:
            _require_efficiency(owner, "backdrive_efficiency", self.backdrive_efficiency)

    @property
    def eta_back(self) -> float:
        """Back-drive efficiency η_b [1] (the forward one unless given)."""
        return self.efficiency if self.backdrive_efficiency is None else self.backdrive_efficiency

    def loss_torque(
        self, tau_in: Value, omega_out: Value, smooth: bool = False, eps: float = DEFAULT_EPS
    ) -> Value:
        """Loss torque τ_loss at the output [N m] (module docstring law).

        tau_in: torque delivered by the rotor to the gearbox input [N m]
        omega_out: output speed [rad/s]
        smooth: exact sgn(ω_out) (False) or tanh(ω_out/eps) (True)
        eps: smoothing speed at the output [rad/s]
        """
        s = coulomb_sign(omega_out, smooth, eps)
        return self.loss_torque_from_sign(tau_in, s)

    def loss_torque_from_sign(self, tau_in: Value, s: Value) -> Value:
        """τ_loss [N m] for a given direction factor ``s`` in [-1, 1] of the output speed."""
        o = ops(tau_in, s)
        a = s * tau_in
        forward = (1.0 - self.efficiency) * o.fmax(a, 0.0)
        backward = (1.0 / self.eta_back - 1.0) * o.fmax(-a, 0.0)
        return self.ratio * s * (forward + backward)

    def output_torque(
        self, tau_in: Value, omega_out: Value, smooth: bool = False, eps: float = DEFAULT_EPS
    ) -> Value:
        """Output torque ``N τ_in - τ_loss`` [N m].

        tau_in: input torque [N m]; omega_out: output speed [rad/s];
        smooth, eps: as in :meth:`loss_torque` [rad/s].
        """
        return self.ratio * tau_in - self.loss_torque(tau_in, omega_out, smooth, eps)
