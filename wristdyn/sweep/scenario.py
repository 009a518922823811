"""One build group of a sweep, ready to run chunks: the plant (rebuilt for build-time
parameters), its controller and closed loop, the reference, the noise levels, the
metrics and (identify scenarios) the identifier.

:func:`scenario_for` keeps one :class:`Scenario` per (spec, group) in each process, so a
worker builds its closed loop once and loads the compiled batch library once (from the
disk cache of :mod:`wristdyn.codegen`, which the client warms before submitting).

A chunk is simulated as one :meth:`ClosedLoop.simulate_batch` call of exactly
``chunk_size`` parameter sets: a shorter (last) chunk is padded with copies of its last
set and the extra results dropped, so every chunk of a group uses the same compiled
library. If a set of the batch goes unstable, the chunk's sets are run one by one and
the unstable ones get status ``"unstable: <message>"`` and NaN metrics.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyarrow as pa
from numpy.typing import NDArray

from wristdyn.exceptions import ConvergenceError, StabilityError
from wristdyn.sweep.identify import Estimate, Identifier, identifier_from
from wristdyn.sweep.metrics import METRICS, Column, RunContext
from wristdyn.sweep.plan import Chunk, SweepPlan
from wristdyn.sweep.spec import SweepSpec

FloatArray = NDArray[np.float64]

_CACHE: OrderedDict[tuple[str, int], Scenario] = OrderedDict()
_CACHE_SIZE = 4


@dataclass(frozen=True)
class ChunkTask:
    """Everything a worker needs for one chunk (small, picklable).

    spec: the sweep spec; chunk: which runs; group: the build-time settings
    values: (n, n_params) swept values [SI]; seed_noise: (n,) noise seeds
    grid_index, replicate: (n,) integers
    """

    spec: SweepSpec
    chunk: Chunk
    group: tuple[tuple[str, float], ...]
    values: FloatArray
    seed_noise: NDArray[np.uint64]
    grid_index: NDArray[np.int64]
    replicate: NDArray[np.int64]

    @classmethod
    def from_plan(cls, plan: SweepPlan, chunk: Chunk) -> ChunkTask:
        """The task of one chunk of a plan."""
        s = slice(chunk.start, chunk.stop)
        return cls(
            plan.spec,
            chunk,
            plan.groups[chunk.group],
            plan.values[s].copy(),
            plan.seed_noise[s].copy(),
            plan.grid_index[s].copy(),
            plan.replicate[s].copy(),
        )


@dataclass(frozen=True)
class ChunkResult:
    """A finished chunk: its rows, the compute time [s] and where it ran."""

    chunk: Chunk
    table: pa.Table
    seconds: float
    where: str


class Scenario:
    """A build group's plant, loop and recording (module docstring).

    spec: the sweep spec; group: ``((rig field, value [SI]), ...)`` of build-time params
    """

    def __init__(self, spec: SweepSpec, group: tuple[tuple[str, float], ...]) -> None:
        from wristdyn.closed_loop import (
            cascade_controller,
            observer_controller,
            rig_plant,
            sensed_plant,
            sine_reference,
            step_reference,
        )
        from wristdyn.simulation import ClosedLoop, SimOptions

        self.spec = spec
        sc = spec.scenario
        changes: dict[str, Any] = dict(group)
        self.plant = rig_plant(spec.rig, **changes)
        self.sim_plant = sensed_plant(self.plant)
        ctl = (cascade_controller if sc.controller == "cascade" else observer_controller)(
            self.plant
        )
        self.identifier: Identifier | None = None
        log = ["inputs", "outputs", "references"]
        if sc.kind == "identify":
            self.identifier = identifier_from(dict(sc.identify), self.plant, "scenario.identify")
            log += [g for g in self.identifier.needs if g not in log]
        self.options = SimOptions(method=sc.method, n_sub=sc.n_sub, log=tuple(log), flags=sc.flags)
        self.loop = ClosedLoop(self.sim_plant, ctl, self.options)
        amp = dict(sc.reference.amplitude)
        if sc.reference.kind == "step":
            self.reference = step_reference(self.plant, amp, sc.duration, ctl.ts)
        else:
            self.reference = sine_reference(
                self.plant, amp, sc.reference.omega, sc.duration, ctl.ts
            )
        self.x0 = self.plant.initial_state()
        self.nominal = self.plant.parameters()
        sig = dict(sc.noise)
        self.sigma = np.array([sig.get(n, 0.0) for n, _ in self.sim_plant.outputs])
        fit_p = tuple(self.identifier.parameters()) if self.identifier else ()
        fit_g = tuple(self.identifier.groups()) if self.identifier else ()
        self.context = RunContext(
            self.plant.joint_names, self.plant.tendon_names, sc.reference.amplitude, fit_p, fit_g
        )
        self.metrics = [METRICS[m] for m in spec.metrics]
        self.metric_columns: list[Column] = [
            c for m in self.metrics for c in m.columns(self.context)
        ]

    # ------------------------------------------------------------------ inputs

    def parameter_sets(self, values: FloatArray) -> FloatArray:
        """(n, n_p) plant parameter sets for swept values (n, n_params) [SI]."""
        base = self.nominal.array
        P = np.tile(base, (values.shape[0], 1))
        for k, ps in enumerate(self.spec.parameters):
            if ps.build_time:
                continue
            idx = [self.nominal.index(t) for t in ps.targets]
            for i in idx:
                P[:, i] = values[:, k] if ps.mode == "set" else base[i] * values[:, k]
        return P

    def noise(self, seeds: NDArray[np.uint64]) -> FloatArray | None:
        """(n, K, ny) measurement noise, one seeded stream per run [output units]."""
        from wristdyn.simulation import measurement_noise

        if not np.any(self.sigma > 0):
            return None
        k = self.reference.shape[0]
        sigma = self.sigma.tolist()
        return np.stack([measurement_noise(self.sim_plant, k, sigma, int(s)) for s in seeds])

    def warm(self) -> bool:
        """Build (or load from the disk cache) the compiled library a chunk uses.
        Returns whether the loop runs compiled."""
        from wristdyn.codegen import compile_function

        k, n = self.reference.shape[0], self.spec.chunk_size
        fun = self.loop.run_function(k) if n == 1 else self.loop.batch_function(k, n)
        if not self.options.compile:
            return False
        compiled = compile_function(
            fun, compiler=self.options.compiler, flags=self.options.flags, cache=self.options.cache
        )
        return compiled is not fun

    # ------------------------------------------------------------------ running

    def simulate(self, P: FloatArray, noise: FloatArray | None) -> list[Any]:
        """Traces of the sets (padded to chunk_size); an unstable set gives its error."""
        n = P.shape[0]
        pad = self.spec.chunk_size - n
        Pp = np.vstack([P, np.repeat(P[-1:], pad, axis=0)]) if pad else P
        Np = noise
        if noise is not None and pad:
            Np = np.concatenate([noise, np.repeat(noise[-1:], pad, axis=0)])
        try:
            traces = self.loop.simulate_batch(self.x0, self.reference, Pp, noise=Np)
            return list(traces[:n])
        except StabilityError:
            out: list[Any] = []
            for i in range(n):
                try:
                    out.append(
                        self.loop.simulate(
                            self.x0,
                            self.reference,
                            p=P[i],
                            noise=None if noise is None else noise[i],
                        )
                    )
                except StabilityError as exc:
                    out.append(exc)
            return out

    def run(self, task: ChunkTask) -> pa.Table:
        """Simulate a chunk, record its metrics; returns its rows (one per run)."""
        n = task.chunk.size
        P = self.parameter_sets(task.values)
        results = self.simulate(P, self.noise(task.seed_noise))
        cols = [np.full(n, np.nan) for _ in self.metric_columns]
        status: list[str] = []
        for i, res in enumerate(results):
            if isinstance(res, Exception):
                status.append(f"unstable: {res}")
                continue
            fit: Estimate | None = None
            state = "ok"
            if self.identifier is not None:
                try:
                    fit = self.identifier.identify(res, self.plant, self.nominal.with_values(P[i]))
                except (ConvergenceError, np.linalg.LinAlgError) as exc:
                    state = f"fit failed: {exc}"
            row = [v for m in self.metrics for v in m.compute(self.context, res, fit)]
            for c, v in zip(cols, row, strict=True):
                c[i] = v
            status.append(state)
        return self._table(task, cols, status)

    def schema_columns(self) -> list[Column]:
        """(name, unit) of every result column after the bookkeeping ones."""
        return [(p.name, p.si_unit if p.mode == "set" else "1") for p in self.spec.parameters] + [
            *self.metric_columns
        ]

    def _table(self, task: ChunkTask, cols: list[FloatArray], status: list[str]) -> pa.Table:
        c = task.chunk
        data: dict[str, Any] = {
            "run_index": pa.array(np.arange(c.start, c.stop, dtype=np.int64)),
            "chunk": pa.array(np.full(c.size, c.id, dtype=np.int64)),
            "grid_index": pa.array(task.grid_index.astype(np.int64)),
            "replicate": pa.array(task.replicate.astype(np.int64)),
            "seed": pa.array(task.seed_noise.astype(np.uint64)),
            "status": pa.array(status, type=pa.string()),
        }
        for k, p in enumerate(self.spec.parameters):
            data[p.name] = pa.array(task.values[:, k])
        for (name, _), col in zip(self.metric_columns, cols, strict=True):
            data[name] = pa.array(col)
        return pa.table(data)


def scenario_for(spec: SweepSpec, group_index: int, group: Any) -> Scenario:
    """This process's :class:`Scenario` of a spec's build group (built on first use)."""
    key = (spec.digest, group_index)
    sc = _CACHE.get(key)
    if sc is None:
        sc = Scenario(spec, tuple(group))
        _CACHE[key] = sc
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    return sc


def execute_chunk(task: ChunkTask) -> ChunkResult:
    """Run one chunk (the Dask task): build or reuse the scenario, simulate, record."""
    import os
    import socket

    t0 = time.perf_counter()
    sc = scenario_for(task.spec, task.chunk.group, task.group)
    table = sc.run(task)
    return ChunkResult(
        task.chunk, table, time.perf_counter() - t0, f"{socket.gethostname()}:{os.getpid()}"
    )
