"""The one-point stick-to-slip map H: phi_n -> phi_{n+1} (paper eq. 20), single and batched."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import parallel_chunksize

from . import _runner as R
from ._kernels.engine import run_map, run_map_batch
from .model import Oscillator
from .solution import MapOrbit, stop_reason

__all__ = ["stick_slip_map", "map_batch", "BatchOrbits", "pack_rows", "start_states"]


def stick_slip_map(osc: Oscillator, n: int, transient: int = 500, x0=0.0, v0=None,
                   t0=0.0) -> MapOrbit:
    """Iterate the stick-to-slip map: n breakaways after `transient` discarded ones.

    A breakaway (stick -> slip) happens when the needed friction reaches +-xfs (eq. 14); its
    position follows from its phase alone (eq. 19),
    x_n = -lam xv -+ xfs + F(tau_n), so H is one-dimensional.  With transient=0, orbit.t[0]
    is the first breakaway strictly after t0.  orbit.derivative[i] = H'(phi_i) is analytic:
    the linear flow's transition matrix between events times the saltation of each switch.
    """
    osc = R.check_oscillator(osc)
    n = R.check_count("n", n, hi=R.MAX_POINTS)
    transient = R.check_count("transient", transient, lo=0)
    state = R.start_state(osc, x0, v0, t0)
    out = [np.full(n, np.nan) for _ in range(5)]
    count, status, _, _, _ = run_map(osc._row, n, transient, state, *out, R.MAX_STEPS,
                                     R.s_cap(osc), R.event_budget(n, transient))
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
    return np.stack([R.start_state(o, x0, v0, t0) for o in oscs])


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
        """
        A = self.exponents(n_lyap)
        logs = np.log(np.abs(self.derivative))[:, ::-1]        # newest first
        w = max(0, min(logs.shape[1], n_lyap - n_lyap // 2 - 1))
        suffix = np.cumsum(logs[:, :w], axis=1)                  # sum of the last q+1 terms
        j = n_lyap - 1 - np.arange(w)
        running = np.concatenate([(self.sum_log / n_lyap)[:, None],
                                  (self.sum_log[:, None] - suffix) / j], axis=1)
        with np.errstate(invalid="ignore"):
            err = 0.5 * (running.max(axis=1) - running.min(axis=1))
        return A, np.where(np.isfinite(A), err, np.nan)

    def reasons(self) -> list:
        return [stop_reason(s) for s in self.status]


def map_batch(rows: np.ndarray, n: int, transient: int, states: np.ndarray, keep: int | None = None,
              s_cap: float = 1e4) -> BatchOrbits:
    """run the map for every parameter row on all cores (numba prange).

    rows : (m, row_length) parameter rows (``Oscillator.row``, or built by the sweeps);
    states : (m, 5) start states [k, r, x, v, mode] (see ``_runner.start_state``), updated
    in place to the final states; keep : how many of the last points to return per row
    (default n; less keeps memory flat for long runs, the exponent still uses all n).
    """
    rows = np.ascontiguousarray(rows, dtype=float)
    states = np.ascontiguousarray(states, dtype=float)
    m = rows.shape[0]
    keep = n if keep is None else max(1, min(keep, n))
    out = [np.full((m, keep), np.nan) for _ in range(5)]
    count = np.zeros(m, np.int64)
    status = np.zeros(m, np.int64)
    sum_log = np.zeros(m)
    # rows go to the threads one at a time as they finish (dynamic scheduling): their costs
    # differ across a sweep, and with a static split the threads wait for the slowest half
    # (docs/benchmarks.md measures both)
    with parallel_chunksize(1):
        run_map_batch(rows, n, transient, states, *out, count, status, sum_log, R.MAX_STEPS,
                      s_cap, R.event_budget(n, transient))
    if keep < n:
        # the kernel keeps the last `keep` points in a ring: put them in time order
        first = np.where(count > keep, count % keep, 0)
        if np.all(first == first[0]):
            # the common case (every row complete): one rotation for the whole block
            out = [np.roll(o, -int(first[0]), axis=1) for o in out]
        else:
            idx = (np.arange(keep)[None, :] + first[:, None]) % keep
            out = [np.take_along_axis(o, idx, axis=1) for o in out]
    return BatchOrbits(t=out[0], phi=out[1], x=out[2], direction=out[3], derivative=out[4],
                       count=count, status=status, sum_log=sum_log, final_states=states)
