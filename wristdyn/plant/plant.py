"""The plant ODE of a tendon-driven rig, ẋ = f(x, u, p), written once in CasADi.

State x (names and units in :attr:`Plant.state_names` / :attr:`Plant.state_units`):

    q (n) [rad], v (n) [rad/s], θ_m (m) [rad], ω_m (m) [rad/s], i (m) [A] (L > 0 only)

with q, v the joints and θ_m, ω_m the motor OUTPUT shafts (after the gearbox). Input u
(m) [V]: the commanded motor voltages (saturated inside the plant). The equations:

    e  = R q − r_m θ_m − e0,   ė = R v − r_m ω_m                  tendon stretch [m]
    T  = T(e, ė)  ≥ 0                                               tensions [N]
    M(q) v̇ + b(q, v) = −Rᵀ T + τ_f,joint(v)                        joints [N m]
    J_out ω̇_m = τ_out(i, ω_m) + r_m T                               motor shafts [N m]
    L di/dt = sat(u) − R i − Ke N ω_m                                armature [V]
    (L = 0: i = (sat(u) − Ke N ω_m)/R)

τ_out is the gearmotor's output torque (Kt i less motor friction, through the gearbox
and its efficiency loss, :mod:`wristdyn.drive.gearmotor`), J_out = N² J_rotor + J_pulley.

Named parameter vector p: the friction of every joint (``joint.<j>.<name>``) and motor
(``motor.<t>.coulomb`` [N m], ``motor.<t>.viscous`` [N m s/rad], at the rotor), and the
stiffness, damping and slack of every tendon (``tendon.<t>.k`` [N/m], ``.c`` [N s/m],
``.slack`` [m]); everything else is fixed when the plant is built.

The same laws are evaluated by :meth:`Plant.rhs_numpy`, whose rigid-body part is
Pinocchio's ``aba`` instead of the CasADi terms — the reference the tests compare with.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from wristdyn.drive import GearMotor
from wristdyn.drivetrain import DriveTrain
from wristdyn.exceptions import ParameterError
from wristdyn.model import RigModel
from wristdyn.params import NamedVector
from wristdyn.symbolic import with_fields
from wristdyn.tendon.tendon import TendonParams, TensionLaw, TSASTendon

#: default smoothing speed of the smooth friction forms [rad/s]
SMOOTH_EPS = 1e-3


def _tendon_with(law: TensionLaw, k: Any, c: Any, s: Any) -> TensionLaw:
    if isinstance(law, TendonParams):
        return with_fields(law, k=k, c=c, s=s)
    if isinstance(law, TSASTendon):
        return with_fields(law, tendon=with_fields(law.tendon, k=k, c=c, s=s))
    raise ParameterError(f"unsupported tension law {type(law).__name__}")


def _tendon_values(law: TensionLaw) -> tuple[float, float, float]:
    base = law.tendon if isinstance(law, TSASTendon) else law
    assert isinstance(base, TendonParams)
    return base.k, base.c, base.s


@dataclass(frozen=True)
class PlantTerms:
    """Every intermediate quantity of the plant at one state (numbers or symbols).

    stretch e [m], stretch_rate ė [m/s], tension T [N], elastic_tension ∂V/∂e [N],
    joint_torque −Rᵀ T [N m], joint_friction [N m], voltage (saturated) [V], current [A],
    motor_output τ_out [N m], motor_tendon r_m T [N m], qdd [rad/s²], wdd ω̇_m [rad/s²],
    didt [A/s] (zeros for L = 0).
    """

    stretch: Any
    stretch_rate: Any
    tension: Any
    elastic_tension: Any
    joint_torque: Any
    joint_friction: Any
    voltage: Any
    current: Any
    motor_output: Any
    motor_tendon: Any
    qdd: Any
    wdd: Any
    didt: Any
    gearmotors: tuple[GearMotor, ...]


class Plant:
    """The ODE of a rig with its drive train (module docstring).

    rig: the loaded rig (Pinocchio model and CasADi rigid-body terms, same URDF)
    drive: the drive train; its joint order must be the rig's
    smooth: build the smooth forms (friction tanh, smooth tension and saturation) for
        gradient-based fitting, instead of the exact ones (simulation)
    eps: smoothing speed of the friction laws [rad/s]
    """

    def __init__(
        self, rig: RigModel, drive: DriveTrain, smooth: bool = False, eps: float = SMOOTH_EPS
    ) -> None:
        if tuple(drive.coupling.joint_names) != tuple(rig.joint_names):
            raise ParameterError(
                f"drive train joints {drive.coupling.joint_names} differ from the rig's "
                f"{rig.joint_names}"
            )
        self.rig = rig
        self.drive = drive
        self.smooth = smooth
        self.eps = eps
        self.n = drive.n_joints
        self.m = drive.n_tendons
        self.has_current = not drive.motors[0].quasi_static
        self._f: ca.Function | None = None

    # ---- layouts -------------------------------------------------------------------

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names, in the order of q."""
        return tuple(self.rig.joint_names)

    @property
    def tendon_names(self) -> tuple[str, ...]:
        """Tendon (= motor) names, in the order of θ_m and u."""
        return tuple(self.drive.coupling.tendon_names)

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the entries of x."""
        names = [f"q.{j}" for j in self.joint_names] + [f"v.{j}" for j in self.joint_names]
        names += [f"theta_m.{t}" for t in self.tendon_names]
        names += [f"omega_m.{t}" for t in self.tendon_names]
        if self.has_current:
            names += [f"i.{t}" for t in self.tendon_names]
        return tuple(names)

    @property
    def state_units(self) -> tuple[str, ...]:
        """SI unit of each entry of x."""
        n, m = self.n, self.m
        units = ["rad"] * n + ["rad/s"] * n + ["rad"] * m + ["rad/s"] * m
        if self.has_current:
            units += ["A"] * m
        return tuple(units)

    @property
    def nx(self) -> int:
        """State dimension."""
        return len(self.state_names)

    @property
    def input_names(self) -> tuple[str, ...]:
        """Names of the entries of u (motor voltages [V])."""
        return tuple(f"u.{t}" for t in self.tendon_names)

    def split(self, x: Any) -> tuple[Any, Any, Any, Any, Any]:
        """(q, v, θ_m, ω_m, i) from x; i is None for L = 0 motors."""
        n, m = self.n, self.m
        q, v = x[:n], x[n : 2 * n]
        th, om = x[2 * n : 2 * n + m], x[2 * n + m : 2 * n + 2 * m]
        i = x[2 * n + 2 * m : 2 * n + 3 * m] if self.has_current else None
        return q, v, th, om, i

    def parameters(self) -> NamedVector:
        """The nominal parameter vector p, from the drive train's values."""
        rows: list[tuple[str, float, str]] = []
        for j, law in zip(self.joint_names, self.drive.joint_friction, strict=True):
            p = law.parameters()
            rows += [(f"joint.{j}.{k}", p[k], p.unit(k)) for k in p.names]
        for t, gm in zip(self.tendon_names, self.drive.motors, strict=True):
            rows.append((f"motor.{t}.coulomb", gm.motor.coulomb, "N m"))
            rows.append((f"motor.{t}.viscous", gm.motor.viscous, "N m s/rad"))
        for t, tlaw in zip(self.tendon_names, self.drive.tendons, strict=True):
            k, c, s = _tendon_values(tlaw)
            rows += [
                (f"tendon.{t}.k", k, "N/m"),
                (f"tendon.{t}.c", c, "N s/m"),
                (f"tendon.{t}.slack", s, "m"),
            ]
        return NamedVector.from_items(rows)

    def initial_state(
        self, q0: Sequence[float] | NDArray[np.float64] | None = None
    ) -> NDArray[np.float64]:
        """A state at rest at joint angles q0 [rad] (default home) with the motors at the
        angles that keep every tendon at its home stretch −e0."""
        q = np.zeros(self.n) if q0 is None else np.asarray(q0, dtype=float)
        th = (self.drive.coupling.R @ q) / self.drive.r_m
        parts = [q, np.zeros(self.n), th, np.zeros(self.m)]
        if self.has_current:
            parts.append(np.zeros(self.m))
        return np.concatenate(parts)

    # ---- the equations ----------------------------------------------------------------

    def _laws(self, p: Any) -> tuple[list[Any], list[GearMotor], list[TensionLaw]]:
        """Joint friction parameter slices, gearmotors and tension laws with p inserted."""
        idx = 0
        fric: list[Any] = []
        for law in self.drive.joint_friction:
            k = len(law.parameter_names)
            fric.append(p[idx : idx + k])
            idx += k
        gms: list[GearMotor] = []
        for gm in self.drive.motors:
            motor = with_fields(gm.motor, coulomb=p[idx], viscous=p[idx + 1])
            gms.append(with_fields(gm, motor=motor))
            idx += 2
        tls: list[TensionLaw] = []
        for tlaw in self.drive.tendons:
            tls.append(_tendon_with(tlaw, p[idx], p[idx + 1], p[idx + 2]))
            idx += 3
        return fric, gms, tls

    def terms(self, x: Any, u: Any, p: Any, forward_dynamics: Any) -> PlantTerms:
        """All plant quantities at (x [SI], u [V], p [SI]); ``forward_dynamics(q, v, τ)``
        returns v̇ [rad/s²] (CasADi terms or Pinocchio's aba)."""
        sym = isinstance(x, ca.SX | ca.MX)
        cat = ca.vertcat if sym else (lambda *a: np.array(a, dtype=float))
        q, v, th, om, i = self.split(x)
        fric, gms, tls = self._laws(p)
        R = self.drive.coupling.R
        r_m = self.drive.r_m
        e0 = self.drive.e0
        e = ca.mtimes(ca.DM(R), q) - r_m * th - e0 if sym else R @ q - r_m * th - e0
        ed = ca.mtimes(ca.DM(R), v) - r_m * om if sym else R @ v - r_m * om
        s = self.smooth
        tension = cat(
            *[
                (law.tension_smooth(e[k], ed[k]) if s else law.tension(e[k], ed[k]))
                for k, law in enumerate(tls)
            ]
        )
        elastic = cat(*[law.tension(e[k], 0.0) for k, law in enumerate(tls)])
        tau_t = -ca.mtimes(ca.DM(R.T), tension) if sym else -(R.T @ tension)
        jf = cat(
            *[
                law.torque_p(v[j], fric[j], smooth=s, eps=self.eps)
                for j, law in enumerate(self.drive.joint_friction)
            ]
        )
        qdd = forward_dynamics(q, v, tau_t + jf)
        volt = cat(*[gm.saturate(u[k], smooth=s) for k, gm in enumerate(gms)])
        if self.has_current:
            cur = i
            didt = cat(*[gm.current_derivative(volt[k], cur[k], om[k]) for k, gm in enumerate(gms)])
        else:
            cur = cat(*[gm.quasi_static_current(volt[k], om[k]) for k, gm in enumerate(gms)])
            didt = cat(*([0.0] * self.m))
        tau_out = cat(
            *[gm.output_torque(cur[k], om[k], smooth=s, eps=self.eps) for k, gm in enumerate(gms)]
        )
        tau_tm = r_m * tension
        wdd = (tau_out + tau_tm) / self.drive.output_inertia
        return PlantTerms(
            e,
            ed,
            tension,
            elastic,
            tau_t,
            jf,
            volt,
            cur,
            tau_out,
            tau_tm,
            qdd,
            wdd,
            didt,
            tuple(gms),
        )

    def xdot_expr(self, x: Any, u: Any, p: Any, t: PlantTerms | None = None) -> Any:
        """ẋ as a CasADi expression (or numpy array) from the plant terms."""
        _, v, _, om, _ = self.split(x)
        if t is None:
            t = self.terms(x, u, p, self._casadi_fd)
        parts = [v, t.qdd, om, t.wdd] + ([t.didt] if self.has_current else [])
        if isinstance(x, ca.SX | ca.MX):
            return ca.vertcat(*parts)
        return np.concatenate([np.asarray(a, dtype=float).ravel() for a in parts])

    def _casadi_fd(self, q: Any, v: Any, tau: Any) -> Any:
        return self.rig.casadi.forward_dynamics(q, v, tau)

    def ode(self) -> ca.Function:
        """The CasADi Function ``f(x, u, p) -> xdot`` (SX, code-generatable)."""
        if self._f is None:
            x = ca.SX.sym("x", self.nx)
            u = ca.SX.sym("u", self.m)
            p = ca.SX.sym("p", len(self.parameters()))
            self._f = ca.Function(
                "plant", [x, u, p], [self.xdot_expr(x, u, p)], ["x", "u", "p"], ["xdot"]
            )
        return self._f

    def outputs(self) -> ca.Function:
        """``g(x, u, p) -> (tension [N], current [A], voltage [V], joint_torque [N m])``."""
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.m)
        p = ca.SX.sym("p", len(self.parameters()))
        t = self.terms(x, u, p, self._casadi_fd)
        return ca.Function(
            "plant_outputs",
            [x, u, p],
            [t.tension, t.current, t.voltage, t.joint_torque],
            ["x", "u", "p"],
            ["tension", "current", "voltage", "joint_torque"],
        )

    def energy(self) -> ca.Function:
        """``E(x, p)`` [J]: the energy stored in the plant,

            E = ½ vᵀ M(q) v + V_g(q) + ½ Σ J_out ω_m² + Σ V_t(e_t) + ½ Σ L i²,

        kinetic and gravity of the links, kinetic of the motor output shafts (rotor
        reflected), tendon springs, armature inductance."""
        x = ca.SX.sym("x", self.nx)
        p = ca.SX.sym("p", len(self.parameters()))
        q, v, th, om, i = self.split(x)
        _, gms, tls = self._laws(p)
        m_q = self.rig.casadi.mass_matrix(q)
        e = ca.mtimes(ca.DM(self.drive.coupling.R), q) - self.drive.r_m * th - self.drive.e0
        springs = sum((law.energy(e[k]) for k, law in enumerate(tls)), ca.SX(0))
        kin_m = 0.5 * ca.dot(ca.DM(self.drive.output_inertia) * om, om)
        mag = 0.0
        if self.has_current:
            mag = 0.5 * sum((gm.motor.L * i[k] ** 2 for k, gm in enumerate(gms)), ca.SX(0))
        total = (
            0.5 * ca.dot(v, ca.mtimes(m_q, v))
            + self.rig.casadi.potential_energy(q)
            + kin_m
            + springs
            + mag
        )
        return ca.Function("energy", [x, p], [total], ["x", "p"], ["E"])

    def power_flows(self) -> ca.Function:
        """``P(x, u, p)`` [W]: electrical input Σ sat(u) i and every loss, in this order:
        (electrical, copper, conversion (Ke − Kt) i ω_r, motor_friction, gearbox,
        joint_friction, tendon_damping). Input minus losses is the rate of stored energy
        dE/dt (:meth:`energy`)."""
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.m)
        p = ca.SX.sym("p", len(self.parameters()))
        t = self.terms(x, u, p, self._casadi_fd)
        _, v, _, om, _ = self.split(x)
        flows = [
            gm.power_terms(t.voltage[k], t.current[k], om[k], smooth=self.smooth, eps=self.eps)
            for k, gm in enumerate(t.gearmotors)
        ]

        def total(name: str) -> Any:
            return sum((getattr(f, name) for f in flows), ca.SX(0))

        joint_loss = -ca.dot(t.joint_friction, v)
        tendon_loss = ca.dot(t.tension - t.elastic_tension, t.stretch_rate)
        names = ["electrical", "copper", "conversion", "motor_friction", "gearbox"]
        outs = [total(n) for n in names] + [joint_loss, tendon_loss]
        return ca.Function(
            "power_flows",
            [x, u, p],
            outs,
            ["x", "u", "p"],
            [*names, "joint_friction", "tendon_damping"],
        )

    def rhs_numpy(self, x: Any, u: Any, p: Any | None = None) -> NDArray[np.float64]:
        """Reference ẋ in numpy, the rigid-body part by Pinocchio's aba (for tests).

        x: state [SI]; u: voltages [V]; p: parameter values [SI] (default nominal)
        """
        pv = self.parameters().array if p is None else np.asarray(p, dtype=float)
        data = self.rig.data()
        model = self.rig.model

        def fd(q: Any, v: Any, tau: Any) -> Any:
            return pin.aba(
                model,
                data,
                np.asarray(q, dtype=float),
                np.asarray(v, dtype=float),
                np.asarray(tau, dtype=float),
            )

        xa = np.asarray(x, dtype=float)
        t = self.terms(xa, np.asarray(u, dtype=float), pv, fd)
        return np.asarray(self.xdot_expr(xa, u, pv, t), dtype=float)
