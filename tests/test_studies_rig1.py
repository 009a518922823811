"""The thesis-reproduction studies ch2_observer, ch3_rig1 and ch4_friction in short mode.

Each study runs once (module fixture) through :func:`wristdyn.study.run_study` into a
temporary folder; the tests check the written files and physics that the numbers must
obey, each against an independent computation or a physical argument (tolerances stated).
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.optimize import brentq

from wristdyn.drive import FEEDBACK_MS150, MS150_DISC_INERTIA, PITTMAN_GM14602D261
from wristdyn.study import load_study, run_study

STUDIES = ("ch2_observer", "ch3_rig1", "ch4_friction")


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Path, dict[str, Any]]]:
    out = tmp_path_factory.mktemp("studies")
    lines: list[str] = []
    res = {}
    for name in STUDIES:
        metrics = run_study(name, out, short=True, log=lines.append)
        res[name] = (out / name, metrics)
    assert any("done in" in line for line in lines)
    return res


@pytest.mark.parametrize("name", STUDIES)
def test_study_writes_its_files(results: dict[str, tuple[Path, dict[str, Any]]], name: str) -> None:
    folder, metrics = results[name]
    on_disk = json.loads((folder / "metrics.json").read_text())
    assert on_disk.keys() == metrics.keys()
    summary = (folder / "summary.md").read_text()
    assert "| metric | thesis | wristdyn | note |" in summary
    # every table row has exactly the four columns (no stray pipes in labels or notes)
    rows = [ln for ln in summary.splitlines() if ln.startswith("| ") and "---" not in ln]
    assert len(rows) > 5
    for ln in rows:
        assert ln.replace("\\|", "").count("|") == 5, ln
    assert list(folder.glob("*.png"))
    assert not list(folder.parent.glob(f".{name}.*")), "temporary folder left behind"


# ----------------------------------------------------------------------------- ch2


def test_ch2_feedforward_reduces_steady_state_error(results: Any) -> None:
    """The CLM feedforward cancels the Coulomb torque during the motion, so the disc sticks
    nearer the target than without it, at every friction level of the sweep; the
    frictionless loop (type 1 plant, exact DC gain) ends nearer still than without ff."""
    m = results["ch2_observer"][1]
    assert m["steady_state_error_ff"] < m["steady_state_error_no_ff"]
    for row in m["coulomb_sweep"]:
        assert row["sse_ff"] < row["sse_no_ff"], row
    assert m["steady_state_error_linear"] < m["steady_state_error_no_ff"]
    # without feedforward the stall error grows with the friction level
    errs = [row["sse_no_ff"] for row in sorted(m["coulomb_sweep"], key=lambda r: r["coulomb"])]
    assert all(b > a for a, b in itertools.pairwise(errs))


def test_ch2_alpha_sign_and_poles(results: Any) -> None:
    """Open-loop pole +1.2 with the printed α, −α with the physical one; four closed-loop
    poles at −α/3 with α = K1 Ke/(J R) recomputed here from the data set (1e-3 1/s: the
    4-fold root splits numerically)."""
    m = results["ch2_observer"][1]
    mo = FEEDBACK_MS150.motor
    alpha = mo.Kt * mo.Ke / ((mo.J_rotor + MS150_DISC_INERTIA) * mo.R)
    assert m["open_loop_pole_printed_alpha"] == pytest.approx(1.2, abs=1e-12)
    assert m["open_loop_pole_physical_alpha"] == pytest.approx(-alpha, rel=1e-9)
    assert m["closed_loop_max_re_physical"] == pytest.approx(-alpha / 3, abs=1e-3)
    assert m["closed_loop_max_re_printed_gains"] > 0
    assert m["closed_loop_max_re_printed_alpha_formulas"] > 0
    assert math.isfinite(m["printed_design_time_to_4x_step"])


def test_ch2_frictionless_rise_time_matches_closed_form(results: Any) -> None:
    """Output-coordinate observer started at the true state: the reference response is
    the feedback loop's, θ/r = 1 − (1 + p t) e^{−p t} for the double pole p = α/3; its
    10→90 % rise time from that formula agrees with the simulation to 0.5 % (ZOH at 1 kHz
    against a 2.5 s time constant)."""
    m = results["ch2_observer"][1]
    mo = FEEDBACK_MS150.motor
    p = mo.Kt * mo.Ke / ((mo.J_rotor + MS150_DISC_INERTIA) * mo.R) / 3.0

    def level(y: float) -> float:
        return brentq(lambda x: 1 - (1 + x) * math.exp(-x) - y, 1e-9, 50.0) / p

    assert m["rise_time_linear"] == pytest.approx(level(0.9) - level(0.1), rel=5e-3)


# ----------------------------------------------------------------------------- ch3


def _p2p(m: dict[str, Any], case: str) -> list[float]:
    return [row["p2p"] for row in m["slack_sweep"][case]]


def test_ch3_slack_degrades_tracking_monotonically(results: Any) -> None:
    """Without the TSAS a slack is backlash between motors and shaft: the limit cycle grows
    with it (non-decreasing, and at the largest slack at least 3x the zero-slack hunting);
    the conventional routing (softer, proportionally more slack) is worse than the
    end-anchored pair at every slack > 0."""
    m = results["ch3_rig1"][1]
    for case in ("anchored, no TSAS", "conventional, no TSAS"):
        amp = _p2p(m, case)
        assert all(b >= a for a, b in itertools.pairwise(amp)), (case, amp)
        assert amp[-1] > 3 * amp[0], (case, amp)
    anch, conv = _p2p(m, "anchored, no TSAS"), _p2p(m, "conventional, no TSAS")
    assert all(c > a for a, c in zip(anch[1:], conv[1:], strict=True))


def test_ch3_tsas_absorbs_the_slack(results: Any) -> None:
    """Every swept slack (≤ 2 mm, ≤ 4.9 mm conventional) is within the TSAS travel of 5 mm:
    with it the tendons stay taut, so the response hardly depends on the slack (within
    20 % of the zero-slack value) and beats the bare rig at every slack > 0."""
    m = results["ch3_rig1"][1]
    for routing in ("anchored", "conventional"):
        tsas = _p2p(m, f"{routing}, TSAS")
        bare = _p2p(m, f"{routing}, no TSAS")
        assert max(tsas) <= 1.2 * tsas[0]
        assert all(t < b for t, b in zip(tsas[1:], bare[1:], strict=True))


def test_ch3_critical_gain_is_a_unit_circle_root(results: Any) -> None:
    """Kcr and Pcr from the bisection put a root of P0 + Kcr P1 on the unit circle at
    z = e^{±j 2π Ts/Pcr}: checked by evaluating the polynomials there (relative 1e-6 of
    |P0|); and ZN Ti/Td are half and an eighth of Pcr."""
    m = results["ch3_rig1"][1]
    ch3 = load_study("ch3_rig1")
    from wristdyn.closed_loop import default_cascade, rig_plant

    pl = rig_plant("tendon_rig_1dof")
    loop = ch3.position_loop(pl, default_cascade(pl))
    z = np.exp(1j * 2 * math.pi * loop.ts / m["position_pcr"])
    p0, p1 = np.polyval(loop.den, z), np.polyval(loop.num, z)
    assert abs(p0 + m["position_kcr"] * p1) <= 1e-6 * abs(p0)
    assert m["position_ti"] == pytest.approx(0.5 * m["position_pcr"], rel=1e-12)
    assert m["position_td"] == pytest.approx(0.125 * m["position_pcr"], rel=1e-12)
    assert m["position_kp"] == pytest.approx(0.6 * m["position_kcr"], rel=1e-12)


def test_ch3_integral_action_beats_the_observer_at_rest(results: Any) -> None:
    """The PID cascade integrates the error away against the gearmotors' friction; the
    observer + state feedback has no integrator and keeps the error at which its drive
    falls below that friction."""
    m = results["ch3_rig1"][1]
    assert m["pid_final_error"] < m["observer_final_error"]
    assert math.isfinite(m["pid_reach_time"])


# ----------------------------------------------------------------------------- ch4


def test_ch4_fit_lowers_the_mean_difference(results: Any) -> None:
    """Least squares from the best of the grid and the thesis's levels can only lower the
    squared residual; the mean absolute difference follows it in every experiment."""
    m = results["ch4_friction"][1]
    for trial in m["trials"]:
        assert trial["mad_fit"] < trial["mad_nominal"], trial
        assert trial["static_fit"] > trial["kinetic_fit"] > 0
    assert m["mean_diff_fitted"] < m["mean_diff_nominal"]


def test_ch4_shaft_friction_is_swamped_by_the_gearmotors(results: Any) -> None:
    """Σ η N T_c of the two gearmotors, recomputed from the catalogue data set, is two
    orders above the shaft friction; under velocity loops that hold the motor speeds,
    doubling the shaft friction moves the trace by less than one pot ADC step."""
    m = results["ch4_friction"][1]
    gm = PITTMAN_GM14602D261
    tau = 2 * gm.gearbox.efficiency * gm.ratio * gm.motor.coulomb
    assert m["gearmotor_friction_at_shaft"] == pytest.approx(tau, rel=1e-9)
    assert tau > 100 * m["static_nominal"]
    assert m["sensitivity_default_cascade"] < m["pot_lsb_deg"]
