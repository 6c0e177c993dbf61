"""stickslip reproduce --quick: every figure with its data, and a report of measured numbers;
the report's helpers checked on datasets with known answers."""

import re

import numpy as np
import pytest
import xarray as xr

from stickslip.face.reproduce import report as rp
from stickslip.face.reproduce import DIAGRAMS

FIGURES = ["3a", "3b", "3c", "3d", "3e", "3f", "4a", "4b", "5", "6a", "6b", "7a", "7b", "7c",
           "7d", "7e", "8a", "8b", "9"]


@pytest.fixture(scope="module")
def quick(quick_reproduction):
    """The folder of `stickslip reproduce --quick` (conftest: one run for the session)."""
    return quick_reproduction[0]


def test_every_figure_and_its_data(quick):
    for f in FIGURES:
        png = quick / f"fig{f}.png"
        assert png.exists() and 5_000 < png.stat().st_size < 300_000, f
    for d in DIAGRAMS:
        ds = xr.load_dataset(quick / f"fig{d.key}.nc", engine="scipy")
        assert ds.attrs["M"] == d.M and ds.attrs["N"] == d.N
        assert ds[d.parameter].values.min() == d.lo and ds[d.parameter].values.max() == d.hi
    for f in ("4", "8"):
        assert "exponent" in xr.load_dataset(quick / f"fig{f}.nc", engine="scipy").attrs


def test_report_numbers_are_the_run_s(quick):
    text = (quick / "report.md").read_text()
    assert "not computed" not in text and "Interrupted" not in text
    # the Fig. 4 exponent in the report is the one in fig4.nc
    A = xr.load_dataset(quick / "fig4.nc", engine="scipy").attrs["exponent"]
    m = re.search(r"converges to 0\.051 \| ([0-9.]+) \+- ([0-9.]+)", text)
    assert m and float(m.group(1)) == pytest.approx(A, abs=5e-5)
    assert 0.04 < A < 0.06
    # one table row per statement, each with a verdict
    rows = [r for r in text.splitlines() if re.match(r"\| \d+ \|", r)]
    assert len(rows) >= 28
    assert all(re.search(r"\*\*(agrees|disagrees|partly[^*]*|n/a)\*\*", r) for r in rows)
    # measured shares of Fig. 3(a) below eta = 0.75 match the data file
    ds = xr.load_dataset(quick / "fig3a.nc", engine="scipy")
    low = ds["motion"].values[ds["eta"].values <= 0.75].astype(str)
    share = np.mean(low == "quasi-periodic")
    assert f"quasi-periodic {100 * share:.0f} %" in text


def _diagram(par, period, motion=None, x=None):
    n = 3
    m = len(par)
    x = np.zeros((m, n)) if x is None else x
    motion = np.where(np.asarray(period) > 0, "periodic", "chaotic") if motion is None \
        else np.asarray(motion)
    return xr.Dataset({"x": (("eta", "iterate"), x), "period": ("eta", np.asarray(period)),
                       "motion": ("eta", motion),
                       "lyapunov": ("eta", np.where(motion == "chaotic", 0.1, -0.1))},
                      coords={"eta": np.asarray(par, float)})


def test_windows_and_doubling_routes():
    par = np.arange(10) * 0.1
    ds = _diagram(par, [5, 5, 5, 10, 10, 0, 0, 0, 3, 3])
    assert rp.windows(ds) == [(5, 0.0, 0.2, 3), (10, pytest.approx(0.3), 0.4, 2),
                              (3, 0.8, pytest.approx(0.9), 2)]
    routes = rp.doubling_routes(ds)
    assert [(p, q, d) for p, q, _, d in routes] == [(5, 10, "increasing")]
    assert rp.chaos_after(ds, routes[0][2], "increasing", width=3) == 1.0
    seq = rp._window_sequence([(22, 0, 1, 2), (7, 2, 3, 2), (19, 4, 5, 2), (16, 6, 7, 2)])
    assert [w[0] for w in seq] == [22, 19, 16]


