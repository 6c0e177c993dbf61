"""Extreme regimes (issue 6), each checked by the independent checker and, where the limit is
known, against it: eta -> 0 and eta = 100, forcing so large the mass never sticks, lam -> 2
from both sides and lam = 2, lam >> 2, x_fs = x_fk (Mueller: no chaos), x_v < 0 and x_v = 0,
resonance eta = 1 with lam = 0 and eta within 1e-9 of it."""

import math
from collections import Counter

import numpy as np
import pytest

import stickslip as ss
from verification.checker import check_run


def checked(osc, t_end, max_events=400, **start):
    tr = ss.simulate(osc, t_end, max_events=max_events, **start)
    res = check_run(osc, tr, **start)
    assert res.ok, (res.verdicts(), res.notes[:3])
    assert res.max_time_error < 1e-11
    return tr


def free_cycle_period(xfk=2.5, xfs=4.0, xv=1.0):
    """Period of the free (u0 = 0, lam = 0) stick-slip limit cycle, by hand.

    Stuck on the belt (x_v > 0) the mass moves forwards until G = -x = -x_fs: breakaway at
    x = x_fs backwards; slip x'' + x = x_fk, i.e. X = x - x_fk rotates from (x_fs - x_fk, x_v)
    until x' = x_v again, at t_s = 2 pi - 2 acos(x_v/R); then stick until x = x_fs again,
    for (x_fs - x_s)/x_v.
    """
    X0, V0 = xfs - xfk, xv
    R = math.hypot(X0, V0)
    t_s = 2 * math.pi - 2 * math.acos(xv / R)
    x_s = xfk + X0 * math.cos(t_s) + V0 * math.sin(t_s)
    return t_s + (xfs - x_s) / xv


def test_free_cycle_by_hand_is_the_engine_u0_zero_cycle():
    orbit = ss.stick_slip_map(ss.Oscillator(u0=0.0), 5, transient=2)
    np.testing.assert_allclose(np.diff(orbit.t), free_cycle_period(), rtol=0, atol=1e-12)


@pytest.mark.parametrize("eta", [1e-2, 1e-3, 1e-4])
def test_very_slow_forcing_tends_to_the_free_cycle(eta):
    """eta -> 0: F is constant over a cycle, which only shifts x: the free cycle's period."""
    osc = ss.Oscillator(eta=eta)
    tr = checked(osc, 150.0)
    t = tr.events.time[tr.events.kind == "stick-slip"]
    P0 = free_cycle_period()
    assert np.max(np.abs(np.diff(t) - P0)) < 30 * eta * P0


@pytest.mark.parametrize("u0", [0.5, 3.0, 30.0])
def test_fast_forcing_eta_100(u0):
    tr = checked(ss.Oscillator(eta=100.0, u0=u0), 40.0)
    assert len(tr.events) > 5


def test_forcing_so_large_the_mass_never_sticks():
    osc = ss.Oscillator(eta=1.3, u0=50.0, lam=0.5)
    tr = checked(osc, 100.0)
    kinds = Counter(tr.events.kind[1:].tolist())          # after the release at t = 0
    assert set(kinds) == {"reversal"} and kinds["reversal"] > 20
    orbit = ss.stick_slip_map(osc, 3, transient=0)        # no breakaway: bounded, reported
    assert len(orbit) == 0 and orbit.stop_reason is not None


@pytest.mark.parametrize("eps", [1e-6, 1e-9, 1e-12])
def test_critical_damping_is_continuous_from_both_sides(eps):
    base = dict(u0=1.0, eta=0.8, xv=0.3)
    lo, mid, hi = (checked(ss.Oscillator(lam=lam, **base), 60.0).events
                   for lam in (2 - eps, 2.0, 2 + eps))
    n = min(len(lo), len(mid), len(hi))
    assert n > 10
    for other in (lo, hi):
        assert (other.kind[:n] == mid.kind[:n]).all()
        np.testing.assert_allclose(other.time[:n], mid.time[:n], rtol=0, atol=1e3 * eps)


