"""A computer-assisted proof of chaos: covering relations of H^k, in ball arithmetic.

The space.  H maps a breakaway (phi, d), phi on the circle [0, 2 pi) and d = +-1 the slip
direction after it, to the next one: H lives on two circles.  Lifted to the line (phi plus
2 pi times the forcing periods elapsed), H^k is continuous on every
interval where its event sequence is constant.

Cells.  Disjoint compact phase intervals C_1, ..., C_n, each on one circle (direction d),
cut evenly from [0, 2 pi) and shrunk by GAP at both ends.  On each the proof shows, with
the enclosures of ``core.interval`` (``certify._chain``: every event of every step proven
over the whole cell, the later steps on mean-value image boxes), that the event sequence
of H^k is the float walk's from the cell's midpoint (on pieces, bisected where the
enclosures are too wide: one function, continuous on each closed piece, is continuous on
their union), so H^k is continuous there, and that the direction after k steps is a proven
d'.  The lifted images of the cell's two ends are enclosed.

Covering.  C_i covers C_j (A_ij = 1) where those end enclosures lie strictly beyond a lift
C_j + 2 pi m and d' is C_j's direction: by continuity (intermediate values) H^k(C_i)
contains C_j.  Then every path of the graph A is followed by an orbit of H^k: the points
whose H^k-orbits stay in the cells form a compact invariant set on which H^k is continuous
and which maps onto the subshift of finite type of A (itineraries; the cells are disjoint),
so the topological entropy of H is at least ln(rho(A)) / k (Misiurewicz & Szlenk 1980; Block, Guckenheimer, Misiurewicz & Young
1980; Galias & Zgliczynski, proofs by computer).  Two cells each covering both (the
horseshoe) is A = [[1, 1], [1, 1]], rho = 2.  rho(A) is bounded from below exactly: for a
positive vector v on a strongly connected part B of A, rho(B) >= min_i (B v)_i / v_i
(Collatz-Wielandt), in rational arithmetic.

The search.  Which k and which cells is found from floats: one batch of walks of H^K on a
fine grid (``walk_batch``) gives every H^j, j <= K; a cell whose sub-grid shows one
direction after j steps and no jump is a float cell, its covers are read off the images of
its ends, and the k of largest float ln(rho) / k is proven (where that fails, the next
ones, TRIES in all).  Only the proof counts: the float search only chooses what to prove.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from fractions import Fraction

import numpy as np
from flint import arb, ctx
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from ..core import _runner
from ..core._engine import walk_batch
from ..core.interval import PREC, NotProven, hull
from ..core.model import Oscillator
from .certify import _chain, _guides, _model
from .orbits.residual import EVENTS_KEPT, iterate

__all__ = ["certify_chaos", "ChaosProof"]

TWO_PI = 2.0 * math.pi
GAP = 1e-6               # relative shrink of each cell at both ends: the cells are disjoint
SUB = 8                  # float sub-grid points per cell (laps, jumps, covers)
TRIES = 3                # powers tried in turn (best float bound first)
MAX_WORK = 400_000       # cells x powers of the float scan (~230 MB of arrays)
MAX_SPLIT = 8            # bisections of a cell's piece whose enclosures are too wide
JUMP = 4.0               # a sub-step whose |dY| exceeds JUMP x |(H^j)'| h is a jump


@dataclass(frozen=True)
class ChaosProof:
    """What ``certify_chaos`` proved.

    ok, reason : True and "" where a positive entropy bound is proven; else False and why
        (never an exception for "not proven");
    entropy : proven lower bound ln(rate) / k of the topological entropy of H (an arb ball
        whose lower end is the bound), None when not proven;
    k : the power of H whose covering relations are proven (0 when none was tried);
    intervals : the proven cells, ((lo, hi), direction) with lo, hi exact floats: H^k is
        continuous on each (its event sequence proven constant there);
    covers : the proven covering relations (i, j): H^k(interval i) contains interval j;
    rate : exact lower bound (a Fraction) of the spectral radius of the covering graph;
    float_rate : the float search's spectral radius of the cells tried (what the proof
        aimed for);
    seconds : time of the proof (search included).
    """
    ok: bool
    reason: str
    entropy: arb | None = None
    k: int = 0
    intervals: tuple = ()
    covers: tuple = ()
    rate: Fraction | None = None
    float_rate: float = math.nan
    seconds: float = 0.0
    osc: Oscillator | None = field(default=None, repr=False)

    def __repr__(self) -> str:
        if not self.ok:
            return f"ChaosProof(ok=False, k={self.k}, reason={self.reason!r})"
        return (f"ChaosProof(ok=True, entropy >= {float(self.entropy.lower()):.6g}, "
                f"k={self.k}, intervals={len(self.intervals)}, rate={float(self.rate):.6g})")


def certify_chaos(osc: Oscillator, max_k: int = 12, cells: int = 1024, k: int | None = None,
                  max_cells: int = 400) -> ChaosProof:
    """Prove a positive lower bound of the topological entropy of H by covering relations
    of H^k (see the module docstring).

    Parameters
    ----------
    osc : Oscillator
    max_k : int in [1, 200]
        Largest power of H searched (with k=None).
    cells : int in [2, 20000]
        Cells per circle (direction), cut evenly from [0, 2 pi).
    k : int in [1, 200] or None
        Prove this power only (default: the powers k <= max_k whose float graph grows, in
        turn, best float bound ln(rho) / k first, at most TRIES of them).
    max_cells : int in [2, 100000]
        Most cells proven (~1-2 s each at k = 12): the float graph's strongest component,
        its cell of fewest covers dropped one at a time while the rest still grows.  Fewer
        cells: a quicker proof of a smaller bound.

    cells x max_k (k) is at most MAX_WORK (the float scan's memory).

    Returns a ChaosProof: ok = False with the reason where nothing is proven (a periodic
    window has no covering graph that grows), never an exception for "not proven".
    """
    osc = _runner.check_oscillator(osc)
    max_k = _runner.check_count("max_k", max_k, lo=1, hi=200)
    cells = _runner.check_count("cells", cells, lo=2, hi=20000)
    max_cells = _runner.check_count("max_cells", max_cells, lo=2, hi=100000)
    if k is not None:
        k = _runner.check_count("k", k, lo=1, hi=200)
    if cells * (k or max_k) > MAX_WORK:
        raise ValueError(f"cells x max_k (or k) must be <= {MAX_WORK} (the float scan's "
                         f"memory); got {cells} x {k or max_k}")
    t0 = time.perf_counter()
    with ctx.workprec(PREC):
        try:                 # before the float scan: a model that cannot be enclosed ends it
            model = _model(osc)
        except NotProven as e:
            return ChaosProof(False, str(e), k=k or max_k, osc=osc)
    edges = np.linspace(0.0, TWO_PI, cells + 1)
    scan = _float_scan(osc, edges, k or max_k)
    ks = [k] if k is not None else range(1, max_k + 1)
    graphs = [(j, *_float_graph(scan, j)) for j in ks]
    # the powers whose float graph grows, best float bound ln(rho) / k first
    grow = sorted((g for g in graphs if g[1] > 1 + 1e-9), key=lambda g: -np.log(g[1]) / g[0])
    if not grow:
        return ChaosProof(False, f"no covering relation found up to k = {max(ks)}: the float "
                                 f"covering graphs of H^k on {cells} cells per direction do "
                                 "not grow (spectral radius <= 1)", k=max(ks),
                          seconds=time.perf_counter() - t0, osc=osc)
    with ctx.workprec(PREC):
        why = []
        for j, rho, pick, A in grow[:TRIES]:
            proof = _attempt(model, osc, edges, j, *_trim(pick, A, rho, max_cells))
            if proof.ok:
                break
            why.append(proof.reason)
    seconds = time.perf_counter() - t0
    if not proof.ok:         # the first try's fields, every try's reason
        proof = _attempt_failed(grow[0], why, len(grow))
    return replace(proof, seconds=seconds, osc=osc)


def _attempt(model, osc, edges, j, pick, rho) -> ChaosProof:
    """Prove the cells pick for H^j and the covers between them."""
    found = [c for c in (_prove_cell(model, osc, edges, idx, j) for idx in pick) if c]
    covers = _covers(found)
    rate = _rate(len(found), covers)
    cells_out = tuple(((c[0], c[1]), c[2]) for c in found)
    if rate is None or rate <= 1:
        return ChaosProof(False, f"k = {j}: of {len(pick)} cells tried {len(found)} were "
                                 f"proven continuous, and their proven covering graph does "
                                 f"not grow (rate "
                                 f"{'none' if rate is None else f'{float(rate):.4g}'} <= 1; "
                                 f"float radius {rho:.4g})", k=j, intervals=cells_out,
                          covers=tuple(covers), rate=rate, float_rate=rho)
    entropy = (arb(rate.numerator) / arb(rate.denominator)).log() / j
    return ChaosProof(True, "", entropy=entropy, k=j, intervals=cells_out,
                      covers=tuple(covers), rate=rate, float_rate=rho)


def _attempt_failed(first, why, n_grow) -> ChaosProof:
    """Not proven after every try: the reasons of the powers tried, best float bound first."""
    tried = f"{len(why)} of the {n_grow} powers whose float graph grows tried: "
    return ChaosProof(False, "no covering relation proven: " + tried + "; ".join(why),
                      k=first[0], float_rate=first[1])


# -- the float search ----------------------------------------------------------------------

def _float_scan(osc, edges, K):
    """H^j, j <= K, on SUB + 1 points of every cell of both circles: (phis, lifted images
    Y (n, K), directions after (n, K), (H^j)' (n, K), found (n,)) by direction."""
    n = len(edges) - 1
    h = (edges[1] - edges[0]) / SUB
    phis = (edges[:-1, None] + h * np.arange(SUB + 1)[None, :]).ravel()
    out = {}
    for d in (1, -1):
        m = len(phis)
        res = [np.zeros((m, K)), np.zeros((m, K), np.int64), np.zeros((m, K)),
               np.zeros((m, K))]
        found, status = np.zeros(m, np.int64), np.zeros(m, np.int64)
        walk_batch(osc._row, np.mod(phis, TWO_PI), np.full(m, d, np.int64), K, *res, found,
                   status, _runner.MAX_STEPS, _runner.s_cap(osc), EVENTS_KEPT)
        Y = TWO_PI * res[3] + res[0]
        D = np.cumprod(res[2], axis=1)
        shape = (n, SUB + 1, K)
        out[d] = (phis.reshape(n, SUB + 1), Y.reshape(shape), res[1].reshape(shape),
                  D.reshape(shape), found.reshape(n, SUB + 1))
    return out, h


def _float_graph(scan, j):
    """(float spectral radius, cells of its strongest component, matrix) of the float
    covering graph of H^j; cells as (direction, index)."""
    data, h = scan
    laps = []                                   # (d, i, d', image lo, image hi)
    for d, (phis, Y, dirs, D, found) in data.items():
        y, dd, der = Y[:, :, j - 1], dirs[:, :, j - 1], D[:, :, j - 1]
        ok = (found >= j).all(axis=1) & (dd == dd[:, :1]).all(axis=1)
        big = np.maximum(np.abs(der[:, 1:]), np.abs(der[:, :-1]))
        ok &= (np.abs(np.diff(y, axis=1)) <= JUMP * big * h + 1e-12).all(axis=1)
        # what the proof uses: the images of the cell's two ends (intermediate values)
        ends = np.sort(y[:, [0, -1]], axis=1)
        for i in np.flatnonzero(ok):
            laps.append((d, i, int(dd[i, 0]), ends[i, 0], ends[i, 1]))
    if not laps:
        return 1.0, [], None
    n_cells = data[1][0].shape[0]
    index = {(d, i): a for a, (d, i, *_) in enumerate(laps)}
    step = TWO_PI / n_cells
    rows, cols = [], []
    for a, (_, _, d2, lo, hi) in enumerate(laps):
        # cells c of circle d2 with [c step, (c + 1) step] + 2 pi m inside [lo, hi]
        for c in range(int(math.ceil(lo / step)), int(math.floor(hi / step))):
            b = index.get((d2, c % n_cells))
            if b is not None:
                rows.append(a)
                cols.append(b)
    A = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(laps), len(laps)))
    rho, idx, sub = _strongest(A)
    return rho, [laps[a][:2] for a in idx], sub


