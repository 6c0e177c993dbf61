"""Periodic orbits of an n-DOF System (fixed points of the stroboscopic map P^k), each
against an independent method: the seed's 1-DOF orbits (maps P and H of the Oscillator),
the growth of a perturbation under the full map (simulate), and the solve_ivp reference
(tests/ndof_reference.py) for the closure and the events of each contact."""

import math

import numpy as np
import pytest
from ndof_reference import reference_run
from test_ndof import THREE, TWO

from stickslip import (Contact, Harmonic, Oscillator, System, find_orbit, periodic_orbits,
                       simulate)
from stickslip.analysis.orbits import find_strobe_orbit
from stickslip.analysis.system_map import stroboscopic_map
from stickslip.friction import Coulomb

T2 = 2 * math.pi / 1.3                       # TWO's forcing period
# THREE with its second harmonic at twice the first frequency: a periodic forcing
THREE_PERIODIC = {**THREE, "forcing": [Harmonic(dof=0, amplitude=0.8, frequency=0.9),
                                       Harmonic(dof=2, amplitude=0.6, frequency=1.8,
                                                phase=0.4)]}


@pytest.fixture(scope="module")
def two():
    """TWO, a point near its attractor (a period-2 orbit), and that orbit."""
    s = System(**TWO)
    near = stroboscopic_map(s, [0.0, 0.0], [0.3, -0.2], periods=30)
    return s, near, find_orbit(s, q0=near.q, v0=near.v, periods=2)


# -- a one-mass System is the seed's Oscillator ----------------------------------------------
@pytest.mark.parametrize("osc, start, sticks", [
    (Oscillator(eta=0.55, u0=1.0, lam=0.05), None, True),     # stick-slip
    (Oscillator.general(0.8, (1.0,), (1,), lam=0.05, xfk=0.3, xfs=0.35, xv=0.2),
     ([1.0], [0.5]), False),                                  # slip with reversals only
], ids=["stick-slip", "slip-only"])
def test_one_mass_orbit_is_the_seed_orbit(osc, start, sticks):
    """The System's orbit (general n-DOF path) is the seed's stroboscopic orbit of the
    Oscillator (the 1-DOF engine): the same state, multipliers and segments; where it
    sticks, its nonzero multiplier is the seed's multiplier of the breakaway map H."""
    if start is None:
        near = stroboscopic_map(osc.system, [0.3], [0.2], periods=30)
        start = (near.q, near.v)
    orb = find_orbit(osc.system, q0=start[0], v0=start[1], periods=1)
    seed = find_strobe_orbit(osc, float(orb.q[0]), float(orb.v[0]), periods=1)
    np.testing.assert_allclose([orb.q[0], orb.v[0]], [seed.x, seed.v], rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.sort_complex(orb.multipliers),
                               np.sort_complex(seed.multipliers), rtol=0, atol=1e-10)
    assert orb.segments == (seed.signature,)
    assert orb.residual <= 1e-12 and orb.stable == seed.stable
    if sticks:                      # a stick: one lost direction, the other is H's
        h = find_orbit(osc, period=1)
        assert abs(orb.multipliers[1]) < 1e-12
        assert abs(orb.multipliers[0] - h.multiplier) < 1e-10
    else:
        assert "stick" not in orb.segments[0] and "reversal" in orb.segments[0]


