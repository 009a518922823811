"""Identification: IDIM-LS, output-error and closed-loop output-error on synthetic traces
with known parameters, the compiled loop against independent computations, bad traces,
non-convergence and the atomic result folder.

Tolerances: noise-free fits of the method's own model recover the truth to 1e-6 relative
(the solver tolerance); IDIM-LS without filtering to 5e-4 relative (central-difference
truncation error of a 1 kHz trace); noisy, quantised traces within the reported 3σ.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wristdyn.exceptions import ConvergenceError, SpecError, TraceError
from wristdyn.identification import (
    CascadeController,
    DriveModel,
    LoopSimulator,
    PIDGains,
    controller_from_mapping,
    fit_closed_loop,
    fit_idim,
    fit_output_error,
    friction_law,
    identify,
)
from wristdyn.identification.synthetic import drive_example, rig_example
from wristdyn.identify_cli import main as cli_main
from wristdyn.trace import Trace


def _start(true: dict[str, float], names, factor: float = 1.3) -> dict[str, float]:
    return {n: true[n] * factor if true[n] != 0 else 1e-3 for n in names}


def _assert_rel(result, true, rtol, names=None) -> None:
    for n in names or result.parameters.names:
        assert result[n] == pytest.approx(true[n], rel=rtol, abs=1e-12), n


def _assert_3sigma(result, true) -> None:
    for n in result.parameters.names:
        z = (result[n] - true[n]) / result.sigma_of(n)
        assert abs(z) < 3.0, f"{n}: {result[n]!r} vs true {true[n]!r}, {z:.2f} sigma"


@pytest.fixture(scope="module")
def clean():
    return drive_example(duration=6.0, seed=3)


@pytest.fixture(scope="module")
def noisy():
    return drive_example(duration=10.0, seed=4, noisy=True)


# ---------------------------------------------------------------- IDIM-LS


def test_idim_noise_free_recovers_parameters(clean):
    r = fit_idim(clean.trace, clean.model, filter_position=False, decimation=1)
    _assert_rel(r, clean.true, 5e-4)
    assert r.relative_errors["force"] < 0.1
    assert r.method == "idim-ls" and r.parameters.unit("viscous") == "N m s/rad"
    # default processing (filter + decimation) on the same data: 1 % (filter distortion)
    r2 = fit_idim(clean.trace, clean.model)
    _assert_rel(r2, clean.true, 1e-2)
    assert r2.options["parallel_filter"]["decimation"] > 1


def test_idim_equals_closed_form_normal_equations(clean):
    """Own regressor from raw central differences, solved by the normal equations."""
    tr, m = clean.trace, clean.model
    q, u, ts = tr["position"], tr["input"], tr.dt
    v = (q[2:] - q[:-2]) / (2 * ts)
    a = (q[2:] - 2 * q[1:-1] + q[:-2]) / ts**2
    y = 0.5 * (u[1:-1] + u[:-2])  # zero-order-hold input around t_k
    w = np.column_stack([a, v, np.tanh(v / m.eps), np.ones_like(v)])
    theta = np.linalg.solve(w.T @ w, w.T @ y)
    e = y - w @ theta
    s2 = e @ e / (len(y) - 4)
    sigma = np.sqrt(np.diag(s2 * np.linalg.inv(w.T @ w)))
    r = fit_idim(tr, m, filter_position=False, decimation=1, trim=1)
    np.testing.assert_allclose(r.parameters.array, theta, rtol=1e-9)
    np.testing.assert_allclose(r.sigma, sigma, rtol=1e-6)
    assert r.relative_errors["force"] == pytest.approx(100 * np.linalg.norm(e) / np.linalg.norm(y))


def test_idim_noisy_within_3_sigma(noisy):
    r = fit_idim(noisy.trace, noisy.model)
    _assert_3sigma(r, noisy.true)
    assert 5 <= r.options["position_filter"]["cutoff_hz"] <= 200


@pytest.mark.parametrize("variant", ["asymmetric", "stribeck"])
def test_idim_variants_noise_free(variant):
    ex = drive_example(variant, duration=8.0, seed=5)
    r = fit_idim(
        ex.trace,
        ex.model,
        filter_position=False,
        decimation=1,
        initial=_start(ex.true, ex.model.default_free(), 1.2) if variant == "stribeck" else None,
    )
    _assert_rel(r, ex.true, 2e-3, [n for n in r.parameters.names])
    assert set(r.parameters.names) >= {"inertia", "offset"} or variant == "stribeck"


def test_idim_prismatic_units():
    ex = drive_example(duration=4.0, seed=6, kind="prismatic")
    r = fit_idim(ex.trace, ex.model, filter_position=False, decimation=1)
    assert r.parameters.unit("inertia") == "kg"
    assert r.parameters.unit("viscous") == "N s/m"
    assert r.parameters.unit("coulomb") == "N"
    _assert_rel(r, ex.true, 5e-4)


# ---------------------------------------------------------------- the compiled loop


def test_sensitivities_match_finite_differences(clean):
    m = clean.model
    free = ("inertia", "viscous", "coulomb", "offset")
    sim = LoopSimulator(m, 1e-3, clean.controller, free=free)
    ref = clean.trace["reference"][:1500]
    x0 = m.initial_state([ref[0]], [0.0])
    p = m.parameters().array
    _, dout = sim.run(ref, x0, p, sensitivities=True)
    for j in range(4):
        h = 1e-6 * abs(p[j])
        pp, pm = p.copy(), p.copy()
        pp[j] += h
        pm[j] -= h
        fd = (sim.run(ref, x0, pp)[0] - sim.run(ref, x0, pm)[0]) / (2 * h)
        scale = np.max(np.abs(fd), axis=0) + 1e-12
        assert np.max(np.abs(fd - dout[:, :, j]) / scale) < 1e-5, free[j]


def test_loop_matches_independent_simulation():
    """Compiled RK4 loop vs a plain-Python controller and scipy's RK45 between ticks."""
    law = friction_law("coulomb-viscous", viscous=0.05, coulomb=0.2, offset=0.03)
    m = DriveModel(law, 0.01, eps=0.02)
    ctl = CascadeController(
        ts=1e-3,
        position=PIDGains(kp=20.0, ki=5.0),
        velocity=PIDGains(kp=1.0, ki=20.0, kd=0.002, tf=0.005),
        fir_taps=(0.5, 0.3, 0.2),
        u_min=-1.0,
        u_max=1.0,
        drive_gain=1.5,
    )
    k_total = 600
    ref = np.where(np.arange(k_total) > 50, 0.5, 0.0)
    sim = LoopSimulator(m, 1e-3, ctl, n_sub=20)
    out, _ = sim.run(ref, m.initial_state([0.0], [0.0]), m.parameters().array)
    # independent: parallel PID by hand, friction by hand
    ts = 1e-3
    hist = [0.0, 0.0, 0.0]
    ip = iv = dv = 0.0
    ev_prev = 0.0
    x = np.zeros(2)
    q_ref = np.zeros(k_total)
    u_ref = np.zeros(k_total)
    for k in range(k_total):
        y = x[0]
        yf = 0.5 * y + 0.3 * hist[0] + 0.2 * hist[1]
        yf_prev = 0.5 * hist[0] + 0.3 * hist[1] + 0.2 * hist[2]
        vhat = (yf - yf_prev) / ts
        ep = ref[k] - y
        ip += 5.0 * ts * ep
        vref = 20.0 * ep + ip
        ev = vref - vhat
        dv = (0.005 * dv + 0.002 * (ev - ev_prev)) / (0.005 + ts)
        c = 1.0 * ev + iv + 20.0 * ts * ev + dv
        if (c > 1.0 and ev > 0) or (c < -1.0 and ev < 0):
            c = 1.0 * ev + iv + dv
        else:
            iv += 20.0 * ts * ev
        c = min(max(c, -1.0), 1.0)
        f = 1.5 * c
        ev_prev = ev
        hist = [y, hist[0], hist[1]]
        q_ref[k], u_ref[k] = x[0], f

        def rhs(_t, s, f=f):
            return [s[1], (f - 0.05 * s[1] - 0.2 * np.tanh(s[1] / 0.02) - 0.03) / 0.01]

        x = solve_ivp(rhs, (0, ts), x, rtol=1e-11, atol=1e-13).y[:, -1]
    np.testing.assert_allclose(out[:, 0], q_ref, atol=1e-8)
    np.testing.assert_allclose(out[:, 2], u_ref, atol=1e-6)


