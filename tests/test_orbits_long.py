"""Long orbits: multiple shooting below single shooting's rounding floor, the chain-rule
R_mu, and the Fig. 6 cascade followed seven doublings deep (down to period 320)."""

import math

import numpy as np
import pytest

import stickslip as ss
from stickslip.analysis.orbits.find import find_orbit, newton
from stickslip.analysis.orbits.paper import FEIGENBAUM, fig6_cascade
from stickslip.analysis.orbits.problem import Problem
from stickslip.analysis.orbits.residual import iterate, wrap
from stickslip.analysis.orbits.shooting import shoot


@pytest.fixture(scope="module")
def cascade():
    return fig6_cascade(levels=7)


@pytest.fixture(scope="module")
def past_doubling(cascade):
    """The period-40 orbit of Fig. 6 well past its doubling (|m| ~ 70): its last point."""
    b = cascade.branches[3]
    assert b.attrs["period"] == 40
    last = b.isel(s=-1)
    return (ss.Oscillator(eta=float(last.eta), M=1, N=1), float(last.phi),
            int(b.direction_all.isel(s=-1)[0]))


def test_single_shooting_has_a_rounding_floor_multiple_shooting_does_not(past_doubling):
    """R(phi) of a long unstable orbit jumps by more than 1e-12 between neighbouring
    floats (the floor the module docstring derives); shooting closes every breakaway to
    1e-12, and the engine's own map (stick_slip_map, another code path) confirms each
    step and the multiplier."""
    osc, phi, d = past_doubling
    rs = [iterate(osc, phi + k * 4e-16, d, 40).residual for k in range(-8, 9)]
    assert np.ptp(rs) > 1e-12
    w = newton(osc, phi, d, 40)
    assert abs(w.residual) <= 1e-12 and abs(w.multiplier) > 10
    phis, dirs = w.phi[:40], w.direction[:40]
    for i in range(40):
        step = ss.stick_slip_map(osc, 2, transient=0, x0=float(
            -osc.lam * osc.xv - dirs[i] * osc.xfs + osc.forcing(phis[i] / osc.omega)),
            v0=None, t0=phis[i] / osc.omega)
        nxt = phis[(i + 1) % 40]
        assert abs(wrap(step.phi[0] - nxt)) <= 1e-12, i
    # shooting from a guess 1e-8 off converges too
    guess = iterate(osc, phi + 1e-8, d, 40)
    got = shoot(guess, lambda mu: osc, osc.eta, 1e-12)
    assert got is not None and abs(got[0].residual) <= 1e-12
    assert abs(got[0].multiplier / w.multiplier - 1) < 1e-6


def test_chain_rule_r_mu_matches_fine_differences(cascade):
    """dR/deta on the period-80 branch: the chain rule along the orbit against central
    differences of R at steps small enough for its curvature (2e-10, 2e-11)."""
    b = cascade.branches[4]
    pt = b.isel(s=len(b.s) // 2)
    eta, phi, d = float(pt.eta), float(pt.phi), int(b.direction_all.isel(s=0)[0])
    osc = ss.Oscillator(eta=eta, M=1, N=1)
    prob = Problem(osc, "eta", 80, d)
    w = newton(osc, phi, d, 80)
    chain = prob.r_mu_chain(w, eta)
    fine = [(prob.walk(phi, eta + h).residual - prob.walk(phi, eta - h).residual) / (2 * h)
            for h in (2e-10, 2e-11)]
    assert chain is not None
    assert abs(chain - fine[0]) <= 2e-2 * max(1.0, abs(chain))
    assert abs(fine[0] - fine[1]) <= 5e-2 * max(1.0, abs(chain))


def test_cascade_branches_reach_their_bounds(cascade):
    """The period-40 branch, which stopped past its doubling at the rounding floor, now
    runs to eta = 1.962, every point closed to 1e-12."""
    for b in cascade.branches[:4]:
        assert float(b.eta.max()) == pytest.approx(1.962, abs=1e-12), b.attrs["period"]
        assert float(np.abs(b.residual).max()) <= 1e-12


def test_cascade_seven_doublings_approach_feigenbaum(cascade):
    """Seven doublings 5 -> 640 located; the last ratios approach Feigenbaum's delta; each
    doubling is real: find_orbit on either side (an eighth of the gap to the next) gives
    the period-p orbit with m above -1 before it and below -1 after it."""
    periods, etas, errors = zip(*cascade.doublings)
    assert periods == (5, 10, 20, 40, 80, 160, 320)
    assert np.all(np.diff(etas) > 0) and max(errors) <= 1e-10
    deltas = cascade.deltas
    assert len(deltas) == 5
    assert abs(deltas[-1] / FEIGENBAUM - 1) < 0.01
    assert abs(deltas[-1] / FEIGENBAUM - 1) < abs(deltas[0] / FEIGENBAUM - 1)
    gaps = np.diff(etas)
    for k, (p, eta) in enumerate(zip(periods, etas)):
        off = (gaps[k] if k < len(gaps) else gaps[-1] / FEIGENBAUM) / 8
        orb = next(sp.orbit for sp in cascade.branches[k].special
                   if sp.kind == "period-doubling" and sp.value == eta)
        ms = []
        for v in (eta - off, eta + off):
            o = find_orbit(ss.Oscillator(eta=v, M=1, N=1), phi=float(orb.phi[0]), period=p,
                           direction=int(orb.direction[0]))
            ms.append(o.multiplier)
        assert ms[0] > -1 > ms[1], (p, eta, ms)


def test_born_orbit_starts_next_to_its_doubling(cascade):
    """Each child branch starts within a tenth of its parent's multiplier scale of the
    doubling: at the fifth doubling that is 2e-7 in eta, where a fixed relative offset
    of 1e-6 (2e-6) would have started it past its own doubling."""
    for parent, child in zip(cascade.branches[3:], cascade.branches[4:]):
        pd = min((sp for sp in parent.special if sp.kind == "period-doubling"),
                 key=lambda sp: sp.value)
        start = float(child.eta.isel(s=0))
        nxt = min(sp.value for sp in child.special if sp.kind == "period-doubling")
        assert pd.value < start < nxt, (parent.attrs["period"], pd.value, start, nxt)
        assert math.isfinite(start)
