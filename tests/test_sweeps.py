"""Parameter-plane sweeps (issue 5): values, bit-identity, resume after SIGKILL, Dask."""

import gc
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
import tracemalloc

import distributed
import numpy as np
import pytest
import zarr

import stickslip as ss
from stickslip import sweeps
from stickslip.sweeps import compute as sweep_compute
from stickslip.analysis.classify import classify_motion, detect_period
from _sweep_helpers import chunk_files, done_blocks, kill_midway, same  # tests/ on sys.path

OSC = ss.Oscillator(M=3, N=5)
GRID = {"eta": [2.2, 2.304, 2.43], "u0": [0.25, 0.8]}     # Fig. 4's eta among them
N_IT, TRANSIENT = 2000, 500
# a slower grid (about 0.3 s a chunk) so that a sweep can be killed in the middle
SLOW = dict(grid={"eta": list(np.linspace(2.2, 2.4, 8)), "u0": [0.25, 0.5, 0.8]},
            n=50_000, transient=500, chunks=(1, 3))
SLOW_CLI = ["--grid", "eta=2.2:2.4:8", "--grid", "u0=0.25,0.5,0.8", "--M", "3", "--N", "5",
            "--n", "50000", "--transient", "500", "--chunks", "1,3", "--no-progress"]


@pytest.fixture(scope="module")
def ref(tmp_path_factory):
    path = tmp_path_factory.mktemp("ref") / "map.zarr"
    return sweeps.sweep(OSC, GRID, n=N_IT, transient=TRANSIENT, store=str(path),
                        chunks=(2, 1), progress=False), path


@pytest.fixture(scope="module")
def slow_ref(tmp_path_factory):
    path = tmp_path_factory.mktemp("slow") / "map.zarr"
    return sweeps.sweep(OSC, store=str(path), progress=False, **SLOW)


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as c, \
            distributed.Client(c) as cl:
        yield cl


# -- the numbers at each point ---------------------------------------------------------------
def test_every_point_is_the_single_point_map(ref):
    """Each grid point equals the one-orbit API at its parameters (run_map, not the batch)."""
    ds, _ = ref
    window = 2 * sweeps.MAX_PERIOD + 1
    for eta in GRID["eta"]:
        for u0 in GRID["u0"]:
            osc = OSC.replace(eta=eta, u0=u0)
            pt = ds.sel(eta=eta, u0=u0)
            orbit = ss.stick_slip_map(osc, N_IT, TRANSIENT)
            lyap = ss.lyapunov(osc, N_IT, TRANSIENT)
            assert float(pt.lyapunov) == pytest.approx(lyap.exponent, rel=1e-12, abs=1e-15)
            assert float(pt.lyapunov_error) == pytest.approx(lyap.error, rel=1e-9, abs=1e-13)
            assert float(pt.last_x) == orbit.x[-1]
            period = detect_period(orbit.phi[-window:], sweeps.MAX_PERIOD)[0]
            assert int(pt.period) == period
            assert str(pt.motion.values) == classify_motion(
                [period], [lyap.exponent], [lyap.error], [orbit.stop_reason])[0]


def test_paper_point_is_chaotic(ref):
    """Fig. 4 (M=3, N=5, eta=2.304, u0=0.25): chaos, exponent near the paper's 0.051."""
    pt = ref[0].sel(eta=2.304, u0=0.25)
    A, err = float(pt.lyapunov), float(pt.lyapunov_error)
    assert str(pt.motion.values) == "chaotic"
    assert A > 3 * err and abs(A - 0.051) < 0.01
    assert int(pt.period) == 0


def test_unforced_points_match_the_analytic_cycle(tmp_path):
    """u0 = 0 (lam = 0): the autonomous stick-slip cycle.  Stuck on the belt, the mass
    breaks away when the spring force reaches xfs, at x = xfs = 4 (eq. 19 with F = 0), every
    cycle; the map is a rotation phi -> phi + omega T_c, so H' = 1 and the exponent is 0
    with no period (quasi-periodic).  The chunks mix these rows (no harmonics, padded by
    pack_rows) with forced ones."""
    ds = sweeps.sweep(OSC, {"eta": [0.7, 2.304], "u0": [0.0, 0.25]}, n=500, transient=10,
                      store=str(tmp_path / "u.zarr"), chunks=2, progress=False)
    free = ds.sel(u0=0.0)
    assert np.all(np.abs(free.lyapunov.values) < 1e-12)
    np.testing.assert_allclose(free.last_x.values, OSC.xfs, rtol=1e-12)
    assert list(free.period.values) == [0, 0]
    assert list(free.motion.values) == ["quasi-periodic"] * 2
    forced = ds.sel(u0=0.25, eta=2.304)
    assert float(forced.lyapunov) == pytest.approx(
        ss.lyapunov(OSC.replace(eta=2.304), 500, 10).exponent, rel=1e-12)


