"""Property-based: over random valid parameters and starts, the motion never breaks
Coulomb's law between events.

* during slip in mode sigma, sigma (x' - x_v) > 0 at every dense sample: the relative
  velocity never crosses belt speed unnoticed;
* during stick, x' = x_v and the needed friction |G| = |-lam x_v - x + F(t)| <= x_fs;
* at the events: x' = x_v; slip -> stick has |G| <= x_fs, a reversal |G| > x_fs with
  sgn G the new direction, a breakaway |G| = x_fs with sgn G its direction.

G is computed here from the oscillator's forcing (NumPy), not by the engine.  The same
checks run on random Stribeck and Rational laws (x_fs = mu(0) their static limit).
"""

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import stickslip as ss
from stickslip.friction import Rational, Stribeck

# rounding level of the checks (relative to the sizes involved)
EPS_CHECK = 1e-12
HORIZON = 40.0


@st.composite
def oscillators(draw):
    friction = {
        "lam": draw(st.one_of(st.just(0.0), st.just(2.0), st.floats(0.0, 3.5))),
        "xfk": draw(st.floats(0.1, 3.0)),
        "xv": draw(st.one_of(st.floats(-2.0, -0.05), st.floats(0.05, 2.0))),
    }
    friction["xfs"] = friction["xfk"] + draw(st.floats(0.0, 2.0))
    if draw(st.booleans()):
        M, N = draw(st.integers(1, 7)), draw(st.integers(1, 7))
        g = math.gcd(M, N)
        return ss.Oscillator(eta=draw(st.floats(0.2, 3.0)), M=M // g, N=N // g,
                             u0=draw(st.floats(0.0, 3.0)), **friction)
    n = draw(st.integers(1, 3))
    return ss.Oscillator.general(
        draw(st.floats(0.2, 2.0)),
        amplitudes=draw(st.lists(st.floats(0.0, 3.0), min_size=n, max_size=n)),
        multiples=draw(st.lists(st.integers(1, 6), min_size=n, max_size=n)),
        phases=draw(st.lists(st.floats(-math.pi, math.pi), min_size=n, max_size=n)),
        **friction)


def needed(osc, t, x):
    return -osc.lam * osc.xv - x + osc.forcing(t)


@settings(max_examples=300, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(osc=oscillators(), x0=st.floats(-5.0, 5.0),
       dv=st.one_of(st.just(0.0), st.floats(-3.0, 3.0)), t0=st.floats(0.0, 50.0))
def test_friction_law_between_and_at_events(osc, x0, dv, t0):
    check_run(osc, x0, dv, t0, HORIZON)


@st.composite
def laws(draw):
    """A velocity-weakening law of issue 21, with x_fs = mu(0) its static limit."""
    static = draw(st.floats(0.1, 3.0))
    if draw(st.booleans()):
        return Rational(static, draw(st.floats(0.0, 3.0)))
    return Stribeck(static, static * draw(st.floats(0.0, 1.0)), draw(st.floats(0.05, 2.0)),
                    shape=float(draw(st.integers(1, 4))), viscous=draw(st.floats(0.0, 0.5)))


@settings(max_examples=200, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(osc=oscillators(), law=laws(), x0=st.floats(-5.0, 5.0),
       dv=st.one_of(st.just(0.0), st.floats(-3.0, 3.0)), t0=st.floats(0.0, 50.0))
def test_friction_laws_between_and_at_events(osc, law, x0, dv, t0):
    """The same checks on the laws with no closed form (the series slip, issue 21)."""
    check_run(osc.replace(friction=law), x0, dv, t0, HORIZON / 2)


def check_run(osc, x0, dv, t0, horizon):
    v0 = None if dv == 0.0 else osc.xv + dv
    tr = ss.simulate(osc, t0 + horizon, x0=x0, v0=v0, t0=t0, dt=0.01)
    ev = tr.events
    assert tr.stop_reason in (None, "permanent slip", "permanent stick")
    assert np.all(np.isfinite(tr.x)) and len(tr.t) == int(horizon / 0.01 + 1e-9) + 1
    scale = osc.xfs + abs(osc.lam * osc.xv) + float(np.max(np.abs(tr.x))) + sum(
        osc.harmonics()[0])
    tol = EPS_CHECK * scale

    # the events
    assert np.all(ev.v == osc.xv)
    G = needed(osc, ev.time, ev.x)
    stick, rev, brk = (ev.kind == k for k in ("slip-stick", "reversal", "stick-slip"))
    assert np.all(np.abs(G[stick]) <= osc.xfs + tol)
    assert np.all(np.abs(G[rev]) >= osc.xfs - tol)
    assert np.all(np.sign(G[rev]) == ev.mode[rev])
    late = brk & (ev.time > t0)          # a release at t0 may start beyond the limit
    assert np.all(np.abs(np.abs(G[late]) - osc.xfs) <= tol)
    assert np.all(np.sign(G[brk]) == ev.mode[brk])
    assert np.all(np.diff(ev.time) >= 0)

    # the dense samples: mode of the segment holding each sample
    start_mode = 0 if v0 is None else int(np.sign(dv))
    idx = np.searchsorted(ev.time, tr.t, side="right") - 1
    modes = np.append(ev.mode, start_mode)          # index -1: before the first event
    mode = modes[idx]
    # samples within 1e-9 of an event may sit on either side of it
    gap = np.min(np.abs(tr.t[:, None] - ev.time[None, :]), axis=1, initial=np.inf)
    away = gap > 1e-9
    slip = away & (mode != 0)
    rel = mode[slip] * (tr.v[slip] - osc.xv)
    assert np.all(rel > -tol), f"slip sample crosses belt speed: {rel.min():.3e}"
    stuck = away & (mode == 0)
    assert np.all(tr.v[stuck] == osc.xv)
    Gs = needed(osc, tr.t[stuck], tr.x[stuck])
    assert np.all(np.abs(Gs) <= osc.xfs + tol), f"stick beyond xfs: {np.abs(Gs).max()}"
