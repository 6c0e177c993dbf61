"""The live parameter plane's refinement, without any web code: a small state machine.

The plane is computed on grids coarse to fine (:func:`grid_levels`: 16 x 12, 32 x 24, ...,
up to the resolution asked for), each grid in tiles of about BLOCK_WORK breakaways
(:func:`plane_tiles`), one request per tile, so that no request exceeds LIMITS.work
breakaways however fine the grid, and a diagram request waits for one tile at most.

    IDLE --start()--> REFINING (level, tile) --take() of a level's last tile--> the finished
    level is returned to draw, then REFINING the next level, or DONE after the finest.

``start()`` from any state begins a new run (the next request of the page); ``stop()``
ends one.  A tile of an older run is refused by ``take()``: its result is never drawn, and
the old run's remaining tiles are never requested.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from . import compute as C

__all__ = ["BLOCK_WORK", "State", "Tile", "Step", "Refinement", "grid_levels", "plane_tiles",
           "join_tiles"]

BLOCK_WORK = 250_000          # breakaways per tile of a live plane (~0.1 s on two cores)
FINEST = 128                  # points along x of the finest grid the page asks for


class State(enum.Enum):
    IDLE = "idle"
    REFINING = "refining"
    DONE = "done"


def grid_levels(largest: int = FINEST) -> list[tuple[int, int]]:
    """The live plane's grids (nx, ny), coarse to fine: each axis doubling from 16 x 12 up
    to `largest` points along x (at most LIMITS.grid)."""
    levels, side = [], 16
    while side <= min(largest, C.LIMITS.grid):
        levels.append((side, side * 3 // 4))
        side *= 2
    return levels


def plane_tiles(per: int, xs, ys) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """The grid xs x ys in tiles (xs part, ys part) of at most max(BLOCK_WORK, per)
    breakaways (per: n + transient of one point), as rows of tiles: whole rows of the grid
    together while a row fits in BLOCK_WORK, else each row in parts."""
    row = len(xs) * per
    rows = max(1, BLOCK_WORK // row)
    cols = len(xs) if row <= BLOCK_WORK else max(1, BLOCK_WORK // per)
    return [[(xs[i:i + cols], ys[j:j + rows]) for i in range(0, len(xs), cols)]
            for j in range(0, len(ys), rows)]


def join_tiles(parts: list[C.PlaneView], per_row: int, note: str = "") -> C.PlaneView:
    """The live plane of the tiles together (in the order of :func:`plane_tiles`,
    `per_row` tiles per row of tiles)."""
    import xarray as xr
    xdim, ydim = parts[0].dims
    rows = [parts[i:i + per_row] for i in range(0, len(parts), per_row)]
    joined = [r[0].ds if len(r) == 1 else
              xr.concat([p.ds for p in r], dim=xdim, combine_attrs="override") for r in rows]
    ds = xr.concat(joined, dim=ydim, combine_attrs="override")
    return C.PlaneView(ds, "live", note)


@dataclass(frozen=True, repr=False)
class Tile:
    """One request of a run: the plane over xs x ys at level `level` (grid `shape`)."""
    run: int
    level: int
    index: int
    point: C.Point
    xname: str
    xs: np.ndarray
    yname: str
    ys: np.ndarray

    @property
    def work(self) -> int:
        """Breakaways of this request."""
        return len(self.xs) * len(self.ys) * (self.point.n + self.point.transient)

    def compute(self) -> tuple[Tile, C.PlaneView]:
        """(In a worker.)  This tile of the plane, with the tile it is of."""
        return self, C.plane_view(self.point, self.xname, self.xs, self.yname, self.ys)

    def __repr__(self):
        return (f"Tile(run {self.run}, level {self.level}, #{self.index}: "
                f"{len(self.xs)} x {len(self.ys)})")


@dataclass(frozen=True)
class Step:
    """What a tile's result led to: ``finished``, a whole level to draw (None: more tiles
    of it to come), computed in ``seconds`` (its tiles together); ``last``: it is the
    finest; ``next``: the next request (None: the run is DONE)."""
    finished: C.PlaneView | None
    seconds: float
    last: bool
    next: Tile | None


@dataclass
class Refinement:
    """The state of one page's live plane (see the module's docstring): the run's plane
    (point, axis names and ranges) and, of the level being computed, its tiles, the
    results so far and their seconds."""
    largest: int = FINEST
    state: State = State.IDLE
    run: int = 0
    level: int = 0
    point: C.Point | None = None
    names: tuple = ()
    ranges: tuple = ()
    tiles: list = field(default_factory=list, repr=False)
    per_row: int = 1
    parts: list = field(default_factory=list, repr=False)
    seconds: float = 0.0

    def start(self, point: C.Point, xname: str, xrange, yname: str, yrange) -> Tile:
        """A new run over [xrange] x [yrange] (the older run's tiles are refused from now);
        returns its first request."""
        self.run += 1
        self.state, self.level = State.REFINING, 0
        self.point, self.names, self.ranges = point, (xname, yname), (xrange, yrange)
        return self._begin_level()

    def stop(self) -> None:
        """End the run (a store shown instead, the page closed): its tiles are refused."""
        self.run += 1
        self.state = State.IDLE

    @property
    def levels(self) -> list[tuple[int, int]]:
        return grid_levels(self.largest)

    @property
    def shape(self) -> tuple[int, int]:
        """The grid of the level being computed (or the last one, when DONE)."""
        return self.levels[self.level]

    @property
    def progress(self) -> tuple[int, int]:
        """(tiles done, tiles) of the level being computed."""
        return len(self.parts), len(self.tiles)

    def take(self, tile: Tile, view: C.PlaneView, seconds: float = 0.0) -> Step | None:
        """A tile's result, and what follows (:class:`Step`); None (refused) for a tile of
        another run, or one not waited for."""
        if (self.state is not State.REFINING or tile.run != self.run
                or tile.level != self.level or tile.index != len(self.parts)):
            return None
        self.parts.append(view)
        self.seconds += seconds
        if len(self.parts) < len(self.tiles):
            return Step(None, 0.0, False, self._tile(len(self.parts)))
        finished, seconds = join_tiles(self.parts, self.per_row), self.seconds
        if self.level == len(self.levels) - 1:
            self.state = State.DONE
            return Step(finished, seconds, True, None)
        self.level += 1
        return Step(finished, seconds, False, self._begin_level())

    def _begin_level(self) -> Tile:
        ((x0, x1), (y0, y1)), (nx, ny) = self.ranges, self.shape
        rows = plane_tiles(self.point.n + self.point.transient, np.linspace(x0, x1, nx),
                           np.linspace(y0, y1, ny))
        self.tiles = [t for row in rows for t in row]
        self.per_row, self.parts, self.seconds = len(rows[0]), [], 0.0
        return self._tile(0)

    def _tile(self, index: int) -> Tile:
        (xs, ys), (xname, yname) = self.tiles[index], self.names
        return Tile(self.run, self.level, index, self.point, xname, xs, yname, ys)