# ---------------------------------------------------------------- closed-loop and OE


def test_closed_loop_noise_free_recovers_parameters(clean):
    r = fit_closed_loop(
        clean.trace,
        clean.model,
        clean.controller,
        initial=_start(clean.true, clean.model.default_free(), 1.5),
    )
    _assert_rel(r, clean.true, 1e-6)
    assert r.relative_errors["position"] < 1e-6 and r.relative_errors["force"] < 1e-6


def test_closed_loop_noisy_within_3_sigma_and_validates(noisy):
    val = drive_example(duration=5.0, seed=40, noisy=True).trace
    r = fit_closed_loop(noisy.trace, noisy.model, noisy.controller, validate=val)
    _assert_3sigma(r, noisy.true)
    assert r.validation_errors is not None and r.validation_errors["position"] < 0.5
    assert r.sources[1] == val.source


def test_closed_loop_asymmetric_with_load():
    ex = drive_example("asymmetric", duration=6.0, seed=7, load=True)
    r = fit_closed_loop(
        ex.trace, ex.model, ex.controller, initial=_start(ex.true, ex.model.default_free(), 1.2)
    )
    _assert_rel(r, ex.true, 1e-6)


def test_closed_loop_lugre_noise_free():
    ex = drive_example("lugre", duration=4.0, seed=8)
    free = ("inertia", "sigma2", "coulomb", "static")
    r = fit_closed_loop(
        ex.trace, ex.model, ex.controller, free=free, initial=_start(ex.true, free, 1.2)
    )
    _assert_rel(r, ex.true, 1e-6)


