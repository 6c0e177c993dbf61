"""attractors(): the catalogue against an independent scan of the map's fixed points, closure
of every cycle, stable labels, the identification rules and bad input."""

import math

import numpy as np
import pytest

import stickslip as ss
from stickslip.analysis import attractors as A
from stickslip.analysis.attractors import attractors, random_starts


def _stable_fixed_points(osc, m=1500):
    """Stable fixed points (phi, direction, H') of H by a phase scan, written here from eq. 19:
    a breakaway at phase phi in direction d sits at x = -lam x_v - d x_fs + F(tau) (stuck,
    needed friction G = -lam x_v - x + F reaching d x_fs with dG/dtau = -x_v + F' of sign d);
    one map step from each such state gives H(phi); sign changes of H(phi) - phi with
    |H'| < 1 are the stable fixed points."""
    amps, mults, phs = osc.harmonics()
    phi = (np.arange(m) + 0.5) * 2 * np.pi / m
    tau = phi / osc.omega
    dF = sum(-a * k * osc.omega * np.sin(k * osc.omega * tau + p)
             for a, k, p in zip(amps, mults, phs))
    out = []
    for d in (-1, 1):
        x = -osc.lam * osc.xv - d * osc.xfs + osc.forcing(tau)
        H, D = np.full(m, np.nan), np.zeros(m)
        for j in np.nonzero(d * (-osc.xv + dF) > 0)[0]:
            o = ss.stick_slip_map(osc, n=1, transient=0, x0=x[j], v0=None, t0=tau[j])
            if len(o.phi):
                H[j], D[j] = o.phi[0], o.direction[0]
        s = (H - phi + np.pi) % (2 * np.pi) - np.pi
        for j in range(m - 1):
            a, b = s[j], s[j + 1]
            if (np.isfinite(a) and np.isfinite(b) and D[j] == d == D[j + 1] and a * b <= 0
                    and abs(a - b) < 0.5):
                slope = (b - a) / (phi[j + 1] - phi[j]) + 1
                if abs(slope) < 1:
                    out.append((phi[j] + (phi[j + 1] - phi[j]) * a / (a - b), d, slope))
    return out


@pytest.fixture(scope="module")
def cat246():
    return attractors(ss.Oscillator(eta=2.46, M=1, N=3), starts=64)


@pytest.mark.parametrize("eta, expected", [(2.46, 2), (2.40, 1)])
def test_known_multistability(eta, expected, cat246):
    """Fig. 3(b): two period-1 attractors coexist at eta = 2.46, one is left at 2.40; each
    is a stable fixed point of H found by the independent scan (phase, direction, H')."""
    osc = ss.Oscillator(eta=eta, M=1, N=3)
    cat = cat246 if eta == 2.46 else attractors(osc, starts=64)
    p1 = [a for a in cat if a.kind == "periodic" and a.period == 1]
    assert len(p1) == expected
    scan = _stable_fixed_points(osc)
    assert len(scan) == expected
    step = 2 * np.pi / 1500
    for a, (phi, d, slope) in zip(sorted(p1, key=lambda a: a.orbit[0]), sorted(scan)):
        assert abs(a.orbit[0] - phi) < step and a.direction[0] == d
        assert math.exp(a.exponent) == pytest.approx(abs(slope), abs=0.02)
        assert a.forcing_periods == 1
    assert sum(a.share for a in cat) + cat.unresolved == pytest.approx(1.0)


