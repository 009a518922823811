"""Grids over a rig's workspace (its joint-limit box) for coupling maps.

For a serial chain on a fixed base the rigid-body terms M(q), b(q, v) do not depend on
the first joint's angle q_1 (turning the whole chain about its base axis changes no
relative pose), and when that axis is parallel to gravity (the wrist's Y axis is
vertical) neither does g(q). :func:`workspace_grid` therefore offers a grid over the
distal joints with the first one at a fixed angle, as well as the full box.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import ParameterError
from wristdyn.model import RigModel

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class WorkspaceGrid:
    """A rectangular grid of joint configurations.

    joint_names: the joints, in the order of q
    axes: one array of angles per joint [rad] (a single value for a joint held fixed)
    """

    joint_names: tuple[str, ...]
    axes: tuple[FloatArray, ...]

    @property
    def shape(self) -> tuple[int, ...]:
        """Number of values per joint."""
        return tuple(a.size for a in self.axes)

    @property
    def points(self) -> FloatArray:
        """All configurations q [rad], shape (∏ shape, n), last joint fastest."""
        mesh = np.meshgrid(*self.axes, indexing="ij")
        return np.stack([m.reshape(-1) for m in mesh], axis=1)

    def reshape(self, values: FloatArray) -> FloatArray:
        """Values with one leading entry per point, reshaped to the grid (shape + rest)."""
        v = np.asarray(values)
        return v.reshape(self.shape + v.shape[1:])


def workspace_grid(
    rig: RigModel,
    n: int | Sequence[int] = 9,
    margin: float = 0.0,
    fixed: dict[str, float] | None = None,
) -> WorkspaceGrid:
    """Evenly spaced grid over the joint-limit box of ``rig``.

    rig: the loaded rig (its limits rig.lower/rig.upper [rad])
    n: points per joint (an int for all, or one per joint) [1], ≥ 1
    margin: distance kept from every limit [rad], ≥ 0
    fixed: joints held at one angle {name: angle [rad]} (e.g. ``{"Y": 0.0}`` for the
        wrist, whose dynamics do not depend on q_Y)
    Returns a :class:`WorkspaceGrid`.
    """
    names = tuple(rig.joint_names)
    counts = [int(n)] * len(names) if isinstance(n, int) else [int(c) for c in n]
    if len(counts) != len(names) or min(counts) < 1:
        raise ParameterError(
            f"workspace_grid: n must be >= 1 per joint ({len(names)} joints), got {n!r}"
        )
    if not np.isfinite(margin) or margin < 0:
        raise ParameterError(f"workspace_grid: margin must be >= 0, got {margin!r} [rad]")
    fixed = dict(fixed or {})
    unknown = [k for k in fixed if k not in names]
    if unknown:
        raise ParameterError(f"workspace_grid: unknown joints {unknown}; known: {list(names)}")
    lo = np.where(np.isfinite(rig.lower), rig.lower, -np.pi) + margin
    hi = np.where(np.isfinite(rig.upper), rig.upper, np.pi) - margin
    axes = []
    for k, name in enumerate(names):
        if name in fixed:
            axes.append(np.array([float(fixed[name])]))
        elif counts[k] == 1:
            axes.append(np.array([0.5 * (lo[k] + hi[k])]))
        else:
            if hi[k] <= lo[k]:
                raise ParameterError(
                    f"workspace_grid: margin {margin!r} rad leaves no range for joint {name!r}"
                )
            axes.append(np.linspace(lo[k], hi[k], counts[k]))
    return WorkspaceGrid(names, tuple(axes))
