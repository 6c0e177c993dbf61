"""Continuation of a System's periodic orbit along a parameter path (issue 22), on the
engine's Tracer: special points against independent methods (the seed's continuation of
the Oscillator's map H, and the grazing function evaluated by the solve_ivp reference's
own force formula on orbits found by Newton)."""

import math

import numpy as np
import pytest
from ndof_reference import forces
from test_ndof import TWO

from stickslip import Oscillator, System, continuation, find_orbit, simulate
from stickslip.analysis.system_map import stroboscopic_map
from stickslip.analysis.system_parameters import system_with

HYST = Oscillator(eta=2.45, M=1, N=3)      # the seed's Fig. 3(b) loop: two folds in xv


def test_one_mass_branch_has_the_seeds_folds():
    """The one-mass System's stroboscopic orbit continued along contacts[0].belt (the
    Oscillator's xv) turns at the seed's two folds of H (continued along xv), to 1e-9;
    there a multiplier is +1 to 1e-8, and every point closes to 1e-12."""
    seed = continuation(find_orbit(HYST, period=1), "xv", (0.94, 1.04))
    want = sorted(sp.value for sp in seed.special if sp.kind == "fold")
    near = stroboscopic_map(HYST.system, [0.0], [0.5], periods=40)
    orb = find_orbit(HYST.system, q0=near.q, v0=near.v)
    br = continuation(orb, "contacts[0].belt", (0.94, 1.04), ds_max=0.1, max_points=150)
    folds = sorted((sp for sp in br.special if sp.kind == "fold"), key=lambda sp: sp.value)
    assert len(want) == 2 and len(folds) == 2
    np.testing.assert_allclose([sp.value for sp in folds], want, rtol=0, atol=1e-9)
    for sp in folds:
        assert np.min(np.abs(sp.orbit.multipliers - 1.0)) < 1e-8 and sp.error <= 1e-10
    assert np.all(br.residual.values <= 1e-12)
    assert [sp.code for sp in (br.special[0], br.special[-1])] == ["bound", "bound"]


def _reversal_margin(s, orb):
    """static - |phi| (< 0: the contact cannot stick, it reverses) at contact 0's reversal of the orbit, phi from the reference's own
    force formula (contact 0 stuck at the reversal state, the others as they are)."""
    tr = simulate(s, orb.t0 + orb.period_time, q0=orb.q, v0=orb.v, t0=orb.t0)
    ev = tr.events
    k = [i for i in range(len(ev)) if ev.kind[i] == "reversal" and ev.contact[i] == 0]
    assert len(k) == 1
    i = k[0]
    w1 = s.D[1] @ ev.v[i] - s.belts[1]
    _, lam = forces(s, ev.time[i], ev.q[i], ev.v[i], [0], [0.0, np.sign(w1)])
    return s.static[0] - abs(lam[0])


@pytest.mark.parametrize("bounds", [(1.3, 1.4), (1.1, 1.3)], ids=["up", "down"])
def test_a_reversal_that_becomes_a_stick_ends_the_branch(bounds):
    """TWO's period-1 orbit continued in forcing[0].frequency ends, both ways, where the
    needed force at contact 0's reversal reaches the static limit (the reversal would
    stick and the orbit jumps): that margin, computed with the reference's formula on
    orbits found by Newton on the branch's side, extrapolates to zero at the reported
    value to 1e-9.  (Down, at 1.1439, the orbit's section time moves just before the end,
    which renumbers its reversals: the end was "the corrector failed".)"""
    s = System(**TWO)
    near = stroboscopic_map(s, [0.0, 0.0], [0.3, -0.2], periods=30)
    orb = find_orbit(s, q0=near.q, v0=near.v)
    br = continuation(orb, "forcing[0].frequency", bounds, ds_max=0.05, max_points=200)
    end = br.special[-1] if bounds[0] == 1.3 else br.special[0]
    sp = next(sp for sp in br.special if sp.kind == "stick-reversal")
    assert end.code == "discontinuity" and "contact 0" in sp.detail
    assert sp.error <= 1e-10
    side = 1.0 if sp.value < 1.3 else -1.0           # towards the branch's start
    zs, mus = [], [sp.value + side * 2e-6, sp.value + side * 1e-6]
    o = sp.orbit
    for mu in mus:
        sm = system_with(s, "forcing[0].frequency", mu)
        o = find_orbit(sm, q0=o.q, v0=o.v, t0=o.t0)
        zs.append(_reversal_margin(sm, o))
    zero = mus[1] - zs[1] * (mus[1] - mus[0]) / (zs[1] - zs[0])
    assert zs[0] < zs[1] < 0 and abs(zero - sp.value) < 1e-9     # |phi| > static: reversals


