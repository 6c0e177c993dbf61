"""The Poincare map of an n-DOF System at the breakaways of one contact (issue 22), with
its exact Jacobian, and the periodic orbits on it; each against an independent method: the
seed's 1-DOF map H with H' (the Oscillator's engine), finite differences of the map, the
same orbit as a fixed point of the stroboscopic map, and the solve_ivp reference."""

import math

import numpy as np
import pytest
from ndof_reference import reference_run
from test_ndof import TWO

from stickslip import Oscillator, System, find_orbit, periodic_orbits, simulate, stick_slip_map
from stickslip.analysis.system_map import breakaway_map, stroboscopic_map

OSC = Oscillator(eta=0.55, u0=1.0, lam=0.05)
# TWO without forcing or damping: a self-excited stick-slip cycle of both contacts
UNFORCED = {**TWO, "forcing": [], "damping": None}


def test_one_mass_breakaway_map_is_the_seed_map_H():
    """Iterated from the seed's default start, the one-mass System's breakaway map gives
    the seed's breakaway times (1-DOF engine) to 1e-13, and its Jacobian, applied to a
    tangent of the section (the image of any vector is one), gives H'(phi) to 1e-12."""
    seed = stick_slip_map(OSC, 8, transient=0)
    st = breakaway_map(OSC.system, [0.0], None, 0.0)
    times, slopes, tangent = [st.t], [], None
    for _ in range(7):
        nxt = breakaway_map(OSC.system, st.q, st.v, st.t)
        if tangent is not None:
            slopes.append((nxt.jacobian @ tangent)[0] / tangent[0])
        tangent = nxt.jacobian[:, 0]
        st = nxt
        times.append(st.t)
        assert st.direction == seed.direction[len(times) - 1]
    np.testing.assert_allclose(times, seed.t, rtol=0, atol=1e-13)
    np.testing.assert_allclose(slopes, seed.derivative[1:7], rtol=0, atol=1e-12)


def _mid_stick(s):
    """A state in the middle of a stick of contact 0 while contact 1 slips fast."""
    tr = simulate(s, 30.0, q0=[0.0, 0.0], v0=[0.3, -0.2])
    ev = tr.events
    for a, b in zip(range(len(ev)), range(1, len(ev))):
        if (ev.kind[a], ev.contact[a], ev.kind[b], ev.contact[b]) == \
                ("slip-stick", 0, "stick-slip", 0):
            t = 0.5 * (ev.time[a] + ev.time[b])
            q, v = tr(t)
            if abs(v[1] - s.belts[1]) > 0.2:
                return t, q, v
    raise AssertionError("no such stick")


def test_breakaway_jacobian_against_finite_differences():
    """From a start stuck at contact 0 (the map is smooth there), d(t1, q1, v1) by central
    differences in t0, q0 and the free velocity v0[1] (v0[0] stays on the belt) is the
    exact Jacobian's column, to 1e-6 relative; the map passes events of both contacts."""
    s = System(**TWO)
    t0, q0, v0 = _mid_stick(s)
    st = breakaway_map(s, q0, v0, t0, contact=0, returns=2)
    assert st.events >= 4 and set(st.run.events.contact[:st.events]) == {0, 1}

    def image(x):
        got = breakaway_map(s, x[1:3], x[3:], x[0], contact=0, returns=2)
        return np.concatenate([[got.t], got.q, got.v])
    x0 = np.concatenate([[t0], q0, v0])
    h = 1e-6
    for col in (0, 1, 2, 4):
        e = np.zeros(5)
        e[col] = h
        fd = (image(x0 + e) - image(x0 - e)) / (2 * h)
        np.testing.assert_allclose(fd, st.jacobian[:, col], rtol=0,
                                   atol=1e-6 * (1 + np.abs(st.jacobian[:, col]).max()))


