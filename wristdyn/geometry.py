"""Solid primitives and their mass properties.

A link's inertia is never typed in: it is computed from the solids the link is made
of (cylinders, tubes, boxes of a given material), so it is physically valid by
construction (positive definite, triangle inequality) and matches the visual geometry
that a viewer shows.

All primitives are axis-aligned in the link frame: a cylinder's axis is one of the
link's x, y or z axes. For a solid of mass m:

* solid cylinder, radius r, length h, about its axis: m r²/2; about a transverse
  axis through its centre: m (3 r² + h²)/12;
* tube (hollow cylinder), radii r_i < r_o: m (r_i² + r_o²)/2 and
  m (3 (r_i² + r_o²) + h²)/12;
* box, edges a, b, c along x, y, z: I_xx = m (b² + c²)/12 and cyclic.

Composition uses the parallel-axis theorem: I_C = Σ (I_k + m_k (|d_k|² 1 − d_k d_kᵀ)),
with d_k the offset of solid k's centre from the composite centre of mass C.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import ParameterError
from wristdyn.params import require_positive

Axis = Literal["x", "y", "z"]

#: densities of the materials the rigs are made of [kg/m³]
DENSITY: dict[str, float] = {
    "aluminium": 2700.0,  # 6061 alloy, handbook value
    "steel": 7850.0,  # thesis 4.3: "steel – 7850kg/m³"
    "brass": 8500.0,
    "plastic": 1200.0,
}

#: RGBA colours for the viewer, per material
COLOUR: dict[str, tuple[float, float, float, float]] = {
    "aluminium": (0.75, 0.77, 0.80, 1.0),
    "steel": (0.45, 0.47, 0.50, 1.0),
    "brass": (0.80, 0.65, 0.25, 1.0),
    "plastic": (0.15, 0.15, 0.17, 1.0),
}

_AXIS_INDEX = {"x": 0, "y": 1, "z": 2}
#: URDF cylinders lie along their local z; these rpy angles [rad] turn z onto x, y, z
_AXIS_RPY = {"x": (0.0, math.pi / 2, 0.0), "y": (-math.pi / 2, 0.0, 0.0), "z": (0.0, 0.0, 0.0)}


@dataclass(frozen=True)
class MassProperties:
    """Mass, centre of mass and inertia about the centre of mass, in a link frame.

    mass: [kg]
    com: centre of mass in the link frame [m], shape (3,)
    inertia: inertia tensor about the centre of mass, link axes [kg m²], shape (3, 3)
    """

    mass: float
    com: NDArray[np.float64]
    inertia: NDArray[np.float64]

    def about(self, point: NDArray[np.float64]) -> NDArray[np.float64]:
        """Inertia about a parallel frame at ``point`` [m]. Returns [kg m²], shape (3, 3)."""
        d = self.com - np.asarray(point, dtype=float)
        return self.inertia + self.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))


def _check_material(material: str) -> None:
    if material not in DENSITY:
        raise ParameterError(f"unknown material {material!r}; known: {', '.join(DENSITY)}")


@dataclass(frozen=True)
class Cylinder:
    """Solid cylinder (or tube when ``inner_radius > 0``) along a link axis.

    radius: outer radius [m]
    length: length along ``axis`` [m]
    axis: the link axis it lies along ("x", "y" or "z")
    center: centre in the link frame [m]
    material: key of :data:`DENSITY`
    inner_radius: bore radius [m], 0 for a solid cylinder
    """

    radius: float
    length: float
    axis: Axis
    center: tuple[float, float, float]
    material: str
    inner_radius: float = 0.0

    def __post_init__(self) -> None:
        require_positive("Cylinder", radius=self.radius, length=self.length)
        _check_material(self.material)
        if not 0.0 <= self.inner_radius < self.radius:
            raise ParameterError(
                f"Cylinder: inner_radius must be in [0, radius={self.radius}), "
                f"got {self.inner_radius!r}"
            )
        if self.axis not in _AXIS_INDEX:
            raise ParameterError(f"Cylinder: axis must be 'x', 'y' or 'z', got {self.axis!r}")

    @property
    def rpy(self) -> tuple[float, float, float]:
        """Roll-pitch-yaw [rad] that turns a URDF cylinder (along z) onto ``axis``."""
        return _AXIS_RPY[self.axis]

    def mass_properties(self) -> MassProperties:
        """Mass [kg], centre [m] and central inertia [kg m²] of the solid."""
        ro, ri, h = self.radius, self.inner_radius, self.length
        m = DENSITY[self.material] * math.pi * (ro**2 - ri**2) * h
        i_ax = 0.5 * m * (ro**2 + ri**2)
        i_tr = m * (3.0 * (ro**2 + ri**2) + h**2) / 12.0
        diag = [i_tr, i_tr, i_tr]
        diag[_AXIS_INDEX[self.axis]] = i_ax
        return MassProperties(m, np.array(self.center, dtype=float), np.diag(diag))


@dataclass(frozen=True)
class Box:
    """Solid rectangular box aligned with the link axes.

    size: edge lengths along x, y, z [m]
    center: centre in the link frame [m]
    material: key of :data:`DENSITY`
    """

    size: tuple[float, float, float]
    center: tuple[float, float, float]
    material: str

    def __post_init__(self) -> None:
        a, b, c = self.size
        require_positive("Box", size_x=a, size_y=b, size_z=c)
        _check_material(self.material)

    @property
    def rpy(self) -> tuple[float, float, float]:
        """Roll-pitch-yaw [rad]: boxes are never rotated."""
        return (0.0, 0.0, 0.0)

    def mass_properties(self) -> MassProperties:
        """Mass [kg], centre [m] and central inertia [kg m²] of the solid."""
        a, b, c = self.size
        m = DENSITY[self.material] * a * b * c
        diag = [m * (b**2 + c**2) / 12.0, m * (a**2 + c**2) / 12.0, m * (a**2 + b**2) / 12.0]
        return MassProperties(m, np.array(self.center, dtype=float), np.diag(diag))


Solid = Cylinder | Box


def compose(solids: tuple[Solid, ...]) -> MassProperties:
    """Mass properties of a rigid assembly of solids (parallel-axis theorem).

    solids: the solids, all in one link frame
    Returns the total mass [kg], composite centre of mass [m] and inertia about it [kg m²].
    """
    if not solids:
        raise ParameterError("compose: a link needs at least one solid")
    parts = [s.mass_properties() for s in solids]
    mass = sum(p.mass for p in parts)
    com = sum((p.mass * p.com for p in parts), start=np.zeros(3)) / mass
    inertia = sum((p.about(com) for p in parts), start=np.zeros((3, 3)))
    return MassProperties(mass, com, inertia)


def check_inertia(inertia: NDArray[np.float64], what: str, tol: float = 1e-12) -> None:
    """Raise :class:`ParameterError` unless an inertia tensor is physically valid.

    inertia: tensor about the centre of mass [kg m²], shape (3, 3)
    what: name of the body, for the message
    tol: relative tolerance on symmetry and on the triangle inequality
    Valid means symmetric, positive definite, and principal moments that satisfy the
    triangle inequality I_a + I_b >= I_c.
    """
    inertia = np.asarray(inertia, dtype=float)
    scale = float(np.max(np.abs(inertia))) or 1.0
    if inertia.shape != (3, 3) or not np.allclose(inertia, inertia.T, atol=tol * scale):
        raise ParameterError(f"{what}: inertia is not a symmetric 3x3 matrix: {inertia.tolist()}")
    eig = np.linalg.eigvalsh(inertia)
    if eig[0] <= 0:
        raise ParameterError(
            f"{what}: inertia is not positive definite (principal moments {eig.tolist()} kg m^2)"
        )
    if eig[0] + eig[1] < eig[2] * (1.0 - tol):
        raise ParameterError(
            f"{what}: principal moments {eig.tolist()} kg m^2 violate the triangle inequality"
        )
