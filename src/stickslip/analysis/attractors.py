"""Coexisting attractors of the stick-to-slip map at one parameter point (issue 13).

Many starts (x0, v0, t0) at one parameter point run through the batch kernel (one parameter
row repeated, one start state per row, all cores).  After ``transient`` breakaways each start
leaves a tail of ``n`` breakaways phi_i (eq. 16) with slip directions d_i = +-1; from the
tail come its period p (:func:`classify.detect_period` over the last 2 max_period + 1
points, tolerance PERIOD_TOL), its Lyapunov exponent A (eq. 21 over the tail) and its kind
(:func:`classify.classify_motion`).

Identification: when two tails are the same attractor.
    periodic        the same period p and the same cycle: for some cyclic shift s,
                    |phi_i - psi_{i+s}| <= MATCH_TOL (distance on the circle) and
                    d_i = e_{i+s} for every i of the cycle;
    quasi-periodic, chaotic
                    the same kind and overlapping phase sets on a grid of GRID_CELLS arcs
                    of the circle per slip direction: with A the cells a tail visits and
                    E the cells the attractor's tails so far visited (their union, grown
                    as tails join), E+ widened by one cell on each side, the tail is on
                    the attractor when |A & E+| >= OVERLAP |A|.  Distinct attractors have
                    disjoint invariant sets: they are told apart when those lie more than
                    a cell (2 pi / GRID_CELLS) apart.  Short tails sample a chaotic set
                    sparsely, and so does its exponent estimate: use n >= 1000 there;
                    a tail shorter than classify.min_aperiodic_tail(max_period) (129 for
                    max_period 64) is never put here: it is unresolved (issue 19);
    permanent slip  the same slip direction: for lam > 0 every slip motion tends to the
                    single steady response x_p(tau) -+ xfk of that direction (for lam = 0
                    the slip motions are a neutral family; it is one entry);
    permanent stick one entry (the mass rides the belt for ever);
    slip-only with reversals
                    a run the engine stopped after MAX_BETWEEN reversals with no stick ("no
                    breakaway": H is undefined) ends at a reversal; its attractor is the
                    stable stroboscopic orbit through it (a fixed point of P^k, k <=
                    SLIP_ONLY_PERIODS, that never sticks: analysis.orbits.strobe), kind
                    "permanent slip"; another such run is on it when its last reversal
                    (phase, x) lies within MATCH_TOL of one of the orbit's reversals.  With
                    no such orbit the run stays unresolved.
A tail that is none of these (motion "unresolved", a negative exponent with no period in
the window, or a run stopped for another reason, e.g. "no switching event") is unresolved:
label -1, counted in ``Catalogue.unresolved``, never an attractor.

Labels.  Tails are matched in a canonical order (starts sorted by (x0, v0, t0); a basin grid
in its own C order) and the first tail of an attractor is its representative; the catalogue
is then sorted by (kind in KINDS order, period, smallest phase, slip direction).  A label so
depends on which attractors were found, never on the order of the starts or on which start
found an attractor first.

Convergence time of a start: the number of breakaways before its orbit comes within
MATCH_TOL of its attractor's cycle (periodic; the nearest cycle point, same direction) or
into its attractor's widened cells (non-periodic) and stays there; for permanent slip or
stick the number of breakaways before the last one.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from ..core import _runner as R
from ..core._engine import REVERSAL, settled_on_cycle
from ..core.maps import BatchRun, TailStats
from ..core.metadata import describe
from ..core.model import Oscillator
from ..core.periods import MAX_PERIOD, circle_distance, period_window
from ..core.physics import stuck_bound
from ..core.simulate import simulate
from .classify import EXPONENT_TOL, PERIOD_TOL, classify_motion, detect_period

__all__ = ["GRID_CELLS", "KINDS", "MATCH_TOL", "OVERLAP", "Attractor", "Catalogue",
           "attractors", "random_starts"]

KINDS = ("periodic", "quasi-periodic", "chaotic", "permanent slip", "permanent stick")
MATCH_TOL = 1e-5       # rad: cycles closer than this (every point) are one attractor
GRID_CELLS = 1024      # arcs of the circle per slip direction, for non-periodic attractors
OVERLAP = 0.5          # fraction of a tail's cells next to an attractor's that puts it there
BATCH_BYTES = 64 * 2**20   # orbit arrays of the two kernel batches held at a time
MAX_LENGTH = 1_000_000     # breakaways per start (n + transient), all kept: 40 MB a start
# memory a start costs outside the batches: the start (given and sorted, 2 x 24 bytes), its
# canonical place (8), provisional and final label and convergence time (2 x 8)
BYTES_PER_START = 72
_TWO_PI = 2.0 * np.pi
# slip-only motion: the engine stops a row after MAX_BETWEEN reversals with no stick (this
# reason), at a reversal; its attractor is a stable fixed point of P^k, k <= this
SLIP_ONLY_REASON = "no breakaway"
SLIP_ONLY_PERIODS = 4
REVERSING = 2              # _Entry.key of a slip-only orbit with reversals (else +-1, 0)
_SEGMENT = {0: "stick", 1: "slip+", -1: "slip-"}
#: long_name, units of the variables the catalogue and the basins write (CF)
VARIABLES = {
    "x0": ("start position x(tau_0)", "1"),
    "v0": ("start velocity x'(tau_0) (= x_v: stuck on the belt)", "1"),
    "t0": ("start time tau_0", "1"),
    "attractor": ("attractor label (index into the catalogue attribute)", "1"),
    "convergence": ("breakaways before the start is on its attractor (-1 unresolved)", "1"),
}


# -- results ---------------------------------------------------------------------------------
@dataclass(frozen=True, repr=False)
class Attractor:
    """One attractor of the map at a parameter point.

    kind : one of KINDS;  period : map period p (breakaways per cycle; 0 if not periodic);
    signature : the motions in order over one cycle from its first breakaway, from an exact
        simulation of the cycle, e.g. ("slip-", "stick") ("slip+" / "slip-": x' > x_v /
        x' < x_v; two slips in a row are a reversal without a stick); non-periodic: the
        slip directions its breakaways take;
        permanent slip: ("slip+",) or ("slip-",); permanent stick: ("stick",); a
        slip-only orbit with reversals: its stroboscopic orbit's segments from its first
        reversal, e.g. ("slip-", "reversal", "slip+", "reversal", "slip-");
    orbit : breakaway phases phi (eq. 16): the cycle in time order from its smallest phase
        (periodic), the representative tail (non-periodic), empty (slip, stick); for a
        slip-only orbit with reversals, the phases of its reversals (sorted);
    x, direction : breakaway (reversal) positions (eq. 19) and slip directions after them;
    share : fraction of all starts that end on it;
    exponent : Lyapunov exponent of H per iterate (eq. 21): (1/p) sum ln|H'| over the cycle
        (periodic), over the tail (non-periodic), nan (slip, stick); for a slip-only orbit
        with reversals, which has no H, that of the stroboscopic map per forcing period:
        ln max |Floquet multiplier| / forcing_periods (negative: it attracts);
    forcing_periods : the cycle's length in forcing periods T = 2 pi N / eta (0 if none);
    start : (x0, v0, t0) of the first start (canonical order) that found it;
    label : its index in the catalogue.
    """
    kind: str
    period: int
    signature: tuple
    orbit: np.ndarray
    x: np.ndarray
    direction: np.ndarray
    share: float
    exponent: float
    forcing_periods: int
    start: tuple
    label: int = -1

    @property
    def name(self) -> str:
        """Short name: kind, slip directions (+ x' > x_v, - x' < x_v) and smallest phase,
        e.g. 'period-1 (-) phi=0.905'."""
        dirs = "".join("+" if d > 0 else "-" for d in self.direction)
        if self.kind == "periodic":
            return f"period-{self.period} ({dirs}) phi={self.orbit.min():.3f}"
        if self.kind == "permanent slip" and "reversal" in self.signature:
            return (f"permanent slip (reversing, {self.forcing_periods} T) "
                    f"phi={self.orbit.min():.3f}")
        if self.kind == "permanent slip":
            return f"permanent slip ({self.signature[0][-1]})"
        if self.kind == "permanent stick":
            return self.kind
        signs = "".join("+" if s == "slip+" else "-" for s in self.signature)
        return f"{self.kind} ({signs}) phi>={self.orbit.min():.3f}"

    def __repr__(self) -> str:
        return (f"Attractor({self.label}: {self.name}, share={self.share:.3g}, "
                f"exponent={self.exponent:.4g})")

    def to_dict(self) -> dict:
        """Plain JSON-serialisable record."""
        return {"label": self.label, "name": self.name, "kind": self.kind,
                "period": self.period, "signature": list(self.signature),
                "orbit": self.orbit.tolist(), "x": self.x.tolist(),
                "direction": self.direction.astype(int).tolist(), "share": self.share,
                "exponent": None if not np.isfinite(self.exponent) else self.exponent,
                "forcing_periods": self.forcing_periods, "start": list(self.start)}


@dataclass(frozen=True, repr=False)
class Catalogue(Sequence):
    """The attractors found from a set of starts (a sequence of :class:`Attractor`).

    labels : (m,) attractor label of each start, in the order given (-1: unresolved);
    convergence : (m,) breakaways before each start is on its attractor (-1: unresolved);
    starts : (m, 3) the starts (x0, v0, t0) (v0 = x_v: stuck on the belt);
    (all three None for a basin's catalogue: its Dataset holds them on the grid)
    unresolved : fraction of starts that reached no identified attractor;
    settings : how it was computed (n, transient, tolerances, oscillator parameters).
    """
    attractors: tuple
    labels: np.ndarray | None
    convergence: np.ndarray | None
    starts: np.ndarray | None
    unresolved: float
    settings: dict = field(default_factory=dict)

    def __getitem__(self, i):
        return self.attractors[i]

    def __len__(self) -> int:
        return len(self.attractors)

    def __repr__(self) -> str:
        starts = "" if self.labels is None else f" from {len(self.labels)} starts"
        lines = [f"Catalogue({len(self)} attractors{starts}, unresolved {self.unresolved:.3g})"]
        lines += [f"  {a!r}" for a in self.attractors]
        return "\n".join(lines)

    def to_json(self) -> str:
        """The attractors (not the per-start arrays) as JSON (a NetCDF attribute)."""
        return json.dumps({"attractors": [a.to_dict() for a in self.attractors],
                           "unresolved": self.unresolved, "settings": self.settings})

    def netcdf_attrs(self) -> dict:
        """NetCDF-safe attributes: the catalogue (JSON), settings, oscillator parameters."""
        out = {"catalogue": self.to_json(), "n_attractors": len(self),
               "unresolved": self.unresolved}
        out.update({k: v for k, v in self.settings.items() if k != "oscillator"})
        out.update({k: np.asarray(v, dtype=float) if isinstance(v, list) else v
                    for k, v in self.settings["oscillator"].items()})
        return out

    def flag_attrs(self) -> dict:
        """CF attributes of a label variable: flag_values -1.. and the attractors' names."""
        return {"flag_values": np.arange(-1, len(self), dtype=np.int32),
                "flag_meanings": " ".join(["unresolved"] + [a.name.replace(" ", "_")
                                                            for a in self])}

    def to_dataset(self):
        """xarray.Dataset on a ``start`` dimension: x0, v0, t0, attractor, convergence."""
        import xarray as xr  # here: `import stickslip` stays light
        x0, v0, t0 = self.starts.T
        ds = xr.Dataset({"x0": ("start", x0), "v0": ("start", v0), "t0": ("start", t0),
                         "attractor": ("start", self.labels.astype(np.int32), self.flag_attrs()),
                         "convergence": ("start", self.convergence.astype(np.int32))})
        return described(ds, "stickslip attractors at one parameter point", self.netcdf_attrs())


def described(ds, title, attrs):
    """ds with CF attributes: VARIABLES' long_name and units, title, source, references."""
    for name, (long_name, units) in VARIABLES.items():
        if name in ds.variables:
            ds[name].attrs.update(long_name=long_name, units=units)
    return describe(ds, title, **attrs)


# -- starts ----------------------------------------------------------------------------------
def start_box(osc: Oscillator) -> tuple[float, float]:
    """(X, V): starts are drawn with |x0| <= X and |v0 - x_v| <= V.

    X = x_fs + sum|a_k| + |lam x_v| bounds every position where the mass can stay stuck
    (|G| = |-lam x_v - x + F| <= x_fs); V = X is the velocity of a free oscillation of
    amplitude X (natural frequency 1)."""
    X = stuck_bound(osc)
    return X, X


def random_starts(osc: Oscillator, k: int, seed: int = 0) -> np.ndarray:
    """k seeded random starts (k, 3) of (x0, v0, t0): the first ceil(k/2) stuck on the belt
    (v0 = x_v), the others slipping; x0 uniform in [-X, X], v0 - x_v in [-V, V], t0 in
    [0, T) (X, V from :func:`start_box`, T the forcing period)."""
    k = R.check_count("starts", k)
    rng = np.random.default_rng(R.check_count("seed", seed, lo=0, hi=2**63 - 1))
    X, V = start_box(osc)
    out = np.empty((k, 3))
    out[:, 0] = rng.uniform(-X, X, k)
    out[:, 1] = osc.xv + rng.uniform(-V, V, k)
    out[:, 2] = rng.uniform(0.0, osc.period, k)
    out[: (k + 1) // 2, 1] = osc.xv
    return out


def check_starts(osc, starts, seed=0) -> np.ndarray:
    """starts as an (m, 3) array: k >= 1 seeded random ones, or given rows, all finite."""
    if isinstance(starts, (int, np.integer)) and not isinstance(starts, bool):
        if starts < 1:
            raise ValueError(f"starts must be an integer >= 1 (number of random starts) or an "
                             f"(m, 3) array of (x0, v0, t0); got {starts!r}")
        return random_starts(osc, int(starts), seed)
    try:
        arr = np.asarray(starts, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("starts must be an integer >= 1 or an (m, 3) array of (x0, v0, t0)"
                         f"; got {type(starts).__name__}") from None
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] == 0:
        raise ValueError(f"starts must be an integer >= 1 or a non-empty (m, 3) array of "
                         f"(x0, v0, t0); got shape {arr.shape}")
    bad = ~np.all(np.isfinite(arr), axis=1)
    if bad.any():
        raise ValueError(f"starts must be finite (x0, v0, t0); row {int(np.argmax(bad))} is "
                         f"{arr[np.argmax(bad)].tolist()}")
    return arr


def canonical_order(starts: np.ndarray) -> np.ndarray:
    """The indices that sort starts (m, 3) into the canonical order of matching: by x0,
    then v0, then t0."""
    return np.lexsort(starts.T[::-1])


def engine_states(osc: Oscillator, x0, v0, t0) -> np.ndarray:
    """(m, 5) engine states [k, r, x, v, mode] of m starts (arrays of equal length, checked
    finite by the caller); v0 == x_v is stuck on the belt (mode 0, the engine decides at
    once whether the mass is released)."""
    k, r = R.split_times(osc._row, np.asarray(t0, dtype=float))
    v0 = np.asarray(v0, dtype=float)
    mode = np.where(v0 == osc.xv, 0.0, np.sign(v0 - osc.xv))
    return np.stack([k, r, np.asarray(x0, dtype=float), v0, mode], axis=1)


# -- the tails of many starts ----------------------------------------------------------------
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
        """The kernel run of one batch, in output set ``slot`` (0 or 1), not yet computed."""
        b = len(states)
        if self._out[slot] is None:
            self._out[slot] = [np.empty((min(b, self.per_batch), self.length))
                               for _ in range(5)]
        rows = np.repeat(self.osc._row[None], b, axis=0)
        return BatchRun(rows, self.length, 0, states, keep=None, s_cap=self.s_cap,
                        out=self._out[slot])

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


# -- matching --------------------------------------------------------------------------------
def cycle_distance(cycles, dirs, ref, ref_dir) -> np.ndarray:
    """min over cyclic shifts s of max_i |cycles[:, i] - ref[i+s]| (circle), inf where the
    slip directions differ; cycles, dirs (g, p) in time order, ref, ref_dir (p,)."""
    p = len(ref)
    idx = (np.arange(p)[None, :] + np.arange(p)[:, None]) % p       # [s, i] -> i + s
    d = circle_distance(cycles[:, None, :] - ref[idx][None])
    d = np.where(dirs[:, None, :] == ref_dir[idx][None], d, np.inf)
    return d.max(axis=2).min(axis=1)


def cells(phi, direction) -> np.ndarray:
    """Visited cells (g, 2 GRID_CELLS) of the circle grid, per slip direction."""
    c = _cell_index(np.atleast_2d(phi), np.atleast_2d(direction))
    out = np.zeros((c.shape[0], 2 * GRID_CELLS), bool)
    np.put_along_axis(out, c, True, axis=1)
    return out


def widen(mask) -> np.ndarray:
    """Cells widened by one on each side (around the circle, per slip direction)."""
    m = mask.reshape(mask.shape[0], 2, GRID_CELLS)
    return (m | np.roll(m, 1, axis=2) | np.roll(m, -1, axis=2)).reshape(mask.shape)


def overlap(a, e) -> np.ndarray:
    """|A & E+| / |A| per row: the fraction of the cells each tail visits (a, (g, cells))
    that lie within one cell of the set e (cells,)."""
    return (a & widen(e[None])).sum(axis=1) / np.maximum(a.sum(axis=1), 1)


@dataclass
class _Entry:
    """An attractor being collected: its reference (first) tail and member count."""
    kind: str
    period: int
    key: int                    # slip direction of a permanent slip, else 0
    cycle: np.ndarray           # reference phases: the cycle (periodic) or the tail
    cycle_dir: np.ndarray
    cycle_x: np.ndarray
    cells: np.ndarray | None    # cells its tails visited (non-periodic), grown as they join
    exponent: float
    forcing_periods: int
    start: tuple
    count: int = 0
    signature: tuple = ()       # a slip-only orbit's segments (stroboscopic orbit)

    def record(self) -> dict:
        """The entry as JSON values, exactly (floats by repr; cells as the indices set)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out.update({k: out[k].tolist() for k in ("cycle", "cycle_dir", "cycle_x")},
                   cells=None if self.cells is None else np.flatnonzero(self.cells).tolist(),
                   exponent=None if math.isnan(self.exponent) else self.exponent,
                   start=list(self.start), signature=list(self.signature))
        return out

    @classmethod
    def from_record(cls, rec: dict) -> _Entry:
        """The entry of :meth:`record`."""
        cells = None
        if rec["cells"] is not None:
            cells = np.zeros(2 * GRID_CELLS, bool)
            cells[rec["cells"]] = True
        return cls(**{**rec, "cycle": np.array(rec["cycle"], float),
                      "cycle_dir": np.array(rec["cycle_dir"], float),
                      "cycle_x": np.array(rec["cycle_x"], float), "cells": cells,
                      "exponent": math.nan if rec["exponent"] is None else rec["exponent"],
                      "start": tuple(rec["start"]), "signature": tuple(rec["signature"])})


class _Collector:
    """Assigns tails to entries in the order given, creating an entry for a tail that
    matches none (module docstring: identification); entries are sorted at the end."""

    def __init__(self, osc):
        self.osc = osc
        self.entries: list[_Entry] = []

    def assign(self, tails: _Tails, starts: np.ndarray):
        """(labels, convergence) of a batch, labels indexing self.entries (-1 unresolved)."""
        b = len(starts)
        labels = np.full(b, -1, np.int64)
        conv = np.full(b, -1, np.int64)
        resolved = np.isin(tails.kind, KINDS) & ~((tails.kind == "periodic") &
                                                  (tails.period == 0))
        for kind in KINDS:
            rows = np.nonzero(resolved & (tails.kind == kind))[0]
            if kind == "periodic":
                for p in np.unique(tails.period[rows]):
                    self._periodic(tails, starts, rows[tails.period[rows] == p], int(p),
                                   labels, conv)
            elif kind in ("quasi-periodic", "chaotic"):
                self._nonperiodic(tails, starts, rows, kind, labels, conv)
            elif len(rows):
                self._steady(tails, starts, rows, kind, labels, conv)
        if tails.reason is not None:
            rows = np.nonzero((tails.reason == SLIP_ONLY_REASON) & (tails.mode != 0)
                              & (labels == -1))[0]
            if len(rows):
                self._reversing(tails, starts, rows, labels, conv)
        for e in range(len(self.entries)):
            self.entries[e].count += int(np.sum(labels == e))
        return labels, conv

    # periodic: cycles compared under all cyclic shifts
    def _periodic(self, tails, starts, rows, p, labels, conv):
        cyc = tails.phi[rows, -p:]
        cdir = tails.direction[rows, -p:]
        todo = np.ones(len(rows), bool)
        for e, ent in enumerate(self.entries):
            if ent.kind == "periodic" and ent.period == p and todo.any():
                same = todo & (cycle_distance(cyc, cdir, ent.cycle, ent.cycle_dir)
                               <= MATCH_TOL)
                labels[rows[same]] = e
                todo &= ~same
        while todo.any():                    # each pass makes one entry: at most len(rows)
            i = int(np.argmax(todo))
            r = rows[i]
            t = tails.t[r]
            self.entries.append(_Entry(
                kind="periodic", period=p, key=0, cycle=cyc[i].copy(), cycle_dir=cdir[i].copy(),
                cycle_x=tails.x[r, -p:].copy(), cells=None,
                exponent=float(np.mean(np.log(np.abs(tails.derivative[r, -p:])))),
                forcing_periods=int(np.rint((t[-1] - t[-1 - p]) / self.osc.period)),
                start=tuple(float(s) for s in starts[r])))
            same = todo & (cycle_distance(cyc, cdir, cyc[i], cdir[i]) <= MATCH_TOL)
            labels[rows[same]] = len(self.entries) - 1
            todo &= ~same
        for e in np.unique(labels[rows]):
            ent = self.entries[e]
            sel = rows[labels[rows] == e]
            conv[sel] = _cycle_convergence(tails, sel, ent.cycle, ent.cycle_dir)

    # quasi-periodic / chaotic: overlapping cells of the circle grid
    def _nonperiodic(self, tails, starts, rows, kind, labels, conv):
        if not len(rows):
            return
        tail = tails.tail
        mask = cells(tails.phi[rows, tail], tails.direction[rows, tail])
        todo = np.ones(len(rows), bool)
        for e, ent in enumerate(self.entries):
            if ent.kind == kind:
                self._absorb(mask, todo, ent, e, rows, labels)
        while todo.any():                    # each pass makes one entry: at most len(rows)
            i = int(np.argmax(todo))
            r = rows[i]
            self.entries.append(_Entry(
                kind=kind, period=0, key=0, cycle=tails.phi[r, tail].copy(),
                cycle_dir=tails.direction[r, tail].copy(), cycle_x=tails.x[r, tail].copy(),
                cells=mask[i].copy(), exponent=float(tails.exponent[r]), forcing_periods=0,
                start=tuple(float(s) for s in starts[r])))
            self._absorb(mask, todo, self.entries[-1], len(self.entries) - 1, rows, labels)
        for e in np.unique(labels[rows]):
            sel = rows[labels[rows] == e]
            inside = widen(self.entries[e].cells[None])[0][_cell_index(tails.phi[sel],
                                                                       tails.direction[sel])]
            conv[sel] = _settled(inside)

    @staticmethod
    def _absorb(mask, todo, ent, e, rows, labels):
        """Give entry e the tails (todo) on it, growing its cells, until none joins (each
        pass takes at least one tail, so at most len(rows) passes)."""
        while todo.any():
            same = todo & (overlap(mask, ent.cells) >= OVERLAP)
            if not same.any():
                return
            labels[rows[same]] = e
            ent.cells |= mask[same].any(axis=0)
            todo &= ~same

    # permanent slip (per direction) and permanent stick
    def _steady(self, tails, starts, rows, kind, labels, conv):
        keys = tails.mode[rows] if kind == "permanent slip" else np.zeros(len(rows), np.int8)
        for key in np.unique(keys):
            sel = rows[keys == key]
            e = next((j for j, ent in enumerate(self.entries)
                      if ent.kind == kind and ent.key == key), None)
            if e is None:
                self.entries.append(_Entry(
                    kind=kind, period=0, key=int(key), cycle=np.empty(0),
                    cycle_dir=np.empty(0, np.int8), cycle_x=np.empty(0), cells=None,
                    exponent=np.nan, forcing_periods=0,
                    start=tuple(float(s) for s in starts[sel[0]])))
                e = len(self.entries) - 1
            labels[sel] = e
            conv[sel] = tails.count[sel]

    # slip-only motion with reversals: its stroboscopic orbit
    def _reversing(self, tails, starts, rows, labels, conv):
        """Rows stopped after MAX_BETWEEN reversals without a stick: each ends at a
        reversal (phase, x); it is on an entry when that is within MATCH_TOL of one of the
        entry's reversals, else its stroboscopic orbit (:func:`slip_only_orbit`) makes a new
        entry, or the row stays unresolved when there is none."""
        phase = np.mod(tails.final[rows, 1] * self.osc.omega, _TWO_PI)
        x = tails.final[rows, 2]
        todo = np.ones(len(rows), bool)
        for e, ent in enumerate(self.entries):
            if ent.kind == "permanent slip" and ent.key == REVERSING and todo.any():
                same = todo & _on_reversals(phase, x, ent)
                labels[rows[same]] = e
                todo &= ~same
        while todo.any():                    # each pass settles row i: at most len(rows)
            i = int(np.argmax(todo))
            todo[i] = False
            ent = self._slip_only_entry(phase[i], x[i], tails.mode[rows[i]],
                                        starts[rows[i]])
            if ent is None:
                continue                     # no stable slip-only orbit: unresolved
            self.entries.append(ent)
            same = todo & _on_reversals(phase, x, ent)
            same[i] = True
            labels[rows[same]] = len(self.entries) - 1
            todo &= ~same
        found = rows[labels[rows] >= 0]
        conv[found] = tails.count[found]

    def _slip_only_entry(self, phase, x, direction, start):
        """The entry of the stable slip-only orbit through the reversal (phase, x), from its
        reversal of smallest phase (so it does not depend on which start found it); None
        if there is none."""
        orb = slip_only_orbit(self.osc, phase, x, direction)
        if orb is None:
            return None
        rev_phase, rev_x, rev_dir = _reversals(orb)
        j = int(np.argmin(rev_phase))
        orb = slip_only_orbit(self.osc, rev_phase[j], rev_x[j], rev_dir[j],
                              periods=(orb.periods,)) or orb
        rev_phase, rev_x, rev_dir = _reversals(orb)
        order = np.argsort(rev_phase)
        return _Entry(kind="permanent slip", period=0, key=REVERSING, cycle=rev_phase[order],
                      cycle_dir=rev_dir[order], cycle_x=rev_x[order], cells=None,
                      exponent=float(np.log(np.max(np.abs(orb.multipliers))) / orb.periods),
                      forcing_periods=orb.periods, start=tuple(float(s) for s in start),
                      signature=tuple(orb.signature))

    def finish(self, n_starts: int):
        """(attractors sorted canonically, their unresolved share, renumbering): new[l] is
        the final label of provisional label l, new[-1] = -1 (unresolved stays -1)."""
        order = sorted(range(len(self.entries)), key=lambda e: self._sort_key(self.entries[e]))
        new = np.empty(len(self.entries) + 1, np.int32)
        new[-1] = -1
        new[order] = np.arange(len(order))
        out = tuple(self._attractor(self.entries[e], lab, n_starts)
                    for lab, e in enumerate(order))
        unresolved = (n_starts - sum(e.count for e in self.entries)) / n_starts
        return out, unresolved, new

    @staticmethod
    def _sort_key(ent):
        low = float(ent.cycle.min()) if len(ent.cycle) else 0.0
        return (KINDS.index(ent.kind), ent.period, low, ent.key)

    def _attractor(self, ent, label, n_starts) -> Attractor:
        orbit, x, dirs = ent.cycle, ent.cycle_x, ent.cycle_dir
        if ent.kind == "periodic":
            j = int(np.argmin(orbit))
            orbit, x, dirs = (np.roll(a, -j) for a in (orbit, x, dirs))
            signature = self._segments(orbit[0], x[0], ent.forcing_periods)
        elif ent.kind == "permanent slip":
            signature = ent.signature or (_SEGMENT[ent.key],)
        elif ent.kind == "permanent stick":
            signature = ("stick",)
        else:
            signature = tuple(_SEGMENT[int(d)] for d in np.unique(dirs))
        return Attractor(kind=ent.kind, period=ent.period, signature=signature, orbit=orbit,
                         x=x, direction=dirs.astype(np.int8), share=ent.count / n_starts,
                         exponent=ent.exponent, forcing_periods=ent.forcing_periods,
                         start=ent.start, label=label)

    def _segments(self, phi, x, forcing_periods) -> tuple:
        """Motions over one cycle from the breakaway (phi, x): the mode after each event of
        an exact simulation of that cycle (slip+, stick, slip-, ...)."""
        t0 = phi / self.osc.omega
        traj = simulate(self.osc, t0 + (forcing_periods - 1e-6) * self.osc.period, x0=x,
                        v0=None, t0=t0)
        return tuple(_SEGMENT[int(m)] for m in traj.events.mode)


def slip_only_orbit(osc, phase, x, direction, periods=None):
    """The stable periodic orbit that never sticks through the reversal at (phase, x) (x'
    = x_v there, slip direction after it +-1), as a fixed point of the stroboscopic map
    P^k (analysis.orbits.strobe: find_strobe_orbit) for the first k of ``periods``
    (default 1 .. SLIP_ONLY_PERIODS) where Newton converges to an orbit with a reversal and
    no stick, all of whose Floquet multipliers lie inside the unit circle; None if there
    is none."""
    from .orbits.strobe import find_strobe_orbit     # here: no import cycle, light import
    # Newton starts just past the reversal, on its side of the belt speed: exactly at x_v
    # the start would be stuck, and released by the force there, which at a reversal may
    # point either way to rounding
    v = osc.xv + direction * 1e-9 * max(1.0, abs(osc.xv))
    for k in periods or range(1, SLIP_ONLY_PERIODS + 1):
        try:
            orb = find_strobe_orbit(osc, x, v, phase, periods=k)
        except ValueError:
            continue
        if orb.stable and "stick" not in orb.signature and len(orb.reversal_x):
            return orb
    return None


def _reversals(orb):
    """(phase, x, slip direction after) of each reversal of a stroboscopic orbit's cycle."""
    kinds, _k, r, x, modes = orb.motion[1]
    at = kinds == REVERSAL
    return (np.mod(r[at] * orb.osc.omega, _TWO_PI), x[at].astype(float),
            np.sign(modes[at]).astype(np.int8))


def _on_reversals(phase, x, ent) -> np.ndarray:
    """Rows whose reversal (phase, x) lies within MATCH_TOL (phase on the circle, and x) of
    one of the entry's reversals."""
    d = np.maximum(circle_distance(phase[:, None] - ent.cycle[None]),
                   np.abs(x[:, None] - ent.cycle_x[None]))
    return (d <= MATCH_TOL).any(axis=1)


def _cell_index(phi, direction):
    """Cell of each breakaway: its arc of the circle, offset by GRID_CELLS for slip +."""
    c = np.minimum((np.nan_to_num(phi) / _TWO_PI * GRID_CELLS).astype(np.int64),
                   GRID_CELLS - 1)
    return c + GRID_CELLS * (direction > 0)


def _settled(inside: np.ndarray) -> np.ndarray:
    """Per row, the index after the last False (0 if all True): when it settled."""
    L = inside.shape[1]
    outside = ~inside
    last = L - 1 - np.argmax(outside[:, ::-1], axis=1)
    return np.where(outside.any(axis=1), last + 1, 0)


def _cycle_convergence(tails, rows, cycle, cycle_dir) -> np.ndarray:
    """Breakaways before each orbit (these rows of the tails) stays within MATCH_TOL of the
    cycle (the nearest cycle points, same slip direction)."""
    order = np.argsort(cycle)
    place = np.empty(len(cycle), np.int64)
    place[order] = np.arange(len(cycle))
    before = np.empty(len(cycle), np.int64)      # sorted place of the time predecessor
    before[place] = place[(np.arange(len(cycle)) - 1) % len(cycle)]
    out = np.empty(len(rows), np.int64)
    settled_on_cycle(tails.phi, tails.direction, rows, cycle[order].astype(float),
                      cycle_dir[order].astype(float), before, MATCH_TOL, out)
    return out


# -- the catalogue ---------------------------------------------------------------------------
class Labels:
    """Provisional labels and convergence times of m starts, in memory (8 bytes a start)."""

    def __init__(self, m: int):
        self.labels = np.empty(m, np.int32)
        self.convergence = np.empty(m, np.int32)

    def write(self, lo, hi, labels, conv):
        self.labels[lo:hi], self.convergence[lo:hi] = labels, conv

    def relabel(self, new):
        self.labels = new[self.labels]

    def resume(self, batches, per_batch):
        return 0, None           # in memory: nothing to resume

    def done(self, k, entries):
        pass


def collect(osc, starts_of, m, n, transient, max_period, progress, what, sink):
    """Run m starts in canonical order, in kernel batches; returns the collector.

    starts_of(lo, hi) gives the starts lo..hi-1 as a (hi - lo, 3) array of (x0, v0, t0), so
    that only two batches of starts and orbits are held at a time; sink.write(lo, hi,
    labels, convergence) takes each batch's provisional labels (:class:`Labels`, or a store
    on disk), and sink.done(k, entries) is told when batch k is complete, with the
    attractors collected so far; sink.resume(batches, per_batch) gives (the first batch to
    compute, the entries collected before it, or None): a store resumed after an
    interruption skips its finished batches.  The kernel computes batch k + 1 in a thread
    while batch k is matched; batches are matched in order, so the result does not depend
    on the timing, nor on where a run was interrupted and resumed.
    """
    runner = _Runner(osc, n, transient, max_period)
    col = _Collector(osc)
    bounds = [(lo, min(lo + runner.per_batch, m)) for lo in range(0, m, runner.per_batch)]
    first, entries = sink.resume(len(bounds), runner.per_batch)
    col.entries = list(entries or [])

    def launch(k):
        pts = starts_of(*bounds[k])
        run = runner.start(engine_states(osc, *pts.T), k % 2)
        return pool.submit(runner.compute, run), pts

    bar = progress_bar(progress, m, runner.length, what)
    pool = ThreadPoolExecutor(max_workers=1)
    try:
        pending = launch(first) if first < len(bounds) else None
        for k in range(first, len(bounds)):
            lo, hi = bounds[k]
            fut, pts = pending
            run = fut.result()
            if k + 1 < len(bounds):
                pending = launch(k + 1)
            sink.write(lo, hi, *col.assign(runner.tails(run), pts))
            sink.done(k, col.entries)
            bar.update(hi - lo)
    finally:
        pool.shutdown(wait=True)
        bar.close()
    return col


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
    Catalogue: the attractors sorted canonically (module docstring), each with kind,
    period, signature, orbit, share, exponent; the label and convergence time per start.
    """
    osc = R.check_oscillator(osc)
    n, transient, max_period = check_run(n, transient, max_period)
    check_size(start_count(starts), n, transient)
    pts = check_starts(osc, starts, seed)
    order = canonical_order(pts)
    sorted_pts = pts[order]
    sink = Labels(len(pts))
    col = collect(osc, lambda lo, hi: sorted_pts[lo:hi], len(pts), n, transient, max_period,
                  progress, "attractors", sink)
    atts, unresolved, new = col.finish(len(pts))
    labels = np.empty(len(pts), np.int32)
    conv = np.empty(len(pts), np.int32)
    labels[order], conv[order] = new[sink.labels], sink.convergence
    return Catalogue(attractors=atts, labels=labels, convergence=conv, starts=pts,
                     unresolved=unresolved, settings=settings(osc, n, transient, max_period))


def count_attractors(oscs, orb, k: int, n: int, max_period: int = MAX_PERIOD):
    """Multistability of many parameter points: (n_attractors, largest_basin) per point.

    orb : BatchOrbits of len(oscs) * k rows, point after point, each point's k starts in a
    row (a sweep's kernel call with keep >= 2 max_period + 1: the tails are its kept points,
    the exponent over its n iterates);  oscs : the point's oscillators.  Per point its k
    tails are identified as :func:`attractors` does (module docstring; starts in the order
    given): n_attractors distinct attractors, the largest holding the share largest_basin
    of the k starts (unresolved tails count in neither; 0 attractors: share 0).
    """
    tails = tails_of(orb, orb, n, max_period)
    count = np.zeros(len(oscs), np.int16)
    largest = np.zeros(len(oscs))
    starts = np.zeros((k, 3))         # identification does not look at the starts
    for p, osc in enumerate(oscs):
        col = _Collector(osc)
        col.assign(tails.rows(slice(p * k, (p + 1) * k)), starts)
        count[p] = len(col.entries)
        largest[p] = max((e.count for e in col.entries), default=0) / k
    return count, largest


def start_count(starts) -> int:
    """How many starts ``starts`` asks for (k, or the rows of an array), without making
    them; 0 where it is neither (check_starts then refuses it)."""
    if isinstance(starts, (int, np.integer)) and not isinstance(starts, bool):
        return int(starts)
    try:
        return int(np.shape(starts)[0])
    except (TypeError, ValueError, IndexError):
        return 0


def check_size(m: int, n: int, transient: int, option: str = "starts",
               per_start: int = BYTES_PER_START, hint: str = "") -> None:
    """Refuse up front m starts of n + transient breakaways each beyond the size limits
    (core._runner.check_size): work m (n + transient) breakaways, memory per_start bytes a
    start and the two kernel batches; hint: added to a refusal for memory."""
    R.check_size(option, m * per_start + 2 * BATCH_BYTES, m * (n + transient), hint)


def check_run(n, transient, max_period) -> tuple[int, int, int]:
    """n >= 3 (a period-1 return needs 3 points), transient >= 0, n + transient <=
    MAX_LENGTH (every breakaway of a start is kept: 40 bytes each), max_period >= 1."""
    n = R.check_count("n", n, lo=3, hi=MAX_LENGTH)
    transient = R.check_count("transient", transient, lo=0)
    if n + transient > MAX_LENGTH:
        raise ValueError(f"n + transient must be <= {MAX_LENGTH} (every breakaway of a start "
                         f"is kept); got n={n}, transient={transient}")
    return n, transient, R.check_count("max_period", max_period)


def settings(osc, n, transient, max_period) -> dict:
    """How a catalogue was made, JSON-serialisable."""
    params = {k: (list(v) if isinstance(v, tuple) else v) for k, v in osc.params().items()}
    return {"n": n, "transient": transient, "max_period": max_period,
            "period_tol": PERIOD_TOL, "exponent_tol": EXPONENT_TOL, "match_tol": MATCH_TOL,
            "grid_cells": GRID_CELLS, "overlap": OVERLAP, "oscillator": params}


class _NoBar:
    def update(self, k):
        pass

    def close(self):
        pass


def progress_bar(progress, total, per_start, what):
    """A tqdm bar over starts (default: stderr is a terminal and > 2e6 breakaways)."""
    if progress is None:
        progress = sys.stderr.isatty() and total * per_start > 2_000_000
    if not progress:
        return _NoBar()
    from tqdm.auto import tqdm
    return tqdm(total=total, unit="start", desc=what, leave=False)
