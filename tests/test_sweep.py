"""Sweeps: spec validation, units, seeding, serial vs Dask equality, and resume after a
killed worker / an interrupted run.

Independent computations compared: a serial in-process run against a 2-worker Dask
cluster with another chunk size (value for value, tolerance 0: the same compiled run
code and per-run seeds must give bit-identical floats); a resumed run against the
uninterrupted serial one; unit conversions against literal SI values.
"""

from __future__ import annotations

import copy
import os
import signal
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest

from wristdyn.exceptions import SpecError
from wristdyn.sweep import make_plan, read_results, run_sweep, spec_from_dict
from wristdyn.sweep.store import ResultStore

BASE: dict[str, Any] = {
    "sweep": {"name": "t", "rig": "tendon_rig_1dof", "seed": 7, "chunk_size": 3, "samples": 2},
    "scenario": {
        "kind": "closed_loop",
        "controller": "cascade",
        "duration": {"value": 0.25, "unit": "s"},
        "reference": {"kind": "step", "unit": "deg", "amplitude": {"shaft": 10.0}},
        "noise": {"pot": {"value": 0.05, "unit": "deg"}},
    },
    "parameter": [
        {"name": "slack", "target": "tendon.*.slack", "unit": "mm", "values": [0.0, 0.1, 0.3]},
        {
            "name": "coulomb",
            "target": "joint.shaft.coulomb",
            "unit": "mN m",
            "distribution": {"kind": "uniform", "low": 1.0, "high": 5.0},
        },
    ],
    "metrics": {"record": ["rms_error", "max_error", "final_error", "max_voltage"]},
}


def spec(**changes: Any) -> Any:
    raw = copy.deepcopy(BASE)
    for path, value in changes.items():
        *head, last = path.split("__")
        t = raw
        for k in head:
            t = t[int(k)] if isinstance(t, list) else t[k]
        if isinstance(t, list):
            t[int(last)] = value
        else:
            t[last] = value
    return spec_from_dict(raw)


# ------------------------------------------------------------------------ validation


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"parameter__0__target": "tendon.*.slak"}, "parameter 'slack'.target"),
        ({"parameter__0__unit": "deg"}, "parameter 'slack'.unit"),
        ({"parameter__0__unit": "furlong"}, "parameter 'slack'.unit"),
        ({"parameter__0__values": []}, "parameter 'slack'.values"),
        ({"parameter__0__values": [-0.1, 0.2]}, "parameter 'slack'"),
        (
            {"parameter__1__distribution": {"kind": "uniform", "low": 5.0, "high": 1.0}},
            "parameter 'coulomb'.distribution",
        ),
        (
            {"parameter__1__distribution": {"kind": "normal", "mean": 2.0, "std": 0.0}},
            "parameter 'coulomb'.distribution.std",
        ),
        (
            {"parameter__1__distribution": {"kind": "loguniform", "low": 0.0, "high": 1.0}},
            "parameter 'coulomb'.distribution.low",
        ),
        (
            {"parameter__1__distribution": {"kind": "beta", "a": 1.0}},
            "parameter 'coulomb'.distribution.kind",
        ),
        (
            {
                "parameter__1": {
                    "name": "pre",
                    "target": "rig.pretension",
                    "distribution": {"kind": "uniform", "low": 1.0, "high": 2.0},
                }
            },
            "parameter 'pre'.distribution",
        ),
        ({"parameter__1": {"name": "x", "target": "rig.nonsense", "values": [1.0]}}, "target"),
        ({"metrics__record": ["rms_eror"]}, "metrics.record[0]"),
        ({"sweep__chunk_size": 0}, "sweep.chunk_size"),
        ({"sweep__rig": "hand"}, "sweep.rig"),
        ({"scenario__reference__amplitude": {"elbow": 1.0}}, "scenario.reference.amplitude"),
        ({"scenario__noise": {"encoder": 1.0}}, "scenario.noise.encoder"),
    ],
)
def test_malformed_spec_names_the_field(changes: dict[str, Any], field: str) -> None:
    with pytest.raises(SpecError) as err:
        spec(**changes)
    assert field in str(err.value), str(err.value)


def test_unknown_top_level_table() -> None:
    raw = copy.deepcopy(BASE)
    raw["metric"] = {}
    with pytest.raises(SpecError, match="unknown keys"):
        spec_from_dict(raw)


def test_units_convert_to_the_targets_si_units() -> None:
    s = spec()
    slack, coulomb = s.parameters
    # 0.1 mm = 1e-4 m, 0.3 mm = 3e-4 m; mN m -> N m
    assert slack.grid == pytest.approx((0.0, 1e-4, 3e-4), rel=1e-15, abs=0)
    assert slack.targets == ("tendon.shaft+.slack", "tendon.shaft-.slack")
    assert coulomb.distribution.low == pytest.approx(1e-3, rel=1e-15)  # type: ignore[union-attr]
    plan = make_plan(s)
    assert plan.n_runs == 3 * 2
    draws = plan.values[:, 1]
    assert np.all((draws >= 1e-3) & (draws <= 5e-3))


