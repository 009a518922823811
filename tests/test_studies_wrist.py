"""The ch5_wrist study (thesis 5.6-5.7) in short mode: it runs through the study registry,
writes its results, and its numbers obey the physics they illustrate.

Runtime: one short study run (three compiled closed loops of 20 s) shared by all tests;
about 30 s on a warm compile cache, under two minutes cold.
"""

from __future__ import annotations

import json
import math

import pytest

from wristdyn.calibration import THESIS_NO_LOAD_DEG_S
from wristdyn.study import run_study

AXES = ("X", "Z", "Y")
FIGURES = (
    "open_loop_10V.png",
    "step_responses.png",
    "sine_1p0.png",
    "sine_0p261.png",
    "sine_Y_saturation.png",
)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    lines: list[str] = []
    metrics = run_study("ch5_wrist", out, short=True, log=lines.append)
    return out / "ch5_wrist", metrics, lines


def test_writes_metrics_summary_and_figures(study):
    """metrics.json (equal to the returned metrics, nan for "never"), a summary table with
    thesis values, and every figure as a non-trivial PNG."""
    folder, metrics, lines = study
    saved = json.loads((folder / "metrics.json").read_text())
    assert saved.keys() == metrics.keys()
    for key, value in metrics.items():
        if isinstance(value, float) and math.isnan(value):
            assert math.isnan(saved[key]), key
        else:
            assert saved[key] == value, key
    summary = (folder / "summary.md").read_text()
    assert "| metric | thesis | wristdyn | note |" in summary
    assert "| 10 V speed Y, axis alone [deg/s] | 16.8 |" in summary
    for name in FIGURES:
        data = (folder / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    assert lines[0].startswith("[ch5_wrist] running (short)")
    assert metrics["horizon_s"] == 20.0


def test_no_load_speeds_match_the_thesis(study):
    """Each axis alone at 10 V: within 5 % of thesis 5.7 (58.5, 58.5, 16.8 deg/s)."""
    _, m, _ = study
    for j in AXES:
        assert m[f"no_load_alone_{j}_deg_s"] == pytest.approx(THESIS_NO_LOAD_DEG_S[j], rel=0.05)


def test_common_input_speeds_follow_the_rigid_tendon_kinematics(study):
    """All pairs at ±10 V at once: the simulated joint speeds (ODE with elastic tendons)
    equal v = R⁺ r_m ω_NL (no-load motor speeds, rigid tendons) within 1 %, and the idler
    terms slow the distal axes: X < Z < X alone, Y unchanged (0.5 %)."""
    _, m, _ = study
    for j in AXES:
        assert m[f"no_load_common_{j}_deg_s"] == pytest.approx(
            m[f"no_load_common_{j}_rigid_deg_s"], rel=0.01
        )
    assert m["no_load_common_X_deg_s"] < m["no_load_common_Z_deg_s"] < m["no_load_alone_X_deg_s"]
    assert m["no_load_common_Y_deg_s"] == pytest.approx(m["no_load_alone_Y_deg_s"], rel=0.005)


def test_step_times_respect_the_speed_limit(study):
    """No controller enters the 2 % band of a 45° step before the joint could get there
    at its 10 V no-load speed: t_reached ≥ 0.98·45° / v_NL. The adjusted observer settles
    before the overshooting cascade on every axis; the thesis-design observer stalls short
    of the target on X and Z (motor Coulomb friction vs the small g1), by more than 1°."""
    _, m, _ = study
    for j in AXES:
        t_min = 0.98 * 45.0 / m[f"no_load_alone_{j}_deg_s"]
        for name in ("cascade", "observer_adjusted"):
            assert m[f"step_reached_{j}_{name}_s"] >= t_min
        assert m[f"step_settled_{j}_observer_adjusted_s"] < m[f"step_settled_{j}_cascade_s"]
        assert m[f"step_gain_settled_{j}_s"] > 0
    for j in ("X", "Z"):
        assert math.isnan(m[f"step_reached_{j}_observer_thesis_s"])
        assert m[f"step_final_error_{j}_observer_thesis_deg"] < -1.0


@pytest.mark.parametrize("controller", ["cascade", "observer_adjusted"])
def test_sinusoid_errors_y_saturates(study, controller):
    """90° at 0.261 rad/s on all axes: Y's demand (23.5 °/s) exceeds its 16.8 °/s, so

    * Y's mean and max errors exceed X's and Z's by a factor > 2,
    * Y's pair is at 10 V for > 20 % of the run, X's and Z's never,
    * while at 10 V, Y turns at its open-loop no-load speed (within 2 %);

    X and Z, alike but for the idler coupling X also gets from Z, agree within a factor
    1.25 under the cascade (which compensates the idler terms in its motor references)
    and 1.6 under the per-joint observer (which does not)."""
    _, m, _ = study
    key = "sine_0.261_{}_{}_" + controller

    def get(what: str, j: str, suffix: str = "_deg") -> float:
        return m[key.format(what, j) + suffix]

    for what in ("mean_error", "max_error"):
        assert get(what, "Y") > 2 * max(get(what, "X"), get(what, "Z"))
    assert get("saturated_fraction", "Y", "") > 0.2
    assert get("saturated_fraction", "X", "") == 0.0
    assert get("saturated_fraction", "Z", "") == 0.0
    assert get("saturated_speed", "Y", "_deg_s") == pytest.approx(
        m["no_load_alone_Y_deg_s"], rel=0.02
    )
    factor = 1.25 if controller == "cascade" else 1.6
    ratio = get("mean_error", "X") / get("mean_error", "Z")
    assert 1 / factor <= ratio <= factor


def test_chapter5_inconsistencies(study):
    """α from the drive is the thesis's |α| = KtKe/(J R) = 42.34 times the gearhead
    efficiency (0.70) to 1 %, and positive; no continuous Routh critical gain exists."""
    _, m, _ = study
    for j in AXES:
        assert m[f"alpha_{j}_per_s"] == pytest.approx(0.70 * 42.34, rel=0.01)
    assert m["routh_kcr_continuous"] == math.inf
    assert m["routh_kcr_continuous__thesis"] == 57.64
    assert 0 < m["routh_kcr_sampled"] < 57.64


def test_observer_couples_and_loses_pretension(study):
    """Why the per-joint observer tracks X and Z worse than the cascade at 0.261 rad/s:

    * coupling: X and Z driven alone track alike (within 10 %), and driving all three
      axes raises X's error more than Z's (X's tendons cross both Y's and Z's idlers);
    * pretension: the observer's ±u pairs pay out tendon (X opens > 0.3° of backlash),
      the cascade's per-motor speed loops hold it (X and Z < 0.05°)."""
    _, m, _ = study
    x_alone = m["sine_0.261_alone_mean_error_X_observer_adjusted_deg"]
    z_alone = m["sine_0.261_alone_mean_error_Z_observer_adjusted_deg"]
    assert x_alone == pytest.approx(z_alone, rel=0.10)
    x_all = m["sine_0.261_mean_error_X_observer_adjusted_deg"]
    z_all = m["sine_0.261_mean_error_Z_observer_adjusted_deg"]
    assert x_all - x_alone > z_all - z_alone > 0
    assert m["sine_0.261_backlash_X_observer_adjusted_deg"] > 0.3
    for j in ("X", "Z"):
        assert m[f"sine_0.261_backlash_{j}_cascade_deg"] < 0.05
        assert m[f"sine_0.261_mean_error_{j}_cascade_deg"] < x_all
