"""The event-to-event state machine, the stick-to-slip map H and its derivative.

State between calls: absolute time tau = k T + r (k whole periods, 0 <= r < T, T = 2 pi/omega
kept as a double-double), position x, velocity v and mode (0 stick, +1 slip with x' > x_v,
-1 slip with x' < x_v).  Only r enters cos/sin, so accuracy does not decay with tau.

Variations.  A perturbation is carried as (dtau, dx, dv): "the current event happens at
tau + dtau in state y + dy".  Through a slip segment (linear flow, transition Psi(s)):

    dy_fixed = Psi(s) (dy0 - f+(t0, y0) dtau0)         f+ = (v0, x0'') of the new slip field
    dtau1    = -dv_fixed / x''(t1-)                     (event v = x_v)
    dx1      = dx_fixed + x_v dtau1,  dv1 = 0,

through stick (x = x1 + x_v (t - t1), event G = +-x_fs):

    dtau2 = (dx1 - x_v dtau1) / G'(t2),   dx2 = F'(t2) dtau2 (eq. 19),   dv2 = 0.

Using the new field in f+ is exactly the saltation matrix of each switch (see
shared/notes/nonsmooth-sensitivity.md).  Starting at a breakaway with (1, F'(t_n), 0) gives
H'(phi_n) = dtau_{n+1}/dtau_n at the next breakaway (the scale eta/N of phi cancels).
"""

import math

from numba import njit, prange

from .closed_form import NO_FWD, needed_friction, slip_setup, slip_state
from .events import (FOUND, PERM_SLIP, PERM_STICK, REACHED, STEP_LIMIT,
                     slip_search, stick_search, ROUND)
from .layout import (COULOMB, FSUM, HLAM, LAM, LAW, OMEGA, PER_HI, PER_LO, TWO_PI_HI, XFK,
                     XFS, XV, two_prod)
from .series import law_slip_search

# event kinds
NO_KIND, SLIP_STICK, STICK_SLIP, REVERSAL = 0, 1, 2, 3
# statuses of next_event (search outcomes plus these)
EVENT = 0
END = 1
NO_EVENT = 6     # no switching within s_cap of the last event
NO_BREAKAWAY = 7  # MAX_BETWEEN switches (reversals) without a breakaway: the mass never sticks
PAUSED = 8       # a part of a run ended (run_map_part, run_section_part, run_trajectory): go on
MAX_BETWEEN = 10_000
# status codes shared with events: PERM_SLIP=2, PERM_STICK=3, STEP_LIMIT=4, NONFINITE=5

MAX_SERIES_STEPS = 1_000_000   # steps of one slip carried to a given s (segment_state, slip_transition)
REBASE = 64.0    # restart a long segment from its current state every REBASE periods


@njit(cache=True, inline="always")
def wrap(k, r, prm):
    """Keep r in [0, T): move whole periods from r into k."""
    per = prm[PER_HI]
    if r >= per:
        m = math.floor(r / per)
        r = (r - m * per) - m * prm[PER_LO]
        k += m
    return k, r


@njit(cache=True, _nrt=False)
def abs_time(k, r, prm):
    """tau = k T + r with T in double-double (exact product via two_prod)."""
    p, e = two_prod(k, prm[PER_HI])
    return p + (e + k * prm[PER_LO] + r)


@njit(cache=True, _nrt=False)
def phase(r, prm):
    """phi = omega tau mod 2 pi (eq. 16), in [0, 2 pi)."""
    phi = prm[OMEGA] * r
    if phi >= TWO_PI_HI:
        phi -= TWO_PI_HI
    if phi < 0.0:
        phi += TWO_PI_HI
    return phi


@njit(cache=True, _nrt=False)
def start_mode(prm, r, x, v):
    """Mode of a start state; released = True if it starts stuck but cannot stay stuck.

    v == x_v means stuck on the belt.  A stuck start whose needed friction already exceeds
    x_fs (or equals it and is growing) is released at once, in the direction of G.
    """
    xv = prm[XV]
    if v != xv:
        return (1 if v > xv else -1), False
    G, G1 = needed_friction(prm, r, x)[:2]
    xfs = prm[XFS]
    tol = ROUND * (xfs + abs(x) + prm[FSUM] + abs(prm[LAM] * xv))
    if G > xfs or (G >= xfs - tol and G1 > 0.0):
        return 1, True
    if G < -xfs or (G <= -xfs + tol and G1 < 0.0):
        return -1, True
    return 0, False