@pytest.mark.parametrize("kw, words", [
    (dict(parameter="stiff[0]", bounds=(0, 1)), "is not a System parameter"),
    (dict(parameter="forcing[0].frequency", bounds=(1.4, 1.5)), "bounds (1.4, 1.5) exclude"),
    (dict(parameter="forcing[0].frequency", bounds=(-1.0, 1.5)), "frequency must be >= 0"),
    (dict(parameter="forcing[0].frequency", bounds=(1.2, 1.4), ds=1.0), "ds must be in"),
])
def test_bad_input_names_the_parameter(kw, words):
    s = System(**TWO)
    orb = find_orbit(s, q0=[0.466, 1.534], v0=[1.119, -0.492])
    with pytest.raises(ValueError) as e:
        continuation(orb, **kw)
    assert words in str(e.value)


def test_what_a_system_does_not_have_yet_is_one_clear_error():
    """Curves in two parameters and branch switching are not done for a System (guide):
    a ValueError saying so, not an AttributeError from the Oscillator's code reading a
    SystemOrbit as a PeriodicOrbit."""
    from stickslip.analysis.orbits import SpecialPoint
    orb = find_orbit(System(**TWO), q0=[0.466, 1.534], v0=[1.119, -0.492])
    sp = SpecialPoint("period-doubling", "forcing[0].frequency", 1.3, orb)
    two = ("forcing[0].frequency", "contacts[0].belt")
    for call, words in [
            (lambda: continuation(sp, two, ((1.2, 1.4), (0.9, 1.1))),
             "orb: not available for a System yet: curves of special points in two "
             "parameters"),
            (lambda: continuation(sp, at=sp),
             "at: not available for a System yet: branch switching at a period doubling"),
            (lambda: continuation(orb, two, ((1.2, 1.4), (0.9, 1.1))),
             "parameter: a System's orbit is continued in one parameter")]:
        with pytest.raises(ValueError) as e:
            call()
        assert words in str(e.value)


def test_one_mass_branch_has_the_seeds_period_doubling():
    """The period-5 orbit of Fig. 6 (M = N = 1: one harmonic, so forcing[0].frequency is
    the Oscillator's eta) as the one-mass System's orbit of P^11 doubles where the seed's
    branch of H^5 does, to 1e-9, with a multiplier -1 there to 1e-8."""
    osc = Oscillator(eta=1.956, M=1, N=1)
    h = find_orbit(osc, period=5, transient=3000)
    seed = continuation(h, "eta", (1.955, 1.96), ds_max=0.05)
    want = [sp.value for sp in seed.special if sp.kind == "period-doubling"]
    # from a breakaway of the seed's orbit, whole periods later: a state on the orbit
    t_b = float(h.phi[0]) / osc.omega
    near = simulate(osc.system, t_b + h.forcing_periods * 2 * math.pi / osc.omega,
                    q0=[float(h.x[0])], v0=[1.0], t0=t_b)
    orb = find_orbit(osc.system, q0=near.final[1], v0=near.final[2],
                     t0=float(near.final[0]), periods=h.forcing_periods)
    br = continuation(orb, "forcing[0].frequency", (1.955, 1.96), ds_max=0.05,
                      max_points=40)
    got = [sp for sp in br.special if sp.kind == "period-doubling"]
    assert len(want) == 1 and len(got) == 1
    assert abs(got[0].value - want[0]) < 1e-9 and got[0].error <= 1e-10
    assert np.min(np.abs(got[0].orbit.multipliers + 1.0)) < 1e-8


