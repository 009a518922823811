"""The rigs under their controllers: plant, sensors and the thesis's control structures,
ready for :class:`wristdyn.simulation.ClosedLoop`.

Sensors (thesis 3.3): a potentiometer on each joint (angle [rad]) and a tachogenerator on
each motor OUTPUT shaft (speed [rad/s]); noise is the engine's explicit noise input.

Two controllers, per joint, sampled at 1 kHz with zero-order hold:

* **cascade** (thesis 3.4-3.6, 5.4): e = dz(q_ref − q) (dead zone), a joint position PID
  gives a joint speed reference v_ref [rad/s], mapped to the motor speed references that
  keep every tendon's stretch constant, ω_ref = r_m⁻¹ R v_ref (the motors of a pair turn
  oppositely; distal references include the idler terms); each motor's tach signal goes
  through the 5th-order Butterworth low-pass and a velocity PID gives its voltage
  (±10 V).
* **observer** (thesis 2.3-2.5, 3.8, 5.7): per joint a Luenberger observer on the
  2-state model θ̇ = ω, ω̇ = −α ω + β u with state feedback (Bass–Gura, poles at
  −α/3 as in thesis ch. 2) and optional friction feedforward from the velocity estimate;
  its pair voltage u goes to the joint's two motors with the signs of their pulley wraps.

The thesis's gains are printed in unstated units (position PID Kp .02, Ti .032,
Td .008; wrist velocity PID Kp 34.58, Ti .00165, Td 3.875e-4), so the default gains
here are designed on the model (documented at :func:`default_cascade`); α and β of each
joint come from the drive train (:func:`joint_motor_model`) and are compared with the
thesis's printed values in the studies.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from wristdyn.control import PID, ButterworthLowpass, DeadZone, ObserverController
from wristdyn.control.observer import FrictionFeedforward
from wristdyn.drivetrain import DriveTrain
from wristdyn.exceptions import ParameterError, UnknownNameError
from wristdyn.model import load_rig
from wristdyn.params import NamedVector
from wristdyn.plant import Plant
from wristdyn.rigs import get_rig
from wristdyn.simulation import Controller, plant_from_expressions
from wristdyn.simulation import Plant as SimPlant
from wristdyn.units import deg2rad


def sensed_plant(plant: Plant, name: str | None = None) -> SimPlant:
    """The plant with its sensors, for the simulation engine.

    Outputs: ``pot.<joint>`` [rad] (joint angles) then ``tach.<tendon>`` [rad/s] (motor
    output speeds).
    """
    x = ca.SX.sym("x", plant.nx)
    u = ca.SX.sym("u", plant.m)
    pv = plant.parameters()
    p = ca.SX.sym("p", len(pv))
    q, _, _, om, _ = plant.split(x)
    y = ca.vertcat(q, om)
    return plant_from_expressions(
        x,
        u,
        p,
        plant.ode()(x, u, p),
        y,
        states=tuple(zip(plant.state_names, plant.state_units, strict=True)),
        inputs=tuple((n, "V") for n in plant.input_names),
        outputs=tuple((f"pot.{j}", "rad") for j in plant.joint_names)
        + tuple((f"tach.{t}", "rad/s") for t in plant.tendon_names),
        params=pv,
        name=name or plant.rig.name,
    )


@dataclass(frozen=True)
class JointMotorModel:
    """The 2-state model of one joint driven by its motor pair, θ̇ = ω, ω̇ = −α ω + β u.

    alpha: α [1/s]; beta: β [rad/(V s²)], u the pair voltage (one motor +u, the other −u)
    inertia: the joint-side inertia J_eq [kg m²]; ratio: ρ = r_m/r_j [1]
    """

    alpha: float
    beta: float
    inertia: float
    ratio: float


def joint_motor_model(
    plant: Plant, joint: str, q: NDArray[np.float64] | None = None
) -> JointMotorModel:
    """α and β of a joint from the drive train (rigid tendons, both motors driving):

        J_eq = M_jj(q) + 2 J_out/ρ²,   α = 2 η N² Kt Ke/(R ρ² J_eq),   β = 2 η N Kt/(R ρ J_eq)

    with ρ = r_m/r_j the speed ratio joint/motor output and η the gearhead efficiency.
    plant: the plant; joint: joint name; q: pose for M (default home) [rad]
    """
    import pinocchio as pin

    j = plant.joint_names.index(joint)
    drive = plant.drive
    own = _own_tendons(drive, j)
    t = own[0]
    gm = drive.motors[t]
    rho = drive.r_m[t] / abs(drive.coupling.R[t, j])
    qq = np.zeros(plant.n) if q is None else np.asarray(q, dtype=float)
    m_jj = float(pin.crba(plant.rig.model, plant.rig.data(), qq)[j, j])
    j_eq = m_jj + sum(drive.output_inertia[k] / rho**2 for k in own)
    mo, n, eta = gm.motor, gm.ratio, gm.gearbox.efficiency
    k_pair = len(own)
    alpha = k_pair * eta * n**2 * mo.Kt * mo.Ke / (mo.R * rho**2 * j_eq)
    beta = k_pair * eta * n * mo.Kt / (mo.R * rho * j_eq)
    return JointMotorModel(alpha, beta, j_eq, rho)


def _own_tendons(drive: DriveTrain, j: int) -> list[int]:
    """Indices of the tendons anchored on joint j's pulley (its antagonistic pair)."""
    drives = drive.coupling.drives
    name = drive.coupling.joint_names[j]
    if drives is None:
        raise ParameterError("the coupling matrix does not say which joint each tendon drives")
    own = [t for t, d in enumerate(drives) if d == name]
    if len(own) < 2:
        raise ParameterError(f"joint {name!r} has {len(own)} tendons of its own, need a pair")
    return own