@njit(cache=True, _nrt=False)
def resolve_start(prm, state):
    """Settle the mode of a start state [k, r, x, v, mode] in place; True if released.

    A state given as stuck (mode 0) or whose velocity says slip takes the mode start_mode
    finds; a slip mode with v == x_v (the state right after a reversal) is kept.
    """
    m0, released = start_mode(prm, state[1], state[2], state[3])
    if state[4] == 0.0 or m0 != 0:
        state[4] = m0
    return released


@njit(cache=True, _nrt=False)
def slip_segment(prm, r, x, v, sig, s_lim, max_steps, fwd):
    """The slip search of the row's law: the closed form for Coulomb (``events``), the
    series method for a law with none (``series``).  Returns (outcome, s, x, v, acc, a11,
    a12, a21, a22, acc0, evaluations, F1, F2, F3): Psi(s) = [[a11, a12], [a21, a22]] is the
    state transition matrix of the slip from its start (Coulomb: [[ec + lam eS/2, eS],
    [-eS, ec - lam eS/2]], ``closed_form.free_transition``), F1..F3 the forcing's first
    three derivatives at s."""
    if prm[LAW] != COULOMB:
        return law_slip_search(prm, r, x, v, sig, s_lim, max_steps)
    hl = prm[HLAM]
    out, s, x1, v1, acc, ec, eS, acc0, n, F1, F2, F3 = slip_search(prm, r, x, v, sig, s_lim,
                                                                   max_steps, fwd)
    return out, s, x1, v1, acc, ec + hl * eS, eS, -eS, ec - hl * eS, acc0, n, F1, F2, F3


@njit(cache=True, _nrt=False)
def slip_transition(prm, r, x, v, sig, s):
    """(status, x, v, a11, a12, a21, a22): a slip in direction sig from (r, x, v) carried
    s ahead (no event search beyond s) and its state transition matrix Psi(s)."""
    q = slip_segment(prm, r, x, v, sig, s, MAX_SERIES_STEPS, NO_FWD)
    return q[0], q[2], q[3], q[5], q[6], q[7], q[8]


@njit(cache=True, _nrt=False)
def next_event(prm, k, r, x, v, mode, s_end, dtau, dx, dv, max_steps, s_cap, fwd):
    """Advance from (k, r, x, v, mode) to the next switching event, or to s_end.

    fwd: values at the start carried from the last call's event (``closed_form.NO_FWD``).
    Returns (status, kind, k, r, x, v, mode, s, dtau, dx, dv, fprime, steps, fwd) where s is
    the time advanced, fprime = F'(t) at a breakaway (for the next derivative's start, else
    0), steps the number of closed-form evaluations in the searches and fwd what the next
    call can take over.
    """
    xv = prm[XV]
    xfs = prm[XFS]
    s_total = 0.0
    steps = 0
    rebase = REBASE * prm[PER_HI]
    n_pieces = int(min(s_cap, s_end) / rebase) + 2
    for piece in range(n_pieces):
        s_lim = min(min(s_end, s_cap) - s_total, rebase)
        if mode == 0:
            out, s, x1, dirn, G1, f1, n, fwd_next = stick_search(prm, r, x, s_lim,
                                                                 max_steps, fwd)
            fwd = NO_FWD
            steps += n
            s_total += s
            k, r = wrap(k, r + s, prm)
            if out == FOUND:
                dt2 = (dx - xv * dtau) / G1 if G1 != 0.0 else math.inf
                return (EVENT, STICK_SLIP, k, r, x1, xv, dirn, s_total, dt2, f1 * dt2, 0.0,
                        f1, steps, fwd_next)
            if out != REACHED:
                return out, NO_KIND, k, r, x1, xv, 0, s_total, dtau, dx, dv, 0.0, steps, NO_FWD
            dx = dx - xv * dtau           # continue from a fixed time: no time shift
            dtau = 0.0
            x = x1
        else:
            sig = float(mode)
            out, s, x1, v1, acc, a11, a12, a21, a22, acc0, n, F1, F2, F3 = slip_segment(
                prm, r, x, v, sig, s_lim, max_steps, fwd)
            fwd = NO_FWD
            steps += n
            s_total += s
            k, r = wrap(k, r + s, prm)
            # dy_fixed = Psi(s) (dy0 - f+ dtau0)
            ux = dx - v * dtau
            uv = dv - acc0 * dtau
            fx = a11 * ux + a12 * uv
            fv = a21 * ux + a22 * uv
            if out == REACHED:
                x, v = x1, v1
                dtau, dx, dv = 0.0, fx, fv
            elif out == FOUND:
                dt1 = -fv / acc if acc != 0.0 else math.inf
                dtau, dx, dv = dt1, fx + xv * dt1, 0.0
                x, v = x1, xv
                # needed friction at the root from the equation of motion there (v = x_v):
                # x'' = G - sig x_fk, so no further evaluation
                G = acc + sig * prm[XFK]
                f1 = 0.0
                if abs(G) <= xfs:
                    # F there from G = -lam x_v - x + F: the stick starts without an evaluation
                    return (EVENT, SLIP_STICK, k, r, x, v, 0, s_total, dtau, dx, dv, f1,
                            steps, (math.nan, math.nan, G + prm[LAM] * xv + x, F1, F2, F3))
                new = 1 if G > 0.0 else -1
                if new != mode:
                    return (EVENT, REVERSAL, k, r, x, v, new, s_total, dtau, dx, dv, f1,
                            steps, NO_FWD)
                # touched belt speed and was pushed back: no switch, slip goes on
            else:
                return (out, NO_KIND, k, r, x1, v1, mode, s_total, dtau, dx, dv, 0.0, steps,
                        NO_FWD)
        if s_total >= s_end:
            return END, NO_KIND, k, r, x, v, mode, s_total, dtau, dx, dv, 0.0, steps, NO_FWD
        if s_total >= s_cap:
            break
    return NO_EVENT, NO_KIND, k, r, x, v, mode, s_total, dtau, dx, dv, 0.0, steps, NO_FWD


