"""Issue 11, items 7-10: what a newcomer meets in the files, figures and small API corners.
A test per item: reproduce's progress, self-describing (CF) files, the figures' legibility,
short reprs, Events.of_kind, MapOrbit.period, simulate's transient and its dense solution
traj(t) (against the samples and against solve_ivp), sweep CSV export."""

import io
import sys
import warnings

import numpy as np
import pytest
import xarray as xr
import zarr
from matplotlib import colors
from test_vs_solve_ivp import ivp_trajectory  # tests/ is on sys.path (prepend import mode)

import stickslip as ss
from stickslip import plots
from stickslip.core.metadata import STUCK
from stickslip.face.cli import main
from stickslip.face.reproduce import reproduce
from stickslip.plots import maps as pm

PAPER = ss.Oscillator(eta=2.304, M=3, N=5)
PAPER_ARGS = ["--eta", "2.304", "--M", "3", "--N", "5"]
GRID = {"eta": [2.2, 2.3, 2.4], "u0": [0.25, 0.8]}


def assert_cf(ds, where):
    """Every variable has long_name and units; the dataset title, source, references."""
    for name, var in ds.variables.items():
        assert var.attrs.get("long_name"), (where, name)
        assert "units" in var.attrs, (where, name)
    assert ds.attrs["source"] == f"stickslip {ss.__version__}", where
    assert "Cheng" in ds.attrs["references"] and "two-frequency" in ds.attrs["references"]
    assert ds.attrs["title"], where


# -- 7. reproduce shows progress, figure by figure ------------------------------------------
def test_reproduce_progress_lines_when_redirected(tmp_path, capsys):
    rep = reproduce(tmp_path, quick=True, only=["8", "6a"])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 2 and "\r" not in err
    assert lines[0].startswith("[1/2] fig8 ... ") and lines[0].endswith(" s")
    assert lines[1].startswith("[2/2] fig6a ... ")
    assert float(lines[0].split("... ")[1][:-2]) == pytest.approx(rep.seconds["8"], abs=0.06)


def test_reproduce_bar_in_a_terminal_and_silence(tmp_path, monkeypatch, capsys):
    class Terminal(io.StringIO):
        def isatty(self):
            return True
    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    reproduce(tmp_path, quick=True, only=["8"])
    assert "\r" in term.getvalue() and "1/1" in term.getvalue()      # a tqdm bar
    monkeypatch.undo()
    reproduce(tmp_path, quick=True, only=["8"], progress=False)
    assert capsys.readouterr().err == ""


# -- 9. reproduce --format / --dpi ----------------------------------------------------------
def test_reproduce_formats_and_dpi(tmp_path):
    from stickslip.face.cli import build_parser
    args = build_parser().parse_args(["reproduce", "--format", "svg", "--dpi", "200"])
    assert (args.format, args.dpi) == ("svg", 200.0)
    rep = reproduce(tmp_path / "p", quick=True, only=["8"], format="pdf", progress=False)
    assert (tmp_path / "p" / "fig8a.pdf").read_bytes()[:4] == b"%PDF"
    assert not list((tmp_path / "p").glob("*.png"))
    assert "fig8a.pdf" in (tmp_path / "p" / "report.md").read_text()
    reproduce(tmp_path / "s", quick=True, only=["8"], format="svg", progress=False)
    assert (tmp_path / "s" / "fig8b.svg").read_text().lstrip().startswith("<?xml")
    from PIL import Image
    for dpi, width in ((None, 4.2 * 110), (200, 4.2 * 200)):
        reproduce(tmp_path / f"d{dpi}", quick=True, only=["8"], dpi=dpi, progress=False)
        with Image.open(tmp_path / f"d{dpi}" / "fig8a.png") as im:
            assert abs(im.size[0] - width) <= 2
    assert len(rep.files) == 4
    with pytest.raises(ValueError, match="format must be one of png, pdf, svg"):
        reproduce(tmp_path, format="jpg")
    with pytest.raises(ValueError, match="dpi must be"):
        reproduce(tmp_path, dpi=0)


