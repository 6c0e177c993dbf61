"""`stickslip explore`: the views' computations against the API, the request handling, and
the page itself in a real headless Chromium (Playwright; tests marked ``browser``, run
alone with ``pytest -m browser``).

The browser tests start the real server (``python -m stickslip explore``) in a subprocess
and drive the page as a user would: click the map, drag a box on the diagram, type bad
values, download exports.  Numbers are read from the page's Bokeh models (by name) and
compared with fresh API calls, exactly.  Screenshots go to $STICKSLIP_SCREENSHOTS (default:
the test's tmp dir); docs/figures/explore_*.png are taken from there.
"""

from __future__ import annotations

import math
import os
import re
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import stickslip
from stickslip.face.explore import compute as C
from stickslip.face.explore import export
from stickslip.face.explore.jobs import Latest

CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
ROOT = Path(__file__).resolve().parent.parent


def _point(**changes) -> C.Point:
    return C.parse_point(dict(C.DEFAULTS, **changes))


# -- the computations, without a browser --------------------------------------------------
@pytest.mark.parametrize("field, text, message", [
    ("eta", "nan", "eta must be finite > 0; got nan"),
    ("eta", "abc", "eta must be a real number > 0; got 'abc'"),
    ("M", "2.5", "M must be a positive integer (1, 2, 3, ...); got 2.5"),
    ("M", "2", "M and N must be coprime"),           # with N = 4
    ("xfs", "1", "xfs must be >= xfk"),
    ("n", "1000000000000", "n must be an integer in [1, 100000]; got 1000000000000"),
    ("transient", "-1", "transient must be an integer in [0, 100000]; got -1"),
    ("eta", "1" * 41, "eta: at most 40 characters; got 41"),
    ("v0", "inf", "v0 must be finite"),
])
def test_bad_fields_give_the_api_message(field, text, message):
    changes = {field: text}
    if field == "M" and text == "2":
        changes["N"] = "4"
    with pytest.raises(ValueError) as e:
        _point(**changes)
    assert message in str(e.value)
    # the same text as the API's own check, where the API has one
    if field in ("eta", "M", "xfs") and len(text) <= 40:
        kw = {k: C._number(k, v, k in ("M", "N")) for k, v in changes.items()}
        with pytest.raises(ValueError) as api:
            stickslip.Oscillator(**{**_point().osc.params(), **kw})
        assert str(api.value) == str(e.value)


def test_raster_counts_every_point_in_its_pixel():
    rng = np.random.default_rng(1)
    x = rng.uniform(-1.0, 2.0, (7, 300))
    x[2, :5] = np.nan
    img = C.raster(x, 0.0, 1.0, 10)
    for i in range(7):                                  # brute force, one value at a time
        ref = [np.sum((x[i] >= k / 10) & (x[i] < (k + 1) / 10)) for k in range(10)]
        assert list(img[:, i]) == ref
    assert img.sum() == np.sum((x >= 0) & (x < 1))


def test_bifurcation_view_is_the_api_and_says_when_a_limit_was_hit(monkeypatch):
    pt = _point(n="20", transient="30")
    w = C.Window("eta", 2.2, 2.3)
    view = C.bifurcation_view(pt, w, 50)
    ref = stickslip.bifurcation(pt.osc, "eta", np.linspace(2.2, 2.3, 50), n=20, transient=30)
    np.testing.assert_array_equal(view.ds["x"].values, ref["x"].values)
    np.testing.assert_array_equal(view.ds["lyapunov"].values, ref["lyapunov"].values)
    assert view.values == 50 and view.note == ""
    ok = np.isfinite(ref["x"].values)
    assert view.window.ylo < ref["x"].values[ok].min() < ref["x"].values[ok].max() < view.window.yhi
    assert view.image.sum() == ok.sum()                 # the data range holds every point
    monkeypatch.setattr(C, "LIMITS", C.Limits(work=1000))
    small = C.bifurcation_view(pt, w, 50)
    assert small.values == 1000 // 50 and "limit hit: 20 values instead of 50" in small.note


def test_orbit_view_is_the_api():
    pt = _point(n="300", transient="200", phase="1.0")
    view = C.orbit_view(pt)
    ref = stickslip.lyapunov(pt.osc, 300, 200)
    assert view.exponent.exponent == ref.exponent
    np.testing.assert_array_equal(view.exponent.running, ref.running)
    sec = stickslip.poincare_section(pt.osc, 300, 1.0, 200)
    np.testing.assert_array_equal(view.section.x, sec.x)
    one = stickslip.bifurcation(pt.osc, "eta", [pt.osc.eta], n=300, transient=200)
    assert view.period == one["period"].values[0] and view.motion == one["motion"].values[0]
    # the bifurcation's exponent of the same n iterates is lyapunov's, up to rounding
    assert math.isclose(one["lyapunov"].values[0], ref.exponent, rel_tol=1e-12)
    # the time series: the breakaways (stick -> slip events) it shows are the map's
    t_a, t_b, _ = view.window
    orbit = stickslip.stick_slip_map(pt.osc, C.SHOWN_BREAKAWAYS, 200)
    traj = view.trajectory
    kinds = traj.events.kind
    starts = traj.events.time[kinds == "stick-slip"]
    np.testing.assert_allclose(starts, orbit.t[(orbit.t > t_a) & (orbit.t <= t_b)],
                               rtol=0, atol=1e-9)
    # stuck samples ride the belt: x' = x_v exactly, and every slip sample moves otherwise
    assert view.stuck.any() and np.all(traj.v[view.stuck] == pt.osc.xv)
    assert np.all(traj.v[~view.stuck] != pt.osc.xv)