def test_store_says_what_it_is(ref):
    ds, _ = ref
    assert ds.lyapunov.dims == ("eta", "u0")
    assert list(ds.eta.values) == GRID["eta"] and list(ds.u0.values) == GRID["u0"]
    for k in ("M", "N", "lam", "xfk", "xfs", "xv", "n", "transient"):
        assert k in ds.attrs
    assert ds.attrs["M"] == 3 and ds.attrs["n"] == N_IT and "eta" not in ds.attrs
    assert ds.attrs["chunks_done"] == ds.attrs["chunks_total"] == 4


# -- bit-identical whatever the chunks -------------------------------------------------------
@pytest.mark.parametrize("chunks", [(1, 1), (3, 2), 2])
def test_chunk_shape_does_not_matter(ref, tmp_path, chunks):
    ds = sweeps.sweep(OSC, GRID, n=N_IT, transient=TRANSIENT, store=str(tmp_path / "m.zarr"),
                      chunks=chunks, progress=False)
    same(ds, ref[0])


def test_thread_count_does_not_matter(ref, tmp_path):
    import numba
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        ds = sweeps.sweep(OSC, GRID, n=N_IT, transient=TRANSIENT,
                          store=str(tmp_path / "m.zarr"), chunks=(3, 2), progress=False)
    finally:
        numba.set_num_threads(before)
    same(ds, ref[0])


def test_one_dimensional_and_integer_axes(tmp_path):
    ds = sweeps.sweep(OSC.replace(M=1), {"N": [1, 3, 4]}, n=300, transient=100,
                      store=str(tmp_path / "n.zarr"), chunks=2, progress=False)
    assert ds.N.dtype.kind == "i" and ds.lyapunov.dims == ("N",)
    for N in (1, 3, 4):
        lyap = ss.lyapunov(OSC.replace(M=1, N=N), 300, 100)
        assert float(ds.lyapunov.sel(N=N)) == pytest.approx(lyap.exponent, rel=1e-12)


@pytest.mark.parametrize("scheme", ["file", "memory"])
def test_fsspec_url_store(ref, tmp_path, scheme):
    """Any fsspec URL is a store; resuming one works as with a path."""
    url = f"file://{tmp_path}/m.zarr" if scheme == "file" else f"memory://{tmp_path.name}.zarr"
    kw = dict(n=N_IT, transient=TRANSIENT, store=url, progress=False)
    same(sweeps.sweep(OSC, GRID, chunks=(2, 2), **kw), ref[0])
    same(sweeps.sweep(OSC, GRID, **kw), ref[0])               # resume: nothing left to do
    with pytest.raises(ValueError, match="other parameters"):
        sweeps.sweep(OSC, GRID, **(kw | {"n": 5}))


# -- resume and refusal ------------------------------------------------------------------------
def test_error_in_the_background_thread_is_raised_and_resumed(ref, tmp_path, monkeypatch):
    """A local sweep finishes batches (exponents, periods, the write) in a background thread:
    an error there reaches the caller, the chunks written before it are kept, and running
    the same call again completes the store bit-identical."""
    store = str(tmp_path / "m.zarr")
    real, calls = sweep_compute._variables, []

    def failing(*args):
        calls.append(1)
        if len(calls) == 3:
            raise RuntimeError("disk full")
        return real(*args)

    monkeypatch.setattr(sweep_compute, "_variables", failing)
    kw = dict(n=N_IT, transient=TRANSIENT, store=store, chunks=(1, 1), progress=False)
    with pytest.raises(RuntimeError, match="disk full"):
        sweeps.sweep(OSC, GRID, **kw)
    assert zarr.open_group(store, mode="r")["_progress/done"][...].sum() == 2
    monkeypatch.setattr(sweep_compute, "_variables", real)
    same(sweeps.sweep(OSC, GRID, **kw), ref[0])