def test_output_error_noise_free_and_noisy(clean, noisy):
    short = clean.trace.slice(0.0, 2.0)
    r = fit_output_error(short, clean.model, initial=_start(clean.true, clean.model.default_free()))
    _assert_rel(r, clean.true, 1e-6)
    assert r.options["shooting"] == "multiple"
    assert r.extra["free_run_max_position_gap"] < 1e-9
    rn = fit_output_error(noisy.trace.slice(0.0, 3.0), noisy.model)
    _assert_3sigma(rn, noisy.true)


@pytest.fixture(scope="module")
def rig1():
    return rig_example("tendon_rig_1dof", duration=1.5, seed=9)


def test_rig1_friction_closed_loop_and_output_error(rig1):
    free = (
        "joint.shaft.viscous",
        "joint.shaft.coulomb",
        "joint.shaft.static",
        "motor.shaft+.coulomb",
        "motor.shaft-.coulomb",
    )
    start = _start(rig1.true, free)
    r = fit_closed_loop(rig1.trace, rig1.model, rig1.controller, free=free, initial=start)
    _assert_rel(r, rig1.true, 1e-6, [n for n in free if rig1.true[n] != 0])
    assert abs(r["joint.shaft.viscous"]) < 1e-8
    r2 = fit_output_error(rig1.trace, rig1.model, free=free, initial=start)
    _assert_rel(r2, rig1.true, 1e-6, [n for n in free if rig1.true[n] != 0])


def test_wrist_joint_and_motor_friction():
    true = {"joint.X.coulomb": 3e-4, "motor.X+.coulomb": 1.1e-3, "motor.X-.coulomb": 8e-4}
    ex = rig_example("spherical_wrist_3dof", duration=1.5, seed=10, true=true)
    free = ("joint.X.viscous", "joint.X.coulomb", "motor.X+.coulomb", "motor.X-.coulomb")
    start = {n: ex.model.parameters()[n] for n in free}  # nominal: not the truth
    r = fit_closed_loop(ex.trace, ex.model, ex.controller, free=free, initial=start)
    _assert_rel(r, ex.true, 1e-6, free)
    r2 = fit_output_error(ex.trace, ex.model, free=free, initial=start)
    _assert_rel(r2, ex.true, 1e-6, free)


# ---------------------------------------------------------------- errors and the CLI


def _csv(tmp: Path, trace: Trace, name: str = "run.csv") -> Path:
    return trace.save(tmp / name)


