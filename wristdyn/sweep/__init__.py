"""Parameter sweeps and Monte-Carlo studies of the closed-loop rigs, on Dask, resumable.

A sweep is a TOML spec (:mod:`wristdyn.sweep.spec`): a rig, a scenario (a closed-loop
run, or simulate-then-identify), parameters with grids or distributions (units converted
to the plant's SI units), the metrics to record, a seed and a chunk size. It expands into
runs (:mod:`wristdyn.sweep.plan`); each chunk of runs is one task that makes one compiled
batch call (:mod:`wristdyn.sweep.scenario`); finished chunks are Parquet partitions
written atomically, and a rerun skips them (:mod:`wristdyn.sweep.store`).

>>> result = run_sweep("studies/specs/wrist_design.toml", "results/sweeps/wrist_design")
>>> table = read_results("results/sweeps/wrist_design")     # a pyarrow Table

Command line: ``wristdyn sweep SPEC.toml --out DIR [--scheduler ADDRESS] [--workers N]``.
"""

from wristdyn.sweep.identify import IDENTIFIERS, Estimate, Identifier, register_identifier
from wristdyn.sweep.metrics import METRICS, available_metrics
from wristdyn.sweep.plan import Chunk, SweepPlan, make_plan
from wristdyn.sweep.runner import SweepResult, local_cluster, run_sweep
from wristdyn.sweep.spec import SweepSpec, load_spec, spec_from_dict
from wristdyn.sweep.store import ResultStore, read_results

__all__ = [
    "IDENTIFIERS",
    "METRICS",
    "Chunk",
    "Estimate",
    "Identifier",
    "ResultStore",
    "SweepPlan",
    "SweepResult",
    "SweepSpec",
    "available_metrics",
    "load_spec",
    "local_cluster",
    "make_plan",
    "read_results",
    "register_identifier",
    "run_sweep",
    "spec_from_dict",
]