def test_every_cycle_closes(cat246):
    """From its first breakaway (stuck at x[0], tau = phi/omega) the exact map returns to the
    same phase after p breakaways, through the catalogue's phases and directions; the
    signature's slips are those directions and it ends stuck."""
    for cat in (cat246, attractors(ss.Oscillator(eta=1.0, M=1, N=3), starts=16)):
        osc = ss.Oscillator(**cat.settings["oscillator"])
        periodic = [a for a in cat if a.kind == "periodic"]
        assert periodic
        for a in periodic:
            p = a.period
            o = ss.stick_slip_map(osc, n=p, transient=0, x0=a.x[0], v0=None,
                                  t0=a.orbit[0] / osc.omega)
            assert o.stop_reason is None
            d = np.abs((np.roll(o.phi, 1) - a.orbit + np.pi) % (2 * np.pi) - np.pi)
            assert d.max() < 1e-10
            np.testing.assert_array_equal(np.roll(o.direction, 1), a.direction)
            sig = a.signature
            after_stick = [sig[0]] + [sig[i] for i in range(1, len(sig)) if sig[i - 1] == "stick"]
            assert after_stick == [{1: "slip+", -1: "slip-"}[int(d)] for d in a.direction]
            assert sig.count("stick") == p and sig[-1] == "stick"
            assert a.exponent < 0


def test_labels_do_not_depend_on_the_order_of_starts():
    osc = ss.Oscillator(eta=2.46, M=1, N=3)
    pts = random_starts(osc, 40, seed=3)
    cat = attractors(osc, starts=pts, n=300, transient=300)
    perm = np.random.default_rng(7).permutation(len(pts))
    again = attractors(osc, starts=pts[perm], n=300, transient=300)
    np.testing.assert_array_equal(again.labels, cat.labels[perm])
    np.testing.assert_array_equal(again.convergence, cat.convergence[perm])
    assert [a.name for a in again] == [a.name for a in cat]
    for a, b in zip(cat, again):
        np.testing.assert_array_equal(a.orbit, b.orbit)
    # a subset that starts with the other attractor's starts still names them the same
    rev = attractors(osc, starts=pts[np.argsort(cat.labels)[::-1]], n=300, transient=300)
    assert [a.name for a in rev] == [a.name for a in cat]


def test_slip_only_attractor():
    """Started on the steady slip response x = xfk + u0 beta cos(...) below belt speed, the
    mass never sticks (no switching event in a long exact simulation either)."""
    osc = ss.Oscillator(eta=2.46, M=1, N=3, lam=0.1)
    traj = ss.simulate(osc, 2000.0, x0=osc.xfk, v0=0.0)
    assert len(traj.events) == 0
    cat = attractors(osc, starts=[[osc.xfk, 0.0, 0.0], [osc.xfk + 0.1, 0.05, 12.5]], n=50,
                     transient=10)
    assert len(cat) == 1 and cat[0].kind == "permanent slip"
    assert cat[0].signature == ("slip-",) and cat[0].share == 1.0


def test_stick_only_attractor():
    """On a still belt (x_v = 0) a stuck mass with |x| + 2 u0 < x_fs never breaks away."""
    osc = ss.Oscillator(xv=0.0)
    assert len(ss.simulate(osc, 2000.0, x0=1.0).events) == 0
    cat = attractors(osc, starts=[[0.0, 0.0, 0.0], [1.0, 0.0, 3.0]], n=10, transient=10)
    assert [a.kind for a in cat] == ["permanent stick"] and cat[0].signature == ("stick",)
    np.testing.assert_array_equal(cat.labels, [0, 0])


def test_chaotic_attractor_is_one_entry(paper_osc):
    """Fig. 4 (M=3, N=5, eta=2.304): the chaotic tails of different starts share one entry,
    with the paper's positive exponent (0.051)."""
    cat = attractors(paper_osc, starts=8, n=2000, transient=500)
    chaotic = [a for a in cat if a.kind == "chaotic"]
    assert len(chaotic) == 1
    assert 0.03 < chaotic[0].exponent < 0.08
    assert chaotic[0].share >= 0.5


