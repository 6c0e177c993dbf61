"""`stickslip continue`: writes the branch (NetCDF) and its figure; bad input in one line."""

import pytest
import xarray as xr

from stickslip import Oscillator, continuation, find_orbit
from stickslip.face.cli import build_parser, main

LOOP = ["continue", "--M", "1", "--N", "3", "--eta", "2.45", "--parameter", "eta",
        "--range", "2.3", "2.6"]


def test_continue_writes_the_branch_and_its_figure(tmp_path, capsys):
    out = tmp_path / "b.nc"
    assert main([*LOOP, "--diagram", "20", "-o", str(out)]) == 0
    ds = xr.load_dataset(out, engine="scipy")
    api = continuation(find_orbit(Oscillator(eta=2.45, M=1, N=3), period=1), "eta",
                       (2.3, 2.6))
    assert ds.sizes["s"] == api.sizes["s"]
    assert list(ds.special_kind.values) == [sp.kind for sp in api.special]
    assert ds.special_value.values == pytest.approx([sp.value for sp in api.special],
                                                    abs=1e-12)
    assert (ds.residual.values <= 1e-12).all() and ds.attrs["parameter"] == "eta"
    assert (tmp_path / "b.png").stat().st_size > 1000
    said = capsys.readouterr().out
    assert said.count("fold") == 2 and "wrote" in said


def test_continue_help_has_an_example_and_bad_input_is_one_line(tmp_path, capsys):
    help_text = build_parser()._subparsers._group_actions[0].choices["continue"].description
    assert "example:" in help_text and "stickslip continue" in help_text
    with pytest.raises(SystemExit) as e:
        main([*LOOP[:-3], "--range", "2.5", "2.6", "-o", str(tmp_path / "x.nc")])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("stickslip: error:") and "exclude the start" in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("extra, words", [
    (["--parameter", "zz"], "parameter must be one of"),
    (["--parameter", "N"], "cannot be continued"),
    (["--range", "2.5", "2.6"], "exclude the start"),
    (["--curve", "fold", "--parameter2", "u0", "--range2", "0.5", "0.6"], "exclude the start"),
], ids=["unknown", "integer", "range", "range2"])
def test_a_bad_plane_is_refused_before_the_start_orbit_is_sought(monkeypatch, capsys, tmp_path,
                                                                  extra, words):
    """The parameters and ranges are checked before the start orbit is sought (which takes
    seconds to minutes): the orbit search is never called."""
    import stickslip.analysis.orbits as orbits

    def refuse(*a, **k):
        raise AssertionError("the start orbit was sought before the plane was checked")
    monkeypatch.setattr(orbits, "find_orbit", refuse)
    with pytest.raises(SystemExit) as e:
        main([*LOOP, *extra, "-o", str(tmp_path / "x.nc")])
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.startswith("stickslip: error:") and words in err
    assert len(err.strip().splitlines()) == 1


def test_continue_curve_grazing_is_the_api_s_curve(tmp_path, capsys):
    """--curve grazing: the grazing-stick point of the branch in xv continued in (xv, eta),
    the same curve as continuation(point, ("xv", "eta"), ...)."""
    out = tmp_path / "g.nc"
    box = ((0.65, 1.4), (2.42, 2.48))
    assert main(["continue", "--M", "1", "--N", "3", "--eta", "2.45", "--parameter", "xv",
                 "--range", "0.65", "1.4", "--ds-max", "0.05", "--curve", "grazing",
                 "--parameter2", "eta", "--range2", "2.42", "2.48", "-o", str(out)]) == 0
    ds = xr.load_dataset(out, engine="scipy")
    assert list(ds.curve_kind.values) == ["grazing-stick"]
    branch = continuation(find_orbit(Oscillator(eta=2.45, M=1, N=3), period=1), "xv",
                          box[0], ds_max=0.05)
    g = next(sp for sp in branch.special if sp.kind == "grazing-stick")
    api = continuation(g, ("xv", "eta"), box, max_points=2000)
    assert ds.xv.values == pytest.approx(api.xv.values, abs=1e-12)
    assert ds.eta.values == pytest.approx(api.eta.values, abs=1e-12)
    assert (tmp_path / "g.png").stat().st_size > 5_000
    assert "grazing-stick curve" in capsys.readouterr().out


def test_continue_curve_tangent_breakaway_is_the_api_s_curve(tmp_path, capsys):
    """--curve tangent-breakaway: the branch's tangent-breakaway end continued in (eta,
    u0), the same curve as continuation(end, ("eta", "u0"), ...), drawn."""
    out = tmp_path / "t.nc"
    box = ((2.3, 3.0), (0.05, 0.6))
    assert main(["continue", "--M", "1", "--N", "1", "--eta", "2.5", "--phi", "1.09",
                 "--direction", "-1", "--parameter", "eta", "--range", "2.3", "3.0",
                 "--curve", "tangent-breakaway", "--range2", "0.05", "0.6",
                 "-o", str(out)]) == 0
    ds = xr.load_dataset(out, engine="scipy")
    assert list(ds.curve_kind.values) == ["tangent-breakaway"]
    orb = find_orbit(Oscillator(eta=2.5, M=1, N=1), phi=1.09, period=1, direction=-1)
    end = next(sp for sp in continuation(orb, "eta", box[0]).special
               if sp.kind == "tangent-breakaway")
    api = continuation(end, ("eta", "u0"), box)
    assert ds.eta.values == pytest.approx(api.eta.values, abs=1e-12)
    assert ds.u0.values == pytest.approx(api.u0.values, abs=1e-12)
    assert (tmp_path / "t.png").stat().st_size > 5_000
    assert "tangent-breakaway curve" in capsys.readouterr().out