def test_half_written_chunk_is_recomputed(ref, tmp_path):
    """Data written without its done marker (a kill between the two) is not trusted."""
    store = tmp_path / "m.zarr"
    shutil.copytree(ref[1], store)
    g = zarr.open_group(str(store), mode="r+")
    g["lyapunov"][0:2, 0:1] = 12345.0          # garbage where a chunk was half written
    g["_progress/done"][0, 0] = 0
    before = chunk_files(store)
    ds = sweeps.sweep(OSC, GRID, n=N_IT, transient=TRANSIENT, store=str(store), progress=False)
    same(ds, ref[0])
    after = chunk_files(store)
    changed = {k for k in after if after[k] != before.get(k)}
    assert changed and all(k.endswith("c/0/0") for k in changed)   # only that chunk redone


def test_rerun_of_finished_store_computes_nothing(ref, tmp_path):
    store = tmp_path / "m.zarr"
    shutil.copytree(ref[1], store)
    before = chunk_files(store)
    same(sweeps.sweep(OSC, GRID, n=N_IT, transient=TRANSIENT, store=str(store),
                      progress=False), ref[0])
    assert chunk_files(store) == before


@pytest.mark.parametrize("change, what", [
    (dict(n=N_IT + 1), "n=2000 there, 2001 here"),
    (dict(transient=10), "transient"),
    (dict(osc=OSC.replace(xfs=4.5)), "xfs=4.0 there, 4.5 here"),
    (dict(grid={"eta": [2.2, 2.305, 2.43], "u0": [0.25, 0.8]}), "eta values differ"),
    (dict(grid={"u0": [0.25, 0.8], "eta": [2.2, 2.304, 2.43]}), "axes"),
    (dict(chunks=(1, 1)), "chunks"),
    (dict(v0=0.5), "v0"),
])
def test_store_with_other_parameters_is_refused(ref, tmp_path, change, what):
    store = tmp_path / "m.zarr"
    shutil.copytree(ref[1], store)
    kw = dict(osc=OSC, grid=GRID, n=N_IT, transient=TRANSIENT, store=str(store),
              progress=False) | change
    before = chunk_files(store)
    with pytest.raises(ValueError, match="other parameters") as e:
        sweeps.sweep(**kw)
    assert what in str(e.value)
    assert chunk_files(store) == before


def test_foreign_store_is_refused(tmp_path):
    zarr.open_group(str(tmp_path / "x.zarr"), mode="w").create_array("a", shape=(2,),
                                                                      dtype="f8")
    with pytest.raises(ValueError, match="not a complete stickslip sweep store"):
        sweeps.sweep(OSC, GRID, n=10, store=str(tmp_path / "x.zarr"), progress=False)


def cli_command(store) -> list:
    return [sys.executable, "-m", "stickslip", "sweep", *SLOW_CLI, "--out", str(store)]


