"""core/physics.py, the model's formulas that the analysis reads, against the compiled
engine: the kernels' own needed friction and forcing, the breakaways the map finds, the
slip's closed form at belt speed and the stroboscopic map's Jacobian."""

import math

import numpy as np
import pytest

from stickslip import Oscillator, stick_slip_map
from stickslip._kernels.closed_form import needed_friction as kernel_needed_friction
from stickslip.analysis.orbits import stroboscopic_map
from stickslip.core import physics
from stickslip.core._engine import segment_state

OSCILLATORS = [Oscillator(),                                             # eq. 22
               Oscillator(eta=2.46, M=1, N=3, lam=0.3, xv=-0.7),
               Oscillator.general(0.8, (1.5, 0.4, 0.9), (1, 2, 5), (0.3, -1.0, 2.0),
                                  lam=1.1, xfk=1.0, xfs=1.6, xv=0.4)]


@pytest.mark.parametrize("osc", OSCILLATORS)
def test_needed_friction_and_its_derivatives_match_the_kernels(osc):
    """G = -lam x_v - x + F and G' = F' - x_v, G'' = F'', G''' = F''' along a stick: the
    Python formulas against the kernel's (its own forcing evaluation) to rounding."""
    rng = np.random.default_rng(3)
    for tau, x in zip(rng.uniform(-30, 30, 40), rng.uniform(-8, 8, 40)):
        G, G1, _f0, _f1, f2, f3, _xp, _vp = kernel_needed_friction(osc._row, tau, x)
        scale = 1.0 + abs(x) + sum(a * max(1.0, n * osc.omega) ** 3
                                   for a, n, _ in zip(*osc.harmonics()))
        assert physics.needed_friction(osc, tau, x) == pytest.approx(G, abs=1e-13 * scale)
        assert physics.needed_friction_derivative(osc, tau, 1) == pytest.approx(
            G1, abs=1e-13 * scale)
        assert physics.needed_friction_derivative(osc, tau, 2) == pytest.approx(
            f2, abs=1e-12 * scale)
        assert physics.needed_friction_derivative(osc, tau, 3) == pytest.approx(
            f3, abs=1e-12 * scale)
    taus, xs = rng.uniform(0, 10, 7), rng.uniform(-3, 3, 7)       # arrays elementwise
    assert np.array_equal(physics.needed_friction(osc, taus, xs),
                          [physics.needed_friction(osc, t, x) for t, x in zip(taus, xs)])


@pytest.mark.parametrize("osc", OSCILLATORS)
def test_needed_friction_along_a_stick(osc):
    """G(s) of a stick from (r0, x0) is G at time r0 + s and position x0 + x_v s."""
    G = physics.needed_friction_along(osc, 1.3, 0.4)
    for s in (0.0, 0.5, 2.0, 7.5):
        assert G(s) == pytest.approx(physics.needed_friction(osc, 1.3 + s, 0.4 + osc.xv * s),
                                     abs=1e-13)


@pytest.mark.parametrize("osc", OSCILLATORS)
def test_breakaway_state_is_where_the_map_breaks_away(osc):
    """eq. 19 at the phases the engine's map finds gives the positions it finds, and there
    the needed friction is at the static limit in the slip direction (excess 0, margin 0)."""
    orbit = stick_slip_map(osc, 30, transient=50)
    assert len(orbit) > 0
    x = physics.breakaway_x(osc, orbit.phi, orbit.direction)
    assert np.allclose(x, orbit.x, rtol=0, atol=1e-11)
    G = physics.needed_friction(osc, orbit.t, orbit.x)
    assert np.allclose(physics.breakaway_excess(osc, G, orbit.direction), 0.0, atol=1e-11)
    assert np.allclose(physics.stick_margin(osc, G), 0.0, atol=1e-11)


def test_stick_margin_and_excess_agree():
    """x_fs - |G| = -max_d (d G - x_fs), exactly."""
    osc = OSCILLATORS[1]
    for G in (-5.0, -osc.xfs, -0.3, 0.0, 1.7, osc.xfs, 9.0):
        assert physics.stick_margin(osc, G) == -max(physics.breakaway_excess(osc, G, d)
                                                    for d in (1, -1))


@pytest.mark.parametrize("osc", OSCILLATORS)
@pytest.mark.parametrize("sig", [1, -1])
def test_slip_at_belt_speed_is_the_closed_forms_acceleration_and_jerk(osc, sig):
    """(x'', x''') of a slip through belt speed against central differences of the slip's
    closed form (the kernel's segment_state) around that instant."""
    r, x = 0.9, 0.35
    acc, jerk = physics.slip_at_belt_speed(osc, r, physics.needed_friction(osc, r, x), sig)
    h = 1e-4

    def v(s):
        return segment_state(osc._row, sig, r, x, osc.xv, s)[1]
    assert acc == pytest.approx((v(h) - v(-h)) / (2 * h), rel=1e-6, abs=1e-7)
    assert jerk == pytest.approx((v(h) - 2 * v(0.0) + v(-h)) / h ** 2, rel=1e-4, abs=1e-4)


@pytest.mark.parametrize("osc", OSCILLATORS)
def test_stuck_bound_bounds_every_stuck_position(osc):
    """At and beyond |x| = X no phase lets the stick hold: |G| >= x_fs at x = +-X (up to
    rounding) and |G| > x_fs at +-1.5 X, at every sampled time."""
    X = physics.stuck_bound(osc)
    tau = np.linspace(0.0, osc.period, 2001)
    for x in (X, -X):
        margin = physics.stick_margin(osc, physics.needed_friction(osc, tau, np.full_like(
            tau, x)))
        assert np.all(margin <= 1e-12)
        margin = physics.stick_margin(osc, physics.needed_friction(osc, tau, np.full_like(
            tau, 1.5 * x)))
        assert np.all(margin < 0.0)
    assert X >= osc.xfs


def test_state_dimension_is_the_maps_state():
    """The stroboscopic map's Jacobian is square in the state dimension."""
    osc = Oscillator(eta=2.0, u0=3.0)
    _, jac, _, reason = stroboscopic_map(osc, 1.0, 0.5, 0.0, 1)
    assert reason is None
    n = physics.state_dimension(osc)
    assert jac.shape == (n, n) and n == 2
    assert math.isfinite(float(np.sum(jac)))
