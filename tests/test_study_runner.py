"""The study runner: registry, atomic result folders, the report table."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import wristdyn.study as study
from wristdyn.cli import main as cli_main
from wristdyn.exceptions import UnknownNameError
from wristdyn.study import Report, run_study


def _write_study(folder: Path, name: str, body: str) -> None:
    (folder / f"{name}.py").write_text(
        "from wristdyn.study import Report\n"
        "def run(out, short=False):\n" + "".join(f"    {line}\n" for line in body.splitlines())
    )


def test_failed_study_keeps_previous_results(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    studies = tmp_path / "studies"
    studies.mkdir()
    monkeypatch.setattr(study, "STUDY_DIR", studies)
    _write_study(
        studies, "demo", "r = Report('demo')\nr.add('x', 1.0, 2.0, 'note')\nreturn r.write(out)"
    )
    results = tmp_path / "results"
    assert run_study("demo", results, log=lambda _s: None) == {"x": 1.0, "x__thesis": 2.0}
    good = (results / "demo" / "summary.md").read_text()
    assert "| x | 2 | 1 | note |" in good
    _write_study(
        studies, "demo", "(out / 'partial.png').write_text('half')\nraise RuntimeError('diverged')"
    )
    with pytest.raises(RuntimeError, match="diverged"):
        run_study("demo", results, log=lambda _s: None)
    assert (results / "demo" / "summary.md").read_text() == good
    assert not (results / "demo" / "partial.png").exists()
    assert sorted(p.name for p in results.iterdir()) == ["demo"]  # no temp folders left


def test_unknown_study_lists_the_known_ones(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    studies = tmp_path / "studies"
    studies.mkdir()
    _write_study(studies, "alpha", "return Report('a').write(out)")
    monkeypatch.setattr(study, "STUDY_DIR", studies)
    with pytest.raises(UnknownNameError, match="known studies: alpha"):
        run_study("beta", tmp_path / "r")
    assert cli_main(["study", "beta", "--out", str(tmp_path / "r")]) == 2
    assert "known studies: alpha" in capsys.readouterr().err


def test_calibration_study_runs(tmp_path: Path) -> None:
    metrics = run_study("calibration", tmp_path, short=True, log=lambda _s: None)
    on_disk = json.loads((tmp_path / "calibration" / "metrics.json").read_text())
    assert on_disk == metrics
    for axis in "XZY":
        model = metrics[f"no_load_speed_{axis}_deg_s"]
        thesis = metrics[f"no_load_speed_{axis}_deg_s__thesis"]
        assert abs(model - thesis) / thesis < 0.05
    assert (tmp_path / "calibration" / "no_load_speeds.png").stat().st_size > 1000


def test_report_formats_missing_thesis_values() -> None:
    r = Report("t")
    r.add("a", 0.5, None, "model only")
    r.add("b", float("nan"), 3.0)
    md = r.markdown()
    assert "| a | — | 0.5 | model only |" in md and "| b | 3 | — |  |" in md


def test_references_outside_joint_limits_are_refused() -> None:
    """Rig 1 travels 0-90 deg (thesis 3.3): a 120 deg step or a ±45 deg sine is flagged
    with the joint, the value and the limits named (a warning, an error when strict)."""
    import warnings

    from wristdyn.closed_loop import (
        ReferenceLimitWarning,
        check_reference,
        rig_plant,
        sine_reference,
        step_reference,
    )
    from wristdyn.exceptions import ParameterError

    pl = rig_plant("tendon_rig_1dof")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert step_reference(pl, {"shaft": 0.7}, 0.1).shape == (100, 1)
    with pytest.warns(ReferenceLimitWarning, match=r"'shaft' reaches 120.00 deg.*\[0.0, 90.0\]"):
        ref = step_reference(pl, {"shaft": 2.0944}, 0.1)
    with pytest.raises(ParameterError, match=r"'shaft' reaches 120.00 deg at sample 0"):
        check_reference(pl, ref, strict=True)
    with pytest.warns(ReferenceLimitWarning, match=r"'shaft' reaches -45.00 deg"):
        sine_reference(pl, {"shaft": 0.7854}, 1.0, 10.0)
    with pytest.raises(UnknownNameError, match="the rig's joints: shaft"):
        step_reference(pl, {"X": 0.1}, 0.1)
