"""Where a two-parameter curve ends: located and named where it meets a grazing.

Two curves of the reproduce "curves" study (M = 3, N = 5, over (eta, u0)) whose ends read
"Newton failed" before: the period-2 fold of the line u0 = 0.25 at eta = 1.1142138503
(curve 2 of docs/reproduction.md) ends at both sides where a slip of its orbit touches belt
speed (grazing-slip), and the period-3 doubling of the line u0 = 1.3 at eta = 1.2050293150
(curve 13) ends where its reversal turns into a stick (stick-reversal).

Independent checks, through the core engine alone: ``simulate`` (its events and dense
solution, scipy's bounded minimiser for the slip's interior minimum of |x' - x_v|) and
``map_batch`` (test_orbits.brute_roots / brute_residual: R = wrap(H^p(phi) - phi) on a
phase grid, its sign changes bisected; m = 1 + R' by central differences).  Just before
the end (1e-6 back in arclength, interpolated between the curve's last two points) the
orbit is the curve's: the same events, |R| tiny, m = c, the grazing function small with
the sign of the curve's side.  Just beyond (1e-6 further along the same chord) brute force
finds no orbit of the curve's kind near the end's phase: no root of R there with m = c,
either none at all with the curve's events or R jumps (H is discontinuous there).
"""

import itertools
import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from test_orbits import brute_residual, brute_roots

from stickslip import Oscillator, continuation, periodic_orbits, simulate
from stickslip.analysis.orbits.curves import continue_curve

PLANE = ((0.5, 3.0), (0.05, 1.5))
STEP = 1e-6               # arclength back / beyond the end


def curve_from(u0, eta, period, kind, value, window):
    """The curve (as the reproduce study continues it: ds_min 1e-6) of the special point of
    the given kind near value on the period-p branch through (eta, u0)."""
    osc = Oscillator(M=3, N=5, u0=u0, eta=eta)
    for orb in periodic_orbits(osc, period=period):
        branch = continuation(orb, "eta", window, max_points=200)
        for sp in branch.special:
            if sp.kind == kind and abs(sp.value - value) < 1e-6:
                return sp, continue_curve(sp, ("eta", "u0"), PLANE, max_points=400,
                                          ds_min=1e-6)
    raise AssertionError(f"no {kind} near eta = {value}")


@pytest.fixture(scope="module")
def fold():
    return curve_from(0.25, 1.1, 2, "fold", 1.1142138503, (1.1, 1.2))


@pytest.fixture(scope="module")
def doubling():
    return curve_from(1.3, 1.2, 3, "period-doubling", 1.2050293150, (1.1, 1.3))


def ends(curve):
    """[(end SpecialPoint, its sample index, the previous sample's index)], lower end (in
    s) first."""
    end = [sp for sp in curve.special if sp.kind == "end"]
    return [(end[0], 0, 1), (end[1], -1, -2)]


def sample(curve, i):
    return np.array([np.unwrap(curve.phi.values)[i], curve.eta.values[i], curve.u0.values[i]])


def motion(osc, phi, d, p):
    """(dense solution, event kinds, event times) of the motion from the breakaway
    (phi, d) up to its p-th further breakaway (simulate alone)."""
    t0 = phi / osc.omega
    x0 = -osc.lam * osc.xv - d * osc.xfs + float(osc.forcing(t0))
    traj = simulate(osc, t0 + (p + 1) * osc.period, x0=x0,
                    v0=float(np.nextafter(osc.xv, osc.xv + d)), t0=t0)
    ev = traj.events
    k = np.flatnonzero(ev.kind == "stick-slip")[p - 1]
    return traj, [str(s) for s in ev.kind[:k + 1]], ev.time[:k + 1], ev.x[:k + 1]


def slip_margin(osc, phi, d, p):
    """The smallest interior local minimum of |x' - x_v| over the slips (grazing-slip)."""
    traj, kinds, times, _ = motion(osc, phi, d, p)
    starts = [phi / osc.omega] + [t for k, t in zip(kinds[:-1], times) if k == "stick-slip"]
    stops = [t for k, t in zip(kinds, times) if k == "slip-stick"]
    best = math.inf

    def gap(t):
        return abs(float(traj(t)[1]) - osc.xv)
    for a, b in zip(starts, stops):
        ts = np.linspace(a, b, 2001)[1:-1]
        g = np.array([gap(t) for t in ts])
        for i in np.flatnonzero((g[1:-1] <= g[:-2]) & (g[1:-1] <= g[2:])) + 1:
            got = minimize_scalar(gap, bounds=(ts[i - 1], ts[i + 1]), method="bounded",
                                  options={"xatol": 1e-13})
            best = min(best, got.fun)
    return best


def reversal_margin(osc, phi, d, p):
    """x_fs - |G| at the orbit's reversals (stick-reversal), G the needed friction."""
    _, kinds, times, xs = motion(osc, phi, d, p)
    return min(osc.xfs - abs(-osc.lam * osc.xv - x + float(osc.forcing(t)))
               for k, t, x in zip(kinds, times, xs) if k == "reversal")


