"""Dynamics checks: two independent computations must agree, at stated tolerances."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_states
from scipy.integrate import solve_ivp

from wristdyn.model import RigModel
from wristdyn.rigs import get_rig

N_STATES = 100
REL_CASADI = 1e-10  # Pinocchio vs CasADi (adam) terms, relative
REL_IDENTITY = 1e-10  # algebraic identities inside Pinocchio, relative


def _sym(m: np.ndarray) -> np.ndarray:
    """crba fills the upper triangle only."""
    return np.triu(m) + np.triu(m, 1).T


def _rel(a: np.ndarray, b: np.ndarray, floor: float) -> float:
    """Largest error relative to max(|b|, floor): the floor keeps near-zero entries
    (e.g. a bias term crossing zero) from turning round-off into a large relative error."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.maximum(np.abs(b), floor)))


def test_pinocchio_vs_casadi_terms(rig: RigModel) -> None:
    """M, b, g, forward and inverse dynamics, potential energy: Pinocchio vs adam/CasADi
    on the same URDF."""
    data, cas = rig.data(), rig.casadi
    worst = dict.fromkeys(("M", "b", "g", "fd", "id", "V"), 0.0)
    for q, v, tau in random_states(rig, N_STATES, seed=1):
        m_pin = _sym(pin.crba(rig.model, data, q))
        scale_m = float(np.max(np.abs(m_pin)))
        worst["M"] = max(worst["M"], _rel(np.array(cas.mass_matrix(q)), m_pin, scale_m))
        b_pin = pin.rnea(rig.model, data, q, v, np.zeros(rig.nq))
        scale_b = float(np.max(np.abs(b_pin)))
        worst["b"] = max(worst["b"], _rel(np.array(cas.bias(q, v)).ravel(), b_pin, scale_b))
        g_pin = pin.computeGeneralizedGravity(rig.model, data, q)
        worst["g"] = max(
            worst["g"],
            _rel(np.array(cas.gravity(q)).ravel(), g_pin, max(float(np.max(np.abs(g_pin))), 1e-12)),
        )
        a_pin = pin.aba(rig.model, data, q, v, tau)
        worst["fd"] = max(
            worst["fd"],
            _rel(
                np.array(cas.forward_dynamics(q, v, tau)).ravel(),
                a_pin,
                float(np.max(np.abs(a_pin))),
            ),
        )
        v_pin = pin.computePotentialEnergy(rig.model, data, q)
        v_cas = float(cas.potential_energy(q))
        worst["V"] = max(worst["V"], abs(v_cas - v_pin) / max(abs(v_pin), 1e-12))
        t_pin = pin.rnea(rig.model, data, q, v, a_pin)
        worst["id"] = max(
            worst["id"],
            _rel(
                np.array(cas.inverse_dynamics(q, v, a_pin)).ravel(),
                t_pin,
                float(np.max(np.abs(t_pin))),
            ),
        )
    assert max(worst.values()) < REL_CASADI, worst


def test_rnea_inverts_aba(rig: RigModel) -> None:
    """rnea(q, v, aba(q, v, τ)) = τ."""
    data = rig.data()
    for q, v, tau in random_states(rig, N_STATES, seed=2):
        a = pin.aba(rig.model, data, q, v, tau)
        back = pin.rnea(rig.model, data, q, v, a)
        assert np.allclose(back, tau, rtol=REL_IDENTITY, atol=REL_IDENTITY * 0.05)


def test_mass_matrix_spd_over_workspace(rig: RigModel) -> None:
    """M(q) symmetric positive definite on a grid over the joint limits (7 points/joint)."""
    data = rig.data()
    axes = [np.linspace(lo, hi, 7) for lo, hi in zip(rig.lower, rig.upper, strict=True)]
    for q in itertools.product(*axes):
        m = pin.crba(rig.model, data, np.array(q))
        full = _sym(m)
        # crba's upper triangle vs the lower triangle of M from unit-acceleration rnea
        cols = np.column_stack(
            [
                pin.rnea(rig.model, data, np.array(q), np.zeros(rig.nq), e)
                - pin.rnea(rig.model, data, np.array(q), np.zeros(rig.nq), np.zeros(rig.nq))
                for e in np.eye(rig.nq)
            ]
        )
        assert np.allclose(cols, cols.T, rtol=0, atol=1e-15)
        assert np.allclose(cols, full, rtol=0, atol=1e-15)
        assert np.linalg.eigvalsh(full)[0] > 0