@njit(cache=True, _nrt=False)
def segment_state(prm, mode, r0, x0, v0, s):
    """State at time s after a segment start (r0, x0, v0) in the given mode."""
    if mode == 0:
        return x0 + prm[XV] * s, prm[XV]
    sig = float(mode)
    if prm[LAW] != COULOMB:        # the series from the segment start, up to s
        q = law_slip_search(prm, r0, x0, v0, sig, s, MAX_SERIES_STEPS)
        return q[2], q[3]
    X, V, c0, s0, f0, f1, f2, f3, n = slip_setup(prm, r0, x0, v0, sig, NO_FWD)
    x, v, acc, ec, eS, nh, nr, f1, f2, f3 = slip_state(prm, r0, sig, X, V, c0, s0, s)
    return x, v


@njit(cache=True, _nrt=False)
def segment_states(prm, seg_k, seg_r, seg_x, seg_v, seg_mode, which, k, r, out_x, out_v):
    """State at times (k, r) from the closed form of the segment which[i] holding each, as
    run_trajectory evaluates its dense samples (same formula for the elapsed time)."""
    per = prm[PER_HI]
    for i in range(which.shape[0]):
        j = which[i]
        s = (k[i] - seg_k[j]) * per + (r[i] - seg_r[j])
        out_x[i], out_v[i] = segment_state(prm, seg_mode[j], seg_r[j], seg_x[j], seg_v[j],
                                           max(s, 0.0))


@njit(cache=True, inline="always")
def record(i, kind, k, r, x, mode, ev_kind, ev_k, ev_r, ev_x, ev_mode):
    """Store event i: its kind, time k T + r, position and the mode after it."""
    ev_kind[i] = kind
    ev_k[i] = k
    ev_r[i] = r
    ev_x[i] = x
    ev_mode[i] = mode


