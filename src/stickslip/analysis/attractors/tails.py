"""The tails of many starts at one parameter point: the kernel runs them in batches
(transient + n breakaways each, all kept) and each tail gets its period, Lyapunov exponent
and kind of motion (:mod:`..classify`); and the size limits of such runs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core import _runner as R
from ...core._engine import MAX_BETWEEN
from ...core.maps import BatchRun, TailStats
from ...core.periods import period_window
from ..classify import classify_motion, detect_period

BATCH_BYTES = 64 * 2**20   # orbit arrays of the two kernel batches held at a time
# switches (reversals) between two breakaways in a batch's first run, a probe: slip-only
# motion stops there instead of at the engine's MAX_BETWEEN (10,000), which every slip-only
# start paid (7x a usual basins run); a stopped row is kept only when it is on a known
# slip-only orbit, else it runs again with the full bound (catalogue: settle_probes)
PROBE_BETWEEN = 200
MAX_LENGTH = 1_000_000     # breakaways per start (n + transient), all kept: 40 MB a start
# memory a start costs outside the batches: the start (given and sorted, 2 x 24 bytes), its
# canonical place (8), provisional and final label and convergence time (2 x 8)
BYTES_PER_START = 72


@dataclass
class _Tails:
    """What one batch of starts did: the whole orbits (b, L = transient + n) and per start
    the tail's period, exponent, kind and final slip mode."""
    t: np.ndarray
    phi: np.ndarray
    x: np.ndarray
    direction: np.ndarray
    derivative: np.ndarray
    period: np.ndarray
    exponent: np.ndarray
    kind: np.ndarray
    mode: np.ndarray
    count: np.ndarray
    n: int
    final: np.ndarray | None = None     # (b, 5) final engine states [k, r, x, v, mode]
    reason: np.ndarray | None = None    # (b,) stop reasons ("" none)

    @property
    def tail(self) -> slice:
        return slice(self.phi.shape[1] - self.n, None)

    def rows(self, sl: slice) -> _Tails:
        """The tails of rows sl."""
        return _Tails(**{f: None if getattr(self, f) is None else getattr(self, f)[sl]
                         for f in _TAIL_ARRAYS}, n=self.n)

    def put(self, rows, other: _Tails) -> None:
        """Replace rows ``rows`` by the tails of ``other``, in order (in place; a string
        array is widened first where other's strings are longer, never truncated)."""
        for f in _TAIL_ARRAYS:
            a, b = getattr(self, f), getattr(other, f)
            if a is None:
                continue
            if a.dtype.kind == "U" and b.dtype.itemsize > a.dtype.itemsize:
                a = a.astype(b.dtype)
                setattr(self, f, a)
            a[rows] = b


_TAIL_ARRAYS = ("t", "phi", "x", "direction", "derivative", "period", "exponent", "kind",
                "mode", "count", "final", "reason")


class _Runner:
    """Runs starts at one parameter point in kernel batches: transient + n breakaways per
    start, all kept (the transient for the convergence time, the tail to classify).

    Two sets of kernel output arrays are used in turn, so that the kernel can run the next
    batch (in a thread: it releases the GIL) while Python classifies and matches the last
    one; reused rather than fresh, which would be page-faulted in at every batch."""

    def __init__(self, osc, n, transient, max_period):
        self.osc, self.n, self.transient = osc, n, transient
        self.max_period = max_period
        self.length = n + transient
        self.per_batch = max(2, BATCH_BYTES // (2 * 5 * 8 * self.length))
        self.s_cap = R.s_cap(osc)
        self._out = [None, None]

    def start(self, states: np.ndarray, slot: int) -> BatchRun:
        """The kernel run of one batch, in output set ``slot`` (0 or 1), not yet computed,
        with the probe bound PROBE_BETWEEN."""
        b = len(states)
        if self._out[slot] is None:
            self._out[slot] = [np.empty((min(b, self.per_batch), self.length))
                               for _ in range(5)]
        return self._run(states, self._out[slot], PROBE_BETWEEN)

    def full(self, states: np.ndarray) -> _Tails:
        """The tails of starts (engine states) run with the engine's full bound, MAX_BETWEEN
        (rows a probe stopped: catalogue.settle_probes)."""
        return self.tails(self.compute(self._run(states, None, MAX_BETWEEN)))

    def _run(self, states, out, max_between) -> BatchRun:
        rows = np.repeat(self.osc._row[None], len(states), axis=0)
        return BatchRun(rows, self.length, 0, states, keep=None, s_cap=self.s_cap, out=out,
                        max_between=max_between)

    def compute(self, run: BatchRun) -> BatchRun:
        """The kernel on one batch, each tail's period and exponent taken on the way."""
        return run.compute(TailStats(self.n, self.max_period))

    def tails(self, run: BatchRun) -> _Tails:
        """Period, exponent and kind of each tail of a computed batch."""
        period, tail_sum, spread = run.tail_stats
        A = tail_sum / self.n
        return classified(run.orbits(), period, A, np.where(np.isfinite(A), spread, np.nan),
                          self.n, self.max_period)


def tails_of(orb, tail_orb, n: int, max_period: int) -> _Tails:
    """_Tails of a computed batch: orb's orbits (their last n points the tails), the period
    over the last 2 max_period + 1 of them, the exponent and its error from tail_orb (the
    BatchOrbits of the n tail iterates), the kind of motion (classify)."""
    period = detect_period(orb.phi[:, -period_window(n, max_period)[0]:], max_period)
    return classified(orb, period, *tail_orb.exponents_with_error(n), n, max_period)


def classified(orb, period, A, err, n, max_period) -> _Tails:
    """_Tails of orb (BatchOrbits, the last n points of each row its tail) with the tails'
    periods, exponents and their errors: their kinds of motion (classify; a tail shorter
    than classify.min_aperiodic_tail(max_period) is never chaotic or quasi-periodic)."""
    reasons = orb.reasons()
    kind = classify_motion(period, A, err, reasons, tail=n, max_period=max_period)
    return _Tails(t=orb.t, phi=orb.phi, x=orb.x, direction=orb.direction,
                  derivative=orb.derivative, period=period, exponent=A, kind=kind,
                  mode=orb.final_states[:, 4].astype(np.int8), count=orb.count,
                  n=min(n, orb.phi.shape[1]), final=orb.final_states,
                  reason=np.array([r or "" for r in reasons]))


def check_size(m: int, n: int, transient: int, option: str = "starts",
               per_start: int = BYTES_PER_START, hint: str = "") -> None:
    """Refuse up front m starts of n + transient breakaways each beyond the size limits
    (core._runner.check_size): work m (n + transient) breakaways, memory per_start bytes a
    start and the two kernel batches; hint: added to a refusal for memory."""
    R.check_size(option, m * per_start + 2 * BATCH_BYTES, m * (n + transient), hint)


def check_run(n, transient, max_period, kept: bool = True) -> tuple[int, int, int]:
    """n >= 3 (a period-1 return needs 3 points), transient >= 0, max_period >= 1 and,
    where every breakaway of a start is kept (kept: the starts run here, 40 bytes a
    breakaway), n + transient <= MAX_LENGTH."""
    n = R.check_count("n", n, lo=3, hi=MAX_LENGTH if kept else 10**9)
    transient = R.check_count("transient", transient, lo=0)
    if kept and n + transient > MAX_LENGTH:
        raise ValueError(f"n + transient must be <= {MAX_LENGTH} (every breakaway of a start "
                         f"is kept); got n={n}, transient={transient}")
    return n, transient, R.check_count("max_period", max_period)