def test_seeds_depend_on_seed_and_run_index_only() -> None:
    a, b = make_plan(spec()), make_plan(spec(sweep__chunk_size=5))
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_array_equal(a.seed_noise, b.seed_noise)
    c = make_plan(spec(sweep__seed=8))
    assert not np.array_equal(a.values[:, 1], c.values[:, 1])
    # a longer sweep starts with the same runs' seeds: run i's stream is (seed, i)
    d = make_plan(spec(sweep__samples=4))
    assert set(a.seed_noise) <= set(d.seed_noise)


# ------------------------------------------------------------------------ execution


@pytest.fixture(scope="module")
def cluster_client() -> Any:
    from distributed import Client

    from wristdyn.sweep import local_cluster

    cluster = local_cluster(2)
    client = Client(cluster)
    yield client
    client.close()
    cluster.close()


@pytest.fixture(scope="module")
def serial_table(tmp_path_factory: pytest.TempPathFactory) -> Any:
    out = tmp_path_factory.mktemp("serial")
    res = run_sweep(spec(sweep__samples=3), out, serial=True, progress=None)
    assert res.runs_computed == 9 and not res.skipped
    return read_results(out)


def _values(table: Any) -> dict[str, list[Any]]:
    d = table.drop(["chunk"]).to_pydict()
    return d


def test_dask_matches_serial_value_for_value(
    cluster_client: Any, serial_table: Any, tmp_path: Path
) -> None:
    res = run_sweep(
        spec(sweep__samples=3, sweep__chunk_size=4), tmp_path, client=cluster_client, progress=None
    )
    assert res.n_chunks == 3 and len(res.computed) == 3
    table = read_results(tmp_path)
    assert table.column("status").to_pylist() == ["ok"] * 9
    assert _values(table) == _values(serial_table)  # exact equality, floats included
    assert len(set(table.column("rms_error.shaft").to_pylist())) > 1  # the sweep varies


def test_killed_worker_and_interrupted_run_resume(
    cluster_client: Any, serial_table: Any, tmp_path: Path
) -> None:
    pids = list(cluster_client.run(os.getpid).values())

    class Stop(Exception):
        pass

    def on_chunk(res: Any, done: int) -> None:
        if done == 1:  # kill a worker process (one this test's cluster started)
            os.kill(pids[0], signal.SIGKILL)
        if done == 4:
            raise Stop

    s = spec(sweep__samples=3, sweep__chunk_size=1)
    with pytest.raises(Stop):
        run_sweep(s, tmp_path, client=cluster_client, progress=None, on_chunk=on_chunk)
    store = ResultStore(tmp_path)
    plan = make_plan(s)
    written = store.finished(plan.chunks)
    assert len(written) == 4
    # the temporary file a writer killed mid-write leaves is hidden from readers ...
    victim = sorted(written)[-1]
    stale = store.data / f".chunk-{victim:06d}.parquet.x1.tmp"
    stale.write_bytes(b"partial")
    assert read_results(tmp_path).num_rows == len(written)
    # a corrupt partition (as a non-atomic writer could leave) is not taken as finished
    store.chunk_path(victim).write_bytes(b"PAR1 truncated")
    written.discard(victim)
    assert store.finished(plan.chunks) == written
    res = run_sweep(s, tmp_path, client=cluster_client, progress=None)
    assert not stale.exists()  # ... and removed when the sweep resumes
    assert set(res.skipped) == written
    assert sorted(res.computed) == sorted(set(range(9)) - written)  # nothing redone
    table = read_results(tmp_path)
    assert table.column("run_index").to_pylist() == list(range(9))  # no duplicate, no gap
    assert _values(table) == _values(serial_table)
    # and a third run has nothing left to do
    again = run_sweep(s, tmp_path, serial=True, progress=None)
    assert again.computed == () and len(again.skipped) == 9


def test_other_spec_in_the_same_folder_is_refused(serial_table: Any, tmp_path: Path) -> None:
    run_sweep(spec(sweep__samples=1), tmp_path, serial=True, progress=None)
    with pytest.raises(SpecError, match="another spec"):
        run_sweep(spec(sweep__samples=1, sweep__seed=9), tmp_path, serial=True, progress=None)
    meta = pq.read_metadata(ResultStore(tmp_path).chunk_path(0)).metadata
    assert b"wristdyn.worker" in meta


