"""Friction laws beyond Coulomb (issue 21): the laws, their checks, Oscillator(friction=).

The law values are checked against their defining formulas written out here, the slopes
against central differences of mu, and the special cases against Coulomb."""

import math

import numpy as np
import pytest

import stickslip as ss
from stickslip.analysis.parameters import oscillators_along, values_of
from stickslip.friction import Coulomb, Custom, Rational, Stribeck


def test_stribeck_values_and_slope_against_the_formula():
    law = Stribeck(static=1.0, kinetic=0.5, vs=0.4, shape=2.0, viscous=0.1)
    for s in (0.0, 0.1, 0.4, 1.3, 5.0):
        assert law.mu(s) == pytest.approx(0.5 + 0.5 * math.exp(-(s / 0.4) ** 2) + 0.1 * s,
                                          rel=1e-15)
    for s in (0.05, 0.4, 1.3):
        h = 1e-6
        assert law.dmu(s) == pytest.approx((law.mu(s + h) - law.mu(s - h)) / (2 * h), rel=1e-7)
    assert law.static_limit == law.slip_limit == 1.0     # continuous at 0
    # exactly static, also where kinetic + (static - kinetic) rounds away from it
    odd = Stribeck(static=0.8607086872813635, kinetic=0.3, vs=0.2)
    assert ss.Oscillator(friction=odd).xfk == odd.static


def test_special_cases_are_coulomb():
    flat = Stribeck(static=2.0, kinetic=2.0, vs=0.3)
    coul = Coulomb(static=2.0, kinetic=2.0)
    for s in (0.0, 1e-3, 0.3, 7.0):
        assert abs(flat.mu(s) - coul.mu(s)) <= 1e-12
        assert abs(Rational(static=2.0, delta=0.0).mu(s) - coul.mu(s)) <= 1e-12
    r = Rational(static=1.5, delta=0.7)
    assert r.mu(2.0) == pytest.approx(1.5 / 2.4, rel=1e-15)
    assert r.dmu(2.0) == pytest.approx((r.mu(2 + 1e-6) - r.mu(2 - 1e-6)) / 2e-6, rel=1e-7)


@pytest.mark.parametrize("make, words", [
    (lambda: Stribeck(1.0, 2.0, 0.5), "static must be >= kinetic"),
    (lambda: Stribeck(-1.0, 0.0, 0.5), "static must be >= 0"),
    (lambda: Stribeck(1.0, 0.5, 0.0), "vs must be a finite real number > 0"),
    (lambda: Stribeck(1.0, 0.5, 0.5, shape=-1.0), r"shape must be a finite real number in \[1, 16\]"),
    (lambda: Stribeck(1.0, 0.5, 0.5, shape=0.5), r"shape must be .* in \[1, 16\]"),
    (lambda: Stribeck(1.0, 0.5, 0.5, shape=16.5), r"shape must be .* in \[1, 16\]"),
    (lambda: Stribeck(1.0, 0.5, 0.5, viscous=-0.1), "viscous must be >= 0"),
    (lambda: Rational(-1.0, 0.5), "static must be >= 0"),
    (lambda: Rational(1.0, float("nan")), "delta must be"),
    (lambda: Custom(lambda s: -1.0, lambda s: 0.0), "mu must return a finite value >= 0"),
    (lambda: Custom(lambda s: math.sqrt(s - 1.0), lambda s: 0.0), "mu(0) = nan"),
    (lambda: Custom(lambda s: 1.0, lambda s: math.log(s)), "dmu must return a finite slope"),
    (lambda: Custom(lambda s: {}, lambda s: 0.0), "mu must be a Numba-compilable"),
    (lambda: Custom(3.0, lambda s: 0.0), "mu must be a Numba-compilable"),
])
def test_bad_laws_are_refused_naming_the_parameter(make, words):
    with pytest.raises(ValueError, match=words.replace("(", r"\(").replace(")", r"\)")):
        make()


def test_custom_law_is_compiled_and_evaluated():
    law = Custom(lambda s: 1.0 / (1.0 + s), lambda s: -1.0 / (1.0 + s) ** 2)
    assert law.mu(1.0) == 0.5 and law.dmu(1.0) == -0.25 and law.static_limit == 1.0


def test_oscillator_friction_argument():
    law = Stribeck(static=1.0, kinetic=0.5, vs=0.5)
    osc = ss.Oscillator(friction=law, u0=0.0, lam=0.1)
    assert osc.friction == law and osc.law == law
    assert (osc.xfs, osc.xfk) == (1.0, 1.0)          # mu(0), mu(0+)
    with pytest.raises(ValueError, match="either friction= or xfk=/xfs="):
        ss.Oscillator(friction=law, xfs=4.0)
    with pytest.raises(ValueError, match="xfk/xfs are Coulomb's levels"):
        osc.replace(xfk=0.3)
    with pytest.raises(ValueError, match="friction must be a law"):
        ss.Oscillator(friction="stribeck")
    custom = ss.Oscillator(friction=Custom(lambda s: 1.0, lambda s: 0.0))   # runs (issue 21)
    assert custom.row[22] == 3 and custom.xfs == 1.0