def test_identification_rules():
    ref = np.array([0.1, 2.0, 6.28])
    dirs = np.array([-1, 1, -1], np.int8)
    shifted = np.roll(ref, 1)[None] + 3e-6
    assert A.cycle_distance(shifted, np.roll(dirs, 1)[None], ref, dirs)[0] == \
        pytest.approx(3e-6, rel=1e-6)
    # the same phases with another direction are another cycle
    assert np.isinf(A.cycle_distance(ref[None], -dirs[None], ref, dirs)[0])
    # across 0 = 2 pi
    assert A.cycle_distance(np.array([[0.1, 2.0, 1e-3]]), dirs[None], ref, dirs)[0] == \
        pytest.approx(2 * np.pi - 6.28 + 1e-3, rel=1e-9)
    rng = np.random.default_rng(0)
    a = rng.uniform(0, 1, 500)
    same = A.overlap(A.cells(a, np.ones(500)), A.cells(rng.uniform(0, 1, 500),
                                                       np.ones(500))[0])
    apart = A.overlap(A.cells(a, np.ones(500)), A.cells(a + 3, np.ones(500))[0])
    other_dir = A.overlap(A.cells(a, np.ones(500)), A.cells(a, -np.ones(500))[0])
    assert same[0] > 0.9 and apart[0] == 0 and other_dir[0] == 0


def _synthetic_tails(phi, kind):
    """_Tails of given tails (rows of phi), slip -, as the runner makes them."""
    g, L = phi.shape
    return A._Tails(t=np.cumsum(np.ones((g, L)), axis=1), phi=phi, x=np.zeros((g, L)),
                    direction=-np.ones((g, L)), derivative=np.full((g, L), 1.1),
                    period=np.zeros(g, int), exponent=np.full(g, 0.1),
                    kind=np.array([kind] * g), mode=np.zeros(g, np.int8),
                    count=np.full(g, L), n=L)


def test_nonperiodic_rule_separates_and_joins():
    """Tails sampling two disjoint arcs make two attractors; sparse samples (100 points on
    2048 cells) of one arc still make one, through the growing union of cells."""
    rng = np.random.default_rng(5)
    arcs = np.where(np.arange(40)[:, None] % 2 == 0, 0.5, 3.5) + rng.uniform(0, 1.5, (40, 100))
    col = A._Collector(ss.Oscillator())
    labels, conv = col.assign(_synthetic_tails(arcs, "chaotic"), np.zeros((40, 3)))
    np.testing.assert_array_equal(labels, np.arange(40) % 2)
    assert (conv == 0).all()
    atts, _, _ = col.finish(40)
    assert [a.kind for a in atts] == ["chaotic", "chaotic"] and atts[0].share == 0.5
    # quasi-periodic tails on the same arc are another attractor (another kind)
    labels, _ = col.assign(_synthetic_tails(arcs[:2], "quasi-periodic"), np.zeros((2, 3)))
    assert labels.tolist() == [2, 3]


def test_short_chaotic_tails_are_one_attractor(paper_osc):
    cat = attractors(paper_osc, starts=60, n=300, transient=300)
    assert sum(a.kind == "chaotic" for a in cat) == 1


def test_catalogue_json_round_trip(cat246):
    import json
    d = json.loads(cat246.to_json())
    assert [x["name"] for x in d["attractors"]] == [a.name for a in cat246]
    assert d["settings"]["match_tol"] == A.MATCH_TOL
    assert "period-1" in repr(cat246)


@pytest.mark.parametrize("kw, name", [
    (dict(starts=0), "starts"), (dict(starts=-3), "starts"),
    (dict(starts=np.empty((0, 3))), "starts"), (dict(starts=[[0.0, np.nan, 0.0]]), "starts"),
    (dict(starts=[[0.0, 1.0]]), "starts"), (dict(n=2), "n"), (dict(transient=-1), "transient"),
    (dict(max_period=0), "max_period"), (dict(n=10**6, transient=1), "transient"),
])
def test_bad_input(kw, name):
    with pytest.raises(ValueError, match=name):
        attractors(ss.Oscillator(), **kw)


