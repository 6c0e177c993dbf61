"""Analytic special cases: the free stick-slip limit cycle (u0 = 0), exact resonance
(lam = 0, eta = 1), continuity through resonance and through critical damping, and motions
that provably never switch again.
"""

import math

import numpy as np
import pytest
from reference import Reference  # tests/ is on sys.path (pytest prepend import mode)

import stickslip as ss


# -- u0 = 0, lam = 0: the free stick-slip limit cycle ---------------------------------------
def free_cycle(xfk, xfs, xv):
    """Closed form of the free cycle (lam = 0, u0 = 0), belt speed xv > 0.

    Stick: x = x0 + xv t, G = -x; breakaway when G = -xfs, i.e. at x_b = xfs, into slip
    with x' < xv (direction -1), where x'' + x = xfk.  From (x_b, xv):
        x - xfk = R sin(s + a),  x' = R cos(s + a),  R cos a = xv,  R sin a = xfs - xfk,
    so x' = xv again at s = 2 pi - 2a, at x_s = xfk - (xfs - xfk) = 2 xfk - xfs, where
    |G| = |xfs - 2 xfk| <= xfs: it sticks, and rides the belt back to x_b in
    (x_b - x_s)/xv = 2 (xfs - xfk)/xv.
    Returns (period, slip time, breakaway x, stick x).
    """
    a = math.atan2(xfs - xfk, xv)
    slip = 2 * math.pi - 2 * a
    return slip + 2 * (xfs - xfk) / xv, slip, xfs, 2 * xfk - xfs


@pytest.mark.parametrize("xfk, xfs, xv", [(2.5, 4.0, 1.0), (1.0, 1.2, 0.3), (0.5, 3.0, 2.0),
                                          (2.0, 2.0 + 1e-3, 1.0)])
def test_free_limit_cycle(xfk, xfs, xv):
    period, slip, xb, xs = free_cycle(xfk, xfs, xv)
    for sign in (1, -1):       # a belt moving the other way mirrors the cycle
        osc = ss.Oscillator(u0=0.0, xfk=xfk, xfs=xfs, xv=sign * xv, eta=0.77)
        orbit = ss.stick_slip_map(osc, 30, transient=0)
        assert orbit.stop_reason is None and len(orbit) == 30
        # first breakaway from x = 0 stuck: ride to x = sign * xfs
        assert orbit.t[0] == pytest.approx(xfs / xv, rel=1e-14)
        np.testing.assert_allclose(np.diff(orbit.t), period, rtol=0, atol=1e-12)
        np.testing.assert_allclose(orbit.x, sign * xb, rtol=0, atol=1e-13)
        assert np.all(orbit.direction == -sign)
        # autonomous: a shift of one breakaway shifts the next by the same amount
        np.testing.assert_allclose(orbit.derivative, 1.0, rtol=0, atol=1e-10)
        tr = ss.simulate(osc, orbit.t[3] + 1e-9)
        stick = tr.events.of_kind("slip-stick")
        np.testing.assert_allclose(stick.x, sign * xs, atol=1e-12)
        brk = tr.events.of_kind("stick-slip").time
        np.testing.assert_allclose(stick.time - brk[:len(stick)], slip, atol=1e-12)


@pytest.mark.parametrize("lam", [0.05, 0.1, 0.3, 1.0])
def test_free_cycle_damped_vs_reference(lam):
    """u0 = 0 with damping: breakaway at x = xfs - lam xv; the next breakaway from the
    reference.  With enough damping the free oscillation decays before its velocity gets
    back to belt speed (its energy only decreases, so it never will): permanent slip."""
    osc = ss.Oscillator(u0=0.0, lam=lam)
    orbit = ss.stick_slip_map(osc, 10, transient=0)
    assert orbit.t[0] == pytest.approx((osc.xfs - lam * osc.xv) / osc.xv, rel=1e-14)
    ref = Reference(osc)
    x, v = ref.breakaway_state(orbit.t[0], -1)
    if ref.next_event(orbit.t[0], x, v, -1) is None:
        assert orbit.stop_reason == "permanent slip" and len(orbit) == 1
        return
    t1, d, kinds = ref.next_breakaway(orbit.t[0], -1)
    period = float(t1) - orbit.t[0]
    assert orbit.stop_reason is None
    np.testing.assert_allclose(np.diff(orbit.t), period, atol=1e-12)
    np.testing.assert_allclose(orbit.x, osc.xfs - lam * osc.xv, atol=1e-13)
    np.testing.assert_allclose(orbit.derivative, 1.0, atol=1e-10)
    assert kinds == ("slip-stick", "stick-slip") and d == -1


