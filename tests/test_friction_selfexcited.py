"""The unforced (u0 = 0) self-excited oscillator of a velocity-weakening law (issue 21).

* steady sliding's eigenvalues (from the engine's variational matrix) against the roots of
  the analytic linearisation l^2 + (lam + mu'(x_v)) l + 1 = 0, mu' written out here;
* the Hopf point of the continued equilibrium against its closed form
  x_vH = vs ln((static - kinetic) / (vs lam)) (exponential Stribeck, no viscous term);
* the stick-slip cycle: period against solve_ivp (tests/friction_reference.py), the stick
  duration against the closed form of the stick, and which attractor a start ends on;
* the map of an autonomous system is a rotation: H' = 1 and the exponent 0.
"""

import math

import numpy as np
import pytest
from friction_reference import reference_run
from scipy.optimize import brentq

import stickslip as ss
from stickslip.friction import Rational, Stribeck

S, K, VS, LAM = 1.0, 0.5, 0.5, 0.05


def stribeck_slope(s, static, kinetic, vs, viscous=0.0):
    return -(static - kinetic) / vs * math.exp(-s / vs) + viscous


@pytest.mark.parametrize("law, slope", [
    (Stribeck(S, K, VS), lambda xv: stribeck_slope(xv, S, K, VS)),
    (Stribeck(S, K, VS, viscous=0.2), lambda xv: stribeck_slope(xv, S, K, VS, 0.2)),
    (Rational(1.3, 0.9), lambda xv: -1.3 * 0.9 / (1 + 0.9 * xv) ** 2),
])
@pytest.mark.parametrize("xv", [0.2, 1.0, 1.6, 3.0])
def test_equilibrium_eigenvalues_match_the_linearisation(law, slope, xv):
    eq = ss.find_equilibrium(ss.Oscillator(friction=law, u0=0.0, lam=LAM, xv=xv))
    c = LAM + slope(xv)
    roots = sorted(np.roots([1.0, c, 1.0]), key=lambda z: (z.real, z.imag))
    assert eq.x == pytest.approx(law.mu(xv), rel=1e-15) and eq.v == 0.0 and eq.direction == -1
    assert eq.damping == pytest.approx(c, rel=1e-12)
    assert np.max(np.abs(eq.eigenvalues - roots)) <= 1e-10
    assert eq.stability == ("stable" if c > 0 else "unstable")


def test_hopf_point_matches_its_closed_form():
    eq = ss.find_equilibrium(ss.Oscillator(friction=Stribeck(S, K, VS), u0=0.0, lam=LAM, xv=1.0))
    branch = ss.continuation(eq, "xv", (0.5, 2.5))
    hopf = [sp for sp in branch.special if sp.kind == "hopf"]
    assert len(hopf) == 1
    assert abs(hopf[0].value - VS * math.log((S - K) / (VS * LAM))) <= 1e-10
    assert bool(branch.stable.values[0]) is False and bool(branch.stable.values[-1]) is True
    # the law's own parameter, by path: vs with vs ln((S - K)/(vs lam)) = x_v = 1
    vb = ss.continuation(eq, "friction.vs", (0.2, 0.9))
    vh = [sp.value for sp in vb.special if sp.kind == "hopf"]
    exact = brentq(lambda v: v * math.log((S - K) / (v * LAM)) - 1.0, 0.2, 0.45, xtol=1e-15)
    assert len(vh) == 1 and abs(vh[0] - exact) <= 1e-10


def test_stick_slip_cycle_against_solve_ivp_and_the_stick_closed_form():
    osc = ss.Oscillator(friction=Stribeck(S, K, VS), u0=0.0, lam=LAM, xv=0.3)
    cyc = ss.stick_slip_cycle(osc)
    assert cyc.attractor == "stick-slip"
    ref = [t for k, t in reference_run(osc, 60.0) if k == "stick-slip"]
    assert abs(cyc.period - (ref[-1] - ref[-2])) <= 1e-8
    assert [m for m, _ in cyc.segments] == [-1, 0]
    ev = cyc.trajectory.events
    stick = ev.x[ev.kind == "slip-stick"][-1]
    # stuck at x moving with the belt until G = -lam xv - x = -mu(0)
    assert cyc.stick_time == pytest.approx((S - LAM * 0.3 - stick) / 0.3, rel=1e-10)
    assert cyc.slip_time + cyc.stick_time == pytest.approx(cyc.period, rel=1e-14)
    # the mass runs on past the breakaway x (v = x_v > 0 there) and turns where v = 0
    assert cyc.x_max > S - LAM * 0.3 and cyc.x_min <= stick
    assert 0 < cyc.amplitude < 2


def test_which_attractor_a_start_ends_on():
    osc = ss.Oscillator(friction=Stribeck(S, K, VS), u0=0.0, lam=LAM, xv=2.0)
    eq = ss.find_equilibrium(osc)
    assert eq.stability == "stable"
    assert ss.stick_slip_cycle(osc, x0=eq.x + 0.01, v0=0.0).attractor == "steady sliding"
    assert ss.stick_slip_cycle(osc).attractor == "stick-slip"     # bistable: from the belt