@njit(cache=True, _nrt=False)
def event_loop(prm, k, r, x, v, mode, s_end, dtau, dx, dv, fwd, calls, max_between,
               to_breakaway, ev_kind, ev_k, ev_r, ev_x, ev_mode, n_ev, max_steps, s_cap):
    """The event loop of every map: next_event from the state (k, r, x, v, mode), carrying
    the perturbation (dtau, dx, dv) and the start values fwd, for at most `calls` events.

    It stops at the first of: a breakaway when to_breakaway (status EVENT: one step of H);
    the time s_end elapsed (END); a failed search (its status); more than max_between
    switches since the start, breakaways not counted when to_breakaway (NO_BREAKAWAY);
    `calls` events (STEP_LIMIT).  Events are stored at n_ev, n_ev + 1, ... while the arrays
    ev_* (``record``) have room; n_ev counts them all.  ev_* = None: no records (the branch
    is then compiled away, as in run_map).
    Returns (status, k, r, x, v, mode, dtau, dx, dv, fprime, fwd, n_ev, calls used,
    evaluations), fprime = F' at the breakaway (``next_event``).
    """
    cap = 0 if ev_kind is None else ev_kind.shape[0]
    since = 0
    evals = 0
    f1 = 0.0
    for used in range(calls):
        st, kind, k, r, x, v, mode, s, dtau, dx, dv, f1, nst, fwd = next_event(
            prm, k, r, x, v, mode, s_end, dtau, dx, dv, max_steps, s_cap, fwd)
        evals += nst
        s_end -= s                  # s_end = inf (no end) stays inf
        if st != EVENT:
            return st, k, r, x, v, mode, dtau, dx, dv, f1, fwd, n_ev, used + 1, evals
        if ev_kind is not None and n_ev < cap:
            record(n_ev, kind, k, r, x, mode, ev_kind, ev_k, ev_r, ev_x, ev_mode)
        n_ev += 1
        if to_breakaway and kind == STICK_SLIP:
            return EVENT, k, r, x, v, mode, dtau, dx, dv, f1, fwd, n_ev, used + 1, evals
        since += 1
        if since > max_between:
            return NO_BREAKAWAY, k, r, x, v, mode, dtau, dx, dv, f1, fwd, n_ev, used + 1, evals
    return STEP_LIMIT, k, r, x, v, mode, dtau, dx, dv, f1, fwd, n_ev, calls, evals


#: run_map_part's carry before the first event: (breakaways found, events, evaluations,
#: sum ln|H'|, perturbation dtau, dx, dv, start values fwd)
MAP_START = (0, 0, 0, 0.0, 0.0, 0.0, 0.0, NO_FWD)


@njit(cache=True, _nrt=False)
def run_map(prm, n, transient, state, out_t, out_phi, out_x, out_dir, out_der,
            max_steps, s_cap, max_events, max_between=MAX_BETWEEN):
    """Iterate the stick-to-slip map: n breakaways after `transient` discarded ones.

    state = [k, r, x, v, mode] is read and overwritten with the state at the last event.
    Outputs of length L are written at index i % L (L < n keeps only the last L points).
    The derivative of point i needs the breakaway i + 1, which is found but not stored.
    Returns (count, status, sum_log, events, evaluations): count stored points, status
    EVENT if all n (with derivatives) were found, else why it stopped.  One call:
    ``run_map_part`` from MAP_START, never paused.  max_between: switches (reversals)
    between two breakaways before NO_BREAKAWAY (MAX_BETWEEN; a smaller bound is a probe).
    """
    count, status, sum_log, calls, evals, carry = run_map_part(
        prm, n, transient, state, out_t, out_phi, out_x, out_dir, out_der, max_steps, s_cap,
        max_events, MAP_START, max_events + 1, max_between)
    return count, status, sum_log, calls, evals