def _strongest(A):
    """(spectral radius, indices, submatrix) of the strongly connected component of the
    0/1 matrix A of largest float spectral radius (1.0, [], None where none has a cycle)."""
    A = csr_matrix(A)
    n_comp, labels = connected_components(A, directed=True, connection="strong")
    best = (1.0, [], None)
    for comp in range(n_comp):
        idx = np.flatnonzero(labels == comp)
        if len(idx) == 1 and A[idx[0], idx[0]] == 0:
            continue
        sub = A[idx][:, idx].toarray()
        if sub.sum() == 0:
            continue
        rho = float(np.max(np.abs(np.linalg.eigvals(sub))))
        if rho > best[0]:
            best = (rho, list(idx), sub)
    return best


def _trim(pick, A, rho, max_cells):
    """At most max_cells of the component's cells whose float graph still grows: the cell
    of fewest covers in and out dropped one at a time, each time keeping the strongest
    component of the rest (its spectral radius > 1), until max_cells are left: (cells,
    their float spectral radius)."""
    while len(pick) > max_cells:
        score = A.sum(axis=0) + A.sum(axis=1)
        keep = np.delete(np.arange(len(pick)), int(np.argmin(score)))
        r, idx, sub = _strongest(A[np.ix_(keep, keep)])
        if r <= 1 + 1e-9:
            break                        # no smaller growing graph found this way
        pick, A, rho = [pick[keep[i]] for i in idx], sub, r
    return pick, rho


