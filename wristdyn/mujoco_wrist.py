"""The tendon-driven wrist with its drive train in MuJoCo, generated from the same rig
parameters as wristdyn's :class:`~wristdyn.plant.Plant`, for benchmarking against it.

>>> plant = rig_plant("spherical_wrist_3dof", tendon_slack=3e-4)
>>> mjw = build_mujoco_wrist(plant, timestep=1e-3, integrator="rk4")
>>> mjw.reset()                                     # plant.initial_state()
>>> q = mjw.simulate_closed_loop(cascade_controller(plant), reference)

What is built (MjSpec, on top of the URDF model of the rig that Pinocchio reads):

* the links and joints of the URDF, with the compiler settings of
  :func:`wristdyn.mujoco_model.load_mujoco` (no geoms, explicit inertias checked against
  Pinocchio's, static base fused, gravity as Pinocchio's) and the URDF joint limits
  disabled (``mjDSBL_LIMIT``): the plant has none;
* one extra body per motor in the world, a hinge ``motor.<t>`` on its own axis through
  its centre of mass (gravity exerts no torque on it), the gearmotor OUTPUT shaft with
  angle θ_m [rad]: body inertia J_pulley about the axis and joint armature N² J_rotor, so
  the shaft inertia is J_out = N² J_rotor + J_pulley as in the plant;
* one fixed tendon ``tendon.<t>`` per tendon, length L_t = Σ_j R_tj q_j − r_m θ_t [m], so
  the plant's stretch is e = L_t − e0. Its spring has ``stiffness`` k [N/m] and the
  two-value ``springlength`` (b − D, b) with b = e0 + s [m]: zero force for
  b − D ≤ L ≤ b (the slack deadband), tension k (L − b) for L > b. The lower edge is put
  D = ``push_range`` [m] (default 1 m) below, so the spring never pushes for any length
  these joints can reach; tendon ``damping`` c [N s/m] acts along the tendon;
* one ``dcmotor`` actuator per motor on its shaft (gear N, motor constant K = Ke, voltage
  command limited to ±U_max by ``ctrlrange``), resistance R' = s R and inductance
  L' = s L with s = Ke/(η Kt), whose current is the activation i' = i/s [A]. Then
  L' di'/dt = u − R' i' − K N ω is the plant's L di/dt = u − R i − Ke N ω, and the torque
  N K i' equals the plant's output torque η N Kt i when the gearmotor drives;
* motor friction as friction loss η N T_c [N m] and damping η N² b [N m s/rad] on the
  shaft (the rotor friction T_c sgn(ω_r) + b ω_r of the plant, behind the gearbox when
  driving); joint friction as friction loss T_c,j and damping b_j on each link joint and a
  constant ``qfrc_applied`` −offset.

How the MuJoCo wrist differs from wristdyn's plant (the same parameters, not the same
laws; the tests and the benchmark measure the effect):

1. **Tension-only tendons.** A MuJoCo tendon spring is two-sided: with one springlength
   it pushes when shorter than its rest length. The two-value deadband removes the
   push of the spring (it is exactly the plant's max(0, k (e − s)) while L > b − D), but
   MuJoCo's tendon damping −c L̇ is not gated: it acts inside the slack deadband too and
   is never clipped, so MuJoCo's tendon force k (e − s)⁺ + c ė can be negative (a
   push) where the plant's T = max(0, k (e − s) + c ė) for e > s and T = 0 for e ≤ s.
   Equality holds while every tendon is taut and T > 0; in slack MuJoCo keeps a viscous
   coupling c r² between joint and motor that the plant has not.
2. **Gearbox efficiency.** The plant's loss depends on the power flow (η when driving,
   1/η_b when back-driven, none at rest). The generated motor carries η in R' and in the
   friction terms, i.e. it is exact while the motor drives; when the load back-drives it
   MuJoCo still transmits η N (Kt i − τ_f) where the plant transmits N (Kt i − τ_f)/η_b
   (i the plant-equivalent current s i'), so a braking motor is weaker in MuJoCo.
3. **Coulomb friction.** MuJoCo's friction loss is a soft constraint solved each step
   (it sticks, with the solver's regularisation); the plant uses the exact sign law
   (zero at exactly zero speed, chattering around it under a fixed-step scheme).
4. **Integrators.** ``mj_step`` with "euler" (semi-implicit in the damping),
   "implicitfast" or "rk4", at the model's timestep; the activation (current) is
   integrated with the rest.

The module imports mujoco lazily (a test extra, as for :mod:`wristdyn.mujoco_model`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wristdyn.exceptions import ParameterError, URDFError
from wristdyn.friction import CoulombViscous
from wristdyn.mujoco_model import MujocoRig, _check_inertias, _mujoco, urdf_spec
from wristdyn.params import NamedVector, require_positive

if TYPE_CHECKING:  # pragma: no cover
    from wristdyn.plant import Plant
    from wristdyn.simulation import Controller

FloatArray = NDArray[np.float64]

#: default distance [m] of the deadband's lower edge below its upper edge b = e0 + s
DEFAULT_PUSH_RANGE = 1.0
#: mass given to each motor body [kg] (its centre of mass is on its axis: no gravity torque)
MOTOR_BODY_MASS = 1e-3


@dataclass(frozen=True, eq=False)
class MujocoWrist:
    """The generated MuJoCo model of a rig with its drive train, addressed in the plant's
    order (joints as ``plant.joint_names``, motors/tendons as ``plant.tendon_names``).

    model, data: MjModel and MjData (data is the simulation state, overwritten by runs)
    joint_names, tendon_names: the plant's names
    joint_qpos, joint_dof: qpos and dof addresses of the link joints, shape (n,)
    motor_qpos, motor_dof: qpos and dof addresses of the motor shafts, shape (m,)
    current_adr: activation address of each motor's current i' (empty when L = 0)
    current_scale: s [1] per motor, plant current i = s · i'
    taut_length: b = e0 + s per tendon [m], the length above which it is taut
    motor_radius: r_m per tendon [m]
    joint_offset: constant joint torque −offset [N m] applied as ``qfrc_applied``
    links: the link joints as a :class:`~wristdyn.mujoco_model.MujocoRig` view of the
        same model and data (mass matrix, bias forces in the plant's order)
    """

    model: Any
    data: Any
    joint_names: tuple[str, ...]
    tendon_names: tuple[str, ...]
    joint_qpos: NDArray[np.intp]
    joint_dof: NDArray[np.intp]
    motor_qpos: NDArray[np.intp]
    motor_dof: NDArray[np.intp]
    current_adr: NDArray[np.intp]
    current_scale: FloatArray
    taut_length: FloatArray
    motor_radius: FloatArray
    joint_offset: FloatArray
    links: MujocoRig

    @property
    def n(self) -> int:
        """Number of link joints."""
        return len(self.joint_names)

    @property
    def m(self) -> int:
        """Number of motors (= tendons)."""
        return len(self.tendon_names)

    @property
    def has_current(self) -> bool:
        """True when the motors have armature inductance (current is a state)."""
        return self.current_adr.size > 0

    @property
    def timestep(self) -> float:
        """The integrator step of ``mj_step`` [s]."""
        return float(self.model.opt.timestep)

    # ---- state in the plant's layout -----------------------------------------------------

    def set_state(self, x: ArrayLike) -> None:
        """Write a plant-layout state into ``data`` and run ``mj_forward``.

        x: (q [rad] (n), v [rad/s] (n), θ_m [rad] (m), ω_m [rad/s] (m), i [A] (m, only with
        inductance)), as :attr:`wristdyn.plant.Plant.state_names`.
        """
        mj = _mujoco()
        xa = np.asarray(x, dtype=float).reshape(-1)
        n, m = self.n, self.m
        want = 2 * n + 2 * m + (m if self.has_current else 0)
        if xa.size != want:
            raise ParameterError(f"MujocoWrist.set_state: x has {xa.size} entries, need {want}")
        d = self.data
        d.qpos[self.joint_qpos] = xa[:n]
        d.qvel[self.joint_dof] = xa[n : 2 * n]
        d.qpos[self.motor_qpos] = xa[2 * n : 2 * n + m]
        d.qvel[self.motor_dof] = xa[2 * n + m : 2 * n + 2 * m]
        if self.has_current:
            d.act[self.current_adr] = xa[2 * n + 2 * m :] / self.current_scale
        mj.mj_forward(self.model, d)

    def state(self) -> FloatArray:
        """The current state of ``data`` in the plant's layout (see :meth:`set_state`)."""
        d = self.data
        parts = [
            d.qpos[self.joint_qpos],
            d.qvel[self.joint_dof],
            d.qpos[self.motor_qpos],
            d.qvel[self.motor_dof],
        ]
        if self.has_current:
            parts.append(d.act[self.current_adr] * self.current_scale)
        return np.concatenate(parts).astype(float)

    def reset(self, x: ArrayLike | None = None) -> None:
        """``mj_resetData``, the joint offset torques, and state x (plant layout; default: at
        rest at home with the motors where every tendon has its home stretch, as
        :meth:`wristdyn.plant.Plant.initial_state`)."""
        mj = _mujoco()
        mj.mj_resetData(self.model, self.data)
        self.data.qfrc_applied[self.joint_dof] = self.joint_offset
        if x is None:
            x = np.zeros(2 * self.n + 2 * self.m + (self.m if self.has_current else 0))
        self.set_state(x)

    def spring_tension(self) -> FloatArray:
        """Elastic tendon tensions k (L − b)⁺ [N] as MuJoCo computed them (the spring force
        on each motor shaft, ``qfrc_spring`` / r_m), at the last forward evaluation."""
        return np.asarray(self.data.qfrc_spring[self.motor_dof], dtype=float) / self.motor_radius

    def tendon_jacobian(self) -> FloatArray:
        """dL/d(q, θ_m) [m/rad] from MuJoCo's ``ten_J`` at the last forward evaluation,
        shape (m, n + m): columns the link joints then the motors, in the plant's order
        (the generated model makes it [R, −diag(r_m)])."""
        mj = _mujoco()
        m, d = self.model, self.data
        dense = np.zeros((m.ntendon, m.nv))
        ten_j = np.asarray(d.ten_J, dtype=float).reshape(-1)
        if ten_j.size == dense.size:  # mujoco 3.x: dense
            dense[:] = ten_j.reshape(dense.shape)
        else:  # mujoco >= 4: compressed rows, pattern in the model
            mj.mju_sparse2dense(dense, d.ten_J, m.ten_J_rownnz, m.ten_J_rowadr, m.ten_J_colind)
        return dense[:, np.concatenate([self.joint_dof, self.motor_dof])]

    def tendon_length(self) -> FloatArray:
        """Tendon lengths L_t = Σ_j R_tj q_j − r_m θ_t [m] (MuJoCo's ``ten_length``)."""
        return np.asarray(self.data.ten_length, dtype=float).copy()

    # ---- runs ------------------------------------------------------------------------------

    def simulate_open_loop(
        self, u: ArrayLike, duration: float, x0: ArrayLike | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """Constant motor voltages for ``duration`` [s] from x0 (default home at rest).

        u: voltages [V], shape (m,), in tendon order (clipped to ±U_max by ctrlrange)
        Returns (t [s], shape (N+1,); x in the plant's layout, shape (N+1, nx)) sampled
        every timestep, N = round(duration / timestep).
        """
        mj = _mujoco()
        ua = np.asarray(u, dtype=float).reshape(-1)
        if ua.size != self.m:
            raise ParameterError(f"simulate_open_loop: u has {ua.size} entries, need {self.m}")
        self.reset(x0)
        steps = round(float(duration) / self.timestep)
        self.data.ctrl[:] = ua
        xs = [self.state()]
        for _ in range(steps):
            mj.mj_step(self.model, self.data)
            xs.append(self.state())
        times = np.arange(steps + 1, dtype=np.float64) * self.timestep
        return times, np.array(xs, dtype=np.float64)

    def simulate_closed_loop(
        self,
        controller: Controller,
        reference: ArrayLike,
        *,
        x0: ArrayLike | None = None,
        pc: ArrayLike | None = None,
        compile: bool = True,
        log_states: bool = False,
    ) -> FloatArray:
        """The sampled closed loop with MuJoCo as the plant (see :class:`MujocoClosedLoop`,
        which this builds and runs once; keep one to run repeatedly without rebinding).

        Returns q at t_k [rad], shape (K, n) (or plant-layout states, shape (K, nx)).
        """
        loop = MujocoClosedLoop(self, controller, compile=compile)
        return loop.run(reference, x0=x0, pc=pc, log_states=log_states)


class MujocoClosedLoop:
    """A controller in closed loop with a :class:`MujocoWrist`; the controller is called
    from Python once per tick (its CasADi step compiled and bound to buffers once).

    Per tick k (t_k = k Ts): y = (q [rad], ω_m [rad/s]) read from ``data``; (x_c, u) =
    controller.step(x_c, y, r[k], p_c); ``ctrl`` = u [V] held for Ts while ``mj_step`` runs
    Ts / timestep steps (one call with ``nstep``). Ts must be a whole multiple of the
    timestep.

    wrist: the MuJoCo model (its data is the simulation state)
    controller: a :class:`~wristdyn.simulation.Controller` whose outputs are the motor
        voltages in tendon order [V] and whose measurements are (pot.<joint> [rad],
        tach.<tendon> [rad/s]) as :func:`wristdyn.closed_loop.sensed_plant`
    compile: compile the controller step (:func:`wristdyn.codegen.compile_function`)
    """

    def __init__(self, wrist: MujocoWrist, controller: Controller, *, compile: bool = True):
        from wristdyn.codegen import BufferedCall, compile_function

        ts = float(controller.ts)
        ratio = ts / wrist.timestep
        nstep = round(ratio)
        if nstep < 1 or abs(ratio - nstep) > 1e-9 * ratio:
            raise ParameterError(
                f"MujocoClosedLoop: controller Ts = {ts!r} s is not a whole multiple of the "
                f"MuJoCo timestep {wrist.timestep!r} s"
            )
        if controller.ny != wrist.n + wrist.m or controller.nu != wrist.m:
            raise ParameterError(
                f"MujocoClosedLoop: controller {controller.name!r} takes {controller.ny} "
                f"measurements and gives {controller.nu} outputs; the wrist has "
                f"{wrist.n + wrist.m} sensors (pot, tach) and {wrist.m} motors"
            )
        self.wrist = wrist
        self.controller = controller
        self.nstep = nstep
        step = compile_function(controller.step) if compile else controller.step
        self.call = BufferedCall(step)

    def run(
        self,
        reference: ArrayLike,
        *,
        x0: ArrayLike | None = None,
        pc: ArrayLike | None = None,
        log_states: bool = False,
    ) -> FloatArray:
        """Run len(reference) ticks from x0.

        reference: r[k], shape (K, nr) [reference units]
        x0: plant-layout initial state (default home at rest); pc: controller parameters
            (default the controller's)
        log_states: return full plant-layout states instead of joint angles
        Returns q at t_k [rad], shape (K, n) (or the states at t_k, shape (K, nx)).
        Raises :class:`ParameterError` for a bad reference or a state that turned
        non-finite (the timestep too long for the tendon stiffness).
        """
        mj = _mujoco()
        ct, w = self.controller, self.wrist
        ref = np.ascontiguousarray(np.asarray(reference, dtype=float))
        if ref.ndim != 2 or ref.shape[1] != ct.nr:
            raise ParameterError(
                f"MujocoClosedLoop.run: reference must have shape (K, {ct.nr}), got {ref.shape}"
            )
        xc_in, y_in, r_in, pc_in = self.call.inputs
        xc_out, u_out = self.call.outputs
        xc_in[:] = ct.state0()
        pc_in[:] = ct.params.array if pc is None else np.asarray(pc, dtype=float)
        w.reset(x0)
        model, d = w.model, w.data
        n, nstep = w.n, self.nstep
        qpos, qvel, ctrl = d.qpos, d.qvel, d.ctrl
        jq, md = _as_index(w.joint_qpos), _as_index(w.motor_dof)
        evaluate = self.call.evaluate
        mj_step = mj.mj_step
        k_ticks = ref.shape[0]
        state = w.state
        out = np.empty((k_ticks, len(state()) if log_states else n))
        for k in range(k_ticks):
            if log_states:
                out[k] = state()
            else:
                out[k] = qpos[jq]
            y_in[:n] = qpos[jq]
            y_in[n:] = qvel[md]
            r_in[:] = ref[k]
            evaluate()
            xc_in[:] = xc_out
            ctrl[:] = u_out
            mj_step(model, d, nstep)
        if not np.all(np.isfinite(out)):
            bad = int(np.flatnonzero(~np.isfinite(out).all(axis=1))[0])
            raise ParameterError(
                f"MujocoClosedLoop.run: MuJoCo state became non-finite at t = "
                f"{bad * ct.ts:.6g} s (timestep {w.timestep:g} s): too long a step for the "
                "tendon stiffness"
            )
        return out


def _as_index(adr: NDArray[np.intp]) -> slice | NDArray[np.intp]:
    """A slice when the addresses are consecutive (cheaper indexing in the tick loop)."""
    if adr.size and np.all(np.diff(adr) == 1):
        return slice(int(adr[0]), int(adr[-1]) + 1)
    return adr


def build_mujoco_wrist(
    plant: Plant,
    p: NamedVector | Mapping[str, float] | ArrayLike | None = None,
    *,
    timestep: float = 1e-3,
    integrator: str = "rk4",
    push_range: float = DEFAULT_PUSH_RANGE,
) -> MujocoWrist:
    """Generate the MuJoCo model of a plant's rig and drive train (module docstring).

    plant: the wristdyn plant (its rig's URDF, coupling matrix R, motor pulley radii r_m,
        gearmotors, tendon laws, joint friction laws)
    p: plant parameters (``plant.parameters()`` names: joint friction, motor friction,
        tendon k/c/slack) as a NamedVector, a partial mapping name → value, or an array in
        that order; None: the nominal values
    timestep: MuJoCo integrator step [s]; integrator: "euler", "rk4", "implicit" or
        "implicitfast"
    push_range: D [m], depth of the deadband below the taut length (the spring pushes
        only for L < b − D)
    Raises :class:`ParameterError` for a bad option, an unknown parameter name, a tendon
    law other than the cable (:class:`~wristdyn.tendon.TendonParams`) or a joint friction
    law other than :class:`~wristdyn.friction.CoulombViscous`; :class:`URDFError` when
    MuJoCo cannot build the model or a link's inertia differs from Pinocchio's.
    """
    from wristdyn.tendon.tendon import TendonParams

    mj = _mujoco()
    require_positive("build_mujoco_wrist", timestep=timestep, push_range=push_range)
    pv = _parameters(plant, p)
    drive = plant.drive
    rig = plant.rig
    for t, law in zip(plant.tendon_names, drive.tendons, strict=True):
        if not isinstance(law, TendonParams):
            raise ParameterError(
                f"build_mujoco_wrist: tendon {t!r} has a {type(law).__name__} law; only the "
                "cable with slack (TendonParams) has a MuJoCo counterpart here"
            )
    for j, fl in zip(plant.joint_names, drive.joint_friction, strict=True):
        if not isinstance(fl, CoulombViscous):
            raise ParameterError(
                f"build_mujoco_wrist: joint {j!r} has {type(fl).__name__} friction; only "
                "CoulombViscous maps onto MuJoCo's damping + frictionloss"
            )

    path = str(rig.urdf_path)
    spec = urdf_spec(rig, integrator=integrator, timestep=timestep, limits=False)

    link_joints = {jt.name: jt for jt in spec.joints}
    if set(link_joints) != set(plant.joint_names):
        raise URDFError(
            f"{path}: MuJoCo joints {sorted(link_joints)} differ from the plant's "
            f"{list(plant.joint_names)}"
        )
    offsets = []
    for name in plant.joint_names:
        jt = link_joints[name]
        for attr in ("damping", "armature", "frictionloss", "stiffness", "springdamper"):
            old = np.asarray(getattr(jt, attr), dtype=float)
            setattr(jt, attr, 0.0 if old.ndim == 0 else np.zeros_like(old))
        jt.damping = _poly(jt.damping, pv[f"joint.{name}.viscous"])
        jt.frictionloss = float(pv[f"joint.{name}.coulomb"])
        offsets.append(-float(pv[f"joint.{name}.offset"]))

    scales = []
    taut = []
    for k, t in enumerate(plant.tendon_names):
        gm = drive.motors[k]
        mo, n_ratio, eta = gm.motor, gm.ratio, gm.gearbox.efficiency
        body = spec.worldbody.add_body(name=f"motor.{t}", pos=[0.0, 0.0, 0.0])
        body.explicitinertial = True
        body.mass = MOTOR_BODY_MASS
        body.ipos = [0.0, 0.0, 0.0]
        jp = max(float(drive.motor_pulley_inertia[k]), 1e-12)
        body.inertia = [jp, jp, jp]
        jt = body.add_joint(name=f"motor.{t}", type=mj.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
        jt.armature = float(gm.reflected_inertia)
        jt.damping = _poly(jt.damping, eta * n_ratio**2 * pv[f"motor.{t}.viscous"])
        jt.frictionloss = eta * n_ratio * float(pv[f"motor.{t}.coulomb"])

        s = mo.Ke / (eta * mo.Kt)
        scales.append(s)
        act = spec.add_actuator(name=f"dcmotor.{t}", target=f"motor.{t}")
        act.trntype = mj.mjtTrn.mjTRN_JOINT
        act.set_to_dcmotor(
            motorconst=[mo.Ke, mo.Ke], resistance=s * mo.R, inductance=[s * mo.L, 0.0]
        )
        act.gear = [n_ratio, 0.0, 0.0, 0.0, 0.0, 0.0]
        act.ctrllimited = 1
        act.ctrlrange = [-gm.voltage_limit, gm.voltage_limit]

        tendon = spec.add_tendon(name=f"tendon.{t}")
        for jj, jn in enumerate(plant.joint_names):
            coef = float(drive.coupling.R[k, jj])
            if coef != 0.0:
                tendon.wrap_joint(jn, coef)
        tendon.wrap_joint(f"motor.{t}", -float(drive.r_m[k]))
        b = float(drive.e0[k]) + float(pv[f"tendon.{t}.slack"])
        taut.append(b)
        tendon.springlength = [b - push_range, b]
        tendon.stiffness = _poly(tendon.stiffness, pv[f"tendon.{t}.k"])
        tendon.damping = _poly(tendon.damping, pv[f"tendon.{t}.c"])
    try:
        model = spec.compile()
    except ValueError as exc:
        raise URDFError(f"{path}: MuJoCo cannot compile the wrist model ({exc})") from None
    data = mj.MjData(model)

    def joint_adr(name: str) -> tuple[int, int]:
        j = mj.mj_name2id(model, mj.mjtObj.mjOBJ_JOINT, name)
        return int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])

    jq, jd = zip(*(joint_adr(n) for n in plant.joint_names), strict=True)
    mq, md = zip(*(joint_adr(f"motor.{t}") for t in plant.tendon_names), strict=True)
    cur = []
    if not plant.drive.motors[0].quasi_static:
        for t in plant.tendon_names:
            a = mj.mj_name2id(model, mj.mjtObj.mjOBJ_ACTUATOR, f"dcmotor.{t}")
            cur.append(int(model.actuator_actadr[a]))
    links = MujocoRig(
        model, data, tuple(plant.joint_names), np.array(jq, np.intp), np.array(jd, np.intp)
    )
    _check_inertias(mj, links, rig, path)
    return MujocoWrist(
        model=model,
        data=data,
        joint_names=tuple(plant.joint_names),
        tendon_names=tuple(plant.tendon_names),
        joint_qpos=np.array(jq, dtype=np.intp),
        joint_dof=np.array(jd, dtype=np.intp),
        motor_qpos=np.array(mq, dtype=np.intp),
        motor_dof=np.array(md, dtype=np.intp),
        current_adr=np.array(cur, dtype=np.intp),
        current_scale=np.array(scales, dtype=float),
        taut_length=np.array(taut, dtype=float),
        motor_radius=np.array(drive.r_m, dtype=float),
        joint_offset=np.array(offsets, dtype=float),
        links=links,
    )


def _poly(current: Any, linear: float) -> Any:
    """A damping/stiffness value in the attribute's shape: mujoco 4 holds polynomial
    coefficients (a, b, c) and takes the linear one first; 3.x a scalar."""
    old = np.asarray(current, dtype=float)
    if old.ndim == 0:
        return float(linear)
    new = np.zeros_like(old)
    new[0] = float(linear)
    return new


def _parameters(
    plant: Plant, p: NamedVector | Mapping[str, float] | ArrayLike | None
) -> NamedVector:
    """The plant's parameter vector with p applied (names checked)."""
    nominal = plant.parameters()
    if p is None:
        return nominal
    if isinstance(p, NamedVector):
        if tuple(p.names) != tuple(nominal.names):
            missing = sorted(set(nominal.names) - set(p.names))
            raise ParameterError(f"build_mujoco_wrist: p lacks parameters {missing[:5]}")
        return p
    if isinstance(p, Mapping):
        unknown = sorted(set(p) - set(nominal.names))
        if unknown:
            raise ParameterError(
                f"build_mujoco_wrist: unknown parameters {unknown}; known: {list(nominal.names)}"
            )
        return nominal.replace(**{k: float(v) for k, v in p.items()})
    arr = np.asarray(p, dtype=float).reshape(-1)
    if arr.size != len(nominal):
        raise ParameterError(
            f"build_mujoco_wrist: p has {arr.size} values, the plant {len(nominal)} parameters"
        )
    return nominal.with_values(arr)