def test_sigkill_then_same_command_resumes_bit_identical(slow_ref, tmp_path):
    store = tmp_path / "map.zarr"
    total = 8
    kept = kill_midway(cli_command(store), store, total, at_least=2)
    res = subprocess.run(cli_command(store), capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert f"{total}/{total} chunks" in res.stdout
    same(sweeps.open_sweep(store), slow_ref)
    after = chunk_files(store)
    assert all(after[k] == t for k, t in kept.items())   # finished chunks not recomputed
    assert len(done_blocks(store)) == total


# -- Dask ------------------------------------------------------------------------------------
def test_local_cluster_is_bit_identical(ref, client, tmp_path):
    ds = sweeps.sweep(OSC, GRID, n=N_IT, transient=TRANSIENT, store=str(tmp_path / "d.zarr"),
                      chunks=(1, 2), client=client, progress=False)
    same(ds, ref[0])


def test_killed_worker_sweep_completes_identical(slow_ref, client, tmp_path):
    store = tmp_path / "d.zarr"
    box = {}

    def run():
        try:
            box["ds"] = sweeps.sweep(OSC, store=str(store), client=client, progress=False,
                                     **SLOW)
        except BaseException as e:       # reported by the assertion below
            box["error"] = e

    t = threading.Thread(target=run)
    t.start()
    deadline = time.monotonic() + 120
    victim = None
    while victim is None and time.monotonic() < deadline and t.is_alive():
        if done_blocks(store):
            busy = [w for w, keys in client.processing().items() if keys]
            if busy:
                victim = busy[0]
        time.sleep(0.01)
    assert victim is not None, "no worker was busy after the first chunk"
    pid = client.run(os.getpid, workers=[victim])[victim]
    os.kill(pid, signal.SIGKILL)
    t.join(timeout=240)
    assert not t.is_alive() and "error" not in box, box.get("error")
    assert len(done_blocks(store)) == 8
    same(box["ds"], slow_ref)


# -- memory, progress, input -------------------------------------------------------------------
def _traced_peak(f) -> int:
    """Peak traced bytes of f(), after collecting the garbage of earlier work (zarr's event
    loop leaves cycles that would otherwise be counted against whichever call runs next)."""
    gc.collect()
    tracemalloc.start()
    try:
        f()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_memory_stays_flat_as_the_grid_grows(tmp_path):
    # n = 4000 keeps tails of 2000 points (5 float64 arrays, 80 kB a point): a sweep that
    # held the points' tails or results would grow by that much per point; it may grow only
    # by the bookkeeping of its chunks (about 1 kB a point here, zarr's per-chunk I/O)
    n, tail = 4000, 2000 * 5 * 8

    def run(n_eta):
        grid = {"eta": list(np.linspace(2.2, 2.4, n_eta)), "u0": [0.25, 0.5]}
        return _traced_peak(lambda: sweeps.sweep(
            OSC, grid, n=n, transient=50, store=str(tmp_path / f"{n_eta}.zarr"),
            chunks=(2, 2), progress=False))
    run(2)                                        # warm caches
    small, big = run(4), run(64)
    per_point = (big - small) / (2 * (64 - 4))
    assert per_point < 0.05 * tail, (small, big, per_point)


def test_grid_check_keeps_no_oscillator_per_value():
    # issue 19, item 17: the check builds one Oscillator per value (about 1 kB each) and
    # must let each go before the next; the values themselves cost 8 bytes each
    from stickslip.sweeps.plan import _check_grid
    values = np.linspace(1.0, 2.0, 20_000)
    _check_grid(OSC, {"eta": values[:4]})
    peak = _traced_peak(lambda: _check_grid(OSC, {"eta": values}))
    assert peak / values.size < 200, peak / values.size


def test_progress_bar_counts_chunks(tmp_path, capsys):
    sweeps.sweep(OSC, {"eta": [2.2, 2.3]}, n=50, transient=10, store=str(tmp_path / "p.zarr"),
                 chunks=1, progress=True)
    err = capsys.readouterr().err
    assert "2/2" in err and "chunk" in err


@pytest.mark.parametrize("grid, kw, match", [
    ({}, {}, "non-empty dict"),
    ({"omega": [1.0]}, {}, "grid axis 'omega': parameter must be one of"),
    ({"eta": [[1.0, 2.0]]}, {}, "1-D"),
    ({"eta": []}, {}, "1-D"),
    ({"eta": [1.0, -1.0]}, {}, "eta must be > 0"),
    ({"eta": [1.0, 1.0]}, {}, "must not repeat"),
    ({"eta": [1.0, np.nan]}, {}, "finite"),
    ({"M": [2, 5.5]}, {}, "M must be a positive integer"),  # shared factors: reduced (#11)
    ({"eta": [1.0]}, {"chunks": (1, 1)}, "one entry per grid axis"),
    ({"eta": [1.0]}, {"chunks": 0}, r"chunks\[0\]"),
    ({"eta": [1.0]}, {"n": 0}, "n must be"),
    ({"eta": [1.0]}, {"max_period": 0}, "max_period"),
    ({"eta": [1.0]}, {"store": 3}, "store must be"),
])
def test_bad_input_names_the_parameter(tmp_path, grid, kw, match):
    kw = {"store": str(tmp_path / "b.zarr"), "progress": False} | kw
    with pytest.raises(ValueError, match=match):
        sweeps.sweep(OSC.replace(M=3, N=5 if "M" not in grid else 10), grid, **kw)
    assert not (tmp_path / "b.zarr").exists()


def test_general_forcing_refuses_unused_axis(tmp_path):
    osc = ss.Oscillator.general(0.5, [0.25, 0.25], [5, 3])
    with pytest.raises(ValueError, match="grid axis 'u0'.*unused by a general forcing"):
        sweeps.sweep(osc, {"u0": [0.1]}, store=str(tmp_path / "g.zarr"))


def test_harmonic_amplitude_axis(tmp_path):
    """A general forcing's amplitude as an axis: each point is that oscillator's map."""
    osc = ss.Oscillator.general(2.304 / 5, [0.25, 0.25], [5, 3])
    ds = sweeps.sweep(osc, {"amplitudes[1]": [0.1, 0.25], "lam": [0.0, 0.05]}, n=300,
                      transient=100, store=str(tmp_path / "h.zarr"), chunks=1, progress=False)
    assert ds.lyapunov.dims == ("amplitudes_1", "lam")
    for a in (0.1, 0.25):
        for lam in (0.0, 0.05):
            lyap = ss.lyapunov(osc.replace(amplitudes=(0.25, a), lam=lam), 300, 100)
            pt = ds.sel(amplitudes_1=a, lam=lam)
            assert float(pt.lyapunov) == pytest.approx(lyap.exponent, rel=1e-12, abs=1e-15,
                                                       nan_ok=True)
            if lyap.stop_reason == "permanent slip":        # (0.25, 0.05): the map stops
                assert str(pt.motion.values) == "permanent slip"


# -- command line ----------------------------------------------------------------------------
def test_cli_sweep_and_plot_map(tmp_path, capsys):
    from stickslip.face.cli import main
    store = tmp_path / "c.zarr"
    assert main(["sweep", "--grid", "eta=2.2:2.4:3", "--grid", "u0=0.25,0.8",
                            "--M", "3", "--N", "5", "--n", "200", "--transient", "50",
                            "--chunks", "2", "--out", str(store), "--no-progress"]) == 0
    ds = sweeps.open_sweep(store)
    assert ds.lyapunov.shape == (3, 2) and ds.attrs["n"] == 200
    png = tmp_path / "m.png"
    assert main(["plot-map", str(store), "--var", "lyapunov", "--var", "period",
                            "--var", "motion", "--out", str(png)]) == 0
    assert png.stat().st_size > 1000
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        main(["sweep", "--grid", "eta=1:2", "--out", str(tmp_path / "e.zarr")])
    assert e.value.code == 2
    assert "--grid eta" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["plot-map", str(tmp_path / "missing.zarr")])
    assert e.value.code == 2
    assert "cannot be read" in capsys.readouterr().err