# -- the proof -------------------------------------------------------------------------------

def _prove_cell(model, osc, edges, cell, k):
    """Cell (d, i) shrunk by GAP: (lo, hi, d, d', lifted image enclosures at lo and at hi),
    H^k proven continuous on it (one event sequence, the float walk's from its midpoint,
    proven on pieces that cover it: one function, continuous on each closed piece, so on
    their union); None if not proven."""
    d, i = cell
    a, b = float(edges[i]), float(edges[i + 1])
    pad = GAP * (b - a)
    lo, hi = a + pad, b - pad
    w = iterate(osc, 0.5 * (lo + hi), d, k)
    if not w.ok:
        return None
    guides = _guides(osc, w)
    try:
        d_after = _continuous(model, lo, hi, d, guides, MAX_SPLIT)
        ends = [model.phase(_chain(model, arb(ph), d, guides)[0][-1]) for ph in (lo, hi)]
    except NotProven:
        return None
    lo_img, hi_img = ends
    return lo, hi, d, d_after, lo_img.min(hi_img), lo_img.max(hi_img)


def _continuous(model, lo, hi, d, guides, depth):
    """The direction after H^k, its event sequence (guides) proven over [lo, hi], bisected
    up to depth times where the enclosures are too wide; NotProven if a piece fails."""
    try:
        return _chain(model, hull(lo, hi), d, guides)[1]
    except NotProven:
        if depth == 0:
            raise
    mid = 0.5 * (lo + hi)
    left = _continuous(model, lo, mid, d, guides, depth - 1)
    if _continuous(model, mid, hi, d, guides, depth - 1) != left:
        raise NotProven("the direction after k steps differs on the cell")
    return left


