"""Constructed grazing cases (issue 6): each classified correctly, and a 1e-14 perturbation
on either side behaves as the exact solution says.

1. slip, relative velocity touching zero tangentially: undamped free slip (lam = 0, F = 0,
   x_v = -1) from x0 = -x_fk + R, v0 = 0 has v = -R sin t, which touches x_v = -1 at t = pi/2
   exactly when R = 1.  R = 1 + 1e-14 crosses (stick at t = asin(1/R)), R = 1 - 1e-14 never
   reaches the belt speed (slip for ever).  At the touch |G| = x_fk <= x_fs: a stick.
2. stick, needed friction touching +x_fs (and -x_fs) tangentially: the start is built so that
   G(t) = -lam x_v - x(t) + F(t) has a maximum (minimum) exactly x_fs (-x_fs) at t*.  Shifting
   x0 by -+1e-14 moves that extremum by +-1e-14: beyond x_fs it breaks away near t*, inside it
   stays stuck past t*.  At the exact touch the engine applies eq. (14), |G| = x_fs: breakaway.
3. a reversal arbitrarily close to a stick: undamped free slip reaching x' = x_v with needed
   friction G*; with x_fs = G* -+ d it must reverse (|G| > x_fs) or stick (|G| <= x_fs) for
   every d down to 1e-14.
"""

import math

import mpmath
import pytest

import stickslip as ss

XFK, XFS = 2.5, 4.0


# -------------------------------------------------------------- 1. slip tangency
def _slip_touch(dR):
    osc = ss.Oscillator(u0=0.0, xv=-1.0, xfk=XFK, xfs=XFS)
    return ss.simulate(osc, 6.0, x0=-XFK + 1.0 + dR, v0=0.0)


def test_slip_touching_belt_speed_sticks():
    tr = _slip_touch(0.0)
    assert tr.events.kind[0] == "slip-stick"
    assert abs(tr.events.time[0] - math.pi / 2) < 1e-6        # a double root: sqrt(eps)
    assert abs(tr.events.x[0] - (-XFK - (tr.events.time[0] - math.pi / 2))) < 1e-12


def test_slip_crossing_belt_speed_by_1e_14_sticks_at_the_first_crossing():
    dR = 1e-14
    tr = _slip_touch(dR)
    R = mpmath.mpf(-XFK + 1.0 + dR) + XFK                      # the R the start really has
    t1 = float(mpmath.asin(1 / R))
    assert tr.events.kind[0] == "slip-stick"
    assert abs(tr.events.time[0] - t1) < 1e-8                  # condition number 1/sqrt(dR)
    assert tr.events.time[0] < math.pi / 2 - 1e-7


def test_slip_missing_belt_speed_by_1e_14_never_sticks():
    tr = _slip_touch(-1e-14)
    assert len(tr.events) == 0
    assert tr.stop_reason in ("permanent slip", None)
    assert tr.final[2] > -1.0


# -------------------------------------------------------------- 2. stick tangency
def _stick_touch(s, dx0, xv=0.3, lam=0.2, a=1.0):
    """Stuck start with G having an extremum s*x_fs exactly at t* (shifted by -s*dx0)."""
    osc = ss.Oscillator.general(1.0, [a], [1], [0.0], lam=lam, xfk=XFK, xfs=XFS, xv=xv)
    with mpmath.workdps(40):
        # G' = -xv - a sin t = 0; a maximum (s=+1) has cos t > 0, a minimum cos t < 0
        base = -mpmath.asin(mpmath.mpf(xv) / a)
        ts = base + 2 * mpmath.pi if s > 0 else mpmath.pi - base
        t0 = ts - 2
        x_star = -lam * mpmath.mpf(xv) + a * mpmath.cos(ts) - s * XFS
        x0 = x_star - mpmath.mpf(xv) * (ts - t0)
    osc_ts, start = float(ts), dict(x0=float(x0) + dx0, t0=float(t0))
    return osc, osc_ts, start


