"""How fractal a basin picture is: basin entropy and uncertainty exponent.

Basin entropy (Daza, Wagemakers, Georgeot, Guery-Odelin, Sanjuan, Sci. Rep. 6, 31416, 2016).
The label grid is tiled by boxes of box x box cells (Daza's standard box: 5 x 5), the last
rows / columns that do not fill a box left out.  In box i, with p_ij the fraction of its
cells of colour j (attractor j; the unresolved label -1 is one more colour),

    S_i  = -sum_j p_ij ln p_ij,
    S_b  = (1/N) sum_i S_i        over all N boxes,
    S_bb = (1/N_b) sum_i S_i      over the N_b boxes holding more than one colour.

S_bb > ln 2 is Daza's sufficient condition for a fractal boundary.

Uncertainty exponent (Grebogi, McDonald, Ott, Yorke, Phys. Lett. A 99, 415, 1983).  A start
is eps-uncertain when a start eps away along an axis (x +- eps e_1, x +- eps e_2; a neighbour
outside the grid is not tested) has another label.  With eps = k grid steps, the fraction
f(eps) of uncertain starts scales as eps^alpha; alpha is the least-squares slope of
ln f against ln eps.  alpha = 1 for a smooth boundary (f = 2 eps L / area for a straight
one), alpha -> 0 for a fully mixed (riddled) picture; nan with no boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["DAZA_BOX", "Fractality", "basin_entropy", "fractality", "uncertainty_exponent"]

DAZA_BOX = 5      # the standard box side (cells) of Daza et al. 2016


@dataclass(frozen=True, repr=False)
class Fractality:
    """basin_entropy S_b, boundary_entropy S_bb (nan: no box on a boundary), box side,
    n_boxes N and n_boundary_boxes N_b; uncertainty_exponent alpha with the eps (grid
    steps) and uncertain fractions f(eps) it was fitted to."""
    basin_entropy: float
    boundary_entropy: float
    box: int
    n_boxes: int
    n_boundary_boxes: int
    uncertainty_exponent: float
    eps: np.ndarray
    uncertain_fraction: np.ndarray

    @property
    def fractal_boundary(self) -> bool:
        """Daza's ln 2 criterion: S_bb > ln 2 proves a fractal boundary."""
        return bool(self.boundary_entropy > math.log(2.0))

    def __repr__(self) -> str:
        return (f"Fractality(S_b={self.basin_entropy:.4g}, S_bb={self.boundary_entropy:.4g} "
                f"[{self.box}x{self.box} boxes, {self.n_boundary_boxes}/{self.n_boxes} on a "
                f"boundary], alpha={self.uncertainty_exponent:.3g})")


STRIP_CELLS = 2**22   # cells of the label grid read at a time (plus a halo for eps)


def _grid(labels):
    """labels as a 2-D integer grid that can be read by rows (a numpy, Zarr or xarray
    array: read a strip of rows at a time, so a grid on disk is never loaded whole)."""
    shape = tuple(getattr(labels, "shape", np.shape(labels)))
    lab = labels if hasattr(labels, "shape") and hasattr(labels, "dtype") else np.asarray(labels)
    if len(shape) != 2 or 0 in shape:
        raise ValueError(f"labels must be a non-empty 2-D grid; got shape {shape}")
    if np.dtype(lab.dtype).kind not in "iu":
        raise ValueError(f"labels must be integers (attractor labels); got dtype {lab.dtype}")
    return lab


def _rows(lab, a, b) -> np.ndarray:
    return np.asarray(lab[a:b])