def test_periodic_attractors_are_stable_orbits_find_orbit_confirms(cat246):
    """Issue 13: each periodic attractor is a stable orbit of issue 12's Newton solver,
    started from the attractor's first phase: same cycle (to 1e-9), multiplier = prod H'
    = +-exp(p A)."""
    from stickslip.analysis.orbits import find_orbit
    for cat in (cat246, attractors(ss.Oscillator(eta=1.0, M=1, N=3), starts=16)):
        osc = ss.Oscillator(**cat.settings["oscillator"])
        for a in (a for a in cat if a.kind == "periodic"):
            orb = find_orbit(osc, phi=a.orbit[0], period=a.period, direction=int(a.direction[0]))
            assert orb.stable and orb.period == a.period
            d = np.abs((orb.phi[:, None] - a.orbit[None, :] + np.pi) % (2 * np.pi) - np.pi)
            assert d.min(axis=1).max() < 1e-9
            np.testing.assert_array_equal(np.sort(orb.direction), np.sort(a.direction))
            assert abs(orb.multiplier) == pytest.approx(math.exp(a.period * a.exponent), rel=1e-6)
            assert orb.forcing_periods == a.forcing_periods


def test_cli(tmp_path):
    import xarray as xr

    from stickslip.face.cli import main
    out = tmp_path / "a.nc"
    assert main(["attractors", "--M", "1", "--N", "3", "--eta", "2.46", "--starts", "8",
                 "--n", "100", "--transient", "100", "-o", str(out)]) == 0
    with xr.open_dataset(out, engine="scipy") as ds:
        assert ds.sizes["start"] == 9 and ds.attrs["n_attractors"] == 2
        assert all(v.attrs["long_name"] and "units" in v.attrs for v in ds.variables.values())
    assert (tmp_path / "a.png").stat().st_size > 0
    with pytest.raises(SystemExit) as e:
        main(["attractors", "--starts", "0", "-o", str(out)])
    assert e.value.code == 2


# -- multistability over a parameter plane: sweep(starts=k) ------------------------------------
SWEEP_GRID = {"eta": [2.40, 2.46], "u0": [0.25, 0.3]}
SWEEP_KW = dict(n=300, transient=300, progress=False)


@pytest.fixture(scope="module")
def multi(tmp_path_factory):
    from stickslip.sweeps import sweep
    d = tmp_path_factory.mktemp("multi")
    osc = ss.Oscillator(M=1, N=3)
    with_starts = sweep(osc, SWEEP_GRID, store=str(d / "k.zarr"), starts=24, chunks=(1, 2),
                        **SWEEP_KW)
    without = sweep(osc, SWEEP_GRID, store=str(d / "0.zarr"), **SWEEP_KW)
    return osc, with_starts, without


def _bits(da):
    v = np.asarray(da.values)
    return v.astype(str) if v.dtype.kind in "OU" else v.view(np.uint8)


def test_sweep_starts_counts_attractors(multi):
    """n_attractors and largest_basin at each point are those attractors() finds from the
    same 24 starts; Fig. 3(b): one attractor at eta = 2.40, two at 2.46 (u0 = 0.25); the
    other variables are bit for bit those of the sweep without starts."""
    osc, ds, ref = multi
    for eta in SWEEP_GRID["eta"]:
        for u0 in SWEEP_GRID["u0"]:
            point = osc.replace(eta=eta, u0=u0)
            cat = attractors(point, starts=random_starts(point, 24, 0), **SWEEP_KW)
            here = ds.sel(eta=eta, u0=u0)
            assert int(here.n_attractors) == len(cat)
            assert float(here.largest_basin) == pytest.approx(max(a.share for a in cat))
    assert ds.n_attractors.sel(eta=2.40, u0=0.25) == 1
    assert ds.n_attractors.sel(eta=2.46, u0=0.25) == 2
    for v in ("lyapunov", "lyapunov_error", "period", "motion", "last_x"):
        np.testing.assert_array_equal(_bits(ds[v]), _bits(ref[v]))
    assert ds.attrs["starts"] == 24 and "starts" not in ref.attrs
    assert ds.n_attractors.attrs["long_name"] and ds.largest_basin.attrs["units"] == "1"


