"""Closed-loop cross-coupling in simulation, as thesis 5.5 defines it.

One axis i is commanded (a step or a sinusoid), the others are commanded to stay at
zero, and the coupling of joint j is its motion per degree of joint i's motion [deg/deg]:

    c_ji = (max_t q_j − min_t q_j) / (max_t q_i − min_t q_i)           (range ratio)

over the run, ×100 for %. The residual ``c_ji,end = |q_j(T) − q_j(t_0)| / |q_i(T) − q_i(t_0)|``
is the part that stays once the motion has ended (steps). Both are taken from the command
on (t_0 = the settling time before it, :attr:`Experiment.settle`).

The loops are the rig's closed loops of :mod:`wristdyn.closed_loop` on the exact plant
(fixed-step RK4 through :class:`wristdyn.simulation.ClosedLoop`, compiled):

* ``"cascade"`` — joint position PID → motor speed references r_m⁻¹ R v_ref (the routing,
  idlers included, is compensated in the references) → per-motor velocity PID;
* ``"cascade_independent"`` — the same gains, but each joint's speed reference goes to
  its own pair only (R without its idler terms), i.e. independent joints as in thesis
  5.4 ("individual motors then receive their commands");
* ``"observer"`` — per-joint observer and state feedback (thesis 5.7), the pair voltage
  to the joint's own two motors (independent joints).

Inertial contribution: the same loops on a plant whose link dynamics are decoupled,
q̈_j = (τ_j − g_j(q)) / M_jj(q) (off-diagonal inertia and velocity products dropped,
:class:`LinkDynamicsPlant`); the difference of the two couplings is what the links'
inertia adds in closed loop. Slack enters through the plant parameters
``tendon.<t>.slack`` (a lost length b after pretensioning, see
:func:`wristdyn.coupling.transmission.lost_length_laws`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from wristdyn.closed_loop import cascade_controller, observer_controller, sensed_plant
from wristdyn.drivetrain import DriveTrain
from wristdyn.exceptions import ParameterError
from wristdyn.model import RigModel
from wristdyn.plant import Plant
from wristdyn.simulation import ClosedLoop, Controller, SimOptions
from wristdyn.tendon.coupling import CouplingMatrix

FloatArray = NDArray[np.float64]

#: closed-loop controllers compared (module docstring)
CONTROLLERS = ("cascade", "cascade_independent", "observer")
#: link-dynamics variants
INERTIA = ("full", "decoupled")
Signal = Literal["step", "sine", "hold"]


class LinkDynamicsPlant(Plant):
    """The plant with selectable link dynamics (for isolating inertial coupling).

    rig, drive, smooth, eps: as :class:`wristdyn.plant.Plant`
    inertia: ``"full"`` (M(q) v̇ + b(q, v) = τ) or ``"decoupled"``
        (v̇_j = (τ_j − g_j(q)) / M_jj(q): no off-diagonal inertia, no velocity products)
    gravity: keep g(q) (False drops it, for quasi-static backlash checks)
    """

    def __init__(
        self,
        rig: RigModel,
        drive: DriveTrain,
        smooth: bool = False,
        inertia: str = "full",
        gravity: bool = True,
        **kwargs: Any,
    ) -> None:
        if inertia not in INERTIA:
            raise ParameterError(
                f"LinkDynamicsPlant: inertia must be one of {INERTIA}, got {inertia!r}"
            )
        super().__init__(rig, drive, smooth=smooth, **kwargs)
        self.inertia = inertia
        self.gravity = gravity

    def _casadi_fd(self, q: Any, v: Any, tau: Any) -> Any:
        terms = self.rig.casadi
        if self.inertia == "full":
            if self.gravity:
                return super()._casadi_fd(q, v, tau)
            return ca.solve(terms.mass_matrix(q), tau - terms.bias(q, v) + terms.gravity(q))
        g = terms.gravity(q) if self.gravity else 0.0
        return (tau - g) / ca.diag(terms.mass_matrix(q))


def independent_drive(drive: DriveTrain) -> DriveTrain:
    """The drive train with every idler term of R removed (each tendon acts only on the
    joint it is anchored on): the model an independent-joint controller assumes."""
    cm = drive.coupling
    if cm.drives is None:
        raise ParameterError("independent_drive: the coupling matrix has no drives")
    R = np.zeros_like(cm.R)
    for t, d in enumerate(cm.drives):
        j = cm.joint_index(d)
        R[t, j] = cm.R[t, j]
    cm2 = CouplingMatrix(R, cm.joint_names, cm.tendon_names, cm.drives)
    return dataclasses.replace(drive, coupling=cm2)


def build_controller(plant: Plant, kind: str) -> Controller:
    """One of :data:`CONTROLLERS` for ``plant`` (module docstring)."""
    if kind == "cascade":
        return cascade_controller(plant)
    if kind == "cascade_independent":
        view = Plant(plant.rig, independent_drive(plant.drive), smooth=plant.smooth)
        ctl = cascade_controller(view)
        return dataclasses.replace(ctl, name="cascade_independent")
    if kind == "observer":
        return observer_controller(plant)
    raise ParameterError(f"unknown controller {kind!r}; choose from {CONTROLLERS}")


@dataclass(frozen=True)
class Experiment:
    """One closed-loop coupling run.

    moved: the commanded joint
    signal: ``"step"`` (q_ref,i = A from t = settle), ``"sine"`` (A sin ω (t − settle)) or
        ``"hold"`` (every reference zero: the baseline, e.g. a slack limit cycle)
    amplitude: A [rad]
    omega: ω of the sine [rad/s]
    slack: lost tendon length b on every tendon [m]
    settle: time with every reference at zero before the command [s] (the plant starts
        with the tendons at their home stretch; with slack the joints first settle, e.g.
        fall to a band edge under gravity); the measures use t ≥ settle only
    """

    moved: str
    signal: Signal
    amplitude: float
    omega: float = 0.0
    slack: float = 0.0
    settle: float = 0.0

    def reference(self, joint_names: Sequence[str], n_ticks: int, ts: float) -> FloatArray:
        """q_ref[k] [rad], shape (K, n): zero for every joint but ``moved``."""
        t = np.arange(n_ticks) * ts - self.settle
        on = t >= 0
        ref = np.zeros((n_ticks, len(joint_names)))
        j = list(joint_names).index(self.moved)
        if self.signal == "step":
            ref[on, j] = self.amplitude
        elif self.signal == "sine":
            ref[on, j] = self.amplitude * np.sin(self.omega * t[on])
        elif self.signal == "hold":
            pass
        else:
            raise ParameterError(
                f"Experiment: signal must be 'step', 'sine' or 'hold', got {self.signal!r}"
            )
        return ref


@dataclass(frozen=True)
class ClosedLoopRun:
    """The joint motion of one experiment under one controller.

    experiment: what was commanded
    controller: controller name; inertia: link-dynamics variant
    joint_names: joint order
    time: sample times [s], shape (K,)
    q: joint angles [rad], shape (K, n)
    reference: q_ref [rad], shape (K, n)
    """

    experiment: Experiment
    controller: str
    inertia: str
    joint_names: tuple[str, ...]
    time: FloatArray
    q: FloatArray
    reference: FloatArray

    @property
    def window(self) -> FloatArray:
        """Joint angles from the command on (t ≥ settle) [rad], shape (K', n)."""
        return self.q[self.time >= self.experiment.settle - 1e-12]

    def span(self, joint: str) -> float:
        """max − min of ``joint`` over the window [rad]."""
        return float(np.ptp(self.window[:, self.joint_names.index(joint)]))

    def coupling(self, joint: str) -> float:
        """Range ratio c_ji [deg/deg] of ``joint`` to the moved joint (module docstring)."""
        span_i = self.span(self.experiment.moved)
        return self.span(joint) / span_i if span_i > 0 else float("nan")

    def residual(self, joint: str) -> float:
        """End residual c_ji,end [deg/deg] (module docstring)."""
        w = self.window
        j = self.joint_names.index(joint)
        i = self.joint_names.index(self.experiment.moved)
        di = float(w[-1, i] - w[0, i])
        return abs(float(w[-1, j] - w[0, j])) / abs(di) if di != 0 else float("nan")

    def matrix_column(self) -> FloatArray:
        """c_ji for every j (1 at the moved joint) [deg/deg], shape (n,)."""
        return np.array([self.coupling(j) for j in self.joint_names])


def plant_parameters(plant: Plant, slack: float) -> FloatArray:
    """The plant's nominal parameter vector with every ``tendon.<t>.slack`` = slack [m]."""
    pv = plant.parameters()
    return pv.replace(**{f"tendon.{t}.slack": float(slack) for t in plant.tendon_names}).array


def simulate_experiments(
    rig: RigModel,
    drive: DriveTrain,
    experiments: Sequence[Experiment],
    controller: str,
    duration: float,
    inertia: str = "full",
    gravity: bool = True,
    options: SimOptions | None = None,
) -> list[ClosedLoopRun]:
    """Run every experiment under one controller in one compiled batch.

    rig, drive: the rig and its drive train (nominal tendons; slack per experiment)
    experiments: the runs (all of length ``duration``)
    controller: one of :data:`CONTROLLERS`
    duration: run length [s]
    inertia, gravity: link-dynamics variant (:class:`LinkDynamicsPlant`)
    options: simulation options (default RK4, 5 substeps per 1 ms tick, states logged)
    Returns one :class:`ClosedLoopRun` per experiment, in order.
    """
    if not experiments:
        return []
    plant = LinkDynamicsPlant(rig, drive, smooth=False, inertia=inertia, gravity=gravity)
    name = f"{rig.name}_{inertia}{'' if gravity else '_nograv'}"
    sim_plant = sensed_plant(plant, name=name)
    ctl = build_controller(plant, controller)
    opts = options or SimOptions(method="rk4", n_sub=5, log=("states",))
    loop = ClosedLoop(sim_plant, ctl, opts)
    k = round(duration / ctl.ts)
    refs = np.stack([e.reference(plant.joint_names, k, ctl.ts) for e in experiments])
    P = np.stack([plant_parameters(plant, e.slack) for e in experiments])
    x0 = plant.initial_state()
    traces = loop.simulate_batch(x0, refs, P)
    out = []
    for e, tr, ref in zip(experiments, traces, refs, strict=True):
        q = np.stack([np.asarray(tr.channels[f"q.{j}"], float) for j in plant.joint_names], 1)
        out.append(
            ClosedLoopRun(e, controller, inertia, plant.joint_names, np.asarray(tr.time), q, ref)
        )
    return out


def coupling_matrix_from_runs(
    runs: Sequence[ClosedLoopRun], joint_names: Sequence[str], residual: bool = False
) -> FloatArray:
    """C[j, i] [deg/deg] from one run per moved joint i (NaN where no run moved i).

    residual: use the end residual instead of the range ratio
    """
    n = len(joint_names)
    C = np.full((n, n), np.nan)
    for r in runs:
        if r.experiment.signal == "hold":
            continue
        i = list(joint_names).index(r.experiment.moved)
        for j, name in enumerate(joint_names):
            C[j, i] = r.residual(name) if residual else r.coupling(name)
    return C
