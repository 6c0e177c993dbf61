"""Computing one chunk of a sweep: the chunk's points in row batches through the batch
kernel, and the per-point variables (exponent, period, motion, last x) of each batch."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from ..analysis.attractors import canonical_order, count_attractors, engine_states, random_starts
from ..analysis.classify import MOTIONS, classify_motion, detect_period
from ..core import _runner as R
from ..core.maps import BatchRun, pack_rows
from ..core.periods import period_window
from .plan import _DTYPES, BATCH_BYTES, _Plan


def _last_finite(x: np.ndarray) -> np.ndarray:
    ok = np.isfinite(x)
    idx = np.where(ok.any(axis=1), x.shape[1] - 1 - np.argmax(ok[:, ::-1], axis=1), 0)
    return np.where(ok.any(axis=1), x[np.arange(len(x)), idx], math.nan)


def _variables(plan: _Plan, orb) -> dict:
    exponent, error = orb.exponents_with_error(plan.n)
    window = period_window(plan.keep, plan.max_period)[0]
    period = detect_period(orb.phi[:, -window:], plan.max_period)
    motion = classify_motion(period, exponent, error, orb.reasons())
    return {"lyapunov": exponent, "lyapunov_error": error, "period": period,
            "motion": np.array([MOTIONS.index(m) for m in motion]),
            "last_x": _last_finite(orb.x)}


def _interleaved(m: int, threads: int) -> np.ndarray:
    """Order of a batch's rows so that each thread's contiguous share of the parallel loop
    (under Numba's default static split) holds every threads-th point: neighbouring points
    cost alike, so the shares even out (redundant, and harmless, under dynamic scheduling).
    The order never changes a row's numbers."""
    return np.concatenate([np.arange(t, m, threads) for t in range(threads)])


class _Chunk:
    """The variables of one chunk, filled in batch by batch."""

    def __init__(self, plan: _Plan, block):
        self.block = block
        self.shape = tuple(s.stop - s.start for s in plan.slices(block))
        self.flat = {v: np.empty(math.prod(self.shape), _DTYPES[v]) for v in plan.variables}
        self.missing = math.prod(self.shape)

    def add(self, points, part: dict) -> bool:
        """Store a batch's variables; True once the chunk is complete."""
        for v, values in part.items():
            self.flat[v][points] = values
        self.missing -= len(points)
        return self.missing == 0

    def result(self) -> dict:
        return {v: a.reshape(self.shape) for v, a in self.flat.items()}


@dataclass
class _Batch:
    """Points of one chunk computed in one kernel call (memory stays flat)."""
    chunk: _Chunk
    points: np.ndarray          # flat indices in the chunk, in kernel row order
    run: BatchRun | None = None
    out: list | None = None     # the orbit arrays lent to run


def _batches(plan: _Plan, block, threads: int):
    chunk = _Chunk(plan, block)
    size = math.prod(chunk.shape)
    for i in range(0, size, plan.per_batch):
        yield _Batch(chunk, i + _interleaved(min(plan.per_batch, size - i), threads))


def _multistart(plan: _Plan, batch: _Batch) -> dict:
    """n_attractors and largest_basin of a batch's points: the k starts of each point
    through the kernel (k rows a point, in kernel calls of at most BATCH_BYTES of orbits),
    identified by analysis.attractors.count_attractors as attractors() identifies them:
    whole tails of n breakaways (the other variables' window, about n/2 points, leaves a
    quasi-periodic tail too few cells of the circle grid to meet its attractor's other
    tails), the starts in canonical order (the non-periodic rule grows an attractor's
    cells as tails join, so the order can matter)."""
    oscs = plan.oscillators(batch.chunk.block, batch.points)
    fixed = None if isinstance(plan.starts, int) else np.array(plan.starts)
    k = plan.starts if fixed is None else len(fixed)
    step = max(1, BATCH_BYTES // (5 * 8 * plan.n * k))
    count, largest = [], []
    for i in range(0, len(oscs), step):
        part = oscs[i:i + step]
        starts = [random_starts(o, k, plan.seed) if fixed is None else fixed for o in part]
        starts = [s[canonical_order(s)] for s in starts]     # matched as attractors() does
        states = np.concatenate([engine_states(o, *s.T) for o, s in zip(part, starts)])
        orb = BatchRun(np.repeat(pack_rows(part), k, axis=0), plan.n, plan.transient, states,
                       keep=plan.n, s_cap=plan.s_cap, backend=plan.backend
                       ).compute().orbits()
        c, s = count_attractors(part, orb, k, plan.n, plan.max_period)
        count.append(c)
        largest.append(s)
    return {"n_attractors": np.concatenate(count), "largest_basin": np.concatenate(largest)}


class _BatchSteps:
    """The Python steps around a batch's kernel call, which lend its orbit arrays on to
    the next batch: fresh ones, page-faulted in at every batch, cost as much as the rest of
    a batch's Python work."""

    def __init__(self, plan: _Plan):
        self.shape = (min(plan.per_batch, math.prod(plan.chunks)), plan.keep)
        self.free = []

    def prepare(self, plan: _Plan, batch: _Batch) -> _Batch:
        """Rows, start states and orbit arrays of a batch, ready for run.compute()."""
        rows = plan.rows(batch.chunk.block, batch.points)
        batch.out = self.free.pop() if self.free else [np.empty(self.shape) for _ in range(5)]
        batch.run = BatchRun(rows, plan.n, plan.transient,
                             R.start_states(rows, plan.x0, plan.v0, plan.t0), keep=plan.keep,
                             s_cap=plan.s_cap, out=batch.out, backend=plan.backend)
        return batch

    def finish(self, plan: _Plan, batch: _Batch) -> bool:
        """The variables of a computed batch into its chunk (True: the chunk is complete),
        and its orbit arrays back for the next batch."""
        part = _variables(plan, batch.run.orbits())
        if plan.starts is not None:
            part.update(_multistart(plan, batch))
        self.free.append(batch.out)
        batch.run = batch.out = None
        return batch.chunk.add(batch.points, part)


def _compute_chunk(plan: _Plan, block) -> dict:
    """All variables of one chunk, shaped like the chunk, batch after batch in this thread."""
    steps = _BatchSteps(plan)
    for batch in _batches(plan, block, numba.get_num_threads()):
        steps.prepare(plan, batch).run.compute()
        steps.finish(plan, batch)
    return batch.chunk.result()