def _strip(shape, multiple: int = 1) -> int:
    """Rows per strip: about STRIP_CELLS cells, a multiple of ``multiple``."""
    rows = max(1, STRIP_CELLS // shape[1])
    return max(multiple, rows - rows % multiple)


def _box_entropies(tile_rows: np.ndarray, box: int):
    """S_i and 'more than one colour' of every box x box box of a strip (rows: a multiple
    of box; columns that do not fill a box left out)."""
    a, b = tile_rows.shape[0] // box, tile_rows.shape[1] // box
    tiles = tile_rows[:, :b * box].reshape(a, box, b, box).transpose(0, 2, 1, 3)
    _, colour = np.unique(tiles, return_inverse=True)
    colour = colour.reshape(a * b, box * box)
    counts = np.zeros((a * b, colour.max() + 1))
    np.add.at(counts, (np.repeat(np.arange(a * b), box * box), colour.ravel()), 1.0)
    p = counts / (box * box)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = -np.sum(np.where(p > 0, p * np.log(p), 0.0), axis=1)
    return s, (counts > 0).sum(axis=1) > 1


def basin_entropy(labels, box: int = DAZA_BOX) -> tuple[float, float, int, int]:
    """(S_b, S_bb, N, N_b) of a label grid with box x box boxes (module docstring)."""
    lab = _grid(labels)
    if isinstance(box, bool) or not isinstance(box, (int, np.integer)) or box < 1:
        raise ValueError(f"box must be an integer >= 1 (cells per box side); got {box!r}")
    if box > min(lab.shape):
        raise ValueError(f"box must be at most the grid's smaller side {min(lab.shape)}; "
                         f"got {box}")
    total = total_bb = 0.0
    n = n_b = 0
    last = lab.shape[0] - lab.shape[0] % box          # rows that fill boxes
    step = _strip(lab.shape, box)
    for a in range(0, last, step):
        s, boundary = _box_entropies(_rows(lab, a, min(a + step, last)), box)
        total, n = total + s.sum(), n + len(s)
        total_bb, n_b = total_bb + s[boundary].sum(), n_b + int(boundary.sum())
    return total / n, (total_bb / n_b if n_b else math.nan), n, n_b


def _uncertain(block: np.ndarray, k: int) -> np.ndarray:
    """Cells of a block with another label k cells away along an axis (inside the block)."""
    u = np.zeros(block.shape, bool)
    for axis in (0, 1):
        if k >= block.shape[axis]:
            continue
        lo = [slice(None)] * 2
        hi = [slice(None)] * 2
        lo[axis], hi[axis] = slice(None, -k), slice(k, None)
        d = block[tuple(lo)] != block[tuple(hi)]
        u[tuple(lo)] |= d
        u[tuple(hi)] |= d
    return u


def uncertain_fraction(labels, k: int) -> float:
    """Fraction of starts with another label k cells away along an axis: strip by strip,
    each read with k rows more on either side (its starts' neighbours)."""
    lab = _grid(labels)
    rows = lab.shape[0]
    step = _strip(lab.shape)
    count = 0
    for a in range(0, rows, step):
        b = min(a + step, rows)
        lo, hi = max(0, a - k), min(rows, b + k)
        count += int(_uncertain(_rows(lab, lo, hi), k)[a - lo:b - lo].sum())
    return count / (rows * lab.shape[1])


def uncertainty_exponent(labels, eps=None) -> tuple[float, np.ndarray, np.ndarray]:
    """(alpha, eps, f(eps)): eps in grid steps (default up to 8 values from 1 to a tenth of
    the smaller side), alpha the slope of ln f against ln eps over the eps with f > 0."""
    lab = _grid(labels)
    if eps is None:
        top = max(1, min(lab.shape) // 10)
        eps = np.unique(np.rint(np.geomspace(1, top, 8)).astype(int))
    eps = np.asarray(eps)
    if eps.ndim != 1 or eps.size == 0 or eps.dtype.kind not in "iu" or np.any(eps < 1):
        raise ValueError(f"eps must be a non-empty 1-D array of integers >= 1 (grid steps); "
                         f"got {eps!r}")
    f = np.array([uncertain_fraction(lab, int(k)) for k in eps])
    ok = f > 0
    if ok.sum() < 2:
        return math.nan, eps, f
    alpha = float(np.polyfit(np.log(eps[ok]), np.log(f[ok]), 1)[0])
    return alpha, eps, f


def fractality(labels, box: int = DAZA_BOX, eps=None) -> Fractality:
    """Basin entropy and uncertainty exponent of a label grid (module docstring); a grid on
    disk (Zarr, or a lazy xarray variable) is read a strip of rows at a time."""
    s_b, s_bb, n_boxes, n_b = basin_entropy(labels, box)
    alpha, e, f = uncertainty_exponent(labels, eps)
    return Fractality(basin_entropy=s_b, boundary_entropy=s_bb, box=int(box), n_boxes=n_boxes,
                      n_boundary_boxes=n_b, uncertainty_exponent=alpha, eps=e,
                      uncertain_fraction=f)
