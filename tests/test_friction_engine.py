"""The engine on friction laws with no closed form (issue 21): the slip by the series
method of _kernels/series.py, checked against independent methods.

* each segment of a run against a 20-digit mpmath Taylor integration (mpmath.odefun) from
  the engine's own segment start: every event time within 1e-10, and no crossing of belt
  speed sampled before it (tests/friction_reference.py);
* the laws' special cases against the Coulomb closed form: Stribeck with static = kinetic
  and Rational with delta = 0 run the series engine on a law that is Coulomb;
* a long run with many sticks against scipy's solve_ivp (DOP853, rtol 1e-12, terminal
  events on w = 0, the stick in closed form);
* H' (from the variational equation along the slip) against finite differences of H taken
  through the public API.
"""


import math

import numpy as np
import pytest
from friction_reference import LawReference, reference_run

import stickslip as ss
from stickslip.friction import Coulomb, Rational, Stribeck

CASES = {
    "stribeck unforced": ss.Oscillator(friction=Stribeck(1.0, 0.5, 0.5), u0=0.0, lam=0.05,
                                       xv=0.3),
    "stribeck gaussian viscous forced": ss.Oscillator(
        friction=Stribeck(1.0, 0.4, 0.3, shape=2.0, viscous=0.1), u0=0.6, eta=0.9, lam=0.1,
        xv=0.4),
    "rational forced M=2 N=3": ss.Oscillator(friction=Rational(1.2, 0.8), u0=0.5, eta=1.3,
                                             M=2, N=3, lam=0.2, xv=0.5),
}


@pytest.mark.parametrize("name", list(CASES))
def test_event_times_match_mpmath(name):
    osc = CASES[name]
    ev = ss.simulate(osc, t_end=25.0).events
    assert len(ev) >= 5
    ref = LawReference(osc)
    # 7 segments: mpmath takes ~3 s a segment
    kinds = ref.check_event_times(ev, min(len(ev) - 1, 7))
    assert "stick-slip" in kinds      # the tangential start of a continuous law was met


def _same_events(a, b, tol):
    assert len(a.events) == len(b.events) > 5
    assert list(a.events.kind) == list(b.events.kind)
    assert np.max(np.abs(a.events.time - b.events.time)) <= tol


@pytest.mark.parametrize("forcing", [dict(u0=0.8, eta=0.7), dict(u0=2.0, eta=1.9, M=2, N=3)])
def test_special_cases_run_as_coulomb(forcing):
    base = dict(lam=0.15, xv=0.4, **forcing)
    coul = ss.simulate(ss.Oscillator(friction=Coulomb(2.0, 2.0), **base), t_end=80.0)
    flat = ss.Oscillator(friction=Stribeck(2.0, 2.0, 0.3), **base)
    assert flat._row[22] != 0         # the series engine runs it, not the closed form
    _same_events(ss.simulate(flat, t_end=80.0), coul, 1e-12)
    _same_events(ss.simulate(ss.Oscillator(friction=Rational(2.0, 0.0), **base), t_end=80.0),
                 coul, 1e-12)
    m1 = ss.stick_slip_map(flat, 20, transient=5)
    m2 = ss.stick_slip_map(ss.Oscillator(friction=Coulomb(2.0, 2.0), **base), 20, transient=5)
    assert np.max(np.abs(m1.derivative - m2.derivative)) <= 1e-9 * np.max(np.abs(m2.derivative))


def test_long_run_matches_solve_ivp_with_many_sticks():
    osc = ss.Oscillator(friction=Stribeck(1.0, 0.5, 0.4), u0=0.4, eta=0.5, lam=0.1, xv=0.3)
    t_end = 450.0
    ref = reference_run(osc, t_end)
    ev = ss.simulate(osc, t_end=t_end, x0=0.0).events
    n = min(len(ev), len(ref))
    assert n >= 60 and sum(k == "slip-stick" for k, _ in ref[:n]) >= 25
    assert [k for k, _ in ref[:n]] == list(ev.kind[:n])
    err = np.abs(np.array([t for _, t in ref[:n]]) - ev.time[:n])
    assert err.max() <= 1e-8, err.max()


@pytest.mark.parametrize("osc", [
    ss.Oscillator(friction=Stribeck(1.0, 0.5, 0.4), u0=0.4, eta=0.5, lam=0.1, xv=0.3),
    ss.Oscillator(friction=Stribeck(1.2, 0.5, 0.3, shape=2.0, viscous=0.05), u0=0.7, eta=0.6,
                  lam=0.1, xv=0.3),
    CASES["rational forced M=2 N=3"]])
def test_map_derivative_against_finite_differences(osc):
    orbit = ss.stick_slip_map(osc, 6, transient=3)
    assert orbit.stop_reason is None and np.all(np.isfinite(orbit.derivative))
    d = 1e-6
    checked = 0
    for t, direction, der in zip(orbit.t, orbit.direction, orbit.derivative):
        nxt = []
        for t0 in (t - d, t + d):
            x0 = float(ss.core.physics.breakaway_x(osc, osc.omega * t0, int(direction)))
            ev = ss.simulate(osc, t_end=t0 + 100.0, x0=x0, t0=t0).events
            # the release at t0 itself is not the next breakaway
            later = ev.time[(ev.kind == "stick-slip") & (ev.time > t0 + 1e-9)]
            nxt.append(later[0])
        fd = (nxt[1] - nxt[0]) / (2 * d)
        assert abs(der - fd) <= 1e-5 * max(1.0, abs(fd)), (t, der, fd)
        checked += 1
    assert checked == 6


def test_lyapunov_against_two_trajectories():
    """The exponent from H' (variational equation) against the separation of two nearby
    orbits of the map, started on breakaways delta apart in time."""
    osc = CASES["rational forced M=2 N=3"]
    n = 40
    orbit = ss.stick_slip_map(osc, n + 1, transient=3)
    t, d = orbit.t[0], int(orbit.direction[0])
    delta = 1e-6
    runs = []
    for t0 in (t, t + delta):
        x0 = float(ss.core.physics.breakaway_x(osc, osc.omega * t0, d))
        ev = ss.simulate(osc, t_end=t0 + 2 * (orbit.t[-1] - t), x0=x0, t0=t0).events
        runs.append(ev.time[(ev.kind == "stick-slip") & (ev.time > t0 + 1e-9)][:n])
    sep = np.abs(runs[1] - runs[0])
    two = math.log(sep[-1] / delta) / n
    A = float(np.sum(np.log(np.abs(orbit.derivative[:n])))) / n
    assert abs(A) > 0.05 and abs(two - A) <= 1e-3 * abs(A) + 2e-4, (A, two)