def test_regressor_times_parameters_equals_rnea(rig: RigModel) -> None:
    """Y(q, v, a) · π = rnea(q, v, a), π the stacked inertial parameters of the links."""
    data = rig.data()
    pi = np.concatenate(
        [rig.model.inertias[i].toDynamicParameters() for i in range(1, rig.model.njoints)]
    )
    for q, v, a in random_states(rig, N_STATES, seed=3):
        y = pin.computeJointTorqueRegressor(rig.model, data, q, v, a)
        tau = pin.rnea(rig.model, data, q, v, a)
        assert np.allclose(y @ pi, tau, rtol=REL_IDENTITY, atol=1e-15)


def _energy(rig: RigModel, data: pin.Data, x: np.ndarray) -> float:
    n = rig.nq
    q, v = x[:n], x[n:]
    m = _sym(pin.crba(rig.model, data, q))
    return 0.5 * float(v @ m @ v) + float(pin.computePotentialEnergy(rig.model, data, q))


def test_energy_conserved_in_free_motion(rig: RigModel) -> None:
    """Free motion (τ = 0, gravity on) for 2 s with DOP853 at rtol 1e-12: the total
    energy drifts by less than 1e-8 relative to the largest kinetic energy on the way
    (the energy that is exchanged; the potential's constant offset is arbitrary)."""
    data = rig.data()
    rng = np.random.default_rng(4)
    n = rig.nq
    speeds = rng.uniform(1.0, 2.0, n) * rng.choice([-1.0, 1.0], n)
    x0 = np.concatenate([rng.uniform(-0.5, 0.5, n), speeds])

    def f(_t: float, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[n:], pin.aba(rig.model, data, x[:n], x[n:], np.zeros(n))])

    sol = solve_ivp(f, (0.0, 2.0), x0, method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True)
    assert sol.success
    energies = np.array([_energy(rig, data, sol.sol(t)) for t in np.linspace(0, 2, 201)])
    kinetic = [
        0.5 * float(x[n:] @ _sym(pin.crba(rig.model, data, x[:n])) @ x[n:])
        for x in (sol.sol(t) for t in np.linspace(0, 2, 201))
    ]
    drift = float(np.max(np.abs(energies - energies[0])))
    assert drift / max(kinetic) < 1e-8, (drift, max(kinetic))


def test_1dof_rig_closed_form() -> None:
    """Rig 1 against its closed-form equation of motion, computed from the solids alone:
    I_O q̈ + m g (−c_z sin q − c_x cos q) = τ, with I_O = I_yy,C + m (c_x² + c_z²)
    (shaft along y, gravity along −z)."""
    from wristdyn.model import load_rig

    rig = load_rig("tendon_rig_1dof")
    rotor = get_rig("tendon_rig_1dof").description().links[1].mass_properties()
    cx, _, cz = rotor.com
    i_o = rotor.inertia[1, 1] + rotor.mass * (cx**2 + cz**2)
    g = 9.81
    data = rig.data()
    for q, v, tau in random_states(rig, N_STATES, seed=5):
        a_closed = (tau[0] - rotor.mass * g * (-cz * np.sin(q[0]) - cx * np.cos(q[0]))) / i_o
        a_pin = pin.aba(rig.model, data, q, v, tau)[0]
        assert a_pin == pytest.approx(a_closed, rel=1e-9)


def test_wrist_axes_meet_at_one_point(wrist: RigModel) -> None:
    """In 200 random poses the three joint axes pass through AXIS_xyz, which stays put
    (distance from each axis line to the home centre below 1e-12 m)."""
    from wristdyn.urdf_check import axes_meeting_point

    o0, d0 = wrist.joint_axes_world(np.zeros(3))
    centre, _ = axes_meeting_point(o0, d0)
    rng = np.random.default_rng(6)
    for _ in range(200):
        q = rng.uniform(wrist.lower, wrist.upper)
        origins, dirs = wrist.joint_axes_world(q)
        for o, d in zip(origins, dirs, strict=True):
            r = centre - o
            assert np.linalg.norm(r - (r @ d) * d) < 1e-12
        # and the axes stay mutually independent (a gimbal away from lock)
        assert abs(np.linalg.det(dirs)) > 1e-6 or abs(abs(q[1]) - np.pi / 2) < 0.05


def test_wrist_inertia_ordering_matches_thesis(wrist: RigModel) -> None:
    """Thesis 5.6: Y has much larger inertia (≥ 3x) than X and Z; X and Z are similar
    (within 40 %), Z the heavier of the two (it carries the cross-axis block)."""
    m = _sym(pin.crba(wrist.model, wrist.data(), np.zeros(3)))
    iy, iz, ix = (m[wrist.joint_names.index(j), wrist.joint_names.index(j)] for j in "YZX")
    assert iy > 3 * max(ix, iz)
    assert iz > ix
    assert iz / ix < 1.4