def test_joint_idim_recovers_friction_of_the_2_state_model() -> None:
    """IDIM-LS on data from its own model (numpy, fine Euler steps, open loop) returns the
    friction it was simulated with: 2 % on F_c, 5 % on F_v at small pot noise."""
    from wristdyn.closed_loop import joint_motor_model, rig_plant
    from wristdyn.sweep.identify import JointIdimLS
    from wristdyn.trace import Trace

    plant = rig_plant("tendon_rig_1dof")
    m = joint_motor_model(plant, "shaft")
    fc, fv = 0.8, 0.5  # [N m], [N m s/rad] (F_v: 5 % of the back-emf damping α J_eq)
    ts, sub = 1e-3, 20
    t = np.arange(3000) * ts
    u_pair = 6.0 * np.sin(3.0 * t) + 2.0 * np.sin(11.0 * t)  # [V]
    h = ts / sub

    def acc(v: float, uk: float) -> float:
        return -m.alpha * v + m.beta * uk - (fc * np.sign(v) + fv * v) / m.inertia

    q, v, qs = 0.0, 0.0, []
    for uk in u_pair:  # RK4 substeps, zero-order hold on u
        qs.append(q)
        for _ in range(sub):
            k1q, k1v = v, acc(v, uk)
            k2q, k2v = v + h / 2 * k1v, acc(v + h / 2 * k1v, uk)
            k3q, k3v = v + h / 2 * k2v, acc(v + h / 2 * k2v, uk)
            k4q, k4v = v + h * k3v, acc(v + h * k3v, uk)
            q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
            v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    rng = np.random.default_rng(0)
    q_meas = np.array(qs) + rng.normal(0.0, 1e-5, t.size)
    ident = JointIdimLS(plant, ("shaft",))
    signs = {name: s for name, s, _ in ident._own["shaft"]}
    tr = Trace(
        t,
        {"pot.shaft_meas": q_meas, **{f"u.{n}": s * u_pair for n, s in signs.items()}},
        {"pot.shaft_meas": "rad", **{f"u.{n}": "V" for n in signs}},
        "simulated: test 2-state model",
    )
    est = ident.identify(tr, plant, plant.parameters())
    assert est.estimate[0] == pytest.approx(fc, rel=0.02)
    assert est.estimate[1] == pytest.approx(fv, rel=0.05)
    assert np.all(est.sigma > 0)


def test_identify_scenario_records_estimates_and_sigma(tmp_path: Path) -> None:
    raw = copy.deepcopy(BASE)
    raw["scenario"]["kind"] = "identify"
    raw["scenario"]["duration"] = {"value": 1.5, "unit": "s"}
    raw["scenario"]["reference"] = {
        "kind": "sine",
        "unit": "deg",
        "amplitude": {"shaft": 30.0},
        "omega": {"value": 4.0, "unit": "rad/s"},
    }
    raw["scenario"]["identify"] = {"method": "joint_idim"}
    raw["parameter"] = []
    raw["sweep"].update(samples=2, chunk_size=2)
    raw["metrics"]["record"] = ["estimate", "sigma", "nominal", "fit_rms"]
    run_sweep(spec_from_dict(raw), tmp_path, serial=True, progress=None)
    t = read_results(tmp_path).to_pydict()
    est, sig, nom = t["est.shaft.coulomb"], t["sigma.shaft.coulomb"], t["nominal.shaft.coulomb"]
    assert t["status"] == ["ok", "ok"]
    assert all(s > 0 for s in sig)
    # closed loop on the full plant: the effective friction lies between the all-motoring
    # value (nominal) and the value with the paying-out motor back-driven (gear loss 1/η)
    assert nom[0] < est[0] < 2.0 * nom[0]
    assert est[0] != est[1]  # different noise, different estimate


def test_idim_ls_adapter_agrees_with_joint_idim(tmp_path: Path) -> None:
    """The adapter to wristdyn.identification's IDIM-LS and the built-in joint IDIM fit the
    same traces: their Coulomb estimates agree within 3 reported σ."""
    pytest.importorskip("wristdyn.identification.idim")
    raw = copy.deepcopy(BASE)
    raw["scenario"].update(
        kind="identify",
        duration=2.0,
        reference={"kind": "sine", "unit": "deg", "amplitude": {"shaft": 30.0}, "omega": 4.0},
    )
    raw["parameter"] = []
    raw["sweep"].update(samples=2, chunk_size=2)
    raw["metrics"]["record"] = ["estimate", "sigma"]
    got = {}
    for method in ("joint_idim", "idim_ls"):
        raw["scenario"]["identify"] = {"method": method}
        run_sweep(spec_from_dict(raw), tmp_path / method, serial=True, progress=None)
        got[method] = read_results(tmp_path / method).to_pydict()
    a, b = got["joint_idim"], got["idim_ls"]
    for k in range(2):
        tol = 3.0 * max(a["sigma.shaft.coulomb"][k], b["sigma.shaft.coulomb"][k])
        assert abs(a["est.shaft.coulomb"][k] - b["est.shaft.coulomb"][k]) < tol