def test_one_mass_branch_ends_at_the_seeds_grazing_stick():
    """Below xv = 0.76 the seed's branch of H turns at two folds and ends where the needed
    force touches the static limit inside the stick (a grazing-stick: H jumps).  The
    one-mass System's branch has the same folds (1e-9) and ends at the same grazing,
    located from its grazing function (static - the interior maximum of |phi| over the
    stick), to 1e-10 and within its own error estimate."""
    osc = HYST.replace(xv=0.75)
    seed = continuation(find_orbit(osc, period=1), "xv", (0.65, 0.8))
    graze = next(sp for sp in seed.special if sp.kind == "grazing-stick")
    near = stroboscopic_map(osc.system, [0.0], [0.5], periods=40)
    br = continuation(find_orbit(osc.system, q0=near.q, v0=near.v), "contacts[0].belt",
                      (0.65, 0.8), ds_max=0.1, max_points=150)
    got = next(sp for sp in br.special if sp.kind == "grazing-stick")
    assert br.special[-1].code == "discontinuity" and "inside stick" in got.detail
    assert abs(got.value - graze.value) < 1e-10 and got.error < 1e-10
    assert abs(got.value - graze.value) <= 2 * got.error + 1e-12
    np.testing.assert_allclose(sorted(sp.value for sp in br.special if sp.kind == "fold"),
                               sorted(sp.value for sp in seed.special if sp.kind == "fold"),
                               rtol=0, atol=1e-9)


def test_a_stick_that_becomes_a_reversal_inside_the_branch():
    """Along forcing[0].amplitude TWO's period-1 orbit goes on through the point where
    contact 0's stick shrinks to a reversal (the stick between slips of opposite signs
    vanishes): the branch reports it ("stick-reversal", located by bisection) and reaches
    both bounds; Newton at fixed amplitude 1e-9 either side of the reported value finds
    the orbit with the stick below and with the reversal above."""
    from stickslip.analysis.orbits.system_orbit import cycle
    s = System(**TWO)
    orb = find_orbit(s, q0=[0.466, 1.534], v0=[1.119, -0.492])
    br = continuation(orb, "forcing[0].amplitude", (0.6, 1.0), ds_max=0.1, max_points=120)
    sp = next(sp for sp in br.special if sp.kind == "stick-reversal")
    assert [e.code for e in (br.special[0], br.special[-1])] == ["bound", "bound"]
    assert sp.error <= 1e-10 and "contact 0" in sp.detail
    sides = []
    for d in (-1e-9, 1e-9):
        o = find_orbit(system_with(s, "forcing[0].amplitude", sp.value + d), q0=sp.orbit.q,
                       v0=sp.orbit.v, t0=sp.orbit.t0)
        sides.append(cycle(o)[0])
    assert sides[0].count("stick") == 1 and sides[1].count("stick") == 0
    assert sides[1].count("reversal") == 2


def test_one_mass_breakaway_branch_has_the_seeds_folds():
    """On the breakaway section (unknowns: the breakaway time, q and v) the one-mass
    System's branch turns at the seed's folds of H to 1e-12."""
    seed = continuation(find_orbit(HYST, period=1), "xv", (0.94, 1.04))
    want = sorted(sp.value for sp in seed.special if sp.kind == "fold")
    orb = find_orbit(HYST.system, q0=[0.5], v0=[0.3], section="breakaway")
    br = continuation(orb, "contacts[0].belt", (0.94, 1.04), ds_max=0.1, max_points=80)
    got = sorted(sp.value for sp in br.special if sp.kind == "fold")
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert br.attrs["map"] == "breakaways of contact 0" and br.q.shape[1] == 1


def test_one_mass_breakaway_branch_in_damping_reaches_both_ends_as_the_seeds():
    """Down to damping 0 past the fold, as the seed's branch in lam (97 points): Newton's
    iterates off the section converge only linearly (the map is one-sidedly smooth
    there), and a corrector cut at 12 iterations shrank the steps to 1e-4: the branch
    crawled to max_points (2000 points, 290 s, ending at 0.0067).  Both ends are the
    seed's end orbits (breakaway phase omega t0 = phi) to 1e-9."""
    seed = continuation(find_orbit(HYST, period=1), "lam", (0.0, 0.1))
    orb = find_orbit(HYST.system, q0=[0.0], v0=[1.0], section="breakaway")
    br = continuation(orb, "damping[0]", (0.0, 0.1), max_points=150)
    assert [sp.kind for sp in br.special] == [sp.kind for sp in seed.special] \
        == ["end", "fold", "end"]
    assert br.special[0].value == br.special[-1].value == 0.0
    omega = HYST.omega
    for got, want in ((br.special[0], seed.special[0]), (br.special[-1], seed.special[-1])):
        phase = (omega * got.orbit.t0) % (2 * math.pi)
        assert abs(phase - want.orbit.phi[0]) < 1e-9


