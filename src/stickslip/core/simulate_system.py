"""simulate for a System: the n-DOF motion, exact between events, every event located.

The event loop is compiled (``_kernels/ndof_loop.py``, around the event search of
``_kernels/ndof.py``): whole event sequences run without Python.  A mode's decomposition
is built with NumPy/SciPy (``core/_modes.py``) once per stuck set, when the kernel first
meets it (it returns, the mode is written into its table, ``core/_mode_table.py``, and the
loop goes on from the same state, bit for bit); Python then only keeps the records.

At an event (time t, state q, v), the new mode is resolved as Coulomb's law demands:
* a slipping contact that reached belt speed is tried stuck; a stuck contact whose needed
  force reached its static limit is released, slipping in the direction of the net force
  (sigma = -sgn phi);
* then, in the candidate mode, every stuck contact's needed force is re-checked (the mode
  change moves all of them: the worst excess above its static limit is released first) and
  every slipping contact at belt speed whose relative acceleration points back through zero
  is tried stuck; this is repeated until the mode is consistent (a mode seen before ends
  the loop: the last consistent one is kept).
Several contacts may switch at the same time; each change is one event record.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .._kernels.ndof_loop import (F_T, F_USTART, GROW, I_CLOCK, I_NEV, I_NSEG, I_STOP,
                                   NEED_MODE, REL_TOL, ROW_NEEDS_MODE, STOP_EVENTS,
                                   STOP_NONE, STOP_STEPS, final_state, find_slot, run_batch,
                                   run_loop)
from ._mode_table import contact_rows, table_of
from .backend import check_backend, run_ndof_batch_cuda
from ._modes import ModeCache, shared_modes
from ._runner import check_count, sample_times
from .blas import one_blas_thread
from .model import _real
from .solution import _ShortRepr, check_span
from .system import System

__all__ = ["simulate_system", "final_states", "SystemEvents", "SystemTrajectory",
           "SystemFinals"]

MAX_STEPS = 200_000     # safe steps of one segment's search
MAX_SAMPLES = 10_000_000     # samples of q and v a run may return (2 n floats each)
FIRST_RECORDS = 1024    # rows of the event and segment records before the first growth
KINDS = np.array(["slip-stick", "stick-slip", "reversal"], dtype="<U10")  # kernel's codes
STOPS = {STOP_NONE: None, STOP_STEPS: "step limit", STOP_EVENTS: "max_events reached"}


@dataclass(frozen=True, repr=False)
class SystemEvents(_ShortRepr):
    """Switching events in time order (simultaneous ones share their time).

    time; kind: "slip-stick", "stick-slip" or "reversal"; contact: the contact's index;
    q, v: the state at the event, shape (len, n).
    """
    time: np.ndarray
    kind: np.ndarray
    contact: np.ndarray
    q: np.ndarray
    v: np.ndarray

    def __len__(self) -> int:
        return len(self.time)

    def __repr__(self) -> str:
        counts = ", ".join(f"{int(np.sum(self.kind == k))} {k}"
                           for k in ("slip-stick", "stick-slip", "reversal"))
        span = f"; t in [{self.time[0]:.6g}, {self.time[-1]:.6g}]" if len(self) else ""
        return f"SystemEvents({len(self)} events: {counts}{span})"


@dataclass(frozen=True, repr=False)
class SystemTrajectory(_ShortRepr):
    """Result of ``simulate(system, ...)``.

    events : every event in [t0 + transient, t_end];  t, q, v : dense samples every dt
    (q, v of shape (len(t), n));  final : (t, q, v, stuck) where it ended;  stop_reason :
    None, or why it stopped early.  ``tr(t)`` is the exact state at any t in the span,
    shape (2, n) + shape(t): tr(t)[0] the positions, tr(t)[1] the velocities.
    """
    events: SystemEvents
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    final: tuple
    stop_reason: str | None
    start: float = 0.0
    _segments: list = field(default_factory=list, repr=False, compare=False)
    _saltations: list = field(default_factory=list, repr=False, compare=False)

    def tangent_pieces(self, cuts=()):
        """The exact Jacobian of the flow as a product, piece by piece.

        Yields (t_a, t_b, matrix) in time order from ``start`` to ``final``: the saltation
        matrix of each event (t_a = t_b, the event time) and the flow Jacobian of each piece
        of a segment between its start, the times ``cuts`` inside it and its end, so that
        d(q, v)(final) / d(q, v)(start) is the product of all (the last one leftmost).
        A simultaneous switch of several contacts takes the saltation of the one that
        triggered it (the map is not differentiable there).
        """
        segs = self._segments
        ends = [*segs.starts()[1:], self.final[0]]
        cuts = np.sort(np.asarray(cuts, float))
        for k, end in enumerate(ends):
            seg = segs[k]
            if self._saltations[k] is not None and seg.t0 >= self.start:
                k_old, u, row, g1 = self._saltations[k]
                yield seg.t0, seg.t0, saltation(segs[k_old], u, row, g1, seg)
            a = max(seg.t0, self.start)
            inside = cuts[(cuts > a) & (cuts < end)]
            for b in [*inside, end]:
                if b > a:
                    yield a, b, seg.mode.flow_jacobian(b - a)
                    a = b

    def jacobian(self) -> np.ndarray:
        """d(q, v)(final) / d(q, v)(start), exact (2n x 2n)."""
        n = self._segments.system.n
        J = np.eye(2 * n)
        for _, _, m in self.tangent_pieces():
            J = m @ J
        return J

    def __call__(self, t) -> np.ndarray:
        tq = check_span(t, float(self.start), float(self.final[0]))
        return _dense(self._segments, tq)


def saltation(old, u, row, g1, new) -> np.ndarray:
    """S = I + (f+ - f-) grad g^T / g' at the event that ended ``old`` at u (g the
    triggering switching function, row its output row, g' its rate; f = (q', q'') just
    before, from ``old``, and just after, from ``new``)."""
    n = old.mode.Z.shape[0]
    f_old = old.outputs(u)[n:3 * n, 0]
    f_new = new.outputs(0.0)[n:3 * n, 0]
    return np.eye(2 * n) + np.outer(f_new - f_old, row @ old.mode.Gy) / g1


class _Segments:
    """The segments of a run, kept as the kernel's records of their starts (t0, stuck set,
    q0, v0, sigma): a segment's closed form is rebuilt from its start when asked for (the
    same arithmetic, so the same values), so a long run holds O(n) numbers per segment, not
    its output maps."""

    def __init__(self, system, modes, t0, stuck, q0, v0, sigma):
        self.system, self.modes, self._recent = system, modes, {}
        self.t0, self.stuck, self.q0, self.v0, self.sigma = t0, stuck, q0, v0, sigma

    @cached_property
    def rec(self) -> list:
        """(t0, stuck set, q0, v0, sigma) per segment (built once, when first asked for)."""
        return [self._start(k) for k in range(len(self))]

    def _start(self, k):
        return (float(self.t0[k]), tuple(int(c) for c in np.flatnonzero(self.stuck[k])),
                self.q0[k], self.v0[k], self.sigma[k])

    def __len__(self) -> int:
        return len(self.t0)

    def __getitem__(self, k):
        if k not in self._recent:
            if len(self._recent) >= 4:
                self._recent.pop(next(iter(self._recent)))
            t0, stuck, q0, v0, sigma = self._start(k)
            self._recent[k] = self.modes(stuck).segment(self.system, t0, q0, v0, sigma)
        return self._recent[k]

    def starts(self) -> np.ndarray:
        return self.t0


class _Saltations:
    """Per segment, the event that began it as (k_old, u, row, g1) for ``saltation`` (None
    for the first): k_old the segment it ended, at u after that one's start, row the
    triggering switching function's output row, g1 its rate."""

    def __init__(self, segments, k_old, u, index, g1):
        self.segments, self.k_old, self.u, self.index, self.g1 = segments, k_old, u, index, g1

    def __len__(self) -> int:
        return len(self.k_old)

    def __getitem__(self, k):
        k_old = int(self.k_old[k])
        if k_old < 0:
            return None
        _t, stuck, _q, _v, sigma = self.segments._start(k_old)
        rows = switching_rows(self.segments.system, stuck, sigma)[0]
        return k_old, float(self.u[k]), rows[int(self.index[k])].copy(), float(self.g1[k])


