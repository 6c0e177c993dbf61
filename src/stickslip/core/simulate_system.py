"""simulate for a System: the n-DOF motion, exact between events, every event located.

The event loop is Python for now (one kernel call per segment, the search itself compiled
in ``_kernels/ndof.py``): a mode's decomposition is built with NumPy/SciPy once per stuck
set, and the bookkeeping of several contacts switching at once (re-checking every stuck
contact, trying sticks, releasing the worst excess first) is data-dependent set logic
that is kept readable here; the hot loop (evaluations, bounds, root location) is compiled.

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

import numpy as np

from .._kernels.ndof import FOUND, NO_EVENT, evaluate, first_event
from ._modes import ModeCache
from ._runner import check_count, sample_times
from .model import _real
from .solution import _ShortRepr
from .system import System

__all__ = ["simulate_system", "SystemEvents", "SystemTrajectory"]

MAX_STEPS = 200_000     # safe steps of one segment's search
REL_TOL = 1e-11         # mode resolution: forces and speeds within REL_TOL are at their limit
MAX_SAMPLES = 10_000_000     # samples of q and v a run may return (2 n floats each)
ZERO_TOL = 64 * 2.0 ** -52   # switching functions within this of their scale are at zero
                             # (rounding: a wider net would move a nearby event onto this one)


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
        tq = np.asarray(t, dtype=float)
        lo, hi = self.start, float(self.final[0])
        if tq.size and (not np.all(np.isfinite(tq)) or tq.min() < lo or tq.max() > hi):
            raise ValueError(f"t must be finite and in [{lo!r}, {hi!r}] (the simulated span)"
                             f"; got values in [{tq.min()!r}, {tq.max()!r}]")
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
    """The segments of a run, kept as their start states (t0, stuck set, q0, v0, sigma):
    a segment's closed form is rebuilt from its start when asked for (the same arithmetic,
    so the same values), so a long run holds O(n) numbers per segment, not its output maps."""

    def __init__(self, system, modes):
        self.system, self.modes, self.rec, self._recent = system, modes, [], {}

    def append(self, seg):
        self.rec.append((seg.t0, seg.mode.stuck, seg.q0, seg.v0, seg.sigma))

    def __len__(self) -> int:
        return len(self.rec)

    def __getitem__(self, k):
        if k not in self._recent:
            if len(self._recent) >= 4:
                self._recent.pop(next(iter(self._recent)))
            t0, stuck, q0, v0, sigma = self.rec[k]
            self._recent[k] = self.modes(stuck).segment(self.system, t0, q0, v0, sigma)
        return self._recent[k]

    def starts(self) -> np.ndarray:
        return np.array([r[0] for r in self.rec])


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


class _Run:
    """The event loop's state: the current mode and what was recorded."""

    def __init__(self, system: System):
        self.s = system
        self.modes = ModeCache(system)
        self.ev = []                       # (time, kind, contact, q, v)
        self.segments = _Segments(system, self.modes)
        self.saltations = []               # per segment: its event's (k_old, u, row, g1) or None
        self.last = None                   # the segment resolve() ended on
        self._functions = {}

    # -- one segment's switching functions ----------------------------------------------
    def functions(self, stuck, sigma):
        """The switching functions of the mode (stuck, sigma), cached: (the mode's fixed
        kernel arrays with their rows, consts, labels)."""
        key = (stuck, tuple(sigma))
        if key not in self._functions:
            if len(self._functions) >= self.modes.size:         # bounded, as the modes
                self._functions.pop(next(iter(self._functions)))
            rows, consts, labels = self._functions_of(stuck, sigma)
            self._functions[key] = (self.modes(stuck).switching_rows(self.s, rows), consts,
                                    labels)
        return self._functions[key]

    def _functions_of(self, stuck, sigma):
        """rows, consts, labels of g >= 0: sigma_c w_c (slipping), mu_c -+ phi_c (stuck)."""
        s, n = self.s, self.s.n
        k = len(stuck)
        rows, consts, labels = [], [], []
        for c in range(len(s.contacts)):
            if c in stuck:
                j = stuck.index(c)
                for sgn in (-1.0, 1.0):
                    r = np.zeros(3 * n + k)
                    r[3 * n + j] = sgn
                    rows.append(r)
                    consts.append(s.static[c])
                    labels.append((c, sgn))      # zero: phi = -sgn mu, slip to sgn
            else:
                r = np.zeros(3 * n + k)
                r[n:2 * n] = sigma[c] * s.D[c]
                rows.append(r)
                consts.append(-sigma[c] * s.belts[c])
                labels.append((c, 0.0))
        return np.array(rows), np.array(consts), labels

    def resolve(self, t, q, v, stuck, sigma, stick, release):
        """The consistent mode at (t, q, v) after the contacts ``stick`` reached belt speed
        and ``release`` (pairs contact, slip direction) reached their static limits;
        records the events."""
        s = self.s
        before = (tuple(stuck), tuple(sigma))
        stuck = sorted((set(stuck) | set(stick)) - {c for c, _ in release})
        sigma = np.array(sigma, float)
        for c in stick:
            sigma[c] = 0.0
        for c, d in release:                   # released: slip along the net force
            sigma[c] = d
        seen = set()
        while True:
            seg = self.modes(tuple(stuck)).segment(s, t, q, v, sigma)
            y = seg.outputs(0.0)[:, 0]
            phi, acc = y[3 * s.n:], y[2 * s.n:3 * s.n]
            key = (tuple(stuck), tuple(sigma))
            if key in seen:
                break
            seen.add(key)
            excess = np.abs(phi) - s.static[stuck] if stuck else np.zeros(0)
            tol = REL_TOL * (1.0 + s.static[stuck]) if stuck else np.zeros(0)
            if excess.size and np.max(excess - tol) > 0:
                j = int(np.argmax(excess - tol))
                c = stuck.pop(j)
                sigma[c] = -np.sign(phi[j])
                continue
            w = s.D @ v - s.belts
            back = [c for c in range(len(s.contacts)) if c not in stuck
                    and abs(w[c]) <= REL_TOL * (1.0 + abs(s.belts[c]) + np.abs(v).max())
                    and sigma[c] * (s.D[c] @ acc) < 0]
            if not back:
                break
            stuck = sorted(set(stuck) | set(back))
            for c in back:
                sigma[c] = 0.0
        self._record(t, q, v, before, (tuple(stuck), tuple(sigma)))
        self.last = seg
        return tuple(stuck), sigma

    def _record(self, t, q, v, before, after):
        for c in range(len(self.s.contacts)):
            was, now = c in before[0], c in after[0]
            if was and not now:
                kind = "stick-slip"
            elif now and not was:
                kind = "slip-stick"
            elif not now and before[1][c] != after[1][c]:
                kind = "reversal"
            else:
                continue
            self.ev.append((t, kind, c, q.copy(), v.copy()))