@dataclass(frozen=True)
class CascadeGains:
    """Gains of the joint cascade, per joint and per motor (SI).

    position: one PID per joint, e [rad] → joint speed reference [rad/s]
    velocity: one PID per motor, speed error [rad/s] → voltage [V]
    dead_zone: error dead zone [rad] (thesis 3.4: ±0.25°)
    """

    position: tuple[PID, ...]
    velocity: tuple[PID, ...]
    dead_zone: float = deg2rad(0.25)


def default_cascade(
    plant: Plant, inner_bandwidth: float = 40.0, outer_bandwidth: float = 8.0
) -> CascadeGains:
    """Cascade gains designed on the model.

    Inner loop (per motor): the gearmotor's voltage → output speed is first order,
    K/(τ s + 1) with K = 1/(Ke N) and τ = J_out R/(N² Kt Ke); a PI with Ti = τ and
    Kp = ω_i τ/K puts the loop's crossover at ω_i = ``inner_bandwidth`` [rad/s], below
    the Butterworth's 314 rad/s. Outer loop (per joint): P on the angle with
    Kp = ``outer_bandwidth`` [1/s] plus a slow integral (Ti = 10/ω_o) against friction
    and gravity; its output is limited to the joint's no-load speed at 10 V.
    """
    drive = plant.drive
    vel = []
    for gm, j_out in zip(drive.motors, drive.output_inertia, strict=True):
        mo, n = gm.motor, gm.ratio
        k = 1.0 / (mo.Ke * n)
        tau = j_out * mo.R / (n**2 * mo.Kt * mo.Ke)
        vel.append(
            PID(
                kp=inner_bandwidth * tau / k,
                ti=tau,
                ts=1e-3,
                u_min=-gm.voltage_limit,
                u_max=gm.voltage_limit,
            )
        )
    pos = []
    for j in range(plant.n):
        t = _own_tendons(drive, j)[0]
        v_max = (
            float(drive.motors[t].no_load_speed(drive.motors[t].voltage_limit))
            * drive.r_m[t]
            / abs(drive.coupling.R[t, j])
        )
        pos.append(
            PID(kp=outer_bandwidth, ti=10.0 / outer_bandwidth, ts=1e-3, u_min=-v_max, u_max=v_max)
        )
    return CascadeGains(tuple(pos), tuple(vel))


