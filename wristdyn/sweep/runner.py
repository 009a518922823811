"""Running a sweep: serially in this process, or on Dask (a local cluster of processes
by default, or an existing cluster by its scheduler address).

1. The plan (runs, seeds, chunks) comes from the spec alone (:mod:`wristdyn.sweep.plan`).
2. The results folder gets its manifest; chunks with a finished partition are skipped.
3. The client builds each needed build group's closed loop and compiles its batch
   library once, into the disk cache of :mod:`wristdyn.codegen` (keyed by the Function,
   so the workers' equal loops load it without compiling; workers on other machines
   compile once each into their own cache).
4. Each chunk is one task (:func:`wristdyn.sweep.scenario.execute_chunk`: one compiled
   ``simulate_batch`` call of ``chunk_size`` runs, then the metrics); at most a few tasks
   per worker are in flight, and the client writes each finished chunk's partition
   atomically as it arrives, so an interruption loses only the chunks in flight.
   Dask reruns the tasks of a lost worker on the others.
"""

from __future__ import annotations

import logging
import math
import os
import platform
import sys
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TextIO

import pyarrow as pa

from wristdyn.exceptions import WristdynError
from wristdyn.sweep.plan import Chunk, SweepPlan, make_plan
from wristdyn.sweep.scenario import ChunkResult, ChunkTask, execute_chunk, scenario_for
from wristdyn.sweep.spec import SweepSpec, load_spec
from wristdyn.sweep.store import ResultStore, code_version, read_results

