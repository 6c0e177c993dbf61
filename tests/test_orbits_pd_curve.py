"""A period-doubling curve in two parameters, checked by brute force: the period-1 orbit
of M = N = 1, eta = 1.5 doubles as u0 grows (m = -1 near u0 = 0.967); its curve in
(u0, eta).  At curve points a scan of R^2 through map_batch (test_orbits.brute_roots)
finds next to the orbit only the period-1 root on one side (+-1e-7 in u0) and two more,
the period-2 orbit born there, on the other; m = -1 also by finite differences of H."""

import numpy as np
import pytest
from test_orbits import RICH, brute_roots
from test_reproduce_orbits import fd_multiplier

from stickslip import continuation, periodic_orbits


def distinct_roots(osc, phi, d, p, half=2e-2, gap=1e-5):
    """Roots of R^p within half of phi, those closer than gap counted once: at the
    period-1 orbit next to a doubling R^2 has slope m^2 - 1 ~ 0, and its rounding can
    change sign more than once across that one root."""
    r = brute_roots(osc, p, d, phi + np.linspace(-half, half, 6001))
    return int(len(r) and 1 + np.count_nonzero(np.diff(r) > gap))


@pytest.fixture(scope="module")
def pd_curve():
    orb = min(periodic_orbits(RICH, period=1), key=lambda o: o.phi[0])
    branch = continuation(orb, "u0", (0.05, 1.0), max_points=500)
    pd = next(sp for sp in branch.special if sp.kind == "period-doubling")
    return pd, continuation(pd, ("u0", "eta"), ((0.5, 1.0), (1.4, 1.6)), max_points=80)


def test_every_point_has_m_minus_1(pd_curve):
    pd, curve = pd_curve
    assert curve.attrs["curve"] == "period-doubling" and curve.sizes["s"] > 10
    assert np.all(curve.residual.values <= 1e-12)
    assert np.all(np.abs(curve.multiplier.values + 1) <= 1e-10)
    k0 = int(np.argmin(np.abs(curve.s.values)))
    assert curve.u0.values[k0] == pytest.approx(pd.value, abs=1e-9)


def test_the_doubled_orbit_exists_on_one_side(pd_curve):
    pd, curve = pd_curve
    d = int(pd.orbit.direction[0])
    n = curve.sizes["s"]
    for k in sorted({1, n // 3, 2 * n // 3, n - 2}):
        u0, eta, phi = (float(curve[v].values[k]) for v in ("u0", "eta", "phi"))
        assert fd_multiplier(RICH.replace(u0=u0, eta=eta), phi, d, 1, h=1e-7) == \
            pytest.approx(-1, abs=1e-5)
        counts = sorted(distinct_roots(RICH.replace(u0=u0 + s * 1e-7, eta=eta), phi, d, 2)
                        for s in (1, -1))
        assert counts == [1, 3], (u0, eta, counts)
