"""Tendon routings: from a description of pulleys and idlers to the coupling matrix R.

A tendon runs from its motor pulley, over an idler on every proximal joint axis it
crosses, to the pulley of the joint it drives, where its end is anchored (thesis 3.7:
anchoring both ends on pulleys removes most of the slack). Each pulley or idler of radius
r on joint k that tendon t wraps lengthens the tendon's path by sign·r per radian of
joint k, so it contributes sign·r to R[t, k]:

    R[t, k] = Σ_(wraps of t on k) sign · radius            [m/rad]

The drive pulley gives the diagonal-block terms, the idlers on proximal axes the
off-diagonal ones (the transmission coupling). Moment arms are constant (pulleys and
idlers coaxial with their joints), so R does not depend on q.

:class:`TendonRouting` is the base for pluggable routings; :class:`PulleyRouting` is the
general wrap-list one; :func:`antagonistic_pair_1dof` and :func:`spherical_wrist_routing`
build the two rigs' routings from their radii.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from wristdyn.exceptions import ParameterError, UnknownNameError
from wristdyn.params import require_positive
from wristdyn.tendon.coupling import CouplingMatrix


@dataclass(frozen=True)
class Wrap:
    """One pulley or idler that a tendon wraps.

    joint: name of the joint whose axis the pulley or idler turns on
    radius: radius at the tendon's centre line [m], > 0
    sign: +1 if turning the joint positive lengthens the tendon's path, −1 if it
        shortens it [1]
    """

    joint: str
    radius: float
    sign: int

    def __post_init__(self) -> None:
        require_positive(f"Wrap on joint {self.joint!r}", radius=self.radius)
        if self.sign not in (1, -1):
            raise ParameterError(
                f"Wrap on joint {self.joint!r}: sign must be +1 or -1, got {self.sign!r}"
            )


@dataclass(frozen=True)
class TendonRoute:
    """The path of one tendon: the joint pulley it drives and the idlers it passes.

    name: tendon name (its motor has the same index)
    pulley: the wrap on the pulley of the joint the tendon is anchored on
    idlers: wraps on idlers of the (proximal) axes the tendon crosses
    """

    name: str
    pulley: Wrap
    idlers: tuple[Wrap, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "idlers", tuple(self.idlers))
        joints = [w.joint for w in self.wraps]
        if len(set(joints)) != len(joints):
            dup = sorted({j for j in joints if joints.count(j) > 1})
            raise ParameterError(
                f"tendon {self.name!r} wraps joint(s) {dup} more than once; give one wrap "
                "per joint axis"
            )

    @property
    def wraps(self) -> tuple[Wrap, ...]:
        """The drive pulley followed by the idlers."""
        return (self.pulley, *self.idlers)


class TendonRouting(ABC):
    """Base of tendon routings: anything that yields a coupling matrix R."""

    @property
    @abstractmethod
    def joint_names(self) -> tuple[str, ...]:
        """Joint names, in column order of R."""

    @property
    @abstractmethod
    def tendon_names(self) -> tuple[str, ...]:
        """Tendon names, in row order of R."""

    @abstractmethod
    def matrix(self) -> NDArray[np.float64]:
        """The m × n coupling matrix R [m/rad]."""

    def drives(self) -> tuple[str, ...] | None:
        """The joint each tendon is anchored on, or None if the routing does not say."""
        return None

    def coupling_matrix(self) -> CouplingMatrix:
        """The validated :class:`CouplingMatrix` of this routing."""
        return CouplingMatrix(self.matrix(), self.joint_names, self.tendon_names, self.drives())


@dataclass(frozen=True)
class PulleyRouting(TendonRouting):
    """A routing given as pulley and idler wraps per tendon.

    joints: joint names, in column order (proximal to distal for a serial chain)
    tendons: one :class:`TendonRoute` per tendon, in row order
    """

    joints: tuple[str, ...]
    tendons: tuple[TendonRoute, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "tendons", tuple(self.tendons))
        if len(set(self.joints)) != len(self.joints) or not self.joints:
            raise ParameterError(f"PulleyRouting: joints must be unique, got {self.joints}")
        names = [t.name for t in self.tendons]
        if len(set(names)) != len(names) or not names:
            raise ParameterError(f"PulleyRouting: tendon names must be unique, got {names}")
        for t in self.tendons:
            for w in t.wraps:
                if w.joint not in self.joints:
                    raise UnknownNameError(
                        f"PulleyRouting: tendon {t.name!r} wraps unknown joint {w.joint!r}; "
                        f"known: {', '.join(self.joints)}"
                    )

    @classmethod
    def from_wraps(
        cls,
        joints: Sequence[str],
        tendons: Mapping[str, Sequence[tuple[str, float, int]]],
    ) -> PulleyRouting:
        """Build from plain tuples.

        joints: joint names, in column order
        tendons: ``{tendon: [(joint, radius [m], sign), ...]}``, the first wrap being the
            pulley the tendon drives, the rest idlers
        """
        routes = []
        for name, wraps in tendons.items():
            if not wraps:
                raise ParameterError(f"PulleyRouting: tendon {name!r} has no wraps")
            try:
                ws = [Wrap(str(j), float(r), int(s)) for j, r, s in wraps]
            except ParameterError as err:
                raise ParameterError(f"tendon {name!r}: {err}") from None
            routes.append(TendonRoute(str(name), ws[0], tuple(ws[1:])))
        return cls(tuple(joints), tuple(routes))

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names, in column order of R."""
        return self.joints

    @property
    def tendon_names(self) -> tuple[str, ...]:
        """Tendon names, in row order of R."""
        return tuple(t.name for t in self.tendons)

    def drives(self) -> tuple[str, ...]:
        """The joint each tendon is anchored on (its drive pulley's joint)."""
        return tuple(t.pulley.joint for t in self.tendons)

    def matrix(self) -> NDArray[np.float64]:
        """R[t, k] = Σ over the wraps of tendon t on joint k of sign·radius [m/rad]."""
        R = np.zeros((len(self.tendons), len(self.joints)))
        col = {j: k for k, j in enumerate(self.joints)}
        for t, route in enumerate(self.tendons):
            for w in route.wraps:
                R[t, col[w.joint]] += w.sign * w.radius
        return R