@njit(cache=True, _nrt=False)
def run_map_part(prm, n, transient, state, out_t, out_phi, out_x, out_dir, out_der,
                 max_steps, s_cap, max_events, carry, pause, max_between=MAX_BETWEEN):
    """run_map in parts: from `carry` (MAP_START, or what the last part returned) until
    the run ends or, at the first breakaway after `pause` events of this part, PAUSED.

    A part ends at a breakaway and carries on in the next part exactly: the state array,
    the outputs and the returned carry hold every variable of the loop, so that parts make
    the run of one call bit for bit (Python sees a Ctrl-C between two parts).  The start
    is resolved in the first part only (no event yet).
    Returns (count, status, sum_log, events, evaluations, carry) as run_map, and the carry.
    """
    found, calls, evals, sum_log, dtau, dx, dv, fwd = carry
    pause += calls
    if calls == 0:
        resolve_start(prm, state)
    k, r, x, v = state[0], state[1], state[2], state[3]
    mode = int(state[4])
    L = out_t.shape[0]
    total = transient + n
    while True:               # each turn takes >= 1 of the max_events calls, or stops
        st, k, r, x, v, mode, dtau, dx, dv, f1, fwd, n_rec, used, nst = event_loop(
            prm, k, r, x, v, mode, math.inf, dtau, dx, dv, fwd, max_events - calls,
            max_between, True, None, None, None, None, None, 0, max_steps, s_cap)
        calls += used
        evals += nst
        if st != EVENT:
            status = st
            break
        i = found - transient     # index of this breakaway among the kept ones
        if i - 1 >= 0 and i - 1 < n:
            out_der[(i - 1) % L] = dtau
            sum_log += math.log(abs(dtau))
        if found == total:
            found += 1
            status = EVENT
            break
        if i >= 0:
            j = i % L
            out_t[j] = abs_time(k, r, prm)
            out_phi[j] = phase(r, prm)
            out_x[j] = x
            out_dir[j] = mode
            out_der[j] = math.nan
        found += 1
        dtau, dx, dv = 1.0, f1, 0.0
        if calls >= pause:
            status = PAUSED
            break
    state[0], state[1], state[2], state[3], state[4] = k, r, x, v, mode
    count = min(max(found - transient, 0), n)
    if found > total:
        status = EVENT
    elif status == EVENT:
        status = STEP_LIMIT
    return count, status, sum_log, calls, evals, (found, calls, evals, sum_log, dtau, dx, dv,
                                                  fwd)


@njit(cache=True, _nrt=False)
def run_map_row(i, prms, n, transient, states, out_t, out_phi, out_x, out_dir, out_der,
                out_count, out_status, out_sumlog, max_steps, s_cap, max_events,
                max_between=MAX_BETWEEN):
    """run_map for row i of a batch, its results stored at i: one iteration of
    run_map_batch's loop here, one thread of the GPU's batch (``cuda.batch``)."""
    c, st, sl, ne, ev = run_map(prms[i], n, transient, states[i], out_t[i], out_phi[i],
                                out_x[i], out_dir[i], out_der[i], max_steps, s_cap, max_events,
                                max_between)
    out_count[i] = c
    out_status[i] = st
    out_sumlog[i] = sl


@njit(cache=True, parallel=True, nogil=True)
def run_map_batch(prms, n, transient, states, out_t, out_phi, out_x, out_dir, out_der,
                  out_count, out_status, out_sumlog, max_steps, s_cap, max_events,
                  max_between=MAX_BETWEEN):
    """run_map for every row of prms on all cores (dynamic chunks: uneven work)."""
    for i in prange(prms.shape[0]):
        run_map_row(i, prms, n, transient, states, out_t, out_phi, out_x, out_dir, out_der,
                    out_count, out_status, out_sumlog, max_steps, s_cap, max_events,
                    max_between)