def test_jumps_and_envelope():
    par = np.linspace(2.40, 2.50, 11)
    x = np.where(par < 2.455, 4.0 + 0.01 * par, 3.5)[:, None] * np.ones((1, 3))
    one = _diagram(par, [1] * 11, x=x)
    both = xr.concat([one, one], dim=xr.DataArray(["forward", "backward"], dims="sweep"))
    j = rp.jumps(both, "forward")
    assert len(j) == 1 and j[0][0] == pytest.approx(2.45) and j[0][1] == pytest.approx(2.46)
    u = np.linspace(0.05, 0.5, 10)
    lin = _diagram(u, [0] * 10, motion=["quasi-periodic"] * 10,
                   x=np.stack([4 - 1.5 * u, 4 + 2 * u, 4 + 0 * u], axis=1))
    (su, iu, ru), (sl, il, rl), k = rp.envelope_fit(lin.rename(eta="u0"), hi=0.5)
    assert (su, iu, sl, il) == pytest.approx((2.0, 4.0, -1.5, 4.0)) and k == 10
    assert ru == pytest.approx(1.0) and rl == pytest.approx(1.0)
    assert rp._spearman([1, 2, 3], [3, 2, 1]) == pytest.approx(-1.0)


def test_ctrl_c_writes_what_finished(tmp_path, monkeypatch):
    import stickslip.face.reproduce.run as R

    def interrupted(*a, **kw):
        raise KeyboardInterrupt
    monkeypatch.setattr(R, "diagram", interrupted)
    rep = R.reproduce(tmp_path, quick=True, only=("8", "3a"))
    assert rep.interrupted and "3a" not in rep.diagrams
    assert (tmp_path / "fig8a.png").exists() and (tmp_path / "fig8.nc").exists()
    text = (tmp_path / "report.md").read_text()
    assert "Interrupted" in text and "not computed" in text
    assert "Fig. 8, M/N = 4/17" in text


def _ctrl_c_in_every_bifurcation(monkeypatch):
    """Ctrl-C in every bifurcation(): it returns what it finished (nothing) flagged
    attrs["interrupted"] = 1, as a real Ctrl-C in its kernel calls does."""
    import importlib
    bif_mod = importlib.import_module("stickslip.analysis.bifurcation")   # name shadowed

    def interrupting(*a, **kw):
        raise KeyboardInterrupt
    monkeypatch.setattr(bif_mod, "map_batch", interrupting)


@pytest.mark.filterwarnings("ignore:bifurcation sweep interrupted")
@pytest.mark.parametrize("stage, figure", [("3a", "fig3a"), ("3b_loop", "fig3b_loop"),
                                           ("6_cascade", "fig6_cascade")])
def test_every_stage_passes_ctrl_c_on(stage, figure, tmp_path, monkeypatch):
    """A stage whose bifurcation() was interrupted stops the run (issue 19, item 9: the
    cascade drew its figure without its diagram and the run went on to exit 0): the run is
    reported interrupted, the stage keeps nothing, and no later stage runs."""
    import stickslip.face.reproduce.run as R
    _ctrl_c_in_every_bifurcation(monkeypatch)
    rep = R.reproduce(tmp_path, quick=True, only=(stage, "curves"), progress=False)
    assert rep.interrupted
    assert stage not in rep.diagrams and stage not in rep.orbits and "curves" not in rep.orbits
    assert not list(tmp_path.glob(f"{figure}.*")) and rep.files == [tmp_path / "report.md"]
    assert "Interrupted" in (tmp_path / "report.md").read_text()


def test_real_ctrl_c_in_a_stage_s_diagram_is_one_line_and_exit_130(tmp_path):
    """`stickslip reproduce --quick` with a real SIGINT, sent at a known moment: from inside
    the first kernel call of the cascade's background diagram (where it was swallowed)."""
    import subprocess
    import sys
    script = """if True:
        import importlib, os, signal, sys
        B = importlib.import_module("stickslip.analysis.bifurcation")
        import stickslip.face.reproduce.run as R
        real = B.map_batch
        def ctrl_c(*a, **kw):
            os.kill(os.getpid(), signal.SIGINT)       # delivered before kill() returns
            return real(*a, **kw)
        B.map_batch = ctrl_c
        R.POINTS, R.DIAGRAMS = (), ()                 # the cascade's stage only
        R.ORBITS = tuple(o for o in R.ORBITS if o.key == "6_cascade")
        from stickslip.face.cli import main
        sys.exit(main(sys.argv[1:]))
    """
    p = subprocess.run([sys.executable, "-c", script, "reproduce", "--quick", "--out",
                        str(tmp_path / "figs")], capture_output=True, text=True, timeout=300)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 130, p.stderr[-2000:]
    assert len(lines) == 1 and lines[0].startswith("stickslip: interrupted: kept the 1 file")
    assert not (tmp_path / "figs" / "fig6_cascade.png").exists()
