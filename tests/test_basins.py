"""basins(): labels consistent with long runs and with attractors(), the convergence time,
the planes, the file; fractality measures on synthetic pictures with known values."""

import collections
import json
import math

import numpy as np
import pytest

import stickslip as ss
from stickslip.analysis import fractality as F
from stickslip.analysis.attractors import MATCH_TOL, attractors
from stickslip.analysis.basins import basins, catalogue_of
from stickslip.core.metadata import STUCK

OSC = ss.Oscillator(eta=2.46, M=1, N=3)
TRANSIENT = 60


@pytest.fixture(scope="module")
def xv_plane():
    return basins(OSC, x0=np.linspace(-7, 7, 14), v0=np.linspace(-6, 8, 12), t0=0.0, n=150,
                  transient=TRANSIENT)


@pytest.fixture(scope="module")
def belt_plane():
    return basins(OSC, x0=np.linspace(-6, 6, 12), t0=np.linspace(0, OSC.period, 10),
                  n=150, transient=TRANSIENT)


def _circ(d):
    return np.abs((d + np.pi) % (2 * np.pi) - np.pi)


def _starts(ds):
    """(x0, v0, t0) of every grid point, C order, from the coordinates and attributes."""
    dims = ds["attractor"].dims
    a, b = np.meshgrid(ds[dims[0]].values, ds[dims[1]].values, indexing="ij")
    cols = {dims[0]: a.ravel(), dims[1]: b.ravel()}
    for k in ("x0", "v0", "t0"):
        if k not in cols:
            v = ds.attrs[k]
            cols[k] = np.full(a.size, OSC.xv if isinstance(v, str) else v)
    return np.stack([cols["x0"], cols["v0"], cols["t0"]], axis=1)


@pytest.mark.parametrize("plane", ["xv_plane", "belt_plane"])
def test_labels_survive_ten_times_the_transient(plane, request):
    """Every start, run on alone for 10 x the transient, ends on the attractor of its label:
    its last p breakaways are the cycle's phases (and directions) to 1e-8, or it slips
    permanently.  Both period-1 attractors of Fig. 3(b) have a basin in the plane."""
    ds = request.getfixturevalue(plane)
    cat = catalogue_of(ds)
    labels = ds["attractor"].values.ravel()
    assert (labels >= 0).all()
    assert sum(1 for a in cat if a["kind"] == "periodic" and a["period"] == 1) == 2
    assert {a["label"] for a in cat if a["kind"] == "periodic"} <= set(labels)
    for (x0, v0, t0), lab in zip(_starts(ds), labels):
        a = cat[lab]
        v = None if v0 == OSC.xv else v0
        o = ss.stick_slip_map(OSC, n=max(a["period"], 1), transient=10 * TRANSIENT, x0=x0,
                              v0=v, t0=t0)
        if a["kind"] == "permanent slip":
            assert o.stop_reason == "permanent slip"
            continue
        assert a["kind"] == "periodic" and o.stop_reason is None
        orbit = np.array(a["orbit"])
        d = _circ(o.phi[:, None] - orbit[None, :])
        near = d.argmin(axis=1)
        assert d.min(axis=1).max() < 1e-8
        np.testing.assert_array_equal(o.direction, np.array(a["direction"])[near])


def test_belt_plane_is_stuck_and_agrees_with_attractors(belt_plane):
    """The (x0, t0) plane starts on the belt (v0 = x_v); attractors() on the same starts
    finds the same attractors, labels and convergence times."""
    ds = belt_plane
    assert ds["attractor"].dims == ("x0", "t0") and ds.attrs["v0"] == STUCK
    pts = _starts(ds)
    assert np.all(pts[:, 1] == OSC.xv)
    cat = attractors(OSC, starts=pts, n=150, transient=TRANSIENT)
    assert [a.name for a in cat] == [a["name"] for a in catalogue_of(ds)]
    np.testing.assert_array_equal(cat.labels, ds["attractor"].values.ravel())
    np.testing.assert_array_equal(cat.convergence, ds["convergence"].values.ravel())