# -- 8. self-describing files ---------------------------------------------------------------
@pytest.fixture(scope="module")
def cli_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    runs = {
        "simulate": ["--t-end", "30", "--dt", "0.5", "--transient-time", "5"],
        "map": ["--n", "50", "--transient", "20"],
        "lyapunov": ["--n", "200", "--transient", "20"],
        "poincare": ["--n", "30", "--transient-periods", "10"],
        "bifurcation": ["--range", "2.2", "2.4", "--num", "3", "--n", "10", "--transient",
                        "20", "--follow", "both"],
    }
    for cmd, extra in runs.items():
        assert main([cmd, *PAPER_ARGS, *extra, "-o", str(d / f"{cmd}.nc"), "--no-figure"]) == 0
    return {cmd: xr.load_dataset(d / f"{cmd}.nc", engine="scipy") for cmd in runs}


def test_cli_files_follow_cf(cli_files):
    for cmd, ds in cli_files.items():
        assert_cf(ds, cmd)
        assert ds.attrs["v0"] == STUCK, cmd        # one representation of a stuck start
    assert list(cli_files["simulate"]["event_mode"].attrs["flag_values"]) == [-1, 0, 1]
    assert cli_files["simulate"]["event_mode"].attrs["flag_meanings"].split()[1] == "stick"
    assert "flag_meanings" in cli_files["poincare"]["mode"].attrs
    assert "0: no period" in cli_files["bifurcation"]["period"].attrs["comment"]
    assert cli_files["map"]["phi"].attrs["units"] == "rad"


def test_cli_files_record_n_and_transient(cli_files):
    units = {"simulate": "time tau", "map": "breakaways", "lyapunov": "breakaways",
             "poincare": "forcing periods"}
    for cmd, unit in units.items():
        a = cli_files[cmd].attrs
        assert a["transient_unit"] == unit and "transient" in a, cmd
    assert cli_files["map"].attrs["n"] == 50 and cli_files["poincare"].attrs["n"] == 30
    assert cli_files["simulate"]["tau"].values[0] == 5.0
    b = cli_files["bifurcation"].attrs
    assert b["n"] == 10 and b["transient"] == 20


def test_reproduce_point_files_follow_cf(tmp_path):
    reproduce(tmp_path, quick=True, only=["8"], progress=False)
    ds = xr.load_dataset(tmp_path / "fig8.nc", engine="scipy")
    assert_cf(ds, "fig8")
    assert ds.attrs["section_transient"] == 200 and ds.attrs["exponent_transient"] == 1000
    assert ds.attrs["section_n"] == len(ds["section_x"]) and ds.attrs["v0"] == STUCK


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("sw") / "s.zarr"
    ds = ss.sweep(PAPER, GRID, n=200, transient=50, store=str(path), chunks=(2, 1),
                  progress=False)
    return path, ds


def test_store_variables_follow_cf_and_hide_bookkeeping(store):
    path, returned = store
    raw = xr.open_zarr(path, consolidated=True)
    assert "done" not in raw.variables and not any(d.startswith("chunk_") for d in raw.dims)
    assert_cf(raw, "store")
    assert_cf(returned, "sweep()")
    assert raw.attrs["v0"] == STUCK and raw.attrs["n"] == 200 and raw.attrs["transient"] == 50
    group = zarr.open_group(str(path), mode="r")
    assert group["_progress/done"][...].all()
    # motion: label strings in the store and in what sweep() returns
    assert raw["motion"].dtype.kind in "UT" and returned["motion"].dtype.kind in "UT"
    stored = raw["motion"].values.astype("<U15")
    assert set(stored.ravel()) <= set(ss.analysis.classify.MOTIONS)
    np.testing.assert_array_equal(stored, returned["motion"].values)


def test_store_refusal_names_only_what_the_user_set(store, tmp_path):
    path, _ = store
    with pytest.raises(ValueError) as e:
        ss.sweep(PAPER.replace(N=7), GRID, n=200, transient=50, store=str(path),
                 progress=False)
    assert "N=5 there, 7 here" in str(e.value) and "s_cap" not in str(e.value)
    # a setting the user never gives (here the search cap, as another version would have)
    copy = tmp_path / "c.zarr"
    ss.sweep(PAPER, GRID, n=200, transient=50, store=str(copy), progress=False)
    g = zarr.open_group(str(copy), mode="r+", use_consolidated=False)
    g.attrs["s_cap"] = g.attrs["s_cap"] * 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        zarr.consolidate_metadata(g.store)
    with pytest.raises(ValueError, match="other internal settings") as e:
        ss.sweep(PAPER, GRID, n=200, transient=50, store=str(copy), progress=False)
    assert "s_cap" not in str(e.value)


