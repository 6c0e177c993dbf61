"""The explorer with a friction law (issue 21): the page's friction field and the CLI's
--friction, checked as tests/test_explore.py checks the views (against the API and by
running the exported snippets)."""

import numpy as np
import pytest

import stickslip as ss
from stickslip.face.explore import compute as C
from stickslip.face.explore import export
from stickslip.friction import Rational, Stribeck

LAW = "Stribeck(static=1.0, kinetic=0.5, vs=0.5)"
BASE = dict(u0="0.3", eta="0.8", M="1", N="1", lam="0.1", xv="0.3", n="30", transient="30")


def _point(**changes):
    return C.parse_point(dict(C.DEFAULTS, **dict(BASE, **changes)))


def _exec(code):
    ns = {}
    exec(compile(code, "<snippet>", "exec"), ns)
    return ns


def test_friction_field_gives_the_law_and_the_views_are_the_api():
    pt = _point(friction=LAW, xfk="", xfs="")
    assert pt.osc.friction == Stribeck(1.0, 0.5, 0.5)
    view = C.bifurcation_view(pt, C.Window("friction.vs", 0.4, 0.6), 8)
    ref = ss.bifurcation(pt.osc, "friction.vs", np.linspace(0.4, 0.6, 8), n=30, transient=30,
                         progress=False, **pt.start)
    np.testing.assert_array_equal(view.ds["x"].values, ref["x"].values)
    assert _point(friction="rational(1.2, 0.8)", xfk="", xfs="").osc.friction == Rational(1.2, 0.8)
    assert C.default_window(pt, "friction.vs").lo > 0


@pytest.mark.parametrize("kind", ["bifurcation", "orbit", "plane"])
def test_snippet_of_a_law_point_recomputes_the_view(kind):
    pt = _point(friction=LAW, xfk="", xfs="")
    if kind == "bifurcation":
        view = C.bifurcation_view(pt, C.Window("friction.vs", 0.4, 0.6), 6)
    elif kind == "orbit":
        view = C.orbit_view(pt)
    else:
        view = C.plane_view(pt, "friction.vs", np.linspace(0.4, 0.6, 3), "xv",
                            np.linspace(0.2, 0.3, 2))
    ds = _exec(export.snippet(view))["ds"]
    data = export.dataset(view)
    keys = ("x", "v", "running") if kind == "orbit" else ("lyapunov", "period", "motion")
    for k in keys:
        np.testing.assert_array_equal(np.asarray(ds[k]), np.asarray(data[k].values))


@pytest.mark.parametrize("changes, message", [
    (dict(friction="Stribeck(1.0, 0.5)"), "vs"),
    (dict(friction="Magic(1)"), r"friction must be empty \(Coulomb\) or a law"),
    (dict(friction="Stribeck(static=1, kinetic=x)"), "is not a number"),
    (dict(friction=LAW), "give either friction= or xfk=/xfs="),       # x_fs, x_fk kept
    (dict(friction="Stribeck(1.0, 0.5, 0.5, shape=0.5)", xfk="", xfs=""), "shape must be"),
])
def test_bad_friction_field_gives_one_clear_message(changes, message):
    with pytest.raises(ValueError, match=message):
        _point(**changes)


def test_cli_friction_reaches_the_page(monkeypatch):
    from stickslip.face.cli import main
    from stickslip.face.explore import server
    got = {}
    monkeypatch.setattr(server, "need_panel", lambda: None)
    monkeypatch.setattr(server, "serve", lambda fields, **kw: got.update(fields))
    main(["explore", "--no-browser", "--friction", "stribeck", "--static", "1",
          "--kinetic", "0.5", "--vs", "0.5", "--u0", "0.3", "--M", "1", "--N", "1"])
    pt = C.parse_point(dict(C.DEFAULTS, **got))
    assert pt.osc.friction == Stribeck(1.0, 0.5, 0.5) and got["xfs"] == got["xfk"] == ""


def test_store_of_a_law_sweep_gives_its_law_to_the_page(tmp_path):
    osc = ss.Oscillator(friction=Stribeck(1.0, 0.5, 0.5), u0=0.3, eta=0.8, lam=0.1, xv=0.3)
    ss.sweep(osc, {"friction.vs": np.linspace(0.4, 0.6, 3), "xv": np.linspace(0.2, 0.3, 2)},
             n=20, transient=20, store=tmp_path / "map.zarr", progress=False)
    from stickslip.face.explore.server import _attrs
    fields = C.store_fields(_attrs(tmp_path / "map.zarr"), C.DEFAULTS)
    assert C.parse_point(fields).osc.friction == Stribeck(1.0, 0.5, 0.5)    # vs: the middle


def test_a_map_click_on_a_law_axis_rewrites_the_friction_field():
    fields = dict(C.DEFAULTS, **dict(BASE, friction=LAW, xfk="", xfs=""))
    for name in ("friction.vs", "friction_vs"):          # a live plane's axis, a store's
        new = C.fields_with(fields, {name: 0.45, "xv": 0.25})
        pt = C.parse_point(new)
        assert pt.osc.friction == Stribeck(1.0, 0.5, 0.45) and pt.osc.xv == 0.25
        assert pt.value(name) == 0.45
    with pytest.raises(ValueError, match="has no friction law"):
        C.fields_with(C.DEFAULTS, {"friction.vs": 0.45})
