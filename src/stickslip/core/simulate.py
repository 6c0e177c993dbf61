"""simulate: the motion in time, event by event, with optional dense samples."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from . import _runner as R
from .bars import progress_bar
from .._kernels import engine as _eng
from .._kernels.engine import run_trajectory
from .model import Oscillator, _real
from .simulate_system import simulate_system
from .solution import EVENT_KINDS, MAX_EVENTS, Events, Trajectory, stop_reason
from .system import System

__all__ = ["simulate"]


def _warn_if_cut(tr, system: System, t_end):
    """A System's run that the event search gave up on ("step limit") ends before t_end
    with every result up to there exact: say so (RuntimeWarning) rather than hand back a
    short trajectory in silence; the usual cause is named with the fastest natural
    frequency (a mode far faster than the others: its search takes too many safe steps
    between two events)."""
    if tr.stop_reason == "step limit":
        fastest = math.sqrt(max(np.linalg.eigvals(np.linalg.solve(system.M, system.K)).real))
        warnings.warn(f"simulate stopped at t = {float(tr.final[0]):.6g} of t_end = "
                      f"{float(t_end):.6g} (stop_reason 'step limit': the event search gave "
                      f"up between two events after its most steps; the fastest natural "
                      f"frequency is {fastest:.3g}: a stiff mode, far faster than the others, "
                      f"is the usual cause); the trajectory up to there is exact",
                      RuntimeWarning, stacklevel=3)
    return tr


def simulate(osc: Oscillator, t_end, x0=0.0, v0=None, t0=0.0, dt=None,
             max_events: int = 10_000_000, transient=0.0, q0=None) -> Trajectory:
    """Integrate the motion exactly from t0 to t_end.

    Every switching event in (t0, t_end] is located (slip -> stick, stick -> slip and
    velocity reversals without stick); between events the closed form is exact.  The
    result is also a dense solution: ``traj(t)`` evaluates the closed form at any t.

    Parameters
    ----------
    osc : Oscillator
    t_end : float >= t0
        Final time tau.
    x0, v0, t0 : start; v0=None means stuck on the belt (v0 = xv), the default start being
        stuck at x = 0, tau = 0.  A stuck start whose needed friction exceeds xfs is released
        at once: it is recorded as a "stick-slip" event at t0.
    dt : float > 0, optional
        Spacing of dense samples t0 + transient, ... + dt, ... <= t_end (traj.t, traj.x,
        traj.v).
    max_events : bound on the number of events located (the transient's included).
    transient : float >= 0, time tau (not forcing periods, not breakaways)
        The motion in [t0, t0 + transient) is integrated but not returned: events and
        samples start at t0 + transient, which is ``traj.start``.  The events are those of
        the run without a transient (the same run, only the first part dropped).
    q0 : for a :class:`System` (``osc`` may be one), the start positions (x0 is taken when
        q0 is not given); v0 then defaults to every contact stuck on its belt, and the
        result is a ``SystemTrajectory`` (``core/simulate_system.py``).
    """
    if isinstance(osc, System):
        start = q0 if q0 is not None else (None if np.ndim(x0) == 0 and x0 == 0.0 else x0)
        return _warn_if_cut(simulate_system(osc, t_end, start, v0, t0, dt, max_events,
                                            transient), osc, t_end)
    if q0 is not None:
        raise ValueError("q0 is for a System; an Oscillator takes x0")
    osc = R.check_oscillator(osc)
    state = R.start_state(osc, x0, v0, t0)
    t0 = float(t0)
    t_end = _real("t_end", t_end)
    if t_end < t0:
        raise ValueError(f"t_end must be >= t0; got t_end={t_end!r} < t0={t0!r}")
    transient = _real("transient", transient, 0.0, t_end - t0,
                      rng=f"in [0, t_end - t0] = [0, {t_end - t0:g}] (time tau)")
    max_events = R.check_count("max_events", max_events)
    row = osc._row
    start = (t0, float(state[2]), float(state[3]),
             int(_eng.start_mode(row, state[1], state[2], state[3])[0]))
    t_keep = t0 + transient
    smp_t = R.sample_times(dt, t_keep, t_end, 50_000_000)
    smp_k, smp_r = R.split_times(row, smp_t)
    smp_x = np.full(len(smp_t), np.nan)
    smp_v = np.full(len(smp_t), np.nan)

    k_end, r_end = R.split_time(row, t_end)
    chunks, n_total, j, status = [], 0, 0, _eng.EVENT
    cap = 4096
    carry = np.full(6, np.nan)          # values the next segment takes over (engine)
    span = max(1, math.ceil(t_end - t0))
    bar = progress_bar(None, span, "time", "simulate", delay=R.BAR_DELAY)
    try:
        while n_total < max_events:      # parts of a bounded size: Ctrl-C between two
            cap = min(cap * 2, max_events - n_total, R.CHUNK_EVENTS)
            buf = [np.empty(cap), np.empty(cap), np.empty(cap), np.empty(cap, np.int64),
                   np.empty(cap, np.int64)]
            n, status, j = run_trajectory(row, state, carry, k_end, r_end, *buf, smp_k,
                                          smp_r, smp_x, smp_v, j, not chunks,
                                          R.CHUNK_SAMPLES, R.MAX_STEPS, R.s_cap(osc))
            chunks.append([b[:n] for b in buf])
            n_total += n
            if n < cap and status != _eng.PAUSED:
                break
            bar.update(min(span, int(_eng.abs_time(state[0], state[1], row) - t0)) - bar.n)
        else:
            status = MAX_EVENTS
    finally:
        bar.close()

    ev = [np.concatenate([c[i] for c in chunks]) for i in range(5)]
    kinds = np.array([EVENT_KINDS[int(c)] for c in ev[3]], dtype="<U10")
    events = Events(time=ev[0], x=ev[1], v=ev[2], kind=kinds, mode=ev[4])
    R.finite_or_raise("dense samples", smp_x[:j])
    final_t = float(_eng.abs_time(state[0], state[1], row))
    traj = Trajectory(events=events, t=smp_t[:j], x=smp_x[:j], v=smp_v[:j],
                      final=(final_t, state[2], state[3], int(state[4])),
                      stop_reason=stop_reason(status), start=start, _row=row)
    return _after(traj, t_keep) if transient > 0 else traj


def _after(traj: Trajectory, t_keep: float) -> Trajectory:
    """The part of a trajectory from t_keep on: later events, and the start there (the
    state from the closed form of the segment holding t_keep, in that segment's mode)."""
    ev = traj.events
    t_keep = min(t_keep, traj.final[0])        # a run that stopped early starts where it ended
    later = ev.time >= t_keep
    before = np.nonzero(~later)[0]
    mode = int(ev.mode[before[-1]]) if before.size else traj.start[3]
    x, v = traj(t_keep)
    kept = Events(time=ev.time[later], x=ev.x[later], v=ev.v[later], kind=ev.kind[later],
                  mode=ev.mode[later])
    return dataclasses.replace(traj, events=kept, start=(t_keep, float(x), float(v), mode))
