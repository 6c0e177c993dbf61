"""Grazing curves in two parameters: the grazing-stick point of the period-1 orbit of
Fig. 3(b) continued in xv (test_orbits_continuation) continued in (xv, eta).

Independent checks: at curve points, a brute-force scan of R through map_batch
(test_orbits.brute_roots) finds the orbit on one side of the curve (+-1e-9 in xv) and not
on the other; z = x_fs - max |G| over the stick, recomputed from ``simulate``'s dense
solution with scipy's bounded scalar minimiser, is 0 on the curve.
"""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from test_orbits import HYST
from test_orbits_continuation import sign_changes

from stickslip import continuation, find_orbit, simulate
from stickslip.plots.orbits import curve_pieces


@pytest.fixture(scope="module")
def graze():
    branch = continuation(find_orbit(HYST, period=1), "xv", (0.65, 1.4), ds_max=0.05)
    g = next(sp for sp in branch.special if sp.kind == "grazing-stick")
    curve = continuation(g, ("xv", "eta"), ((0.6, 0.8), (2.42, 2.48)), max_points=60)
    return g, curve


def stick_margin(osc, phi, d):
    """x_fs - max |G| over the interior of the stick of the period-1 orbit through the
    breakaway (phi, d), from simulate's dense solution."""
    t0 = phi / osc.omega
    x0 = -osc.lam * osc.xv - d * osc.xfs + float(osc.forcing(t0))
    traj = simulate(osc, t0 + 2 * osc.period, x0=x0,
                    v0=float(np.nextafter(osc.xv, osc.xv + d)), t0=t0)
    ev = traj.events
    i = int(np.flatnonzero(ev.kind == "slip-stick")[0])
    a, b = ev.time[i], ev.time[i + 1]

    def neg_abs_g(t):
        return -abs(-osc.lam * osc.xv - float(traj(t)[0]) + float(osc.forcing(t)))
    ts = np.linspace(a, b, 2001)[1:-1]
    k = int(np.argmin([neg_abs_g(t) for t in ts]))
    best = minimize_scalar(neg_abs_g, bounds=(ts[max(k - 1, 0)], ts[min(k + 1, len(ts) - 1)]),
                           method="bounded", options={"xatol": 1e-13})
    return osc.xfs + best.fun


def test_grazing_curve_solves_its_defining_system(graze):
    g, curve = graze
    assert curve.attrs["curve"] == "grazing-stick" and curve.sizes["s"] > 10
    assert np.all(curve.residual.values <= 1e-12)
    assert np.all(np.abs(curve.z.values) <= 1e-10)
    k0 = int(np.argmin(np.abs(curve.s.values)))
    assert curve.xv.values[k0] == pytest.approx(g.value, abs=1e-9)
    assert curve.eta.values.min() < 2.44 and curve.eta.values.max() > 2.46
    assert all(sp.kind == "end" and sp.detail for sp in curve.special)
    # the Dataset a fold curve file has: plot-map --curves draws it
    (kind, period, x, _), = curve_pieces(curve, "xv", "eta")
    assert kind == "grazing-stick" and period == 1 and len(x) == curve.sizes["s"]


def test_grazing_curve_brute_force(graze):
    _, curve = graze
    n = curve.sizes["s"]
    for k in sorted({1, n // 4, n // 2, 3 * n // 4, n - 2}):
        xv, eta, phi = (float(curve[v].values[k]) for v in ("xv", "eta", "phi"))
        osc = HYST.replace(xv=xv, eta=eta)
        assert abs(stick_margin(osc, phi, -1)) <= 1e-9, (xv, eta)
        counts = sorted(sign_changes(HYST.replace(xv=xv + s * 1e-9, eta=eta), phi, 1e-3, -1, 1)
                        for s in (1, -1))
        assert counts == [0, 1], (xv, eta, counts)
