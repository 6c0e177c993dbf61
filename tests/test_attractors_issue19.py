"""Issue 19, attractors and basins: short tails, slip-only motion, resumable stores, size
bounds, clear refusals, figure titles and sweep exports."""

from __future__ import annotations

import numpy as np
import pytest

import stickslip as ss
from stickslip.analysis.attractors import attractors
from stickslip.analysis.classify import classify_motion, min_aperiodic_tail

OSC = ss.Oscillator(eta=2.46, M=1, N=3)


# -- item 5: a tail too short to classify is never chaotic -------------------------------------
def test_short_tails_are_unresolved_never_chaotic():
    """n = 3 with no transient (the two stable period-1 orbits of Fig. 3(b)): the tails are
    the transients, whose expansion read as 'chaotic, A = 0.15 .. 0.43' before."""
    cat = attractors(OSC, starts=64, n=3, transient=0)
    assert all(a.kind not in ("chaotic", "quasi-periodic") for a in cat)
    assert cat.unresolved == 1.0


def test_classify_needs_a_long_enough_tail():
    """The rule itself: the same exponent and error are chaotic over a long tail, unresolved
    below min_aperiodic_tail (which covers the period test's window)."""
    args = ([0, 0], [0.3, 0.0], [0.01, 0.0])
    assert min_aperiodic_tail(64) == 129 and min_aperiodic_tail(1) == 100
    assert classify_motion(*args, tail=129).tolist() == ["chaotic", "quasi-periodic"]
    assert classify_motion(*args, tail=128).tolist() == ["unresolved"] * 2
    assert classify_motion(*args, tail=99, max_period=1).tolist() == ["unresolved"] * 2
    assert classify_motion(*args).tolist() == ["chaotic", "quasi-periodic"]   # unchecked


# -- item 11: sizes are bounded up front ---------------------------------------------------------
def _refused(capsys, argv, *words):
    """main(argv) ends in one 'stickslip: error:' line holding every word, before any work."""
    import time

    from stickslip.face.cli import main
    t = time.perf_counter()
    with pytest.raises(SystemExit) as e:
        main(list(map(str, argv)))
    assert e.value.code == 2
    seconds = time.perf_counter() - t
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("stickslip: error: "), err
    assert all(w in err[0] for w in words), err[0]
    assert seconds < 5, seconds
    return err[0]


@pytest.fixture
def small_memory(monkeypatch):
    """A memory limit of 300 MB, whatever the machine (its fraction of memory varies)."""
    from stickslip.core import _runner as R
    monkeypatch.setattr(R, "memory_limit", lambda: 300 * 10**6)


def test_size_limits_library(small_memory):
    """10**9 starts were killed for memory after 24 GB: now refused before any start is
    drawn, by work (n + transient each) or, with short tails, by memory."""
    with pytest.raises(ValueError, match=r"starts is too large: .*4e\+12 breakaways"):
        attractors(OSC, starts=10**9)
    with pytest.raises(ValueError, match=r"starts is too large: .*72.1 GB of memory.*300 MB"):
        attractors(OSC, starts=10**9, n=3, transient=0)
    from stickslip.analysis.basins import basins
    grid = dict(x0=np.linspace(-8, 8, 4000), v0=np.linspace(-7, 9, 4000))
    with pytest.raises(ValueError, match=r"4000 x 4000.*of memory.*--store"):
        basins(OSC, **grid, n=3, transient=0)
    from stickslip.sweeps import sweep
    with pytest.raises(ValueError, match=r"starts is too large: .*of memory"):
        sweep(OSC, {"eta": [2.4, 2.46]}, n=3, transient=0, starts=10**6, store="unused.zarr")
    # a sweep resumes chunk by chunk: its work bound is a chunk's, not the whole grid's
    from stickslip.sweeps.plan import _make_plan
    grid = {"eta": np.linspace(1, 2, 3000), "u0": np.linspace(0.1, 1, 3000)}
    _make_plan(OSC, grid, 20000, 500, "unused.zarr", None, 0.0, None, 0.0, 64, None)
    with pytest.raises(ValueError, match=r"chunks \(with n and transient\) is too large"):
        _make_plan(OSC, grid, 20000, 500, "unused.zarr", 3000, 0.0, None, 0.0, 64, None)