def test_convergence_time_by_brute_force(xv_plane):
    """Convergence = breakaways before the orbit stays within MATCH_TOL of its cycle: checked
    on a few starts against the whole orbit and every cycle point."""
    ds = xv_plane
    cat = catalogue_of(ds)
    pts = _starts(ds)
    conv = ds["convergence"].values.ravel()
    labels = ds["attractor"].values.ravel()
    for i in np.random.default_rng(1).choice(len(pts), 12, replace=False):
        a = cat[labels[i]]
        if a["kind"] != "periodic":
            continue
        x0, v0, t0 = pts[i]
        o = ss.stick_slip_map(OSC, n=TRANSIENT + 150, transient=0, x0=x0,
                              v0=None if v0 == OSC.xv else v0, t0=t0)
        orbit, dirs = np.array(a["orbit"]), np.array(a["direction"])
        on = np.array([any(_circ(p - q) <= MATCH_TOL and d == e for q, e in zip(orbit, dirs))
                       for p, d in zip(o.phi, o.direction)])
        off = np.nonzero(~on)[0]
        assert conv[i] == (off[-1] + 1 if len(off) else 0)
        assert 0 < conv[i] < TRANSIENT


def test_dataset_and_netcdf(xv_plane, tmp_path):
    ds = xv_plane
    assert ds["attractor"].dims == ("x0", "v0") and ds.attrs["t0"] == 0.0
    names = ds["attractor"].attrs["flag_meanings"].split()
    assert len(names) == ds.attrs["n_attractors"] + 1 and names[0] == "unresolved"
    shares = collections.Counter(ds["attractor"].values.ravel().tolist())
    for a in catalogue_of(ds):
        assert a["share"] == pytest.approx(shares[a["label"]] / ds["attractor"].size)
    for name, var in ds.variables.items():                 # self-describing (CF)
        assert var.attrs["long_name"] and var.attrs["units"] == "1", name
    assert ds.attrs["source"] == f"stickslip {ss.__version__}" and "Cheng" in ds.attrs["references"]
    sb, sbb = _entropy_by_loops(ds["attractor"].values, 5)
    assert ds.attrs["basin_entropy"] == pytest.approx(sb, rel=1e-12)
    assert ds.attrs["boundary_basin_entropy"] == pytest.approx(sbb, rel=1e-12)
    assert ds.attrs["entropy_box"] == 5
    path = tmp_path / "b.nc"
    ds.to_netcdf(path, engine="scipy")
    import xarray as xr
    back = xr.open_dataset(path, engine="scipy")
    np.testing.assert_array_equal(back["attractor"].values, ds["attractor"].values)
    assert json.loads(back.attrs["catalogue"]) == json.loads(ds.attrs["catalogue"])
    back.close()


def test_any_plane_of_starts():
    """The (v0, t0) plane at a fixed x0: the third coordinate is an attribute."""
    ds = basins(OSC, x0=1.5, v0=[-2.0, 0.0, OSC.xv, 3.0], t0=[0.0, 2.0, 4.0], n=60,
                transient=40)
    assert ds["attractor"].dims == ("v0", "t0") and ds.attrs["x0"] == 1.5
    assert "basin_entropy" not in ds.attrs             # smaller than one 5 x 5 box
    assert (ds["attractor"].values >= 0).all()


@pytest.mark.parametrize("kw, name", [
    (dict(x0=[], v0=[0.0, 1.0]), "x0"),
    (dict(x0=[0.0, np.nan], v0=[0.0, 1.0]), "x0"),
    (dict(x0=[0.0, 1.0], v0=[0.0, np.inf]), "v0"),
    (dict(x0=[0.0, 1.0], v0=[0.0, 1.0], t0=[0.0, 1.0]), "plane"),
    (dict(x0=[0.0, 1.0]), "plane"),                       # a line, not a plane
    (dict(x0=0.0, v0=None, t0=0.0), "plane"),
    (dict(x0=[1.0, 0.0], t0=[0.0, 1.0]), "x0"),           # not increasing
    (dict(x0=[0.0, 1.0], t0=[0.0, 1.0], v0=math.nan), "v0"),
    (dict(x0=[[0.0, 1.0]], t0=[0.0, 1.0]), "x0"),
    (dict(x0=[0.0, 1.0], t0=[0.0, 1.0], n=1), "n"),
    (dict(x0=[0.0, 1.0], t0=[0.0, 1.0], box=0), "box"),
])
def test_bad_input(kw, name):
    with pytest.raises(ValueError, match=name):
        basins(OSC, **kw)