def _dense(segments, tq) -> np.ndarray:
    """The state at the times tq from the segments' closed forms."""
    starts = segments.starts()
    n = segments.system.n
    flat = tq.ravel()
    which = np.maximum(np.searchsorted(starts, flat, side="right") - 1, 0)
    out = np.empty((2 * n, flat.size))
    for k in np.unique(which):
        sel = which == k
        out[:, sel] = segments[k].outputs(flat[sel] - segments[k].t0)[:2 * n]
    return out.reshape((2, n) + tq.shape)


def switching_rows(system, stuck: tuple, sigma) -> tuple:
    """rows, consts, labels of the switching functions g = rows . y + consts >= 0 of the
    mode (stuck, sigma), in the kernel's order (``_kernels/ndof_loop.functions``): per
    contact, stuck: mu_c -+ phi_c (labels (c, -1), (c, +1): zero means slip to that side);
    slipping: sigma_c w_c (label (c, 0))."""
    unsigned = contact_rows(system, stuck)
    rows, consts, labels = [], [], []
    for c in range(len(system.contacts)):
        for sgn in ((-1.0, 1.0) if c in stuck else (0.0,)):
            sign = sgn if sgn else sigma[c]
            rows.append(sign * unsigned[c])
            consts.append(system.static[c] if sgn else -sigma[c] * system.belts[c])
            labels.append((c, sgn))
    return np.array(rows), np.array(consts), labels