def test_size_limits_cli(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    base = ["--M", 1, "--N", 3, "--eta", 2.46]
    _refused(capsys, ["attractors", *base, "--starts", 10**8], "--starts", "breakaways",
             "limit")
    _refused(capsys, ["sweep", *base, "--grid", "eta=2.4:2.5:4", "--starts", 10**8],
             "starts", "breakaways", "limit")
    _refused(capsys, ["basins", *base, "--grid", "x0=-8:8:100000", "--grid",
                      "v0=-7:9:100000"], "--grid", "100000 x 100000", "limit")
    cont = ["continue", *base, "--parameter", "eta", "--range", 2.3, 2.6, "--diagram"]
    _refused(capsys, [*cont, 10**8], "--diagram", "limit")
    _refused(capsys, [*cont, -5], "--diagram", ">= 0")
    assert not list(tmp_path.iterdir())          # nothing written


# -- items 12 and 13: clear refusals -----------------------------------------------------------
def test_store_that_cannot_be_made_is_one_clear_error():
    from stickslip.analysis.basins import basins
    with pytest.raises(ValueError, match=r"store '/proc/b.zarr' cannot be created .*write"):
        basins(OSC, x0=np.linspace(-1, 1, 3), v0=np.linspace(-1, 1, 3), store="/proc/b.zarr",
               n=3, transient=0)


@pytest.mark.parametrize("axis", ["x0=-1e308:1e308:20", "x0=0:inf:3", "x0=0,nan",
                                  "eta=-1e308:1e308:20"])
def test_grid_that_overflows_is_refused(axis):
    """Both --grid users (basins, sweep) parse it in one place: no RuntimeWarning, no NaN."""
    import warnings

    from stickslip.face.cli.sweeps import parse_axis
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match=r"--grid (x0|eta): values must be finite"):
            parse_axis(axis)