def _covers(found):
    """The proven covering relations (i, j): the enclosures of H^k at cell i's ends lie
    strictly beyond cell j + 2 pi m, and the direction after k steps is cell j's."""
    two_pi = 2 * arb.pi()
    out = []
    for i, (_, _, _, d_after, img_lo, img_hi) in enumerate(found):
        f_lo, f_hi = float(img_lo.mid()), float(img_hi.mid())
        for j, (lo, hi, d_j, *_) in enumerate(found):
            if d_j != d_after:
                continue
            for m in range(int(math.floor((f_lo - hi) / TWO_PI)),
                           int(math.floor((f_hi - lo) / TWO_PI)) + 1):
                if bool(img_lo < lo + m * two_pi) and bool(img_hi > hi + m * two_pi):
                    out.append((i, j))
                    break
    return sorted(out)


def _rate(n, covers):
    """Exact lower bound (a Fraction) of the spectral radius of the 0/1 matrix of covers:
    Collatz-Wielandt, min_i (B v)_i / v_i <= rho(B) <= rho(A) for any positive v, on the
    strongest component B, v its float Perron vector made exact."""
    if not covers:
        return None
    A = np.zeros((n, n))
    for i, j in covers:
        A[i, j] = 1
    _, idx, sub = _strongest(A)
    if not idx:
        return None
    vals, vecs = np.linalg.eig(sub)
    v = np.abs(vecs[:, int(np.argmax(np.abs(vals)))].real)
    if np.any(v <= 0):
        return None
    fv = [Fraction(float(x)) for x in v]
    return min(sum((fv[j] for j in np.flatnonzero(sub[i])), Fraction(0)) / fv[i]
               for i in range(len(idx)))
