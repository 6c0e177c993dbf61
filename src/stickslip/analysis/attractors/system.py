"""Attractors and basins of an n-DOF System (issue 22): the stroboscopic map's tails.

``SystemAttractorMapper`` has the interface of :class:`.AttractorMapper` (``mapper(u0)
-> label``, ``map(starts) -> (labels, convergence)``, ``extract_attractors()``), for
starts u0 = (q0, v0) of a System at t0: each start runs ``transient`` forcing periods and
a tail of ``n`` (``system_bifurcation``'s strobe points, the exact Jacobians' spectrum from
the same run); the tail's period (``state_period``), largest exponent and kind of motion
(``classify.classify_motion``) identify its attractor.  Matching: a periodic tail is an
attractor already found where one of its cycle states is within SAME (relative, max norm)
of one of that attractor's; a chaotic or quasi-periodic tail joins one of its kind whose
box of tail states overlaps its own (the box grows); an unresolved tail is -1.
(The Oscillator's mapper works on the breakaways of H, phases and cells of the circle:
none of that has an n-DOF meaning, so the System's identification lives here.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...core import _runner as R
from ...core.model import _real
from ...core.periods import MAX_PERIOD
from ...core.simulate_system import _start
from ...core.system import System
from ..classify import classify_motion
from ..orbits.system_orbit import check_forcing
from ..paths import parse_path
from ..system_bifurcation import _one, state_period
from ..system_parameters import describe_system
from .sink import Labels, progress_bar

__all__ = ["SystemAttractorMapper", "SystemAttractor", "SystemCatalogue", "system_attractors",
           "system_basins", "start_plane", "random_system_starts"]

SAME = 1e-6          # two cycle states closer than this (relative) are one attractor
BATCH = 16           # starts per batch of a basin grid (a store's unit of work)


@dataclass
class SystemAttractor:
    """One attractor of a System: label (in the order found), kind of motion, period (in
    forcing periods; 0 if not periodic), states (its cycle states, (period, 2n); the box
    corners (2, 2n) of its tail states if not periodic), exponent (largest, per unit
    time), starts (how many starts reached it)."""
    label: int
    kind: str
    period: int
    states: np.ndarray = field(repr=False)
    exponent: float
    starts: int = 0

    def record(self) -> dict:
        """As JSON values, exactly (floats as hex: a store's resumption point)."""
        return {"label": self.label, "kind": self.kind, "period": self.period,
                "states": [[float(x).hex() for x in row] for row in self.states],
                "exponent": float(self.exponent).hex(), "starts": self.starts}

    @classmethod
    def from_record(cls, r: dict) -> "SystemAttractor":
        states = np.array([[float.fromhex(x) for x in row] for row in r["states"]])
        return cls(int(r["label"]), str(r["kind"]), int(r["period"]), states,
                   float.fromhex(r["exponent"]), int(r["starts"]))


class SystemAttractorMapper:
    """Start states (q0, v0) of a System at t0 -> attractor labels (module doc)."""

    def __init__(self, system: System, n: int = 100, transient: int = 200, t0: float = 0.0,
                 max_period: int = MAX_PERIOD):
        self.system = system
        check_forcing(system)
        self.n = R.check_count("n", n, lo=3)
        self.transient = R.check_count("transient", transient, lo=0)
        self.max_period = R.check_count("max_period", max_period, lo=1)
        self.t0 = _real("t0", t0)
        self.entries: list[SystemAttractor] = []

    def __len__(self) -> int:
        return len(self.entries)

    def __call__(self, u0) -> int:
        return int(self.map([u0])[0][0])

    def map(self, starts) -> tuple[np.ndarray, np.ndarray]:
        """(labels, convergence) of the starts, each a pair (q0, v0), in the order given;
        convergence: the forcing periods before the tail's state is on its cycle (-1 where
        not periodic or unresolved)."""
        labels, conv = np.empty(len(starts), np.int32), np.empty(len(starts), np.int32)
        for i, (q0, v0) in enumerate(starts):
            labels[i], conv[i] = self._one(q0, v0)
        return labels, conv

    def map_batches(self, starts, sink, progress=None, what: str = "basins") -> None:
        """Map the starts (q0, v0) in batches of BATCH, in order, into the sink's protocol
        (``AttractorMapper.map_batches``): sink.resume(batches, BATCH) gives the first
        batch to compute and the :meth:`records` before it (a resumed store), each batch's
        labels go to sink.write(lo, hi, labels, convergence), then sink.done(k, self).  A
        start's label depends only on it and the attractors found before it, so a resumed
        run's labels are those of an uninterrupted one."""
        m = len(starts)
        bounds = [(lo, min(lo + BATCH, m)) for lo in range(0, m, BATCH)]
        first, records = sink.resume(len(bounds), BATCH)
        if records is not None:
            self.entries = [SystemAttractor.from_record(r) for r in records]
        bar = progress_bar(progress, m, self.transient + self.n, what)
        try:
            for k in range(first, len(bounds)):
                lo, hi = bounds[k]
                sink.write(lo, hi, *self.map(starts[lo:hi]))
                sink.done(k, self)
                bar.update(hi - lo)
        finally:
            bar.close()

    def records(self) -> list[dict]:
        """The attractors so far as JSON values, exactly (SystemAttractor.record)."""
        return [e.record() for e in self.entries]

    def _one(self, q0, v0) -> tuple[int, int]:
        got = _one(self.system, (q0, v0, self.t0), self.transient, self.n, self.n, self.n,
                   "strobe", 0)
        tail = np.concatenate([got["q"], got["v"]], axis=1)
        if len(tail) < self.n:
            return -1, -1
        p = state_period(tail, max_period=self.max_period)
        exps, err = got["lyap"] if got["lyap"] is not None else (np.full(1, math.nan),) * 2
        T = got["span"] / max(got["count"] - 1, 1)
        kind = classify_motion([p], [exps[0] * T], [err[0] * T], [got["reason"] or None],
                               tail=self.n, max_period=self.max_period)[0]
        if kind == "unresolved" or (kind == "periodic" and p == 0):
            # "periodic" without a period is a tail still contracting (A < 0, its cycle not
            # yet repeating): no states to match a cycle by, so unresolved, as the
            # Oscillator's catalogue has it; boxes of such tails overlap and would merge
            # distinct attractors into one
            return -1, -1
        ent = self._match(kind, p, tail)
        if ent is None:
            states = tail[-p:] if p else np.array([tail.min(axis=0), tail.max(axis=0)])
            ent = SystemAttractor(len(self.entries), str(kind), int(p), states,
                                  float(exps[0]))
            self.entries.append(ent)
        ent.starts += 1
        return ent.label, (self.transient + _settled(tail, ent.states) if p else -1)

    def _match(self, kind, p, tail):
        scale = SAME * (1.0 + np.abs(tail).max())
        for ent in self.entries:
            if ent.kind != kind or ent.period != p:
                continue
            if p:
                if np.abs(ent.states[None, :, :] - tail[-p:, None, :]).max(axis=2).min() \
                        < scale:
                    return ent
            else:
                lo, hi = tail.min(axis=0), tail.max(axis=0)
                if np.all(lo <= ent.states[1]) and np.all(ent.states[0] <= hi):
                    ent.states = np.array([np.minimum(lo, ent.states[0]),
                                           np.maximum(hi, ent.states[1])])
                    return ent
        return None

    def extract_attractors(self) -> dict[int, SystemAttractor]:
        return {e.label: e for e in self.entries}


def _settled(tail, cycle) -> int:
    """The first tail index from which every state is on the cycle (within SAME)."""
    scale = SAME * (1.0 + np.abs(tail).max())
    on = np.abs(tail[:, None, :] - cycle[None]).max(axis=2).min(axis=1) < scale
    off = np.flatnonzero(~on)
    return int(off[-1] + 1) if off.size else 0


def _starts(system, starts) -> list:
    """The (q0, v0) pairs of an (m, 2n) array, or of a sequence of pairs, checked."""
    n = system.n
    arr = np.asarray(starts, dtype=float) if not isinstance(starts, list) or \
        (starts and not isinstance(starts[0], tuple)) else None
    if arr is not None and arr.ndim == 2 and arr.shape[1] == 2 * n:
        pairs = [(row[:n], row[n:]) for row in arr]
    elif isinstance(starts, (list, tuple)) and starts and all(
            isinstance(s, tuple) and len(s) == 2 for s in starts):
        pairs = list(starts)
    else:
        raise ValueError(f"starts must be an (m, {2 * n}) array of (q0, v0) rows or a list "
                         f"of (q0, v0) pairs")
    for i, (q, v) in enumerate(pairs):
        try:
            _start(system, q, v)
        except ValueError as e:
            raise ValueError(f"starts[{i}]: {e}") from None
    return pairs


@dataclass(frozen=True)
class SystemCatalogue:
    """What :func:`system_attractors` found: attractors (SystemAttractor, in the order
    found), labels and convergence per start, and the starts ((q0, v0) pairs)."""
    attractors: list
    labels: np.ndarray
    convergence: np.ndarray
    starts: list = field(repr=False)

    def __len__(self) -> int:
        return len(self.attractors)


def random_system_starts(system, k: int, seed: int = 0) -> list:
    """k seeded random starts (q0, v0): q0 uniform in [-X, X]^n, X = (max static + sum of
    the forcing amplitudes) / (the least eigenvalue of K), a bound on where every contact
    can be stuck; v0 the least-norm velocity on the belts plus a uniform [-V, V]^n, V = X
    times the largest natural frequency; the first ceil(k/2) have v0 on the belts."""
    k = R.check_count("starts", k)
    rng = np.random.default_rng(R.check_count("seed", seed, lo=0, hi=2**63 - 1))
    k_eigs = np.linalg.eigvalsh(system.K)
    w_max = math.sqrt(np.max(np.linalg.eigvals(np.linalg.solve(system.M, system.K)).real))
    X = (system.static.max() + sum(abs(h.amplitude) for h in system.forcing)) / k_eigs.min()
    _, belt_v = _start(system, None, None)
    out = []
    for i in range(k):
        q = rng.uniform(-X, X, system.n)
        dv = rng.uniform(-X * w_max, X * w_max, system.n)
        out.append((q, belt_v.copy() if i < (k + 1) // 2 else belt_v + dv))
    return out


def system_attractors(system, starts=16, n=100, transient=200, max_period=MAX_PERIOD,
                      t0=0.0, seed=0) -> SystemCatalogue:
    """The attractors of the stroboscopic map reached from the starts (k: that many
    ``random_system_starts``; or an (m, 2n) array / list of (q0, v0) pairs)."""
    mapper = SystemAttractorMapper(system, n, transient, t0, max_period)
    pairs = (random_system_starts(system, starts, seed)
             if isinstance(starts, (int, np.integer)) and not isinstance(starts, bool)
             else _starts(system, starts))
    labels, conv = mapper.map(pairs)
    return SystemCatalogue(list(mapper.entries), labels, conv, pairs)


def _base_start(system, base):
    """(q0, v0) of base = None (q0 = 0, every contact stuck on its belt) or a pair (q0, v0),
    each None (its default) or a vector of n entries; an error names base."""
    if base is None:
        return _start(system, None, None)
    if not (isinstance(base, (tuple, list)) and len(base) == 2):
        raise ValueError(f"base must be a pair (q0, v0) of start vectors, each None or "
                         f"{system.n} entries; got {base!r}")
    try:
        return _start(system, *base)
    except ValueError as e:
        raise ValueError(f"base = (q0, v0): {e}") from None


def start_plane(system, plane, a, b, base=None):
    """The starts over a plane of start coordinates: plane = two paths "q0[i]" / "v0[i]"
    (the ``paths`` grammar), a and b their strictly increasing values, base = (q0, v0)
    the fixed coordinates (default: q0 = 0, every contact stuck on its belt).  Returns
    the list of (q0, v0) pairs in row-major order (len(a), len(b))."""
    if not (isinstance(plane, (tuple, list)) and len(plane) == 2):
        raise ValueError(f"plane must be two start coordinates such as ('q0[0]', 'v0[1]');"
                         f" got {plane!r}")
    where = []
    for name in plane:
        steps = parse_path(name)
        if not (steps and len(steps) == 1 and steps[0].name in ("q0", "v0")
                and len(steps[0].index) == 1 and steps[0].index[0] < system.n):
            raise ValueError(f"plane: {name!r} must be 'q0[i]' or 'v0[i]' with i in "
                             f"[0, {system.n - 1}]")
        where.append((steps[0].name, steps[0].index[0]))
    if where[0] == where[1]:
        raise ValueError(f"plane: the two coordinates must differ; got {plane!r}")
    axes = []
    for name, vals in zip(plane, (a, b)):
        arr = np.asarray(vals, dtype=float)
        if arr.ndim != 1 or arr.size < 2 or not np.all(np.isfinite(arr)) \
                or np.any(np.diff(arr) <= 0):
            raise ValueError(f"the values of {name} must be a strictly increasing 1-D "
                             f"array of at least 2 finite numbers")
        axes.append(arr)
    q0, v0 = _base_start(system, base)
    pairs = []
    for x in axes[0]:
        for y in axes[1]:
            q, v = q0.copy(), v0.copy()
            for (name, i), val in zip(where, (x, y)):
                (q if name == "q0" else v)[i] = val
            pairs.append((q, v))
    return axes, pairs


def system_basins(system, plane, a, b, base=None, n=100, transient=200,
                  max_period=MAX_PERIOD, t0=0.0, box=None, sink_of=None, progress=None):
    """Basins of the stroboscopic map's attractors over a plane of starts (``start_plane``):
    an xarray Dataset on the two axes with ``attractor`` (label, -1 unresolved) and
    ``convergence``; attrs: the catalogue (kind, period, exponent, starts per attractor)
    and the basin entropy (``fractality.basin_entropy``, where the grid holds a box).
    sink_of(dims, axes, spec) : the sink of the labels (a resumable store: ``basins``'s
    store=), None: in memory; spec holds every setting that makes the labels.  progress :
    a progress bar over the starts (``sink.progress_bar``)."""
    import json

    import xarray as xr
    from ..fractality import DAZA_BOX, basin_entropy
    axes, pairs = start_plane(system, plane, a, b, base)
    mapper = SystemAttractorMapper(system, n, transient, t0, max_period)
    shape = (len(axes[0]), len(axes[1]))
    dims = tuple(name.replace("[", "_").replace("]", "") for name in plane)
    q0, v0 = _base_start(system, base)
    spec = {"system": describe_system(system), "plane": list(plane), "q0": q0.tolist(),
            "v0": v0.tolist(), "n": mapper.n, "transient": mapper.transient,
            "max_period": mapper.max_period, "t0": mapper.t0}
    sink = Labels(len(pairs)) if sink_of is None else sink_of(dims, axes, spec)
    mapper.map_batches(pairs, sink, progress)
    sink.relabel(np.append(np.arange(len(mapper.entries), dtype=np.int32), -1))
    found = mapper.entries
    labels, conv = ((sink.labels, sink.convergence) if sink_of is None else
                    (np.asarray(sink.grid[...]).ravel(),
                     np.asarray(sink.arrays["convergence"][...]).ravel()))
    attrs = {"plane": list(plane), "t0": float(t0), "n": n, "transient": transient,
             "catalogue": json.dumps([dict(label=e.label, kind=e.kind, period=e.period,
                                           exponent=e.exponent, starts=e.starts)
                                      for e in found]),
             "unresolved": int(np.sum(labels < 0))}
    box = DAZA_BOX if box is None else box
    if min(shape) >= box:
        attrs["basin_entropy"], attrs["boundary_basin_entropy"], _, _ = basin_entropy(
            labels.reshape(shape), box)
    return xr.Dataset({"attractor": (dims, labels.reshape(shape)),
                       "convergence": (dims, conv.reshape(shape))},
                      coords={d: ax for d, ax in zip(dims, axes)}, attrs=attrs)