# -- fractality --------------------------------------------------------------------------------
def _entropy_by_loops(lab, box):
    """S_b and S_bb written out box by box."""
    s = []
    for i in range(0, lab.shape[0] - box + 1, box):
        for j in range(0, lab.shape[1] - box + 1, box):
            c = collections.Counter(lab[i:i + box, j:j + box].ravel().tolist())
            s.append((-sum(v / box**2 * math.log(v / box**2) for v in c.values()), len(c)))
    bb = [e for e, k in s if k > 1]
    return sum(e for e, _ in s) / len(s), (sum(bb) / len(bb) if bb else math.nan)


def test_one_attractor_has_zero_entropy():
    fr = F.fractality(np.full((40, 30), 3))
    assert fr.basin_entropy == 0 and math.isnan(fr.boundary_entropy)
    assert fr.n_boundary_boxes == 0 and math.isnan(fr.uncertainty_exponent)


def test_checkerboard_entropy():
    """Two colours alternating cell by cell: in 4 x 4 boxes half and half, S_bb = ln 2; in
    Daza's 5 x 5 boxes 13 and 12 cells: S = -(13/25) ln(13/25) - (12/25) ln(12/25)."""
    i, j = np.indices((40, 40))
    board = (i + j) % 2
    fr4 = F.fractality(board, box=4)
    assert fr4.boundary_entropy == pytest.approx(math.log(2), rel=1e-14)
    assert fr4.basin_entropy == pytest.approx(math.log(2), rel=1e-14)
    fr5 = F.fractality(board)
    h = -(13 / 25) * math.log(13 / 25) - (12 / 25) * math.log(12 / 25)
    assert fr5.boundary_entropy == pytest.approx(h, rel=1e-14) and fr5.n_boxes == 64
    assert not fr5.fractal_boundary
    # blocks of 5 x 5 cells shifted by 2: every box straddles the boundaries
    blocks = ((i + 2) // 5 + (j + 2) // 5) % 3
    sb, sbb = _entropy_by_loops(blocks, 5)
    fr = F.fractality(blocks)
    assert fr.basin_entropy == pytest.approx(sb, rel=1e-13)
    assert fr.boundary_entropy == pytest.approx(sbb, rel=1e-13)


def test_uncertainty_exponent():
    """A straight boundary: f(eps) = 2 eps / width exactly, alpha = 1; cells of independent
    random colours: f ~ 1 at every eps, alpha ~ 0."""
    j = np.indices((200, 300))[1]
    alpha, eps, f = F.uncertainty_exponent((j >= 137).astype(int))
    np.testing.assert_allclose(f, 2 * eps / 300, rtol=1e-12)
    assert alpha == pytest.approx(1.0, abs=1e-9)
    alpha, _, f = F.uncertainty_exponent(np.random.default_rng(0).integers(0, 3, (200, 300)))
    assert abs(alpha) < 0.02 and f.min() > 0.95


def test_fractality_bad_input():
    with pytest.raises(ValueError, match="labels"):
        F.fractality(np.zeros((0, 3), int))
    with pytest.raises(ValueError, match="labels"):
        F.fractality(np.zeros(5, int))
    with pytest.raises(ValueError, match="box"):
        F.fractality(np.zeros((4, 4), int))
    with pytest.raises(ValueError, match="eps"):
        F.uncertainty_exponent(np.zeros((4, 4), int), eps=[0])


def test_figure_names_every_attractor(xv_plane):
    from stickslip import plots
    ax = plots.plot_basins(xv_plane)
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert [t.split("  (")[0] for t in texts] == [a["name"] for a in catalogue_of(xv_plane)]
    colours = {tuple(h.get_facecolor()) for h in ax.get_legend().legend_handles}
    assert len(colours) == len(texts)


def test_cli(tmp_path):
    import xarray as xr

    from stickslip.face.cli import main
    out = tmp_path / "b.nc"
    assert main(["basins", "--M", "1", "--N", "3", "--eta", "2.46", "--grid", "x0=-6:6:8",
                 "--grid", "t0=0:7:6", "--n", "100", "--transient", "50", "-o", str(out)]) == 0
    with xr.open_dataset(out, engine="scipy") as ds:
        assert ds["attractor"].dims == ("x0", "t0") and ds.attrs["v0"] == STUCK
    assert (tmp_path / "b.png").stat().st_size > 0
    for bad in (["--grid", "x0=-6:6:8"], ["--grid", "x0=-6:6:8", "--grid", "xv=0:1:3"]):
        with pytest.raises(SystemExit) as e:
            main(["basins", *bad, "-o", str(out)])
        assert e.value.code == 2


def test_cli_store(tmp_path, capsys):
    """--store: the labels stream to a new Zarr store (basins(store=)), and the NetCDF and
    the figure are made from it: the labels and catalogue of a run in memory.  An existing
    store made with other settings is refused before any work (exit 2, nothing written)."""
    import xarray as xr

    from stickslip.face.cli import main
    args = ["basins", "--M", "1", "--N", "3", "--eta", "2.46", "--grid", "x0=-6:6:8",
            "--grid", "t0=0:7:6", "--n", "100", "--transient", "50"]
    store = tmp_path / "s.zarr"
    assert main([*args, "-o", str(tmp_path / "s.nc"), "--store", str(store)]) == 0
    mem = basins(OSC, x0=np.linspace(-6, 6, 8), t0=np.linspace(0, 7, 6), n=100, transient=50)
    with xr.open_zarr(store) as disk, xr.open_dataset(tmp_path / "s.nc", engine="scipy") as nc:
        for v in ("attractor", "convergence"):
            np.testing.assert_array_equal(disk[v].values, mem[v].values)
            np.testing.assert_array_equal(nc[v].values, mem[v].values)
        assert catalogue_of(disk) == catalogue_of(nc) == catalogue_of(mem)
    assert (tmp_path / "s.png").stat().st_size > 0
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        main([*args, "--n", "101", "-o", str(tmp_path / "t.nc"), "--store", str(store)])
    assert e.value.code == 2 and "other parameters" in capsys.readouterr().err
    assert not (tmp_path / "t.nc").exists()


def test_fractality_strip_by_strip(monkeypatch):
    """Read in strips of a few rows (a grid on disk), the measures are those of the whole."""
    lab = np.random.default_rng(2).integers(0, 3, (83, 47))
    lab[:, :20] = 0                                    # a smooth part and a mixed one
    whole = F.fractality(lab)
    monkeypatch.setattr(F, "STRIP_CELLS", 47 * 7)      # 7 rows a strip (5 for the boxes)
    part = F.fractality(lab)
    assert part.basin_entropy == pytest.approx(whole.basin_entropy, rel=1e-13)
    assert part.boundary_entropy == pytest.approx(whole.boundary_entropy, rel=1e-13)
    np.testing.assert_array_equal(part.uncertain_fraction, whole.uncertain_fraction)
    assert (part.n_boxes, part.n_boundary_boxes) == (whole.n_boxes, whole.n_boundary_boxes)


def test_store_on_disk_equals_in_memory(tmp_path, monkeypatch):
    """Labels streamed to a Zarr store in batches that end inside rows (small batches and
    strips) are those of the in-memory run, attributes and fractality included; an existing
    store is refused."""
    import stickslip.analysis.attractors as A
    from stickslip.analysis import basins as B
    kw = dict(x0=np.linspace(-7, 7, 23), v0=np.linspace(-6, 8, 21), t0=0.0, n=80,
              transient=40)
    mem = basins(OSC, **kw)
    monkeypatch.setattr(A.tails, "BATCH_BYTES", 2 * 40 * 120 * 17)   # 17 starts a batch
    monkeypatch.setattr(B._Store, "STRIP_CELLS", 21 * 3)          # 3 rows a chunk
    disk = basins(OSC, **kw, store=tmp_path / "b.zarr")
    for v in ("attractor", "convergence"):
        np.testing.assert_array_equal(disk[v].values, mem[v].values)
        assert disk[v].dims == mem[v].dims and disk[v].attrs["long_name"]
    assert disk["attractor"].attrs["flag_meanings"] == mem["attractor"].attrs["flag_meanings"]
    for k in ("basin_entropy", "boundary_basin_entropy", "uncertainty_exponent", "t0",
              "n_attractors", "source"):
        np.testing.assert_equal(disk.attrs[k], mem.attrs[k], err_msg=k)
    assert np.isfinite(mem.attrs["uncertainty_exponent"])
    assert catalogue_of(disk) == catalogue_of(mem)
    # the same call on the finished store resumes it (nothing left to do); other settings
    # are refused (issue 19: resumable stores)
    np.testing.assert_array_equal(basins(OSC, **kw, store=tmp_path / "b.zarr")["attractor"],
                                  mem["attractor"])
    with pytest.raises(ValueError, match="other parameters"):
        basins(OSC, **{**kw, "n": 81}, store=tmp_path / "b.zarr")
