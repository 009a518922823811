"""Pinocchio vs MuJoCo on the same URDF: M(q), b(q, v), forward dynamics, free motion.

Two independent rigid-body codes read the same file; they must agree to rounding.
Relative errors are taken against the size of the reference quantity:
    M:   max|ΔM| / max|M_pin|
    b:   max|Δb| / max(max|b_pin|, 1e-6 N m)
    v̇:   max|Δv̇| / max(max|v̇_pin|, 1e-6 rad/s²)
(the floors only matter at states where the quantity nearly vanishes).
"""

from __future__ import annotations

import sys

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

pytest.importorskip("mujoco")

from wristdyn.exceptions import ParameterError
from wristdyn.model import load_rig
from wristdyn.mujoco_model import (
    MujocoMissingError,
    body_inertia,
    load_mujoco,
)

RIGS = ["tendon_rig_1dof", "spherical_wrist_3dof"]
N_STATES = 120
RTOL = 1e-9
B_FLOOR = 1e-6  # [N m]
A_FLOOR = 1e-6  # [rad/s²]


def _random_states(n: int, seed: int):
    """q ∈ [−π, π] rad (beyond the URDF limits, so limits are disabled), v ∈ [−10, 10]
    rad/s, τ ∈ [−2, 2] N m (about the joints' effort limit)."""
    rng = np.random.default_rng(seed)
    for _ in range(N_STATES):
        yield rng.uniform(-np.pi, np.pi, n), rng.uniform(-10, 10, n), rng.uniform(-2, 2, n)


@pytest.fixture(scope="module", params=RIGS)
def pair(request):
    rig = load_rig(request.param)
    return rig, load_mujoco(rig, limits=False)


def test_model_read_from_the_urdf(pair):
    rig, mj = pair
    m = mj.model
    # the <wristdyn kind=.../> element is ignored, the base fused into the world body,
    # visuals discarded: one body per moving joint plus the world, no geoms
    assert m.nbody == rig.nq + 1
    assert m.ngeom == 0
    names = [m.joint(j).name for j in range(m.njnt)]
    assert sorted(names) == sorted(rig.joint_names)
    for i, name in enumerate(rig.joint_names):  # the map sends each name to its own address
        j = names.index(name)
        assert mj.qpos_adr[i] == m.jnt_qposadr[j]
        assert mj.dof_adr[i] == m.jnt_dofadr[j]
    np.testing.assert_array_equal(m.opt.gravity, rig.model.gravity.linear)
    assert not np.any(m.dof_damping) and not np.any(m.dof_armature)
    assert not np.any(m.dof_frictionloss) and not np.any(m.jnt_stiffness)


def test_inertials_match_pinocchio(pair):
    """MuJoCo's principal moments and rotation reassembled vs Pinocchio's inertia."""
    rig, mj = pair
    for name in rig.joint_names:
        body = int(mj.model.jnt_bodyid[mj.model.joint(name).id])
        mass, com, inertia = body_inertia(mj.model, body)
        ref = rig.model.inertias[rig.model.getJointId(name)]
        assert mass == pytest.approx(ref.mass, rel=1e-12)
        np.testing.assert_allclose(com, ref.lever, rtol=0, atol=1e-15)
        np.testing.assert_allclose(
            inertia, ref.inertia, rtol=0, atol=1e-12 * np.abs(ref.inertia).max()
        )


def _sym(a):
    up = np.triu(a)
    return up + np.triu(up, 1).T


def test_mass_matrix_bias_forward(pair):
    rig, mj = pair
    data = rig.data()
    n = rig.nq
    zero = np.zeros(n)
    err_m = err_b = err_a = 0.0
    for q, v, tau in _random_states(n, seed=20240611):
        m_pin = _sym(pin.crba(rig.model, data, q))
        err_m = max(err_m, np.abs(mj.mass_matrix(q) - m_pin).max() / np.abs(m_pin).max())
        b_pin = pin.rnea(rig.model, data, q, v, zero)
        scale_b = max(np.abs(b_pin).max(), B_FLOOR)
        err_b = max(err_b, np.abs(mj.bias(q, v) - b_pin).max() / scale_b)
        a_pin = pin.aba(rig.model, data, q, v, tau)
        scale_a = max(np.abs(a_pin).max(), A_FLOOR)
        err_a = max(err_a, np.abs(mj.forward(q, v, tau) - a_pin).max() / scale_a)
    print(f"{rig.name}: max rel err M {err_m:.2e}, b {err_b:.2e}, a {err_a:.2e}")
    assert err_m < RTOL
    assert err_b < RTOL
    assert err_a < RTOL


