"""The rigs of the thesis, one frozen parameter dataclass each, and a registry by name."""

from __future__ import annotations

from wristdyn.exceptions import UnknownNameError
from wristdyn.rigs.description import Joint, Link, RigDescription
from wristdyn.rigs.spherical_wrist_3dof import SphericalWrist3Dof
from wristdyn.rigs.tendon_rig_1dof import TendonRig1Dof

Rig = TendonRig1Dof | SphericalWrist3Dof

#: every built-in rig by name, with its default parameters
RIGS: dict[str, type[TendonRig1Dof] | type[SphericalWrist3Dof]] = {
    "tendon_rig_1dof": TendonRig1Dof,
    "spherical_wrist_3dof": SphericalWrist3Dof,
}


def get_rig(name: str) -> Rig:
    """The default parameter set of a built-in rig.

    name: rig name, one of :data:`RIGS`
    Raises :class:`UnknownNameError` listing the known names.
    """
    try:
        return RIGS[name]()
    except KeyError:
        raise UnknownNameError(f"unknown rig {name!r}; known rigs: {', '.join(RIGS)}") from None


__all__ = [
    "RIGS",
    "Joint",
    "Link",
    "Rig",
    "RigDescription",
    "SphericalWrist3Dof",
    "TendonRig1Dof",
    "get_rig",
]
