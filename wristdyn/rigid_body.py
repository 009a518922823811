"""Symbolic rigid-body terms on a fixed base, as CasADi Functions.

The pip build of Pinocchio has no CasADi bindings, so the symbolic terms come from
adam-robotics reading the same URDF file. adam models a floating base; on a fixed base
its base is held at the identity with zero velocity, and the joint block of its mass
matrix and bias force are the fixed-base terms:

    M(q) v̇ + b(q, v) = τ,   b(q, v) = C(q, v) v + g(q),   v̇ = M(q)⁻¹ (τ − b(q, v)).

(adam's own ``aba`` is floating-base: the base would fall freely and gravity would
drop out of the joint dynamics, so it is not used.) Gravity is set explicitly to
Pinocchio's (0, 0, −9.81) m/s² rather than adam's default 9.80665.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray


@contextlib.contextmanager
def _quiet_urdf_parser() -> Iterator[None]:
    """urdf_parser_py (used by adam) prints on unknown tags such as ``<wristdyn>``."""
    try:
        from urdf_parser_py.xml_reflection import core
    except ImportError:  # pragma: no cover - adam brings it
        yield
        return
    saved = core.on_error
    core.on_error = lambda _msg: None
    try:
        yield
    finally:
        core.on_error = saved


@dataclass(frozen=True)
class RigidBodyTerms:
    """CasADi Functions of the fixed-base rigid-body dynamics (SX, code-generatable).

    mass_matrix: q [rad] → M [kg m²], (n, n)
    bias: (q [rad], v [rad/s]) → b = C v + g [N m], (n,)
    gravity: q [rad] → g [N m], (n,)
    forward_dynamics: (q [rad], v [rad/s], tau [N m]) → v̇ [rad/s²], (n,)
    inverse_dynamics: (q, v, a [rad/s²]) → τ = M a + b [N m]
    potential_energy: q → V = −m_total gᵀ c(q) [J], c the centre of mass of the moving
        links (the base is fixed and does not count)
    """

    joint_names: tuple[str, ...]
    mass_matrix: ca.Function
    bias: ca.Function
    gravity: ca.Function
    forward_dynamics: ca.Function
    inverse_dynamics: ca.Function
    potential_energy: ca.Function

    @property
    def nv(self) -> int:
        """Number of joints."""
        return len(self.joint_names)


def _root_mass_properties(urdf_text: str) -> tuple[float, NDArray[np.float64]]:
    """Mass [kg] and centre of mass [m] of the fixed root link (adam counts it in the CoM)."""
    import io

    import yourdfpy

    urdf = yourdfpy.URDF.load(
        io.StringIO(urdf_text),
        build_scene_graph=False,
        build_collision_scene_graph=False,
        load_meshes=False,
        load_collision_meshes=False,
    )
    children = {j.child for j in urdf.robot.joints}
    root = next(lk for lk in urdf.robot.links if lk.name not in children)
    if root.inertial is None:
        return 0.0, np.zeros(3)
    return float(root.inertial.mass), np.asarray(root.inertial.origin, dtype=float)[:3, 3]


def rigid_body_terms(
    urdf_text: str, joint_names: tuple[str, ...], gravity: NDArray[np.float64]
) -> RigidBodyTerms:
    """Build the fixed-base CasADi terms of a URDF with adam-robotics.

    urdf_text: the URDF document
    joint_names: the moving joints, in the order of q (Pinocchio's order)
    gravity: gravity vector in the world frame [m/s²], shape (3,)
    """
    from adam.casadi import KinDynComputations

    g6 = np.concatenate([np.asarray(gravity, dtype=float), np.zeros(3)])
    with _quiet_urdf_parser():
        kd = KinDynComputations(urdf_text, list(joint_names), gravity=g6)
    n = len(joint_names)
    q = ca.SX.sym("q", n)
    v = ca.SX.sym("v", n)
    tau = ca.SX.sym("tau", n)
    a = ca.SX.sym("a", n)
    base = ca.DM.eye(4)
    m_full = kd.mass_matrix_fun()(base, q)
    h_full = kd.bias_force_fun()(base, q, ca.DM.zeros(6), v)
    g_full = kd.gravity_term_fun()(base, q)
    m = ca.SX(m_full[6:, 6:])
    m = 0.5 * (m + m.T)  # exact symmetry
    b = ca.SX(h_full[6:])
    g = ca.SX(g_full[6:])
    qdd = ca.solve(m, tau - b)
    com = ca.SX(kd.CoM_position_fun()(base, q))
    total_mass = float(kd.get_total_mass())
    base_mass, base_com = _root_mass_properties(urdf_text)
    moving_moment = total_mass * com - base_mass * ca.DM(base_com)  # Σ m_k c_k, moving links
    potential = -ca.dot(ca.DM(np.asarray(gravity, dtype=float)), moving_moment)
    return RigidBodyTerms(
        joint_names=tuple(joint_names),
        mass_matrix=ca.Function("mass_matrix", [q], [m], ["q"], ["M"]),
        bias=ca.Function("bias", [q, v], [b], ["q", "v"], ["b"]),
        gravity=ca.Function("gravity", [q], [g], ["q"], ["g"]),
        forward_dynamics=ca.Function(
            "forward_dynamics", [q, v, tau], [qdd], ["q", "v", "tau"], ["a"]
        ),
        inverse_dynamics=ca.Function(
            "inverse_dynamics", [q, v, a], [ca.mtimes(m, a) + b], ["q", "v", "a"], ["tau"]
        ),
        potential_energy=ca.Function("potential_energy", [q], [potential], ["q"], ["V"]),
    )