def test_live_plane_is_one_bifurcation_per_row():
    pt = _point(n="30", transient="20")
    xs, ys = np.linspace(2.1, 2.4, 5), np.linspace(0.2, 0.3, 3)
    view = C.plane_view(pt, "eta", xs, "u0", ys)
    for j, y in enumerate(ys):
        ref = stickslip.bifurcation(pt.osc.replace(u0=y), "eta", xs, n=30, transient=20)
        np.testing.assert_array_equal(view.ds["lyapunov"].values[:, j], ref["lyapunov"].values)
        np.testing.assert_array_equal(view.ds["motion"].values[:, j], ref["motion"].values)
    with pytest.raises(ValueError, match="two different parameters"):
        C.plane_view(pt, "eta", xs, "eta", ys)
    with pytest.raises(ValueError, match="exceeds 4,000,000 breakaways"):
        C.plane_view(_point(n="100000", transient="100000"), "eta", np.linspace(2, 3, 7),
                     "u0", ys)


def _fake_tile(tile):
    """A tile's plane without computing it: lyapunov = x + 10 y, every point periodic."""
    import xarray as xr
    x, y = np.meshgrid(tile.xs, tile.ys, indexing="ij")
    ds = xr.Dataset({"lyapunov": ((tile.xname, tile.yname), x + 10 * y),
                     "motion": ((tile.xname, tile.yname), np.full(x.shape, "periodic"))},
                    coords={tile.xname: tile.xs, tile.yname: tile.ys})
    return tile, C.PlaneView(ds, "live", "")


@pytest.mark.parametrize("n, transient", [("200", "500"), ("100000", "100000")])
def test_plane_refines_to_the_finest_grid_in_bounded_requests(n, transient):
    """The live plane goes on, level after level, to 128 x 96 (it stopped at 64 x 48 at
    n + transient = 700, where 128 x 96 is 8.6 M breakaways: more than one request may
    do), each request within LIMITS.work; every level drawn is the whole grid, in order."""
    from stickslip.face.explore.refine import Refinement, State
    pt = _point(n=n, transient=transient)
    ref = Refinement()
    tile, drawn, works = ref.start(pt, "eta", (2.0, 2.5), "u0", (0.1, 0.4)), [], []
    while tile is not None:
        works.append(tile.work)
        step = ref.take(*_fake_tile(tile), seconds=0.5)
        tile = step.next
        if step.finished is not None:
            drawn.append((step.finished, step.last))
    assert max(works) <= C.LIMITS.work and ref.state is State.DONE
    assert [v.ds["lyapunov"].shape for v, _ in drawn] == [(16, 12), (32, 24), (64, 48),
                                                         (128, 96)]
    assert [last for _, last in drawn] == [False, False, False, True]
    finest = drawn[-1][0].ds
    np.testing.assert_array_equal(finest["eta"].values, np.linspace(2.0, 2.5, 128))
    np.testing.assert_array_equal(finest["u0"].values, np.linspace(0.1, 0.4, 96))
    np.testing.assert_array_equal(finest["lyapunov"].values,
                                  finest["eta"].values[:, None] + 10 * finest["u0"].values)


def test_a_new_plane_request_cancels_the_refinement():
    """The next request starts a new run: a tile of the old run that comes back is refused
    (not drawn, no further tile of the old run asked for)."""
    from stickslip.face.explore.refine import Refinement, State
    pt, ref = _point(), Refinement()
    old = ref.start(pt, "eta", (2.0, 2.5), "u0", (0.1, 0.4))
    new = ref.start(pt, "eta", (2.2, 2.3), "u0", (0.1, 0.4))
    assert ref.take(*_fake_tile(old)) is None
    step = ref.take(*_fake_tile(new))
    assert step.finished is not None and step.finished.ds["eta"].values[0] == 2.2
    ref.stop()
    assert ref.take(*_fake_tile(step.next)) is None and ref.state is State.IDLE


def test_plane_red_means_chaos_as_in_plot_map():
    """The plane colours A as plot_map does: a positive exponent of a point not classified
    chaotic is drawn as 0 (white), and the colour limits are plot_map's."""
    import xarray as xr
    from stickslip.face.explore.plane import plane_image
    from stickslip.plots.maps import colour_limits
    lyap = np.array([[-0.8, 0.02], [0.05, -0.1]])
    motion = np.array([["periodic", "quasi-periodic"], ["chaotic", "periodic"]])
    ds = xr.Dataset({"lyapunov": (("eta", "u0"), lyap), "motion": (("eta", "u0"), motion),
                     "period": (("eta", "u0"), np.array([[1, 0], [0, 2]]))},
                    coords={"eta": [2.0, 2.1], "u0": [0.1, 0.2]})
    shown, planes, (lo, hi) = plane_image(ds, "lyapunov")
    assert shown[0, 1] == 0 and shown[1, 0] == 1 and shown[0, 0] == -1
    assert (lo, hi) == colour_limits(np.where(motion == "chaotic", lyap, np.minimum(lyap, 0)))
    np.testing.assert_array_equal(planes["lyapunov"], lyap)      # hover: the exponent itself


def _exec(code: str) -> dict:
    ns: dict = {}
    exec(compile(code, "<snippet>", "exec"), ns)
    return ns


@pytest.mark.parametrize("kind", ["bifurcation", "orbit", "plane"])
def test_snippet_recomputes_the_view(kind):
    pt = _point(n="40", transient="60")
    if kind == "bifurcation":
        view = C.bifurcation_view(pt, C.Window("u0", 0.2, 0.3), 30)
    elif kind == "orbit":
        view = C.orbit_view(pt)
    else:
        view = C.plane_view(pt, "eta", np.linspace(2.2, 2.4, 4), "lam", np.linspace(0, 0.1, 3))
    ds = _exec(export.snippet(view))["ds"]
    data = export.dataset(view)
    if kind == "orbit":
        for k in ("x", "v", "section_x", "section_v", "running"):
            np.testing.assert_array_equal(ds[k], data[k].values)
        np.testing.assert_array_equal(ds["tau"], data["tau"].values)
        assert (ds["exponent"], ds["period"], ds["motion"]) == (
            data.attrs["exponent"], data.attrs["period"], data.attrs["motion"])
    else:
        for k in ("lyapunov", "period", "motion"):
            np.testing.assert_array_equal(ds[k].values, data[k].values)