class _Records:
    """The kernel's record arrays (events and segments), grown on demand.

    Each growth costs a return to Python, a copy and a new call of the kernel (about 20 us
    of argument unboxing): the arrays start at ``size`` rows (np.empty does not touch its
    pages, so an unused tail costs no time) and grow GROWTH-fold."""

    GROWTH = 8

    def __init__(self, n: int, nc: int, size: int):
        self.ev = [np.empty(size), np.empty(size, np.int8), np.empty(size, np.int64),
                   np.empty((size, n)), np.empty((size, n))]
        self.seg = [np.empty(size), np.empty((size, nc), np.int8), np.empty((size, n)),
                    np.empty((size, n)), np.empty((size, nc)), np.empty(size, np.int64),
                    np.empty(size), np.empty(size, np.int64), np.empty(size)]

    def grow(self, limit: int) -> None:
        """GROWTH times the records, at most ``limit`` (which the kernel never exceeds)."""
        size = min(self.GROWTH * len(self.ev[0]), limit)
        assert size > len(self.ev[0]), "the kernel asked for records beyond its bound"
        for lst in (self.ev, self.seg):
            for j, a in enumerate(lst):
                new = np.empty((size,) + a.shape[1:], a.dtype)
                new[:len(a)] = a
                lst[j] = new


def _start_mode(system, v):
    """The contacts at belt speed at the start (tried stuck: 1) and the others' slip
    directions (sigma, 0 where at the belt)."""
    w = system.D @ v - system.belts
    at_belt = np.array([abs(w[c]) <= REL_TOL * (1.0 + abs(system.belts[c]) + np.abs(v).max())
                        for c in range(len(w))], np.int8)
    return at_belt, np.where(at_belt == 1, 0.0, np.sign(w))


def _system_arrays(system) -> tuple:
    """The kernel's arrays of the system: D, belts, static and kinetic levels, harmonics."""
    return (np.ascontiguousarray(system.D), system.belts, system.static, system.kinetic,
            np.array([h.amplitude for h in system.forcing], float),
            np.array([h.frequency for h in system.forcing], float),
            np.array([h.phase for h in system.forcing], float),
            np.array([h.dof for h in system.forcing], np.int64))


def _run(system, t0, t_end, q, v, max_events):
    """The compiled event loop from (t0, q, v) to t_end (or a stop), building the modes it
    meets: (records, counts, final stuck set, stop code, t reached, (q, v) there, modes)."""
    n, nc = system.n, len(system.contacts)
    modes = ModeCache(system, source=shared_modes(system))
    table = table_of(system)
    at_belt, sigma = _start_mode(system, v)
    fst = np.array([t0, 0.0])
    ist = np.zeros(7, np.int64)
    qs, vs, stuck, fresh = q.copy(), v.copy(), at_belt.copy(), np.zeros(nc, np.int8)
    need = np.zeros(nc, np.int8)
    sysa = _system_arrays(system)
    limit = max_events + nc + 2      # events (and segments) a run can record at most
    rec = _Records(n, nc, min(FIRST_RECORDS, limit))
    while True:
        status = run_loop(fst, ist, qs, vs, sigma, stuck, fresh, t_end, max_events,
                          MAX_STEPS, sysa, table.arrays(int(ist[I_CLOCK])), need,
                          tuple(rec.ev), tuple(rec.seg))
        if status == NEED_MODE:
            table.add(need, modes)
        elif status == GROW:
            rec.grow(limit)
        else:
            break
    stop = int(ist[I_STOP])
    t_fin = t_end if stop == STOP_NONE else float(fst[F_T] + fst[F_USTART])
    qf, vf = final_state(fst[F_T], qs, vs, sigma, stuck, t_fin, sysa,
                         table.arrays(int(ist[I_CLOCK])))
    return rec, int(ist[I_NEV]), int(ist[I_NSEG]), stuck, stop, t_fin, (qf, vf), modes