def test_store_of_the_old_layout_is_read_and_resumed(store, tmp_path):
    """A store made before the _progress subgroup and the string motion (done at the
    root, motion int8 codes) still opens, and resumes into the same numbers."""
    _, ds = store
    old = tmp_path / "old.zarr"
    ss.sweep(PAPER, GRID, n=200, transient=50, store=str(old), chunks=(2, 1), progress=False)
    g = zarr.open_group(str(old), mode="r+", use_consolidated=False)
    marks = g["_progress/done"][...]
    codes = np.vectorize(list(ss.analysis.classify.MOTIONS).index)(
        np.asarray(g["motion"][...]).astype("<U15"))
    del g["_progress"], g["motion"]
    g.create_array("done", data=marks, chunks=(1, 1), fill_value=0,
                   dimension_names=["chunk_eta", "chunk_u0"])
    g.create_array("motion", data=codes.astype("i1"), chunks=(2, 1), fill_value=-1,
                   dimension_names=["eta", "u0"])
    g["done"][1, 0] = 0                        # one chunk to do again
    with warnings.catch_warnings():      # "consolidated metadata is not in the v3 spec"
        warnings.simplefilter("ignore")
        zarr.consolidate_metadata(g.store)
    again = ss.sweep(PAPER, GRID, n=200, transient=50, store=str(old), progress=False)
    assert again.attrs["chunks_done"] == again.attrs["chunks_total"] == 4
    assert zarr.open_group(str(old), mode="r")["done"][...].all()
    for v in ("lyapunov", "period", "last_x"):
        np.testing.assert_array_equal(again[v].values, ds[v].values)
    np.testing.assert_array_equal(again["motion"].values.astype(str),
                                  ds["motion"].values.astype(str))


def test_sweep_csv_export(store, tmp_path):
    import pandas as pd
    path, ds = store
    out = tmp_path / "t" / "m.csv"
    assert main(["export", str(path), "--out", str(out)]) == 0
    t = pd.read_csv(out)
    assert list(t.columns) == ["eta", "u0", "lyapunov", "lyapunov_error", "period",
                               "motion", "last_x"]
    assert len(t) == 6
    for _, row in t.iterrows():
        pt = ds.sel(eta=row["eta"], u0=row["u0"])
        assert row["lyapunov"] == pytest.approx(float(pt.lyapunov), rel=1e-15)
        assert row["motion"] == str(pt.motion.values)


# -- 9. figures -----------------------------------------------------------------------------
def test_followed_diagram_two_styles_and_legend():
    ds = ss.bifurcation(ss.Oscillator(M=1, N=3), "eta", np.linspace(2.40, 2.50, 4), n=5,
                        transient=50, follow="both")
    ax = plots.plot_bifurcation(ds)
    fwd, bwd = ax.lines[0], ax.lines[1]
    assert fwd.get_label() == "forward" and bwd.get_label() == "backward"
    assert fwd.get_marker() != bwd.get_marker() and fwd.get_color() != bwd.get_color()
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["forward", "backward"]


def test_dense_diagram_markers_do_not_saturate():
    ax = plots.new_axes()
    for points in (1_000, 60_000, 500_000):
        marker, ms = plots.figures._cloud_marker(ax, points)
        if marker == ",":
            continue                                   # one pixel a point
        w, h = ax.figure.get_size_inches()
        box = ax.get_position()
        ink = points * np.pi / 4 * (ms * ax.figure.dpi / 72) ** 2
        assert ink <= box.width * w * box.height * h * ax.figure.dpi ** 2 / 3 + 1e-6


def test_lyapunov_colour_bar_has_ticks_on_both_sides(store):
    _, ds = store
    ax = pm.plot_map(ds, "lyapunov")
    bar = ax.figure.axes[-1]
    ticks = bar.get_yticks()
    assert (ticks > 0).sum() >= 2 and (ticks < 0).sum() >= 2
    assert pm._two_sided_ticks(-1.0, 0.05)[-1] == 0.05


def _distance(a, b):
    return float(np.linalg.norm(np.subtract(colors.to_rgb(a), colors.to_rgb(b))))