def test_fixed_coordinate_given_twice_is_refused(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    base = ["basins", "--M", 1, "--N", 3, "--eta", 2.46, "--grid", "x0=-8:8:5", "--grid",
            "v0=-7:9:5", "--n", 3, "--transient", 0]
    for extra in (["--v0", 2], ["--x0", 0]):
        _refused(capsys, [*base, *extra], extra[0], "axis of the plane")
    from stickslip.face.cli import build_parser
    from stickslip.face.cli.attractors import _plane_start
    args = build_parser().parse_args(list(map(str, [*base, "--t0", 1.5])))
    start = _plane_start(args, {"x0": 1, "v0": 2})
    assert start == {"x0": 1, "v0": 2, "t0": 1.5}
    args = build_parser().parse_args(list(map(str, base)))
    assert _plane_start(args, {"x0": 1, "t0": 2}) == {"x0": 1, "v0": None, "t0": 2}


# -- item 14: figures and files ------------------------------------------------------------------
def test_figures_are_titled_with_the_parameters():
    from stickslip.analysis.basins import basins
    from stickslip.plots import plot_attractors, plot_basins
    cat = attractors(OSC, starts=4, n=3, transient=0)
    for title in (plot_attractors(cat).get_title(),
                  plot_attractors(cat.to_dataset()).get_title()):
        assert r"$\eta$=2.46" in title and "$M$=1" in title and "$N$=3" in title, title
    ds = basins(OSC, x0=np.linspace(-8, 8, 5), v0=np.linspace(-7, 9, 5), n=3, transient=0)
    title = plot_basins(ds).get_title()
    assert r"$\eta$=2.46" in title and "$N$=3" in title and "$S_b$" in title, title


def test_export_writes_the_multistart_variables(tmp_path, capsys):
    import pandas as pd

    from stickslip.face.cli import main
    from stickslip.sweeps import sweep
    store = tmp_path / "k.zarr"
    ds = sweep(OSC, {"eta": [2.40, 2.46]}, n=3, transient=0, starts=3, store=str(store),
               progress=False)
    assert main(["export", str(store), "--var", "n_attractors", "--var", "largest_basin",
                 "--out", str(tmp_path / "k.csv")]) == 0
    table = pd.read_csv(tmp_path / "k.csv")
    np.testing.assert_array_equal(table["n_attractors"], ds["n_attractors"].values)
    np.testing.assert_array_equal(table["largest_basin"], ds["largest_basin"].values)
    assert main(["export", str(store), "--out", str(tmp_path / "all.csv")]) == 0
    assert {"motion", "n_attractors", "largest_basin"} <= set(pd.read_csv(tmp_path / "all.csv"))
    plain = tmp_path / "plain.zarr"
    sweep(OSC, {"eta": [2.40]}, n=3, transient=0, store=str(plain), progress=False)
    assert main(["export", str(plain), "--out", str(tmp_path / "p.csv")]) == 0
    assert "n_attractors" not in pd.read_csv(tmp_path / "p.csv")
    capsys.readouterr()
    _refused(capsys, ["export", plain, "--var", "n_attractors", "--out", tmp_path / "q.csv"],
             "n_attractors", "--starts")


# -- item 6: slip-only motion with reversals -----------------------------------------------------
SLIP_ONLY = ss.Oscillator(eta=2.0, M=1, N=1, u0=3.0)


def test_slip_only_motion_is_its_stroboscopic_orbit():
    """The mass never sticks (H undefined): the catalogue names the stable stroboscopic
    orbit, its share and the exponent of the stroboscopic map, which find_strobe_orbit
    confirms from the orbit's reversal."""
    from stickslip.analysis.orbits.strobe import find_strobe_orbit
    cat = attractors(SLIP_ONLY, starts=16, n=200, transient=300)
    assert cat.unresolved == 0 and len(cat) == 1
    a = cat[0]
    assert a.kind == "permanent slip" and a.share == 1.0 and a.forcing_periods == 1
    assert "reversal" in a.signature and "stick" not in a.signature
    assert "reversing" in a.name
    j = 0
    orb = find_strobe_orbit(SLIP_ONLY, a.x[j], SLIP_ONLY.xv + 1e-9 * a.direction[j],
                            a.orbit[j], periods=1)
    assert orb.stable and "stick" not in orb.signature
    assert a.exponent == pytest.approx(np.log(np.abs(orb.multipliers).max()), rel=1e-9)
    assert a.exponent < 0
    np.testing.assert_allclose(np.sort(orb.reversal_x), np.sort(a.x), atol=1e-8)


def test_slip_only_basins_are_labelled():
    from stickslip.analysis.basins import basins, catalogue_of
    ds = basins(SLIP_ONLY, x0=np.linspace(-8, 8, 6), v0=np.linspace(-7, 9, 6), n=200,
                transient=300)
    assert ds.attrs["unresolved"] == 0 and ds.attrs["n_attractors"] == 1
    assert (ds["attractor"].values == 0).all()
    assert "reversing" in catalogue_of(ds)[0]["name"]


def _basins_counting_full_runs(monkeypatch, osc, probe=None, **kw):
    """basins(osc, **kw) and the number of starts run again with the full bound (the probe
    bound PROBE_BETWEEN set to ``probe`` unless None)."""
    from stickslip.analysis.attractors import tails as T
    from stickslip.analysis.basins import basins
    if probe is not None:
        monkeypatch.setattr(T, "PROBE_BETWEEN", probe)
    reruns = []
    full = T._Runner.full
    monkeypatch.setattr(T._Runner, "full",
                        lambda self, states: reruns.append(len(states)) or full(self, states))
    ds = basins(osc, **kw)
    monkeypatch.undo()
    return ds, sum(reruns)


def _same_basins(a, b):
    np.testing.assert_array_equal(a["attractor"].values, b["attractor"].values)
    np.testing.assert_array_equal(a["convergence"].values, b["convergence"].values)
    assert sorted(a.attrs.items()) == sorted(b.attrs.items())


def test_slip_only_basins_probe_equals_the_full_bound(monkeypatch):
    """Slip-only starts run with a probe of PROBE_BETWEEN reversals between breakaways, not
    the engine's MAX_BETWEEN: labels, convergence and catalogue are those of runs with the
    full bound (probe forced to MAX_BETWEEN), and only the first start on the orbit runs
    again with the full bound (before, each of the 64 paid the 10,000 reversals)."""
    from stickslip.core._engine import MAX_BETWEEN
    kw = dict(x0=np.linspace(-8, 8, 8), v0=np.linspace(-7, 9, 8), n=200, transient=300)
    probed, reruns = _basins_counting_full_runs(monkeypatch, SLIP_ONLY, **kw)
    full, _ = _basins_counting_full_runs(monkeypatch, SLIP_ONLY, probe=MAX_BETWEEN, **kw)
    _same_basins(probed, full)
    assert probed.attrs["n_attractors"] == 1 and (probed["attractor"].values == 0).all()
    assert reruns == 1


@pytest.mark.parametrize("osc, probe", [(OSC, 0), (ss.Oscillator(eta=2.0, M=1, N=1, u0=2.0), 1)],
                         ids=["paper-probe-0", "u0=2-probe-1"])
def test_rows_a_probe_stops_are_run_again_with_the_full_bound(monkeypatch, osc, probe):
    """A probe of 0 or 1 switches between breakaways stops sticking orbits too (every one
    of the paper case; 19 of 36 at u0 = 2): each such row not on a known slip-only orbit
    runs again from its start with the full bound, so the basins are exactly those of the
    full bound."""
    from stickslip.core._engine import MAX_BETWEEN
    kw = dict(x0=np.linspace(-3, 3, 6), v0=np.linspace(-2, 2, 6), n=200, transient=100)
    probed, reruns = _basins_counting_full_runs(monkeypatch, osc, probe=probe, **kw)
    full, _ = _basins_counting_full_runs(monkeypatch, osc, probe=MAX_BETWEEN, **kw)
    _same_basins(probed, full)
    assert reruns > 0


def test_tails_put_widens_strings():
    """_Tails.put replaces rows in place and never truncates a longer stop reason."""
    from stickslip.analysis.attractors.tails import _Tails
    def tails(b, reason):
        z = np.zeros((b, 4))
        return _Tails(t=z, phi=z.copy(), x=z.copy(), direction=z.copy(), derivative=z.copy(),
                      period=np.zeros(b, int), exponent=np.zeros(b), kind=np.full(b, "k"),
                      mode=np.zeros(b, np.int8), count=np.arange(b), n=2,
                      final=np.zeros((b, 5)), reason=np.array([reason] * b))
    t, other = tails(3, ""), tails(1, "a longer reason")
    other.phi[:] = 7.0
    other.count[:] = 9
    t.put([1], other)
    assert t.reason.tolist() == ["", "a longer reason", ""]
    assert t.count.tolist() == [0, 9, 2] and (t.phi[1] == 7).all() and (t.phi[0] == 0).all()


# -- item 8: an interrupted basins store resumes -------------------------------------------------
@pytest.mark.parametrize("where", ["after the mark", "before the mark"])
def test_interrupted_store_resumes_bit_identical(tmp_path, monkeypatch, where):
    """Ctrl-C after batch 3 (its mark written, or not yet): the store keeps the finished
    batches, and the same call resumes it to the labels of an uninterrupted run; other
    settings are refused."""
    import stickslip.analysis.attractors as A
    from stickslip.analysis import basins as B
    kw = dict(x0=np.linspace(-7, 7, 23), v0=np.linspace(-6, 8, 21), t0=0.0, n=80,
              transient=40)
    mem = B.basins(OSC, **kw)
    monkeypatch.setattr(A.tails, "BATCH_BYTES", 2 * 40 * 120 * 17)   # 17 starts a batch
    monkeypatch.setattr(B._Store, "STRIP_CELLS", 21 * 3)
    done, computed = B._Store.done, []

    def interrupted(self, k, entries):
        if where == "after the mark":
            done(self, k, entries)
        if k == 3:
            raise KeyboardInterrupt
        if where == "before the mark":
            done(self, k, entries)
    monkeypatch.setattr(B._Store, "done", interrupted)
    store = tmp_path / "b.zarr"
    with pytest.raises(KeyboardInterrupt):
        B.basins(OSC, **kw, store=store)
    kept = 4 if where == "after the mark" else 3
    assert B.batches_kept(store) == f"{kept}/{-(-23 * 21 // 17)} batches of starts"
    monkeypatch.setattr(B._Store, "done", lambda self, k, e: (computed.append(k),
                                                              done(self, k, e)))
    disk = B.basins(OSC, **kw, store=store)
    assert computed[0] == kept                     # the finished batches are not redone
    for v in ("attractor", "convergence"):
        np.testing.assert_array_equal(disk[v].values, mem[v].values)
    assert B.catalogue_of(disk) == B.catalogue_of(mem)
    with pytest.raises(ValueError, match=r"other parameters \(n=80 there, 81 here\)"):
        B.basins(OSC, **{**kw, "n": 81}, store=store)
    with pytest.raises(ValueError, match=r"the v0 values differ"):
        B.basins(OSC, **{**kw, "v0": np.linspace(-6, 8, 21) + 1}, store=store)


def test_cli_interrupted_store_says_what_is_kept(tmp_path, monkeypatch, capsys):
    from stickslip.analysis import basins as B
    monkeypatch.chdir(tmp_path)

    def interrupted(self, k, entries):
        raise KeyboardInterrupt
    monkeypatch.setattr(B._Store, "done", interrupted)
    from stickslip.face.cli import main
    argv = ["basins", "--M", "1", "--N", "3", "--eta", "2.46", "--grid", "x0=-6:6:4",
            "--grid", "v0=-7:9:3", "--n", "100", "--transient", "50", "--store", "s.zarr"]
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 130 and "0/1 batches of starts are kept in s.zarr" in err, err
    assert "run the same command again to resume" in err
    monkeypatch.undo()
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 0                         # the same command resumes it
    assert (tmp_path / "basins.nc").exists() and B.batches_kept("s.zarr") == \
        "1/1 batches of starts"


def test_bifurcation_size_is_bounded_before_any_work(small_memory, capsys, tmp_path,
                                                     monkeypatch):
    """A diagram of 10**8 values (or of 1000 values keeping 10**6 points each) was started,
    and ran or allocated until killed: now refused up front, in the library and the CLI."""
    from stickslip import bifurcation
    with pytest.raises(ValueError, match=r"values \(with n and transient\) is too large: "
                                         r".*breakaways"):
        bifurcation(OSC, "eta", np.linspace(2.3, 2.6, 10**7), n=20000, transient=0)
    with pytest.raises(ValueError, match=r"values \(with n and transient\) is too large: "
                                         r".*of memory"):
        bifurcation(OSC, "eta", np.linspace(2.3, 2.6, 1000), n=10**6, transient=0,
                    lyapunov=False)
    monkeypatch.chdir(tmp_path)
    _refused(capsys, ["bifurcation", "--range", 2.3, 2.6, "--num", 10**12], "--num",
             "of memory", "limit")
    _refused(capsys, ["bifurcation", "--range", 2.3, 2.6, "--num", 10**7, "--n", 20000],
             "values (with n and transient)", "breakaways", "limit")
    assert not list(tmp_path.iterdir())
