"""H'(phi_n) (orbit.derivative, analytic) against finite differences of the map H.

H is only piecewise smooth (a graze or a new reversal between two breakaways makes H' jump),
so a difference is only taken where the sequence of events between the two breakaways is the
same on both sides, and where the forward and backward differences agree.

Two independent differences:
* of the 40-digit reference: tau_{n+1}(tau_n +- d), d = 1e-12, started exactly on the
  breakaway state (eq. 19); truncation O(d^2) ~ 1e-24 and rounding ~1e-20, so the difference
  is exact to double precision and the engine's H' is held to 1e-10 relative;
* of the engine itself, through the public API: a stuck start on the breakaway state at
  t0 = tau_n +- d is released at once, and the first breakaway strictly after t0 is
  H(tau_n +- d); d = 1e-6 (rounding ~1e-10, truncation ~1e-12), tolerance 1e-6 relative.
H' = d tau_{n+1}/d tau_n = d phi_{n+1}/d phi_n: the scale omega of phi cancels.
"""

import numpy as np
import pytest
from reference import Reference  # tests/ is on sys.path (pytest prepend import mode)

import stickslip as ss

CASES = {
    "paper M=3 N=5 eta=2.304": (ss.Oscillator(eta=2.304, M=3, N=5), 8),
    "damped lam=0.3 M=2 N=3": (ss.Oscillator(eta=1.7, M=2, N=3, lam=0.3, u0=1.0), 5),
    "reversals between breakaways": (ss.Oscillator(eta=2.5, M=3, N=5, u0=5.0), 4),
    "over-damped lam=2.5": (ss.Oscillator(eta=1.0, u0=3.0, lam=2.5), 3),
    "resonant eta=1": (ss.Oscillator(eta=1.0, u0=0.25), 3),
    "general forcing": (ss.Oscillator.general(0.7, amplitudes=(1.0, 0.5, 0.3),
                                              multiples=(1, 2, 5), phases=(0.3, -1.0, 2.0),
                                              lam=0.05, xfk=1.0, xfs=1.6, xv=0.8), 3),
}


@pytest.mark.parametrize("name", list(CASES))
def test_derivative_vs_reference_difference(name):
    osc, n = CASES[name]
    orbit = ss.stick_slip_map(osc, n, transient=30)
    assert orbit.stop_reason is None and np.all(np.isfinite(orbit.derivative))
    ref = Reference(osc)
    c = ref.ctx
    d = c.mpf(10) ** -12
    checked = 0
    for t, direction, der in zip(orbit.t, orbit.direction, orbit.derivative):
        t = c.mpf(t)
        tp, _, kp = ref.next_breakaway(t + d, int(direction))
        t0, _, k0 = ref.next_breakaway(t, int(direction))
        tm, _, km = ref.next_breakaway(t - d, int(direction))
        fwd, bwd = (tp - t0) / d, (t0 - tm) / d
        if not kp == k0 == km or abs(fwd - bwd) > 1e-9 * (1 + abs(fwd)):
            continue        # a non-smooth point of H within d: no derivative to compare
        fd = float((tp - tm) / (2 * d))
        assert abs(der - fd) <= 1e-10 * max(1.0, abs(fd)), (float(t), der, fd)
        checked += 1
    assert checked >= n - 1


@pytest.mark.parametrize("name", ["paper M=3 N=5 eta=2.304", "reversals between breakaways",
                                  "over-damped lam=2.5"])
def test_derivative_vs_engine_difference(name):
    osc, _ = CASES[name]
    orbit = ss.stick_slip_map(osc, 40, transient=30)
    ref = Reference(osc)
    d = 1e-6
    checked = 0
    for t, direction, der, nxt in zip(orbit.t[:-1], orbit.direction, orbit.derivative,
                                      orbit.t[1:]):
        h = []
        for t0 in (t - d, t + d):
            # eq. 19, correctly rounded (a forcing evaluated at tau ~ 300 without phase
            # reduction is off by 1e-14, enough to miss the release tolerance)
            x0 = float(ref.breakaway_state(t0, int(direction))[0])
            h.append(ss.stick_slip_map(osc, 1, transient=0, x0=x0, t0=t0).t[0])
        if abs(h[0] - nxt) > 1e-3 or abs(h[1] - nxt) > 1e-3:
            continue        # a non-smooth point within d: the next breakaway jumped
        fd = (h[1] - h[0]) / (2 * d)
        assert abs(der - fd) <= 1e-6 * max(1.0, abs(der)), (t, der, fd)
        checked += 1
    assert checked >= 35


def test_free_cycle_derivative_is_one():
    """u0 = 0: the system is autonomous, so H is a pure time shift and H' = 1 exactly."""
    orbit = ss.stick_slip_map(ss.Oscillator(u0=0.0, lam=0.05, eta=1.3), 20, transient=0)
    np.testing.assert_allclose(orbit.derivative, 1.0, rtol=0, atol=1e-11)