def antagonistic_pair_1dof(r_joint: float, joint: str = "shaft") -> PulleyRouting:
    """Rig 1 (thesis 3.3, 3.7): one joint driven by two end-anchored tendons.

    Tendon ``"<joint>+"`` lengthens when the joint turns positive, ``"<joint>-"``
    shortens: R = [[r], [−r]].
    r_joint: radius of the joint pulley at the tendon [m], > 0
    joint: joint name
    """
    return PulleyRouting.from_wraps(
        [joint], {f"{joint}+": [(joint, r_joint, +1)], f"{joint}-": [(joint, r_joint, -1)]}
    )


def spherical_wrist_routing(
    r_joint: Mapping[str, float],
    r_idler: Mapping[str, float] | None,
    order: Sequence[str] = ("Y", "Z", "X"),
    idler_side: Literal["opposite", "same"] = "opposite",
) -> PulleyRouting:
    """Rig 2 (thesis 5): a serial chain base → order[0] → order[1] → …, three pairs.

    Each joint J is driven by an antagonistic pair ``"J+"`` (sign +1 on J's pulley) and
    ``"J-"`` (sign −1), anchored on J's pulley and driven by motors on the base. A pair
    for a distal joint crosses every proximal axis P over an idler of radius
    r_idler[P]; this gives R a block lower-triangular structure (pairs in chain order):

        R = [[ rY,   0,   0], [−rY,   0,   0],
             [ aY,  rZ,   0], [ bY, −rZ,   0],
             [ aY,  aZ,  rX], [ bY,  bZ, −rX]]        (order Y, Z, X)

    idler_side="opposite": the two tendons of a pair pass each idler on opposite sides
    (they run on opposite sides of the link), a = +r_idler, b = −r_idler; a proximal
    motion then drags the distal joint (kinematic coupling −r_idler/r_joint with the
    motors locked). idler_side="same": both pass on the same side, a = b = +r_idler; a
    proximal motion stretches both equally and the coupling comes only from unequal
    stiffness or slack.

    r_joint: joint pulley radius per joint [m], keys = order
    r_idler: idler radius per proximal axis [m], keys = order[:-1]; None routes the
        distal tendons along the axes through the common centre (no idlers, R diagonal)
    order: joint names from the base outwards
    idler_side: "opposite" or "same" (see above)
    """
    joints = tuple(str(j) for j in order)
    if len(set(joints)) != len(joints) or not joints:
        raise ParameterError(f"spherical_wrist_routing: order must be unique, got {joints}")
    if idler_side not in ("opposite", "same"):
        raise ParameterError(
            f"spherical_wrist_routing: idler_side must be 'opposite' or 'same', got {idler_side!r}"
        )
    _check_keys("r_joint", r_joint, joints)
    if r_idler is not None:
        _check_keys("r_idler", r_idler, joints[:-1])
    tendons: dict[str, list[tuple[str, float, int]]] = {}
    for p, j in enumerate(joints):
        for sign in (+1, -1):
            wraps: list[tuple[str, float, int]] = [(j, float(r_joint[j]), sign)]
            if r_idler is not None:
                idler_sign = sign if idler_side == "opposite" else +1
                wraps += [(a, float(r_idler[a]), idler_sign) for a in joints[:p]]
            tendons[f"{j}{'+' if sign > 0 else '-'}"] = wraps
    return PulleyRouting.from_wraps(joints, tendons)


def _check_keys(what: str, given: Mapping[str, float], expected: tuple[str, ...]) -> None:
    missing = [j for j in expected if j not in given]
    extra = [j for j in given if j not in expected]
    if missing or extra:
        raise ParameterError(
            f"spherical_wrist_routing: {what} needs exactly the keys {list(expected)}; "
            f"missing {missing}, unexpected {extra}"
        )