def test_category_palettes_separate_neighbours():
    motion = pm._category_colours(list(pm.MOTION_COLOURS))
    assert _distance(motion[0], motion[1]) > 0.4       # periodic / chaotic: not two blues
    periods = pm._category_colours(["none"] + [str(p) for p in range(1, 13)] + ["other"])
    for a, b in zip(periods, periods[1:]):
        assert _distance(a, b) > 0.3, (a, b)
    assert len(set(periods)) == len(periods)


def test_plot_map_grid_and_one_axis_message(store, tmp_path):
    _, ds = store
    path = tmp_path / "five.png"
    pm.save_map(ds, path, pm.MAP_VARIABLES)
    from PIL import Image
    with Image.open(path) as im:
        w, h = im.size
    assert w < 3 * 6.4 * 150 + 10 and h > 4.8 * 150 * 1.5        # 3 columns, 2 rows
    assert pm.grid_shape(5) == (2, 3) and pm.grid_shape(4) == (2, 2)
    with pytest.raises(ValueError, match="single axis 'eta'") as e:
        pm.plot_map(ds.isel(u0=0), "lyapunov")
    assert "isel(M=0)" not in str(e.value)


def test_time_series_marks_events_and_title():
    traj = ss.simulate(PAPER, 40, dt=0.1)
    ax = plots.plot_time_series(traj, title=plots.parameter_title(PAPER.params()))
    marked = {ln.get_label(): len(ln.get_xdata()) for ln in ax.lines}
    assert marked["slip-stick"] == len(traj.events.of_kind("slip-stick"))
    assert marked["stick-slip"] == len(traj.events.of_kind("stick-slip"))
    assert r"$\eta$=2.304" in ax.get_title() and "$N$=5" in ax.get_title()


# -- 10. small things -----------------------------------------------------------------------
def test_save_returns_the_path_written(tmp_path):
    ax = plots.new_axes()
    written = plots.save(ax, tmp_path / "api_exp")
    assert written == [tmp_path / "api_exp.png"] and written[0].exists()
    assert not (tmp_path / "api_exp").exists()


def test_events_of_kind_are_events():
    ev = ss.simulate(ss.Oscillator(eta=2.5, M=3, N=5, u0=5.0), 60).events
    rev = ev.of_kind("reversal")
    assert isinstance(rev, ss.Events) and len(rev) == int((ev.kind == "reversal").sum()) > 0
    assert set(rev.kind) == {"reversal"}
    np.testing.assert_array_equal(rev.time, ev.time[ev.kind == "reversal"])
    with pytest.raises(ValueError, match="kind must be one of"):
        ev.of_kind("stick")


def test_short_reprs():
    orbit = ss.stick_slip_map(PAPER, 1000)
    for obj in (orbit, ss.simulate(PAPER, 500, dt=0.01), ss.lyapunov(PAPER, 1000),
                ss.poincare_section(PAPER, 1000), ss.simulate(PAPER, 500).events):
        text = repr(obj)
        assert len(text) < 300 and text.count("\n") == 0, text
    assert repr(orbit).startswith("MapOrbit(1000 breakaways")


def test_map_orbit_period_by_brute_force():
    for osc, transient in ((ss.Oscillator(eta=1.955), 2000), (PAPER, 500)):
        orbit = ss.stick_slip_map(osc, 200, transient)
        tail = orbit.phi[-129:]
        returns = [bool(np.all(np.abs(np.angle(np.exp(1j * (tail[p:] - tail[:-p])))) <= 1e-6))
                   for p in range(1, 65)]
        brute = returns.index(True) + 1 if any(returns) else 0
        assert orbit.period == brute
    assert ss.stick_slip_map(ss.Oscillator(eta=1.955), 200, 2000).period > 0   # periodic
    assert ss.stick_slip_map(PAPER, 200, 500).period == 0                      # chaotic


def test_sweep_bar_writes_no_carriage_returns_when_redirected(tmp_path, capsys):
    ss.sweep(PAPER, {"eta": [2.2, 2.3]}, n=50, transient=10, store=str(tmp_path / "p.zarr"),
             chunks=1, progress=True)
    err = capsys.readouterr().err
    assert "\r" not in err and "sweep: 2/2 chunks (100 %)" in err


def _help(argv, capsys) -> str:
    with pytest.raises(SystemExit) as e:
        main([*argv, "--help"])
    assert e.value.code == 0
    return capsys.readouterr().out