def test_store_plane_and_its_snippet(tmp_path):
    store = tmp_path / "map.zarr"
    osc = stickslip.Oscillator(M=3, N=5, eta=2.3)
    ref = stickslip.sweep(osc, {"eta": np.linspace(2.0, 2.6, 6), "u0": np.linspace(0.1, 0.4, 4)},
                          n=50, transient=50, store=store, progress=False)
    view = C.store_plane_view(store)
    np.testing.assert_array_equal(view.ds["lyapunov"].values, ref["lyapunov"].values)
    ds = _exec(export.snippet(view))["ds"]
    np.testing.assert_array_equal(ds["period"].values, view.ds["period"].values)
    fields = C.store_fields(dict(ref.attrs, eta=2.3, u0=0.2), C.DEFAULTS)
    pt = C.parse_point(fields)
    assert (pt.n, pt.transient, pt.osc.M, pt.osc.N, pt.v0) == (50, 50, 3, 5, None)


def test_exports_are_files_of_their_kind():
    import io
    import xarray as xr
    view = C.bifurcation_view(_point(n="20", transient="20"), C.Window("eta", 2.2, 2.3), 20)
    png = export.png(view)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    back = xr.open_dataset(io.BytesIO(export.netcdf(view)), engine="scipy")
    np.testing.assert_array_equal(back["x"].values, view.ds["x"].values)


def test_newest_request_wins_and_stale_ones_are_not_run():
    from concurrent.futures import ThreadPoolExecutor
    pool = ThreadPoolExecutor(1)
    got, ran = [], []
    release = threading.Event()
    done = threading.Event()

    def slow(k):
        ran.append(k)
        if k == 0:
            release.wait(5)
        return k

    latest = Latest(pool, lambda o: (got.append(o), done.set() if o.value == 3 else None))
    for k in range(4):                     # 0 runs; 1 and 2 are replaced while waiting
        latest.submit(slow, k)
    release.set()
    assert done.wait(5)
    pool.shutdown(wait=True)
    assert ran == [0, 3] and [o.value for o in got] == [3]
    bad = Latest(ThreadPoolExecutor(1), got.append)
    bad.submit(C.parse_point, {"eta": "x"})
    for _ in range(100):
        if len(got) == 2:
            break
        time.sleep(0.05)
    assert got[-1].error.startswith("missing fields")



def test_results_reach_the_page_through_the_event_loop_never_from_the_worker():
    """A worker hands its outcome to the event loop, which adds it to the document: the
    document is never touched from the worker (Bokeh lost a callback added there while
    Panel's hold of the document was being released: a view then waited for ever, issue
    19 item 16).  A page closed meanwhile drops it quietly."""
    from tornado.ioloop import IOLoop
    from stickslip.face.explore.app import Explorer

    class Doc:
        def __init__(self, closed=False):
            self.threads, self.closed = [], closed

        def add_next_tick_callback(self, cb):
            self.threads.append(threading.current_thread())
            if self.closed:
                raise RuntimeError("Attempting to add session callback to already-destroyed "
                                   "Document")
            cb()
    loop = IOLoop()
    try:
        for closed in (False, True):
            ex = Explorer.__new__(Explorer)          # only the delivery, not a whole page
            ex.doc, ex.loop, got = Doc(closed), loop, []
            ex._arrived = lambda kind, outcome: got.append((kind, outcome))
            worker = threading.Thread(target=ex._deliver, args=("plane", "outcome"))
            worker.start()
            worker.join()
            assert ex.doc.threads == []            # nothing done to the document there
            loop.add_callback(loop.stop)
            loop.start()
            assert ex.doc.threads == [threading.current_thread()]
            assert got == ([] if closed else [("plane", "outcome")])
    finally:
        loop.close()

# Fig. 3(b): M = 1, N = 3 at eta = 2.46, two stable period-1 orbits and an unstable one
# between, on one branch that turns at two folds (located by stickslip.continuation; their
# brute-force check is tests/test_orbits_continuation.py)
HYST_FIELDS = dict(M="1", N="3", eta="2.46")
FOLDS = (2.4262527022, 2.4934306840)


def _fig3b_orbits(window=C.Window("eta", 2.3, 2.6)):
    return C.orbits_view(_point(**HYST_FIELDS), window, 1)