@njit(cache=True, _nrt=False)
def run_trajectory(prm, state, carry, k_end, r_end, ev_t, ev_x, ev_v, ev_kind, ev_mode,
                   smp_k, smp_r, smp_x, smp_v, smp_start, first, max_samples, max_steps,
                   s_cap):
    """Record every event up to time k_end T + r_end, and fill dense samples on the way.

    state = [k, r, x, v, mode].  On the first call (first=True) a start that is released at
    once is recorded as a stick-slip event at t0.  The event arrays have a capacity; when
    full the call returns and can be continued (first=False) from the updated state and
    carry (6 floats: what the next segment takes over, ``closed_form.NO_FWD``; nan to start),
    so that a continued run makes exactly the events of one long call.
    Samples are times (smp_k, smp_r), sorted, filled from index smp_start; each is evaluated
    from the segment that holds it, so sampling never changes the events.  At most
    max_samples are filled in one call: a segment holding more returns PAUSED, its event not
    recorded and the state and carry those at the segment's start, so that the next call
    finds the same event again (same inputs) and goes on with its samples.
    Returns (n_events, status, next_sample).
    """
    released = resolve_start(prm, state) if first else False
    k, r, x, v = state[0], state[1], state[2], state[3]
    mode = int(state[4])
    per_hi = prm[PER_HI]
    cap = ev_t.shape[0]
    j = smp_start
    n_smp = smp_k.shape[0]
    n = 0
    status = EVENT
    if released:
        ev_t[0] = abs_time(k, r, prm)
        ev_x[0], ev_v[0], ev_kind[0], ev_mode[0] = x, v, STICK_SLIP, mode
        n = 1
    fwd = (carry[0], carry[1], carry[2], carry[3], carry[4], carry[5])
    while n < cap:
        s_end = (k_end - k) * per_hi + (r_end - r)
        k0, r0, x0, v0, m0, fwd0 = k, r, x, v, mode, fwd
        st, kind, k, r, x, v, mode, s, dtau, dx, dv, f1, nst, fwd = next_event(
            prm, k, r, x, v, mode, s_end, 0.0, 0.0, 0.0, max_steps, s_cap, fwd)
        final = st == PERM_SLIP or st == PERM_STICK
        if final:
            # no switch ever again: the segment's closed form holds up to the end
            s = s_end
            k, r = wrap(k0, r0 + s, prm)
            x, v = segment_state(prm, m0, r0, x0, v0, s)
            mode = m0
        # samples inside this segment: from its start state, in its mode
        left = False
        while j < n_smp:
            sj = (smp_k[j] - k0) * per_hi + (smp_r[j] - r0)
            if sj > s:
                break
            if j - smp_start >= max_samples:
                left = True
                break
            smp_x[j], smp_v[j] = segment_state(prm, m0, r0, x0, v0, max(sj, 0.0))
            j += 1
        if left:
            # samples of this segment left for the next call, which starts it again
            k, r, x, v, mode, fwd = k0, r0, x0, v0, m0, fwd0
            status = PAUSED
            break
        if st != EVENT:
            status = st
            break
        ev_t[n] = abs_time(k, r, prm)
        ev_x[n], ev_v[n], ev_kind[n], ev_mode[n] = x, v, kind, mode
        n += 1
    for q in range(6):
        carry[q] = fwd[q]
    state[0], state[1], state[2], state[3], state[4] = k, r, x, v, mode
    return n, status, j


#: run_section_part's carry before the first event: (next section time's whole periods
#: k_j, section points so far minus the transient, events, start values fwd)
SECTION_START = (math.nan, 0, 0, NO_FWD)


@njit(cache=True, _nrt=False)
def run_section_part(prm, n, transient, r_sec, state, out_x, out_v, out_mode, max_steps,
                     s_cap, max_events, carry, pause):
    """Poincare section {phi = omega r_sec}: the state at tau = j T + r_sec for successive j,
    in parts: from `carry` (SECTION_START, or what the last part returned) until the run
    ends or after `pause` events of this part (status PAUSED: call again with the carry; the
    state array and the carry hold every variable of the loop, so parts make the run of one
    call bit for bit).

    The first `transient` section times are discarded (not evaluated).  Events are computed
    exactly as in run_map (samples do not perturb them).
    Returns (count, status, carry).
    """
    kj, count, used, fwd = carry
    pause += used
    if used == 0:
        resolve_start(prm, state)
        kj = state[0] if r_sec >= state[1] else state[0] + 1.0  # first at or after the start
        count = -transient
    k, r, x, v = state[0], state[1], state[2], state[3]
    mode = int(state[4])
    per_hi = prm[PER_HI]
    status = STEP_LIMIT
    while used < max_events:
        used += 1
        k0, r0, x0, v0, mm = k, r, x, v, mode
        st, kind, k, r, x, v, mode, s, dtau, dx, dv, f1, nst, fwd = next_event(
            prm, k, r, x, v, mode, math.inf, 0.0, 0.0, 0.0, max_steps, s_cap, fwd)
        final = st == PERM_SLIP or st == PERM_STICK   # closed form holds for ever
        if final and count < 0:
            kj += float(-count)       # the discarded times, at once (whole numbers: exact)
            count = 0
        while count < n:
            sj = (kj - k0) * per_hi + (r_sec - r0)
            if sj > s and not final:
                break
            if count >= 0:
                xs, vs = segment_state(prm, mm, r0, x0, v0, max(sj, 0.0))
                out_x[count], out_v[count], out_mode[count] = xs, vs, mm
            count += 1
            kj += 1.0
        if count >= n:
            status = EVENT
            break
        if st != EVENT:
            status = st
            break
        if used >= pause:
            status = PAUSED
            break
    state[0], state[1], state[2], state[3], state[4] = k, r, x, v, mode
    return max(count, 0), status, (kj, count, used, fwd)