def test_an_unforced_cycle_turns_at_a_fold():
    """Without forcing (only the breakaway section exists) the self-excited cycle of two
    masses, continued in the coupling stiffness, turns at a fold: there a multiplier is
    +1, and at one value past the fold's side the branch holds two distinct cycles, each
    closing under the solve_ivp reference to 1e-8."""
    from ndof_reference import reference_run
    s = System(**{**TWO, "forcing": [], "damping": None})
    orb = find_orbit(s, q0=[0.5, 0.3], section="breakaway", contact=0)
    br = continuation(orb, "stiffness[0,1]", (-0.56, -0.45), ds_max=0.05, max_points=120)
    fold = next(sp for sp in br.special if sp.kind == "fold")
    assert np.min(np.abs(fold.orbit.multipliers - 1)) < 1e-8
    mu = fold.value + 1e-3
    k = br["stiffness_0_1"].values
    near = [i for i in range(len(k) - 1) if (k[i] - mu) * (k[i + 1] - mu) <= 0]
    assert len(near) >= 2
    cycles = []
    for i in near[:2]:
        o = find_orbit(system_with(s, "stiffness[0,1]", mu), q0=br.q.values[i],
                       v0=br.v.values[i], section="breakaway", contact=0)
        _, (q, v) = reference_run(o.system, o.period_time, o.q, o.v)
        assert np.abs(np.concatenate([q - o.q, v - o.v])).max() < 1e-8
        cycles.append(np.concatenate([o.q, o.v]))
    assert np.abs(cycles[0] - cycles[1]).max() > 1e-3


def test_the_multiplier_detectors_locate_a_known_crossing():
    """The detectors on a branch whose multipliers are known in closed form (a stand-in
    for the corrector: mu = s along the step, multipliers r e^{+-i theta} with r = mu,
    a real one -mu / 1.1 and a zero one): the Neimark-Sacker point at mu = 1 (the pair on
    the unit circle) and no fold; then the real multiplier -mu / 1.1 crossing -1 at
    mu = 1.1 is a period doubling.  Each located to 1e-10 of the exact value."""
    from types import SimpleNamespace as NS

    from stickslip.analysis.orbits.system_continuation import Multipliers, Point

    def at(mu):
        m = np.array([mu * np.exp(0.7j), mu * np.exp(-0.7j), -mu / 1.1, 0.0])
        return Point(np.array([mu]), NS(multipliers=m), tangent=np.array([1.0]))

    branch = NS(parameter="mu", correct=lambda a, x, with_tangent=True: at(a.mu + x))
    found = Multipliers().between(branch, at(0.9), at(1.05))
    assert [sp.kind for _, sp in found] == ["neimark-sacker"]
    assert abs(found[0][1].value - 1.0) < 1e-10
    found = Multipliers().between(branch, at(1.05), at(1.2))
    assert [sp.kind for _, sp in found] == ["period-doubling"]
    assert abs(found[0][1].value - 1.1) < 1e-10


def test_a_branch_reaches_a_bound_at_the_edge_of_the_parameters_range():
    """TWO's orbit continued down in damping[0,0] to the bound 0 (the edge of its range:
    a negative damping is refused) ends on the bound, not 1e-6 above it ("the corrector
    failed": F_mu's central difference stepped below 0 there); the end's orbit is the
    one find_orbit solves at damping 0 from it, to 1e-10."""
    s = System(**TWO)
    near = stroboscopic_map(s, [0.0, 0.0], [0.3, -0.2], periods=30)
    orb = find_orbit(s, q0=near.q, v0=near.v)
    br = continuation(orb, "damping[0,0]", (0.0, 0.05), ds_max=0.05, max_points=60)
    end = br.special[0]
    assert end.code == "bound" and end.value == 0.0
    o = find_orbit(system_with(s, "damping[0,0]", 0.0), q0=end.orbit.q, v0=end.orbit.v,
                   t0=end.orbit.t0)
    gap = np.abs(np.concatenate([o.q - end.orbit.q, o.v - end.orbit.v])).max()
    assert gap < 1e-10 and end.orbit.residual <= 1e-12