def test_sweep_starts_counts_a_quasi_periodic_attractor_once(tmp_path):
    """Small forcing (eta = 2.3025, u0 = 0.065): one quasi-periodic attractor, reached by
    all 8 starts; the sweep counts it as attractors() does on the same starts and n (tails
    of n points: on n/2 of them the starts fall apart into several attractors)."""
    from stickslip.sweeps import sweep
    point = ss.Oscillator(M=1, N=3, eta=2.3025, u0=0.065)
    cat = attractors(point, starts=random_starts(point, 8, 0), **SWEEP_KW)
    assert [a.kind for a in cat] == ["quasi-periodic"] and cat[0].share == 1
    ds = sweep(point, {"u0": [0.065]}, store=str(tmp_path / "q.zarr"), starts=8, **SWEEP_KW)
    assert str(ds.motion.values[0]) == "quasi-periodic"
    assert int(ds.n_attractors[0]) == 1 and float(ds.largest_basin[0]) == 1.0


def test_sweep_starts_bit_identical_across_chunks_dask_and_resume(multi, tmp_path):
    import distributed
    import zarr
    from stickslip.sweeps import open_sweep, sweep
    osc, ref, _ = multi
    store = str(tmp_path / "c.zarr")
    one = sweep(osc, SWEEP_GRID, store=store, starts=24, chunks=1, **SWEEP_KW)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        dask = sweep(osc, SWEEP_GRID, store=str(tmp_path / "d.zarr"), starts=24,
                     chunks=(2, 1), client=client, **SWEEP_KW)
    # a chunk lost (its done mark and data gone, as after a kill): the same call redoes it
    group = zarr.open_group(store, mode="r+")
    group["_progress/done"][1, 0] = 0
    group["n_attractors"][1, 0] = -1
    group["largest_basin"][1, 0] = np.nan
    again = sweep(osc, SWEEP_GRID, store=store, starts=24, **SWEEP_KW)
    assert open_sweep(store).attrs["chunks_done"] == 4
    for ds in (one, dask, again):
        for v in ("n_attractors", "largest_basin", "lyapunov", "period"):
            np.testing.assert_array_equal(_bits(ds[v]), _bits(ref[v]))
    with pytest.raises(ValueError, match="starts"):   # another k: another store's numbers
        sweep(osc, SWEEP_GRID, store=store, starts=8, **SWEEP_KW)


# a grid slow enough to be killed in the middle: 8 chunks of 2 points x (1 + 4 starts)
SLOW_STARTS = dict(grid={"eta": [float(e) for e in np.linspace(2.40, 2.50, 8)],
                         "u0": [0.25, 0.3]},
                   n=2000, transient=500, chunks=(1, 2), starts=4, seed=3, progress=False)


def test_sweep_starts_resumes_after_sigkill_bit_identical(tmp_path):
    """A sweep with starts=k in another process, killed with SIGKILL once a chunk is marked
    done: the same call again keeps the finished chunks (their objects not rewritten) and
    completes the store bit for bit as an uninterrupted run, n_attractors and largest_basin
    included."""
    import sys

    from _sweep_helpers import chunk_files, kill_midway, same   # tests/ is on sys.path
    from stickslip.sweeps import VARIABLES, sweep
    from stickslip.sweeps.plan import MULTISTART
    osc, store, variables = ss.Oscillator(M=1, N=3), tmp_path / "k.zarr", VARIABLES + MULTISTART
    call = ("import stickslip as ss; from stickslip.sweeps import sweep; "
            f"sweep(ss.Oscillator(M=1, N=3), store={str(store)!r}, **{SLOW_STARTS!r})")
    kept = kill_midway([sys.executable, "-c", call], store, 8, variables)
    again = sweep(osc, store=str(store), **SLOW_STARTS)
    after = chunk_files(store, variables)
    assert all(after[k] == t for k, t in kept.items())       # finished chunks not redone
    ref = sweep(osc, store=str(tmp_path / "ref.zarr"), **SLOW_STARTS)
    assert {1, 2} <= set(np.unique(ref.n_attractors.values))   # Fig. 3(b)'s interval inside
    assert again.attrs["chunks_done"] == 8
    same(again, ref)