def _state_vector(name: str, value, n: int) -> np.ndarray:
    """``value`` as a finite vector of n entries (a number where n = 1), else a ValueError
    naming ``name`` and what is wrong with it (its shape, or its entries)."""
    want = f"{name} must be a finite vector of {n} entries (one per coordinate)"
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{want}; got {value!r}") from None
    if a.shape == () and n == 1:
        a = a.reshape(1)
    if a.shape != (n,):
        raise ValueError(f"{want}; got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{want}; got {a.tolist()}")
    return a


def _start(system: System, q0, v0):
    n = system.n
    q0 = _state_vector("q0", q0, n) if q0 is not None else np.zeros(n)
    if v0 is None:                     # every contact stuck on its belt (least norm)
        v0 = system.on_belts
    return q0, _state_vector("v0", v0, n)


@one_blas_thread
def simulate_system(system: System, t_end, q0=None, v0=None, t0=0.0, dt=None,
                    max_events: int = 1_000_000, transient=0.0) -> SystemTrajectory:
    """The exact motion of ``system`` from t0 to t_end (see ``stickslip.simulate``).

    q0 : start positions (default 0); v0 : start velocities, default every contact stuck
    on its belt.  A contact at belt speed at the start is stuck unless its needed force
    exceeds its static limit: it is then released at once (a "stick-slip" event at t0).
    """
    t0 = _real("t0", t0)
    t_end = _real("t_end", t_end)
    if t_end < t0:
        raise ValueError(f"t_end must be >= t0; got t_end={t_end!r} < t0={t0!r}")
    transient = _real("transient", transient, 0.0, t_end - t0,
                      rng=f"in [0, t_end - t0] = [0, {t_end - t0:g}] (time)")
    max_events = check_count("max_events", max_events)
    sample_times(dt, t0 + transient, t_end, MAX_SAMPLES)      # refused before the run
    q, v = _start(system, q0, v0)
    rec, n_ev, n_seg, stuck, stop, t_fin, (qf, vf), modes = _run(system, t0, t_end, q, v,
                                                                 max_events)
    segments = _Segments(system, modes, *(a[:n_seg] for a in rec.seg[:5]))
    salt = _Saltations(segments, *(a[:n_seg] for a in rec.seg[5:]))
    ev = [a[:n_ev] for a in rec.ev]
    return _result(system, segments, salt, ev, t0 + transient, t_fin, qf, vf,
                   tuple(int(c) for c in np.flatnonzero(stuck)), STOPS[stop], dt)


def _result(system, segments, salt, ev, t_keep, t_fin, qf, vf, stuck, stop, dt):
    t, kind, contact, q, v = ev
    keep = slice(int(np.searchsorted(t, t_keep)), None)    # t is sorted: views, no copies
    events = SystemEvents(time=t[keep], kind=KINDS[kind[keep]], contact=contact[keep],
                          q=q[keep], v=v[keep])
    ts = sample_times(dt, t_keep, t_fin, MAX_SAMPLES)
    st = _dense(segments, ts) if ts.size else np.empty((2, system.n, 0))
    return SystemTrajectory(events=events, t=ts, q=st[0].T, v=st[1].T,
                            final=(t_fin, qf, vf, stuck), stop_reason=stop, start=t_keep,
                            _segments=segments, _saltations=salt)


@dataclass(frozen=True, repr=False)
class SystemFinals(_ShortRepr):
    """Result of :func:`final_states`: per start (row), the time reached t, the state q, v
    there (rows, n), the events passed, and the stop reason (None, or as for simulate)."""
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    events: np.ndarray
    stop_reason: list


BATCH_CONTACTS = 8      # final_states builds all 2^k modes first: k at most this


