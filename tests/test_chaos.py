"""certify_chaos (issue 24): a proven lower bound on the topological entropy of H from
covering relations of H^k, checked against independent float evidence: the covers on a
fine grid of H^k through map_batch (the engine alone, ``test_orbits.brute_residual``), and
the bound against the float lap-growth estimate of the entropy; refused for periodic
windows."""

import math

import numpy as np
import pytest
from flint import arb
from test_orbits import breakaway_states, brute_residual

from stickslip import Oscillator, certify_chaos, map_batch

CHAOS = Oscillator(M=3, N=5, eta=2.304)       # the paper's chaotic point (Fig. 4)


@pytest.fixture(scope="module")
def proof():
    return certify_chaos(CHAOS, max_k=12, cells=1024, max_cells=6)


def test_chaos_proven_at_the_paper_s_point(proof):
    """ok, a positive bound ln(rate) / k with the rate an exact lower bound of the covering
    graph's spectral radius (checked here from the covers themselves by power iteration
    in floats), the cells disjoint."""
    assert proof.ok and proof.reason == "" and 1 <= proof.k <= 12
    lower = float(proof.entropy.lower())
    assert lower > 0
    assert proof.entropy.contains(arb(float(proof.rate)).log() / proof.k) or \
        abs(lower - math.log(float(proof.rate)) / proof.k) < 1e-12
    n = len(proof.intervals)
    A = np.zeros((n, n))
    for i, j in proof.covers:
        A[i, j] = 1
    rho = max(abs(np.linalg.eigvals(A)))
    assert float(proof.rate) <= rho + 1e-12 and float(proof.rate) > 1
    by_circle = {}
    for (lo, hi), d in proof.intervals:
        assert 0 <= lo < hi <= 2 * math.pi
        by_circle.setdefault(d, []).append((lo, hi))
    for cells in by_circle.values():
        cells.sort()
        assert all(a[1] < b[0] for a, b in zip(cells, cells[1:]))      # disjoint


def test_covers_seen_on_a_fine_grid(proof):
    """Every proven cover, H^k(cell i) contains cell j, seen on 400 points of cell i by
    map_batch: the direction after k steps is cell j's, the image (unwrapped along the
    grid) has no step wider than a quarter of cell j, and it runs over cell j + 2 pi m."""
    k = proof.k
    for i, j in proof.covers:
        (lo, hi), d = proof.intervals[i]
        (lo_j, hi_j), d_j = proof.intervals[j]
        grid = np.linspace(lo, hi, 400)
        r = brute_residual(CHAOS, grid, d, k) if d == d_j else None
        assert r is not None and np.all(np.isfinite(r)), (i, j)  # closes in d_j everywhere
        img = np.unwrap(grid + r)
        assert np.max(np.abs(np.diff(img))) < (hi_j - lo_j) / 4
        m = np.arange(-3, 4) * 2 * math.pi + 2 * math.pi * np.floor(img.min() / (2 * math.pi))
        assert np.any((img.min() < lo_j + m) & (img.max() > hi_j + m)), (i, j)


def laps(osc, n, points=40_001):
    """Pieces of H^n on which it is continuous and monotone, counted on a grid of both
    circles through map_batch: a new piece where the direction after n steps changes,
    the image jumps (> 0.05 rad between grid points) or turns."""
    grid = np.linspace(0, 2 * math.pi, points)
    total = 0
    for d in (1, -1):
        rows = np.repeat(osc.row[None], points, axis=0)
        orb = map_batch(rows, n, 0, breakaway_states(osc, grid, d))
        img, dirs = orb.phi[:, n - 1], orb.direction[:, n - 1]
        step = np.mod(np.diff(img) + math.pi, 2 * math.pi) - math.pi
        turn = np.concatenate([[False], np.sign(step[1:]) * np.sign(step[:-1]) < 0])
        total += 1 + int(np.sum((dirs[1:] != dirs[:-1]) | (np.abs(step) > 0.05) | turn))
    return total


def test_bound_below_the_lap_growth(proof):
    """The proven bound is below the float estimate of the topological entropy from the
    growth of the number of laps of H^n (Misiurewicz-Szlenk: h = lim ln(laps(H^n)) / n),
    ln(laps(H^20) / laps(H^12)) / 8, ~0.15 here (above the attractor's Lyapunov exponent
    0.051, as it may be: h_top >= h_mu = lambda_mu)."""
    growth = math.log(laps(CHAOS, 20) / laps(CHAOS, 12)) / 8
    assert 0.05 < growth < 0.5
    assert float(proof.entropy.upper()) < growth


@pytest.mark.parametrize("osc", [Oscillator(M=1, N=3, eta=2.46),      # Fig. 3(b): period 1
                                 Oscillator(M=1, N=1, eta=1.956)])    # Fig. 6: period 5
def test_chaos_refused_in_periodic_windows(osc):
    p = certify_chaos(osc, max_k=12, cells=256)
    assert not p.ok and p.entropy is None and p.rate is None
    assert "no covering relation found up to k = 12" in p.reason


@pytest.mark.parametrize("kw, name", [(dict(max_k=0), "max_k"), (dict(cells=1), "cells"),
                                      (dict(k=201), "k"), (dict(max_cells=1), "max_cells"),
                                      (dict(cells=20000, max_k=30), "cells x max_k")])
def test_bad_input(kw, name):
    with pytest.raises(ValueError, match=name):
        certify_chaos(CHAOS, **kw)
    with pytest.raises(ValueError, match="osc"):
        certify_chaos("not an oscillator")


def test_cli_certify_chaos(tmp_path, capsys):
    """`stickslip certify --chaos` writes the ChaosProof as JSON: in Fig. 3(b)'s periodic
    window not proven, with the reason (exit 0: "not proven" is a result, not an error)."""
    import json

    from stickslip.face.cli import main
    out = tmp_path / "c.json"
    assert main(["certify", "--M", "1", "--N", "3", "--eta", "2.46", "--chaos", "--cells",
                 "256", "-o", str(out)]) in (0, None)
    doc = json.loads(out.read_text())["chaos"]
    assert doc["type"] == "ChaosProof" and doc["ok"] is False and doc["entropy"] is None
    assert "no covering relation found up to k = 12" in doc["reason"]
    assert "chaos: not proven: no covering relation" in capsys.readouterr().out


@pytest.mark.parametrize("argv, what", [(["--cells", "1"], "--cells"),
                                        (["--max-k", "0"], "--max-k"),
                                        (["--cells", "20000", "--max-k", "100"], "--cells x")])
def test_cli_certify_chaos_bad_input(tmp_path, capsys, argv, what):
    from stickslip.face.cli import main
    with pytest.raises(SystemExit) as e:
        main(["certify", "--M", "3", "--N", "5", "--chaos", "-o", str(tmp_path / "c.json")]
             + argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("stickslip: error:") and what in err and "Traceback" not in err