@pytest.mark.parametrize("s", [1, -1])
def test_needed_friction_touching_xfs_breaks_away_per_eq14(s):
    osc, ts, start = _stick_touch(s, 0.0)
    tr = ss.simulate(osc, ts + 3.0, max_events=3, **start)
    assert tr.events.kind[0] == "stick-slip" and tr.events.mode[0] == s
    assert abs(tr.events.time[0] - ts) < 1e-6


@pytest.mark.parametrize("s", [1, -1])
def test_needed_friction_beyond_xfs_by_1e_14_breaks_away(s):
    osc, ts, start = _stick_touch(s, -s * 1e-14)          # |G| peaks 1e-14 above x_fs
    tr = ss.simulate(osc, ts + 3.0, max_events=3, **start)
    assert tr.events.kind[0] == "stick-slip" and tr.events.mode[0] == s
    assert abs(tr.events.time[0] - ts) < 1e-6


@pytest.mark.parametrize("s", [1, -1])
def test_needed_friction_short_of_xfs_by_1e_14_stays_stuck(s):
    osc, ts, start = _stick_touch(s, s * 1e-14)           # |G| peaks 1e-14 below x_fs
    tr = ss.simulate(osc, ts + 0.5, max_events=3, **start)
    assert len(tr.events) == 0, tr.events
    assert tr.final[3] == 0                                # still stuck after t*


@pytest.mark.parametrize("s", [1, -1])
def test_stick_tangency_with_xv_zero(s):
    """x_v = 0: G = -x0 + a cos t, a periodic touch; +-1e-14 decides stick for ever."""
    a = 1.0
    osc = ss.Oscillator.general(1.0, [a], [1], xv=0.0, xfk=XFK, xfs=XFS)
    x0 = s * (a - XFS)
    stuck = ss.simulate(osc, 20.0, x0=x0 + s * 1e-14, t0=1.0)
    assert len(stuck.events) == 0 and stuck.stop_reason == "permanent stick"
    free = ss.simulate(osc, 20.0, x0=x0 - s * 1e-14, t0=1.0, max_events=2)
    t_touch = 2 * math.pi if s > 0 else math.pi
    assert free.events.kind[0] == "stick-slip" and free.events.mode[0] == s
    assert abs(free.events.time[0] - t_touch) < 1e-6


# -------------------------------------------------------------- 3. reversal vs stick
def _reversal_start():
    """Free undamped slip with x' < x_v = 1 reaching x' = x_v at x ~ -4 one time unit later."""
    X, V = -XFS - XFK, 1.0                                  # relative to the centre x_c = x_fk
    x0 = XFK + X * math.cos(1) - V * math.sin(1)
    v0 = X * math.sin(1) + V * math.cos(1)
    with mpmath.workdps(40):
        X0, V0 = mpmath.mpf(x0) - XFK, mpmath.mpf(v0)
        t = mpmath.findroot(lambda t: -X0 * mpmath.sin(t) + V0 * mpmath.cos(t) - 1, 1.0)
        G = -(XFK + X0 * mpmath.cos(t) + V0 * mpmath.sin(t))  # G = -x (lam = 0, F = 0)
    return x0, v0, float(t), G


@pytest.mark.parametrize("d", [1e-3, 1e-8, 1e-12, 1e-14])
def test_reversal_arbitrarily_close_to_a_stick(d):
    x0, v0, t_ev, G = _reversal_start()
    assert 3.9 < G < 4.1
    for sign, kind in ((-1, "reversal"), (1, "slip-stick")):
        xfs = float(G + sign * d)
        assert (abs(G) > xfs) == (kind == "reversal")       # the exact decision
        osc = ss.Oscillator(u0=0.0, xv=1.0, xfk=XFK, xfs=xfs)
        tr = ss.simulate(osc, 1.5, x0=x0, v0=v0, max_events=2)
        assert tr.events.kind[0] == kind, (d, sign)
        assert abs(tr.events.time[0] - t_ev) < 1e-13
        if kind == "reversal":
            assert tr.events.mode[0] == 1                  # G > 0: slip forwards
