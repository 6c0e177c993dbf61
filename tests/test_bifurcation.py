"""bifurcation(): checked against the single-orbit API, eq. (19) and the map's fixed points."""

import importlib
import math
import warnings

import numpy as np
import pytest

import stickslip as ss
from stickslip._kernels.layout import OMEGA
from stickslip.analysis.bifurcation import _carry, bifurcation
from stickslip.core.maps import pack_rows

bif_mod = importlib.import_module("stickslip.analysis.bifurcation")   # name shadowed


@pytest.fixture(scope="module")
def sweep35():
    vals = np.array([0.5, 1.4, 1.7, 2.304])
    return vals, bifurcation(ss.Oscillator(M=3, N=5), "eta", vals, n=300, transient=400,
                             lyapunov=500)


def test_dataset_layout(sweep35):
    vals, ds = sweep35
    assert ds["x"].dims == ("eta", "iterate") and ds["x"].shape == (4, 300)
    for v in ("phi", "direction", "lyapunov", "lyapunov_error", "period", "motion",
              "forcing_periods", "stop_reason"):
        assert v in ds
    np.testing.assert_array_equal(ds["eta"].values, vals)
    # every fixed parameter is an attribute, the swept one is not
    for k, v in ss.Oscillator(M=3, N=5).params().items():
        if k != "eta":
            assert ds.attrs[k] == v
    assert "eta" not in ds.attrs and ds.attrs["parameter"] == "eta"
    assert ds.attrs["n"] == 300 and ds.attrs["transient"] == 400
    assert ds.attrs["lyapunov_iterates"] == 500 and ds.attrs["interrupted"] == 0


def test_rows_equal_single_orbits_and_exponents(sweep35):
    """Batch rows = stick_slip_map / lyapunov run one by one (another code path); the
    exponent's error, rebuilt from the kept tail, equals lyapunov()'s."""
    vals, ds = sweep35
    for i, eta in enumerate(vals):
        osc = ss.Oscillator(M=3, N=5, eta=eta)
        orbit = ss.stick_slip_map(osc, 500, transient=400)
        np.testing.assert_allclose(ds["x"].values[i], orbit.x[-300:], rtol=0, atol=1e-12)
        np.testing.assert_allclose(ds["phi"].values[i], orbit.phi[-300:], rtol=0, atol=1e-12)
        L = ss.lyapunov(osc, 500, transient=400)
        assert ds["lyapunov"].values[i] == pytest.approx(L.exponent, rel=1e-9, abs=1e-12)
        assert ds["lyapunov_error"].values[i] == pytest.approx(L.error, rel=1e-6, abs=1e-12)


def test_breakaways_satisfy_eq19(sweep35):
    """x_n = -lam x_v -+ x_fs + u0 cos(N phi) + u0 cos(M phi) (eq. 19), sign by direction."""
    _, ds = sweep35
    phi, x, d = ds["phi"].values, ds["x"].values, ds["direction"].values
    expect = -d * 4.0 + 0.25 * (np.cos(5 * phi) + np.cos(3 * phi))
    np.testing.assert_allclose(x, expect, atol=1e-9)


def test_labels_come_from_classify(sweep35):
    _, ds = sweep35
    per = ss.analysis.classify.detect_period(ds["phi"].values)
    np.testing.assert_array_equal(ds["period"].values, per)
    motion = ss.analysis.classify.classify_motion(per, ds["lyapunov"].values, ds["lyapunov_error"].values)
    np.testing.assert_array_equal(ds["motion"].values, motion)
    # eta = 1.4: the 3-period window of Fig. 3(a); eta = 2.304: the chaos of Fig. 4
    assert ds["period"].values[1] == 3 and ds["motion"].values[1] == "periodic"
    assert ds["motion"].values[3] == "chaotic" and ds["lyapunov"].values[3] > 0.02


def test_forcing_periods_is_whole_orbit_time():
    osc = ss.Oscillator(M=3, N=5)
    ds = bifurcation(osc, "eta", [1.4, 1.7], n=60, transient=300)
    for i, eta in enumerate([1.4, 1.7]):
        o = osc.replace(eta=eta)
        t = ss.stick_slip_map(o, 360, transient=0).t
        p, q = ds["period"].values[i], ds["forcing_periods"].values[i]
        assert p > 0 and q >= 1
        assert (t[-1] - t[-1 - p]) / o.period == pytest.approx(q, abs=1e-8)


def test_follow_continues_the_orbit():
    """follow=True at one value twice: the second run continues the first orbit exactly."""
    osc = ss.Oscillator(M=3, N=5, eta=2.304)
    n, T = 50, 30
    ds = bifurcation(osc, "eta", [2.304, 2.304], n=n, transient=T, follow=True)
    full = ss.stick_slip_map(osc, 2 * T + 2 * n + 1, transient=0)
    np.testing.assert_allclose(ds["x"].values[0], full.x[T:T + n], atol=1e-9)
    np.testing.assert_allclose(ds["x"].values[1], full.x[2 * T + n + 1:], atol=1e-9)


