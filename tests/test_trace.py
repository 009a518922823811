"""Trace I/O and validation (wristdyn.trace).

Files are written by writers independent of wristdyn (csv module, scipy.io.savemat,
h5py with a MATLAB-v7.3-like layout, pyarrow) and read back with ``load_trace``; values
must come back bit-exact (CSV uses ``repr`` floats, which round-trip exactly). Unit
conversions are compared with numpy's own (np.deg2rad) or with the defining constant at
1 ulp-level tolerance (rtol 1e-15).
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import scipy.io as sio

from wristdyn.exceptions import ParameterError, TraceError, UnknownNameError
from wristdyn.trace import (
    SUPPORTED_EXTENSIONS,
    Trace,
    known_units,
    load_trace,
    resample,
    sampling_irregularities,
    to_si,
    unit_info,
)

N = 200
DT = 1e-3
KDRIVE = 2.5  # stored drive gain [N/V]

MAPPING = {"time": "t", "input": "u", "position": ("q1", "q2", "q3"), "reference": "r"}
UNITS = {"input": "V", "position": "rad", "reference": "rad"}


@pytest.fixture
def raw() -> dict[str, np.ndarray]:
    """Synthetic raw channels: time [s], input [V], 3-joint position [rad], reference [rad]."""
    rng = np.random.default_rng(20240611)
    t = np.arange(N) * DT
    return {
        "t": t,
        "u": rng.normal(0.0, 3.0, N),
        "q": rng.normal(0.0, 0.5, (N, 3)),
        "r": rng.uniform(-1.0, 1.0, N),
    }


# ------------------------------------------------------------ independent writers


def write_csv(path: Path, raw: dict[str, np.ndarray], comments: tuple[str, ...] = ()) -> None:
    with open(path, "w", newline="") as fh:
        for c in (f"# Kdrive = {KDRIVE!r}", *comments):
            fh.write(c + "\n")
        w = csv.writer(fh)
        w.writerow(["t", "u", "q1", "q2", "q3", "r"])
        for k in range(raw["t"].size):
            q = raw["q"][k]
            w.writerow([repr(float(x)) for x in (raw["t"][k], raw["u"][k], *q, raw["r"][k])])


def write_mat5(path: Path, raw: dict[str, np.ndarray], **extra: Any) -> None:
    variables = {
        "t": raw["t"].reshape(-1, 1),  # column vector (N, 1)
        "u": raw["u"].reshape(-1, 1),
        "q": raw["q"],  # (N, 3) matrix
        "r": raw["r"].reshape(1, -1),  # row vector (1, N)
        "Kdrive": np.array([[KDRIVE]]),  # 1x1
        "note": "bench run 3",
        **extra,
    }
    sio.savemat(path, variables)


def _h5_var(group: h5py.Group, name: str, value: Any) -> None:
    """Store one variable the way MATLAB -v7.3 does (column-major → transposed in HDF5)."""
    if isinstance(value, dict):
        g = group.create_group(name)
        g.attrs["MATLAB_class"] = np.bytes_("struct")
        for k, v in value.items():
            _h5_var(g, k, v)
    elif isinstance(value, str):
        codes = np.array([[ord(c) for c in value]], dtype=np.uint16)  # MATLAB 1xL
        ds = group.create_dataset(name, data=codes.T)
        ds.attrs["MATLAB_class"] = np.bytes_("char")
        ds.attrs["MATLAB_int_decode"] = np.int32(2)
    else:
        a = np.asarray(value, dtype=np.float64)
        a = a.reshape(1, 1) if a.ndim == 0 else a
        ds = group.create_dataset(name, data=a.T)
        ds.attrs["MATLAB_class"] = np.bytes_("double")


def write_mat73(path: Path, variables: dict[str, Any]) -> None:
    with h5py.File(path, "w", userblock_size=512) as f:
        for name, value in variables.items():
            _h5_var(f, name, value)
    text = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Tue Jun 11 10:00:00 2024 "
    text += b"HDF5 schema 1.00 ."
    header = text.ljust(116, b" ") + b"\0" * 8 + (0x0200).to_bytes(2, "little") + b"IM"
    with open(path, "r+b") as fh:
        fh.write(header.ljust(512, b"\0"))


def write_mat73_default(path: Path, raw: dict[str, np.ndarray]) -> None:
    write_mat73(
        path,
        {
            "t": raw["t"].reshape(-1, 1),
            "u": raw["u"].reshape(-1, 1),
            "q": raw["q"],
            "r": raw["r"].reshape(1, -1),
            "Kdrive": KDRIVE,
            "note": "bench run 3",
        },
    )


def write_parquet(path: Path, raw: dict[str, np.ndarray]) -> None:
    cols = {"t": raw["t"], "u": raw["u"], "r": raw["r"]}
    cols.update({f"q{j + 1}": raw["q"][:, j] for j in range(3)})
    table = pa.table(cols).replace_schema_metadata({"Kdrive": repr(KDRIVE)})
    pq.write_table(table, path)


WRITERS = {
    "csv": (".csv", write_csv),
    "mat5": (".mat", write_mat5),
    "mat73": (".mat", write_mat73_default),
    "parquet": (".parquet", write_parquet),
}
POSITION_NAME = {
    "csv": ("q1", "q2", "q3"),
    "parquet": ("q1", "q2", "q3"),
    "mat5": "q",
    "mat73": "q",
}


def written(tmp_path: Path, fmt: str, raw: dict[str, np.ndarray]) -> Path:
    ext, writer = WRITERS[fmt]
    path = tmp_path / f"run_{fmt}{ext}"
    writer(path, raw)
    return path


def mapping_for(fmt: str) -> dict[str, Any]:
    return {**MAPPING, "position": POSITION_NAME[fmt]}


# ------------------------------------------------------------------------- loading


@pytest.mark.parametrize("fmt", list(WRITERS))
def test_load_every_format_exact(tmp_path: Path, raw: dict[str, np.ndarray], fmt: str) -> None:
    path = written(tmp_path, fmt, raw)
    tr = load_trace(path, mapping_for(fmt), units=UNITS)
    # values exactly as written (float64 stored; CSV repr round-trips exactly)
    assert np.array_equal(tr.time, raw["t"])
    assert np.array_equal(tr["input"], raw["u"])
    assert np.array_equal(tr["reference"], raw["r"])
    assert tr["position"].shape == (N, 3)
    assert np.array_equal(tr["position"], raw["q"])
    assert tr.channel_names == ("input", "position", "reference")
    assert tr.units == {"time": "s", "input": "V", "position": "rad", "reference": "rad"}
    assert tr.source == str(path)
    assert (
        tr.meta["format"]
        == {"csv": "csv", "mat5": "mat-v5", "mat73": "mat-v7.3", "parquet": "parquet"}[fmt]
    )
    assert tr.dt == pytest.approx(DT, rel=1e-12)
    assert len(tr) == N


def test_matlab_vectors_squeezed_and_v73_not_transposed(
    tmp_path: Path, raw: dict[str, np.ndarray]
) -> None:
    # a deliberately non-square, non-symmetric matrix: a wrong transpose cannot pass
    for fmt in ("mat5", "mat73"):
        tr = load_trace(written(tmp_path, fmt, raw), mapping_for(fmt), units=UNITS)
        assert tr["input"].shape == (N,)  # stored (N, 1)
        assert tr["reference"].shape == (N,)  # stored (1, N)
        assert tr["position"][:, 1].tolist() == raw["q"][:, 1].tolist()
    with h5py.File(tmp_path / "run_mat73.mat", "r") as f:
        assert f["q"].shape == (3, N)  # the v7.3 layout the reader must undo
    with open(tmp_path / "run_mat73.mat", "rb") as fh:
        assert fh.read(19) == b"MATLAB 7.3 MAT-file"


def test_mat_struct_fields_by_dotted_name(tmp_path: Path, raw: dict[str, np.ndarray]) -> None:
    p5 = tmp_path / "s5.mat"
    sio.savemat(p5, {"data": {"t": raw["t"].reshape(-1, 1), "q": raw["q"], "gain": 4.0}})
    p73 = tmp_path / "s73.mat"
    write_mat73(p73, {"data": {"t": raw["t"].reshape(-1, 1), "q": raw["q"], "gain": 4.0}})
    for p in (p5, p73):
        tr = load_trace(
            p,
            {"time": "data.t", "position": "data.q"},
            scales={"position": "data.gain"},
            units={"position": "rad"},
        )
        assert np.array_equal(tr["position"], raw["q"] * 4.0)


@pytest.mark.parametrize("fmt", list(WRITERS))
def test_scale_by_number_and_by_stored_scalar(
    tmp_path: Path, raw: dict[str, np.ndarray], fmt: str
) -> None:
    path = written(tmp_path, fmt, raw)
    tr = load_trace(
        path,
        mapping_for(fmt),
        scales={"input": "Kdrive", "reference": -2.0},
        units={**UNITS, "input": "N"},
    )
    assert np.array_equal(tr["input"], raw["u"] * KDRIVE)
    assert np.array_equal(tr["reference"], raw["r"] * -2.0)
    assert tr.units["input"] == "N"
    assert tr.meta["scales"]["input"] == KDRIVE
    assert tr.meta["scale_names"] == {"input": "Kdrive"}


@pytest.mark.parametrize("fmt", list(WRITERS))
def test_scale_name_missing_or_not_scalar(
    tmp_path: Path, raw: dict[str, np.ndarray], fmt: str
) -> None:
    path = written(tmp_path, fmt, raw)
    with pytest.raises(TraceError) as exc:
        load_trace(path, mapping_for(fmt), scales={"input": "Kgain"}, units=UNITS)
    msg = str(exc.value)
    assert "'input'" in msg and "'Kgain'" in msg and "not found" in msg and "Kdrive" in msg
    with pytest.raises(TraceError, match=r"'input'.*'r'.* not a scalar \(shape"):
        load_trace(path, mapping_for(fmt), scales={"input": "r"}, units=UNITS)


def test_scale_must_be_finite_nonzero_number(tmp_path: Path, raw: dict[str, np.ndarray]) -> None:
    path = written(tmp_path, "mat5", raw)
    with pytest.raises(TraceError, match=r"'input' must be finite and non-zero, got 0\.0"):
        load_trace(path, mapping_for("mat5"), scales={"input": 0.0}, units=UNITS)
    with pytest.raises(TraceError, match="number or the name"):
        load_trace(path, mapping_for("mat5"), scales={"input": [1.0]}, units=UNITS)  # type: ignore[dict-item]
    with pytest.raises(TraceError, match=r"scales given for \['inptu'\]"):
        load_trace(path, mapping_for("mat5"), scales={"inptu": 1.0}, units=UNITS)


def test_indexed_columns_requested_by_base_name(tmp_path: Path, raw: dict[str, np.ndarray]) -> None:
    path = tmp_path / "idx.parquet"
    cols = {"t": raw["t"], **{f"q[{j}]": raw["q"][:, j] for j in range(3)}}
    pq.write_table(pa.table(cols), path)
    tr = load_trace(path, {"position": "q"}, units={"position": "rad"})
    assert np.array_equal(tr["position"], raw["q"])


def test_parquet_list_column_is_multi_joint(tmp_path: Path, raw: dict[str, np.ndarray]) -> None:
    path = tmp_path / "list.parquet"
    q = pa.FixedSizeListArray.from_arrays(pa.array(raw["q"].reshape(-1)), 3)
    pq.write_table(pa.table({"t": raw["t"], "q": q}), path)
    tr = load_trace(path, {"position": "q"}, units={"position": "rad"})
    assert np.array_equal(tr["position"], raw["q"])


# ---------------------------------------------------------------------------- units


def test_deg_and_rpm_converted_to_si(tmp_path: Path, raw: dict[str, np.ndarray]) -> None:
    path = written(tmp_path, "mat5", raw)
    tr = load_trace(
        path, mapping_for("mat5"), units={"input": "V", "position": "deg", "reference": "rpm"}
    )
    np.testing.assert_allclose(tr["position"], np.deg2rad(raw["q"]), rtol=1e-15, atol=0)
    np.testing.assert_allclose(tr["reference"], raw["r"] * 2 * math.pi / 60, rtol=1e-15, atol=0)
    assert tr.units["position"] == "rad" and tr.units["reference"] == "rad/s"
    assert tr.meta["declared_units"]["position"] == "deg"


def test_unit_table() -> None:
    assert unit_info("Nm").unit == "N m"
    assert unit_info("oz-in").factor == pytest.approx(0.0070615518, rel=1e-8)  # 1 ozf·in
    assert unit_info("in").factor == 0.0254
    assert to_si([180.0], "deg")[0][0] == pytest.approx(math.pi, rel=1e-15)
    groups = known_units()
    assert groups["angle"] == ("rad", "deg") and "rpm" in groups["angular velocity"]
    for unit in ("furlong", "kg"):  # kg: not a channel quantity listed
        with pytest.raises(TraceError) as exc:
            unit_info(unit)
        assert f"unknown unit {unit!r}" in str(exc.value)
        assert "angle: rad, deg" in str(exc.value) and "torque: N m, oz-in" in str(exc.value)


def test_unknown_or_missing_unit_at_load(tmp_path: Path, raw: dict[str, np.ndarray]) -> None:
    path = written(tmp_path, "csv", raw)
    with pytest.raises(TraceError, match=r"channel 'position': unknown unit 'degree'.*known"):
        load_trace(path, mapping_for("csv"), units={**UNITS, "position": "degree"})
    with pytest.raises(TraceError, match=r"no unit stated for channel 'reference'"):
        load_trace(path, mapping_for("csv"), units={"input": "V", "position": "rad"})
    with pytest.raises(TraceError, match="time must be in s"):
        load_trace(path, mapping_for("csv"), units={**UNITS, "time": "rad"})


def test_trace_rejects_non_si_units() -> None:
    t = np.arange(10) * DT
    with pytest.raises(TraceError, match=r"channel 'position': unit 'deg' is not SI.*'rad'"):
        Trace(t, {"position": t}, {"position": "deg"}, "simulated: test")
    with pytest.raises(TraceError, match=r"no unit stated for channel\(s\) \['position'\]"):
        Trace(t, {"position": t}, {}, "simulated: test")


# ----------------------------------------------------------------------- validation


def _trace(t: np.ndarray, **channels: np.ndarray) -> Trace:
    return Trace(t, channels, {n: "rad" for n in channels}, "simulated: test")


def test_nan_and_inf_named_by_channel_and_sample() -> None:
    t = np.arange(2000) * DT
    q = np.zeros(2000)
    q[1234] = np.nan
    with pytest.raises(TraceError) as exc:
        _trace(t, position=q)
    assert "channel 'position' sample 1234 (t=1.234 s) is NaN" in str(exc.value)
    q3 = np.zeros((2000, 3))
    q3[17, 2] = -np.inf
    q3[400, 0] = np.inf
    with pytest.raises(TraceError) as exc:
        _trace(t, position=q3)
    msg = str(exc.value)
    assert "channel 'position' sample 17, column 2 (t=0.017 s) is -inf" in msg
    assert "2 non-finite values in all" in msg
    tn = t.copy()
    tn[5] = np.nan
    with pytest.raises(TraceError, match="time sample 5 is NaN"):
        _trace(tn, position=np.zeros(2000))


def test_time_not_increasing() -> None:
    t = np.arange(100) * DT
    t[17] = t[16]
    with pytest.raises(TraceError) as exc:
        _trace(t, position=np.zeros(100))
    assert "time is not increasing at sample 17: t[16]=0.016 s, t[17]=0.016 s" in str(exc.value)


def test_irregular_sampling_and_gap() -> None:
    t = np.arange(1000) * DT
    t[500:] += DT  # sample 500 comes 2 ms after sample 499: a gap of one sample
    with pytest.raises(TraceError) as exc:
        _trace(t, position=np.zeros(1000))
    msg = str(exc.value)
    assert "irregular sampling: sample 500" in msg
    assert "dt=0.002 s" in msg and "median 0.001 s" in msg and "tolerance 1 %" in msg
    assert "a gap of about 1 missing sample" in msg
    assert sampling_irregularities(t).tolist() == [500]
    ok = Trace(
        t, {"position": np.zeros(1000)}, {"position": "rad"}, "simulated: gap", allow_irregular=True
    )
    assert ok.dt == pytest.approx(DT, rel=1e-9)

    rng = np.random.default_rng(7)
    jitter = np.arange(1000) * DT + rng.uniform(-1e-5, 1e-5, 1000)  # up to ±2 % of dt
    with pytest.raises(TraceError, match="tolerance 1 %"):
        _trace(jitter, position=np.zeros(1000))
    Trace(
        jitter,
        {"position": np.zeros(1000)},
        {"position": "rad"},
        "simulated: jitter",
        dt_tolerance=0.05,
    )
    with pytest.raises(ParameterError, match="dt_tolerance"):
        Trace(jitter, {}, {}, "simulated: x", dt_tolerance=0.0)


def test_length_mismatch_and_transposed_matrix() -> None:
    t = np.arange(100) * DT
    with pytest.raises(
        TraceError, match="length mismatch: channel 'input' has 99 samples, time has 100"
    ):
        Trace(t, {"input": np.zeros(99)}, {"input": "N"}, "simulated: test")
    with pytest.raises(TraceError, match=r"shape \(3, 100\).*transpose"):
        _trace(t, position=np.zeros((3, 100)))


def test_validation_errors_from_files(tmp_path: Path, raw: dict[str, np.ndarray]) -> None:
    bad = dict(raw)
    bad["q"] = raw["q"].copy()
    bad["q"][42, 1] = np.nan
    path = written(tmp_path, "mat73", bad)
    with pytest.raises(TraceError) as exc:
        load_trace(path, mapping_for("mat73"), units=UNITS)
    assert str(path) in str(exc.value)
    assert "channel 'position' sample 42, column 1 (t=0.042 s) is NaN" in str(exc.value)

    p = tmp_path / "short.mat"
    sio.savemat(p, {"t": raw["t"], "u": raw["u"][:-1]})
    with pytest.raises(TraceError, match="channel 'input' has 199 samples, time has 200"):
        load_trace(p, {"input": "u"}, units={"input": "V"})

    p = tmp_path / "bad.csv"
    write_csv(p, raw)
    lines = p.read_text().splitlines()
    lines[10] = lines[10].replace(
        lines[10].split(",")[1], "oops", 1
    )  # sample 8: 1 comment + header
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(
        TraceError,
        match=r"column 'u' sample 8 \(line 11\) is not a number: "
        r"'oops'",
    ):
        load_trace(p, mapping_for("csv"), units=UNITS)
    lines[10] = lines[10] + ",1.0"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(TraceError, match="line 11 has 7 fields, the header has 6"):
        load_trace(p, mapping_for("csv"), units=UNITS)

    p = tmp_path / "null.parquet"
    pq.write_table(pa.table({"t": raw["t"], "u": pa.array([*raw["u"][:-3], None, 1.0, 2.0])}), p)
    with pytest.raises(TraceError, match=r"column 'u' sample 197 is null"):
        load_trace(p, {"input": "u"}, units={"input": "V"})


@pytest.mark.parametrize("fmt", list(WRITERS))
def test_missing_channel_lists_available_names(
    tmp_path: Path, raw: dict[str, np.ndarray], fmt: str
) -> None:
    path = written(tmp_path, fmt, raw)
    with pytest.raises(TraceError) as exc:
        load_trace(path, {**mapping_for(fmt), "reference": "R"}, units=UNITS)
    msg = str(exc.value)
    assert "channel 'reference': 'R' not found" in msg
    listed = msg.split("available: ")[1].split("; did you mean")[0].split(", ")
    expected = {"mat5": ["Kdrive", "q", "r", "t", "u"], "mat73": ["Kdrive", "q", "r", "t", "u"]}
    assert listed == expected.get(fmt, ["q1", "q2", "q3", "r", "t", "u"])
    assert "did you mean 'r'?" in msg
    with pytest.raises(TraceError, match="channel 'time': 'time' not found"):
        load_trace(path, {"input": "u"}, time="time", units={"input": "V"})


def test_char_variable_is_not_a_channel(tmp_path: Path, raw: dict[str, np.ndarray]) -> None:
    for fmt in ("mat5", "mat73"):
        with pytest.raises(TraceError, match="'note' in the file is a char array"):
            load_trace(written(tmp_path, fmt, raw), {"input": "note"}, units={"input": "V"})


def test_unknown_extension_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(TraceError) as exc:
        load_trace(tmp_path / "run.xlsx", {"input": "u"})
    assert "'.xlsx'" in str(exc.value) and ".csv, .mat, .parquet" in str(exc.value)
    assert SUPPORTED_EXTENSIONS == (".csv", ".mat", ".parquet")
    with pytest.raises(TraceError, match="trace file not found"):
        load_trace(tmp_path / "nope.csv", {"input": "u"})
    tr = _trace(np.arange(5) * DT, position=np.zeros(5))
    with pytest.raises(TraceError, match=r"unsupported extension '\.txt'.*\.csv, \.mat"):
        tr.save(tmp_path / "x.txt")


def test_unreadable_files(tmp_path: Path, raw: dict[str, np.ndarray]) -> None:
    for name, what in (("x.mat", "cannot read MATLAB file"), ("x.parquet", "cannot read Parquet")):
        (tmp_path / name).write_bytes(b"\x00garbage" * 20)
        with pytest.raises(TraceError, match=what):
            load_trace(tmp_path / name, {"input": "u"}, units={"input": "V"})
    p = tmp_path / "noheader.csv"
    p.write_text("0.0,1.5\n0.001,1.6\n")
    with pytest.raises(TraceError, match="line 1 looks like data, not a header"):
        load_trace(p, {"input": "u"}, units={"input": "V"})


def test_time_scaled_from_milliseconds(tmp_path: Path, raw: dict[str, np.ndarray]) -> None:
    path = tmp_path / "ms.mat"
    t_ms = np.arange(N, dtype=float)  # 1 ms steps, stored in ms
    sio.savemat(path, {"t_ms": t_ms.reshape(-1, 1), "u": raw["u"].reshape(-1, 1)})
    tr = load_trace(
        path, {"time": "t_ms", "input": "u"}, scales={"time": 1e-3}, units={"input": "V"}
    )
    assert np.array_equal(tr.time, t_ms * 1e-3)
    assert tr.dt == pytest.approx(1e-3, rel=1e-12)


def test_time_given_twice(tmp_path: Path, raw: dict[str, np.ndarray]) -> None:
    path = written(tmp_path, "csv", raw)
    with pytest.raises(TraceError, match="time given twice"):
        load_trace(path, mapping_for("csv"), time="u", units=UNITS)
    tr = load_trace(path, {"input": "u"}, units={"input": "V"})  # time defaults to "t"
    assert np.array_equal(tr.time, raw["t"])


# ------------------------------------------------------------------- Trace methods


def _example_trace(raw: dict[str, np.ndarray]) -> Trace:
    return Trace(
        raw["t"],
        {"input": raw["u"] * KDRIVE, "position": raw["q"], "reference": raw["r"]},
        {"input": "N", "position": "rad", "reference": "rad"},
        "simulated: seeded noise",
        meta={"seed": 20240611, "note": "bench"},
    )


def test_read_only_and_copied(raw: dict[str, np.ndarray]) -> None:
    q = raw["q"].copy()
    tr = Trace(raw["t"], {"position": q}, {"position": "rad"}, "simulated: test")
    q[0, 0] = 99.0  # the caller's array is not shared
    assert tr["position"][0, 0] == raw["q"][0, 0]
    with pytest.raises(ValueError):
        tr["position"][0, 0] = 1.0
    with pytest.raises(ValueError):
        tr.time[0] = 1.0
    with pytest.raises(TypeError):
        tr.channels["position"] = q  # type: ignore[index]
    with pytest.raises(UnknownNameError, match="unknown channel 'pos'; channels: time, position"):
        tr["pos"]
    assert np.array_equal(tr["time"], raw["t"])


def test_slice_matches_mask(raw: dict[str, np.ndarray]) -> None:
    tr = _example_trace(raw)
    t0, t1 = 0.0505, 0.1
    s = tr.slice(t0, t1)
    mask = (raw["t"] >= t0) & (raw["t"] <= t1)
    assert np.array_equal(s.time, raw["t"][mask])
    assert np.array_equal(s["position"], raw["q"][mask])
    assert s.source == tr.source and s.units == tr.units
    with pytest.raises(TraceError, match="holds 0 sample"):
        tr.slice(5.0, 6.0)


def test_with_channels(raw: dict[str, np.ndarray]) -> None:
    tr = _example_trace(raw)
    v = np.gradient(raw["r"], raw["t"])
    t2 = tr.with_channels({"velocity": v}, {"velocity": "rad/s"}, drop=["reference"])
    assert t2.channel_names == ("input", "position", "velocity")
    assert t2.units["velocity"] == "rad/s" and np.array_equal(t2["velocity"], v)
    t3 = tr.with_channels({"input": -raw["u"]})  # replaced channel keeps its unit
    assert t3.units["input"] == "N" and np.array_equal(t3["input"], -raw["u"])
    with pytest.raises(TraceError, match=r"no unit stated for channel\(s\) \['velocity'\]"):
        tr.with_channels({"velocity": v})
    with pytest.raises(TraceError, match="length mismatch: channel 'velocity'"):
        tr.with_channels({"velocity": v[:-1]}, {"velocity": "rad/s"})


def test_resample_linear_is_exact_for_linear_signals() -> None:
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0.0, 1.0, 300))
    t[0], t[-1] = 0.0, 1.0
    tr = Trace(
        t,
        {"position": 2.0 * t + 1.0, "q3": np.c_[t, -t, 3 * t]},
        {"position": "rad", "q3": "rad"},
        "simulated: irregular",
        allow_irregular=True,
    )
    with pytest.raises(TraceError, match="irregular sampling"):
        Trace(t, {}, {}, "simulated: irregular")
    r = resample(tr, 0.01)
    grid = np.arange(101) * 0.01
    np.testing.assert_allclose(r.time, grid, rtol=0, atol=1e-15)
    np.testing.assert_allclose(r["position"], 2.0 * grid + 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r["q3"], np.c_[grid, -grid, 3 * grid], rtol=0, atol=1e-12)
    assert not r.allow_irregular and r.dt == pytest.approx(0.01, rel=1e-12)


# ------------------------------------------------------------------------ saving


@pytest.mark.parametrize("ext", SUPPORTED_EXTENSIONS)
def test_save_load_round_trip(tmp_path: Path, raw: dict[str, np.ndarray], ext: str) -> None:
    tr = _example_trace(raw)
    path = tr.save(tmp_path / f"out{ext}")
    back = load_trace(path)
    assert back.channel_names == tr.channel_names
    assert back.units == tr.units
    for name in ("time", *tr.channel_names):
        assert back[name].shape == tr[name].shape
        assert np.array_equal(back[name], tr[name]), name
    assert back.source == str(path)
    assert back.meta["saved_source"] == "simulated: seeded noise"
    assert back.meta["saved_meta"] == {"seed": 20240611, "note": "bench"}
    assert sorted(os.listdir(tmp_path)) == [f"out{ext}"]
    # a subset by wristdyn name; units come from what save recorded
    part = load_trace(path, {"position": "position"})
    assert part.channel_names == ("position",) and part.units["position"] == "rad"
    assert np.array_equal(part["position"], raw["q"])


def test_saved_files_readable_by_independent_readers(
    tmp_path: Path, raw: dict[str, np.ndarray]
) -> None:
    tr = _example_trace(raw)
    m = sio.loadmat(tr.save(tmp_path / "o.mat"))
    assert m["time"].shape == (N, 1) and np.array_equal(m["time"][:, 0], raw["t"])
    assert np.array_equal(m["position"], raw["q"])
    table = pq.read_table(tr.save(tmp_path / "o.parquet"))
    assert np.array_equal(table.column("position[2]").to_numpy(), raw["q"][:, 2])
    with open(tr.save(tmp_path / "o.csv"), newline="") as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].startswith("#")]
    assert rows[0][:3] == ["time", "input", "position[0]"]
    assert [float(r[1]) for r in rows[1:]] == (raw["u"] * KDRIVE).tolist()


def _fail_mid_write(monkeypatch: pytest.MonkeyPatch, ext: str) -> None:
    """Make the format's writer put some bytes in the file, then fail."""
    if ext == ".csv":
        real_writer = csv.writer

        class Failing:
            def __init__(self, fh: Any, **kw: Any) -> None:
                self.inner = real_writer(fh, **kw)
                self.rows = 0

            def writerow(self, row: Any) -> None:
                self.rows += 1
                if self.rows > 5:
                    raise OSError("No space left on device")
                self.inner.writerow(row)

        monkeypatch.setattr(csv, "writer", Failing)
    elif ext == ".mat":

        def savemat(fh: Any, *a: Any, **k: Any) -> None:
            fh.write(b"MATLAB 5.0 MAT-file, half")
            raise OSError("No space left on device")

        monkeypatch.setattr(sio, "savemat", savemat)
    else:

        def write_table(table: Any, where: Any, **k: Any) -> None:
            where.write(b"PAR1 half")
            raise OSError("No space left on device")

        monkeypatch.setattr(pq, "write_table", write_table)


