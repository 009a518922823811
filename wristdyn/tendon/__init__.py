"""Tendon transmission: coupling matrix, routings, tension laws, cross-coupling.

The coupling algebra (stated once, in :mod:`wristdyn.tendon.coupling`):
stretch e = R q − r_m θ_m − e0 [m], tensions T ≥ 0 [N] from a tension-only law, joint
torques τ_q = −Rᵀ T [N m], motor-side torques τ_m = r_m T [N m].

Modules:

* :mod:`~wristdyn.tendon.coupling` — :class:`CouplingMatrix` (validation, force
  closure, pretension null space, least tensions);
* :mod:`~wristdyn.tendon.routing` — R from pulley/idler wraps, the rigs' routings;
* :mod:`~wristdyn.tendon.tendon` — tension laws: cable with slack, cable with TSAS;
* :mod:`~wristdyn.tendon.analysis` — static and kinematic cross-coupling.
"""

from wristdyn.tendon.analysis import (
    coupling_sweep,
    joint_stiffness,
    kinematic_coupling,
    local_stiffness,
    locked_motor_equilibrium,
    pair_kinematic_coupling,
    pair_motion,
    static_coupling,
)
from wristdyn.tendon.coupling import CouplingMatrix, coupling_matrix
from wristdyn.tendon.routing import (
    PulleyRouting,
    TendonRoute,
    TendonRouting,
    Wrap,
    antagonistic_pair_1dof,
    spherical_wrist_routing,
)
from wristdyn.tendon.tendon import (
    DYNEEMA_BRAID_MODULUS,
    STEEL_7X19_MODULUS,
    TendonParams,
    TensionLaw,
    TSASTendon,
    offsets,
    tensions,
    total_energy,
)

__all__ = [
    "DYNEEMA_BRAID_MODULUS",
    "STEEL_7X19_MODULUS",
    "CouplingMatrix",
    "PulleyRouting",
    "TSASTendon",
    "TendonParams",
    "TendonRoute",
    "TendonRouting",
    "TensionLaw",
    "Wrap",
    "antagonistic_pair_1dof",
    "coupling_matrix",
    "coupling_sweep",
    "joint_stiffness",
    "kinematic_coupling",
    "local_stiffness",
    "locked_motor_equilibrium",
    "offsets",
    "pair_kinematic_coupling",
    "pair_motion",
    "spherical_wrist_routing",
    "static_coupling",
    "tensions",
    "total_energy",
]
