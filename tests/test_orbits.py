"""Periodic orbits of H: find_orbit and periodic_orbits against independent checks.

The independent side uses only the core engine (map_batch / stick_slip_map started at a
breakaway) and methods written here: a brute-force scan of R on a fine grid with vectorised
bisection, re-simulation of every orbit, and finite differences of H^p.
"""

import math

import numpy as np
import pytest

from stickslip import Oscillator, find_orbit, periodic_orbits, stick_slip_map
from stickslip.core.maps import map_batch

TWO_PI = 2 * math.pi
HYST = Oscillator(eta=2.45, M=1, N=3)      # inside the hysteresis loop of Fig. 3(b)
RICH = Oscillator(eta=1.5, M=1, N=1)       # orbits of period 1, 2 and 3


def wrap(a):
    return np.pi - np.mod(np.pi - np.asarray(a), TWO_PI)


def breakaway_states(osc, phi, d):
    """Engine start states at the breakaways (phi, d): eq. 19, on the belt, slip mode d."""
    phi = np.asarray(phi, float)
    d = np.broadcast_to(d, phi.shape).astype(float)
    tau = phi / osc.omega
    x = -osc.lam * osc.xv - d * osc.xfs + osc.forcing(tau)
    return np.stack([np.zeros_like(phi), tau, x, np.full_like(phi, osc.xv), d], axis=1)


def brute_residual(osc, phi, d, p):
    """R = wrap(H^p(phi) - phi) through map_batch (nan where it does not close in d)."""
    phi = np.asarray(phi, float)
    rows = np.repeat(osc.row[None], len(phi), axis=0)
    orb = map_batch(rows, p, 0, breakaway_states(osc, phi, d))
    ok = (orb.count == p) & (orb.direction[:, p - 1] == d)
    return np.where(ok, wrap(orb.phi[:, p - 1] - phi), np.nan)


def brute_roots(osc, p, d, grid=None):
    """Every sign change of R on a grid (default: 40 000 points on the circle), bisected
    (all at once) to 1e-13; a bracket whose |R| stays large is a jump of H, not a root."""
    grid = np.linspace(0, TWO_PI, 40_001) if grid is None else grid
    r = brute_residual(osc, grid, d, p)
    ch = np.isfinite(r[:-1]) & np.isfinite(r[1:]) & (np.sign(r[:-1]) != np.sign(r[1:])) \
        & (np.abs(r[:-1] - r[1:]) < np.pi)
    a, b, ra = grid[:-1][ch], grid[1:][ch], r[:-1][ch]
    for _ in range(50):
        m = 0.5 * (a + b)
        rm = brute_residual(osc, m, d, p)
        left = np.sign(rm) == np.sign(ra)
        a, ra = np.where(left, m, a), np.where(left, rm, ra)
        b = np.where(left, b, m)
    m = 0.5 * (a + b)
    return np.sort(m[np.abs(brute_residual(osc, m, d, p)) < 1e-9])


def test_find_orbit_is_the_attractor():
    att = stick_slip_map(HYST, 4, transient=3000)
    orb = find_orbit(HYST, period=1)
    assert orb.period == 1 and orb.residual <= 1e-12
    assert abs(wrap(orb.phi[0] - att.phi[-1])) < 1e-10
    assert orb.direction[0] == att.direction[-1]
    assert orb.x[0] == pytest.approx(att.x[-1], abs=1e-9)
    # the engine's own H' on the attractor
    assert orb.multiplier == pytest.approx(att.derivative[-2], rel=1e-9)
    assert orb.stable and orb.signature == ("slip-", "stick")
    assert orb.forcing_periods == 1
    # from a rough guess of the same orbit
    again = find_orbit(HYST, phi=orb.phi[0] + 0.05, period=1, direction=-1)
    assert abs(wrap(again.phi[0] - orb.phi[0])) < 1e-11


