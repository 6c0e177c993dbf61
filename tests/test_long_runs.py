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


# -- issue 20: single-orbit runs in parts, so that Ctrl-C needs no compiled handler ----------
ORBIT_SYSTEMS = [PAPER, ss.Oscillator(eta=2.304, M=3, N=5, lam=0.1),
                 ss.Oscillator(eta=2.0, M=1, N=1, u0=3.0),       # slips, stops: no breakaway
                 ss.Oscillator(xv=0.0, u0=0.25)]                  # sticks for ever


def _orbit_outputs(osc):
    """Every array the four single-orbit calls return, from starts that put a release, a
    transient and dense samples across the parts' seams."""
    o = ss.stick_slip_map(osc, 2000, transient=300, x0=0.3, t0=1.7)
    ly = ss.lyapunov(osc, 1500, transient=100)
    p = ss.poincare_section(osc, 700, phase=1.0, transient=300, x0=-0.2)
    tr = ss.simulate(osc, 900.0, dt=0.05, transient=40.0, v0=0.0)
    ev = tr.events
    return [o.t, o.phi, o.x, o.direction, o.derivative, o.final_state, o.stop_reason,
            ly.running, ly.exponent, ly.error, ly.flow_exponent, ly.stop_reason,
            p.x, p.v, p.t, p.mode, p.stop_reason,
            ev.time, ev.x, ev.v, ev.kind, ev.mode, tr.t, tr.x, tr.v, tr.final, tr.start,
            tr.stop_reason]


@pytest.mark.parametrize("osc", ORBIT_SYSTEMS)
def test_runs_in_parts_are_bit_identical_to_one_call(osc, monkeypatch):
    """Parts of 1, 3 or 50 events (and as many dense samples) make, bit for bit, the run of
    one kernel call: the kernels carry their whole loop state across a seam (issue 20)."""
    from stickslip.core import _runner as R
    monkeypatch.setattr(R, "CHUNK_EVENTS", 1 << 62)
    monkeypatch.setattr(R, "CHUNK_SAMPLES", 1 << 62)
    whole = _orbit_outputs(osc)
    for part in (1, 3, 50):
        monkeypatch.setattr(R, "CHUNK_EVENTS", part)
        monkeypatch.setattr(R, "CHUNK_SAMPLES", part)
        for a, b in zip(whole, _orbit_outputs(osc), strict=True):
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=str(part))


@pytest.mark.parametrize("run, long", [
    (ss.stick_slip_map, dict(n=10, transient=10**7)),
    (ss.lyapunov, dict(n=10, transient=10**7)),
    (ss.poincare_section, dict(n=10, transient=10**7)),
    (ss.simulate, dict(t_end=4e7))],
    ids=["stick_slip_map", "lyapunov", "poincare_section", "simulate"])
def test_ctrl_c_stops_a_long_run_between_two_parts(run, long):
    """A run of several seconds (one kernel call before issue 20, which Python could only
    interrupt once it ended): a Ctrl-C during it is a KeyboardInterrupt within a second.
    The signal comes from the OS timer (SIGALRM, its handler raising KeyboardInterrupt as
    Python's SIGINT handler does), 0.5 s into the run: a thread could not run while a
    kernel call holds the interpreter."""
    import signal
    import time
    run(PAPER, **{k: min(v, 10) for k, v in long.items()})   # compiled (or loaded) first

    def ctrl_c(signum, frame):
        raise KeyboardInterrupt
    previous = signal.signal(signal.SIGALRM, ctrl_c)
    try:
        start = time.monotonic()
        signal.setitimer(signal.ITIMER_REAL, 0.5)
        with pytest.raises(KeyboardInterrupt):
            run(PAPER, **long)
        took = time.monotonic() - (start + 0.5)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert took < 1.0, f"KeyboardInterrupt {took:.2f} s after Ctrl-C"
