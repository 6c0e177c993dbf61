"""continuation: branches of periodic orbits and their special points, checked by brute force.

Fig. 3(b): the period-1 orbit of M = 1, N = 3 continued in eta over [2.3, 2.6] turns at two
folds, and between them runs the unstable orbit that separates the two attractors of the
hysteresis loop.  Each special point is checked on its own terms: a scan of R (core engine
only, see test_orbits.brute_residual) on either side of it finds the orbits present or
absent as claimed.
"""


import numpy as np
import pytest
from test_orbits import HYST, brute_roots, wrap

from stickslip import (
    Oscillator,
    continuation,
    find_orbit,
    periodic_orbits,
    stick_slip_map,
)
from stickslip.analysis.orbits.problem import Problem


def sign_changes(osc, center, half, d, p, n=6001):
    """Roots of R^p in [center - half, center + half] (sign changes on an n-point grid that
    bisect down to |R| < 1e-9, not jumps of H)."""
    return len(brute_roots(osc, p, d, center + np.linspace(-half, half, n)))


@pytest.fixture(scope="module")
def loop():
    return continuation(find_orbit(HYST, period=1), "eta", (2.3, 2.6))


def test_fig3b_loop_is_bounded_by_two_folds(loop):
    assert np.all(loop.residual <= 1e-12)
    folds = sorted((sp for sp in loop.special if sp.kind == "fold"), key=lambda sp: sp.value)
    assert [sp.kind for sp in loop.special].count("fold") == 2
    lo, hi = folds
    # the README's brute-force follow: coexistence for eta in about [2.425, 2.494]
    assert 2.42 < lo.value < 2.43 and 2.49 < hi.value < 2.50
    for f in folds:
        assert f.error <= 1e-10
        assert abs(f.orbit.multiplier - 1) < 1e-9 and f.orbit.residual <= 1e-12
    ends = sorted(sp.detail for sp in loop.special if sp.kind == "end")
    assert ends == ["reached eta = 2.3", "reached eta = 2.6"]
    # stable - unstable - stable along the branch, changing at the folds only
    stable = loop.stable.values
    changes = np.flatnonzero(stable[1:] != stable[:-1])
    assert len(changes) == 2 and stable[0] and stable[-1]
    eta = loop.eta.values
    i, j = sorted(changes, key=lambda i: eta[i])
    # a fold is the extreme parameter value of the branch nearby
    assert min(eta[i], eta[i + 1]) >= lo.value - 1e-12 and abs(eta[i] - lo.value) < 0.02
    assert max(eta[j], eta[j + 1]) <= hi.value + 1e-12 and abs(eta[j] - hi.value) < 0.02


def test_the_branch_holds_the_three_orbits_between_the_folds(loop):
    """At eta = 2.46 the branch passes through both attractors and the unstable orbit
    between them, as found by periodic_orbits."""
    eta, phi = loop.eta.values, loop.phi.values
    cross = np.flatnonzero(np.sign(eta[1:] - 2.46) != np.sign(eta[:-1] - 2.46))
    w = (2.46 - eta[cross]) / (eta[cross + 1] - eta[cross])
    on_branch = np.sort(phi[cross] + w * wrap(phi[cross + 1] - phi[cross]))
    orbits = [o for o in periodic_orbits(HYST.replace(eta=2.46), period=1)
              if 0.5 < o.phi[0] < 2.5]
    assert len(on_branch) == 3 and len(orbits) == 3
    assert np.allclose(on_branch, [o.phi[0] for o in orbits], atol=2e-3)
    assert [o.stable for o in orbits] == [True, False, True]


@pytest.mark.parametrize("delta, half", [(1e-8, 3e-3), (1e-10, 3e-4)])
def test_folds_are_real(loop, delta, half):
    """Inside the loop (beyond neither fold) two orbits near the fold point, outside none."""
    lo, hi = sorted((sp for sp in loop.special if sp.kind == "fold"), key=lambda sp: sp.value)
    for f, inside in ((lo, +1), (hi, -1)):
        phi = f.orbit.phi[0]
        for side, expect in ((inside, 2), (-inside, 0)):
            osc = HYST.replace(eta=f.value + side * delta)
            assert sign_changes(osc, phi, half, -1, 1) == expect, (f, side)


