"""The abstract friction law that every law in :mod:`wristdyn.friction` follows.

Sign convention (the one used by every law in this package)
-----------------------------------------------------------
``torque(v)`` returns the torque that friction APPLIES to the moving body [N m], positive in
the same direction as the velocity ``v`` [rad/s]. It opposes motion, so for a law without a
constant offset ``torque(v) * v <= 0``. Every law is written as

    τ_f(v) = −r(v),

where ``r(v)`` is the resistive torque in the usual identification form, e.g.
``r(v) = viscous·v + coulomb·sign(v) + offset``. A plant adds it to the other torques:

    J·dv/dt = τ_applied + τ_f(v),

and a measured motor torque obeys ``τ_motor = J·dv/dt − τ_f(v) = J·dv/dt + r(v)``.
A positive ``offset`` therefore acts like a constant load in the −v direction.

Exact and smooth forms
----------------------
The exact form uses ``sign(v)`` with ``sign(0) = 0`` (simulation). The smooth form
(``smooth=True``, for gradient-based fitting) replaces ``sign(v)`` by ``tanh(v/eps)``, where
``eps`` [rad/s] is the smoothing velocity: the two agree to within a relative
``1 − tanh(|v|/eps)`` of the Coulomb level, i.e. ≤ 4.2e-9 once ``|v| > 10·eps``.

Parameters
----------
Every law has an ordered set of named parameters (:attr:`FrictionLaw.parameter_names`),
in SI: torques [N m], viscous coefficients [N m s/rad], velocities [rad/s].
:meth:`FrictionLaw.parameters` returns them as a :class:`~wristdyn.params.NamedVector`;
:meth:`FrictionLaw.torque_p` evaluates the law with the parameters passed in as values or
CasADi symbols in that order, so a fit can make them decision variables.
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, Self

from wristdyn.exceptions import ParameterError, UnknownNameError
from wristdyn.params import NamedVector
from wristdyn.symbolic import Value

#: default smoothing velocity of the smooth forms [rad/s]
DEFAULT_EPS = 1e-3


@dataclass(frozen=True)
class FrictionLaw(ABC):
    """A friction law τ_f(v) [N m] of the velocity v [rad/s] (sign convention: module doc).

    Subclasses are frozen dataclasses whose parameter fields are declared with
    :func:`wristdyn.params.sourced` and listed, in order, in :attr:`parameter_names`; other
    fields are numerical settings (e.g. a velocity band) that are not fitted.
    """

    #: parameter field names in the order of :meth:`parameters` and :meth:`torque_p`
    parameter_names: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def parameter_units(cls) -> tuple[str, ...]:
        """SI unit of each parameter, in :attr:`parameter_names` order."""
        by_name = {f.name: f for f in dataclasses.fields(cls)}
        return tuple(str(by_name[n].metadata["unit"]) for n in cls.parameter_names)

    def parameter_values(self) -> tuple[float, ...]:
        """The parameter values in :attr:`parameter_names` order [SI units]."""
        return tuple(float(getattr(self, n)) for n in self.parameter_names)

    def parameters(self) -> NamedVector:
        """The law's parameters with names and SI units [N m, N m s/rad, rad/s, ...]."""
        return NamedVector(self.parameter_names, self.parameter_values(), self.parameter_units())

    @classmethod
    def from_parameters(cls, p: NamedVector, **settings: Any) -> Self:
        """Build the law from a parameter vector (inverse of :meth:`parameters`).

        p: named parameters; must hold exactly :attr:`parameter_names` (any order) with
            the units of :meth:`parameter_units` [SI]
        settings: values for non-parameter fields (e.g. ``velocity_band`` [rad/s]); the
            others keep their defaults
        Raises :class:`UnknownNameError` for missing or extra names and
        :class:`ParameterError` for a wrong unit or an invalid value.
        """
        expected = set(cls.parameter_names)
        missing = [n for n in cls.parameter_names if n not in p.names]
        extra = [n for n in p.names if n not in expected]
        if missing or extra:
            raise UnknownNameError(
                f"{cls.__name__}.from_parameters: missing {missing}, unexpected {extra}; "
                f"expected {', '.join(cls.parameter_names)}"
            )
        for name, unit in zip(cls.parameter_names, cls.parameter_units(), strict=True):
            if p.unit(name) != unit:
                raise ParameterError(
                    f"{cls.__name__}.from_parameters: {name} has unit {p.unit(name)!r}, "
                    f"expected {unit!r}"
                )
        overlap = set(settings) & expected
        if overlap:
            raise ParameterError(
                f"{cls.__name__}.from_parameters: {sorted(overlap)} are parameters, not settings"
            )
        return cls(**{n: p[n] for n in cls.parameter_names}, **settings)

    def torque(self, v: Value, smooth: bool = False, eps: float = DEFAULT_EPS) -> Value:
        """Friction torque applied to the body [N m] (opposes v; sign convention: module doc).

        v: velocity [rad/s]; float, numpy array or CasADi SX/MX/DM (result has its shape)
        smooth: False for the exact form (sign, sign(0) = 0), True for tanh(v/eps)
        eps: smoothing velocity of the smooth form [rad/s], > 0
        """
        return self.torque_p(v, self.parameter_values(), smooth=smooth, eps=eps)

    @abstractmethod
    def torque_p(self, v: Value, p: Any, smooth: bool = False, eps: float = DEFAULT_EPS) -> Value:
        """Friction torque [N m] with the parameters given as arguments (for fitting).

        v: velocity [rad/s]; float, numpy array or CasADi expression
        p: parameter values in :attr:`parameter_names` order [SI]: numpy array, sequence,
            CasADi column (SX/MX symbols: decision variables) or a NamedVector (by name).
            The instance's own parameter values are not used; its settings are.
        smooth, eps: as in :meth:`torque` (eps [rad/s])
        With numeric v and symbolic p the result is a CasADi column over the samples.
        """


@dataclass(frozen=True)
class LinearFrictionLaw(FrictionLaw):
    """A friction law linear in its parameters: τ_f(v) = Y(v) · p."""

    @abstractmethod
    def regressor(self, v: Value, smooth: bool = False, eps: float = DEFAULT_EPS) -> Value:
        """Regressor Y(v) with ``torque_p(v, p) = Y(v) @ p`` [N m per unit of each parameter].

        v: velocity samples [rad/s]; numpy (flattened to N samples) or a CasADi column
        smooth, eps: as in :meth:`FrictionLaw.torque` (eps [rad/s])
        Returns an (N, n_parameters) array (CasADi matrix for CasADi v), columns in
        :attr:`parameter_names` order.
        """
