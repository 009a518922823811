"""Kinematic-tree description of a rig: links made of solids, joints between them.

This is the neutral form a rig's parameter dataclass produces and the URDF generator
writes. It holds no physics of its own: mass properties come from the solids
(:mod:`wristdyn.geometry`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from wristdyn.exceptions import ParameterError
from wristdyn.geometry import MassProperties, Solid, check_inertia, compose

JointType = Literal["revolute", "continuous", "prismatic", "fixed"]


@dataclass(frozen=True)
class Link:
    """A rigid link.

    name: link name (URDF ``<link name>``)
    solids: the solids it is made of, in the link frame; they give both its inertia
        and its visual geometry. Empty only for a massless frame (e.g. the world).
    """

    name: str
    solids: tuple[Solid, ...] = ()

    def mass_properties(self) -> MassProperties:
        """Mass [kg], centre of mass [m] and central inertia [kg m²] of the link."""
        return compose(self.solids)


@dataclass(frozen=True)
class Joint:
    """A joint from ``parent`` to ``child``.

    name: joint name
    type: "revolute", "continuous", "prismatic" or "fixed"
    parent, child: link names
    xyz: origin of the child frame in the parent frame [m]
    rpy: orientation of the child frame, roll-pitch-yaw [rad]
    axis: unit joint axis in the child frame (ignored for fixed joints)
    lower, upper: position limits [rad] or [m] (revolute/prismatic)
    effort: effort limit [N m] or [N]
    velocity: speed limit [rad/s] or [m/s]
    """

    name: str
    type: JointType
    parent: str
    child: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    effort: float = 0.0
    velocity: float = 0.0


@dataclass(frozen=True)
class RigDescription:
    """A rig as a tree of links and joints, rooted at ``links[0]`` (the fixed base).

    name: robot name
    kind: "serial" or "spherical"; a spherical rig's revolute axes must all meet at one
        point in every pose (checked when a URDF is loaded)
    links, joints: the tree
    """

    name: str
    kind: Literal["serial", "spherical"]
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]

    def __post_init__(self) -> None:
        names = [lk.name for lk in self.links]
        if len(set(names)) != len(names):
            raise ParameterError(f"{self.name}: duplicate link names in {names}")
        for j in self.joints:
            for end in (j.parent, j.child):
                if end not in names:
                    raise ParameterError(
                        f"{self.name}: joint {j.name!r} refers to unknown link {end!r}"
                    )
            if j.type != "fixed" and not np.isclose(np.linalg.norm(j.axis), 1.0, atol=1e-12):
                raise ParameterError(f"{self.name}: joint {j.name!r} axis {j.axis} is not unit")
        for lk in self.links:
            if lk.solids:
                check_inertia(lk.mass_properties().inertia, f"{self.name} link {lk.name!r}")

    @property
    def moving_joints(self) -> tuple[Joint, ...]:
        """The non-fixed joints, in tree order."""
        return tuple(j for j in self.joints if j.type != "fixed")