def test_carry_keeps_the_forcing_phase():
    a, b = ss.Oscillator(eta=1.0, N=3), ss.Oscillator(eta=1.7, N=3)
    rows_a, rows_b = pack_rows([a]), pack_rows([b])
    st = np.array([[7.0, 0.9 * a.period, 3.9, 1.0, 1.0]])
    phi = st[0, 1] * rows_a[0, OMEGA]
    _carry(st, rows_a, rows_b)
    assert st[0, 1] * rows_b[0, OMEGA] == pytest.approx(phi, rel=1e-14)
    assert 0 <= st[0, 1] < b.period and st[0, 4] == 0.0     # at belt speed: "on the belt"


def test_hysteresis_two_coexisting_period1_orbits():
    """Fig. 3(b), eta = 2.46: the forward and backward sweeps sit on two different period-1
    orbits; each is a fixed point of H when restarted on its own (independent run)."""
    osc = ss.Oscillator(M=1, N=3)
    vals = np.linspace(2.40, 2.50, 21)
    ds = bifurcation(osc, "eta", vals, n=20, transient=200, follow="both")
    assert ds["x"].dims == ("sweep", "eta", "iterate")
    i = int(np.argmin(np.abs(vals - 2.46)))
    fw, bw = ds["x"].values[0, i], ds["x"].values[1, i]
    assert np.all(ds["period"].values[:, i] == 1)
    assert abs(fw[-1] - bw[-1]) > 0.1
    o = osc.replace(eta=float(vals[i]))
    for s in (0, 1):
        x, phi = ds["x"].values[s, i, -1], ds["phi"].values[s, i, -1]
        again = ss.stick_slip_map(o, 3, transient=0, x0=x, t0=phi / o.omega)
        np.testing.assert_allclose(again.x, x, atol=1e-8)


def test_general_forcing_amplitude_sweep():
    """amplitudes[k] of Oscillator.general; at u0 it matches the paper's forcing M=3, N=1."""
    g = ss.Oscillator.general(1.3, amplitudes=(0.25, 0.1), multiples=(1, 3))
    ds = bifurcation(g, "amplitudes[1]", [0.1, 0.25], n=40, transient=100)
    assert "amplitudes_1" in ds.dims and list(ds.attrs["amplitudes"]) == [0.25, 0.1]
    paper = bifurcation(ss.Oscillator(eta=1.3, M=3, N=1), "u0", [0.25], n=40, transient=100)
    np.testing.assert_allclose(ds["x"].values[1], paper["x"].values[0], atol=1e-12)


def test_permanent_slip_is_labelled():
    """u0 = 0 with xv = 0: the mass rests, stuck for ever (no breakaway)."""
    ds = bifurcation(ss.Oscillator(u0=0.0), "xv", [0.0], n=10, transient=0)
    assert ds["motion"].values[0] == "permanent stick"
    assert ds["stop_reason"].values[0] == "permanent stick"


def test_netcdf_round_trip(tmp_path, sweep35):
    import xarray as xr
    _, ds = sweep35
    p = tmp_path / "b.nc"
    ds.to_netcdf(p, engine="scipy")
    back = xr.load_dataset(p, engine="scipy")
    np.testing.assert_array_equal(back["x"].values, ds["x"].values)
    np.testing.assert_array_equal(back["motion"].values.astype(str), ds["motion"].values)
    assert back.attrs["M"] == 3 and back.attrs["xfs"] == 4.0


def test_ctrl_c_keeps_what_finished(monkeypatch):
    calls = {"n": 0}
    real = bif_mod.map_batch

    def interrupting(*a, **kw):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(*a, **kw)
    monkeypatch.setattr(bif_mod, "map_batch", interrupting)
    monkeypatch.setattr(bif_mod, "_CHUNK", 2)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        ds = bifurcation(ss.Oscillator(M=3, N=5), "eta", [1.4, 1.5, 1.6, 1.7], n=20,
                         transient=50)
    assert any("interrupted" in str(x.message) for x in w)
    assert ds.attrs["interrupted"] == 1
    assert list(ds["motion"].values[2:]) == ["not computed"] * 2
    assert np.all(np.isfinite(ds["x"].values[:2])) and np.all(np.isnan(ds["x"].values[2:]))


@pytest.mark.parametrize("kw, word", [
    (dict(parameter="mass"), "parameter"),
    (dict(values=[]), "values"),
    (dict(values=[1.0, math.nan]), "finite"),
    (dict(values=[1.0, -1.0]), "eta"),
    (dict(follow="sideways"), "follow"),
    (dict(lyapunov=10), "lyapunov"),
    (dict(n=0), "n"),
    (dict(parameter="amplitudes[0]"), "general forcing"),
    (dict(parameter="M", values=[1, 1.5]), "M must be a positive integer"),
])
def test_bad_input_names_the_argument(kw, word):
    args = dict(parameter="eta", values=[1.0, 2.0], n=20, transient=0)
    args.update(kw)
    with pytest.raises(ValueError, match=word):
        bifurcation(ss.Oscillator(), **args)
