"""H^p from a given breakaway, and the state a fixed time later: ``engine.event_loop`` with
the perturbation seeded at the start.

A breakaway is fixed by its phase phi and slip direction d (paper eq. 19): at tau = phi/omega,
v = x_v and x = -lam x_v - d x_fs + F(tau).  From there ``walk`` runs the event loop up to the
p-th breakaway, carrying the perturbation (dtau, dx, dv) seeded with (1, F'(tau), 0) -- d x/d
tau of eq. 19 -- so ``out_der[i]`` is H'(phi_i) exactly as in ``engine.run_map`` (which cannot
be seeded at its first point).  It records every switching event on the way: the orbit's
signature comes from them.  ``strobe`` runs the same loop for a fixed span of time (the
stroboscopic map), carrying a fixed-time perturbation.
"""
import math

from numba import njit, prange

from .closed_form import NO_FWD, needed_friction
from .engine import END, EVENT, event_loop, phase
from .layout import LAM, OMEGA, XFS, XV


@njit(cache=True, _nrt=False)
def walk(prm, phi0, d, p, out_phi, out_dir, out_der, out_k, ev_kind, ev_k, ev_r, ev_x,
         ev_mode, max_steps, s_cap, max_between):
    """p breakaways from the breakaway (phi0, d); returns (found, status, n_events).

    out_phi[i], out_dir[i], out_k[i]: phase, direction and whole forcing periods (tau = k T +
    r) of breakaway i + 1; out_der[i] = H'(phi_i) (phi_0 = phi0).  The first len(ev_kind)
    events are stored (kind, k, r, x, mode after it; ev_* = None: none); n_events counts all.  Every loop is
    bounded: next_event by max_steps / s_cap, each step of H by max_between switches without
    a breakaway (status NO_BREAKAWAY).
    """
    r = phi0 / prm[OMEGA]
    k = 0.0
    f0, f1 = needed_friction(prm, r, 0.0)[2:4]
    xv = prm[XV]
    x = -prm[LAM] * xv - d * prm[XFS] + f0
    v = xv
    mode = d
    dtau, dx, dv = 1.0, f1, 0.0
    found = 0
    n_ev = 0
    status = EVENT
    fwd = NO_FWD
    while found < p:
        # max_between + 1 events always end in a breakaway, a failure or NO_BREAKAWAY
        st, k, r, x, v, mode, dtau, dx, dv, f1, fwd, n_ev, used, nst = event_loop(
            prm, k, r, x, v, mode, math.inf, dtau, dx, dv, fwd, max_between + 1,
            max_between, True, ev_kind, ev_k, ev_r, ev_x, ev_mode, n_ev, max_steps, s_cap)
        if st != EVENT:
            status = st
            break
        out_der[found] = dtau
        out_phi[found] = phase(r, prm)
        out_dir[found] = mode
        out_k[found] = k
        found += 1
        dtau, dx, dv = 1.0, f1, 0.0
    return found, status, n_ev


@njit(cache=True, parallel=True, nogil=True)
def walk_batch(prm, phis, dirs, p, out_phi, out_dir, out_der, out_k, out_found, out_status,
               max_steps, s_cap, max_between):
    """walk from every (phis[i], dirs[i]) of one oscillator on all cores (no event records)."""
    for i in prange(phis.shape[0]):
        f, st, ne = walk(prm, phis[i], dirs[i], p, out_phi[i], out_dir[i], out_der[i],
                         out_k[i], None, None, None, None, None, max_steps, s_cap, max_between)
        out_found[i] = f
        out_status[i] = st


@njit(cache=True, _nrt=False)
def strobe(prm, k, r, x, v, mode, span, dx, dv, ev_kind, ev_k, ev_r, ev_x, ev_mode,
           max_steps, s_cap, max_events):
    """Advance the state (k, r, x, v, mode) by exactly `span` in time, carrying the
    fixed-time perturbation (dx, dv) (dtau = 0 at the start and, on arrival, at the end).

    Returns (status, k, r, x, v, mode, dx, dv, n_events); status EVENT when `span` was
    reached.  Through each switch the kernel applies its saltation (engine docstring).
    The first len(ev_kind) events are stored (kind, k, r, x, mode after it); more than
    max_events switches stop it (status NO_BREAKAWAY).
    """
    # breakaways are switches like any other here; max_events + 1 events end in NO_BREAKAWAY
    st, k, r, x, v, mode, dtau, dx, dv, f1, fwd, n_ev, used, nst = event_loop(
        prm, k, r, x, v, mode, span, 0.0, dx, dv, NO_FWD, max_events + 1, max_events, False,
        ev_kind, ev_k, ev_r, ev_x, ev_mode, 0, max_steps, s_cap)
    return (EVENT if st == END else st), k, r, x, v, mode, dx, dv, n_ev