# -- lam = 0, eta = 1: exact resonance --------------------------------------------------------
def secular(t, t0, x0, v0, sig, u0, xfk):
    """Slip under 2 u0 cos(t) with lam = 0 (eta = 1, M = N = 1): x'' + x = -sig xfk + 2u0 cos t.
    Particular solution u0 (t - t0) sin t (the secular term), plus the free part that
    matches x(t0) = x0, x'(t0) = v0."""
    u = t - t0
    A = x0 + sig * xfk
    B = v0 - u0 * math.sin(t0)
    x = -sig * xfk + A * np.cos(u) + B * np.sin(u) + u0 * u * np.sin(t)
    v = -A * np.sin(u) + B * np.cos(u) + u0 * (np.sin(t) + u * np.cos(t))
    return x, v


RES_START = {"x0": 0.3, "v0": 2.0, "t0": 0.4}


def resonant_osc(eta=1.0):
    # a fast belt (xv = -60): the slip x' > xv lasts while the secular amplitude grows
    return ss.Oscillator(eta=eta, u0=0.25, xv=-60.0, xfk=0.5, xfs=0.8)


def test_exact_resonance_secular_solution():
    osc = resonant_osc()
    tr = ss.simulate(osc, 200.0, dt=0.25, **RES_START)
    assert len(tr.events) == 0 and tr.stop_reason is None
    x, v = secular(tr.t, RES_START["t0"], RES_START["x0"], RES_START["v0"], 1, 0.25, 0.5)
    # the secular term dominates by the end: the motion really is resonant
    assert np.abs(tr.x[-40:]).max() > 40.0
    scale = 1 + np.abs(x) + np.abs(v)
    assert np.max(np.abs(tr.x - x) / scale) <= 1e-13
    assert np.max(np.abs(tr.v - v) / scale) <= 1e-13


@pytest.mark.parametrize("delta", [1e-9, -1e-9, 1e-12, -1e-15])
def test_continuity_near_resonance(delta):
    """eta = 1 + delta: the motion differs from the secular one by O(delta u0 t^2), not by
    the O(eps beta) of a split that cancels two beta-sized terms (beta = 1/|1 - eta^2|)."""
    t_end = 200.0
    tr0 = ss.simulate(resonant_osc(), t_end, dt=0.5, **RES_START)
    tr = ss.simulate(resonant_osc(1.0 + delta), t_end, dt=0.5, **RES_START)
    assert len(tr.events) == 0
    bound = 0.25 * abs(delta) * tr.t ** 2 * 2 + 1e-13 * (1 + np.abs(tr0.x) + np.abs(tr0.v))
    assert np.all(np.abs(tr.x - tr0.x) <= bound)
    assert np.all(np.abs(tr.v - tr0.v) <= bound + 0.25 * abs(delta) * tr.t * 4)


@pytest.mark.parametrize("delta", [1e-9, -1e-9, 1e-12, -1e-12])
def test_continuity_across_critical_damping(delta):
    """lam = 2 +- delta: events and samples move by O(delta) (three different closed forms
    of the free motion meet at lam = 2)."""
    base = ss.Oscillator(eta=1.2, u0=3.0, lam=2.0)
    # (x0 = 0 would start exactly on the threshold G = -2 + 6 = xfs, where lam = 2 - delta
    # is released at once and lam = 2 is not: both right, but not continuous)
    tr0 = ss.simulate(base, 60.0, x0=0.5, dt=0.1)
    tr = ss.simulate(base.replace(lam=2.0 + delta), 60.0, x0=0.5, dt=0.1)
    assert len(tr0.events) > 20 and list(tr.events.kind) == list(tr0.events.kind)
    assert np.max(np.abs(tr.events.time - tr0.events.time)) <= 100 * abs(delta) + 1e-13
    assert np.max(np.abs(tr.x - tr0.x)) <= 100 * abs(delta) + 1e-13


# -- motions that never switch again ------------------------------------------------------
def test_permanent_slip_over_damped_free():
    """u0 = 0, lam = 3: after the breakaway the velocity relaxes monotonically towards 0 < xv,
    so it never returns to belt speed: permanent slip, proved and reported."""
    osc = ss.Oscillator(u0=0.0, lam=3.0)
    orbit = ss.stick_slip_map(osc, 5, transient=0)
    assert orbit.stop_reason == "permanent slip" and len(orbit) == 1
    tr = ss.simulate(osc, 500.0, dt=1.0)
    assert tr.stop_reason == "permanent slip" and list(tr.events.kind) == ["stick-slip"]
    # the closed form carries the samples to t_end: x -> xfk (the slip equilibrium)
    assert len(tr.t) == 501 and abs(tr.x[-1] - osc.xfk) < 1e-12
    assert np.all(tr.v[tr.t > 1.0] < osc.xv)


def test_permanent_stick_still_belt():
    """xv = 0 and |x0| + sum |a| < xfs: the needed friction never reaches xfs."""
    osc = ss.Oscillator(u0=0.5, xv=0.0, eta=1.3, M=2, N=3)
    tr = ss.simulate(osc, 100.0, x0=1.0, dt=1.0)
    assert tr.stop_reason == "permanent stick" and len(tr.events) == 0
    assert np.all(tr.x == 1.0) and np.all(tr.v == 0.0)
    assert ss.stick_slip_map(osc, 3, x0=1.0).stop_reason == "permanent stick"