def test_unforced_map_is_a_rotation():
    osc = ss.Oscillator(friction=Stribeck(S, K, VS), u0=0.0, lam=LAM, xv=0.3)
    orbit = ss.stick_slip_map(osc, 10, transient=2)
    assert orbit.stop_reason is None
    assert np.max(np.abs(orbit.derivative - 1.0)) <= 1e-9
    assert abs(ss.lyapunov(osc, n=50, transient=5).exponent) <= 1e-9


@pytest.mark.parametrize("kw, words", [(dict(u0=0.3), "needs an unforced oscillator"),
                                       (dict(u0=0.0, xv=0.0), "needs a moving belt")])
def test_equilibrium_refuses_forced_or_resting_belts(kw, words):
    with pytest.raises(ValueError, match=words):
        ss.find_equilibrium(ss.Oscillator(friction=Stribeck(S, K, VS), lam=LAM, **kw))


@pytest.mark.parametrize("tool", [ss.find_orbit, ss.periodic_orbits])
def test_orbit_tools_point_unforced_systems_to_the_cycle(tool):
    osc = ss.Oscillator(friction=Stribeck(S, K, VS), u0=0.0, lam=LAM, xv=0.3)
    with pytest.raises(ValueError, match="use stickslip.stick_slip_cycle"):
        tool(osc)


def first_approach(osc):
    """max of w over the first approach of the slip from the breakaway state back towards
    the belt, by solve_ivp (DOP853, rtol 1e-12, dense output), the slip continued through
    w = 0 (no event): >= 0 the cycle sticks, < 0 it slips past the belt."""
    from scipy.integrate import solve_ivp
    lam, xv, mu = osc.lam, osc.xv, osc.law.mu
    x_b = osc.xfs - lam * xv                          # G = -lam xv - x = -mu(0)

    def rhs(t, y):
        return [y[1], -lam * y[1] - y[0] + mu(xv - y[1])]    # slip with w < 0
    sol = solve_ivp(rhs, (0.0, 4 * np.pi), [x_b, xv], method="DOP853", rtol=1e-12,
                    atol=1e-13, dense_output=True)
    t = np.linspace(0.0, 4 * np.pi, 40001)
    w = sol.sol(t)[1] - xv
    i = int(np.argmin(w[: len(t) // 2]))
    while w[i + 1] > w[i]:                            # up to the first local maximum
        i += 1
    return float(w[i])


def test_cycle_grazing_against_solve_ivp():
    osc = ss.Oscillator(friction=Stribeck(S, K, VS), u0=0.0, lam=LAM, xv=1.0)
    g = ss.cycle_grazing(osc, "xv", (2.5, 3.5))
    assert g.kind == "grazing-slip" and g.error <= 1e-10
    below = osc.replace(xv=g.value - 1e-6)
    above = osc.replace(xv=g.value + 1e-6)
    assert first_approach(below) > 0 > first_approach(above)
    assert ss.stick_slip_cycle(below).attractor == "stick-slip"
    with pytest.raises(ValueError, match="do not bracket a grazing"):
        ss.cycle_grazing(osc, "xv", (0.5, 2.0))


@pytest.mark.parametrize("lam", [0.05, 0.0, 3.0])
def test_coulomb_steady_sliding_has_the_damped_oscillators_eigenvalues(lam):
    """Coulomb friction, u0 = 0: steady sliding is x* = x_fk, v = 0, and small motions about
    it (below belt speed) are exactly x'' + lam x' + x = 0.  find_equilibrium gave
    eigenvalues [0, 0] and 'neutral' for every lam: the slip search proves at once that the
    slip from the equilibrium never ends and carried no transition matrix.  Checked against
    simulate's exact motion from a small perturbation, predicted by the eigenvalues."""
    osc = ss.Oscillator(u0=0.0, lam=lam)
    eq = ss.find_equilibrium(osc)
    assert eq.x == osc.xfk
    assert eq.stability == ("neutral" if lam == 0 else "stable")
    l1, l2 = eq.eigenvalues
    assert abs(l1 * l2 - 1) < 1e-12 and abs(l1 + l2 + lam) < 1e-12
    d, t = 0.01, 30.0
    tr = ss.simulate(osc, t, x0=osc.xfk + d, v0=0.0)
    assert len(tr.events) == 0
    # x - x* = c1 e^(l1 t) + c2 e^(l2 t) with x - x* = d, x' = 0 at t = 0
    c1 = d * l2 / (l2 - l1) if l1 != l2 else d
    c2 = d - c1
    predicted = (c1 * np.exp(l1 * t) + c2 * np.exp(l2 * t)).real
    assert tr.final[1] - osc.xfk == pytest.approx(predicted, abs=1e-12)