@pytest.mark.parametrize("ext", SUPPORTED_EXTENSIONS)
def test_atomic_save_keeps_good_file(
    tmp_path: Path, raw: dict[str, np.ndarray], ext: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    good = _example_trace(raw)
    path = good.save(tmp_path / f"trace{ext}")
    before = path.read_bytes()
    other = good.with_channels({"input": np.zeros(N)})
    with monkeypatch.context() as mp:
        _fail_mid_write(mp, ext)
        with pytest.raises(TraceError, match="No space left on device"):
            other.save(path)
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == [f"trace{ext}"]  # no temp file left
    assert np.array_equal(load_trace(path)["input"], raw["u"] * KDRIVE)
    # the same failure with no previous file leaves nothing behind
    with monkeypatch.context() as mp:
        _fail_mid_write(mp, ext)
        with pytest.raises(TraceError):
            other.save(tmp_path / f"new{ext}")
    assert sorted(os.listdir(tmp_path)) == [f"trace{ext}"]


def test_save_rejects_bad_matlab_names(tmp_path: Path) -> None:
    t = np.arange(5) * DT
    tr = Trace(t, {"joint pos": t}, {"joint pos": "rad"}, "simulated: test")
    with pytest.raises(TraceError, match=r"\['joint pos'\] are not MATLAB variable names"):
        tr.save(tmp_path / "x.mat")
    assert os.listdir(tmp_path) == []
    assert np.array_equal(load_trace(tr.save(tmp_path / "x.csv"))["joint pos"], t)
