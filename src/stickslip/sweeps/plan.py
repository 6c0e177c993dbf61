"""The plan of a sweep: the checked grid and every fixed setting, all a worker needs
(picklable), and the spec that makes a store's numbers what they are."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass

import numpy as np

from ..analysis.classify import EXPONENT_TOL, PERIOD_TOL
from ..analysis.attractors import BYTES_PER_START, GRID_CELLS, check_starts
from ..analysis.parameters import (PARAMETERS, iter_oscillators_along, oscillators_along,
                                   values_of)
from ..core import _runner as R
from ..core.backend import check_backend
from ..core.maps import pack_rows
from ..core.model import CHECKED_TOGETHER, Oscillator

AXES = PARAMETERS               # sweepable Oscillator fields (and "amplitudes[k]", "phases[k]")
_INT_AXES = ("M", "N")
VARIABLES = ("lyapunov", "lyapunov_error", "period", "motion", "last_x")
#: with starts=k: the attractors the k starts of a point reach (analysis.attractors)
MULTISTART = ("n_attractors", "largest_basin")
MULTISTART_ATTRS = {
    "n_attractors": {"long_name": "number of distinct attractors the point's starts reach "
                                  "(-1: not computed)", "units": "1"},
    "largest_basin": {"long_name": "share of the point's starts on its most frequent "
                                   "attractor", "units": "1"}}
MAX_PERIOD = 64                  # longest period looked for (window of 2*64+1 points)
DEFAULT_CHUNK = 64               # points per axis in a chunk
BATCH_BYTES = 64 * 2**20         # orbit tails of one batch of a chunk's rows
_DTYPES = {"lyapunov": "f8", "lyapunov_error": "f8", "period": "i4", "motion": "i1",
           "last_x": "f8", "n_attractors": "i2", "largest_basin": "f8"}
_FILL = {"lyapunov": math.nan, "lyapunov_error": math.nan, "period": -1, "motion": -1,
         "last_x": math.nan, "n_attractors": -1, "largest_basin": math.nan}
_FORMAT = 1                      # layout version of the store


def _need(module: str):
    try:
        return __import__(module)
    except ImportError as e:      # part of the default install: a broken environment
        raise ModuleNotFoundError(f"stickslip.sweep needs {module}, which is not installed: "
                                  f"pip install {module}", name=module) from e


# -- the plan: everything a worker needs, picklable -----------------------------------------
@dataclass(frozen=True)
class _Plan:
    base: Oscillator
    names: tuple          # grid keys: Oscillator fields or "amplitudes[k]" / "phases[k]"
    dims: tuple           # their dimension names ("amplitudes_k" for a harmonic)
    values: tuple
    chunks: tuple
    n: int
    transient: int
    x0: float
    v0: float | None
    t0: float
    max_period: int
    s_cap: float
    url: str
    storage_options: dict | None
    backend: str = "cpu"  # core.backend; not in spec(): both give the same numbers to rounding
    starts: int | tuple | None = None   # k random starts a point, or fixed (x0, v0, t0) rows
    seed: int = 0                       # of the random starts

    @property
    def variables(self) -> tuple:
        """The variables of the store: MULTISTART too when the plan has starts."""
        return VARIABLES + MULTISTART if self.starts is not None else VARIABLES

    @property
    def shape(self) -> tuple:
        return tuple(len(v) for v in self.values)

    @property
    def nblocks(self) -> tuple:
        return tuple(-(-s // c) for s, c in zip(self.shape, self.chunks))

    def slices(self, block) -> tuple:
        return tuple(slice(b * c, min((b + 1) * c, s))
                     for b, c, s in zip(block, self.chunks, self.shape))

    def rows(self, block, points) -> np.ndarray:
        """Kernel parameter rows of the points of a chunk at these flat (C order) indices."""
        return pack_rows(self.oscillators(block, points))

    def oscillators(self, block, points) -> list:
        """The Oscillators of the points of a chunk at these flat (C order) indices."""
        axes = [v[s] for v, s in zip(self.values, self.slices(block))]
        where = np.unravel_index(points, [len(a) for a in axes])
        return [self._at([a[i] for a, i in zip(axes, ix)]) for ix in zip(*where)]

    def _at(self, point) -> Oscillator:
        plain = _coprime(self.base, {k: _py(k, x) for k, x in zip(self.names, point)
                                     if k in AXES})
        if any(pair <= set(self.names) for pair in CHECKED_TOGETHER):
            osc = self.base.replace(**plain)        # these axes are checked at each point
        else:                                       # each value passed _check_grid alone
            osc = self.base._prechecked(**plain)
        for k, x in zip(self.names, point):
            if k not in AXES:                 # a harmonic of a general forcing
                osc = oscillators_along(osc, k, [x])[1][0]
        return osc

    @property
    def keep(self) -> int:
        """Points kept per orbit: the period window and the derivatives of the last half
        (counts n//2 + 1 .. n of the running mean, the window of stickslip.lyapunov)."""
        return max(1, min(self.n, 2 * self.max_period + 1), self.n - self.n // 2 - 1)

    @property
    def per_batch(self) -> int:
        """Rows in one kernel call: BATCH_BYTES of orbit tails (5 float64 arrays a row).
        Large batches pay off: cores idle at the end of each while its last rows finish
        (about 0.1 core-second a batch on the map of benchmarks/bench_sweep.py)."""
        return max(64, BATCH_BYTES // (5 * 8 * self.keep))

    def spec(self) -> dict:
        """What makes the store's numbers what they are (the grid values are checked apart)."""
        fixed = {k: v for k, v in self.base.params().items() if k not in self.names}
        return json.loads(json.dumps({
            "stickslip_sweep": _FORMAT, "axes": list(self.names), "chunks": list(self.chunks),
            "n": self.n, "transient": self.transient, "x0": self.x0,
            "v0": "belt speed (stuck)" if self.v0 is None else self.v0, "t0": self.t0,
            "max_period": self.max_period, "period_tol": PERIOD_TOL,
            "exponent_tol": EXPONENT_TOL, "s_cap": self.s_cap, **fixed,
            **self._coprime_note(), **self._starts_note()}))

    def _starts_note(self) -> dict:
        """starts and their seed (none: no entry, so that stores without starts keep the
        spec they always had)."""
        if self.starts is None:
            return {}
        return {"starts": self.starts if isinstance(self.starts, int) else
                [list(s) for s in self.starts], "starts_seed": self.seed}

    def _coprime_note(self) -> dict:
        """The points computed with M/N in lowest terms (see _coprime); none: no entry, so
        that stores of grids without such points keep the spec they always had."""
        pairs = reduced_ratios(self.base, self.names, self.values)
        if not pairs:
            return {}
        return {"coprime_reduced": "; ".join(pairs),
                "coprime_rule": "a point whose M and N share a factor g is computed as "
                "M/g, N/g: the same forcing, map phase over its shortest period"}


def _py(name, x):
    return int(x) if name in _INT_AXES else float(x)


def _coprime(base: Oscillator, plain: dict) -> dict:
    """A grid point's plain values with M/N in lowest terms: where M and N (from the grid or
    the fixed parameters) share a factor g, the point is computed as M/g, N/g, the same
    forcing u0 cos(eta tau) + u0 cos((M/N) eta tau), its map phase taken over the shortest
    forcing period 2 pi (N/g)/eta.  Points with coprime M, N are left as they are."""
    if "M" not in plain and "N" not in plain:
        return plain
    m, n = plain.get("M", base.M), plain.get("N", base.N)
    g = math.gcd(m, n)
    return plain if g == 1 else {**plain, "M": m // g, "N": n // g}


def reduced_ratios(base: Oscillator, names, values) -> list[str]:
    """The grid's M/N pairs that share a factor, each with the ratio computed instead
    ("3/3 -> 1/1"); empty when M and N are not grid axes or always coprime."""
    if "M" not in names and "N" not in names:
        return []
    ms = values[names.index("M")] if "M" in names else [base.M]
    ns = values[names.index("N")] if "N" in names else [base.N]
    return [f"{m}/{n} -> {m // g}/{n // g}" for m in ms for n in ns
            if (g := math.gcd(int(m), int(n))) > 1]


# -- checking the call ------------------------------------------------------------------------
def _check_grid(osc: Oscillator, grid) -> tuple[tuple, tuple, tuple]:
    """(names, dims, values) of the grid axes, each value checked alone on osc."""
    if not isinstance(grid, dict) or not grid:
        raise ValueError("grid must be a non-empty dict {parameter: 1-D values}, e.g. "
                         "{'eta': np.linspace(0.5, 3, 500)}")
    names, dims, values = [], [], []
    for name, vals in grid.items():
        # M and N are checked against the other one = 1: a shared factor is reduced at each
        # point (_coprime), not refused
        on = osc.replace(**{({"M", "N"} - {name}).pop(): 1}) if name in _INT_AXES else osc
        try:                       # the parameter checks of bifurcation(), one axis at a time
            dim, oscs = iter_oscillators_along(on, name, vals)
            arr = values_of(oscs, name)         # one Oscillator alive at a time
        except ValueError as e:
            raise ValueError(f"grid axis {name!r}: {e}") from None
        if len(np.unique(arr)) != len(arr):
            raise ValueError(f"grid axis {name!r}: values must not repeat")
        names.append(name)
        dims.append(dim)
        values.append(arr.astype(np.int64 if name in _INT_AXES else np.float64))
    if len(set(dims)) != len(dims):
        raise ValueError(f"grid axes must differ; got {names}")
    return tuple(names), tuple(dims), tuple(values)


def _check_chunks(chunks, shape) -> tuple:
    if chunks is None:
        chunks = DEFAULT_CHUNK
    if isinstance(chunks, (int, np.integer)) and not isinstance(chunks, bool):
        chunks = (chunks,) * len(shape)
    chunks = tuple(chunks)
    if len(chunks) != len(shape):
        raise ValueError(f"chunks must have one entry per grid axis ({len(shape)}); got {chunks}")
    out = tuple(R.check_count(f"chunks[{i}]", c) for i, c in enumerate(chunks))
    return tuple(min(c, s) for c, s in zip(out, shape))


def _global_s_cap(osc, names, values) -> float:
    """One search cap for the whole grid (the largest any point would use), so a point's
    numbers never depend on which chunk it is in."""
    eta = values[names.index("eta")].min() if "eta" in names else osc.eta
    big_n = values[names.index("N")].max() if "N" in names else osc.N
    return R.s_cap(osc.replace(eta=float(eta), N=int(big_n), M=1))


def _store_url(store) -> str:
    """A local path (or file:// URL) made absolute: Dask workers resolve a relative path in
    their own working folder, not in the client's.  Other URLs as given."""
    url = os.fspath(store)
    if "://" not in url:
        return os.path.abspath(os.path.expanduser(url))
    if url.startswith("file://"):
        return "file://" + os.path.abspath(os.path.expanduser(url[len("file://"):]))
    return url


def check_store(store, what: str = "a path or fsspec URL string"):
    """``store`` where it is a path (text or os.PathLike), else a ValueError naming it."""
    if not isinstance(store, (str, os.PathLike)):
        raise ValueError(f"store must be {what}; got {store!r}")
    return store


def _make_plan(osc, grid, n, transient, store, chunks, x0, v0, t0, max_period,
               storage_options, backend="cpu", starts=None, seed=0) -> _Plan:
    osc = R.check_oscillator(osc)
    backend = check_backend(backend, here=False)      # where it runs: see sweep()
    names, dims, values = _check_grid(osc, grid)
    R.start_state(osc, x0, v0, t0)            # checks x0, v0, t0
    store = _store_url(check_store(store))
    if store.startswith("file://"):      # fsspec's local files: make the folders
        storage_options = {"auto_mkdir": True, **(storage_options or {})}
    return _checked_size(_Plan(base=osc, names=names, dims=dims, values=values,
                 chunks=_check_chunks(chunks, tuple(len(v) for v in values)),
                 n=R.check_count("n", n), transient=R.check_count("transient", transient, lo=0),
                 x0=float(x0), v0=None if v0 is None else float(v0), t0=float(t0),
                 max_period=R.check_count("max_period", max_period),
                 s_cap=_global_s_cap(osc, names, values), url=store,
                 storage_options=storage_options, backend=backend,
                 starts=_check_starts(osc, starts, seed),
                 seed=R.check_count("seed", seed, lo=0, hi=2**63 - 1)))


def _checked_size(plan: _Plan) -> _Plan:
    """The plan, refused up front beyond the size limits (core._runner.check_size).  Work:
    that of one chunk, the unit a resumed sweep recomputes ((1 + k) (n + transient)
    breakaways a point with k starts; the whole grid may be larger, it resumes chunk by
    chunk and spreads over a cluster).  Memory: two batches of orbit tails and, with
    starts, one point's k whole tails, their cells of the circle grid (attractors.
    GRID_CELLS, 2 a cell) and their starts (attractors.BYTES_PER_START)."""
    k = 0 if plan.starts is None else plan.starts if isinstance(plan.starts, int) \
        else len(plan.starts)
    batch = min(plan.per_batch, math.prod(plan.chunks)) * 5 * 8 * plan.keep
    held = 2 * batch + k * (5 * 8 * plan.n + 2 * GRID_CELLS + BYTES_PER_START)
    R.check_size("starts" if k else "chunks (with n and transient)", held,
                 math.prod(plan.chunks) * (1 + k) * (plan.n + plan.transient))
    return plan


def _check_starts(osc, starts, seed):
    """None, k >= 1 (k seeded random starts at each point, attractors.random_starts of the
    point's oscillator), or fixed (x0, v0, t0) rows as a tuple (picklable, comparable)."""
    if starts is None:
        return None
    if isinstance(starts, (int, np.integer)) and not isinstance(starts, bool):
        return R.check_count("starts", starts)
    return tuple(map(tuple, check_starts(osc, starts, seed).tolist()))