@pytest.mark.parametrize("lam", [20.0, 1e3])
def test_heavy_over_damping(lam):
    osc = ss.Oscillator(lam=lam, u0=2.0, eta=0.3, xv=0.01)
    tr = checked(osc, 100.0, x0=3.0, v0=-2.0)
    assert np.all(np.isfinite(tr.final[1:3]))


@pytest.mark.parametrize("M, N, eta", [(3, 5, 0.9), (3, 5, 1.7), (1, 1, 1.96), (1, 1, 1.97),
                                       (1, 3, 1.0)])
def test_equal_friction_coefficients_give_no_chaos(M, N, eta):
    """Mueller (1995): x_fs = x_fk admits no chaos, so the map's exponent is <= 0."""
    res = ss.lyapunov(ss.Oscillator(eta=eta, M=M, N=N, xfs=2.5, xfk=2.5), n=2000,
                      transient=300)
    assert res.stop_reason is None and res.n == 2000
    assert res.exponent <= 1e-3


def test_paper_parameters_with_different_friction_are_chaotic_for_contrast():
    res = ss.lyapunov(ss.Oscillator(eta=2.304, M=3, N=5), n=2000, transient=300)
    assert res.exponent > 0.02


@pytest.mark.parametrize("xv", [-1.0, -0.2])
def test_negative_belt_speed(xv):
    tr = checked(ss.Oscillator(eta=2.304, M=3, N=5, xv=xv), 80.0)
    assert {"stick-slip", "slip-stick"} <= set(tr.events.kind.tolist())


def test_belt_at_rest_weak_forcing_is_permanent_stick():
    tr = ss.simulate(ss.Oscillator(xv=0.0, u0=0.25), 1e3)
    assert len(tr.events) == 0 and tr.stop_reason == "permanent stick"


def test_belt_at_rest_strong_forcing_breaks_away_at_eq19():
    osc = ss.Oscillator(xv=0.0, eta=2.304, M=3, N=5, u0=2.5)
    tr = checked(osc, 80.0)
    ba = (tr.events.kind == "stick-slip") & (tr.events.time > 0)   # not the release at t0
    assert ba.sum() > 5
    x19 = -osc.lam * osc.xv - tr.events.mode[ba] * osc.xfs + osc.forcing(tr.events.time[ba])
    np.testing.assert_allclose(tr.events.x[ba], x19, rtol=0, atol=1e-12)


@pytest.mark.parametrize("start", [dict(), dict(x0=1.0, v0=3.0)])
def test_resonance_is_continuous_across_eta_1(start):
    """lam = 0: the harmonic at Omega = 1 has a secular response; eta within 1e-9 of 1 must
    give the same motion to ~1e-9 times the time elapsed (no cancellation of huge terms)."""
    base = dict(u0=0.5, xfk=0.5, xfs=0.8, xv=0.2)
    runs = [checked(ss.Oscillator(eta=eta, **base), 60.0, **start).events
            for eta in (1 - 1e-9, 1.0, 1 + 1e-9)]
    n = min(len(r) for r in runs)
    assert n > 10
    for other in (runs[0], runs[2]):
        assert (other.kind[:n] == runs[1].kind[:n]).all()
        np.testing.assert_allclose(other.time[:n], runs[1].time[:n], rtol=0, atol=1e-6)


def test_undamped_resonance_slip_grows_secularly():
    """Slip at exact resonance from rest with no friction change for a long time: the
    amplitude grows like u0 t / 2 (checked by the checker's own propagation)."""
    osc = ss.Oscillator.general(1.0, [0.1], [1], lam=0.0, xfk=0.0, xfs=0.0, xv=-50.0)
    tr = checked(osc, 200.0, x0=0.0, v0=0.0)
    assert len(tr.events) == 0
    assert abs(tr.final[1] - 0.05 * 200.0 * math.sin(200.0)) < 1e-9
