"""reproduce's periodic-orbit studies (issue 12) and plot-map --curves, against independent
checks: brute-force scans of R = wrap(H^p(phi) - phi) through the core engine alone
(``test_orbits.brute_roots``), multipliers by finite differences of H^p through map_batch,
and the report's numbers against its data files."""

import numpy as np
import pytest
import xarray as xr
from test_orbits import brute_residual, brute_roots
from test_orbits_continuation import sign_changes

from stickslip import Oscillator, continuation, find_orbit, sweep
from stickslip.analysis.orbits.paper import FEIGENBAUM, Cascade
from stickslip.face.cli import main
from stickslip.face.reproduce import reproduce
from stickslip.face.reproduce.orbits import doubling_of
from stickslip.plots import new_axes
from stickslip.plots.orbits import cascade_zoom, curve_pieces, draw_cascade, draw_curves

STUDIES = ("3b_loop", "6_cascade", "curves", "proofs")
LOOP = Oscillator(M=1, N=3, eta=2.45)


@pytest.fixture(scope="module")
def run(quick_reproduction):
    """`stickslip reproduce --quick` (conftest: one run for the session, test_reproduce's
    too), which runs every study of STUDIES: (folder, Reproduction, report)."""
    out, rep = quick_reproduction
    return out, rep, (out / "report.md").read_text()


def fd_multiplier(osc, phi, d, p, h=1e-6):
    """m = 1 + R'(phi), R by map_batch (the engine alone), central differences."""
    r = brute_residual(osc, np.array([phi - h, phi + h]), d, p)
    return 1.0 + (r[1] - r[0]) / (2 * h)


def test_files_pictures_and_cf(run):
    out, rep, _ = run
    for stem in ("fig3b_loop", "fig6_cascade", "figcurves"):
        assert 5_000 < (out / f"{stem}.png").stat().st_size < 400_000
    for name in ("fig3b_loop", "fig6_cascade", "figcurves", "figcurves_map"):
        ds = xr.load_dataset(out / f"{name}.nc", engine="scipy")
        assert ds.attrs["title"].startswith("stickslip reproduce")
        for v in ds.variables:
            assert {"long_name", "units"} <= set(ds[v].attrs), (name, v)
    assert set(STUDIES) <= set(rep.seconds)


def _ball(b):
    """A JSON ball {"mid", "rad"} as exact Fractions (lo, hi)."""
    from fractions import Fraction
    mid, rad = Fraction(b["mid"]), Fraction(b["rad"])
    return mid - rad, mid + rad


def test_proofs_section_holds_the_run_s_claims(run):
    """The proofs section (issue 24): Fig. 3(b)'s two folds and three orbits (two proven
    stable) and Fig. 6's first two doublings proven, each enclosure holding the float value
    the run's own data files give (fig3b_loop.nc, fig6_cascade.nc); the chaos claim is
    there with its status; the report's midpoint +- radius contains proofs.json's exact
    ball; the proofs reuse the run's studies (not computed twice)."""
    import json
    from fractions import Fraction
    out, rep, text = run
    doc = json.loads((out / "proofs.json").read_text())
    claims = doc["claims"]
    kinds = [c["proof"]["type"] for c in claims]
    assert kinds == ["SpecialProof"] * 2 + ["OrbitProof"] * 3 + ["SpecialProof"] * 2 + \
        ["ChaosProof"]
    assert all(c["proof"]["ok"] for c in claims[:7]), [c["proof"]["reason"] for c in claims]
    loop = xr.load_dataset(out / "fig3b_loop.nc", engine="scipy")
    folds = np.sort(loop.special_value.values[loop.special_kind.values.astype(str) == "fold"])
    casc = xr.load_dataset(out / "fig6_cascade.nc", engine="scipy")
    floats = [*folds, *casc.doubling_eta.values[:2]]
    for c, value in zip(claims[:2] + claims[5:7], floats):
        lo, hi = _ball(c["proof"]["value"])
        assert lo <= Fraction(float(value)) <= hi and hi - lo < 1e-8, (c["claim"], value)
    for c, phi in zip(claims[2:5], loop.orbit_phi.values):
        # the ball is far narrower than the float orbit's error (its Newton tolerance)
        lo, hi = _ball(c["proof"]["phi"][0])
        assert lo - 1e-10 <= Fraction(float(phi)) <= hi + 1e-10 and hi - lo <= 1e-12
    assert [c["proof"]["stable"] for c in claims[2:5]] == list(loop.orbit_stable.values == 1)
    n_ok = sum(c["proof"]["ok"] for c in claims)
    assert "## Proofs (ball arithmetic)" in text and f"{n_ok} of 8 claims proven" in text
    rows = [ln for ln in text.splitlines() if ln.startswith("| Fig. ")
            and ("| proven |" in ln or "| not proven" in ln)]
    assert len(rows) == 8
    for c, row in zip(claims, rows):
        assert row.startswith(f"| {c['claim']} | ")
        status = "| proven |" if c["proof"]["ok"] else "| not proven: "
        assert status in row
    # the row's "mid ± rad" is an interval containing the exact ball
    for c, row in zip(claims[:2], rows):
        shown = row.split("eta = ")[-1].split(" |")[0]
        mid, rad = (Fraction(v) for v in shown.split(" ± "))
        lo, hi = _ball(c["proof"]["value"])
        assert mid - rad <= lo and hi <= mid + rad
    chaos = claims[7]["proof"]
    assert chaos["ok"] == (chaos["entropy"] is not None)
    if not chaos["ok"]:
        assert "not proven: " + chaos["reason"].split(":")[0] in text
    # the proofs are of the run's own studies
    assert rep.orbits["proofs"][0][0][1].point is rep.orbits["3b_loop"].ends[0]


