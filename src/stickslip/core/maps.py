"""The one-point stick-to-slip map H: phi_n -> phi_{n+1} (paper eq. 20), single and batched."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import parallel_chunksize

from .._kernels.engine import MAP_START, MAX_BETWEEN, run_map_part, run_map_batch
from .._kernels.orbit_stats import row_spreads, run_map_batch_tails
from .._kernels.layout import CUSTOM, LAW
from . import _runner as R
from .backend import check_backend, run_map_batch_cuda
from .model import Oscillator
from .periods import PERIOD_TOL, period_window
from .solution import MapOrbit, stop_reason

__all__ = ["stick_slip_map", "map_batch", "BatchRun", "BatchOrbits", "TailStats", "pack_rows",
           "start_states"]


def stick_slip_map(osc: Oscillator, n: int, transient: int = 500, x0=0.0, v0=None,
                   t0=0.0) -> MapOrbit:
    """Iterate the stick-to-slip map: n breakaways after `transient` discarded ones.

    A breakaway (stick -> slip) happens when the needed friction reaches +-xfs (eq. 14); its
    position follows from its phase alone (eq. 19),
    x_n = -lam xv -+ xfs + F(tau_n), so H is one-dimensional.  With transient=0, orbit.t[0]
    is the first breakaway strictly after t0.  orbit.derivative[i] = H'(phi_i) is analytic:
    the linear flow's transition matrix between events times the saltation of each switch.
    """
    return map_orbit(osc, n, transient, x0, v0, t0, "map")


def map_orbit(osc: Oscillator, n: int, transient: int, x0, v0, t0, what: str) -> MapOrbit:
    """:func:`stick_slip_map` for a caller that names the work on its progress bar (`what`,
    e.g. "lyapunov": the user asked for an exponent, not for a map)."""
    osc = R.check_oscillator(osc)
    n = R.check_count("n", n, hi=R.MAX_POINTS)
    transient = R.check_count("transient", transient, lo=0)
    state = R.start_state(osc, x0, v0, t0)
    out = [np.full(n, np.nan) for _ in range(5)]
    count, status, _, _, _ = R.in_parts(run_map_part, osc._row, n, transient, state, *out,
                                        R.MAX_STEPS, R.s_cap(osc),
                                        R.event_budget(n, transient), start=MAP_START,
                                        progress=(n + transient, "breakaway", what,
                                                  lambda carry: carry[0]))
    t, phi, x, direction, der = (o[:count] for o in out)
    return MapOrbit(t=t, phi=phi, x=x, direction=direction.astype(np.int8), derivative=der,
                    stop_reason=stop_reason(status), final_state=state)


def pack_rows(oscs) -> np.ndarray:
    """Kernel parameter rows of many oscillators, padded to a common number of harmonics
    (a padded harmonic has amplitude 0 and is skipped by the kernels: NH counts the real ones).
    """
    rows = [o._row for o in oscs]
    width = max(len(r) for r in rows)
    out = np.zeros((len(rows), width))
    for i, r in enumerate(rows):
        out[i, :len(r)] = r
    return out


def start_states(oscs, x0=0.0, v0=None, t0=0.0) -> np.ndarray:
    """(m, 5) engine start states, one per oscillator (same start for all)."""
    return R.start_states(pack_rows(oscs), x0, v0, t0)


@dataclass(frozen=True)
class BatchOrbits:
    """Map orbits of many parameter sets (rows), as arrays (rows, keep).

    count[i] points were found for row i (< n only where status says why); sum_log[i] is
    sum ln|H'| over them, so exponent = sum_log / n_derivatives; final_states[i] is the
    engine state at the last event (to continue a sweep from it).
    """
    t: np.ndarray
    phi: np.ndarray
    x: np.ndarray
    direction: np.ndarray
    derivative: np.ndarray
    count: np.ndarray
    status: np.ndarray
    sum_log: np.ndarray
    final_states: np.ndarray

    def exponents(self, n: int) -> np.ndarray:
        """Lyapunov exponent per row (eq. 21); nan where the map stopped early."""
        ok = (self.count == n) & (self.status == 0)
        return np.where(ok, self.sum_log / n, np.nan)

    def exponents_with_error(self, n_lyap: int):
        """Exponent over L = n_lyap iterates and its error, as stickslip.lyapunov: half the
        spread of the running mean R_j = (1/j) sum_{i<j} ln|H'(phi_i)| over j in (L/2, L].

        Only the last `keep` terms are stored; R_j = (S - sum_{i>=j} ln|H'|)/j with S the full sum
        gives R_j for j >= L - keep (so the window is the last min(keep, L/2) iterates).
        Compiled, row by row (:func:`stickslip._kernels.orbit_stats.row_spreads`).
        """
        A = self.exponents(n_lyap)
        err = np.empty(len(A))
        row_spreads(self.derivative, np.asarray(self.sum_log, dtype=float), n_lyap, err)
        return A, np.where(np.isfinite(A), err, np.nan)

    def reasons(self) -> list:
        return [stop_reason(s) for s in self.status]


def map_batch(rows: np.ndarray, n: int, transient: int, states: np.ndarray, keep: int | None = None,
              s_cap: float = 1e4, backend: str = "cpu") -> BatchOrbits:
    """run the map for every parameter row on all cores (numba prange), or with
    backend="cuda" one GPU thread per row (``core.backend``: same kernel source, no fallback).

    rows : (m, row_length) parameter rows (``Oscillator.row``, or built by the sweeps);
    states : (m, 5) start states [k, r, x, v, mode] (see ``_runner.start_state``), updated
    in place to the final states; keep : how many of the last points to return per row
    (default n; less keeps memory flat for long runs, the exponent still uses all n).
    """
    return BatchRun(rows, n, transient, states, keep, s_cap, backend=backend).compute().orbits()


@dataclass(frozen=True)
class TailStats:
    """What :meth:`BatchRun.compute` is to take from each row's last ``tail`` points while
    the row is in cache (:func:`stickslip._kernels.orbit_stats.run_map_batch_tails`): its
    period (:func:`stickslip.core.periods.detect_period` over the last min(tail, 2 max_period
    + 1) points), the sum of ln|H'| over the tail in time order and the exponent's spread
    (:meth:`BatchOrbits.exponents_with_error`)."""
    tail: int
    max_period: int
    tol: float = PERIOD_TOL

    def run(self, args, keep, n, max_between=MAX_BETWEEN):
        """Run the fused kernel on BatchRun's kernel arguments; (period, tail_sum, spread)."""
        if keep != n or not 1 <= self.tail <= n:
            raise ValueError(f"tail statistics need every point kept and 1 <= tail <= n; got "
                             f"keep={keep}, n={n}, tail={self.tail}")
        window, max_p = period_window(self.tail, self.max_period)
        m = args[0].shape[0]
        out = (np.zeros(m, np.int64), np.empty(m), np.empty(m))
        run_map_batch_tails(*args, self.tail, window, max_p, self.tol, *out, max_between)
        return out


class BatchRun:
    """One map_batch call in its three steps, for a caller that overlaps its own Python work
    with the kernel (a sweep): construction allocates, compute() is the kernel alone (it
    releases the GIL, so another thread can run meanwhile), orbits() puts the rings in time
    order.  ``out``: five float64 arrays of shape (>= m, keep) to fill instead of allocating
    (fresh arrays are page-faulted in at every batch, which costs as much as a sweep's
    other Python work on them).  ``max_between``: the engine's bound on switches between
    two breakaways (``_kernels.engine.run_map``; a smaller one is a probe that stops
    slip-only motion early)."""

    def __init__(self, rows, n, transient, states, keep=None, s_cap=1e4, out=None,
                 backend="cpu", max_between=MAX_BETWEEN):
        self.rows = np.ascontiguousarray(rows, dtype=float)
        if backend == "cuda" and np.any(self.rows[:, LAW] == CUSTOM):
            raise ValueError("backend='cuda' cannot run a Custom friction law (its functions "
                             "are CPU callbacks); use backend='cpu'")
        self.backend = check_backend(backend)
        self.max_between = max_between
        self.states = np.ascontiguousarray(states, dtype=float)
        m = self.rows.shape[0]
        self.n, self.transient, self.s_cap = n, transient, s_cap
        self.keep = n if keep is None else max(1, min(keep, n))
        if out is None:
            out = [np.empty((m, self.keep)) for _ in range(5)]
        self.out = [o[:m] for o in out]
        self.count = np.zeros(m, np.int64)
        self.status = np.zeros(m, np.int64)
        self.sum_log = np.zeros(m)

    def compute(self, tails: TailStats | None = None) -> BatchRun:
        """Run the kernel.  ``tails``: also take each row's tail statistics on the way (CPU,
        every point kept: keep = n), into self.tail_stats = (period, tail_sum, spread)."""
        args = (self.rows, self.n, self.transient, self.states, *self.out, self.count,
                self.status, self.sum_log, R.MAX_STEPS, self.s_cap,
                R.event_budget(self.n, self.transient))
        if self.backend == "cuda":
            if tails is not None:
                raise ValueError("tail statistics are taken on the CPU backend only")
            run_map_batch_cuda(*args, self.max_between)
        else:
            # rows go to the threads one at a time as they finish (dynamic scheduling): their
            # costs differ across a sweep, and with a static split the threads wait for the
            # slowest half (docs/benchmarks.md measures both)
            with parallel_chunksize(1):
                if tails is None:
                    run_map_batch(*args, self.max_between)
                else:
                    self.tail_stats = tails.run(args, self.keep, self.n, self.max_between)
        _blank_unwritten(self.out, self.count, self.keep)
        return self

    def orbits(self) -> BatchOrbits:
        """The orbits, their arrays in time order (rotated in place: views of ``out``)."""
        if self.keep < self.n:
            _in_time_order(self.out, self.count, self.keep)
        t, phi, x, direction, der = self.out
        return BatchOrbits(t=t, phi=phi, x=x, direction=direction, derivative=der,
                           count=self.count, status=self.status, sum_log=self.sum_log,
                           final_states=self.states)


def _blank_unwritten(arrays, count, keep):
    """nan past the last point of each row that stopped before filling its `keep` slots
    (the kernel writes only the points it finds; blanking after the run touches just those
    rows, where a fill of the whole output before it wrote every slot once more)."""
    short = np.nonzero(count < keep)[0]
    if len(short):
        unwritten = np.arange(keep)[None, :] >= count[short, None]
        for o in arrays:
            o[short] = np.where(unwritten, np.nan, o[short])


def _in_time_order(arrays, count, keep, block=64):
    """The kernel keeps the last `keep` points of row i in a ring that starts at count % keep
    (once it wrapped): rotate every row to time order, in place, `block` rows at a time (a
    rotation of whole arrays would allocate, and page-fault, a copy of each)."""
    first = np.where(count > keep, count % keep, 0)
    for i in range(0, len(first), block):
        f = first[i:i + block]
        if np.all(f == f[0]):
            # the common case (every row complete): one rotation for the block
            if f[0]:
                for o in arrays:
                    o[i:i + block] = np.roll(o[i:i + block], -int(f[0]), axis=1)
        else:
            idx = (np.arange(keep)[None, :] + f[:, None]) % keep
            for o in arrays:
                o[i:i + block] = np.take_along_axis(o[i:i + block], idx, axis=1)
