"""Rig parameters, URDF generation and validation, loading errors."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from wristdyn.cli import main as cli_main
from wristdyn.exceptions import ParameterError, UnknownNameError, URDFError, WristdynError
from wristdyn.geometry import Box, Cylinder, check_inertia, compose
from wristdyn.model import URDF_DIR, load_rig
from wristdyn.params import describe
from wristdyn.rigs import RIGS, get_rig
from wristdyn.urdf_writer import urdf_text, write_atomic

#: what a source may cite: the thesis (text, tables, appendices), a catalogue line, a
#: calibration against a thesis result, the design notes' list of thesis inconsistencies,
#: or a stated assumption
SOURCE_KINDS = ("thesis", "Pittman", "calibrated", "DESIGN.md known inconsistencies", "assumption")

GOOD = {name: (URDF_DIR / f"{name}.urdf").read_text() for name in RIGS}


@pytest.mark.parametrize("name", list(RIGS))
def test_every_rig_parameter_has_unit_and_source(name: str) -> None:
    fields = describe(get_rig(name))
    assert fields
    for f in fields:
        assert f.unit, f"{name}.{f.name} has no unit"
        assert f.source, f"{name}.{f.name} has no source"
        assert f.source.startswith(SOURCE_KINDS), f"{name}.{f.name}: {f.source!r}"


@pytest.mark.parametrize("name", list(RIGS))
def test_committed_urdf_matches_generator(name: str, tmp_path: Path) -> None:
    """A committed URDF that differs from what `wristdyn urdf build` writes fails here."""
    assert cli_main(["urdf", "build", "--out", str(tmp_path)]) == 0
    generated = (tmp_path / f"{name}.urdf").read_text()
    assert generated == GOOD[name], f"urdf/{name}.urdf is stale: run `wristdyn urdf build`"
    assert generated == urdf_text(get_rig(name).description())


def test_solid_inertia_against_textbook() -> None:
    """Composite inertia vs hand computation: two equal boxes side by side along x form
    one box of twice the length."""
    half = 0.05
    pair = compose(
        (
            Box((half, 0.02, 0.03), (-half / 2, 0, 0), "steel"),
            Box((half, 0.02, 0.03), (half / 2, 0, 0), "steel"),
        )
    )
    whole = Box((2 * half, 0.02, 0.03), (0, 0, 0), "steel").mass_properties()
    assert pair.mass == pytest.approx(whole.mass, rel=1e-14)
    assert np.allclose(pair.inertia, whole.inertia, rtol=1e-12, atol=0)
    # a tube's axial inertia equals solid(outer) − solid(inner)
    tube = Cylinder(0.02, 0.01, "z", (0, 0, 0), "aluminium", inner_radius=0.015).mass_properties()
    so = Cylinder(0.02, 0.01, "z", (0, 0, 0), "aluminium").mass_properties()
    si = Cylinder(0.015, 0.01, "z", (0, 0, 0), "aluminium").mass_properties()
    assert tube.inertia[2, 2] == pytest.approx(so.inertia[2, 2] - si.inertia[2, 2], rel=1e-12)
    assert tube.inertia[0, 0] == pytest.approx(so.inertia[0, 0] - si.inertia[0, 0], rel=1e-12)


def test_inertia_validity_checks() -> None:
    check_inertia(np.diag([1.0, 1.0, 1.5]), "ok")
    with pytest.raises(ParameterError, match="positive definite"):
        check_inertia(np.diag([1.0, -1.0, 1.0]), "bad")
    with pytest.raises(ParameterError, match="triangle"):
        check_inertia(np.diag([1.0, 1.0, 3.0]), "bad")
    with pytest.raises(ParameterError, match="radius"):
        Cylinder(-0.01, 0.1, "z", (0, 0, 0), "steel")
    with pytest.raises(ParameterError, match="unknown material"):
        Box((0.1, 0.1, 0.1), (0, 0, 0), "cheese")


def _write(tmp_path: Path, text: str, name: str = "bad.urdf") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _load_text(tmp_path: Path, text: str) -> None:
    load_rig(_write(tmp_path, text))


WRIST = GOOD["spherical_wrist_3dof"]
RIG1 = GOOD["tendon_rig_1dof"]


def _drop_inertial(text: str, link: str) -> str:
    return re.sub(
        rf'(<link name="{link}">)\s*<inertial>.*?</inertial>', r"\1", text, count=1, flags=re.S
    )


@pytest.mark.parametrize(
    ("mutate", "pattern"),
    [
        (lambda t: _drop_inertial(t, "hand"), r"link name='hand'.*no <inertial>"),
        (
            lambda t: re.sub(
                r'(<link name="hand">.*?ixx=")[^"]*', r"\g<1>-1e-4", t, count=1, flags=re.S
            ),
            r"link name='hand'.*positive definite",
        ),
        (
            lambda t: re.sub(
                r'(<link name="hand">.*?izz=")[^"]*', r"\g<1>1.0", t, count=1, flags=re.S
            ),
            r"link name='hand'.*triangle",
        ),
        (
            lambda t: re.sub(
                r'(<link name="hand">.*?<mass value=")[^"]*', r"\g<1>0", t, count=1, flags=re.S
            ),
            r"link name='hand'.*mass",
        ),
        (
            lambda t: t.replace('<axis xyz="1 0 0"/>', '<axis xyz="0 0 0"/>'),
            r"joint name='X'.*zero",
        ),
        (
            lambda t: t.replace('<axis xyz="1 0 0"/>', '<axis xyz="0 2 0"/>'),
            r"joint name='X'.*not a unit vector",
        ),
        (
            lambda t: t.replace(
                '<joint name="Z" type="revolute">', '<joint name="Z" type="screw">'
            ),
            r"joint name='Z'.*unknown joint type 'screw'.*revolute",
        ),
        (
            lambda t: re.sub(
                r'(<joint name="X" type="revolute">.*?<origin xyz=")0 0 0',
                r"\g<1>0 0.01 0",
                t,
                count=1,
                flags=re.S,
            ),
            r"spherical.*miss",
        ),
        (lambda t: t.replace("<robot", "<robox").replace("</robot>", "</robox>"), r"<robox>"),
        (lambda t: t[: len(t) // 2], r"not well-formed XML"),
    ],
    ids=[
        "no-inertial",
        "not-pd",
        "triangle",
        "zero-mass",
        "zero-axis",
        "nonunit-axis",
        "unknown-type",
        "axes-miss",
        "not-robot",
        "truncated",
    ],
)
def test_malformed_urdf_raises_urdf_error(tmp_path: Path, mutate, pattern: str) -> None:
    bad = mutate(WRIST)
    assert bad != WRIST
    path = _write(tmp_path, bad)
    with pytest.raises(URDFError, match=pattern) as err:
        load_rig(path)
    assert str(path.resolve()) in str(err.value) or str(path) in str(err.value)
    assert isinstance(err.value, WristdynError) and isinstance(err.value, ValueError)


def test_serial_rig_may_have_offset_axes(tmp_path: Path) -> None:
    """The spherical check applies to rigs that declare it; a serial rig is not checked."""
    text = RIG1.replace('<origin xyz="0 0 0.2"', '<origin xyz="0.01 0 0.2"')
    rig = load_rig(_write(tmp_path, text, "offset.urdf"))
    assert rig.kind == "serial"


def test_loading_errors(tmp_path: Path) -> None:
    with pytest.raises(UnknownNameError, match="known rigs: tendon_rig_1dof, spherical_wrist_3dof"):
        load_rig("wrist9000")
    with pytest.raises(URDFError, match="no such file"):
        load_rig(tmp_path / "missing.urdf")
    with pytest.raises(URDFError, match="folder"):
        load_rig(str(tmp_path) + "/")
    (tmp_path / "bin.urdf").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(URDFError, match=r"bin\.urdf"):
        load_rig(tmp_path / "bin.urdf")


def test_cli_reports_errors_without_traceback(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert cli_main(["urdf", "check", str(tmp_path / "nope.urdf")]) == 2
    err = capsys.readouterr().err
    assert "no such file" in err and "Traceback" not in err
    assert cli_main(["params", "nosuchrig"]) == 2
    assert "known rigs" in capsys.readouterr().err


def test_atomic_write_keeps_old_file_on_failure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "rig.urdf"
    write_atomic(target, "old content\n")

    class Boom(RuntimeError):
        pass

    def failing_fsync(_fd: int) -> None:
        raise Boom("disk full")

    monkeypatch.setattr("os.fsync", failing_fsync)
    with pytest.raises(Boom):
        write_atomic(target, "new half-written content")
    assert target.read_text() == "old content\n"
    assert [p.name for p in tmp_path.iterdir()] == ["rig.urdf"]


def test_summary_command(tmp_path: Path) -> None:
    import json

    assert cli_main(["summary", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "summary.json").read_text())
    assert [d["rig"] for d in data] == list(RIGS)
    wrist = data[1]
    m0 = np.array(wrist["mass_matrix_home_kgm2"])
    assert m0.shape == (3, 3) and np.all(np.linalg.eigvalsh(m0) > 0)
    assert 1.0 <= wrist["mass_matrix_condition"]["min"] <= wrist["mass_matrix_condition"]["max"]