def test_r_mu_against_the_implicit_function_theorem():
    """The finite-difference R_mu of the corrector against -(m - 1) dphi*/dmu, dphi*/dmu
    from orbits solved independently at mu +- h."""
    orb = find_orbit(HYST, period=1)
    for par in ("eta", "u0", "xfs", "xv"):
        prob = Problem(HYST, par, 1, -1)
        w = prob.walk(orb.phi[0], getattr(HYST, par))
        r_mu = prob.r_mu(orb.phi[0], getattr(HYST, par), w.residual)
        h = 1e-5
        phis = [find_orbit(HYST.replace(**{par: getattr(HYST, par) + s * h}), phi=orb.phi[0],
                           period=1, direction=-1).phi[0] for s in (1, -1)]
        dphi = wrap(phis[0] - phis[1]) / (2 * h)
        assert r_mu == pytest.approx(-(orb.multiplier - 1) * dphi, rel=1e-6), par
    # lam = 0 is the edge of its range: one-sided, against a one-sided second-order stencil
    prob = Problem(HYST, "lam", 1, -1)
    r_mu = prob.r_mu(orb.phi[0], 0.0, prob.walk(orb.phi[0], 0.0).residual)
    h = 1e-5
    p1, p2 = (find_orbit(HYST.replace(lam=k * h), phi=orb.phi[0], period=1,
                         direction=-1).phi[0] for k in (1, 2))
    dphi = (-3 * 0.0 + 4 * wrap(p1 - orb.phi[0]) - wrap(p2 - orb.phi[0])) / (2 * h)
    assert r_mu == pytest.approx(-(orb.multiplier - 1) * dphi, rel=1e-4)


def test_period_doubling_of_fig6():
    """The period-5 orbit of M = N = 1 doubles once in [1.95, 1.962]: |m| crosses 1 there,
    and a period-10 orbit is born on the far side (brute force on R^10)."""
    osc = Oscillator(eta=1.956, M=1, N=1)
    branch = continuation(find_orbit(osc, period=5, transient=3000), "eta", (1.95, 1.962),
                          ds_max=0.05)
    pds = [sp for sp in branch.special if sp.kind == "period-doubling"]
    assert len(pds) == 1
    pd = pds[0]
    assert 1.959 < pd.value < 1.9593 and pd.error <= 1e-10
    assert abs(pd.orbit.multiplier + 1) < 1e-9
    phi, d = pd.orbit.phi[0], int(pd.orbit.direction[0])
    # |m| crosses 1 within 1e-10 of the reported value (m, analytic, moves ~1e-8 there)
    before = find_orbit(osc.replace(eta=pd.value - 1e-10), phi=phi, period=5, direction=d)
    after = find_orbit(osc.replace(eta=pd.value + 1e-10), phi=phi, period=5, direction=d)
    assert abs(before.multiplier) < 1 < abs(after.multiplier)
    # R^10 near the doubling point: the period-5 root alone before, two more after
    assert sign_changes(osc.replace(eta=pd.value - 1e-6), phi, 2e-2, d, 10) == 1
    assert sign_changes(osc.replace(eta=pd.value + 1e-6), phi, 2e-2, d, 10) == 3


def test_branch_ends_at_a_grazing_of_a_stick():
    """Continued in xv the orbit ends where the needed friction inside its stick touches
    x_fs: H jumps, so on the far side no orbit is left near it (brute force)."""
    orb = find_orbit(HYST, period=1)
    branch = continuation(orb, "xv", (0.65, 1.4), ds_max=0.05)
    grazes = [sp for sp in branch.special if sp.kind == "grazing-stick"]
    assert len(grazes) == 1
    g = grazes[0]
    assert g.error <= 1e-10 and 0.69 < g.value < 0.70
    assert "z = " in g.detail and abs(float(g.detail.split()[2].rstrip(";"))) < 1e-9
    ends = [sp for sp in branch.special if sp.kind == "end" and "grazing-stick" in sp.detail]
    assert len(ends) == 1 and ends[0].value == g.value
    # which side the branch came from: its points next to the end
    xv = branch.xv.values
    k = int(np.argmin(np.abs(xv - g.value)))
    side = np.sign(xv[k - 1 if k > 0 else 1] - g.value)
    phi = g.orbit.phi[0]
    near = find_orbit(HYST.replace(xv=g.value + side * 1e-9), phi=phi, period=1, direction=-1)
    assert near.signature == g.orbit.signature
    assert sign_changes(HYST.replace(xv=g.value + side * 1e-9), phi, 1e-3, -1, 1) == 1
    assert sign_changes(HYST.replace(xv=g.value - side * 1e-9), phi, 1e-3, -1, 1) == 0


