"""Whole trajectories against an independent integrator: scipy's solve_ivp (DOP853,
rtol = 1e-12, atol = 1e-13), segment by segment with its own event functions.

The integrator below knows nothing of the closed forms: it integrates eq. (6) numerically in
each mode, stops slip at x' = x_v (event, then stick if |G| <= x_fs, else reversal) and
stick at |G| = x_fs (eq. 14).  Horizon and tolerance: the comparison runs for HORIZON = 300
time units (65-190 events).  solve_ivp's own event times are good to ~1e-12 at this rtol;
chaos (flow exponent ~0.01 per unit time, H' up to ~5 per breakaway) amplifies the
difference (measured: <= 1.2e-12 over the first 20 events, <= 1.1e-10 at tau = 300), hence
TOL = 1e-9 on event times, event positions and dense samples.  The measured differences are
printed (pytest -s).
"""

import numpy as np
import pytest
from reference import float_forcing
from scipy.integrate import solve_ivp

import stickslip as ss

HORIZON = 300.0
TOL = 1e-9
RTOL, ATOL = 1e-12, 1e-13


def ivp_trajectory(osc, t_end, x0=0.0, t0=0.0):
    """Events (t, x, kind, mode) and per-segment dense outputs of eq. (6), started stuck."""
    F = float_forcing(osc)       # float(osc.forcing(tt)), bit for bit
    lam, xfk, xfs, xv = osc.lam, osc.xfk, osc.xfs, osc.xv
    t, x, v, mode = t0, x0, xv, 0
    events, segments = [], []

    def G(tt, xx):
        return -lam * xv - xx + F(tt)
    if abs(G(t, x)) > xfs:      # stuck start beyond the friction limit: released at once
        mode = 1 if G(t, x) > 0 else -1
        events.append((t, x, "stick-slip", mode))
    while t < t_end:
        if mode == 0:
            def up(tt, y):
                return G(tt, y[0]) - xfs
            def down(tt, y):
                return G(tt, y[0]) + xfs
            up.terminal = down.terminal = True
            up.direction, down.direction = 1, -1
            sol = solve_ivp(lambda tt, y: [xv], (t, t_end), [x], method="DOP853", rtol=RTOL,
                            atol=ATOL, events=[up, down], dense_output=True, max_step=0.02)
            segments.append((t, sol.t[-1], lambda tt, s=sol.sol: (s(tt)[0], xv)))
            if sol.status != 1:
                break
            hit = 0 if len(sol.t_events[0]) else 1
            t, x = sol.t_events[hit][0], sol.y_events[hit][0][0]
            mode = 1 if hit == 0 else -1
            events.append((t, x, "stick-slip", mode))
            continue
        sig = mode

        def rhs(tt, y, sig=sig):
            return [y[1], -lam * y[1] - y[0] - sig * xfk + F(tt)]

        def belt(tt, y, sig=sig):
            return sig * (y[1] - xv)
        belt.terminal, belt.direction = True, -1
        sol = solve_ivp(rhs, (t, t_end), [x, v], method="DOP853", rtol=RTOL, atol=ATOL,
                        events=[belt], dense_output=True)
        segments.append((t, sol.t[-1], lambda tt, s=sol.sol: tuple(s(tt))))
        if sol.status != 1:
            break
        t, x = sol.t_events[0][0], sol.y_events[0][0][0]
        v = xv
        g = G(t, x)
        if abs(g) <= xfs:
            mode = 0
            events.append((t, x, "slip-stick", 0))
        else:
            mode = 1 if g > 0 else -1
            events.append((t, x, "reversal", mode))
    return events, segments


def sample(segments, times):
    out = np.empty((len(times), 2))
    for i, tt in enumerate(times):
        for a, b, f in segments:
            if a <= tt <= b:
                out[i] = f(tt)
                break
    return out


CASES = {
    "paper M=3 N=5 eta=2.304": ss.Oscillator(eta=2.304, M=3, N=5),
    "damped lam=0.1": ss.Oscillator(eta=2.304, M=3, N=5, lam=0.1),
    "over-damped lam=2.5": ss.Oscillator(eta=1.0, u0=3.0, lam=2.5),
    "reversals u0=5": ss.Oscillator(eta=2.5, M=3, N=5, u0=5.0),
    "general forcing": ss.Oscillator.general(0.7, amplitudes=(1.0, 0.5, 0.3),
                                             multiples=(1, 2, 5), phases=(0.3, -1.0, 2.0),
                                             lam=0.05, xfk=1.0, xfs=1.6, xv=0.8),
}


@pytest.mark.parametrize("name", list(CASES))
def test_trajectory_vs_solve_ivp(name):
    osc = CASES[name]
    tr = ss.simulate(osc, HORIZON, dt=0.5)
    events, segments = ivp_trajectory(osc, HORIZON)
    assert [e[2] for e in events] == list(tr.events.kind)
    assert [e[3] for e in events] == list(tr.events.mode)
    dt = np.abs(np.array([e[0] for e in events]) - tr.events.time)
    dx = np.abs(np.array([e[1] for e in events]) - tr.events.x)
    # dense samples away from the events (within 1e-6 of an event the two may sit in
    # different modes, which is a time difference, already compared above)
    near = np.min(np.abs(tr.t[:, None] - tr.events.time[None, :]), axis=1) < 1e-6
    ivp = sample(segments, tr.t[~near])
    ds = max(np.max(np.abs(ivp[:, 0] - tr.x[~near])), np.max(np.abs(ivp[:, 1] - tr.v[~near])))
    print(f"{name}: {len(events)} events, max |dt| {dt.max():.1e} (first 20: "
          f"{dt[:20].max():.1e}), |dx| {dx.max():.1e}, samples {ds:.1e}")
    assert len(events) >= 40
    assert dt.max() <= TOL and dx.max() <= TOL and ds <= TOL
