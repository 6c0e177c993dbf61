"""Long runs (issue 6): tau up to 1e7 with event times still accurate (phase reduction), and
stable Lyapunov exponents from long orbits.  CI-fast versions; ``python -m verification.fuzz
--heavy`` runs a continuous simulation to tau = 1e7 and exponents from 1e6 iterates."""

import math

import mpmath
import numpy as np
import pytest

import stickslip as ss
from verification.checker import check_run

PAPER = ss.Oscillator(eta=2.304, M=3, N=5)


def _exact_split(osc, t):
    """t = K T + r with T = 2 pi / omega exact (mpmath): (K, r as float)."""
    with mpmath.workdps(50):
        T = 2 * mpmath.pi / mpmath.mpf(osc.omega)
        K = mpmath.floor(mpmath.mpf(t) / T)
        return int(K), float(mpmath.mpf(t) - K * T), T


@pytest.mark.parametrize("osc", [PAPER, ss.Oscillator(eta=1.955, lam=0.01),
                                 ss.Oscillator.general(0.7, [0.4, 0.3], [2, 7], [1.0, 2.0],
                                                       lam=0.2, xfk=1.0, xfs=1.6, xv=0.5)])
@pytest.mark.parametrize("tau", [1e4, 1e7])
def test_events_near_tau_1e7_equal_those_of_the_reduced_start(osc, tau):
    """A start at tau ~ 1e7 (chaotic orbit included) gives the same map, phase for phase, as
    the start reduced exactly modulo T: what phase reduction promises."""
    K, r, T = _exact_split(osc, tau + 0.37)
    far = ss.stick_slip_map(osc, 30, transient=0, x0=0.2, t0=tau + 0.37)
    near = ss.stick_slip_map(osc, 30, transient=0, x0=0.2, t0=r)
    assert len(far) == len(near) == 30
    d = (far.phi - near.phi + math.pi) % (2 * math.pi) - math.pi
    assert np.max(np.abs(d)) < 1e-10
    np.testing.assert_allclose(far.x, near.x, rtol=0, atol=1e-10)
    with mpmath.workdps(50):
        shift = [float(mpmath.mpf(a) - mpmath.mpf(b) - K * T) for a, b in zip(far.t, near.t)]
    assert np.max(np.abs(shift)) <= 4 * np.spacing(far.t.max())      # a few ulps of tau


def test_checker_agrees_with_events_near_tau_1e7():
    """The independent checker (its own mpmath reduction of tau) on events near 1e7."""
    osc = PAPER
    t0 = 1e7 + 0.37
    tr = ss.simulate(osc, t0 + 60.0, x0=0.2, t0=t0)
    res = check_run(osc, tr, x0=0.2, t0=t0)
    assert len(tr.events) > 10
    assert res.ok, res.notes[:3]
    assert res.max_time_error < 1e-8                     # ulp(1e7) = 1.9e-9


def test_periodic_orbit_stays_on_itself_for_a_long_run():
    """A stable period-5 orbit (M = N = 1, eta = 1.955): after tau ~ 1e5 of continuous
    simulation the breakaway phases still repeat the early ones to 1e-10."""
    osc = ss.Oscillator(eta=1.955)
    early = ss.stick_slip_map(osc, 10, transient=2000)
    late = ss.stick_slip_map(osc, 10, transient=2000 + 15_000)
    assert late.t[0] > 1e5
    d = np.abs((late.phi[:, None] - early.phi[None, :] + math.pi) % (2 * math.pi) - math.pi)
    assert np.max(d.min(axis=1)) < 1e-10


def test_exponent_from_long_orbit_is_stable():
    """2e5 iterates at Fig. 4b: the running mean settles (paper: 0.051)."""
    res = ss.lyapunov(PAPER, n=200_000, transient=500)
    assert res.stop_reason is None and res.n == 200_000
    assert 0.045 < res.exponent < 0.056
    half = res.running[100_000]
    assert abs(res.exponent - half) < 3e-3
    other = ss.lyapunov(PAPER, n=200_000, transient=500, x0=0.3, t0=1.1)
    assert abs(other.exponent - res.exponent) < 3e-3


@pytest.mark.parametrize("osc", [PAPER, ss.Oscillator(eta=2.304, M=3, N=5, lam=0.1)])
@pytest.mark.parametrize("v0", [None, 0.0])
def test_long_simulation_makes_exactly_the_map_breakaways(osc, v0):
    """simulate() fills its event buffer in chunks (8192 events first) and continues from the
    engine state and what the next segment takes over; the breakaways of one long trajectory
    must be, bit for bit, those of stick_slip_map (one kernel call), across the chunk seam
    and through the chaos.  Starting stuck or slipping puts a slip-to-stick or a breakaway at
    the seam.  (A stick forgets a perturbation of its start below the resolution of the
    breakaway time, so this catches a seam that is wrong by more than rounding.)"""
    orbit = ss.stick_slip_map(osc, 6000, transient=0, v0=v0)
    traj = ss.simulate(osc, orbit.t[-1] + 1.0, v0=v0)
    breakaways = traj.events.time[traj.events.kind == "stick-slip"]
    assert len(traj.events.time) > 8192              # past the first seam
    np.testing.assert_array_equal(breakaways[:6000], orbit.t)