def _values(k, u):
    """Every switching function and its derivative at u (the kernel's own evaluation)."""
    nf = k["p"].size
    g, g1, z = np.empty(nf), np.empty(nf), np.empty(k["c0"].size)
    evaluate(u, k["lam"], k["acoef"], k["p"], k["l"], k["P"], k["w"], k["modal"], k["A"],
             k["L"], k["LA"], k["c0"], z, g, g1)
    return g, g1


def _tangential_starts(at_zero, labels, g1, scale, fresh) -> set:
    """The zeros in ``at_zero`` that are the start of a slip just released, not a stick.
    Where the kinetic level at 0+ equals the static limit, a released contact leaves its
    belt tangentially: w = 0 and w' = 0 at the release, w ~ c u^2 after it.  Such a zero,
    not yet moving back (g' >= -ZERO_TOL scale), would stick the contact again at once and
    release it again, forever at the same instant; it is skipped, as a touch is."""
    return {j for j in at_zero if labels[j][1] == 0.0 and labels[j][0] in fresh
            and g1[j] >= -ZERO_TOL * scale[j]}


def _start(system: System, q0, v0):
    n = system.n
    q0 = np.array(q0, dtype=float) if q0 is not None else np.zeros(n)
    if q0.shape == () and n == 1:
        q0 = q0.reshape(1)
    if q0.shape != (n,) or not np.all(np.isfinite(q0)):
        raise ValueError(f"q0 must be a finite vector of {n} entries (one per coordinate); "
                         f"got shape {q0.shape}")
    if v0 is None:                     # every contact stuck on its belt (least norm)
        v0 = np.linalg.lstsq(system.D, system.belts, rcond=None)[0]
    v0 = np.array(v0, dtype=float)
    if v0.shape == () and n == 1:
        v0 = v0.reshape(1)
    if v0.shape != (n,) or not np.all(np.isfinite(v0)):
        raise ValueError(f"v0 must be a finite vector of {n} entries (one per coordinate); "
                         f"got shape {v0.shape}")
    return q0, v0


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
    run = _Run(system)
    w = system.D @ v - system.belts
    at_belt = [c for c in range(len(system.contacts))
               if abs(w[c]) <= REL_TOL * (1.0 + abs(system.belts[c]) + np.abs(v).max())]
    sigma = np.where(np.isin(np.arange(len(w)), at_belt), 0.0, np.sign(w))
    stuck, sigma = run.resolve(t0, q, v, tuple(at_belt), sigma, (), ())
    run.ev = [e for e in run.ev if e[1] == "stick-slip"]     # a release at t0, as today
    t, stop, u_start, grazes = t0, None, 0.0, 0
    fresh = set(at_belt) - set(stuck)          # contacts whose slip begins with this segment
    seg = ended = None
    while t < t_end:
        if seg is None:
            seg = run.last
            run.segments.append(seg)
            run.saltations.append(ended)
        fixed, consts, labels = run.functions(stuck, sigma)
        rows = fixed["rows"]
        k = seg.switching(fixed, consts)
        status, u, i, _ = first_event(t, u_start, t_end - t, k["lam"], k["acoef"], k["p"],
                                      k["l"], k["P"], k["w"], k["modal"], k["A"], k["L"],
                                      k["LA"], k["LA2n"], k["mu"], k["window"], k["c0"],
                                      MAX_STEPS)
        if status == NO_EVENT:
            t = t_end
            break
        if status != FOUND:
            stop, t = "step limit", seg.t0 + u
            break
        t_ev = seg.t0 + u
        y = seg.outputs(u)[:, 0]
        q, v = y[:system.n], y[system.n:2 * system.n]
        g, g1 = _values(k, u)
        # functions at zero and not moving away from it switch together with i
        at_zero = {j for j in range(len(g)) if g[j] <= ZERO_TOL * k["scale"][j]
                   and g1[j] <= 0.0} | {i}
        at_zero -= _tangential_starts(at_zero, labels, g1, k["scale"], fresh)
        stick = sorted({labels[j][0] for j in at_zero if labels[j][1] == 0.0})
        release = sorted({labels[j] for j in at_zero if labels[j][1] != 0.0})
        n_before = len(run.ev)
        new_stuck, new_sigma = run.resolve(t_ev, q, v, stuck, sigma, stick, release)
        if (new_stuck, tuple(new_sigma)) == (stuck, tuple(sigma)):
            # a touch without a switch (grazing): the same closed form goes on, searched
            # again from just past the touch
            grazes += 1
            if grazes > 60:
                stop, t = "step limit", t_ev
                break
            u_start = u + 2.0 ** grazes * 4e-16 * (1.0 + abs(t_ev))
            continue
        grazes = 0
        ended = (len(run.segments) - 1, u, rows[i].copy(), g1[i])   # not a view: it would
        # keep the whole cached row matrix alive
        fresh = set(stuck) - set(new_stuck)
        stuck, sigma, t, u_start, seg = new_stuck, new_sigma, t_ev, 0.0, None
        if len(run.ev) >= max_events and len(run.ev) > n_before:
            stop = "max_events reached"
            break
    if seg is None:
        run.segments.append(run.last)
        run.saltations.append(ended)
    t_fin = t if stop else t_end
    qf, vf = _dense(run.segments, np.array(t_fin))
    return _result(system, run, t0 + transient, t_fin, qf, vf, stuck, stop, dt)


def _result(system, run, t_keep, t_fin, qf, vf, stuck, stop, dt):
    ev = [e for e in run.ev if e[0] >= t_keep]
    n = system.n
    events = SystemEvents(time=np.array([e[0] for e in ev]),
                          kind=np.array([e[1] for e in ev], dtype="<U10"),
                          contact=np.array([e[2] for e in ev], dtype=np.int64),
                          q=np.array([e[3] for e in ev]).reshape(-1, n),
                          v=np.array([e[4] for e in ev]).reshape(-1, n))
    ts = sample_times(dt, t_keep, t_fin, MAX_SAMPLES)
    st = _dense(run.segments, ts) if ts.size else np.empty((2, n, 0))
    return SystemTrajectory(events=events, t=ts, q=st[0].T, v=st[1].T,
                            final=(t_fin, qf, vf, stuck), stop_reason=stop, start=t_keep,
                            _segments=run.segments, _saltations=run.saltations)


def as_system(model) -> System:
    """A System itself, or an Oscillator's ``.system``."""
    if isinstance(model, System):
        return model
    sysm = getattr(model, "system", None)
    if isinstance(sysm, System):
        return sysm
    raise ValueError(f"system must be a stickslip.System or Oscillator; got "
                     f"{type(model).__name__}")