def test_parse_axis():
    from stickslip.face.cli.sweeps import parse_axis
    name, v = parse_axis("u0=0.05:1.5:300")
    assert name == "u0" and len(v) == 300 and v[0] == 0.05 and v[-1] == 1.5
    assert parse_axis("N=1,3,5")[1].tolist() == [1, 3, 5]
    with pytest.raises(ValueError, match="NAME=START"):
        parse_axis("eta")


def test_period_categories_and_lyapunov_limits():
    from stickslip.plots.maps import MAX_PERIOD_COLOURS, _categories, _limit
    z = np.array([[0, 1, 3], [3, 3, 0]] + [[p, p, p] for p in range(4, 4 + MAX_PERIOD_COLOURS)])
    codes, names = _categories(z, "period")
    assert names[0] == "none" and names[-1] == "other"
    assert len(names) == MAX_PERIOD_COLOURS + 2
    assert np.all(codes[z == 0] == 0) and names[int(codes[0, 2])] == "3"
    assert names[int(codes[0, 1])] == "other"      # the rarest period shares "other"
    a = np.array([-2.0, -1.0, 0.05, 0.1, np.nan])
    assert _limit(a, -1) < -1.9 and 0.09 < _limit(a, +1) <= 0.1


def test_plot_map_needs_two_axes(tmp_path):
    from stickslip.plots.maps import plot_map
    ds = sweeps.sweep(OSC, {"eta": [2.2, 2.3]}, n=20, transient=5, store=str(tmp_path / "p.zarr"),
                      progress=False)
    with pytest.raises(ValueError, match="2-D sweep"):
        plot_map(ds, "lyapunov")