def test_sweep_fixed_starts_and_bad_starts(tmp_path):
    from stickslip.sweeps import sweep
    osc = ss.Oscillator(M=1, N=3)
    pts = random_starts(osc.replace(eta=2.46), 12, 1)
    ds = sweep(osc, {"eta": [2.46], "u0": [0.25]}, store=str(tmp_path / "f.zarr"),
               starts=pts, **SWEEP_KW)
    cat = attractors(osc.replace(eta=2.46), starts=pts, **SWEEP_KW)
    assert int(ds.n_attractors[0, 0]) == len(cat)
    for bad in (0, -2, [[0.0, np.nan, 0.0]], np.empty((0, 3))):
        with pytest.raises(ValueError, match="starts"):
            sweep(osc, {"eta": [2.46]}, store=str(tmp_path / "x.zarr"), starts=bad,
                  **SWEEP_KW)


def test_cli_sweep_starts_and_plot_map(multi, tmp_path):
    from stickslip.face.cli import main
    store = tmp_path / "m.zarr"
    assert main(["sweep", "--M", "1", "--N", "3", "--grid", "eta=2.40,2.46", "--grid",
                 "u0=0.25,0.3", "--n", "300", "--transient", "300", "--starts", "24",
                 "--out", str(store), "--no-progress"]) == 0
    from stickslip.sweeps import open_sweep
    np.testing.assert_array_equal(open_sweep(store).n_attractors.values,
                                  multi[1].n_attractors.values)
    assert main(["plot-map", str(store), "--var", "n_attractors", "--var", "largest_basin",
                 "--out", str(tmp_path / "m.png")]) == 0
    with pytest.raises(ValueError, match="starts=k"):     # a store made without starts
        from stickslip.plots.maps import plot_map
        plot_map(multi[2], "n_attractors")


# -- issue 20: the public attractor mapper and one signature for every orbit ----------------
def test_mapper_labels_grow_and_renumber_to_attractors():
    """stickslip.AttractorMapper: its labels, in the order found, renumbered by finish(), are
    those of attractors() on the same starts (in canonical order); a label, once given,
    stays: the same start mapped again gets it, and the catalogue does not change."""
    osc = ss.Oscillator(eta=2.46, M=1, N=3)
    pts = random_starts(osc, 24, seed=1)
    pts = pts[A.canonical_order(pts)]
    mapper = ss.AttractorMapper(osc, n=300, transient=300)
    labels, conv = mapper.map(pts)
    cat = attractors(osc, starts=pts, n=300, transient=300)
    found, new = mapper.finish()
    np.testing.assert_array_equal(new[labels], cat.labels)
    np.testing.assert_array_equal(conv, cat.convergence)
    assert [a.name for a in found] == [a.name for a in cat] and len(mapper) == len(cat) >= 2
    # the first label is that of the first start; mapping it again gives the same label
    assert labels[0] == 0 and mapper(pts[0]) == 0 and len(mapper) == len(cat)
    atts = mapper.extract_attractors()
    assert sorted(atts) == list(range(len(cat)))
    assert {a.name for a in atts.values()} == {a.name for a in cat}
    assert mapper.mapped == 25
    with pytest.raises(ValueError, match="n must be"):
        ss.AttractorMapper(osc, n=2)