def _section_jacobian_by_differences(orb, h=1e-6):
    """The breakaway map's Jacobian on its section, by central differences of
    breakaway_map (not the saltation product): a 2 x 2 matrix A with P'(u) T = T A, T an
    orthonormal basis of the section's tangent (the range of the claimed Jacobian: every
    image lies on the section, so the range is tangent to it).  The perturbed starts are
    section points (on_section): rounding may put one a hair inside the static limit,
    where its own breakaway would otherwise count as the first return."""
    from stickslip.analysis.system_map import breakaway_map
    u = np.concatenate([orb.q, orb.v])
    T = np.linalg.svd(orb.jacobian)[0][:, :2]
    n = len(orb.q)

    def image(w):
        st = breakaway_map(orb.system, w[:n], w[n:], 0.0, contact=0, on_section=True)
        return np.concatenate([st.q, st.v])

    JT = np.column_stack([(image(u + h * t) - image(u - h * t)) / (2 * h) for t in T.T])
    return np.linalg.pinv(T) @ JT, JT - orb.jacobian @ T


def _belt0(s, b0):
    return system_with(s, "contacts[0].belt", b0)


def test_an_unforced_cycle_loses_stability_at_a_neimark_sacker_point():
    """TWO without forcing and damping: its self-excited stick-slip cycle (mass 0 sticks
    once a cycle, mass 1 slips throughout), continued down in contacts[0].belt, meets a
    real Neimark-Sacker point near 0.2706, where a complex pair of the breakaway map's
    multipliers leaves the unit circle (the cycle's stability passes to a torus).  Checked
    by methods independent of the continuation and of the saltation Jacobian: Newton's
    orbit at the reported value has |m| = 1 to 1e-10 (|m| changes by ~1.2 per unit of
    belt speed, so the point is located to ~1e-10); the map's Jacobian on the section by
    central differences has that pair's modulus 1 to 1e-8; the solve_ivp reference closes
    the orbit to 1e-8; and iterated from the orbit plus 1e-7 along the section, a
    perturbation decays over 150 returns 0.005 above the point and grows 0.005 below."""
    from ndof_reference import reference_run

    from stickslip.analysis.system_map import breakaway_map
    s = System(**{**TWO, "forcing": [], "damping": None})
    orb = find_orbit(_belt0(s, 0.28), q0=[0.5, 0.3], section="breakaway", contact=0)
    br = continuation(orb, "contacts[0].belt", (0.26, 0.28), ds_max=0.01, max_points=30)
    ns = [sp for sp in br.special if sp.kind == "neimark-sacker"]
    assert len(ns) == 1 and abs(ns[0].value - 0.2706) < 1e-3 and ns[0].error <= 1e-10
    at = find_orbit(_belt0(s, ns[0].value), q0=ns[0].orbit.q, v0=ns[0].orbit.v,
                    section="breakaway", contact=0)
    pair = at.multipliers[np.abs(at.multipliers.imag) > 0.5]
    assert len(pair) == 2 and np.abs(np.abs(pair) - 1).max() < 1e-10
    A, miss = _section_jacobian_by_differences(at)
    assert np.abs(miss).max() < 1e-7
    assert np.abs(np.abs(np.linalg.eigvals(A)) - 1).max() < 1e-8
    _, (q, v) = reference_run(at.system, at.period_time, at.q, at.v)
    assert np.abs(np.concatenate([q - at.q, v - at.v])).max() < 1e-8
    growth = []
    for b0 in (ns[0].value + 0.005, ns[0].value - 0.005):
        o = find_orbit(_belt0(s, b0), q0=at.q, v0=at.v, section="breakaway", contact=0)
        u = np.concatenate([o.q, o.v])
        w = u + 1e-7 * np.linalg.svd(o.jacobian)[0][:, 0]
        st = breakaway_map(o.system, w[:2], w[2:], 0.0, contact=0, returns=150, t_max=2000.0,
                           on_section=True)
        growth.append(np.abs(np.concatenate([st.q, st.v]) - u).max() / 1e-7)
    assert growth[0] < 0.6 and growth[1] > 1.6, growth
