"""Custom(mu, dmu) laws in the engine (issue 21): the slip by DOP853 with dense output
(_kernels/custom_law.py), checked against independent methods.

* a Custom law that is Rational / Stribeck written by hand against the series engine on the
  built-in law (Taylor order 26, terms at 1e-16: a tighter run by another method): events,
  map times and H' agree to 1e-12;
* a law of no built-in form against a 20-digit mpmath Taylor integration
  (tests/friction_reference.py, the law written again in mpmath): event times to 1e-10;
* a pickled oscillator (a Dask sweep's worker) compiles the law again and gives the same
  orbit; NaN from the law stops the run as non-finite, never silently.
"""

import math
import pickle

import mpmath as mp
import numpy as np
import pytest
from friction_reference import LawReference

import stickslip as ss
from stickslip.friction import Custom, Rational, Stribeck

KW = dict(u0=0.5, eta=1.3, M=2, N=3, lam=0.2, xv=0.5)


def rational_mu(s):
    return 1.2 / (1.0 + 0.8 * s)


def rational_dmu(s):
    return -1.2 * 0.8 / (1.0 + 0.8 * s) ** 2


def wavy_mu(s):
    return 0.5 + 0.5 * math.exp(-3.0 * s) * math.cos(s) + 0.05 * s


def wavy_dmu(s):
    return 0.5 * math.exp(-3.0 * s) * (-3.0 * math.cos(s) - math.sin(s)) + 0.05


def _same(a, b, tol):
    n = min(len(a), len(b))
    assert n >= 10 and list(a.kind[:n]) == list(b.kind[:n])
    assert np.max(np.abs(a.time[:n] - b.time[:n])) <= tol


@pytest.mark.parametrize("custom, builtin, kw", [
    (Custom(rational_mu, rational_dmu), Rational(1.2, 0.8), KW),
    (Custom(lambda s: 0.5 + 0.5 * math.exp(-s / 0.4) + 0.05 * s,
            lambda s: -0.5 / 0.4 * math.exp(-s / 0.4) + 0.05),
     Stribeck(1.0, 0.5, 0.4, viscous=0.05), dict(u0=0.4, eta=0.5, lam=0.1, xv=0.3)),
])
def test_custom_law_matches_the_series_engine_on_the_same_law(custom, builtin, kw):
    a, b = ss.Oscillator(friction=custom, **kw), ss.Oscillator(friction=builtin, **kw)
    _same(ss.simulate(a, t_end=80.0).events, ss.simulate(b, t_end=80.0).events, 1e-12)
    ma, mb = ss.stick_slip_map(a, 12, transient=3), ss.stick_slip_map(b, 12, transient=3)
    assert len(ma.t) == len(mb.t) == 12
    assert np.max(np.abs(ma.t - mb.t)) <= 1e-12
    assert np.max(np.abs(ma.derivative - mb.derivative)) <= 1e-10 * np.max(np.abs(mb.derivative))


def test_custom_dense_samples_match_the_series_engine():
    """Samples (dt) ask states at segment starts too (a zero-length slip: the step there
    must still have a length, else x'' = h f / h divides by zero)."""
    a = ss.simulate(ss.Oscillator(friction=Custom(rational_mu, rational_dmu), **KW), 40.0,
                    dt=0.01)
    b = ss.simulate(ss.Oscillator(friction=Rational(1.2, 0.8), **KW), 40.0, dt=0.01)
    assert a.stop_reason is None and len(a.t) == len(b.t) == 4001
    assert np.max(np.abs(a.x - b.x)) <= 1e-11 and np.max(np.abs(a.v - b.v)) <= 1e-11


def test_custom_law_event_times_match_mpmath():
    osc = ss.Oscillator(friction=Custom(wavy_mu, wavy_dmu), u0=0.7, eta=0.8, lam=0.1, xv=0.3)
    ev = ss.simulate(osc, t_end=40.0).events
    assert len(ev) >= 6
    ref = LawReference(osc, mu=lambda s: (mp.mpf(1) / 2 + mp.exp(-3 * s) * mp.cos(s) / 2
                                          + mp.mpf("0.05") * s))
    kinds = ref.check_event_times(ev, 5)
    assert {"stick-slip", "slip-stick"} <= kinds


def test_pickled_custom_oscillator_compiles_its_law_again():
    osc = ss.Oscillator(friction=Custom(rational_mu, rational_dmu), **KW)
    back = pickle.loads(pickle.dumps(osc))
    assert back.row[23] != 0.0 and back.friction.mu(1.0) == osc.friction.mu(1.0)
    a, b = ss.stick_slip_map(osc, 8, transient=2), ss.stick_slip_map(back, 8, transient=2)
    assert np.array_equal(a.t, b.t)


def test_nan_from_the_law_during_a_run_is_reported():
    # finite at every checked speed, NaN between 0.2 and 0.3 (a user's bug)
    law = Custom(lambda s: 1.0 if not 0.2 < s < 0.3 else math.nan, lambda s: 0.0)
    res = ss.simulate(ss.Oscillator(friction=law, u0=2.0, eta=0.7, lam=0.1, xv=0.3),
                      t_end=50.0)
    assert res.stop_reason is not None and "finite" in res.stop_reason


def test_custom_law_on_cuda_backend_is_refused():
    osc = ss.Oscillator(friction=Custom(rational_mu, rational_dmu), **KW)
    from stickslip.core.maps import BatchRun
    with pytest.raises(ValueError, match="backend='cuda' cannot run a Custom"):
        BatchRun(osc.row[None], 4, 1, np.zeros((1, 5)), backend="cuda")


def test_custom_law_results_can_be_written_and_swept_to_a_store(tmp_path):
    """A diagram of a Custom law could not be written (to_netcdf: 'Invalid value for attr
    friction.mu_function: CPUDispatcher(...)') and its sweep stopped at a TypeError (the
    store's record: 'Object of type CPUDispatcher is not JSON serializable').  The law's
    functions are recorded as their source: a resumed store with the same law computes
    nothing again, one with another function is refused, naming it."""
    osc = ss.Oscillator(eta=2.0, M=3, N=5, lam=0.1, u0=1.0, friction=Custom(wavy_mu, wavy_dmu))
    ds = ss.bifurcation(osc, "eta", [1.9, 2.0], n=20, transient=20)
    ds.to_netcdf(tmp_path / "d.nc", engine="scipy")
    assert "def wavy_mu" in ds.attrs["friction.mu_function"]
    grid = {"eta": np.linspace(1.9, 2.1, 3), "u0": np.linspace(0.8, 1.2, 2)}
    store = tmp_path / "c.zarr"
    first = ss.sweep(osc, grid, n=60, transient=60, store=store)
    again = ss.sweep(osc, grid, n=60, transient=60, store=store)
    assert np.array_equal(first.lyapunov.values, again.lyapunov.values, equal_nan=True)
    other = osc.replace(friction=Custom(rational_mu, rational_dmu))
    with pytest.raises(ValueError, match="friction.mu_function"):
        ss.sweep(other, grid, n=60, transient=60, store=store)
