"""Models to identify: a generic 1-DOF drive, and the plant ODE of each rig.

Every model is a continuous ODE ``ẋ = f(x, u, p, w)`` written in CasADi, with

* x: state [SI]; the first ``n_q`` entries are positions q, the next ``n_q`` velocities v
* u: actuator inputs (``n_u``): the force/torque of a drive [N m or N], the motor voltages
  of a rig plant [V]
* p: the full named parameter vector (:meth:`IdentificationModel.parameters`); a fit frees
  some names and keeps the others at their nominal values
* w: a known external load at each position coordinate [N m or N], added to the actuation

:class:`DriveModel` — one rigid body on a revolute (q [rad], force [N m]) or prismatic
(q [m], force [N]) axis, mass or inertia ``inertia`` [kg m² or kg], with a friction law::

    inertia·v̇ = u + w + τ_f(v; p_f),       τ_f = −r(v)   (sign: wristdyn.friction.base)

so the measured force obeys ``u + w = inertia·a + r(v)``, with r(v) e.g.
``viscous·v + coulomb·sign(v) + offset``. The friction variants are the laws of
:mod:`wristdyn.friction` (:data:`FRICTION_VARIANTS`); names in the parameter vector are
``inertia`` and the law's own (``viscous``, ``coulomb``, ``offset``, ``viscous_pos``, ...).
LuGre adds its bristle state z to x. Fits use the smooth form of the law
(``tanh(v/eps)`` for ``sign(v)``, smoothing speed ``eps``).

:class:`PlantModel` — the rig plant of :mod:`wristdyn.plant` (smooth form) with its whole
parameter vector (``joint.<j>.<name>``, ``motor.<t>.coulomb``, ``tendon.<t>.k``, ...);
by default the joint and motor friction are free and the tendon parameters fixed.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Literal

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import ParameterError, SpecError, UnknownNameError
from wristdyn.friction import (
    AsymmetricCoulombViscous,
    CoulombViscous,
    FrictionLaw,
    LinearFrictionLaw,
    LuGre,
    Stribeck,
)
from wristdyn.params import NamedVector, require_positive

#: friction variant name (CLI ``--friction``) -> law class
FRICTION_VARIANTS: dict[str, type[FrictionLaw]] = {
    "coulomb-viscous": CoulombViscous,
    "asymmetric": AsymmetricCoulombViscous,
    "stribeck": Stribeck,
    "lugre": LuGre,
}

#: rotational SI unit -> translational SI unit, for prismatic drives
_PRISMATIC_UNITS = {
    "kg m^2": "kg",
    "N m s/rad": "N s/m",
    "N m": "N",
    "rad/s": "m/s",
    "N m/rad": "N/m",
    "rad": "m",
    "1": "1",
}

Kind = Literal["revolute", "prismatic"]

FloatArray = NDArray[np.floating[Any]]


def friction_law(variant: str, **values: float) -> FrictionLaw:
    """The friction law of a variant name with some parameter values.

    variant: one of :data:`FRICTION_VARIANTS` (``"coulomb-viscous"``, ``"asymmetric"``,
        ``"stribeck"``, ``"lugre"``)
    values: parameter values by name [SI, rotational units]; the others keep the law's
        defaults
    Raises :class:`SpecError` naming the variant and the valid choices.
    """
    try:
        cls = FRICTION_VARIANTS[variant]
    except KeyError:
        raise SpecError(
            f"unknown friction variant {variant!r}; choices: {', '.join(FRICTION_VARIANTS)}"
        ) from None
    unknown = sorted(set(values) - set(cls.parameter_names))
    if unknown:
        raise UnknownNameError(
            f"friction {variant!r} has no parameter(s) {unknown}; "
            f"parameters: {', '.join(cls.parameter_names)}"
        )
    return cls(**values)


class IdentificationModel(ABC):
    """An ODE ``ẋ = f(x, u, p, w)`` whose named parameters can be fitted (module doc)."""

    #: short name for reports, e.g. ``"drive(coulomb-viscous)"``
    name: str

    @property
    @abstractmethod
    def n_q(self) -> int:
        """Number of position coordinates (joints)."""

    @property
    @abstractmethod
    def n_u(self) -> int:
        """Number of actuator inputs."""

    @property
    @abstractmethod
    def state_names(self) -> tuple[str, ...]:
        """Names of the entries of x (positions first, then velocities)."""

    @property
    def nx(self) -> int:
        """State dimension."""
        return len(self.state_names)

    @property
    @abstractmethod
    def position_names(self) -> tuple[str, ...]:
        """Names of the position coordinates (joint names)."""

    @property
    @abstractmethod
    def position_unit(self) -> str:
        """SI unit of positions: ``"rad"`` or ``"m"``."""

    @property
    def velocity_unit(self) -> str:
        """SI unit of velocities: ``"rad/s"`` or ``"m/s"``."""
        return f"{self.position_unit}/s"

    @property
    @abstractmethod
    def input_unit(self) -> str:
        """SI unit of the inputs u: ``"N m"``, ``"N"`` or ``"V"``."""

    @property
    @abstractmethod
    def load_unit(self) -> str:
        """SI unit of the external load w: ``"N m"`` or ``"N"``."""

    @abstractmethod
    def parameters(self) -> NamedVector:
        """The full nominal parameter vector p [SI]."""

    @abstractmethod
    def default_free(self) -> tuple[str, ...]:
        """Names freed by default in a fit."""

    @abstractmethod
    def rhs(self, x: Any, u: Any, p: Any, w: Any) -> Any:
        """ẋ [state units/s] as a CasADi expression of x, u [input unit], p [SI] and
        w [load unit] (all CasADi columns)."""

    def position(self, x: Any) -> Any:
        """Positions q from x [rad or m]."""
        return x[: self.n_q]

    def velocity(self, x: Any) -> Any:
        """Velocities v from x [rad/s or m/s]."""
        return x[self.n_q : 2 * self.n_q]

    @abstractmethod
    def initial_state(
        self, q0: Sequence[float] | FloatArray, v0: Sequence[float] | FloatArray
    ) -> FloatArray:
        """A state at positions q0 [rad or m] and velocities v0 [rad/s or m/s], every other
        state at its rest value."""

    @abstractmethod
    def structure_key(self) -> tuple[Any, ...]:
        """What the CasADi expressions depend on apart from p (law types, kind, smoothing,
        rig): models with equal keys build identical Functions."""

    @cached_property
    def ode(self) -> ca.Function:
        """``f(x, u, p, w) -> xdot`` as a CasADi SX Function."""
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.n_u)
        p = ca.SX.sym("p", len(self.parameters()))
        w = ca.SX.sym("w", self.n_q)
        return ca.Function(
            "ident_ode", [x, u, p, w], [self.rhs(x, u, p, w)], ["x", "u", "p", "w"], ["xdot"]
        )

    def fastest_rate(self, p: FloatArray | None = None) -> float:
        """Largest |eigenvalue| of ∂f/∂x at rest at the home position [1/s], with zero input
        and load: the rate an explicit integrator must resolve (smooth friction included)."""
        pv = self.parameters().array if p is None else np.asarray(p, dtype=float)
        x = ca.SX.sym("x", self.nx)
        jac = ca.Function(
            "ident_rate_jac", [x], [ca.jacobian(self.ode(x, ca.DM.zeros(self.n_u), pv, 0.0), x)]
        )
        x0 = self.initial_state(np.zeros(self.n_q), np.zeros(self.n_q))
        a = np.array(jac(x0), dtype=float)
        return float(np.max(np.abs(np.linalg.eigvals(a))))


@dataclass(frozen=True, eq=False)
class DriveModel(IdentificationModel):
    """A 1-DOF drive: one rigid body on one axis with a friction law (module doc).

    friction: the friction law (its values are the nominal parameters); rotational units
        [N m, N m s/rad, rad/s] are read as [N, N s/m, m/s] for a prismatic drive
    inertia: moment of inertia [kg m²] (revolute) or mass [kg] (prismatic), > 0
    kind: ``"revolute"`` (q [rad], force [N m]) or ``"prismatic"`` (q [m], force [N])
    eps: smoothing speed of the friction law's smooth form [rad/s or m/s], > 0
    smooth: use the smooth form (fitting); False gives the exact law (simulation only)

    Math: inertia·v̇ = u + w + τ_f(v); LuGre: ż = v − sigma0·|v|·z/g(v) and
    τ_f = −(sigma0·z + sigma1·ż + sigma2·v).
    """

    friction: FrictionLaw = field(default_factory=lambda: CoulombViscous(0.05, 0.2, 0.03))
    inertia: float = 0.01
    kind: Kind = "revolute"
    eps: float = 0.02
    smooth: bool = True

    def __post_init__(self) -> None:
        require_positive("DriveModel", inertia=self.inertia, eps=self.eps)
        if self.kind not in ("revolute", "prismatic"):
            raise ParameterError(
                f"DriveModel: kind must be 'revolute' or 'prismatic', got {self.kind!r}"
            )
        if not isinstance(self.friction, FrictionLaw):
            raise ParameterError(
                f"DriveModel: friction must be a FrictionLaw, got {type(self.friction).__name__}"
            )

    @property
    def name(self) -> str:  # type: ignore[override]
        """``"drive(<variant>)"`` or ``"prismatic-drive(<variant>)"``."""
        return f"{'prismatic-' if self.kind == 'prismatic' else ''}drive({self.variant})"

    @property
    def variant(self) -> str:
        """The friction variant name (a key of :data:`FRICTION_VARIANTS`)."""
        for k, cls in FRICTION_VARIANTS.items():
            if type(self.friction) is cls:
                return k
        return type(self.friction).__name__

    @property
    def is_lugre(self) -> bool:
        """True if the friction law has the LuGre bristle state."""
        return isinstance(self.friction, LuGre)

    @property
    def is_linear(self) -> bool:
        """True if the inverse model is linear in the parameters (IDIM by least squares)."""
        return isinstance(self.friction, LinearFrictionLaw)

    def structure_key(self) -> tuple[Any, ...]:
        return (
            "drive",
            type(self.friction).__name__,
            repr(self.friction),
            self.kind,
            self.eps,
            self.smooth,
        )

    @property
    def n_q(self) -> int:
        return 1

    @property
    def n_u(self) -> int:
        return 1

    @property
    def state_names(self) -> tuple[str, ...]:
        return ("q", "v", "z") if self.is_lugre else ("q", "v")

    @property
    def position_names(self) -> tuple[str, ...]:
        return ("q",)

    @property
    def position_unit(self) -> str:
        return "rad" if self.kind == "revolute" else "m"

    @property
    def input_unit(self) -> str:
        return "N m" if self.kind == "revolute" else "N"

    @property
    def load_unit(self) -> str:
        return self.input_unit

    def unit(self, rotational: str) -> str:
        """The SI unit of this drive for a rotational unit string (identity if revolute)."""
        if self.kind == "revolute":
            return rotational
        return _PRISMATIC_UNITS.get(rotational, rotational)

    def parameters(self) -> NamedVector:
        """``inertia`` then the friction law's parameters, in this drive's units."""
        fp = self.friction.parameters()
        names = ("inertia", *fp.names)
        units = (self.unit("kg m^2"), *(self.unit(u) for u in fp.units))
        return NamedVector(names, [self.inertia, *fp.array], units)

    def default_free(self) -> tuple[str, ...]:
        """Every parameter except the Stribeck exponent (kept at its nominal value)."""
        return tuple(n for n in self.parameters().names if n != "stribeck_exponent")

    def friction_torque(self, v: Any, p_friction: Any, z: Any = None) -> tuple[Any, Any]:
        """(τ_f [N m or N], ż [rad/s] or None) at velocity v for friction parameters
        p_friction (the law's order) [SI]; z: LuGre bristle state [rad]."""
        law = self.friction
        if isinstance(law, LuGre):
            zd = law.z_dot(v, z, p_friction)
            return law.dynamic_torque(v, z, zd, p_friction), zd
        return law.torque_p(v, p_friction, smooth=self.smooth, eps=self.eps), None

    def rhs(self, x: Any, u: Any, p: Any, w: Any) -> Any:
        v = x[1]
        pf = ca.vertcat(*[p[i] for i in range(1, len(self.parameters()))])
        tau, zd = self.friction_torque(v, pf, x[2] if self.is_lugre else None)
        vdot = (u[0] + w[0] + tau) / p[0]
        parts = [v, vdot] + ([zd] if zd is not None else [])
        return ca.vertcat(*parts)

    def initial_state(
        self, q0: Sequence[float] | FloatArray, v0: Sequence[float] | FloatArray
    ) -> FloatArray:
        q = float(np.asarray(q0, dtype=float).reshape(-1)[0])
        v = float(np.asarray(v0, dtype=float).reshape(-1)[0])
        return np.array([q, v, 0.0]) if self.is_lugre else np.array([q, v])

    def with_parameters(self, values: Mapping[str, float]) -> DriveModel:
        """A copy with some parameters replaced by name [SI]."""
        unknown = sorted(set(values) - set(self.parameters().names))
        if unknown:
            raise UnknownNameError(
                f"unknown parameter(s) {unknown}; known: {', '.join(self.parameters().names)}"
            )
        inertia = float(values.get("inertia", self.inertia))
        fvals = {k: float(v) for k, v in values.items() if k != "inertia"}
        fp = self.friction.parameters()
        law = type(self.friction).from_parameters(fp.replace(**fvals))
        return DriveModel(law, inertia, self.kind, self.eps, self.smooth)


class PlantModel(IdentificationModel):
    """A rig's plant ODE (smooth form) as an identification model.

    rig: rig name, one of ``wristdyn.rigs.RIGS`` (``"tendon_rig_1dof"``,
        ``"spherical_wrist_3dof"``)
    eps: smoothing speed of the friction laws [rad/s]

    x: the plant state (q, v, θ_m, ω_m, i) [SI]; u: motor voltages [V]; w: external joint
    torques [N m] added to the tendon torques; p: the plant's named parameter vector.
    """

    def __init__(self, rig: str, eps: float = 1e-2) -> None:
        from wristdyn.model import load_rig
        from wristdyn.plant import Plant
        from wristdyn.rigs import get_rig

        require_positive("PlantModel", eps=eps)
        self.rig = rig
        self.eps = eps
        self.plant = Plant(load_rig(rig), get_rig(rig).drive_train(), smooth=True, eps=eps)
        self.name = rig

    def structure_key(self) -> tuple[Any, ...]:
        return ("plant", self.rig, self.eps)

    @property
    def n_q(self) -> int:
        return self.plant.n

    @property
    def n_u(self) -> int:
        return self.plant.m

    @property
    def state_names(self) -> tuple[str, ...]:
        return self.plant.state_names

    @property
    def position_names(self) -> tuple[str, ...]:
        return self.plant.joint_names

    @property
    def position_unit(self) -> str:
        return "rad"

    @property
    def input_unit(self) -> str:
        return "V"

    @property
    def load_unit(self) -> str:
        return "N m"

    def parameters(self) -> NamedVector:
        return self.plant.parameters()

    def default_free(self) -> tuple[str, ...]:
        """Joint and motor friction, except Stribeck velocity and exponent."""
        skip = (".stribeck_velocity", ".stribeck_exponent")
        return tuple(
            n
            for n in self.parameters().names
            if n.startswith(("joint.", "motor.")) and not n.endswith(skip)
        )

    def rhs(self, x: Any, u: Any, p: Any, w: Any) -> Any:
        fd = self.plant.rig.casadi.forward_dynamics

        def loaded(q: Any, v: Any, tau: Any) -> Any:
            return fd(q, v, tau + w)

        terms = self.plant.terms(x, u, p, loaded)
        return self.plant.xdot_expr(x, u, p, terms)

    def initial_state(
        self, q0: Sequence[float] | FloatArray, v0: Sequence[float] | FloatArray
    ) -> FloatArray:
        x = self.plant.initial_state(np.asarray(q0, dtype=float).reshape(-1))
        v = np.asarray(v0, dtype=float).reshape(-1)
        n, m = self.n_q, self.n_u
        x[n : 2 * n] = v
        x[2 * n + m : 2 * n + 2 * m] = self.plant.drive.motor_speed_for_joint_speed(v)
        return x

    def antagonistic_mixing(self) -> FloatArray:
        """Map joint commands to motor voltages: +1 for tendon ``<joint>+``, −1 for
        ``<joint>-`` (m × n) [1], the pairing the rigs' calibration uses."""
        mix = np.zeros((self.n_u, self.n_q))
        for t, name in enumerate(self.plant.tendon_names):
            joint, sign = name[:-1], name[-1]
            if joint in self.position_names and sign in "+-":
                mix[t, self.position_names.index(joint)] = 1.0 if sign == "+" else -1.0
        return mix


def make_model(name: str, friction: str = "coulomb-viscous", **kwargs: Any) -> IdentificationModel:
    """A model by name: ``"drive"`` (revolute), ``"prismatic-drive"``, or a rig name.

    name: ``"drive"``, ``"prismatic-drive"``, ``"tendon_rig_1dof"``, ``"spherical_wrist_3dof"``
    friction: friction variant of a drive (see :data:`FRICTION_VARIANTS`)
    kwargs: ``inertia`` [kg m² or kg], ``eps`` [rad/s or m/s] and friction values [SI]
    """
    from wristdyn.rigs import RIGS

    if name in ("drive", "revolute-drive", "prismatic-drive"):
        kind: Kind = "prismatic" if name == "prismatic-drive" else "revolute"
        inertia = float(kwargs.pop("inertia", 0.01))
        eps = float(kwargs.pop("eps", 0.02))
        return DriveModel(friction_law(friction, **kwargs), inertia, kind, eps)
    if name in RIGS:
        return PlantModel(name, **kwargs)
    raise SpecError(f"unknown model {name!r}; choices: drive, prismatic-drive, {', '.join(RIGS)}")