def test_attractor_signature_names_reversals_as_its_periodic_orbit_does():
    """At eta = 1.5, u0 = 2 the period-1 attractor's slip turns at belt speed without a stick:
    its signature names the reversal, exactly as the periodic orbit of H through it does
    (before: an exact simulation's modes, ('slip-', 'slip+', 'stick'))."""
    osc = ss.Oscillator(eta=1.5, u0=2.0)
    a = attractors(osc, starts=8, n=200, transient=300)[0]
    assert a.kind == "periodic" and a.period == 1
    orb = ss.find_orbit(osc, phi=a.orbit[0], period=1, direction=int(a.direction[0]))
    assert a.signature == orb.signature == ("slip-", "reversal", "slip+", "stick")
    # drawn at its breakaways: the axes say so (a reversal axis is a slip-only orbit's)
    import matplotlib
    matplotlib.use("Agg")
    from stickslip import plots
    ax = plots.plot_attractors(attractors(osc, starts=2, n=200, transient=300))
    assert ax.get_xlabel().startswith("breakaway phase")


def test_one_fixed_point_approached_slowly_is_one_attractor():
    """eta = 1, M = N = 1, u0 = 1: one stable period-1 orbit (multiplier -0.981, find_orbit);
    on tails of 200 breakaways after 500 most starts still alternate around it by ~1e-6, and
    the catalogue listed it twice, as 'period-1 phi=2.209' and 'period-2 phi=2.209' (the same
    point; find_orbit(period=2) refuses there, minimal period 1).  Every periodic attractor
    must be an orbit of its minimal period: no two with one cycle."""
    osc = ss.Oscillator(eta=1.0, M=1, N=1, u0=1.0)
    fixed = ss.find_orbit(osc, period=1)
    cat = attractors(osc, starts=16, n=200, transient=500)
    periodic = [a for a in cat if a.kind == "periodic"]
    assert [a.period for a in periodic] == [1]
    assert abs(periodic[0].orbit[0] - fixed.phi[0]) < 1e-5


def test_a_reversing_slip_attractor_has_the_orbits_reversals_and_multiplier():
    """Stribeck friction, u0 = 3: the mass slips for ever, turning at belt speed twice a
    forcing period.  Its Floquet multipliers, from the stroboscopic map at phases where no
    event sits (each checked here by central differences of simulate's exact flow) are
    -0.774 and -0.729.  The catalogue solved the orbit again on a section placed at a
    reversal, and reported three reversals (one twice, at the same phase) and the exponent
    -0.278 instead of ln 0.774 = -0.256."""
    from stickslip.analysis.orbits import find_strobe_orbit
    from stickslip.friction import Stribeck
    osc = ss.Oscillator(eta=2.0, M=1, N=1, u0=3.0, lam=0.1,
                        friction=Stribeck(static=1.0, kinetic=0.5, vs=0.5))
    ref = find_strobe_orbit(osc, x=0.0, v=0.0, phase=0.0)
    t0, h = 0.0, 1e-6

    def flow(x, v):
        return np.array(ss.simulate(osc, t0 + osc.period, x0=x, v0=v, t0=t0).final[1:3])
    J = np.column_stack([(flow(ref.x + h, ref.v) - flow(ref.x - h, ref.v)) / (2 * h),
                         (flow(ref.x, ref.v + h) - flow(ref.x, ref.v - h)) / (2 * h)])
    fd = np.sort(np.abs(np.linalg.eigvals(J)))
    assert np.allclose(np.sort(np.abs(ref.multipliers)), fd, atol=1e-6)
    cat = attractors(osc, starts=8)
    assert len(cat) == 1 and cat[0].kind == "permanent slip"
    a = cat[0]
    assert a.exponent == pytest.approx(math.log(fd[-1]), abs=1e-6)
    assert len(a.orbit) == len(ref.reversal_x) == 2
    assert a.signature.count("reversal") == 2