def _write_raw_csv(path: Path, t, q, u, r) -> Path:
    rows = ["t,q,u,r"] + [f"{a!r},{b!r},{c!r},{d!r}" for a, b, c, d in zip(t, q, u, r, strict=True)]
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize("defect", ["nan", "non_monotonic", "missing_channel", "wrong_unit"])
def test_bad_traces_raise_trace_error(tmp_path, clean, defect):
    tr = clean.trace.slice(0.0, 0.5)
    t, q, u, r = (np.array(tr[c]) for c in ("time", "position", "input", "reference"))
    ch = {"time": "t", "position": "q", "input": "u", "reference": "r"}
    units = {"position": "rad", "input": "N m", "reference": "rad"}
    if defect == "nan":
        q[100] = np.nan
    elif defect == "non_monotonic":
        t[200], t[201] = t[201], t[200]
    elif defect == "missing_channel":
        ch.pop("reference")
        units.pop("reference")
    elif defect == "wrong_unit":
        units["input"] = "V"
    path = _write_raw_csv(tmp_path / "bad.csv", t, q, u, r)
    with pytest.raises(TraceError):
        identify(
            path,
            method="closed-loop",
            model="drive",
            controller=clean.controller,
            channels=ch,
            units=units,
        )


def test_non_converging_fits_raise_convergence_error(clean):
    far = _start(clean.true, clean.model.default_free(), 3.0)
    with pytest.raises(ConvergenceError, match="max_iter"):
        fit_closed_loop(clean.trace, clean.model, clean.controller, initial=far, max_iter=1)
    with pytest.raises(ConvergenceError, match="status"):
        fit_output_error(clean.trace.slice(0.0, 1.0), clean.model, initial=far, max_iter=2)


def test_controller_mapping_forms():
    c = controller_from_mapping(
        {"position": {"kp": 10.0, "ti": 0.5, "td": 0.1}, "velocity": {"kp": 2.0}, "u_limit": 5.0}
    )
    assert c.position is not None and c.position.ki == pytest.approx(20.0)
    assert c.position.kd == pytest.approx(1.0)
    assert (c.u_min, c.u_max) == (-5.0, 5.0)
    with pytest.raises(SpecError, match="unknown key"):
        controller_from_mapping({"positon": {"kp": 1.0}})


def test_cli_writes_results_atomically(tmp_path, clean):
    path = _csv(tmp_path, clean.trace.slice(0.0, 4.0))
    val = _csv(tmp_path, drive_example(duration=2.0, seed=11).trace, "val.csv")
    ctl = tmp_path / "ctl.toml"
    ctl.write_text(
        "ts = 0.001\nu_min = -3.0\nu_max = 3.0\ndrive_gain = 1.0\n"
        "[position]\nkp = 20.0\n[velocity]\nkp = 1.0\nki = 20.0\n"
    )
    out = tmp_path / "res"
    args = [
        "identify",
        str(path),
        "--method",
        "closed-loop",
        "--controller",
        str(ctl),
        "--validate",
        str(val),
        "--out",
        str(out),
        "--quiet",
    ]
    assert cli_main(args) == 0
    data = json.loads((out / "identification.json").read_text())
    assert data["method"] == "closed-loop"
    assert data["parameters"]["coulomb"]["unit"] == "N m"
    assert data["parameters"]["coulomb"]["value"] == pytest.approx(0.2, rel=1e-6)
    assert {"value", "sigma", "sigma_percent", "unit"} <= set(data["parameters"]["inertia"])
    assert set(data["relative_errors_percent"]) == {"position", "velocity", "force"}
    assert data["validation_errors_percent"]["position"] < 1e-3
    assert math.isfinite(data["condition_number"]) and data["wall_time_s"] > 0
    assert (out / "fit.png").stat().st_size > 0 and (out / "validation.png").exists()
    before = (out / "identification.json").read_bytes()
    # a failing fit (iteration limit) leaves the earlier result untouched, nothing half-written
    fail = [*args[:-1], "--max-iter", "1", "--init", "coulomb=0.9", "--quiet"]
    assert cli_main(fail) == 2
    assert (out / "identification.json").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []
    # inline controller options and IDIM on the same file
    assert (
        cli_main(
            [
                "identify",
                str(path),
                "--method",
                "idim-ls",
                "--out",
                str(tmp_path / "i"),
                "--no-figures",
                "--quiet",
            ]
        )
        == 0
    )
    d2 = json.loads((tmp_path / "i" / "identification.json").read_text())
    assert d2["parameters"]["inertia"]["value"] == pytest.approx(0.01, rel=2e-2)
