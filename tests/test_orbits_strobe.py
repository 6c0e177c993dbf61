"""Orbits that never stick, by the stroboscopic map P: Den Hartog's exact solution, and P
against H where the orbit does stick.

Den Hartog (1931): for x_v = 0, lam = 0, x_fs = x_fk = F and the force P cos(r tau), the
non-stop steady motion has amplitude x0 = P sqrt(V^2 - (F/P)^2 U^2), V = 1/(1 - r^2),
U = sin(pi/r) / (r (1 + cos(pi/r))).  Where stops begin is checked on the half-cycle
boundary-value problem solved here with scipy (no stickslip code): at the reversal the
needed friction |G| = |-x0 - P cos(phi)| reaches F.
"""

import math

import numpy as np
import pytest
from scipy.optimize import fsolve
from test_orbits import HYST

from stickslip import Oscillator, continuation, find_orbit, simulate
from stickslip.analysis.orbits import find_strobe_orbit

P, F = 1.0, 0.6


def den_hartog(r):
    V = 1 / (1 - r * r)
    U = math.sin(math.pi / r) / (r * (1 + math.cos(math.pi / r)))
    return P * math.sqrt(V * V - (F / P) ** 2 * U * U)


def half_cycle(r):
    """(x0, phi) of the slip x'' + x = -F + P cos(r t + phi) from x = -x0 to x = x0, at rest
    at both ends, half a forcing period apart (the non-stop motion's half cycle)."""
    V, h = 1 / (1 - r * r), math.pi / r

    def eqs(z):
        x0, phi = z
        A, B = -x0 + F - P * V * math.cos(phi), P * V * r * math.sin(phi)
        return [-F + A * math.cos(h) + B * math.sin(h) - P * V * math.cos(phi) - x0,
                -A * math.sin(h) + B * math.cos(h) + P * V * r * math.sin(phi)]
    best = None
    for phi in np.linspace(-3, 3, 13):
        z, _, ok, _ = fsolve(eqs, [den_hartog(r), phi], full_output=True, xtol=1e-14)
        if ok == 1 and z[0] > 0 and (best is None or abs(z[0] - den_hartog(r)) <
                                     abs(best[0] - den_hartog(r))):
            best = z
    return best


def stop_margin_exact(r):
    x0, phi = half_cycle(r)
    return F - abs(-x0 - P * math.cos(phi))       # > 0 would let the mass stop


def oscillator(r):
    return Oscillator.general(r, (P,), (1,), lam=0.0, xfk=F, xfs=F, xv=0.0)


@pytest.mark.parametrize("r0, bounds", [(0.8, (0.55, 0.95)), (1.5, (1.05, 2.5))])
def test_den_hartog_amplitude_and_where_stops_begin(r0, bounds):
    orb = find_strobe_orbit(oscillator(r0), 1.0, 0.5)
    assert orb.signature == ("slip+", "reversal", "slip-", "reversal", "slip+")
    branch = continuation(orb, "eta", bounds, ds=0.01)
    nonstop = branch.signature.values == " ".join(orb.signature)
    assert nonstop.sum() > 20 and (branch.residual.values <= 1e-12).all()
    for r, amp in zip(branch.eta.values[nonstop], branch.x_extreme.values[nonstop]):
        assert abs(amp - den_hartog(r)) <= 1e-12 * max(1.0, den_hartog(r)), r
    stops = [sp for sp in branch.special if sp.kind == "stick-reversal"]
    assert len(stops) == 1
    r_s = stops[0].value
    assert stops[0].error <= 1e-10 and "stick" in stops[0].detail
    # the exact half cycle: |G| = F at the reversal there, and on either side the sign
    assert abs(stop_margin_exact(r_s)) < 1e-9
    side = np.sign(r0 - r_s)       # the non-stop side
    assert stop_margin_exact(r_s + side * 1e-6) < 0 < stop_margin_exact(r_s - side * 1e-6)
    # and the flow itself: on the stopping side the mass does stick near the old orbit
    for s, sticks in ((side, False), (-side, True)):
        osc = oscillator(r_s + s * 1e-4)
        o = find_strobe_orbit(osc, stops[0].orbit.x, stops[0].orbit.v) if not sticks \
            else stops[0].orbit
        tr = simulate(osc, 20 * osc.period, x0=o.x, v0=o.v)
        assert ("slip-stick" in set(tr.events.kind)) == sticks