# -- multipliers against the growth of a perturbation ---------------------------------------
def test_multipliers_against_the_growth_of_a_perturbation(two):
    """A perturbation along the leading Floquet eigenvector, mapped by the full motion
    (simulate over two periods), comes back multiplied by the leading multiplier; a random
    one shrinks at the rate of max |multiplier| (power iteration with the full map)."""
    s, _, orb = two
    assert orb.periods == 2 and orb.residual <= 1e-12
    u = np.concatenate([orb.q, orb.v])

    def full_map(w):
        tr = simulate(s, 2 * T2, q0=w[:2], v0=w[2:])
        return np.concatenate([tr.final[1], tr.final[2]])
    lam, vec = np.linalg.eig(orb.jacobian)
    lead = int(np.argmax(np.abs(lam)))
    assert abs(lam[lead].imag) == 0 and lam[lead] == orb.multipliers[0]
    d = 1e-6 * vec[:, lead].real
    np.testing.assert_allclose(full_map(u + d) - u, lam[lead].real * d, rtol=0,
                               atol=1e-3 * np.abs(d).max())
    d, logs = 1e-6 * np.random.default_rng(2).normal(size=4), []
    for _ in range(30):
        grown = full_map(u + d) - u
        logs.append(np.log(np.linalg.norm(grown) / np.linalg.norm(d)))
        d = grown * (1e-6 / np.linalg.norm(grown))
    assert abs(np.mean(logs[10:]) - np.log(np.abs(orb.multipliers).max())) < 0.02
    assert abs(orb.multipliers[-1]) < 1e-12             # contacts stick: a lost direction


# -- closure and events under the independent solve_ivp reference ---------------------------
def _transitions(names):
    """The events of one contact's segment names: stick-slip, slip-stick, reversal."""
    out = []
    for a, b in zip(names, names[1:]):
        if b == "reversal":
            out.append("reversal")
        elif b == "stick":
            out.append("slip-stick")
        elif a == "stick":
            out.append("stick-slip")
    return out


@pytest.mark.parametrize("params, periods, period", [(TWO, 2, T2),
                                                     (THREE_PERIODIC, 1, 2 * math.pi / 0.9)],
                         ids=["two-masses", "three-masses"])
def test_orbit_closes_under_the_solve_ivp_reference(params, periods, period):
    """From the orbit's state, the independent reference (DOP853, its own events and mode
    switching) comes back to it after k periods to 1e-8, with each contact's events in the
    order the orbit's segments name them."""
    s = System(**params)
    near = stroboscopic_map(s, np.zeros(s.n), 0.1 * np.ones(s.n), periods=30)
    orb = find_orbit(s, q0=near.q, v0=near.v, periods=periods)
    events, (q, v) = reference_run(s, periods * period, orb.q, orb.v)
    assert np.abs(np.concatenate([q - orb.q, v - orb.v])).max() < 1e-8
    assert sum(k == "slip-stick" for _, k, _ in events) >= 2
    for c, names in enumerate(orb.segments):
        assert _transitions(names) == [k for _, k, cc in events if cc == c]


# -- minimal period, several starts ---------------------------------------------------------
def test_an_orbit_of_smaller_period_is_refused(two):
    s, _, orb = two
    with pytest.raises(ValueError, match=r"periods: .* minimal period 2, not 4.*periods=2"):
        find_orbit(s, q0=orb.q, v0=orb.v, periods=4)
    assert periodic_orbits(s, periods=4, starts=[(orb.q, orb.v)]) == []


def test_periodic_orbits_from_several_starts(two):
    """Starts on the period-2 orbit, at its other phase, near it, and on the coexisting
    period-1 orbit give two orbits: the period-1 one (asked for) and, with periods=2, the
    period-2 one once (its two phases are one orbit; the period-1 orbit is not period 2)."""
    s, near, orb = two
    one = find_orbit(s, q0=near.q, v0=near.v, periods=1)
    assert np.abs(np.concatenate([one.q, one.v]) - orb.states[0]).max() > 0.1
    starts = [(orb.q, orb.v), (orb.states[1][:2], orb.states[1][2:]),
              (near.q + 1e-3, near.v), (one.q, one.v), ([3.0, 3.0], [0.0, 0.0])]
    got = periodic_orbits(s, periods=2, starts=starts)
    assert len(got) == 1 and got[0].periods == 2
    gap = np.abs(got[0].states[:, None, :] - orb.states[None]).max(axis=2)
    assert np.all(gap.min(axis=1) < 1e-9)             # the same states, in some phase
    ones = periodic_orbits(s, periods=1, starts=starts)
    assert len(ones) == 1 and np.abs(ones[0].q - one.q).max() < 1e-9