def cascade_controller(
    plant: Plant, gains: CascadeGains | None = None, tach_filter: ButterworthLowpass | None = None
) -> Controller:
    """The joint cascade of the module docstring as a simulation Controller.

    References: ``q_ref.<joint>`` [rad]. Controller parameters: none (gains are fixed
    at build time).
    """
    gains = gains or default_cascade(plant)
    filt = tach_filter or ButterworthLowpass()
    n, m = plant.n, plant.m
    if len(gains.position) != n or len(gains.velocity) != m:
        raise ParameterError(
            f"cascade gains: need {n} position and {m} velocity PIDs, got "
            f"{len(gains.position)} and {len(gains.velocity)}"
        )
    dz = DeadZone(width=gains.dead_zone)
    n_pid = len(PID.state_names)
    n_f = len(filt.init_state())
    nxc = n * n_pid + m * (n_f + n_pid)
    xc = ca.SX.sym("xc", nxc)
    y = ca.SX.sym("y", n + m)
    r = ca.SX.sym("r", n)
    pc = ca.SX.sym("pc", 1)  # unused
    nxt = []
    v_ref = []
    off = 0
    for j, pid in enumerate(gains.position):
        e = dz.exact(r[j] - y[j])
        x_next, v = pid.step(xc[off : off + n_pid], e, 0.0)
        nxt.append(x_next)
        v_ref.append(v)
        off += n_pid
    w_ref = ca.mtimes(ca.DM(plant.drive.coupling.R), ca.vertcat(*v_ref)) / ca.DM(plant.drive.r_m)
    u = []
    for k, pid in enumerate(gains.velocity):
        xf_next, w_f = filt.step(xc[off : off + n_f], y[n + k])
        off += n_f
        xp_next, uk = pid.step(xc[off : off + n_pid], w_ref[k], w_f)
        off += n_pid
        nxt += [xf_next, xp_next]
        u.append(uk)
    step = ca.Function(
        "cascade",
        [xc, y, r, pc],
        [ca.vertcat(*nxt), ca.vertcat(*u)],
        ["xc", "y", "r", "pc"],
        ["xc_next", "u"],
    )
    states: list[tuple[str, str]] = []
    for jn in plant.joint_names:
        states += [(f"pos.{jn}.{s}", "1") for s in PID.state_names]
    for tn in plant.tendon_names:
        states += [(f"tach.{tn}.filter{i}", "rad/s") for i in range(n_f)]
        states += [(f"vel.{tn}.{s}", "1") for s in PID.state_names]
    return Controller(
        step=step,
        states=tuple(states),
        references=tuple((f"q_ref.{j}", "rad") for j in plant.joint_names),
        params=NamedVector(["unused"], [0.0], ["1"]),
        ts=1e-3,
        name="cascade",
    )


def observer_controller(
    plant: Plant, friction_feedforward: float = 0.0, pole_scale: float = 1.0 / 3.0
) -> Controller:
    """Per-joint observer + state feedback (thesis ch. 2 design, poles at −α/3 scaled by
    ``pole_scale``·3), pair voltage to the joint's own two motors.

    friction_feedforward: Coulomb torque [N m] at the joint compensated from the velocity
        estimate (0: off); converted to volts through β and J_eq.
    References: ``q_ref.<joint>`` [rad].
    """
    n, m = plant.n, plant.m
    xc = ca.SX.sym("xc", 2 * n)
    y = ca.SX.sym("y", n + m)
    r = ca.SX.sym("r", n)
    pc = ca.SX.sym("pc", 1)
    u = [ca.SX(0)] * m
    nxt = []
    for j, joint in enumerate(plant.joint_names):
        mdl = joint_motor_model(plant, joint)
        ff = None
        if friction_feedforward > 0:
            # u_ff [V] whose modelled torque β J_eq u_ff cancels the Coulomb torque
            ff = FrictionFeedforward(
                gain=friction_feedforward / (mdl.beta * mdl.inertia), law="sign", width=1e-2
            )
        pole = -mdl.alpha * pole_scale
        ctl = ObserverController.design(
            mdl.alpha, mdl.beta, [pole, pole], [pole, pole], ts=1e-3, friction=ff
        )
        x_next, uj = ctl.step(xc[2 * j : 2 * j + 2], r[j], y[j])
        nxt.append(x_next)
        for t in _own_tendons(plant.drive, j):
            u[t] = float(np.sign(plant.drive.coupling.R[t, j])) * uj
    step = ca.Function(
        "observer",
        [xc, y, r, pc],
        [ca.vertcat(*nxt), ca.vertcat(*u)],
        ["xc", "y", "r", "pc"],
        ["xc_next", "u"],
    )
    states = tuple(
        (f"{s}.{j}", unit)
        for j in plant.joint_names
        for s, unit in (("theta_hat", "rad"), ("omega_hat", "rad/s"))
    )
    return Controller(
        step=step,
        states=states,
        references=tuple((f"q_ref.{j}", "rad") for j in plant.joint_names),
        params=NamedVector(["unused"], [0.0], ["1"]),
        ts=1e-3,
        name="observer",
    )