def test_stroboscopic_multiplier_equals_the_h_multiplier():
    """For an orbit that sticks DP has rank 1: its eigenvalues are 0 and m of H^p."""
    T = HYST.period
    tr = simulate(HYST, 600 * T, dt=T / 4)          # samples at phases 0, pi/2, pi, 3pi/2
    for j, phase in enumerate((0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi)):
        i = len(tr.t) - 4 + j
        o = find_strobe_orbit(HYST, tr.x[i], tr.v[i], phase, 1)
        assert "stick" in o.signature
        # the same orbit as an orbit of H: from its breakaway
        _, (kinds, _, rs, _, modes) = o.motion
        b = int(np.flatnonzero(kinds == 2)[0])           # the stick-slip event
        orb = find_orbit(HYST, phi=HYST.omega * rs[b], period=1, direction=int(modes[b]))
        assert orb.forcing_periods == 1
        lam = sorted(o.multipliers, key=abs)
        assert abs(lam[0]) < 1e-9
        assert lam[1] == pytest.approx(orb.multiplier, rel=1e-9, abs=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="periods"):
        find_strobe_orbit(HYST, 0.0, 0.0, periods=0)
    # exact resonance without friction or damping: the amplitude grows, no periodic orbit
    resonant = Oscillator.general(1.0, (1.0,), (1,), lam=0.0, xfk=0.0, xfs=0.0, xv=0.0)
    with pytest.raises(ValueError, match=r"did not converge.*\|P\(u\) - u\|"):
        find_strobe_orbit(resonant, 1.0, 0.0)


def test_an_event_crossing_the_section_phase_is_no_special_point():
    """The slip orbit of Oscillator(eta=2, M=N=1, u0=3) continued down in u0: near u0 = 1.5294
    its breakaway moves across the section phase, so the signature read from the section
    turns from 'slip- stick slip-' into 'stick slip- stick' -- the same cycle (one stick,
    one slip-), with multipliers continuous across it (checked here at both sides by
    find_strobe_orbit).  It was reported as a 'stick-reversal' with its grazing function
    z = 2.17 (far from 0).  Every special point left is a change of the cycle itself, at a
    grazing function near 0 (the branch followed a fake orbit below 2.1945, with a
    'stick-reversal' at z = 0.255: test_a_fixed_point_on_the_belt_is_the_stuck_one)."""
    from stickslip.analysis.orbits.residual import cyclic
    osc = Oscillator(eta=2.0, M=1, N=1, u0=3.0)
    br = continuation(find_strobe_orbit(osc, x=0.0, v=0.0), "u0", (0.5, 4.0))
    inner = [sp for sp in br.special if sp.kind not in ("end", "period-doubling")]
    assert not [sp for sp in inner if 1.4 < sp.value < 1.6]
    i = int(np.argmin(np.abs(br.u0.values - 1.5294)))
    sides = [find_strobe_orbit(osc.replace(u0=u), float(br.x[i]), float(br.v[i]))
             for u in (1.529, 1.530)]
    assert sides[0].signature == ("slip-", "stick", "slip-")
    assert sides[1].signature == ("stick", "slip-", "stick")
    assert cyclic(sides[0].signature) == cyclic(sides[1].signature)
    assert abs(max(abs(sides[0].multipliers)) - max(abs(sides[1].multipliers))) < 1e-3
    for sp in inner:
        before, after = sp.detail.split("signature ")[1].split(" -> ")
        assert cyclic(before.strip("'").split()) != cyclic(after.strip("'").split())
        assert abs(float(sp.detail.split()[2].rstrip(";"))) < 1e-2


def test_a_fixed_point_on_the_belt_is_the_stuck_one():
    """u0 = 2.16: Newton from a state a hair above belt speed reached a 'fixed point'
    (x, x_v + 2e-16) whose cycle starts in slip+ and ends stuck at the section: an orbit
    only of the slip branch of P, which needs the stuck mass to be released with its needed
    friction 0.31 inside the static limit.  The orbit through that state is the stuck one:
    the attractor that a long simulation settles on (its state at the section, here)."""
    osc = Oscillator(eta=2.0, M=1, N=1, u0=2.16)
    T = osc.period
    tr = simulate(osc, 400 * T, x0=0.4, v0=1.19)
    x_att, v_att = tr(np.array([398 * T]))[:, 0]
    assert v_att == osc.xv                                   # stuck at the section
    for guess in ((0.48728, 1.0 + 1e-12), (0.49, 1.01)):
        orb = find_strobe_orbit(osc, *guess)
        assert orb.signature[0] == "stick" and orb.v == osc.xv
        assert orb.x == pytest.approx(x_att, abs=1e-8)
        assert osc.xfs - abs(osc.forcing(0.0) - osc.xv * osc.lam - orb.x) > 0.1