def test_orbits_overlay_is_continuation_of_each_orbit_once():
    view = _fig3b_orbits()
    osc = stickslip.Oscillator(M=1, N=3, eta=2.46)
    orbits = stickslip.periodic_orbits(osc, period=1)
    assert [o.phi[0] for o in view.orbits] == [o.phi[0] for o in orbits]
    assert view.failed == () and -1 not in view.on and view.note == ""
    # each branch is continuation() of the first orbit on it, over the window
    firsts = [view.on.index(k) for k in range(len(view.branches))]
    assert sorted(set(view.on)) == list(range(len(view.branches))) and firsts == sorted(firsts)
    for k, i in enumerate(firsts):
        ref = stickslip.continuation(orbits[i], "eta", (2.3, 2.6), max_points=C.ORBIT_POINTS)
        got = view.branches[k]
        for var in ("eta", "x_all", "stable", "multiplier"):
            np.testing.assert_array_equal(got[var].values, ref[var].values)
        assert [(sp.kind, sp.value) for sp in got.special] == [
            (sp.kind, sp.value) for sp in ref.special]
    # the three orbits of the hysteresis loop are one branch: stable, unstable, stable by
    # phase, and continuing from the unstable one instead finds the same two folds
    loop = [i for i, o in enumerate(view.orbits) if 0.5 < o.phi[0] < 2.5]
    assert [view.orbits[i].stable for i in loop] == [True, False, True]
    assert len({view.on[i] for i in loop}) == 1
    branch = view.branches[view.on[loop[0]]]
    folds = sorted(sp.value for sp in branch.special if sp.kind == "fold")
    assert folds == pytest.approx(FOLDS, abs=1e-9)
    again = stickslip.continuation(view.orbits[loop[1]], "eta", (2.3, 2.6))
    assert sorted(sp.value for sp in again.special if sp.kind == "fold") == pytest.approx(
        folds, abs=1e-10)
    # the drawn pieces: every point of every branch, stable ones solid, in runs that join
    lines = C.branch_lines(view)
    for k, b in enumerate(view.branches):
        mine = [ln for ln in lines if ln[0] == k]
        eta, stable = b["eta"].values, b["stable"].values
        assert np.array_equal(np.unique(np.concatenate([ln[2] for ln in mine])), np.unique(eta))
        for _, st, mu, x in mine:
            i = int(np.flatnonzero(eta == mu[0])[0])
            end = i + len(mu)
            if end < len(eta):                    # the last point: the next run's first
                assert np.all(stable[i:end - 1] == st) and stable[end - 1] != st
            else:
                assert np.all(stable[i:] == st)
            np.testing.assert_array_equal(x, b["x_all"].values[i:i + len(mu), 0])
    marks = C.special_marks(view)
    assert sorted(m[2] for m in marks if m[1] == "fold" and m[0] == view.on[loop[0]]) == folds
    assert all(m[1] != "end" for m in marks)


def test_orbits_view_refuses_what_it_cannot_do():
    with pytest.raises(ValueError, match=r"orbit period must be an integer in \[1, 4\]"):
        C.orbits_view(_point(**HYST_FIELDS), C.Window("eta", 2.3, 2.6), 5)
    with pytest.raises(ValueError, match="eta = 2.46 is outside the diagram's window"):
        C.orbits_view(_point(**HYST_FIELDS), C.Window("eta", 2.5, 2.6), 1)


