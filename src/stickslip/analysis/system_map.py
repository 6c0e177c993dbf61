"""The stroboscopic Poincare map of an n-DOF friction system, with its exact Jacobian.

P(q, v) = the state one forcing period T later (sampled at a fixed forcing phase: start at
t0 and advance by T); its Jacobian is the product of the modes' flow Jacobians and the
events' saltation matrices over that period (``SystemTrajectory.jacobian``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core._runner import check_count
from ..core.model import _real
from ..core.simulate_system import as_system, simulate_system
from ..core.solution import _ShortRepr
from .spectrum import _period

__all__ = ["stroboscopic_map", "StrobeStep", "breakaway_map", "SectionStep"]


@dataclass(frozen=True, repr=False)
class StrobeStep(_ShortRepr):
    """Result of :func:`stroboscopic_map`: the state ``periods`` periods after t0.

    t : the time reached;  q, v : the state there;  jacobian : d(q, v)/d(q0, v0) (2n x 2n),
    exact;  events : how many events were passed;  stop_reason : as for simulate.
    """
    t: float
    q: np.ndarray
    v: np.ndarray
    jacobian: np.ndarray
    events: int
    stop_reason: str | None


def stroboscopic_map(system, q0, v0=None, t0: float = 0.0, periods: int = 1) -> StrobeStep:
    """P^periods(q0, v0): the state after ``periods`` periods T of the first harmonic (one
    time unit without forcing), with its exact Jacobian.  v0=None: stuck on the belts."""
    system = as_system(system)
    periods = check_count("periods", periods)
    t0 = _real("t0", t0)
    tr = simulate_system(system, t0 + periods * _period(system), q0, v0, t0)
    t, q, v, _ = tr.final
    return StrobeStep(t=float(t), q=np.asarray(q), v=np.asarray(v), jacobian=tr.jacobian(),
                      events=len(tr.events), stop_reason=tr.stop_reason)


# -- the section at the breakaways of one contact -------------------------------------------
MAX_SPAN_DOUBLINGS = 60     # the run to the next breakaway is stretched at most this often


@dataclass(frozen=True, repr=False)
class SectionStep(_ShortRepr):
    """Result of :func:`breakaway_map`: the state at the ``returns``-th breakaway of
    ``contact`` after the start.

    t : the breakaway's time;  q, v : the state there (w_c = 0, |phi_c| = static);
    direction : the slip direction after it (+1 or -1);  jacobian : d(t, q, v)/d(t0, q0, v0),
    (2n+1) x (2n+1), coordinates ordered (t, q, v), exact (see :func:`breakaway_map`);
    events : how many events were passed;  run : the simulation it was read from.
    """
    t: float
    q: np.ndarray
    v: np.ndarray
    direction: int
    jacobian: np.ndarray
    events: int
    run: object = None


def breakaway_map(system, q0, v0=None, t0: float = 0.0, contact: int = 0,
                  returns: int = 1, t_max: float | None = None,
                  on_section: bool = False, span: float | None = None) -> SectionStep:
    """The Poincare map at the breakaways of ``contact`` (its stick-slip events), with its
    exact Jacobian.

    From (t0, q0, v0) the motion is run to the ``returns``-th breakaway of the contact
    strictly after t0 (a start on the section breaks away at t0 itself: not counted), so
    from a section point this is the first-return map iterated ``returns`` times.
    on_section=True: the start is a point of the section whose own breakaway is not
    counted even where it comes later (a start at belt speed with its needed force a
    little inside the static limit, as Newton's iterates are: ``find_orbit``).  The state is extended by the time (the forcing phase):
    x = (t, q, v).  With Phi the exact Jacobian of the motion from t0 to the event's left
    limit (flow Jacobians and saltation matrices), f0 the vector field at the start, f- the
    one just before the event, h the triggering switching function (the needed force's
    margin, rate h' = g1 along the motion, state gradient grad h):

        dt1 = -grad h . Phi (dx0 - f0 dt0) / g1,    dx1 = Phi (dx0 - f0 dt0) + f- dt1.

    Its range is the section's tangent (w_c = 0 and the margin zero to first order), so at
    a fixed point two multipliers are zero and the other 2n - 1 are those of the section.
    t_max : the longest run searched (default 1000 forcing periods, or time units);
    ValueError where no such breakaway comes within it (the contact does not stick again).
    span : the length of the first run tried (default ``returns`` forcing periods, or
    time units; a good guess, e.g. the last return's time, saves reruns; the result is
    the same to rounding: the run is one exact motion whatever its length, only the
    search steps near its end differ).
    """
    system = as_system(system)
    contact = check_count("contact", contact, lo=0, hi=len(system.contacts) - 1)
    returns = check_count("returns", returns)
    t0 = _real("t0", t0)
    t_max = 1000.0 * _period(system) if t_max is None else _real("t_max", t_max, 0.0, lo_open=True,
                                                    rng="> 0 (time)")
    span = None if span is None else _real("span", span, 0.0, lo_open=True, rng="> 0 (time)")
    tr, k = _run_to_breakaway(system, q0, v0, t0, contact, returns, t_max, bool(on_section),
                              span)
    t1 = float(tr.events.time[k])
    jac = _section_jacobian(tr, t0, t1)
    return SectionStep(t=t1, q=tr.events.q[k].copy(), v=tr.events.v[k].copy(),
                       direction=slip_direction(tr, t1, contact), jacobian=jac,
                       events=int(np.sum(tr.events.time <= t1)), run=tr)


def slip_direction(tr, t: float, contact: int) -> int:
    """The slip direction of ``contact`` on the segment of the run that starts at t (an
    event's time): +1, -1, or 0 where it is stuck."""
    rec = tr._segments.rec[int(np.searchsorted(tr._segments.starts(), t))]
    return int(rec[4][contact])


def section_events(tr, contact: int, t0: float, on_section: bool = False) -> np.ndarray:
    """The indices of the run's breakaways of ``contact`` that are returns to the section:
    one at t0 is the start's own, not counted; with on_section, neither is the first one
    of a start stuck at the contact."""
    ev = tr.events
    idx = np.flatnonzero((ev.kind == "stick-slip") & (ev.contact == contact))
    own = bool(idx.size) and (ev.time[idx[0]] == t0
                              or (on_section and contact in tr._segments.rec[0][1]))
    return idx[1:] if own else idx


def breakaway_run(system, q0, v0, t0, contact, returns, t_max, on_section=False,
                  span=None):
    """(the run, the indices of its returns to the section, its span): the span, first
    ``span`` (default ``returns`` periods), is stretched (by the rate of the returns found, at least 1.25
    times; doubled while there is none; the whole run redone, so the motion is one exact
    run) until the run holds ``returns`` returns, stops early, or reaches t_max.
    Arguments as checked by :func:`breakaway_map` (span: the first length, or None);
    fewer returns is not an error here."""
    span = min(_period(system) * returns if span is None else span, t_max)
    for _ in range(MAX_SPAN_DOUBLINGS):
        tr = simulate_system(system, t0 + span, q0, v0, t0)
        idx = section_events(tr, contact, t0, on_section)
        if idx.size >= returns or tr.stop_reason is not None or span >= t_max:
            break
        grow = 2.0 if idx.size == 0 else max(1.25, 1.1 * returns / idx.size)
        span = min(grow * span, t_max)
    return tr, idx, span


def _run_to_breakaway(system, q0, v0, t0, contact, returns, t_max, on_section, span):
    """The run that holds the ``returns``-th return and its index; ValueError if none."""
    tr, idx, span = breakaway_run(system, q0, v0, t0, contact, returns, t_max, on_section,
                                  span)
    if idx.size >= returns:
        return tr, int(idx[returns - 1])
    raise ValueError(f"contact: contact {contact} has {idx.size} breakaway(s) after t0={t0!r}"
                     f" in a run of {span:g} time units (returns={returns} asked"
                     + (f"; the run stopped: {tr.stop_reason}" if tr.stop_reason else
                        "; raise t_max, or the contact does not stick again") + ")")


def _section_jacobian(tr, t0, t1) -> np.ndarray:
    """d(t1, q1, v1)/d(t0, q0, v0) of the breakaway at t1 (see :func:`breakaway_map`)."""
    segs = tr._segments
    n = segs.system.n
    phi = np.eye(2 * n)
    for a, _b, m in tr.tangent_pieces():
        if a >= t1:                  # the event's own saltation and what follows it
            break
        phi = m @ phi
    k = int(np.searchsorted(segs.starts(), t1))
    k_old, u, row, g1 = tr._saltations[k]
    old = segs[k_old]
    f_minus = old.outputs(u)[n:3 * n, 0]
    grad = row @ old.mode.Gy
    f0 = segs[0].outputs(0.0)[n:3 * n, 0]
    a = grad @ phi / g1                        # dt1 = -a . dx(t1-)
    jac = np.empty((2 * n + 1, 2 * n + 1))
    jac[0, 1:] = -a
    jac[0, 0] = a @ f0
    jac[1:, 1:] = phi - np.outer(f_minus, a)
    jac[1:, 0] = -(phi @ f0) + f_minus * (a @ f0)
    return jac