@one_blas_thread
def final_states(system, t_end, q0, v0=None, t0=0.0, max_events: int = 1_000_000,
                 backend: str = "cpu") -> SystemFinals:
    """The state at t_end of ``system`` from each of many starts, the runs in parallel
    (``_kernels/ndof_loop.run_batch``): the batch form of ``simulate(system, t_end, q0=q0[i],
    v0=v0[i], t0=t0)``'s ``final`` (the same events and stops; the states agree to
    rounding).  q0 : (rows, n) start positions; v0 : (rows, n) or None (each start stuck on
    the belts).  Every stuck set's mode is built first, so at most BATCH_CONTACTS contacts.
    backend : "cpu" (all cores) or "cuda" (one GPU thread per start, the same kernel source:
    ``core.backend``; no fallback).  A start that meets a mode that could not be built
    (a resonant one) is run again by ``simulate``, which names the mode's error.
    """
    system = as_system(system)
    n, nc = system.n, len(system.contacts)
    if nc > BATCH_CONTACTS:
        raise ValueError(f"system must have at most {BATCH_CONTACTS} contacts for "
                         f"final_states (every stuck set's mode is built first); got {nc}")
    t0 = _real("t0", t0)
    t_end = _real("t_end", t_end)
    if t_end < t0:
        raise ValueError(f"t_end must be >= t0; got t_end={t_end!r} < t0={t0!r}")
    max_events = check_count("max_events", max_events)
    backend = check_backend(backend)
    qs, vs = _starts(system, q0, v0)
    mode0 = [_start_mode(system, v) for v in vs]
    stuck0 = np.array([m[0] for m in mode0], np.int8)
    sig0 = np.array([m[1] for m in mode0])
    table = _all_modes(system)
    rows = len(qs)
    tf, qf, vf = np.empty(rows), np.empty((rows, n)), np.empty((rows, n))
    nev, stop = np.empty(rows, np.int64), np.empty(rows, np.int64)
    run = run_batch if backend == "cpu" else run_ndof_batch_cuda
    run(np.full(rows, t0), qs, vs, sig0, stuck0, t_end, max_events, MAX_STEPS,
        _system_arrays(system), table.arrays(0), tf, qf, vf, nev, stop)
    if np.any(stop < ROW_NEEDS_MODE):       # not an assert: it must hold under python -O
        raise RuntimeError("final_states: a batch row was given too little scratch (a bug)")
    for r in np.flatnonzero(stop == ROW_NEEDS_MODE):   # a mode not built: it raises here
        tr = simulate_system(system, t_end, qs[r], vs[r], t0, max_events=max_events)
        tf[r], qf[r], vf[r] = tr.final[0], tr.final[1], tr.final[2]
        nev[r], stop[r] = len(tr.events), STOP_NONE
    return SystemFinals(t=tf, q=qf, v=vf, events=nev, stop_reason=[STOPS[c] for c in stop])


def _starts(system, q0, v0) -> tuple:
    """final_states' starts, checked: q0 and v0 as (rows, n) arrays."""
    n = system.n
    q0 = np.array(q0, dtype=float)
    if q0.ndim != 2 or q0.shape[1] != n or q0.shape[0] == 0:
        raise ValueError(f"q0 must be an array of shape (rows, {n}) (one start per row); "
                         f"got shape {q0.shape}")
    if v0 is not None and np.shape(v0) != q0.shape:
        raise ValueError(f"v0 must be None or of the shape of q0 {q0.shape}; got shape "
                         f"{np.shape(v0)}")
    starts = [_start(system, q, None if v0 is None else v)
              for q, v in zip(q0, [None] * len(q0) if v0 is None else v0)]
    return np.array([q for q, _ in starts]), np.array([v for _, v in starts])


def _all_modes(system):
    """The system's mode table with every stuck set's mode built (a batch, on the CPU or a
    GPU, cannot return to Python to build one); a mode that cannot be built (resonant) is
    left out: a row that meets it stops with ROW_NEEDS_MODE."""
    nc = len(system.contacts)
    table, modes = table_of(system), ModeCache(system, source=shared_modes(system))
    for mask in range(2 ** nc):
        need = np.array([(mask >> c) & 1 for c in range(nc)], np.int8)
        if find_slot(need, table.stuck, table.nslots) < 0:
            try:
                table.add(need, modes)
            except ValueError:            # a resonant mode: the rows that meet it stop
                pass                      # with ROW_NEEDS_MODE and are rerun by simulate
    return table


def as_system(model) -> System:
    """A System itself, or an Oscillator's ``.system``."""
    if isinstance(model, System):
        return model
    sysm = getattr(model, "system", None)
    if isinstance(sysm, System):
        return sysm
    raise ValueError(f"system must be a stickslip.System or Oscillator; got "
                     f"{type(model).__name__}")

