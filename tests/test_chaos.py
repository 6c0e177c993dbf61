"""certify_chaos (issue 24): a proven lower bound on the topological entropy of H from
covering relations of H^k, checked against independent float evidence: the covers on a
fine grid of H^k through map_batch (the engine alone, ``test_orbits.brute_residual``), and
the bound against the float Lyapunov exponent; refused for periodic windows."""

import math

import numpy as np
import pytest
from flint import arb
from test_orbits import brute_residual

from stickslip import Oscillator, certify_chaos, lyapunov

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


def test_bound_below_the_float_exponent(proof):
    """The proven bound stays below the paper's (and the float) Lyapunov exponent of the
    attractor, 0.051: a bound far above it would point to a wrong cover (a sanity check
    from independent evidence, not a theorem for every map)."""
    lam = lyapunov(CHAOS, n=20_000, transient=1000).exponent
    assert 0.04 < lam < 0.06
    assert float(proof.entropy.upper()) < lam


@pytest.mark.parametrize("osc", [Oscillator(M=1, N=3, eta=2.46),      # Fig. 3(b): period 1
                                 Oscillator(M=1, N=1, eta=1.956)])    # Fig. 6: period 5
def test_chaos_refused_in_periodic_windows(osc):
    p = certify_chaos(osc, max_k=12, cells=256)
    assert not p.ok and p.entropy is None and p.rate is None
    assert "no covering relation found up to k = 12" in p.reason


@pytest.mark.parametrize("kw, name", [(dict(max_k=0), "max_k"), (dict(cells=1), "cells"),
                                      (dict(k=201), "k"), (dict(max_cells=1), "max_cells")])
def test_bad_input(kw, name):
    with pytest.raises(ValueError, match=name):
        certify_chaos(CHAOS, **kw)
    with pytest.raises(ValueError, match="osc"):
        certify_chaos("not an oscillator")