def test_proofs_pass_ctrl_c_on(run, tmp_path, monkeypatch):
    """Ctrl-C during the proofs stops the run: it is reported interrupted, the stage
    keeps nothing (no proofs.json, no section)."""
    import stickslip.face.reproduce.orbits as O
    _, rep, _ = run
    monkeypatch.setattr(O, "fig3b_loop", lambda **kw: rep.orbits["3b_loop"])
    monkeypatch.setattr(O, "fig6_cascade", lambda **kw: rep.orbits["6_cascade"])

    def interrupted(*a, **kw):
        raise KeyboardInterrupt
    monkeypatch.setattr(O, "paper_proofs", interrupted)
    got = reproduce(tmp_path, quick=True, only=("proofs",), progress=False)
    text = (tmp_path / "report.md").read_text()
    assert got.interrupted and "proofs" not in got.orbits
    assert not (tmp_path / "proofs.json").exists() and "## Proofs" not in text
    assert "Interrupted" in text


def test_loop_folds_are_where_brute_force_counts_change(run):
    out, rep, text = run
    ds = xr.load_dataset(out / "fig3b_loop.nc", engine="scipy")
    kinds = ds.special_kind.values.astype(str)
    folds = np.sort(ds.special_value.values[kinds == "fold"])
    ends = rep.orbits["3b_loop"].ends
    assert len(folds) == 2 and [e.value for e in ends] == list(folds)
    for eta, end, inside in zip(folds, ends, (+1, -1)):
        # two orbits near the fold's phase on the loop's side, none on the other
        phi = end.orbit.phi[0]
        counts = [sign_changes(LOOP.replace(eta=eta + side * 1e-8), phi, 3e-3, -1, 1)
                  for side in (inside, -inside)]
        assert counts == [2, 0], (eta, counts)
        assert f"{eta:.10f} |" in text and "| fold |" in text
    # the three orbits inside the loop are the brute-force roots there, stable - unstable -
    # stable, and the report shows them
    mid = LOOP.replace(eta=ds.attrs["eta_mid"])
    roots = brute_roots(mid, 1, -1)
    for phi, m in zip(ds.orbit_phi.values, ds.orbit_multiplier.values):
        assert np.min(np.abs(roots - phi)) < 1e-9
        assert fd_multiplier(mid, phi, -1, 1) == pytest.approx(m, abs=1e-5)
        assert f"{phi:.10f}" in text
    assert list(ds.orbit_stable.values) == [1, 0, 1]
    assert "hysteresis loop" in text and "smooth folds" in text