def rig_plant(name: str, smooth: bool = False, **params: object) -> Plant:
    """The plant of a built-in rig, with optional parameter changes (e.g. tendon_slack)."""
    import dataclasses

    rig_params = get_rig(name)
    if params:
        rig_params = dataclasses.replace(rig_params, **params)  # type: ignore[arg-type]
    return Plant(load_rig(name), rig_params.drive_train(), smooth=smooth)


class ReferenceLimitWarning(UserWarning):
    """A joint reference leaves the joint's limits (the plant has no end stops)."""


def check_reference(
    plant: Plant, ref: NDArray[np.float64], strict: bool = False
) -> NDArray[np.float64]:
    """Warn (or with ``strict`` raise :class:`ParameterError`) if a joint reference leaves
    the joint's URDF limits.

    plant: the plant (its rig's URDF limits); ref: references [rad], shape (K, n)
    strict: raise instead of warning
    Returns ref unchanged. The message names the joint, the worst value, the sample and
    the limits, all in degrees. A warning, not an error, by default: analyses (e.g. a
    sinusoid about home for identification) may deliberately run the model, which has no
    end stops, beyond the real rig's travel.
    """
    lo, hi = plant.rig.lower, plant.rig.upper
    for j, joint in enumerate(plant.joint_names):
        col = ref[:, j]
        bad = np.flatnonzero((col < lo[j] - 1e-12) | (col > hi[j] + 1e-12))
        if bad.size:
            k = int(bad[np.argmax(np.abs(col[bad]))])
            msg = (
                f"reference for joint {joint!r} reaches {np.degrees(col[k]):.2f} deg at sample "
                f"{k}, outside its limits [{np.degrees(lo[j]):.1f}, {np.degrees(hi[j]):.1f}] deg"
            )
            if strict:
                raise ParameterError(msg)
            warnings.warn(msg, ReferenceLimitWarning, stacklevel=3)
    return ref


def step_reference(
    plant: Plant, amplitude: dict[str, float], duration: float, ts: float = 1e-3
) -> NDArray[np.float64]:
    """A step at t = 0 of the given joint amplitudes [rad], K = duration/ts samples."""
    k = round(duration / ts)
    ref = np.zeros((k, plant.n))
    for joint, a in amplitude.items():
        ref[:, _joint_index(plant, joint)] = a
    return check_reference(plant, ref)


def sine_reference(
    plant: Plant, amplitude: dict[str, float], omega: float, duration: float, ts: float = 1e-3
) -> NDArray[np.float64]:
    """q_ref(t) = A sin(ω t) per joint [rad], ω [rad/s], K = duration/ts samples."""
    k = round(duration / ts)
    t = np.arange(k) * ts
    ref = np.zeros((k, plant.n))
    for joint, a in amplitude.items():
        ref[:, _joint_index(plant, joint)] = a * np.sin(omega * t)
    if not math.isfinite(float(np.max(np.abs(ref)))):
        raise ParameterError("sine_reference: non-finite amplitude")
    return check_reference(plant, ref)


def _joint_index(plant: Plant, joint: str) -> int:
    if joint not in plant.joint_names:
        raise UnknownNameError(
            f"unknown joint {joint!r}; the rig's joints: {', '.join(plant.joint_names)}"
        )
    return plant.joint_names.index(joint)