def test_coulomb_law_is_the_seed_oscillator():
    a = ss.Oscillator()
    b = ss.Oscillator(friction=Coulomb(static=4.0, kinetic=2.5))
    assert a == b and np.array_equal(a.row, b.row) and a.params() == b.params()
    assert a.friction is None and a.law == Coulomb(4.0, 2.5)
    assert "friction" not in a.params()                 # the seed's file attributes unchanged


def test_law_paths_replace_and_sweep():
    osc = ss.Oscillator(friction=Stribeck(1.0, 0.5, 0.5), u0=0.0, lam=0.1)
    assert osc.replace(**{"friction.vs": 0.7}).friction.vs == 0.7
    assert osc.replace(lam=0.2).friction == osc.friction
    assert osc._prechecked(**{"friction.static": 1.2}).xfs == 1.2
    dim, oscs = oscillators_along(osc, "friction.vs", [0.3, 0.6])
    assert dim == "friction_vs" and list(values_of(oscs, "friction.vs")) == [0.3, 0.6]
    with pytest.raises(ValueError, match="the stribeck law has friction.static"):
        oscillators_along(osc, "friction.delta", [0.3])
    with pytest.raises(ValueError, match="vs must be a finite real number > 0"):
        osc.replace(**{"friction.vs": -1.0})
    # a Coulomb oscillator continues its levels by path too
    assert ss.Oscillator().replace(**{"friction.static": 5.0}).xfs == 5.0
    p = osc.params()
    assert p["friction"] == "stribeck" and p["friction.vs"] == 0.5 and "xfk" not in p


def test_cli_friction_law_options(tmp_path, capsys):
    from stickslip.face.cli import main
    out = tmp_path / "sim.nc"
    assert main(["simulate", "--friction", "stribeck", "--vs", "0.5", "--static", "1",
                 "--kinetic", "0.5", "--u0", "0", "--lam", "0.05", "--xv", "0.3",
                 "--t-end", "30", "-o", str(out), "--no-figure"]) == 0
    import xarray as xr
    ds = xr.open_dataset(out)
    assert ds.attrs["friction"] == "stribeck" and ds.attrs["friction.vs"] == 0.5
    # the same run from the library
    ev = ss.simulate(ss.Oscillator(friction=Stribeck(1.0, 0.5, 0.5), u0=0.0, lam=0.05,
                                   xv=0.3), t_end=30.0).events
    assert len(ev) > 3
    capsys.readouterr()


@pytest.mark.parametrize("argv, words", [
    (["--friction", "stribeck", "--vs", "0.5", "--static", "1"], "--friction stribeck needs --kinetic"),
    (["--friction", "rational", "--static", "1", "--vs", "0.5"], "--vs is not a parameter of the rational law"),
    (["--delta", "0.5"], "--delta is a friction law parameter: give --friction too"),
    (["--friction", "stribeck", "--vs", "0.5", "--static", "1", "--kinetic", "2"], "static must be >= kinetic"),
    # the API's words ('give either friction= or xfk=/xfs=') named no option
    (["--friction", "coulomb", "--static", "1", "--kinetic", "0.5", "--xfs", "3"],
     "--xfs sets Coulomb's static level when --friction is not given; with --friction "
     "coulomb give --static, --kinetic"),
    (["--friction", "stribeck", "--vs", "0.5", "--static", "1", "--kinetic", "0.5", "--xfk",
      "0.4"], "--xfk sets Coulomb's kinetic level when --friction is not given; with "
              "--friction stribeck give --static, --kinetic, --vs"),
])
def test_cli_bad_friction_options_are_one_line(tmp_path, capsys, argv, words):
    from stickslip.face.cli import main
    with pytest.raises(SystemExit) as exit_:
        main(["simulate", *argv, "-o", str(tmp_path / "s.nc"), "--no-figure"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and words in err and err.strip().count("\n") == 0


def test_tools_run_along_a_law_parameter(tmp_path):
    osc = ss.Oscillator(friction=Stribeck(1.0, 0.5, 0.4), u0=0.4, eta=0.5, lam=0.1, xv=0.3)
    vs = [0.3, 0.45]
    d = ss.bifurcation(osc, "friction.vs", vs, n=10, transient=20)
    assert list(d.friction_vs.values) == vs
    for i, v in enumerate(vs):
        orbit = ss.stick_slip_map(osc.replace(**{"friction.vs": v}), 10, transient=20)
        assert np.array_equal(d.x.values[i], orbit.x)       # the same orbit, point by point
    ds = ss.sweep(osc, {"friction.vs": vs, "u0": [0.3, 0.4]}, n=20, transient=10,
                  store=str(tmp_path / "s.zarr"), progress=False)
    assert ds.lyapunov.shape == (2, 2) and np.all(np.isfinite(ds.lyapunov.values))
