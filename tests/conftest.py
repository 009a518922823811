"""Shared fixtures: the two built-in rigs, loaded once per session."""

from __future__ import annotations

import numpy as np
import pytest

from wristdyn.model import RigModel, load_rig

RIG_NAMES = ("tendon_rig_1dof", "spherical_wrist_3dof")


@pytest.fixture(scope="session", params=RIG_NAMES)
def rig(request: pytest.FixtureRequest) -> RigModel:
    """Each built-in rig in turn."""
    return load_rig(request.param)


@pytest.fixture(scope="session")
def wrist() -> RigModel:
    """The 3-DOF spherical wrist."""
    return load_rig("spherical_wrist_3dof")


@pytest.fixture(scope="session")
def rig1() -> RigModel:
    """The 1-DOF tendon rig."""
    return load_rig("tendon_rig_1dof")


def random_states(rig: RigModel, n: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    """n seeded random (q [rad], v [rad/s], tau [N m]) triples within the joint limits."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = rng.uniform(rig.lower, rig.upper)
        v = rng.uniform(-3.0, 3.0, rig.nq)
        tau = rng.uniform(-0.05, 0.05, rig.nq)
        out.append((q, v, tau))
    return out