OnChunk = Callable[[ChunkResult, int], None]


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` did.

    out: results folder; n_runs, n_chunks: size of the sweep
    computed, skipped: chunk ids computed now / already finished before
    seconds: wall time of the computing phase [s] (after warming); warm_seconds [s]
    compute_seconds: sum of the tasks' own compute times [s]; workers: worker count
    """

    out: Path
    n_runs: int
    n_chunks: int
    computed: tuple[int, ...]
    skipped: tuple[int, ...]
    seconds: float
    warm_seconds: float
    compute_seconds: float
    workers: int
    runs_computed: int = 0

    @property
    def runs_per_second(self) -> float:
        """Runs computed per wall-clock second of the computing phase [1/s]."""
        return self.runs_computed / self.seconds if self.seconds > 0 else math.nan

    def table(self) -> pa.Table:
        """All rows of the sweep folder (finished chunks), by run index."""
        return read_results(self.out)


@dataclass
class Progress:
    """A one-line progress report: chunks and runs done, rate, time left.

    On a terminal the line is rewritten in place; otherwise one line per update, at most
    one per ``interval`` seconds (and the last one).
    """

    name: str
    total_chunks: int
    total_runs: int
    done_chunks: int = 0
    done_runs: int = 0
    stream: TextIO | None = None
    interval: float = 1.0
    _t0: float = field(default_factory=time.perf_counter)
    _runs_now: int = 0
    _last: float = -math.inf

    def update(self, runs: int) -> None:
        """Count a finished chunk of ``runs`` runs and print the line."""
        self.done_chunks += 1
        self.done_runs += runs
        self._runs_now += runs
        self.show(final=self.done_chunks == self.total_chunks)

    def line(self) -> str:
        """The progress text."""
        dt = time.perf_counter() - self._t0
        rate = self._runs_now / dt if dt > 0 else 0.0
        left = self.total_runs - self.done_runs
        eta = f"{left / rate:.0f} s" if rate > 0 else "?"
        pct = 100.0 * self.done_chunks / max(self.total_chunks, 1)
        return (
            f"sweep {self.name}: {self.done_chunks}/{self.total_chunks} chunks ({pct:.0f} %), "
            f"{self.done_runs}/{self.total_runs} runs, {rate:.1f} runs/s, ETA {eta}"
        )

    def show(self, final: bool = False) -> None:
        """Print the line (throttled unless final)."""
        s = self.stream
        if s is None:
            return
        now = time.perf_counter()
        tty = bool(getattr(s, "isatty", lambda: False)())
        if not final and not tty and now - self._last < self.interval:
            return
        self._last = now
        if tty:
            s.write("\r" + self.line() + ("\n" if final else ""))
        else:
            s.write(self.line() + "\n")
        s.flush()


def manifest_for(
    spec: SweepSpec, plan: SweepPlan, columns: list[tuple[str, str]]
) -> dict[str, Any]:
    """The manifest of a sweep: spec, digest, seed, chunking, code and library versions,
    result columns with units."""
    import casadi
    import dask
    import distributed
    import numpy as np

    return {
        "format": 1,
        "name": spec.name,
        "rig": spec.rig,
        "spec_digest": spec.digest,
        "spec": spec.raw,
        "seed": spec.seed,
        "seeding": "run i: numpy SeedSequence(seed, spawn_key=(i,)); words 0/1 seed the "
        "parameter draws / the measurement noise",
        "chunk_size": spec.chunk_size,
        "samples": spec.samples,
        "n_runs": plan.n_runs,
        "n_chunks": len(plan.chunks),
        "groups": [dict(g) for g in plan.groups],
        "code_version": code_version(),
        "versions": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "casadi": casadi.__version__,
            "pyarrow": pa.__version__,
            "dask": dask.__version__,
            "distributed": distributed.__version__,
        },
        "columns": {
            "run_index": "1",
            "chunk": "1",
            "grid_index": "1",
            "replicate": "1",
            "seed": "1",
            "status": "text",
            **dict(columns),
        },
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
    }


def run_sweep(
    spec: SweepSpec | str | Path,
    out: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    client: Any = None,
    serial: bool = False,
    progress: TextIO | None = sys.stderr,
    on_chunk: OnChunk | None = None,
) -> SweepResult:
    """Run (or resume) a sweep into ``out``.

    spec: a :class:`SweepSpec` or the path of its TOML file
    out: results folder (created; a rerun of the same spec resumes)
    scheduler: address of an existing Dask scheduler (used as it is)
    workers: processes of the local cluster (default: all cores); ignored with
        ``scheduler`` or ``client``
    client: an existing ``distributed.Client`` to use (left open)
    serial: run every chunk in this process, without Dask
    progress: stream of the progress line (None: quiet)
    on_chunk: called after each chunk is written, with its result and the number of
        chunks finished so far (in this call)
    Returns a :class:`SweepResult`. Raises :class:`SpecError` for a bad spec or a folder
    of another spec, and :class:`WristdynError` naming the chunks that failed (the
    finished ones stay written).
    """
    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec)
    plan = make_plan(spec)
    store = ResultStore(out)
    first = scenario_for(spec, 0, plan.groups[0])
    store.prepare(manifest_for(spec, plan, first.schema_columns()))
    done = store.finished(plan.chunks)
    todo = [c for c in plan.chunks if c.id not in done]
    prog = Progress(
        spec.name,
        len(plan.chunks),
        plan.n_runs,
        done_chunks=len(done),
        done_runs=sum(c.size for c in plan.chunks if c.id in done),
        stream=progress,
    )
    t0 = time.perf_counter()
    warm_libraries([scenario_for(spec, g, plan.groups[g]) for g in sorted({c.group for c in todo})])
    warm = time.perf_counter() - t0
    prog._t0 = time.perf_counter()
    if todo and progress is not None:
        prog.show()
    t1 = time.perf_counter()
    results: list[ChunkResult] = []

    def finish(res: ChunkResult) -> None:
        store.write_chunk(
            res.chunk,
            res.table,
            {"wristdyn.worker": res.where, "wristdyn.seconds": f"{res.seconds:.6f}"},
        )
        results.append(res)
        prog.update(res.chunk.size)
        if on_chunk is not None:
            on_chunk(res, len(results))

    n_workers = 1
    if serial or not todo:
        for c in todo:
            finish(execute_chunk(ChunkTask.from_plan(plan, c)))
    else:
        n_workers = _run_dask(plan, todo, finish, scheduler, workers, client)
    return SweepResult(
        out=Path(out),
        n_runs=plan.n_runs,
        n_chunks=len(plan.chunks),
        computed=tuple(r.chunk.id for r in results),
        skipped=tuple(sorted(done)),
        seconds=time.perf_counter() - t1,
        warm_seconds=warm,
        compute_seconds=sum(r.seconds for r in results),
        workers=n_workers,
        runs_computed=sum(r.chunk.size for r in results),
    )


def warm_libraries(scenarios: list[Any]) -> None:
    """Compile the batch libraries of the scenarios into the disk cache, the compilers
    running concurrently (one thread per core; CasADi's own work stays under the GIL)."""
    from concurrent.futures import ThreadPoolExecutor

    if len(scenarios) <= 1:
        for sc in scenarios:
            sc.warm()
        return
    with ThreadPoolExecutor(max_workers=min(len(scenarios), os.cpu_count() or 1)) as pool:
        list(pool.map(lambda sc: sc.warm(), scenarios))


def local_cluster(workers: int | None = None) -> Any:
    """A Dask LocalCluster of ``workers`` single-threaded processes (default: all cores);
    its HTTP/dashboard server takes a free port (several clusters may run at once)."""
    from distributed import LocalCluster

    n = workers or os.cpu_count() or 1
    return LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=logging.ERROR,
    )


def _run_dask(
    plan: SweepPlan,
    todo: list[Chunk],
    finish: Callable[[ChunkResult], None],
    scheduler: str | None,
    workers: int | None,
    client: Any,
) -> int:
    from distributed import Client, as_completed

    own_cluster = None
    own_client = None
    if client is None:
        if scheduler:
            client = own_client = Client(scheduler)
        else:
            own_cluster = local_cluster(workers)
            client = own_client = Client(own_cluster)
    try:
        n_workers = max(1, sum(client.nthreads().values()))
        window = 2 * n_workers + 1
        token = uuid.uuid4().hex[:8]
        pending = list(reversed(todo))

        def submit() -> Any:
            c = pending.pop()
            return client.submit(
                execute_chunk,
                ChunkTask.from_plan(plan, c),
                key=f"wristdyn-sweep-{plan.spec.digest[:10]}-{token}-chunk-{c.id}",
                retries=1,
            )

        first = [submit() for _ in range(min(window, len(pending)))]
        ac = as_completed(first)
        failed: list[tuple[int, BaseException]] = []
        try:
            for fut in ac:
                try:
                    res = fut.result()
                except Exception as exc:  # a task failed: keep the others going
                    failed.append((_chunk_of(fut.key), exc))
                else:
                    finish(res)
                finally:
                    fut.release()
                if pending:
                    ac.add(submit())
        except BaseException:
            for f in list(ac.futures):
                f.cancel()
            raise
        if failed:
            ids = sorted(i for i, _ in failed)
            raise WristdynError(
                f"sweep {plan.spec.name!r}: chunks {ids} failed (the others are written; a "
                f"rerun retries these): {failed[0][1]!r}"
            ) from failed[0][1]
        return n_workers
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


def _chunk_of(key: Any) -> int:
    text = key if isinstance(key, str) else str(key)
    try:
        return int(text.rsplit("-", 1)[-1])
    except ValueError:  # pragma: no cover - keys are ours
        return -1
