"""When two tails are the same attractor (the package docstring: identification): cycles
compared under cyclic shifts, visited cells of the circle grid, reversals near an orbit's
reversals; and when a start settled on its attractor (its convergence time)."""

from __future__ import annotations

import numpy as np

from ...core._engine import settled_on_cycle
from ...core.periods import circle_distance

KINDS = ("periodic", "quasi-periodic", "chaotic", "permanent slip", "permanent stick")
MATCH_TOL = 1e-5       # rad: cycles closer than this (every point) are one attractor
GRID_CELLS = 1024      # arcs of the circle per slip direction, for non-periodic attractors
OVERLAP = 0.5          # fraction of a tail's cells next to an attractor's that puts it there
_TWO_PI = 2.0 * np.pi


def cycle_distance(cycles, dirs, ref, ref_dir) -> np.ndarray:
    """min over cyclic shifts s of max_i |cycles[:, i] - ref[i+s]| (circle), inf where the
    slip directions differ; cycles, dirs (g, p) in time order, ref, ref_dir (p,)."""
    p = len(ref)
    idx = (np.arange(p)[None, :] + np.arange(p)[:, None]) % p       # [s, i] -> i + s
    d = circle_distance(cycles[:, None, :] - ref[idx][None])
    d = np.where(dirs[:, None, :] == ref_dir[idx][None], d, np.inf)
    return d.max(axis=2).min(axis=1)


def cells(phi, direction) -> np.ndarray:
    """Visited cells (g, 2 GRID_CELLS) of the circle grid, per slip direction."""
    c = _cell_index(np.atleast_2d(phi), np.atleast_2d(direction))
    out = np.zeros((c.shape[0], 2 * GRID_CELLS), bool)
    np.put_along_axis(out, c, True, axis=1)
    return out


def widen(mask) -> np.ndarray:
    """Cells widened by one on each side (around the circle, per slip direction)."""
    m = mask.reshape(mask.shape[0], 2, GRID_CELLS)
    return (m | np.roll(m, 1, axis=2) | np.roll(m, -1, axis=2)).reshape(mask.shape)


def overlap(a, e) -> np.ndarray:
    """|A & E+| / |A| per row: the fraction of the cells each tail visits (a, (g, cells))
    that lie within one cell of the set e (cells,)."""
    return (a & widen(e[None])).sum(axis=1) / np.maximum(a.sum(axis=1), 1)



def _on_reversals(phase, x, ent) -> np.ndarray:
    """Rows whose reversal (phase, x) lies within MATCH_TOL (phase on the circle, and x) of
    one of the entry's reversals."""
    d = np.maximum(circle_distance(phase[:, None] - ent.cycle[None]),
                   np.abs(x[:, None] - ent.cycle_x[None]))
    return (d <= MATCH_TOL).any(axis=1)


def _cell_index(phi, direction):
    """Cell of each breakaway: its arc of the circle, offset by GRID_CELLS for slip +."""
    c = np.minimum((np.nan_to_num(phi) / _TWO_PI * GRID_CELLS).astype(np.int64),
                   GRID_CELLS - 1)
    return c + GRID_CELLS * (direction > 0)


def _settled(inside: np.ndarray) -> np.ndarray:
    """Per row, the index after the last False (0 if all True): when it settled."""
    L = inside.shape[1]
    outside = ~inside
    last = L - 1 - np.argmax(outside[:, ::-1], axis=1)
    return np.where(outside.any(axis=1), last + 1, 0)


def _cycle_convergence(tails, rows, cycle, cycle_dir) -> np.ndarray:
    """Breakaways before each orbit (these rows of the tails) stays within MATCH_TOL of the
    cycle (the nearest cycle points, same slip direction)."""
    order = np.argsort(cycle)
    place = np.empty(len(cycle), np.int64)
    place[order] = np.arange(len(cycle))
    before = np.empty(len(cycle), np.int64)      # sorted place of the time predecessor
    before[place] = place[(np.arange(len(cycle)) - 1) % len(cycle)]
    out = np.empty(len(rows), np.int64)
    settled_on_cycle(tails.phi, tails.direction, rows, cycle[order].astype(float),
                      cycle_dir[order].astype(float), before, MATCH_TOL, out)
    return out