def test_basin_view_is_the_api_and_says_when_a_limit_was_hit(monkeypatch):
    pt = _point(**HYST_FIELDS, n="100", transient="200")
    view = C.basin_view(pt, 24)
    # the start box: |x0| <= x_fs + 2 u0 + |lam x_v| = 4.5, |x'0 - x_v| <= 4.5
    xs, vs = np.linspace(-4.5, 4.5, 24), np.linspace(-3.5, 5.5, 24)
    ref = stickslip.basins(pt.osc, x0=xs, v0=vs, t0=0.0, n=100, transient=200)
    np.testing.assert_allclose(view.ds["x0"].values, xs, rtol=0, atol=1e-15)
    np.testing.assert_allclose(view.ds["v0"].values, vs, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(view.ds["attractor"].values, ref["attractor"].values)
    assert view.ds.attrs["catalogue"] == ref.attrs["catalogue"]
    kinds = [(a["kind"], a["period"]) for a in view.attractors]
    assert kinds.count(("periodic", 1)) == 2
    assert view.side == 24 and view.note == ""
    monkeypatch.setattr(C, "LIMITS", C.Limits(work=100 * 300))
    small = C.basin_view(pt, 24)
    assert small.side == 10 and small.ds["attractor"].shape == (10, 10)
    assert "limit hit: basin 10 x 10 instead of 24 x 24" in small.note


def test_cli_without_panel_says_how_to_install(monkeypatch, capsys):
    import builtins
    from stickslip.face.cli import main
    real = builtins.__import__

    def no_panel(name, *a, **kw):
        if name == "panel" or name.startswith("panel."):
            raise ImportError("No module named 'panel'")
        return real(name, *a, **kw)
    monkeypatch.setattr(builtins, "__import__", no_panel)
    with pytest.raises(SystemExit) as e:
        main(["explore", "--no-browser"])
    err = capsys.readouterr().err.strip()
    assert e.value.code == 2 and len(err.splitlines()) == 1
    assert err.startswith("stickslip: error:") and "pip install 'stickslip[explore]'" in err


# -- the page in a real browser ---------------------------------------------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start_server(*args, stderr_apart=False):
    """The explorer's server in a subprocess, once its port accepts connections (a GET of the
    page would open a session, and start computing, before the browser's); its output goes
    to a temporary file (a pipe nobody reads would fill up and stop the server); its stderr
    to another one, proc.err, when stderr_apart."""
    import tempfile
    port = _free_port()
    log = tempfile.TemporaryFile(mode="w+")
    err = tempfile.TemporaryFile(mode="w+") if stderr_apart else subprocess.STDOUT
    proc = subprocess.Popen([sys.executable, "-m", "stickslip", "explore", "--no-browser",
                             "--port", str(port), *args], cwd=ROOT, stdout=log, stderr=err,
                            text=True)
    proc.log, proc.err = log, err
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline:          # bounded: the server starts or we fail
        if proc.poll() is not None:
            log.seek(0)
            raise RuntimeError(f"explore server exited: {log.read()}")
        try:
            socket.create_connection(("127.0.0.1", port), timeout=5).close()
            return proc, f"http://127.0.0.1:{port}/explore"
        except OSError:
            time.sleep(0.3)
    _stop(proc)
    raise RuntimeError("explore server did not answer within 90 s")


def _stop(proc):
    proc.terminate()
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    proc.log.close()


@pytest.fixture(scope="session")
def browser_type_launch_args(browser_type_launch_args):
    """pytest-playwright's browser, the system's Chromium (Debian package)."""
    assert Path(CHROMIUM).exists(), (f"{CHROMIUM} missing: apt-get install chromium "
                                     "(.ci/run does it)")
    return {**browser_type_launch_args, "executable_path": CHROMIUM, "args": FLAGS}


@pytest.fixture(scope="session")
def browser_context_args(browser_context_args):
    return {**browser_context_args, "viewport": {"width": 1500, "height": 1400},
            "accept_downloads": True}


@pytest.fixture(scope="module")
def server():
    # transient 200 (the API's default is 500): the same views at 4/7 of the cost
    proc, url = _start_server("--M", "3", "--N", "5", "--eta", "2.304", "--u0", "0.25",
                              "--transient", "200")
    yield url
    _stop(proc)


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    d = os.environ.get("STICKSLIP_SCREENSHOTS")
    out = Path(d) if d else tmp_path_factory.mktemp("screenshots")
    out.mkdir(parents=True, exist_ok=True)
    return out


# a model's columns; an image column as [{shape, values}] (BokehJS keeps an ndarray's shape),
# its values only if asked for (a 400 x 1000 image takes seconds to pass as JSON)
MODEL = "([name, full]) => { const m = Bokeh.documents[0].get_model_by_name(name);" \
        " const d = {}; for (const [k, v] of Object.entries(m.data)) d[k] = Array.from(v," \
        " a => a && a.shape ? {shape: Array.from(a.shape), values: full.includes(k) ?" \
        " Array.from(a) : null} : a); return d; }"
RANGES = "() => { const f = Bokeh.documents[0].get_model_by_name('ss-bif'); " \
         "return [f.x_range.start, f.x_range.end, f.y_range.start, f.y_range.end]; }"


def _data(page, name, *images):
    """The columns of the page's model `name` (the values of the image columns `images`)."""
    return page.evaluate(MODEL, [name, list(images)])


def _values(column_entry):
    """An array entry of a model's column (a list, or {shape, values} of an ndarray)."""
    return column_entry["values"] if isinstance(column_entry, dict) else column_entry


def _text(page, css):
    return page.locator(css).evaluate("e => (e.shadowRoot || e).textContent")


def _ready(page, timeout=150_000):
    """Wait until every view shows a result (a server whose Numba cache is cold compiles the
    kernels at its first page: tens of seconds)."""
    for css, text in ((".ss-bifurcation-info", "values x"), (".ss-orbit-info", "per iterate"),
                      (".ss-plane-info", re.compile(r"map \d+ x \d+, "))):
        page.locator(css).filter(has_text=text).wait_for(timeout=timeout)


def _open(page, url):
    page.goto(url)
    _ready(page)


def _field(page, name):
    return page.locator(f".ss-field-{name} input")


def _type(page, name, text):
    box = _field(page, name)
    box.fill(text)
    box.press("Enter")


def _wait_new(page, name, key, old, timeout=60_000):
    """Wait until model `name`'s column `key` differs from `old`."""
    page.wait_for_function(
        "([name, key, old]) => { const m = Bokeh.documents[0].get_model_by_name(name);"
        " const v = m.data[key]; return v && v.length &&"
        " JSON.stringify(Array.from(v)) !== JSON.stringify(old); }",
        arg=[name, key, old], timeout=timeout)


def _point_of_page(page) -> C.Point:
    return C.parse_point({k: _field(page, k).input_value() for k in C.FIELDS})


@pytest.mark.browser
def test_page_loads_with_all_views(server, page, shots):
    _open(page, server)
    img = _data(page, "ss-bif-image")
    assert img["values"] == [1000] and img["iterates"] == [200]
    # the first window is the data's range: every kept breakaway is in the picture
    assert img["points"] == img["binned"] == [1000 * 200]
    assert len(_data(page, "ss-bif-summary")["p"]) == 1000
    (ny, nx) = _data(page, "ss-map-image")["image"][0]["shape"]
    assert nx >= 16 and ny >= 12
    for name in ("ss-section", "ss-series", "ss-stick", "ss-running"):
        assert len(next(iter(_data(page, name).values()))) > 0, name
    for css in (".ss-bif", ".ss-exp", ".ss-map", ".ss-section-fig",
                ".ss-series-fig", ".ss-phase-fig", ".ss-lyap-fig"):
        assert page.locator(f"{css} canvas").first.is_visible(), css
    # the live map refines on to the finest grid (n + transient = 400: 4.9 M breakaways in
    # all, over the 4 M of one request), tile by tile
    page.locator(".ss-plane-info").filter(has_text="map 128 x 96,").wait_for(timeout=120_000)
    assert _data(page, "ss-map-image")["image"][0]["shape"] == [96, 128]
    page.screenshot(path=shots / "explore_page.png", full_page=True)


@pytest.mark.browser
def test_click_on_map_picks_the_point_and_orbit_numbers_are_the_apis(server, page, shots):
    _open(page, server)
    before = _point_of_page(page)
    old = _data(page, "ss-orbit-numbers")["point"]
    box = page.locator(".ss-map canvas").first.bounding_box()
    page.mouse.click(box["x"] + 0.3 * box["width"], box["y"] + 0.35 * box["height"])
    _wait_new(page, "ss-orbit-numbers", "point", old)
    pt = _point_of_page(page)
    assert (pt.osc.eta, pt.osc.u0) != (before.osc.eta, before.osc.u0)
    plane = _data(page, "ss-map-image", "lyapunov")
    nums = _data(page, "ss-orbit-numbers")
    assert nums["point"] == [repr(pt)]
    ref = stickslip.lyapunov(pt.osc, pt.n, pt.transient)
    one = stickslip.bifurcation(pt.osc, "eta", [pt.osc.eta], n=pt.n, transient=pt.transient)
    assert nums["exponent"] == [ref.exponent] and nums["error"] == [ref.error]
    assert nums["period"] == [int(one["period"].values[0])]
    assert nums["motion"] == [str(one["motion"].values[0])]
    assert nums["map_exponent"] == [float(one["lyapunov"][0])]
    # the picked point is a grid point of the map, and its cell holds the same exponent
    x0, y0, dw, dh = (plane[k][0] for k in ("x", "y", "dw", "dh"))
    (ny, nx), lyap = plane["lyapunov"][0]["shape"], plane["lyapunov"][0]["values"]
    i = (pt.osc.eta - x0) / dw * nx - 0.5
    j = (pt.osc.u0 - y0) / dh * ny - 0.5
    assert i == pytest.approx(round(i), abs=1e-6) and j == pytest.approx(round(j), abs=1e-6)
    assert lyap[round(j) * nx + round(i)] == one["lyapunov"].values[0]
    page.screenshot(path=shots / "explore_picked.png", full_page=True)


@pytest.mark.browser
def test_drag_zoom_recomputes_the_window_at_full_count_and_back_restores(server, page, shots):
    _open(page, server)
    start = page.evaluate(RANGES)
    old = _data(page, "ss-bif-image")["x"]
    box = page.locator(".ss-bif canvas").first.bounding_box()
    page.mouse.move(box["x"] + 0.45 * box["width"], box["y"] + 0.2 * box["height"])
    page.mouse.down()
    page.mouse.move(box["x"] + 0.6 * box["width"], box["y"] + 0.75 * box["height"], steps=4)
    page.evaluate("() => { window.__t_up = performance.now(); }")
    page.mouse.up()
    _wait_new(page, "ss-bif-image", "x", old)
    shown_ms = page.evaluate("() => new Promise(r => requestAnimationFrame(() => "
                             "requestAnimationFrame(() => r(performance.now() - window.__t_up))))")
    lo, hi, ylo, yhi = page.evaluate(RANGES)
    assert start[0] < lo < hi < start[1] and start[2] < ylo < yhi < start[3]
    img = _data(page, "ss-bif-image")
    # the new data span exactly the zoomed window, at the full count of values and iterates
    assert (img["x"][0], img["x"][0] + img["dw"][0]) == pytest.approx((lo, hi), rel=1e-12)
    assert img["values"] == [1000] and img["points"] == [1000 * 200]
    p = np.array(_data(page, "ss-bif-summary")["p"])
    assert len(p) == 1000 and (p[0], p[-1]) == pytest.approx((lo, hi), rel=1e-12)
    # the numbers are the API's: every 50th value, computed alone (each value of a diagram
    # depends on itself only; the first value has the longest forcing period, so the
    # search horizon s_cap is the full diagram's)
    pt = _point_of_page(page)
    values = np.linspace(p[0], p[-1], 1000)
    ref = stickslip.bifurcation(pt.osc, "eta", values[::50], n=200, transient=pt.transient)
    np.testing.assert_array_equal(p[::50], values[::50])
    np.testing.assert_array_equal(np.array(_data(page, "ss-bif-summary")["lyapunov"])[::50],
                                  ref["lyapunov"].values)
    page.screenshot(path=shots / "explore_zoomed.png", full_page=True)
    _report_time(shown_ms, img["seconds"][0], pt.transient)
    old = img["x"]
    page.locator(".ss-back button").click()
    _wait_new(page, "ss-bif-image", "x", old)
    assert page.evaluate(RANGES) == start
    assert _data(page, "ss-bif-image")["values"] == [1000]


def _report_time(shown_ms, compute_s, transient):
    """The recompute time as the browser saw it (mouse up to the new image painted); the
    measurement at the API's default transient is benchmarks/bench_explore.py."""
    line = (f"1000 x 200 bifurcation recompute (transient {transient}): {shown_ms:.0f} ms in "
            f"the browser ({compute_s * 1e3:.0f} ms of it computing)")
    print(line)
    out = os.environ.get("STICKSLIP_SCREENSHOTS")
    if out:
        Path(out, "explore_timing.txt").write_text(line + "\n")


@pytest.mark.browser
def test_bad_input_shows_its_message_and_the_server_goes_on(server, page):
    _open(page, server)
    msg = page.locator(".ss-message")
    for name, text, message in (("eta", "nan", "eta must be finite > 0; got nan"),
                                ("u0", "9" * 60, "u0: at most 40 characters; got 60"),
                                ("n", "1000000000000", "n must be an integer in [1, 100000]"),
                                ("points", "0", "values per diagram must be an integer in [2,"),
                                ("phase", "7", "orbit: phase must be in [0, 2*pi); got 7.0")):
        good = _field(page, name).input_value()
        _type(page, name, text)
        msg.filter(has_text=message).wait_for(timeout=20_000)
        _type(page, name, good)
    _type(page, "u0", "0.3")                     # still serving: a good value recomputes
    pt = _point_of_page(page)
    assert pt.osc.u0 == 0.3
    page.wait_for_function("(want) => Bokeh.documents[0].get_model_by_name("
                           "'ss-orbit-numbers').data.point[0] === want", arg=repr(pt),
                           timeout=60_000)
    assert "must" not in _text(page, ".ss-message")


@pytest.mark.browser
def test_exports_write_correct_files(server, page, tmp_path):
    import xarray as xr
    _open(page, server)
    _type(page, "points", "100")                  # a smaller diagram: a quicker test
    _wait_new(page, "ss-bif-image", "values", [1000])
    files = {}
    for kind in ("netcdf", "python", "png"):
        with page.expect_download() as dl:
            page.locator(f".ss-export-{kind} button, .ss-export-{kind} a").first.click()
        files[kind] = tmp_path / dl.value.suggested_filename
        dl.value.save_as(files[kind])
    assert [f.name for f in files.values()] == ["bifurcation.nc", "bifurcation.py",
                                                "bifurcation.png"]
    ds = xr.open_dataset(files["netcdf"], engine="scipy")
    summary = _data(page, "ss-bif-summary")
    np.testing.assert_array_equal(ds["lyapunov"].values, summary["lyapunov"])
    np.testing.assert_array_equal(ds["eta"].values, summary["p"])
    assert ds.sizes == {"eta": 100, "iterate": 200}
    again = _exec(files["python"].read_text())["ds"]
    np.testing.assert_array_equal(again["x"].values, ds["x"].values)
    assert files["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.browser
def test_orbits_overlay_and_basin_of_the_picked_point(page, shots):
    from stickslip.analysis.basins import catalogue_of
    proc, url = _start_server("--M", "1", "--N", "3", "--eta", "2.46", "--transient", "200")
    try:
        try:
            _open(page, url)
        except Exception:                 # what the page says, and the server
            proc.log.seek(0)
            print("page:", [_text(page, f".ss-{k}") for k in ("message", "bifurcation-info",
                                                              "orbit-info", "plane-info")],
                  "\nserver:", proc.log.read()[-3000:])
            raise
        pt = _point_of_page(page)
        lo, hi = page.evaluate(RANGES)[:2]
        window = C.default_window(pt, "eta")
        assert (lo, hi) == (window.lo, window.hi) and lo < FOLDS[0] < FOLDS[1] < hi
        page.locator(".ss-orbits-toggle button").click()
        page.locator(".ss-orbits-info").filter(has_text="branches over").wait_for(
            timeout=60_000)
        ref = C.orbits_view(pt, window, 1)
        solid, dashed = (_data(page, f"ss-orbits-{k}", "xs", "ys") for k in ("stable",
                                                                              "unstable"))
        assert len(set(solid["branch"]) | set(dashed["branch"])) == len(ref.branches)
        lines = C.branch_lines(ref)
        for got, stable in ((solid, True), (dashed, False)):
            mine = [ln for ln in lines if ln[1] == stable]
            assert got["branch"] == [ln[0] for ln in mine]
            for xs, ys, ln in zip(got["xs"], got["ys"], mine):
                np.testing.assert_array_equal(_values(xs), ln[2])
                np.testing.assert_array_equal(_values(ys), ln[3])
        special = _data(page, "ss-orbits-special")
        folds = sorted(v for v, k in zip(special["value"], special["kind"]) if k == "fold")
        assert special["value"] == [m[2] for m in C.special_marks(ref)]
        # the hysteresis loop's two stable orbits and the unstable one between: one branch,
        # through both folds (in this wider window it turns at more folds beyond them)
        loop = [i for i, o in enumerate(ref.orbits) if 0.5 < o.phi[0] < 2.5]
        assert [ref.orbits[i].stable for i in loop] == [True, False, True]
        assert len({ref.on[i] for i in loop}) == 1
        assert all(any(abs(v - f) < 1e-9 for v in folds) for f in FOLDS)
        assert dashed["xs"] and solid["xs"]
        assert "fold 2.426252702" in _text(page, ".ss-orbits-info")
        page.locator(".ss-bif").screenshot(path=shots / "explore_orbits.png")
        # the basin of the point, on demand
        page.locator(".ss-basin-button button").click()
        page.locator(".ss-basin-info").filter(has_text="attractors over").wait_for(
            timeout=60_000)
        got = _data(page, "ss-basin-attractors")
        xs, vs = C.basin_axes(pt.osc, C.BASIN_SIDE)
        api = stickslip.basins(pt.osc, x0=xs, v0=vs, t0=pt.t0, n=pt.n,
                               transient=pt.transient)
        cat = catalogue_of(api)
        assert got["name"] == [a["name"] for a in cat]
        assert [a["kind"] for a in cat].count("periodic") == 2
        assert all(a["period"] == 1 for a in cat if a["kind"] == "periodic")
        assert set(a["kind"] for a in cat) <= {"periodic", "permanent slip"}
        img = _data(page, "ss-basin-image", "image")["image"][0]
        assert img["shape"] == [C.BASIN_SIDE, C.BASIN_SIDE]
        np.testing.assert_array_equal(np.reshape(img["values"], img["shape"]),
                                      api["attractor"].values.T)
        legend = _text(page, ".ss-basin-legend")
        assert all(a["name"] in legend for a in cat)
        assert f"{len(cat)} attractors over 60 x 60" in _text(page, ".ss-basin-info")
        page.screenshot(path=shots / "explore_basin.png", full_page=True)
    finally:
        _stop(proc)


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("store") / "map.zarr"
    stickslip.sweep(stickslip.Oscillator(M=3, N=5, eta=2.3, lam=0.05),
                    {"eta": np.linspace(2.0, 2.6, 8), "u0": np.linspace(0.1, 0.4, 6)},
                    n=60, transient=40, store=path, progress=False)
    return path


@pytest.mark.browser
def test_store_map_shows_the_store_and_a_click_picks_its_point(store, page):
    proc, url = _start_server("--store", str(store))
    try:
        _open(page, url)
        ds = stickslip.sweeps.open_sweep(store)
        plane = _data(page, "ss-map-image", "lyapunov", "period")
        (ny, nx) = plane["lyapunov"][0]["shape"]
        assert (nx, ny) == (8, 6)
        np.testing.assert_array_equal(np.reshape(plane["lyapunov"][0]["values"], (ny, nx)),
                                      ds["lyapunov"].values.T)
        np.testing.assert_array_equal(np.reshape(plane["period"][0]["values"], (ny, nx)),
                                      ds["period"].values.T)
        pt = _point_of_page(page)          # the store's fixed parameters and settings
        assert (pt.osc.lam, pt.osc.M, pt.n, pt.transient) == (0.05, 3, 60, 40)
        old = _data(page, "ss-orbit-numbers")["point"]
        box = page.locator(".ss-map canvas").first.bounding_box()
        page.mouse.click(box["x"] + 0.25 * box["width"], box["y"] + 0.5 * box["height"])
        _wait_new(page, "ss-orbit-numbers", "point", old)
        pt = _point_of_page(page)
        i = int(np.argmin(np.abs(ds["eta"].values - pt.osc.eta)))
        j = int(np.argmin(np.abs(ds["u0"].values - pt.osc.u0)))
        assert (pt.osc.eta, pt.osc.u0) == (ds["eta"].values[i], ds["u0"].values[j])
        nums = _data(page, "ss-orbit-numbers")
        # the store's exponent at that grid point is the orbit's (same n, transient, start)
        assert nums["map_exponent"] == [ds["lyapunov"].values[i, j]]
    finally:
        _stop(proc)


@pytest.mark.browser
@pytest.mark.parametrize("moment", ["computing", "diagram shown", "every view shown"])
def test_ctrl_c_with_a_page_connected_is_one_line_and_exit_130(page, moment):
    """Ctrl-C with a browser connected ends the server at once: one line, exit code 130
    (issue 19 item 10: Panel's own SIGINT handler only stopped the loop, so it exited 0
    without a word, after waiting for the computation running in a worker).  Sent while
    the page's views are computing, after its diagram came, and with every view shown."""
    import signal
    proc, url = _start_server("--transient", "200", stderr_apart=True)
    try:
        page.goto(url)
        if moment == "diagram shown":
            page.locator(".ss-bifurcation-info").filter(has_text="values x").wait_for(
                timeout=150_000)
        elif moment == "every view shown":
            _ready(page)
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(30)          # a bound, not a timing: Ctrl-C ignored fails here
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    proc.err.seek(0)
    err = proc.err.read()
    proc.err.close()
    proc.log.close()
    assert rc == 130, err[-2000:]
    assert err.count("stickslip:") == 1 and "Traceback" not in err, err[-2000:]
    assert err.strip().splitlines()[-1] == ("stickslip: interrupted: the explorer stopped "
                                            "(its server writes no files); run the same "
                                            "command to start it again")


def test_a_port_in_use_says_so_and_to_choose_another(capsys):
    """One line naming --port (issue 19 item 12: it said to check a path)."""
    from stickslip.face.cli import main
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(SystemExit) as e:
            main(["explore", "--no-browser", "--port", str(port)])
    err = capsys.readouterr().err.strip()
    assert e.value.code == 2 and len(err.splitlines()) == 1, err
    assert err == (f"stickslip: error: --port {port}: the port is in use on 127.0.0.1 "
                   "(another explorer or program listens there); choose another --port")


def test_server_binds_localhost_and_warns_elsewhere(monkeypatch, capsys):
    import panel as pn
    from stickslip.face.explore import server
    calls = []
    monkeypatch.setattr(pn, "serve", lambda *a, **kw: calls.append(kw))
    monkeypatch.setattr(server, "_until_ctrl_c", lambda s: s)     # nothing to run
    server.serve(port=5999, show=False)
    assert calls[-1]["address"] == "127.0.0.1" and capsys.readouterr().err == ""
    server.serve(host="0.0.0.0", port=5999, show=False)
    err = capsys.readouterr().err
    assert calls[-1]["address"] == "0.0.0.0" and "warning: listening on 0.0.0.0" in err
    # only pages from this server may open its websocket
    assert set(calls[-1]["websocket_origin"]) == {"localhost:5999", "127.0.0.1:5999",
                                                   "0.0.0.0:5999"}
    from stickslip.face.cli import build_parser
    args = build_parser().parse_args(["explore"])
    assert (args.host, args.port, args.no_browser) == ("127.0.0.1", 5006, False)


def test_orbits_view_names_branch_ends_cut_by_its_point_budget():
    # the note counts the ends a budget made (End.capped), read from their codes
    window = C.Window("eta", 2.3, 2.6)
    view = C.orbits_view(_point(**HYST_FIELDS), window, 1, max_points=6)
    capped = sum(sp.code is not None and sp.code.capped
                 for b in view.branches for sp in b.special)
    assert capped >= 1 and f"limit hit: {capped} branch ends at 6 points" in view.note
    full = C.orbits_view(_point(**HYST_FIELDS), window, 1)
    assert "branch ends" not in full.note


@pytest.mark.browser
def test_friction_law_from_the_cli_and_typed_on_the_page(page):
    """--friction reaches the page's friction field; typing another law there recomputes the
    orbit numbers, which are the API's for that law (issue 21)."""
    from stickslip.friction import Rational, Stribeck
    proc, url = _start_server("--friction", "stribeck", "--static", "1", "--kinetic", "0.5",
                              "--vs", "0.5", "--u0", "0.3", "--M", "1", "--N", "1", "--eta",
                              "0.8", "--lam", "0.1", "--xv", "0.3", "--n", "50",
                              "--transient", "50")
    try:
        _open(page, url)
        pt = _point_of_page(page)
        assert pt.osc.friction == Stribeck(1.0, 0.5, 0.5)
        assert _field(page, "xfs").input_value() == ""
        for law in (None, "Rational(static=1.2, delta=0.8)"):
            if law is not None:
                old = _data(page, "ss-orbit-numbers")["point"]
                _type(page, "friction", law)
                _wait_new(page, "ss-orbit-numbers", "point", old)
                pt = _point_of_page(page)
                assert pt.osc.friction == Rational(1.2, 0.8)
            page.wait_for_function("(want) => Bokeh.documents[0].get_model_by_name("
                                   "'ss-orbit-numbers').data.point[0] === want", arg=repr(pt),
                                   timeout=60_000)
            nums = _data(page, "ss-orbit-numbers")
            ref = stickslip.lyapunov(pt.osc, pt.n, pt.transient)
            assert nums["exponent"] == [ref.exponent]
    finally:
        _stop(proc)
