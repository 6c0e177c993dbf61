"""A branch end at a tangent breakaway (G' = 0 at a breakaway, H' unbounded), located on its
defining system, checked by brute force on either side.

Independent side: ``simulate`` (the core engine's dense driver, not the orbit walk) from a
breakaway at phase phi_b, the p-th stick after it continued in closed form to the return
time phi_b + 2 pi K, its needed friction G there; a grid scan with bisection in phi_b (not
in the parameter, as the solver does) finds where d G = x_fs, i.e. the closing orbit.  It
is a real breakaway (the stick reaches x_fs rising, d G' > 0) on the side the branch comes
from, and not on the other (d G' < 0: the stick would have broken away before, so the
orbit does not exist).
"""

import math

import numpy as np
import pytest

from stickslip import Oscillator, continuation, periodic_orbits, simulate

HYST = Oscillator(eta=2.45, M=1, N=3)
#: (start, its orbit's phase (of periodic_orbits), parameter, bounds): period-1 branches
#: that end where a breakaway becomes tangent
CASES = {"xv": (HYST, 0.86, "xv", (0.3, 1.4)),
         "eta": (Oscillator(eta=2.5, M=1, N=1), 1.09, "eta", (2.3, 3.0))}


def forcing_slope(osc, tau):
    """F'(tau) from the harmonics."""
    amps, mults, phases = osc.harmonics()
    return sum(-a * n * osc.omega * math.sin(n * osc.omega * tau + p)
               for a, n, p in zip(amps, mults, phases))


def excess(osc, phi_b, d, p, K):
    """d G - x_fs at K forcing periods after a breakaway (phi_b, d), G of the stick that
    follows the (p - 1)-th breakaway after it (simulate, then the stick's closed form)."""
    t0 = phi_b / osc.omega
    x0 = -osc.lam * osc.xv - d * osc.xfs + float(osc.forcing(t0))
    t1 = t0 + K * osc.period
    ev = simulate(osc, t1, x0=x0, v0=float(np.nextafter(osc.xv, osc.xv + d)), t0=t0).events
    kinds = ev.kind
    breaks = np.flatnonzero(kinds == "stick-slip")
    after = breaks[p - 2] + 1 if p > 1 else 0
    i = after + np.flatnonzero(kinds[after:] == "slip-stick")[0]
    G = -osc.lam * osc.xv - (ev.x[i] + osc.xv * (t1 - ev.time[i])) + float(osc.forcing(t1))
    return d * G - osc.xfs


def closing_breakaway(osc, phi, d, p, K, half=5e-3, n=201):
    """The phase phi_b near phi where the orbit closes (excess = 0): grid, then bisection."""
    grid = phi + np.linspace(-half, half, n)
    e = np.array([excess(osc, g, d, p, K) for g in grid])
    k = np.flatnonzero(np.sign(e[1:]) != np.sign(e[:-1]))
    assert len(k) == 1, e
    a, b, ea = grid[k[0]], grid[k[0] + 1], e[k[0]]
    for _ in range(60):
        m = 0.5 * (a + b)
        if m in (a, b):
            break
        em = excess(osc, m, d, p, K)
        if np.sign(em) == np.sign(ea):
            a, ea = m, em
        else:
            b = m
    return 0.5 * (a + b)


@pytest.fixture(scope="module", params=sorted(CASES))
def end(request):
    osc, phi, par, bounds = CASES[request.param]
    orb = min(periodic_orbits(osc, period=1), key=lambda o: abs(o.phi[0] - phi))
    branch = continuation(orb, par, bounds)
    tb = [sp for sp in branch.special if sp.kind == "tangent-breakaway"]
    assert len(tb) == 1
    return branch, tb[0]


def test_the_end_is_located_to_1e10(end):
    branch, sp = end
    assert sp.error <= 1e-10
    par = branch.attrs["parameter"]
    mu = branch[par].values
    # the branch stops short of it, at its last converged point (|R| <= 1e-12 there)
    k = int(np.argmin(np.abs(mu - sp.value)))
    assert 0 < abs(mu[k] - sp.value) < 1e-3
    ends = [e for e in branch.special if e.kind == "end" and "tangent" in e.detail]
    assert len(ends) == 1 and ends[0].value == sp.value and ends[0].error == sp.error
    assert np.all(branch.residual.values <= 1e-12)
    # m grows without bound towards it (H' ~ 1/G')
    assert abs(branch.multiplier.values[k]) > 10


@pytest.mark.parametrize("delta", [1e-9, 1e-10, 1e-12])
def test_the_orbit_exists_on_one_side_only(end, delta):
    """delta beyond the end no real breakaway closes the orbit; delta before it one does."""
    branch, sp = end
    o, par = sp.orbit, branch.attrs["parameter"]
    p, K = o.period, o.forcing_periods
    # the breakaway closest to tangency on the last converged orbit
    slopes = [d * (forcing_slope(o.osc, phi / o.osc.omega) - o.osc.xv)
              for phi, d in zip(o.phi, o.direction)]
    j = int(np.argmin(np.abs(slopes)))
    d = int(o.direction[j])
    inside = np.sign(getattr(o.osc, par) - sp.value)      # the side the branch comes from
    rising = {}
    for side in (inside, -inside):
        osc = o.osc.replace(**{par: sp.value + side * delta})
        phi_b = closing_breakaway(osc, float(o.phi[j]), d, p, K)
        rising[side] = d * (forcing_slope(osc, phi_b / osc.omega) - osc.xv)
    assert rising[inside] > 0 > rising[-inside], rising


def test_a_branch_ends_where_the_tangency_is_born_analytic():
    """M = N = 1: F = 2 u0 cos(eta tau), so F' - x_v has a double root (G' = G'' = 0) at
    u0 = x_v / (2 eta) and eta tau = 3 pi / 2; below it no tangency exists.  The unstable
    period-1 branch of eta = 1.5 (m grows without bound) ends exactly there: u0 = 1/3."""
    osc = Oscillator(eta=1.5, M=1, N=1)
    orb = max(periodic_orbits(osc, period=1), key=lambda o: abs(o.multiplier))
    assert not orb.stable
    branch = continuation(orb, "u0", (0.05, 2.0))
    ends = [sp for sp in branch.special if sp.kind == "tangent-breakaway"]
    assert len(ends) == 1
    exact = osc.xv / (2 * osc.eta)
    assert abs(ends[0].value - exact) <= max(ends[0].error, 1e-12) and ends[0].error < 1e-10
    assert "tangency itself is born" in ends[0].detail
    assert f"phi = {1.5 * math.pi:.9f}" in ends[0].detail
