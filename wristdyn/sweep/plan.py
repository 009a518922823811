"""The runs of a sweep and their chunks, computed from the spec alone.

Runs: the Cartesian product of the grid parameters (build-time ``rig.<field>`` grids
outermost, then the others in spec order, last one fastest), each grid point repeated
``samples`` times; run index ``i = grid_index·samples + replicate``.

Seeds: run i's random stream is ``numpy.random.SeedSequence(spec.seed, spawn_key=(i,))``,
whose first two 64-bit words seed the parameter draws (distributions, in spec order) and
the measurement noise. A run's values therefore depend only on (spec seed, run index),
never on the chunk it falls in or the worker that runs it.

Chunks: consecutive runs of one build group (the same values of every build-time
parameter, hence the same compiled library), at most ``chunk_size`` each. A chunk's
id is its position in this list; a spec gives the same chunks every time.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from wristdyn.sweep.spec import SweepSpec


@dataclass(frozen=True)
class Chunk:
    """A task: runs ``start .. stop-1`` of build group ``group``."""

    id: int
    group: int
    start: int
    stop: int

    @property
    def size(self) -> int:
        """Number of runs."""
        return self.stop - self.start


@dataclass(frozen=True)
class SweepPlan:
    """Every run of a sweep.

    values: (n_runs, n_params) swept values [SI of each parameter], spec order
    grid_index, replicate: (n_runs,) integers
    seed_params, seed_noise: (n_runs,) uint64 seeds of each run's draws and noise
    groups: the distinct build-time settings, ``((rig field, value [SI]), ...)`` each
    group_of_run: (n_runs,) index into groups; chunks: the tasks
    """

    spec: SweepSpec
    values: NDArray[np.float64]
    grid_index: NDArray[np.int64]
    replicate: NDArray[np.int64]
    seed_params: NDArray[np.uint64]
    seed_noise: NDArray[np.uint64]
    groups: tuple[tuple[tuple[str, float], ...], ...]
    group_of_run: NDArray[np.int64]
    chunks: tuple[Chunk, ...]

    @property
    def n_runs(self) -> int:
        """Number of runs."""
        return int(self.values.shape[0])


def run_seeds(seed: int, n_runs: int) -> tuple[NDArray[np.uint64], NDArray[np.uint64]]:
    """Per-run seeds (parameter draws, noise) from ``SeedSequence(seed, spawn_key=(i,))``.

    seed: the spec seed; n_runs: number of runs. Returns two (n_runs,) uint64 arrays.
    """
    words = np.empty((n_runs, 2), dtype=np.uint64)
    for i in range(n_runs):
        words[i] = np.random.SeedSequence(seed, spawn_key=(i,)).generate_state(2, np.uint64)
    return words[:, 0].copy(), words[:, 1].copy()


def make_plan(spec: SweepSpec) -> SweepPlan:
    """The runs and chunks of a spec (module docstring)."""
    params = spec.parameters
    order = [k for k, p in enumerate(params) if p.grid is not None and p.build_time]
    order += [k for k, p in enumerate(params) if p.grid is not None and not p.build_time]
    axes = [params[k].grid or () for k in order]
    points = list(itertools.product(*axes)) if axes else [()]
    n_grid = len(points)
    n = n_grid * spec.samples
    seed_p, seed_n = run_seeds(spec.seed, n)
    values = np.full((n, len(params)), np.nan)
    grid_index = np.repeat(np.arange(n_grid), spec.samples)
    replicate = np.tile(np.arange(spec.samples), n_grid)
    for i in range(n):
        for k, v in zip(order, points[grid_index[i]], strict=True):
            values[i, k] = v
        rng = np.random.default_rng(int(seed_p[i]))
        for k, p in enumerate(params):
            if p.distribution is not None:
                values[i, k] = p.distribution.sample(rng)
    build = [k for k, p in enumerate(params) if p.build_time]
    keys: dict[tuple[tuple[str, float], ...], int] = {}
    group_of_run = np.empty(n, dtype=np.int64)
    for i in range(n):
        key = tuple((params[k].rig_field, float(values[i, k])) for k in build)
        group_of_run[i] = keys.setdefault(key, len(keys))
    chunks: list[Chunk] = []
    start = 0
    while start < n:
        g = group_of_run[start]
        stop = start
        while stop < n and stop - start < spec.chunk_size and group_of_run[stop] == g:
            stop += 1
        chunks.append(Chunk(len(chunks), int(g), start, stop))
        start = stop
    return SweepPlan(
        spec=spec,
        values=values,
        grid_index=grid_index.astype(np.int64),
        replicate=replicate.astype(np.int64),
        seed_params=seed_p,
        seed_noise=seed_n,
        groups=tuple(keys),
        group_of_run=group_of_run,
        chunks=tuple(chunks),
    )