def test_cascade_doublings_by_finite_differences(run):
    out, rep, text = run
    ds = xr.load_dataset(out / "fig6_cascade.nc", engine="scipy")
    eta = ds.doubling_eta.values
    assert list(ds.doubling_period.values) == [5 * 2 ** k for k in range(len(eta))]
    assert len(eta) == 5 and np.all(np.diff(eta) > 0)
    assert np.all(np.abs(ds.doubling_multiplier.values + 1) < 1e-8)
    assert np.all(ds.doubling_error.values <= 1e-10)
    # m crosses -1 at the first two doublings: finite differences of H^p on either side
    casc = rep.orbits["6_cascade"]
    for b, e in list(zip(casc.branches, eta))[:2]:
        orb = doubling_of(b).orbit
        d, p = int(orb.direction[0]), orb.period
        m = {}
        for side in (-1, 1):
            osc = orb.osc.replace(eta=e + side * 1e-6)
            o = find_orbit(osc, phi=orb.phi[0], period=p, direction=d)
            m[side] = fd_multiplier(osc, o.phi[0], d, p, h=1e-7)
        assert (m[-1] + 1) * (m[1] + 1) < 0, (p, m)
    # the ratios are the file's etas', in the report beside Feigenbaum's constant
    gaps = np.diff(eta)
    assert ds.delta.values == pytest.approx(gaps[:-1] / gaps[1:], rel=1e-12)
    for d in ds.delta.values:
        assert f"| {d:.3f} |" in text
    assert f"{FEIGENBAUM:.4f}" in text and f"{eta[0]:.11f}" in text
    far = abs(ds.delta.values[-1] - FEIGENBAUM) / FEIGENBAUM > 0.05
    assert ("they do not" in text) == far
    if far:   # a reason is given only where the data hold one: a branch ending at a switch
        ended = any(e.startswith(("tangent-breakaway", "grazing", "stick-reversal"))
                    for e in ds.doubling_end.values)
        assert ("not smooth" in text) == ended
        assert ("does not explain it" in text) == (not ended)


@pytest.mark.parametrize("levels", [5, 3])
def test_cascade_figure_draws_the_file_s_doublings(run, levels):
    """fig6_cascade is written and in the report; what draw_cascade draws is the file's
    doublings: one vertical line per eta_k, one point per gap eta_(k+1) - eta_k, each
    delta_k written beside its point.  levels=3: the study's cascade cut to its first three
    levels (no second computation)."""
    out, rep, text = run
    png = out / "fig6_cascade.png"
    assert png in rep.files and 5_000 < png.stat().st_size < 400_000
    assert "![fig6_cascade](fig6_cascade.png)" in text and "Drawn in fig6_cascade" in text
    full = rep.orbits["6_cascade"]
    casc = Cascade(full.doublings[:levels], full.deltas[:levels - 2], full.branches[:levels])
    eta = xr.load_dataset(out / "fig6_cascade.nc", engine="scipy").doubling_eta.values[:levels]
    fig = draw_cascade(casc)
    panel, conv = fig.axes

    def lines(ax, gid):
        return [ln for ln in ax.get_lines() if ln.get_gid() == gid]

    assert [ln.get_xdata()[0] for ln in lines(panel, "doubling")] == list(eta)
    (gaps,), (slope,) = lines(conv, "gaps"), lines(conv, "feigenbaum")
    k, y = gaps.get_xydata().T
    assert list(k) == list(range(1, levels)) and y.size == levels - 1
    assert 10.0 ** y == pytest.approx(np.diff(eta), rel=1e-12)
    ys = slope.get_ydata()
    assert ys[0] == y[0] and np.diff(ys) == pytest.approx(-np.log10(FEIGENBAUM), rel=1e-12)
    said = [t.get_text() for t in conv.texts]
    assert len(said) == levels - 2
    assert all(f"= {d:.3f}" in s for d, s in zip(casc.deltas, said))
    # the inset magnifies eta_2 ... eta_K
    (inset,) = panel.child_axes
    assert inset.get_xlim() == pytest.approx(cascade_zoom(casc.doublings))
    lo, hi = inset.get_xlim()
    assert lo < eta[1] and eta[-1] < hi and eta[0] < lo