def test_section_orbit_is_the_strobe_orbit():
    """The period-1 orbit of TWO found on the breakaway section of contact 0 is the one
    found on the stroboscopic section: its nonzero multipliers are the strobe orbit's
    (2n - 1 = 3 of the 5; the strobe's fourth is the stick's 0), its breakaway is a
    breakaway of the strobe orbit's motion, and its cycle lasts one forcing period."""
    s = System(**TWO)
    T = 2 * math.pi / 1.3
    sec = find_orbit(s, q0=[0.0, 0.0], v0=[0.3, -0.2], section="breakaway", contact=0)
    assert sec.section == "breakaway" and sec.contact == 0 and sec.residual <= 1e-12
    assert abs(sec.period_time - T) < 1e-10
    near = simulate(s, sec.t0 + 0.5 * T, q0=sec.q, v0=sec.v, t0=sec.t0)
    strobe = find_orbit(s, q0=near.final[1], v0=near.final[2], t0=sec.t0 + 0.5 * T)
    live = sec.multipliers[np.abs(sec.multipliers) > 1e-12]
    assert len(live) == 3 and abs(strobe.multipliers[-1]) < 1e-12
    np.testing.assert_allclose(np.sort_complex(live), np.sort_complex(strobe.multipliers[:3]),
                               rtol=0, atol=1e-9)
    run = simulate(s, strobe.t0 + T, q0=strobe.q, v0=strobe.v, t0=strobe.t0)
    ev = run.events
    k = np.flatnonzero((ev.kind == "stick-slip") & (ev.contact == 0))
    assert len(k) == 1
    assert abs((ev.time[k[0]] - sec.t0) / T - round((ev.time[k[0]] - sec.t0) / T)) < 1e-10
    np.testing.assert_allclose(np.concatenate([ev.q[k[0]], ev.v[k[0]]]), sec.states[0],
                               rtol=0, atol=1e-10)
    assert sec.segments[0] == ("slip-", "reversal", "slip+", "stick")


def test_one_mass_section_orbit_is_the_seed_orbit_of_H():
    """The one-mass System's orbit on its breakaway section is the seed's orbit of H: the
    same phase, and the multipliers {H'^p, 0, 0}."""
    h = find_orbit(OSC, period=1)
    orb = find_orbit(OSC.system, q0=[0.3], v0=[0.2], section="breakaway")
    assert abs(math.remainder(orb.t0 * OSC.omega - h.phi[0], 2 * math.pi)) < 1e-12
    assert abs(orb.multipliers[0] - h.multiplier) < 1e-10
    assert np.abs(orb.multipliers[1:]).max() < 1e-12
    assert orb.segments == (h.signature,)


def test_an_unforced_cycle_closes_under_the_reference():
    """Without forcing (no stroboscopic map), the self-excited stick-slip cycle is a fixed
    point of the breakaway map on (q, v): the solve_ivp reference run from it for its
    period comes back to it to 1e-8, with the events its segments name; a perturbation
    along the section comes back multiplied by the leading multiplier."""
    s = System(**UNFORCED)
    orb = find_orbit(s, q0=[0.5, 0.3], section="breakaway", contact=0)
    assert orb.jacobian.shape == (4, 4) and orb.residual <= 1e-12
    events, (q, v) = reference_run(s, orb.period_time, orb.q, orb.v)
    assert np.abs(np.concatenate([q - orb.q, v - orb.v])).max() < 1e-8
    assert [k for _, k, c in events if c == 0] == ["stick-slip", "slip-stick"]
    lam, vec = np.linalg.eig(orb.jacobian)
    lead = int(np.argmax(np.abs(lam)))
    d = 1e-6 * vec[:, lead].real
    back = breakaway_map(s, orb.q + d[:2], orb.v + d[2:], 0.0)
    np.testing.assert_allclose(np.concatenate([back.q, back.v]) - np.concatenate([orb.q, orb.v]),
                               lam[lead].real * d, rtol=0, atol=1e-9)
    assert len(periodic_orbits(s, starts=[([0.5, 0.3], None), (orb.q, orb.v)],
                               section="breakaway")) == 1


@pytest.mark.parametrize("call, words", [
    (lambda s: breakaway_map(s, [0, 0], None, contact=2), "contact must be an integer in [0, 1]"),
    (lambda s: breakaway_map(s, [0, 0], None, returns=0), "returns must be an integer"),
    (lambda s: breakaway_map(s, [0, 0], None, t_max=0.0), "t_max must be > 0"),
    (lambda s: breakaway_map(System(**{**TWO, "forcing": []}), [0, 0], [0.3, -0.2],
                             t_max=50.0), "contact: contact 0 has 0 breakaway(s)"),
    (lambda s: find_orbit(s, section="poincare"), "section must be one of strobe, breakaway"),
    (lambda s: find_orbit(s, contact=1), "contact is for section='breakaway'"),
    (lambda s: find_orbit(Oscillator(), section="breakaway"), "section is for a System"),
    (lambda s: periodic_orbits(s, starts=[([0, 0], None)], contact=1),
     "contact is for section='breakaway'"),
], ids=lambda x: x if isinstance(x, str) else "")
def test_bad_input_names_the_parameter(call, words):
    with pytest.raises(ValueError) as e:
        call(System(**TWO))
    assert words in str(e.value)