def test_limits_flag_matters():
    """Beyond a joint limit MuJoCo's limit constraint acts unless mjDSBL_LIMIT is set."""
    rig = load_rig("spherical_wrist_3dof")
    q = rig.upper + 0.2
    v = np.zeros(rig.nq)
    tau = np.zeros(rig.nq)
    a_pin = pin.aba(rig.model, rig.data(), q, v, tau)
    free = load_mujoco(rig, limits=False).forward(q, v, tau)
    limited = load_mujoco(rig, limits=True).forward(q, v, tau)
    np.testing.assert_allclose(free, a_pin, rtol=RTOL, atol=RTOL * np.abs(a_pin).max())
    assert np.abs(limited - a_pin).max() > 1e-3 * np.abs(a_pin).max()


def _reference(rig, q0, v0, t_eval):
    """Free motion by scipy DOP853 on pin.aba, rtol = atol = 1e-12."""
    n = rig.nq
    data = rig.data()
    zero = np.zeros(n)

    def rhs(_t, x):
        return np.concatenate([x[n:], pin.aba(rig.model, data, x[:n], x[n:], zero)])

    sol = solve_ivp(
        rhs,
        (0.0, float(t_eval[-1])),
        np.concatenate([q0, v0]),
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        t_eval=t_eval,
    )
    assert sol.success
    return sol.y[:n].T, sol.y[n:].T


# Free motion, 1 s, no torque, gravity on, limits off, q0 ∈ [−1, 1] rad, v0 ∈ [−2, 2] rad/s.
# Measured (mujoco 4.0.1): RK4 at dt = 1e-4 s is within 6e-11 rad / 8e-10 rad/s of the
# reference for the wrist (its own error, ~dt⁴, is then below the reference's ~1e-10), and
# 1e-9 rad at dt = 2e-4 s. 1 s with these speeds is far from the chaotic separation seen
# over long undamped runs. Tolerances 1e-8 rad and 1e-7 rad/s leave a margin above 100x,
# yet a wrong inertia, gravity or joint map changes the trajectory by ≥ 1e-4.
TRAJ_DT = 1e-4  # [s]
TRAJ_TOL_Q = 1e-8  # [rad]
TRAJ_TOL_V = 1e-7  # [rad/s]


@pytest.mark.parametrize("name", RIGS)
@pytest.mark.parametrize("seed", [3, 11])
def test_free_motion_rk4_vs_dop853(name, seed):
    rig = load_rig(name)
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(-1.0, 1.0, rig.nq)
    v0 = rng.uniform(-2.0, 2.0, rig.nq)
    mj = load_mujoco(rig, limits=False, integrator="rk4", timestep=TRAJ_DT)
    t, q_mj, v_mj = mj.simulate(q0, v0, 1.0)
    assert t[-1] == pytest.approx(1.0)
    q_ref, v_ref = _reference(rig, q0, v0, t)
    err_q = np.abs(q_mj - q_ref).max()
    err_v = np.abs(v_mj - v_ref).max()
    print(f"{name} seed {seed}: max |Δq| {err_q:.2e} rad, |Δv| {err_v:.2e} rad/s")
    assert np.abs(q_ref - q0).max() > 0.1  # it does move
    assert err_q < TRAJ_TOL_Q
    assert err_v < TRAJ_TOL_V


def test_rk4_is_fourth_order():
    """Halving MuJoCo's RK4 step divides the 1 s error by ≈ 2⁴ = 16 (the steps are coarse
    enough for the integration error to dominate the reference's)."""
    rig = load_rig("spherical_wrist_3dof")
    rng = np.random.default_rng(5)
    q0 = rng.uniform(-1.0, 1.0, rig.nq)
    v0 = rng.uniform(-2.0, 2.0, rig.nq)
    errs = []
    for dt in (1e-3, 5e-4):
        t, q_mj, _ = load_mujoco(rig, limits=False, timestep=dt).simulate(q0, v0, 1.0)
        q_ref, _ = _reference(rig, q0, v0, t)
        errs.append(np.abs(q_mj - q_ref).max())
    assert 11.0 < errs[0] / errs[1] < 22.0


def test_bad_options():
    rig = load_rig("tendon_rig_1dof")
    with pytest.raises(ParameterError, match="integrator"):
        load_mujoco(rig, integrator="rk45")
    with pytest.raises(ParameterError, match="timestep"):
        load_mujoco(rig, timestep=0.0)


def test_missing_mujoco_is_a_clear_error(monkeypatch):
    rig = load_rig("tendon_rig_1dof")
    monkeypatch.setitem(sys.modules, "mujoco", None)  # makes `import mujoco` fail
    with pytest.raises(MujocoMissingError, match="test extra"):
        load_mujoco(rig)