def test_curves_are_folds_and_doublings_by_brute_force(run):
    out, _, text = run
    ds = xr.load_dataset(out / "figcurves.nc", engine="scipy")
    assert ds.sizes["curve"] >= 3 and set(ds.curve_kind.values) == {"fold",
                                                                     "period-doubling"}
    assert np.all(ds.residual.values <= 1e-12)
    osc = Oscillator(M=3, N=5)
    for k in range(ds.sizes["curve"]):
        sel = np.flatnonzero(ds.curve_index.values == k)
        kind, p = str(ds.curve_kind.values[k]), int(ds.curve_period.values[k])
        d = int(ds.curve_direction.values[k])
        c = 1.0 if kind == "fold" else -1.0
        assert np.all(np.abs(ds.multiplier.values[sel] - c) <= 1e-10)
        assert f"| curve {k + 1} | {kind} | {p} |" in text
        # interior points, away from the curve's ends (where a curve ends at a grazing, a
        # codimension-two point, the orbit count on either side is not the fold's)
        xy = np.stack([ds.eta.values[sel], ds.u0.values[sel]], axis=1)
        inner = sel[np.minimum(np.hypot(*(xy - xy[0]).T), np.hypot(*(xy - xy[-1]).T)) > 1e-3]
        for i in inner[::max(1, len(inner) // 3)][:3]:
            eta, u0, phi = (float(ds[v].values[i]) for v in ("eta", "u0", "phi"))
            if kind == "fold":
                counts = sorted(sign_changes(osc.replace(eta=eta + s * 1e-8, u0=u0), phi,
                                             3e-3, d, p) for s in (1, -1))
                assert counts[1] - counts[0] == 2, (k, eta, u0, counts)
            else:
                at = osc.replace(eta=eta, u0=u0)
                assert fd_multiplier(at, phi, d, p, h=1e-7) == pytest.approx(-1, abs=1e-4)
    # a curve found twice (from two of its points) is kept once
    starts = list(zip(ds.curve_kind.values, ds.curve_period.values))
    for a_k, b_k in ((i, j) for i in range(len(starts)) for j in range(i)):
        if starts[a_k] == starts[b_k]:
            a = ds.eta.values[ds.curve_index.values == a_k]
            b = ds.eta.values[ds.curve_index.values == b_k]
            assert not np.allclose(np.sort(a)[[0, -1]], np.sort(b)[[0, -1]], atol=1e-6)


@pytest.fixture(scope="module")
def fold_curves(tmp_path_factory):
    """`stickslip continue --curve fold` for Fig. 3(b)'s loop, and a small sweep store of
    the same plane."""
    tmp = tmp_path_factory.mktemp("curves")
    assert main(["continue", "--M", "1", "--N", "3", "--eta", "2.45", "--range", "2.3",
                 "2.6", "--curve", "fold", "--parameter2", "u0", "--range2", "0.2", "0.3",
                 "-o", str(tmp / "folds.nc")]) == 0
    sweep(Oscillator(M=1, N=3), {"eta": np.linspace(2.3, 2.6, 8),
                                 "u0": np.linspace(0.2, 0.3, 4)},
          n=50, transient=50, store=tmp / "m.zarr", progress=False)
    return tmp


def test_continue_curve_file_is_the_api_s_curve(fold_curves):
    ds = xr.load_dataset(fold_curves / "folds.nc", engine="scipy")
    assert list(ds.curve_kind.values) == ["fold", "fold"]
    branch = continuation(find_orbit(LOOP, period=1), "eta", (2.3, 2.6))
    lo = min((sp for sp in branch.special if sp.kind == "fold"), key=lambda sp: sp.value)
    api = continuation(lo, ("eta", "u0"), ((2.3, 2.6), (0.2, 0.3)))
    first = ds.curve_index.values == 0
    assert ds.eta.values[first] == pytest.approx(api.eta.values, abs=1e-12)
    assert ds.u0.values[first] == pytest.approx(api.u0.values, abs=1e-12)
    assert (fold_curves / "folds.png").stat().st_size > 5_000


def test_plot_map_draws_the_curves(fold_curves, capsys):
    out = fold_curves / "map.png"
    assert main(["plot-map", str(fold_curves / "m.zarr"), "--var", "period", "--curves",
                 str(fold_curves / "folds.nc"), "--out", str(out)]) == 0
    assert out.stat().st_size > 5_000
    # what is drawn is the file's curves, point for point
    ds = xr.load_dataset(fold_curves / "folds.nc", engine="scipy")
    ax = new_axes()
    draw_curves(ds, ax, "eta", "u0")
    drawn = [line.get_xydata() for line in ax.get_lines()]
    pieces = curve_pieces(ds, "eta", "u0")
    assert len(drawn) == len(pieces) == 2
    for xy, (kind, period, x, y) in zip(drawn, pieces):
        assert kind == "fold" and period == 1
        assert np.array_equal(xy, np.column_stack([x, y]))
    assert ax.figure.legends[0].get_texts()[0].get_text() == "fold, period 1"


def test_plot_map_curves_bad_input(fold_curves, tmp_path, capsys):
    store = str(fold_curves / "m.zarr")
    other = tmp_path / "other.nc"
    xr.load_dataset(fold_curves / "folds.nc", engine="scipy").assign_attrs(M=3).to_netcdf(
        other, engine="scipy")
    for curves, said in ((tmp_path / "none.nc", "no such file"),
                         (other, "the curves are for M = 3, the map for M = 1")):
        with pytest.raises(SystemExit) as e:
            main(["plot-map", store, "--curves", str(curves), "--out",
                  str(tmp_path / "x.png")])
        assert e.value.code == 2
        err = capsys.readouterr().err
        assert said in err and len(err.strip().splitlines()) == 1
    with pytest.raises(SystemExit):
        main(["continue", "--M", "1", "--N", "3", "--eta", "2.45", "--range", "2.3", "2.6",
              "--curve", "fold", "-o", str(tmp_path / "c.nc")])
    assert "--range2" in capsys.readouterr().err