def test_help_examples_and_transient_names(capsys):
    top = _help([], capsys)
    assert "stickslip sweep --grid" in top and "stickslip plot-map" in top
    assert "stickslip export" in top
    poincare = _help(["poincare"], capsys)
    assert "--transient-periods" in poincare and "forcing periods" in poincare
    assert "--transient-time" in _help(["simulate"], capsys)
    assert "breakaways discarded" in _help(["map"], capsys)


def test_simulate_transient_is_the_tail_of_the_same_run():
    full = ss.simulate(PAPER, 80, dt=0.25)
    tail = ss.simulate(PAPER, 80, dt=0.25, transient=30.0)
    later = full.events.time >= 30.0
    np.testing.assert_array_equal(tail.events.time, full.events.time[later])
    np.testing.assert_array_equal(tail.events.kind, full.events.kind[later])
    assert tail.t[0] == 30.0 and tail.start[0] == 30.0
    np.testing.assert_allclose(tail.x, full.x[full.t >= 30.0], atol=1e-12)
    np.testing.assert_allclose(tail.start[1:3], full(30.0), atol=1e-12)
    with pytest.raises(ValueError, match="transient must be in"):
        ss.simulate(PAPER, 10, transient=11.0)


def test_dense_solution_matches_samples():
    traj = ss.simulate(PAPER, 120, dt=0.05)
    x, v = traj(traj.t)
    np.testing.assert_allclose(x, traj.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, traj.v, rtol=0, atol=1e-12)
    assert traj(7.3).shape == (2,) and traj([[1.0, 2.0]]).shape == (2, 1, 2)
    with pytest.raises(ValueError, match=r"t must be finite and in \[0.0, 120.0\]"):
        traj(121.0)


@pytest.mark.parametrize("osc", [PAPER, ss.Oscillator(eta=2.5, M=3, N=5, u0=5.0, lam=0.1)],
                         ids=["paper", "reversals, damped"])
def test_dense_solution_vs_solve_ivp(osc):
    """traj(t) at times no sample grid holds, against scipy's DOP853 dense output of the
    same segments (rtol 1e-12), away from the event times (where both switch)."""
    traj = ss.simulate(osc, 60.0)
    events, segments = ivp_trajectory(osc, 60.0)
    assert len(events) == len(traj.events)
    rng = np.random.default_rng(11)
    checked = 0
    for a, b, f in segments:
        if b - a < 1e-3:
            continue
        for t in rng.uniform(a + 1e-4, b - 1e-4, 5):
            np.testing.assert_allclose(traj(t), f(t), rtol=0, atol=1e-8)
            checked += 1
    assert checked >= 20


def test_lyapunov_map_draws_red_only_where_chaotic():
    # issue 19, item 7: a quasi-periodic point with A = 8.3e-4 +- 5.2e-3 was drawn darkest
    # red; red must follow the classification (A > 0 beyond its error)
    import xarray as xr
    lyap = np.array([[0.05, 8.3e-4], [-0.5, 0.03]])
    err = np.array([[1e-3, 5.2e-3], [1e-4, 2e-3]])
    period = np.array([[0, 0], [1, 0]])
    motion = np.array([["chaotic", "quasi-periodic"], ["periodic", "chaotic"]])
    coords = {"eta": [1.0, 2.0], "u0": [0.1, 0.2]}
    ds = xr.Dataset({"lyapunov": (("eta", "u0"), lyap),
                     "lyapunov_error": (("eta", "u0"), err),
                     "period": (("eta", "u0"), period)}, coords=coords)
    for data in (ds.assign(motion=(("eta", "u0"), motion)), ds):   # stored or derived label
        mesh = pm.plot_map(data, "lyapunov").collections[0]
        drawn = np.asarray(mesh.get_array()).reshape(2, 2).T     # back to (eta, u0)
        rgba = mesh.to_rgba(drawn)
        assert drawn[0, 1] == 0.0                                # quasi-periodic: A = 0
        assert np.allclose(rgba[0, 1, :3], mesh.to_rgba(0.0)[:3])
        for i, j in ((0, 0), (1, 1)):                            # chaotic: red
            r, g, b = rgba[i, j, :3]
            assert drawn[i, j] == lyap[i, j] and r > g + 0.2 and r > b + 0.2
        r, g, b = rgba[1, 0, :3]
        assert b > r + 0.2                                        # contracting: blue
