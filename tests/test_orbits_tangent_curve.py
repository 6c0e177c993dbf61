"""The curve of tangent breakaways in (eta, u0), checked against one-parameter branches:
at a u0 of the curve, the period-1 branch continued in eta ends at a tangent breakaway
located (on its own path, ``test_orbits_tangent`` checks those ends by brute force) at the
curve's eta."""

import numpy as np
import pytest

from stickslip import Oscillator, continuation, periodic_orbits

START = Oscillator(eta=2.5, M=1, N=1)       # u0 = 0.25; its period-1 branch near phi = 1.09


def tangent_end(osc, phi):
    orb = min(periodic_orbits(osc, period=1), key=lambda o: abs(o.phi[0] - phi))
    branch = continuation(orb, "eta", (2.3, 3.0))
    return next(sp for sp in branch.special if sp.kind == "tangent-breakaway"), orb


@pytest.fixture(scope="module")
def curve():
    end, _ = tangent_end(START, 1.09)
    return end, continuation(end, ("eta", "u0"), ((2.3, 3.0), (0.05, 0.6)))


def test_curve_passes_through_the_branch_end_and_solves_E(curve):
    end, c = curve
    at = np.flatnonzero(c.s.values == 0.0)
    assert len(at) == 1
    assert float(c.eta[at[0]]) == pytest.approx(end.value, abs=1e-12)
    assert float(c.u0[at[0]]) == 0.25
    assert len(c.s) >= 20 and np.all(np.diff(c.s.values) > 0)
    # E = 0 to its rounding where it is moderate; near the low end E steepens (|E_mu| ~
    # 1e5: the bracket of 1e-13 in eta still spans E ~ 1e-8), the located eta stays sharp
    assert float(np.median(np.abs(c.excess))) < 1e-12
    # the bound holds E's rounding over its slope in the solved parameter: it grows where
    # that slope is small (near the turn in u0), so most points, not all, are this sharp
    err = c.error.values
    assert np.all(np.isfinite(err)) and np.median(err) < 1e-12 and np.mean(err < 1e-9) > 0.85
    assert [sp.kind for sp in c.special] == ["end", "end"]
    # its low end meets the curve where the tangency is born: for F = 2 u0 cos(eta tau)
    # that is u0 = x_v / (2 eta), analytic
    low = c.isel(s=0)
    assert "tangency itself is born" in c.special[0].detail
    assert float(low.u0) == pytest.approx(1.0 / (2 * float(low.eta)), abs=1e-6)
    # the curve passes a turn in u0 (its minimum near u0 = 0.1962): parameter switching
    u0 = c.u0.values
    assert u0.min() < u0[0] and u0.min() < u0[-1]


def test_curve_agrees_with_a_branch_at_another_u0(curve):
    end, c = curve
    k = int(np.argmin(np.abs(c.u0.values - 0.27)))
    eta_c, u0_c = float(c.eta[k]), float(c.u0[k])
    assert u0_c != 0.25
    # the orbit family carried to u0_c at eta = 2.5, then continued in eta
    _, orb = tangent_end(START, 1.09)
    along = continuation(orb, "u0", (0.2, u0_c))
    at_u0 = next(sp for sp in along.special if sp.kind == "end" and sp.value == u0_c)
    branch = continuation(at_u0.orbit, "eta", (2.3, 3.0))
    ends = [sp for sp in branch.special if sp.kind == "tangent-breakaway"]
    assert ends, [sp.kind for sp in branch.special]
    assert min(abs(sp.value - eta_c) for sp in ends) < 1e-8


def test_only_a_tangent_breakaway_starts_such_a_curve(curve):
    end, _ = curve
    with pytest.raises(ValueError, match="first is the branch's parameter"):
        continuation(end, ("u0", "eta"), ((0.05, 0.6), (2.3, 3.0)))
    with pytest.raises(ValueError, match="exclude the start"):
        continuation(end, ("eta", "u0"), ((2.3, 3.0), (0.3, 0.6)))
