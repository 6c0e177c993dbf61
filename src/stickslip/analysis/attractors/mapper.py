"""The attractor mapper: start states in, labels and the growing catalogue out (the role of
Attractors.jl's ``AttractorMapper``).  :func:`.attractors`, :func:`..basins.basins` and the
sweeps' multistability counts (:func:`count_attractors`) all map their starts with it."""

from __future__ import annotations

import dataclasses
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ...core import _runner as R
from ...core.model import Oscillator
from ...core.periods import MAX_PERIOD
from .catalogue import _Collector, _Entry
from .sink import Labels, progress_bar
from ...core.system import System
from .result import Attractor, Catalogue, settings
from .system import system_attractors
from .starts import canonical_order, check_starts, engine_states, start_count
from .tails import _Runner, _Tails, check_run, check_size, tails_of


class AttractorMapper:
    """Maps start states (x0, v0, t0) at one parameter point to attractor labels, growing
    the catalogue of the attractors found as it goes (the role of Attractors.jl's
    ``AttractorMapper``: ``mapper(u0) -> label``, ``extract_attractors(mapper)``).

    Each start runs ``transient`` breakaways and then a tail of ``n`` breakaways, whose
    period, exponent and kind of motion identify its attractor (:mod:`stickslip.analysis.
    attractors`: identification).

    What a label means: ``l >= 0`` is the l-th attractor this mapper has found, in the order
    found, and stays so for every start mapped later (the catalogue only grows);
    ``-1`` is unresolved (no identified attractor, counted in neither).  Matching follows
    the order the starts come in: a quasi-periodic or chaotic attractor's cells grow as
    tails join it.  :func:`.attractors` and :func:`..basins.basins` map their starts in a
    canonical order and then renumber the labels by :meth:`finish` (the catalogue sorted by
    kind, period, smallest phase, slip direction), so that theirs do not depend on the
    order of the starts.

    Parameters
    ----------
    osc : Oscillator, the parameter point.
    n : int >= 3, breakaways of each tail;  transient : int >= 0, breakaways before it
        (they give the convergence time);  max_period : int >= 1, the longest map period
        looked for.  Starts the mapper runs itself keep all their breakaways: n + transient
        <= MAX_LENGTH.

    Example
    -------
    >>> mapper = AttractorMapper(Oscillator(eta=2.46, M=1, N=3))
    >>> mapper((1.0, 0.0, 0.0))                  # one start -> its label
    >>> labels, convergence = mapper.map(starts) # (m, 3) starts, in the order given
    >>> mapper.extract_attractors()              # {label: Attractor}
    """

    def __init__(self, osc: Oscillator, n: int = 2000, transient: int = 2000,
                 max_period: int = MAX_PERIOD):
        self.osc = R.check_oscillator(osc)
        self.n, self.transient, self.max_period = check_run(n, transient, max_period,
                                                            kept=False)
        self.mapped = 0                 # starts mapped so far (shares are of these)
        self._collector = _Collector(self.osc)

    def __len__(self) -> int:
        """The number of attractors found so far."""
        return len(self._collector.entries)

    def __call__(self, u0) -> int:
        """The label of one start u0 = (x0, v0, t0) (v0 = x_v: stuck on the belt)."""
        return int(self.map(np.reshape(np.asarray(u0, dtype=float), (1, -1)))[0][0])

    @property
    def settings(self) -> dict:
        """How the mapper identifies attractors (JSON-serialisable)."""
        return settings(self.osc, self.n, self.transient, self.max_period)

    def map(self, starts, progress: bool | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(labels, convergence) of m starts, an (m, 3) array of (x0, v0, t0) mapped in the
        order given: each start's label (class docstring) and the breakaways before it was
        on its attractor (-1: unresolved)."""
        pts = check_starts(self.osc, starts)
        check_size(len(pts), self.n, self.transient)
        sink = Labels(len(pts))
        self.map_batches(lambda lo, hi: pts[lo:hi], len(pts), sink, progress)
        return sink.labels, sink.convergence

    def map_batches(self, starts_of, m: int, sink, progress: bool | None = None,
                    what: str = "attractors") -> None:
        """Map m starts, in kernel batches: starts_of(lo, hi) gives the starts lo..hi-1 as
        a (hi - lo, 3) array, so that only two batches of starts and orbits are held at a
        time; sink.write(lo, hi, labels, convergence) takes each batch's labels
        (:class:`Labels`, or a store on disk), and sink.done(k, mapper) is told when batch
        k is complete (:meth:`records`: the catalogue so far); sink.resume(batches,
        per_batch) gives (the first batch to compute, the :meth:`records` of the catalogue
        before it, or None): a store resumed after an interruption skips its finished
        batches.  The kernel computes batch k + 1 in a thread while batch k is matched;
        batches are matched in order, so the result does not depend on the timing, nor on
        where a run was interrupted and resumed."""
        n, transient, max_period = check_run(self.n, self.transient, self.max_period)
        runner = _Runner(self.osc, n, transient, max_period)
        bounds = [(lo, min(lo + runner.per_batch, m)) for lo in range(0, m, runner.per_batch)]
        first, records = sink.resume(len(bounds), runner.per_batch)
        if records is not None:
            self._collector.entries = [_Entry.from_record(r) for r in records]
        self.mapped += m

        def launch(k):
            pts = starts_of(*bounds[k])
            run = runner.start(engine_states(self.osc, *pts.T), k % 2)
            return pool.submit(runner.compute, run), pts

        bar = progress_bar(progress, m, runner.length, what)
        pool = ThreadPoolExecutor(max_workers=1)
        try:
            pending = launch(first) if first < len(bounds) else None
            for k in range(first, len(bounds)):
                lo, hi = bounds[k]
                fut, pts = pending
                tails = runner.tails(fut.result())
                # rows the probe stopped run again here, before the next batch is launched
                # (one kernel at a time on the cores)
                self._collector.settle_probes(
                    tails, pts, lambda s: runner.full(engine_states(self.osc, *s.T)))
                if k + 1 < len(bounds):
                    pending = launch(k + 1)
                sink.write(lo, hi, *self._collector.assign(tails, pts))
                sink.done(k, self)
                bar.update(hi - lo)
        finally:
            pool.shutdown(wait=True)
            bar.close()

    def map_tails(self, tails: _Tails, starts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(labels, convergence) of tails computed elsewhere (a sweep's kernel call), of
        the starts (m, 3) given, in that order."""
        self.mapped += len(starts)
        return self._collector.assign(tails, starts)

    def records(self) -> list[dict]:
        """The catalogue so far as JSON values, exactly (a store's resumption point)."""
        return [e.record() for e in self._collector.entries]

    def shares(self) -> np.ndarray:
        """The share of the starts mapped so far on each attractor, by label."""
        return np.array([e.count for e in self._collector.entries]) / max(self.mapped, 1)

    def extract_attractors(self) -> dict[int, Attractor]:
        """The attractors found so far, by label (shares: of the starts mapped so far)."""
        return {lab: self._collector._attractor(ent, lab, self.mapped)
                for lab, ent in enumerate(self._collector.entries)}

    def finish(self) -> tuple[Catalogue, np.ndarray]:
        """(the catalogue of the starts mapped, sorted canonically, without the per-start
        arrays; the renumbering ``new``): new[l] is the catalogue's label of this mapper's
        label l, new[-1] = -1 (unresolved stays -1)."""
        atts, unresolved, new = self._collector.finish(self.mapped)
        return Catalogue(attractors=atts, labels=None, convergence=None, starts=None,
                         unresolved=unresolved, settings=self.settings), new


def attractors(osc: Oscillator, starts=64, n: int = 2000, transient: int = 2000,
               max_period: int = MAX_PERIOD, seed: int = 0,
               progress: bool | None = None) -> Catalogue:
    """The catalogue of the attractors reached from a set of starts at one parameter point.

    Parameters
    ----------
    osc : Oscillator
    starts : int k >= 1 or array (m, 3) of (x0, v0, t0)
        k: :func:`random_starts` (seeded by ``seed``); an array: these starts, v0 = x_v
        meaning stuck on the belt.  Every start must be finite.
    n : int >= 3
        Breakaways of each tail (classified and matched).
    transient : int >= 0
        Breakaways run first and discarded (they give the convergence time).
    max_period : int >= 1
        Longest map period looked for.
    seed : int >= 0, the seed of the random starts (starts = k).
    progress : progress bar (default: when stderr is a terminal and the run is long).

    Returns
    -------
    Catalogue: the attractors sorted canonically (package docstring), each with kind,
    period, signature, orbit, share, exponent; the label and convergence time per start.
    The starts are mapped (:class:`AttractorMapper`) in their canonical order.

    For a :class:`~stickslip.System`: the attractors of its stroboscopic map (n and
    transient in forcing periods), from k random starts or an (m, 2n) array of (q0, v0)
    rows, as a ``SystemCatalogue`` (:mod:`.system`).
    """
    if isinstance(osc, System):
        return system_attractors(osc, starts, n, transient, max_period, seed=seed)
    osc = R.check_oscillator(osc)
    n, transient, max_period = check_run(n, transient, max_period)
    check_size(start_count(starts), n, transient)
    pts = check_starts(osc, starts, seed)
    order = canonical_order(pts)
    mapper = AttractorMapper(osc, n, transient, max_period)
    found, conv = mapper.map(pts[order], progress)
    cat, new = mapper.finish()
    labels = np.empty(len(pts), np.int32)
    convergence = np.empty(len(pts), np.int32)
    labels[order], convergence[order] = new[found], conv
    return dataclasses.replace(cat, labels=labels, convergence=convergence, starts=pts)


def count_attractors(oscs, orb, k: int, n: int, max_period: int = MAX_PERIOD):
    """Multistability of many parameter points: (n_attractors, largest_basin) per point.

    orb : BatchOrbits of len(oscs) * k rows, point after point, each point's k starts in a
    row (a sweep's kernel call with keep >= 2 max_period + 1: the tails are its kept points,
    the exponent over its n iterates);  oscs : the point's oscillators.  Per point an
    :class:`AttractorMapper` maps its k tails (starts in the order given): n_attractors
    distinct attractors, the largest holding the share largest_basin of the k starts
    (unresolved tails count in neither; 0 attractors: share 0).
    """
    tails = tails_of(orb, orb, n, max_period)
    count = np.zeros(len(oscs), np.int16)
    largest = np.zeros(len(oscs))
    starts = np.zeros((k, 3))         # identification does not look at the starts
    for p, osc in enumerate(oscs):
        mapper = AttractorMapper(osc, n, 0, max_period)
        mapper.map_tails(tails.rows(slice(p * k, (p + 1) * k)), starts)
        count[p] = len(mapper)
        largest[p] = max(mapper.shares(), default=0)
    return count, largest
