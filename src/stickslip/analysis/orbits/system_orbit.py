"""Periodic orbits of an n-DOF friction System: fixed points of the stroboscopic map P^k.

u = (q, v) at the forcing phase of t0 is mapped to the state k forcing periods T later;
a fixed point of P^k is a periodic orbit of the flow whatever its events (sticks, slips,
reversals at any contact).  Newton on P^k(u) - u uses the exact Jacobian DP^k (the modes'
flow Jacobians and the events' saltation matrices, ``SystemTrajectory.jacobian``) and the
same safeguarded iteration as the seed's stroboscopic orbits (``fixed_point``).
Its eigenvalues are the 2n Floquet multipliers.  A stick forgets the velocity along the
stuck contact (its saltation matrix has rank 2n - 1), so an orbit on which any contact
sticks has at least one zero multiplier.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...core._runner import check_count
from ...core.blas import one_blas_thread
from ...core.model import _real
from ...core.simulate_system import _start, simulate_system
from ...core.system import System
from ..spectrum import _period
from .residual import cyclic
from ..system_map import breakaway_map, section_events
from .fixed_point import newton_fixed_point

__all__ = ["SystemOrbit", "NoOrbit", "find_system_orbit", "find_section_orbit",
           "system_orbits", "cycle"]

TOL = 1e-12        # |P^k(u) - u| (max norm) at a solution
MAX_NEWTON = 60    # Newton iterations from a start
MAX_HALVINGS = 30  # step halvings in one Newton iteration
SAME_STATE = 1e-8  # two states closer than this (max norm, relative to 1 + |u|) are one
HARMONIC_TOL = 1e-12   # a frequency within this (relative) of an integer multiple is one
EVENTS_PER_PERIOD = 1000   # more events than this per forcing period: the map fails there
# (sticks and releases piling up, e.g. static = kinetic at a reversal), not a hang


class NoOrbit(ValueError):
    """No period-k orbit from this start: Newton did not converge, or the orbit it reached
    has a smaller period (a ValueError, so callers may treat it as bad input)."""


@dataclass(frozen=True)
class SystemOrbit:
    """A periodic orbit of a System: u = (q, v) at t0 with P^k(u) = u, k = periods minimal.

    states : (k, 2n) the orbit's states at t0 + j T (j = 0 .. k-1);  jacobian : DP^k
    (2n x 2n, exact);  multipliers : its eigenvalues (the Floquet multipliers), largest
    modulus first (0: a direction lost in a stick);  stable : all |.| < 1;  segments : per
    contact, its motion over one cycle from t0 on ("slip+", "slip-", "stick", a "reversal"
    between slips of opposite signs);  residual : |P^k(u) - u| (max norm).
    """
    system: System = field(repr=False)
    t0: float
    periods: int
    q: np.ndarray
    v: np.ndarray
    states: np.ndarray = field(repr=False)
    jacobian: np.ndarray = field(repr=False)
    multipliers: np.ndarray
    stable: bool
    segments: tuple
    residual: float
    section: str = "strobe"
    contact: int | None = None
    period_time: float = math.nan
    times: np.ndarray | None = field(default=None, repr=False)

    def __repr__(self) -> str:
        ms = ", ".join(f"{m:.6g}" for m in self.multipliers)
        segs = "; ".join(" ".join(s) for s in self.segments)
        return (f"SystemOrbit(periods={self.periods}, t0={self.t0:g}, q={self.q}, "
                f"v={self.v}, multipliers=[{ms}], "
                f"{'stable' if self.stable else 'unstable'}, segments='{segs}', "
                f"residual={self.residual:.1e})")


def check_forcing(system: System) -> float:
    """T, the forcing period, where P is a proper stroboscopic map: some forcing, every
    frequency an integer multiple of the first nonzero one; else ValueError."""
    if not any(h.frequency > 0 for h in system.forcing):
        # (the breakaway section needs no forcing: say so, it is the way out)
        raise ValueError("forcing: the stroboscopic map (section='strobe', the default) "
                         "needs harmonic forcing, a frequency > 0; without forcing use "
                         "section='breakaway' (find_orbit, bifurcation, sweep; attractors "
                         "and basins of a System have the stroboscopic map only)")
    T = _period(system)
    base = 2.0 * math.pi / T
    for i, h in enumerate(system.forcing):
        ratio = h.frequency / base
        if abs(ratio - round(ratio)) > HARMONIC_TOL * max(ratio, 1.0):
            raise ValueError(f"forcing[{i}].frequency must be an integer multiple of the "
                             f"first frequency {base!r} (so that the motion's period is one "
                             f"forcing period); got {h.frequency!r}")
    return T


def _strobe(system, T, t0, periods):
    """mapping(u) for newton_fixed_point: (P^k(u), DP^k, the run, its stop reason)."""
    n = system.n

    def mapping(u):
        tr = simulate_system(system, t0 + periods * T, u[:n], u[n:], t0,
                             max_events=EVENTS_PER_PERIOD * periods)
        _t, q, v, _ = tr.final
        return np.concatenate([q, v]), tr.jacobian(), tr, tr.stop_reason
    return mapping


@one_blas_thread
def find_system_orbit(system: System, q0=None, v0=None, t0=0.0, periods: int = 1,
                      max_iter: int = MAX_NEWTON) -> SystemOrbit:
    """The period-k orbit of P through the start (q0, v0) at t0 (defaults as ``simulate``:
    q0 = 0, v0 every contact stuck on its belt), by Newton with the exact Jacobian.

    ValueError (naming the parameter) for bad input; where Newton does not reach
    |P^k(u) - u| <= 1e-12 in max_iter iterations (the message gives the residual and why);
    and where the orbit found has a smaller period j (P^j(u) = u, j dividing k: ask for
    periods=j)."""
    periods = check_count("periods", periods, lo=1, hi=1000)
    max_iter = check_count("max_iter", max_iter, lo=1, hi=10_000)
    t0 = _real("t0", t0)
    T = check_forcing(system)
    q, v = _start(system, q0, v0)
    got = newton_fixed_point(_strobe(system, T, t0, periods), np.concatenate([q, v]),
                             TOL, max_iter, MAX_HALVINGS)
    if not got.converged:
        raise NoOrbit(f"q0, v0: Newton on P^{periods}(u) - u from q0={_fmt(q)}, "
                         f"v0={_fmt(v)} did not converge in {max_iter} iteration(s): "
                         f"|P(u) - u| = {got.residual:.3g}"
                         + (f" ({got.reason})" if got.reason else
                            " (no orbit near this start, or it is not isolated)"))
    orb = _orbit(system, t0, periods, T, got)
    j = minimal_period(orb.states)
    if j < periods:
        raise NoOrbit(f"periods: the orbit found at q={_fmt(orb.q)}, v={_fmt(orb.v)} has "
                         f"minimal period {j}, not {periods}: it is the period-{j} orbit "
                         f"traversed {periods // j} times; ask for periods={j}")
    return orb


def _fmt(a) -> str:
    return "[" + ", ".join(f"{x:.12g}" for x in a) + "]"


def _orbit(system, t0, periods, T, got) -> SystemOrbit:
    n, u, tr = system.n, got.u, got.extra
    qs = tr(t0 + T * np.arange(periods))                 # (2, n, k)
    states = np.concatenate([qs[0], qs[1]]).T
    states[0] = u                                        # the start itself, not re-evaluated
    mult = _sorted_eigenvalues(got.jacobian)
    return SystemOrbit(system=system, t0=t0, periods=periods, q=u[:n].copy(),
                       v=u[n:].copy(), states=states, jacobian=got.jacobian,
                       multipliers=mult,
                       stable=bool(np.all(np.abs(mult) < 1)),
                       segments=contact_segments(tr, len(system.contacts)),
                       residual=got.residual, period_time=periods * T,
                       times=t0 + T * np.arange(periods))


def _sorted_eigenvalues(jac) -> np.ndarray:
    """The multipliers: the eigenvalues of DP, largest modulus first."""
    mult = np.linalg.eigvals(jac)
    return mult[np.argsort(-np.abs(mult), kind="stable")]


def minimal_period(states) -> int:
    """The least j dividing k (k = len(states)) with state j = state 0 (within SAME_STATE)."""
    k = len(states)
    scale = 1.0 + np.abs(states[0]).max()
    for j in range(1, k):
        if k % j == 0 and np.abs(states[j] - states[0]).max() < SAME_STATE * scale:
            return j
    return k


def contact_segments(tr, n_contacts: int, until: float = math.inf) -> tuple:
    """Per contact, the names of its motion over the run's segments in time order: "stick",
    "slip+", "slip-", repeats merged, "reversal" between slips of opposite signs; only the
    segments of positive length that start before ``until``."""
    recs = tr._segments.rec                      # (t0, stuck set, q0, v0, sigma) per segment
    ends = [*[r[0] for r in recs[1:]], float(tr.final[0])]
    recs = [r for r, e in zip(recs, ends) if e > r[0] and r[0] < until]
    out = []
    for c in range(n_contacts):
        names = []
        for _t, stuck, _q, _v, sigma in recs:
            name = "stick" if c in stuck else ("slip+" if sigma[c] > 0 else "slip-")
            if names and names[-1] == name:
                continue
            if names and names[-1].startswith("slip") and name.startswith("slip"):
                names.append("reversal")
            names.append(name)
        out.append(tuple(names))
    return tuple(out)


def cycle(orb: SystemOrbit) -> tuple:
    """Per contact, its segments over one cycle as a cyclic sequence, independent of
    where the cycle was cut: the last segment joined to the first where they are the same
    motion (the cut fell inside it), then the rotation that is least in order.  Two orbits
    of one branch whose section time moved across a segment's end compare equal
    (``residual.cyclic``)."""
    return tuple(cyclic(names) for names in orb.segments)


def system_orbits(system: System, starts, t0=0.0, periods: int = 1, section="strobe",
                  contact: int = 0) -> list:
    """The distinct period-k orbits (minimal period k) reached by Newton from each start
    (q0, v0) in ``starts``; starts that do not converge, or reach an orbit of smaller period,
    give none.  Two results are one orbit where one's start is a state of the other (a
    shift of its phase by whole periods).  Sorted stable first, then by max |multiplier|."""
    if starts is None or isinstance(starts, (str, bytes)) or not hasattr(starts, "__len__") \
            or len(starts) == 0:
        raise ValueError("starts must be a non-empty sequence of (q0, v0) pairs")
    for i, st in enumerate(starts):              # all checked before any is solved
        if not (isinstance(st, (tuple, list)) and len(st) == 2):
            raise ValueError(f"starts[{i}] must be a pair (q0, v0); got {st!r}")
        try:
            _start(system, st[0], st[1])
        except ValueError as e:
            raise ValueError(f"starts[{i}]: {e}") from None
    found = []
    for st in starts:
        try:
            orb = (find_section_orbit(system, st[0], st[1], t0, periods, contact)
                   if section == "breakaway" else
                   find_system_orbit(system, st[0], st[1], t0, periods))
        except NoOrbit:
            continue                              # no orbit of this period from this start
        if not any(_same(orb, o) for o in found):
            found.append(orb)
    return sorted(found, key=lambda o: (not o.stable, float(np.abs(o.multipliers).max())))


def _same(a: SystemOrbit, b: SystemOrbit) -> bool:
    """One orbit: a's start is one of b's states (at the same forcing phase)."""
    forced = any(h.frequency > 0 for h in a.system.forcing)
    T = _period(a.system)
    sa, sb = _phase_states(a, forced, T), _phase_states(b, forced, T)
    scale = 1.0 + np.abs(sa[0]).max()
    return bool(np.any(np.abs(sb - sa[0]).max(axis=1) < SAME_STATE * scale))


# -- orbits on the breakaway section ------------------------------------------------------
def _section_mapping(system, contact, periods, forced, T):
    """mapping(u) for newton_fixed_point on the breakaway section of ``contact``.

    u = (t, q, v) with forcing (the phase is part of the state), (q, v) without.  The
    start's velocity is first put on the contact's belt (w_c = 0, the linear half of the
    section; Euclidean projection along d_c), so that a Newton step never starts a slip
    that sticks again at once (that breakaway would return the start itself); the needed
    force's half needs no projection: a start inside the static limit sticks and breaks
    away, one outside is released at once, both counted as the start's own breakaway.
    The image's time is shifted by the whole periods nearest to the start's time."""
    n = system.n
    d = system.D[contact]
    proj = np.eye(2 * n)
    proj[n:, n:] -= np.outer(d, d) / (d @ d)
    off = 1 if forced else 0

    last = []                          # the last return's time: the next run's length

    def mapping(u):
        t0 = float(u[0]) if forced else 0.0
        x = proj @ u[off:]
        x[n:] += d * system.belts[contact] / (d @ d)
        try:
            st = breakaway_map(system, x[:n], x[n:], t0, contact, periods, on_section=True,
                               span=1.1 * last[-1] if last else None)
        except ValueError as e:
            return u, None, None, str(e)
        last[:] = [st.t - t0]
        image = np.concatenate([[st.t - T * round((st.t - t0) / T)] if forced else [],
                                st.q, st.v])
        jac = st.jacobian if forced else st.jacobian[1:, 1:]
        dproj = np.eye(len(u))
        dproj[off:, off:] = proj
        return image, jac @ dproj, st, st.run.stop_reason
    return mapping


@one_blas_thread
def find_section_orbit(system: System, q0=None, v0=None, t0=0.0, periods: int = 1,
                       contact: int = 0, max_iter: int = MAX_NEWTON) -> SystemOrbit:
    """The orbit with ``periods`` breakaways of ``contact`` per cycle, as a fixed point of
    the breakaway map P (``system_map.breakaway_map``): the start (q0, v0) at t0 is run to
    its first breakaway of the contact, then Newton on P^k(u) - u (the time taken modulo
    the forcing period; without forcing, u = (q, v) and the cycle's length is free).

    Its multipliers are those of the section map: with forcing 2n + 1, two of them zero
    (the section's constraints), the other 2n - 1 the nonzero Floquet multipliers of the
    flow; without forcing 2n, two zero.  ValueError as for find_orbit."""
    periods = check_count("periods", periods, lo=1, hi=1000)
    max_iter = check_count("max_iter", max_iter, lo=1, hi=10_000)
    contact = check_count("contact", contact, lo=0, hi=len(system.contacts) - 1)
    t0 = _real("t0", t0)
    forced = any(h.frequency > 0 for h in system.forcing)
    T = check_forcing(system) if forced else math.inf
    q, v = _start(system, q0, v0)
    first = breakaway_map(system, q, v, t0, contact)
    u = np.concatenate([[first.t] if forced else [], first.q, first.v])
    got = newton_fixed_point(_section_mapping(system, contact, periods, forced, T), u,
                             TOL, max_iter, MAX_HALVINGS)
    if not got.converged:
        raise NoOrbit(f"q0, v0: Newton on the breakaway map of contact {contact}, "
                      f"P^{periods}(u) - u, from its first breakaway at t={first.t:.12g} did "
                      f"not converge in {max_iter} iteration(s): |P(u) - u| = "
                      f"{got.residual:.3g}" + (f" ({got.reason})" if got.reason else ""))
    orb = _section_orbit(system, contact, periods, forced, T, got)
    j = minimal_period(_phase_states(orb, forced, T))
    if j < periods:
        raise NoOrbit(f"periods: the orbit found at q={_fmt(orb.q)}, v={_fmt(orb.v)} has "
                      f"{j} breakaway(s) of contact {contact} per cycle, not {periods}: ask "
                      f"for periods={j}")
    return orb


def _section_orbit(system, contact, periods, forced, T, got) -> SystemOrbit:
    n, st = system.n, got.extra
    tr, off = st.run, 1 if forced else 0
    x = got.u[off:]
    t_start = float(got.u[0]) if forced else 0.0
    idx = section_events(tr, contact, t_start, on_section=True)[:periods]
    states = np.concatenate([tr.events.q[idx], tr.events.v[idx]], axis=1)
    states = np.concatenate([x[None], states[:-1]])      # the start itself, then the others
    times = np.concatenate([[t_start], tr.events.time[idx][:-1]])
    mult = _sorted_eigenvalues(got.jacobian)
    return SystemOrbit(system=system, t0=t_start, periods=periods, q=x[:n].copy(),
                       v=x[n:].copy(), states=states, jacobian=got.jacobian,
                       multipliers=mult, stable=bool(np.all(np.abs(mult) < 1)),
                       segments=contact_segments(tr, len(system.contacts), until=st.t),
                       residual=got.residual, section="breakaway", contact=contact,
                       period_time=float(st.t - t_start), times=times)


def _phase_states(orb, forced, T) -> np.ndarray:
    """The orbit's states with the forcing phase (as cos, sin) beside them: two breakaways
    are one only at the same phase."""
    if not forced:
        return orb.states
    ph = 2.0 * math.pi * orb.times / T
    return np.column_stack([orb.states, np.cos(ph), np.sin(ph)])