def test_bounds_limits_and_bad_input():
    orb = find_orbit(HYST, period=1)
    short = continuation(orb, "eta", (2.3, 2.6), max_points=6)
    assert short.sizes["s"] <= 6
    assert any(sp.detail == "max_points reached" for sp in short.special)
    assert short.attrs["parameter"] == "eta" and short.attrs["period"] == 1
    # lam = 0 is both the start and the edge of lam's range: the branch turns at a fold
    # and comes back to it; it ends there, not at a "discontinuity"
    edge = continuation(orb, "lam", (0.0, 1.0), ds_max=0.05)
    assert [sp.detail for sp in edge.special if sp.kind == "end"] == ["reached lam = 0"] * 2
    assert [sp.kind for sp in edge.special].count("fold") == 1
    with pytest.raises(ValueError, match="'M'"):
        continuation(orb, "M", (1, 3))
    with pytest.raises(ValueError, match="parameter"):
        continuation(orb, "zeta", (1, 3))
    with pytest.raises(ValueError, match="exclude the start"):
        continuation(orb, "eta", (2.5, 2.6))
    with pytest.raises(ValueError, match="bounds"):
        continuation(orb, "eta", (2.6, 2.3))
    with pytest.raises(ValueError, match="u0"):
        continuation(orb, "u0", (-1.0, 1.0))
    with pytest.raises(ValueError, match="orb"):
        continuation(HYST, "eta", (2.3, 2.6))


def test_branch_switching_at_the_doubling_of_fig6():
    """continuation(branch, at=pd) follows the period-10 orbit born at the 5 -> 10 doubling:
    it is the attractor the map settles on (brute force), and it doubles again."""
    osc = Oscillator(eta=1.956, M=1, N=1)
    branch = continuation(find_orbit(osc, period=5, transient=3000), "eta", (1.95, 1.962),
                          ds_max=0.05)
    pd = next(sp for sp in branch.special if sp.kind == "period-doubling")
    child = continuation(branch, at=pd, ds_max=0.05)
    assert child.attrs["period"] == 10 and child.sizes["point"] == 10
    assert abs(child.eta.values[0] - pd.value) < 1e-3
    assert np.all(child.eta.values >= pd.value)       # born on the larger-eta side
    nxt = [sp for sp in child.special if sp.kind == "period-doubling"]
    assert len(nxt) == 1 and pd.value < nxt[0].value < 1.9603
    # midway the child is the attractor: the map from the default start settles on it
    k = int(np.argmin(np.abs(child.eta.values - 0.5 * (pd.value + nxt[0].value))))
    eta = float(child.eta.values[k])
    att = stick_slip_map(osc.replace(eta=eta), 10, transient=20_000)
    mine = np.sort(child.phi_all.values[k])
    assert np.allclose(np.sort(att.phi), mine, atol=1e-8)
    assert child.stable.values[k]
    with pytest.raises(ValueError, match="at must be"):
        continuation(branch, at=branch.special[0])


def test_fold_curve_in_eta_u0(loop):
    """The lower fold of Fig. 3(b) continued in (eta, u0): at every third curve point the
    orbits are two on one side (+-1e-8 in eta) and none on the other, by brute force."""
    lo = min((sp for sp in loop.special if sp.kind == "fold"), key=lambda sp: sp.value)
    curve = continuation(lo, ("eta", "u0"), ((2.0, 3.0), (0.15, 0.4)))
    assert curve.sizes["s"] > 10
    assert sorted(sp.detail for sp in curve.special) == ["reached u0 = 0.15",
                                                        "reached u0 = 0.4"]
    assert np.all(curve.residual.values <= 1e-12)
    assert np.all(np.abs(curve.multiplier.values - 1) <= 1e-10)
    k0 = int(np.argmin(np.abs(curve.s.values)))
    assert curve.eta.values[k0] == pytest.approx(lo.value, abs=1e-9)
    for k in range(0, curve.sizes["s"], 3):
        eta, u0, phi = (float(curve[v].values[k]) for v in ("eta", "u0", "phi"))
        counts = {sgn: sign_changes(HYST.replace(eta=eta + sgn * 1e-8, u0=u0), phi, 3e-3,
                                    -1, 1) for sgn in (1, -1)}
        assert sorted(counts.values()) == [0, 2], (eta, u0, counts)


def test_paper_answers():
    """fig3b_loop: two folds bound the loop, three orbits between (the unstable one in the
    middle); fig6_cascade: doublings 5 -> 10 -> 20 below the chaos the README places near
    eta = 1.96027, each located to 1e-10."""
    from stickslip.analysis.orbits.paper import fig3b_loop, fig6_cascade
    loop = fig3b_loop()
    assert [e.kind for e in loop.ends] == ["fold", "fold"]
    assert all(e.error <= 1e-10 for e in loop.ends)
    assert [o.stable for o in loop.between] == [True, False, True]
    cascade = fig6_cascade(levels=3)
    periods, etas, errors = zip(*cascade.doublings)
    assert periods == (5, 10, 20)
    assert np.all(np.diff(etas) > 0) and etas[-1] < 1.96027 and max(errors) <= 1e-10
    assert len(cascade.deltas) == 1 and cascade.deltas[0] > 1