def events_of(signature):
    """The event kinds a signature's segments imply, the closing breakaway included."""
    out = []
    for prev, seg in itertools.pairwise(signature):
        if seg in ("stick", "reversal"):
            out.append("slip-stick" if seg == "stick" else "reversal")
        elif prev == "stick":
            out.append("stick-slip")
    return out + ["stick-slip"]


def fd_multiplier(osc, phi, d, p, h=1e-7):
    r = brute_residual(osc, np.array([phi - h, phi + h]), d, p)
    return 1.0 + (r[1] - r[0]) / (2 * h)


def check_end(start, curve, kind, grazing, c, margin):
    """The checks of the module docstring at both located ends of the curve."""
    o = start.orbit
    d, p = int(o.direction[0]), o.period
    base = o.osc
    met = [sp for sp in curve.special if sp.kind == grazing]
    located = [e for e in ends(curve) if e[0].detail.startswith("the")]
    assert [sp.kind for sp in curve.special[:2]] == ["end", "end"]
    assert len(located) == len(met) >= 1
    for (end, i, j), at in zip(located, met):
        # named, located, and the same point as its SpecialPoint
        assert end.detail.startswith(f"the {kind} curve meets a {grazing} (")
        assert 0 < end.error <= 1e-9 and at.error == end.error
        P, Q = sample(curve, i), sample(curve, j)
        assert end.value == at.value == P[1]
        assert f"u0 = {P[2]:.10f}" in end.detail
        assert abs(curve.multiplier.values[i] - c) <= 1e-10
        assert curve.residual.values[i] <= 1e-12
        ref = motion(base.replace(eta=P[1], u0=P[2]), P[0], d, p)[1]
        assert ref == events_of(at.orbit.signature), (ref, at.orbit.signature)
        z_end = margin(base.replace(eta=P[1], u0=P[2]), P[0], d, p)
        assert abs(z_end) <= 1e-8, z_end
        tau = (P - Q) / np.linalg.norm(P - Q)
        # just before: the curve's orbit, its grazing function small on the curve's side
        B = P - STEP * tau
        ob = base.replace(eta=B[1], u0=B[2])
        assert motion(ob, B[0], d, p)[1] == ref
        assert abs(brute_residual(ob, np.array([B[0]]), d, p)[0]) <= 1e-9
        assert fd_multiplier(ob, B[0], d, p) == pytest.approx(c, abs=1e-4)
        z_back = margin(ob, B[0], d, p)
        assert np.sign(z_back) == np.sign(z_end) and abs(z_end) < abs(z_back) < 1e-4, \
            (z_end, z_back)
        # just beyond: no orbit of the curve's kind near the end's phase
        F = P + STEP * tau
        of = base.replace(eta=F[1], u0=F[2])
        grid = F[0] + np.linspace(-1e-3, 1e-3, 20001)
        for r in brute_roots(of, p, d, grid):
            same = motion(of, r, d, p)[1] == ref
            assert not (same and abs(fd_multiplier(of, r, d, p) - c) < 1e-2), (r - F[0])


def test_fold_curve_ends_at_two_grazing_slips(fold):
    start, curve = fold
    assert [sp.kind for sp in curve.special] == ["end", "end", "grazing-slip", "grazing-slip"]
    check_end(start, curve, "fold", "grazing-slip", 1.0, slip_margin)
    # where the curve leaves its orbit beyond the graze, H^p jumps (the slip, having
    # dipped to belt speed, sticks there): R jumps by O(1) next to the end's phase
    for _, i, j in ends(curve):
        P, Q = sample(curve, i), sample(curve, j)
        F = P + STEP * (P - Q) / np.linalg.norm(P - Q)
        of = start.orbit.osc.replace(eta=F[1], u0=F[2])
        r = brute_residual(of, F[0] + np.linspace(-2e-5, 2e-5, 401),
                           int(start.orbit.direction[0]), start.orbit.period)
        assert np.nanmax(np.abs(np.diff(r))) > 1.0


def test_doubling_curve_ends_at_a_stick_reversal(doubling):
    start, curve = doubling
    assert [sp.kind for sp in curve.special] == ["end", "end", "stick-reversal"]
    assert curve.special[1].detail == "reached u0 = 1.5"
    check_end(start, curve, "period-doubling", "stick-reversal", -1.0, reversal_margin)


def test_unlocated_end_keeps_an_honest_reason():
    """The period-2 fold of u0 = 0.25 at eta = 2.0673 (reproduce curve 3) stops short of a
    grazing-slip where H^p grows too steep for the corrector (|grad m| ~ 4e2): an end not
    located keeps a Newton failure as its reason, naming the nearest switch and saying it
    is not located; a located one would carry its grazing point."""
    _, curve = curve_from(0.25, 2.1, 2, "fold", 2.0673461243, (2.0, 2.2))
    reasons = [sp.detail for sp in curve.special if sp.kind == "end"]
    assert "reached u0 = 0.05" in reasons
    (other,) = [r for r in reasons if r != "reached u0 = 0.05"]
    if other.startswith("Newton failed (step "):
        assert "nearest switch a grazing-slip" in other and "not located" in other
        assert [sp.kind for sp in curve.special] == ["end", "end"]
    else:
        assert other.startswith("the fold curve meets a ")
        assert len(curve.special) == 3