@pytest.mark.parametrize("p", [1, 2, 3])
def test_periodic_orbits_are_all_found(p):
    """Same count and positions as a brute-force scan of R^p (which also finds the points
    of the orbits whose minimal period divides p)."""
    found = {d: [] for d in (1, -1)}
    for q in range(1, p + 1):
        if p % q == 0:
            for o in periodic_orbits(RICH, period=q):
                assert o.period == q
                for phi, d in zip(o.phi, o.direction):
                    found[int(d)].append(phi)
    total = 0
    for d in (1, -1):
        brute = brute_roots(RICH, p, d)
        mine = np.sort(found[d])
        assert len(mine) == len(brute), (d, mine, brute)
        assert np.all(np.abs(wrap(mine - brute)) < 1e-9)
        total += len(brute)
    assert total > 0


def all_orbits():
    return [o for p in (1, 2, 3) for o in periodic_orbits(RICH, period=p)] + \
        periodic_orbits(HYST, period=1)


def test_each_orbit_closes_under_stick_slip_map():
    orbits = all_orbits()
    assert len(orbits) >= 8 and any(not o.stable for o in orbits)
    for o in orbits:
        osc, p = o.osc, o.period
        # stuck on the belt a little before the breakaway, where it must arrive (eq. 19):
        # the engine finds that breakaway, then p more
        delta = 1e-3
        tau0 = o.phi[0] / osc.omega
        m = stick_slip_map(osc, p + 1, transient=0, x0=float(o.x[0] - osc.xv * delta),
                           t0=float(tau0 - delta))
        assert len(m.phi) == p + 1
        assert np.all(np.abs(wrap(m.phi - np.append(o.phi, o.phi[0]))) < 1e-12), o
        assert np.array_equal(m.direction, np.append(o.direction, o.direction[0]))
        assert np.allclose(m.x, np.append(o.x, o.x[0]), atol=1e-12)
        assert o.residual <= 1e-12
        lifted = osc.omega * (m.t[p] - m.t[0])
        assert abs(lifted - TWO_PI * o.forcing_periods) < 1e-9


def test_multipliers_against_finite_differences():
    for o in all_orbits():
        h = 1e-7
        rp = brute_residual(o.osc, [o.phi[0] + h], o.direction[0], o.period)[0]
        rm = brute_residual(o.osc, [o.phi[0] - h], o.direction[0], o.period)[0]
        fd = (rp - rm) / (2 * h) + 1.0
        assert fd == pytest.approx(o.multiplier, rel=1e-5, abs=1e-6), o


def test_an_unstable_orbit_departs_at_the_rate_m():
    unstable = [o for o in periodic_orbits(HYST, period=1) if not o.stable]
    assert unstable
    for o in unstable:
        eps = 1e-10
        st = breakaway_states(o.osc, np.array([o.phi[0] + eps]), o.direction[0])
        orb = map_batch(o.osc.row[None], 3, 0, st)
        dev = wrap(orb.phi[0] - o.phi[0])
        expect = eps * o.multiplier ** np.arange(1, 4)
        assert dev == pytest.approx(expect, rel=1e-3)


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match="period"):
        find_orbit(HYST, phi=1.0, period=0)
    with pytest.raises(ValueError, match="period"):
        periodic_orbits(HYST, period=-1)
    with pytest.raises(ValueError, match="direction"):
        find_orbit(HYST, phi=1.0, period=1, direction=0)
    with pytest.raises(ValueError, match="phi"):
        find_orbit(HYST, phi=float("nan"), period=1, direction=-1)
    # no orbit starts with x' > x_v here: Newton cannot converge, the error gives |R|
    with pytest.raises(ValueError, match=r"did not converge.*\|R\| = "):
        find_orbit(HYST, phi=1.0, period=1, direction=1)
    with pytest.raises(ValueError, match="n_grid"):
        periodic_orbits(HYST, period=1, n_grid=3)
