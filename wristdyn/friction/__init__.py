"""Friction laws: one abstract base, pluggable laws, exact and smooth forms.

Every law returns the torque friction applies to the body [N m], opposing the velocity
(τ_f = −r(v); full statement in :mod:`wristdyn.friction.base`), evaluates on floats, numpy
arrays and CasADi symbols with the same code, and exposes its named parameters for fitting.

* :class:`CoulombViscous` — Coulomb + viscous + constant offset (linear, has a regressor)
* :class:`AsymmetricCoulombViscous` — separate coefficients for v > 0 and v < 0 (linear)
* :class:`Stribeck` — static level at rest decaying to kinetic, plus viscous
* :class:`LuGre` — bristle-state dynamic friction whose steady state is the Stribeck curve
* :class:`KarnoppStiction` — stick-slip law and step helper that hold a body exactly at rest
  in a fixed-step simulation

Rig-1 defaults (thesis 4.5): static 0.003 N m, kinetic 0.0023 N m at the rotor shaft.
"""

from wristdyn.friction._rig1 import RIG1_KINETIC, RIG1_STATIC
from wristdyn.friction.asymmetric import AsymmetricCoulombViscous
from wristdyn.friction.base import DEFAULT_EPS, FrictionLaw, LinearFrictionLaw
from wristdyn.friction.coulomb_viscous import CoulombViscous
from wristdyn.friction.lugre import LuGre
from wristdyn.friction.stiction import KarnoppStiction, StickSlipStep
from wristdyn.friction.stribeck import Stribeck, stribeck_level

__all__ = [
    "DEFAULT_EPS",
    "RIG1_KINETIC",
    "RIG1_STATIC",
    "AsymmetricCoulombViscous",
    "CoulombViscous",
    "FrictionLaw",
    "KarnoppStiction",
    "LinearFrictionLaw",
    "LuGre",
    "StickSlipStep",
    "Stribeck",
    "stribeck_level",
]