# -- failures and bad input -----------------------------------------------------------------
def test_a_start_that_does_not_converge_says_why(two):
    s = two[0]
    with pytest.raises(ValueError, match=r"q0, v0: Newton on P\^2\(u\) - u .* did not "
                                         r"converge in 1 iteration\(s\): \|P\(u\) - u\| ="):
        find_orbit(s, q0=[3.0, 3.0], v0=[0.0, 0.0], periods=2, max_iter=1)


UNFORCED = {**TWO, "forcing": []}
NOT_PERIODIC = {**TWO, "forcing": [Harmonic(0, 0.6, 1.3), Harmonic(1, 0.2, 1.7)]}


@pytest.mark.parametrize("call, words", [
    (lambda s: find_orbit(s, periods=0), "periods must be an integer in [1, 1000]"),
    (lambda s: find_orbit(s, q0=[0.0], periods=1), "q0 must be a finite vector of 2"),
    (lambda s: find_orbit(s, v0=[0.0, math.nan]), "v0 must be a finite vector"),
    (lambda s: find_orbit(s, max_iter=0), "max_iter must be an integer in [1, 10000]"),
    (lambda s: find_orbit(s, t0="a"), "t0"),
    (lambda s: find_orbit(s, phi=1.0), "phi is for an Oscillator"),
    (lambda s: find_orbit(s, period=2), "period is for an Oscillator"),
    (lambda s: find_orbit(System(**UNFORCED)), "forcing: the stroboscopic map (section="
     "'strobe', the default) needs harmonic forcing, a frequency > 0; without forcing use "
     "section='breakaway'"),
    (lambda s: find_orbit(System(**NOT_PERIODIC)), "forcing[1].frequency must be an integer"),
    (lambda s: find_orbit(Oscillator(), q0=[0.0]), "q0 is for a System"),
    (lambda s: find_orbit(Oscillator(), periods=2), "periods is for a System"),
    (lambda s: periodic_orbits(s, periods=2), "starts must be a non-empty sequence"),
    (lambda s: periodic_orbits(s, starts=[5]), "starts[0] must be a pair"),
    (lambda s: periodic_orbits(s, starts=[([0, 0], [0, 0]), ([0.0], [0, 0])]),
     "starts[1]: q0 must be"),
    (lambda s: periodic_orbits(s, starts=[(0, 0)], n_grid=64), "n_grid is for an Osc"),
    (lambda s: periodic_orbits(Oscillator(), starts=[(0, 0)]), "starts is for a System"),
], ids=lambda x: x if isinstance(x, str) else "")
def test_bad_input_names_the_parameter(two, call, words):
    with pytest.raises(ValueError) as e:
        call(two[0])
    assert words in str(e.value)


def test_an_orbit_with_a_contact_between_masses():
    """Friction between the two masses (a direction contact, belt 0) beside a belt contact:
    the orbit (contact 0 sticks, contact 1 reverses twice) closes under the reference, and
    the stick forgets a velocity (a zero multiplier).  (A start stuck on its belt is the
    one-mass stick-slip case above: its orbit starts in a stick.)"""
    s = System(mass=[1.0, 1.0], stiffness=[[1.2, -0.4], [-0.4, 1.0]], damping=[0.05, 0.05],
               contacts=[Contact(dof=0, belt=0.6, friction=Coulomb(1.0, 0.7)),
                         Contact(direction=(1.0, -1.0), belt=0.0,
                                 friction=Coulomb(0.3, 0.2))],
               forcing=[Harmonic(1, 0.9, 1.1)])
    near = stroboscopic_map(s, [0.0, 0.0], [0.0, 0.0], periods=30)
    orb = find_orbit(s, q0=near.q, v0=near.v)
    events, (q, v) = reference_run(s, 2 * math.pi / 1.1, orb.q, orb.v)
    assert np.abs(np.concatenate([q - orb.q, v - orb.v])).max() < 1e-8
    assert "stick" in orb.segments[0] and orb.segments[1].count("reversal") == 2
    assert abs(orb.multipliers[-1]) < 1e-12
