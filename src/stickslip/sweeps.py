"""Parameter-plane sweeps: the map at every point of a grid, streamed to a chunked Zarr store.

For every grid point p (axes: any Oscillator fields, or harmonics of a general forcing, as
in :func:`stickslip.bifurcation`) the stick-to-slip map H is
iterated n times after `transient` discarded breakaways, from the same start state, with
the engine's batch kernel (:func:`stickslip.maps.map_batch`).  Per point the store holds

    lyapunov        A = (1/n) sum ln|H'(phi_i)| (eq. 21), nan where the map stopped early;
    lyapunov_error  half the spread of the running mean over the last half of the iterates
                    (the convergence estimate of :func:`stickslip.lyapunov`);
    period          smallest return period of H over the last 2 max_period + 1 points
                    (:func:`stickslip.classify.detect_period`), 0 when none, -1 not computed;
    motion          :func:`stickslip.classify.classify_motion` label (int8 code in the store,
                    CF flag_values/flag_meanings; strings in the Dataset returned);
    last_x          position of the last breakaway (eq. 19).

Guarantees.  Each point depends only on its own parameters and the fixed settings (start
state, n, transient, one search cap s_cap for the whole grid), never on its neighbours,
so results are bit-identical whatever the chunk shape, the number of workers or where the
chunks run.  A chunk is written data first and then its cell of the ``done`` array (one
object per chunk, written last): a chunk interrupted while being written is not marked
and is computed again, so re-running the same call after a kill resumes.  A store made with
other parameters is refused.  Memory stays flat: a chunk is computed in row batches of
at most BATCH_BYTES of orbit tails, and written before the next one (a local sweep holds
two batches' arrays: it prepares the next batch and finishes the last while the kernel
runs).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import sys
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numba
import numpy as np

from . import _runner as R
from .parameters import PARAMETERS, oscillators_along, values_of
from .classify import EXPONENT_TOL, MOTIONS, PERIOD_TOL, classify_motion, detect_period
from .maps import BatchRun, pack_rows
from .model import CHECKED_TOGETHER, Oscillator

__all__ = ["sweep", "open_sweep", "AXES", "VARIABLES", "MAX_PERIOD"]

AXES = PARAMETERS               # sweepable Oscillator fields (and "amplitudes[k]", "phases[k]")
_INT_AXES = ("M", "N")
VARIABLES = ("lyapunov", "lyapunov_error", "period", "motion", "last_x")
MAX_PERIOD = 64                  # longest period looked for (window of 2*64+1 points)
DEFAULT_CHUNK = 64               # points per axis in a chunk
BATCH_BYTES = 64 * 2**20         # orbit tails of one batch of a chunk's rows
_DTYPES = {"lyapunov": "f8", "lyapunov_error": "f8", "period": "i4", "motion": "i1",
           "last_x": "f8"}
_FILL = {"lyapunov": math.nan, "lyapunov_error": math.nan, "period": -1, "motion": -1,
         "last_x": math.nan}
_FORMAT = 1                      # layout version of the store


def _need(module: str):
    try:
        return __import__(module)
    except ImportError as e:      # pragma: no cover - depends on the installation
        raise ImportError(f"stickslip.sweep needs {module}: pip install 'stickslip[sweep]'") from e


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
        axes = [v[s] for v, s in zip(self.values, self.slices(block))]
        where = np.unravel_index(points, [len(a) for a in axes])
        return pack_rows([self._at([a[i] for a, i in zip(axes, ix)]) for ix in zip(*where)])

    def _at(self, point) -> Oscillator:
        plain = {k: _py(k, x) for k, x in zip(self.names, point) if k in AXES}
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
            "exponent_tol": EXPONENT_TOL, "s_cap": self.s_cap, **fixed}))


def _py(name, x):
    return int(x) if name in _INT_AXES else float(x)


# -- checking the call ------------------------------------------------------------------------
def _check_grid(osc: Oscillator, grid) -> tuple[tuple, tuple, tuple]:
    """(names, dims, values) of the grid axes, each value checked alone on osc."""
    if not isinstance(grid, dict) or not grid:
        raise ValueError("grid must be a non-empty dict {parameter: 1-D values}, e.g. "
                         "{'eta': np.linspace(0.5, 3, 500)}")
    names, dims, values = [], [], []
    for name, vals in grid.items():
        try:                       # the parameter checks of bifurcation(), one axis at a time
            dim, oscs = oscillators_along(osc, name, vals)
        except ValueError as e:
            raise ValueError(f"grid axis {name!r}: {e}") from None
        arr = values_of(oscs, name)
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


def _make_plan(osc, grid, n, transient, store, chunks, x0, v0, t0, max_period,
               storage_options) -> _Plan:
    osc = R.check_oscillator(osc)
    names, dims, values = _check_grid(osc, grid)
    R.start_state(osc, x0, v0, t0)            # checks x0, v0, t0
    if not isinstance(store, (str, os.PathLike)):
        raise ValueError(f"store must be a path or fsspec URL string; got {store!r}")
    if os.fspath(store).startswith("file://"):      # fsspec's local files: make the folders
        storage_options = {"auto_mkdir": True, **(storage_options or {})}
    return _Plan(base=osc, names=names, dims=dims, values=values,
                 chunks=_check_chunks(chunks, tuple(len(v) for v in values)),
                 n=R.check_count("n", n), transient=R.check_count("transient", transient, lo=0),
                 x0=float(x0), v0=None if v0 is None else float(v0), t0=float(t0),
                 max_period=R.check_count("max_period", max_period),
                 s_cap=_global_s_cap(osc, names, values), url=os.fspath(store),
                 storage_options=storage_options)


# -- computing one chunk ----------------------------------------------------------------------
def _last_finite(x: np.ndarray) -> np.ndarray:
    ok = np.isfinite(x)
    idx = np.where(ok.any(axis=1), x.shape[1] - 1 - np.argmax(ok[:, ::-1], axis=1), 0)
    return np.where(ok.any(axis=1), x[np.arange(len(x)), idx], math.nan)


def _variables(plan: _Plan, orb) -> dict:
    exponent, error = orb.exponents_with_error(plan.n)
    window = min(plan.keep, 2 * plan.max_period + 1)
    period = detect_period(orb.phi[:, -window:], plan.max_period)
    motion = classify_motion(period, exponent, error, orb.reasons())
    return {"lyapunov": exponent, "lyapunov_error": error, "period": period,
            "motion": np.array([MOTIONS.index(m) for m in motion]),
            "last_x": _last_finite(orb.x)}


def _interleaved(m: int, threads: int) -> np.ndarray:
    """Order of a batch's rows so that each thread's contiguous share of the parallel loop
    (under Numba's default static split) holds every threads-th point: neighbouring points
    cost alike, so the shares even out (redundant, and harmless, under dynamic scheduling).
    The order never changes a row's numbers."""
    return np.concatenate([np.arange(t, m, threads) for t in range(threads)])


class _Chunk:
    """The variables of one chunk, filled in batch by batch."""

    def __init__(self, plan: _Plan, block):
        self.block = block
        self.shape = tuple(s.stop - s.start for s in plan.slices(block))
        self.flat = {v: np.empty(math.prod(self.shape), _DTYPES[v]) for v in VARIABLES}
        self.missing = math.prod(self.shape)

    def add(self, points, part: dict) -> bool:
        """Store a batch's variables; True once the chunk is complete."""
        for v in VARIABLES:
            self.flat[v][points] = part[v]
        self.missing -= len(points)
        return self.missing == 0

    def result(self) -> dict:
        return {v: a.reshape(self.shape) for v, a in self.flat.items()}


@dataclass
class _Batch:
    """Points of one chunk computed in one kernel call (memory stays flat)."""
    chunk: _Chunk
    points: np.ndarray          # flat indices in the chunk, in kernel row order
    run: BatchRun | None = None
    out: list | None = None     # the orbit arrays lent to run


def _batches(plan: _Plan, block, threads: int):
    chunk = _Chunk(plan, block)
    size = math.prod(chunk.shape)
    for i in range(0, size, plan.per_batch):
        yield _Batch(chunk, i + _interleaved(min(plan.per_batch, size - i), threads))


class _BatchSteps:
    """The Python steps around a batch's kernel call, which lend its orbit arrays on to
    the next batch: fresh ones, page-faulted in at every batch, cost as much as the rest of
    a batch's Python work."""

    def __init__(self, plan: _Plan):
        self.shape = (min(plan.per_batch, math.prod(plan.chunks)), plan.keep)
        self.free = []

    def prepare(self, plan: _Plan, batch: _Batch) -> _Batch:
        """Rows, start states and orbit arrays of a batch, ready for run.compute()."""
        rows = plan.rows(batch.chunk.block, batch.points)
        batch.out = self.free.pop() if self.free else [np.empty(self.shape) for _ in range(5)]
        batch.run = BatchRun(rows, plan.n, plan.transient,
                             R.start_states(rows, plan.x0, plan.v0, plan.t0), keep=plan.keep,
                             s_cap=plan.s_cap, out=batch.out)
        return batch

    def finish(self, plan: _Plan, batch: _Batch) -> bool:
        """The variables of a computed batch into its chunk (True: the chunk is complete),
        and its orbit arrays back for the next batch."""
        part = _variables(plan, batch.run.orbits())
        self.free.append(batch.out)
        batch.run = batch.out = None
        return batch.chunk.add(batch.points, part)


def _compute_chunk(plan: _Plan, block) -> dict:
    """All variables of one chunk, shaped like the chunk, batch after batch in this thread."""
    steps = _BatchSteps(plan)
    for batch in _batches(plan, block, numba.get_num_threads()):
        steps.prepare(plan, batch).run.compute()
        steps.finish(plan, batch)
    return batch.chunk.result()


def _write_chunk(group, plan: _Plan, block, result: dict) -> None:
    sl = plan.slices(block)
    for v in VARIABLES:
        group[v][sl] = result[v]
    group["done"][tuple(block)] = 1          # last: marks the chunk as finished


def _open_group(plan: _Plan, mode: str):
    zarr = _need("zarr")
    return zarr.open_group(plan.url, mode=mode, storage_options=plan.storage_options)


def _chunk_task(plan: _Plan, block, host_threads: dict) -> tuple:
    """A Dask task: compute one chunk on the worker and write it to the store there.

    The kernel gets this worker's share of its host's cores (cores / Dask threads on the
    host), so that worker processes side by side do not oversubscribe the cores."""
    from distributed import get_worker
    from distributed.comm import get_address_host
    worker = get_worker()
    threads = host_threads.get(get_address_host(worker.address), worker.state.nthreads)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    numba.set_num_threads(max(1, min(numba.config.NUMBA_NUM_THREADS, cores // max(threads, 1))))
    _write_chunk(_open_group(plan, "r+"), plan, block, _compute_chunk(plan, block))
    return tuple(block)


# -- the store ----------------------------------------------------------------------------------
def _create_store(plan: _Plan):
    zarr = _need("zarr")
    group = zarr.open_group(plan.url, mode="w-", storage_options=plan.storage_options)
    for dim, vals in zip(plan.dims, plan.values):
        a = group.create_array(dim, shape=vals.shape, dtype=vals.dtype, chunks=vals.shape,
                               dimension_names=[dim])
        a[:] = vals
    for v in VARIABLES:
        a = group.create_array(v, shape=plan.shape, dtype=_DTYPES[v], chunks=plan.chunks,
                               fill_value=_FILL[v], dimension_names=list(plan.dims))
        if v == "motion":
            a.attrs.update(flag_values=list(range(len(MOTIONS))),
                           flag_meanings=" ".join(m.replace(" ", "_") for m in MOTIONS),
                           comment="-1: not computed")
    group.create_array("done", shape=plan.nblocks, dtype="u1", chunks=(1,) * len(plan.shape),
                       fill_value=0, dimension_names=[f"chunk_{k}" for k in plan.dims])
    from . import __version__
    # written last: a store without these attributes is incomplete
    group.attrs.update(plan.spec(), stickslip_version=__version__)
    with warnings.catch_warnings():   # "consolidated metadata is not in the v3 spec": fine
        warnings.simplefilter("ignore")
        zarr.consolidate_metadata(group.store)
    return group


def _check_store(group, plan: _Plan) -> None:
    have = dict(group.attrs)
    if "stickslip_sweep" not in have:
        raise ValueError(f"store {plan.url!r} exists but is not a complete stickslip sweep "
                         "store (another program's data, or interrupted while being created): "
                         "remove it or choose another store")
    want = plan.spec()
    diff = [f"{k}={have.get(k)!r} there, {want.get(k)!r} here"
            for k in sorted(set(want) | set(have)) if k != "stickslip_version"
            and have.get(k) != want.get(k)]
    for dim, vals in zip(plan.dims, plan.values):
        if dim not in group or not (group[dim].shape == vals.shape
                                    and np.array_equal(group[dim][...], vals)):
            diff.append(f"the {dim} values differ")
    if diff:
        raise ValueError(f"store {plan.url!r} was made with other parameters ("
                         + "; ".join(diff) + "): use another store, or remove it to start over")


def _prepare_store(plan: _Plan, chunks_given: bool):
    """Open the store to resume it (checked against the plan), or create it."""
    zarr = _need("zarr")
    try:
        group = zarr.open_group(plan.url, mode="r+", storage_options=plan.storage_options)
    except FileNotFoundError:
        return plan, _create_store(plan)
    if not chunks_given and "chunks" in group.attrs:     # resume with the store's chunks
        plan = dataclasses.replace(plan, chunks=_check_chunks(group.attrs["chunks"], plan.shape))
    _check_store(group, plan)
    return plan, group


def _decode_motion(codes):
    return np.asarray(MOTIONS + ("",))[codes]     # -1 (not computed) -> ""


def open_sweep(store, storage_options: dict | None = None):
    """The Dataset of a sweep store, lazily (dask) read: grid axes as coordinates, fixed
    parameters as attributes, ``motion`` decoded to its labels ("" where not computed)."""
    xr = _need("xarray")
    try:
        ds = xr.open_zarr(os.fspath(store), consolidated=True, storage_options=storage_options)
    except (FileNotFoundError, KeyError, ValueError) as e:
        raise ValueError(f"store {os.fspath(store)!r} cannot be read as a Zarr store: "
                         f"{e}") from None
    if "stickslip_sweep" not in ds.attrs or "done" not in ds:
        raise ValueError(f"store {os.fspath(store)!r} is not a stickslip sweep store")
    done = ds["done"].values
    ds = ds.drop_vars("done")
    codes = ds["motion"]
    ds["motion"] = codes.copy(data=codes.data.map_blocks(_decode_motion, dtype="<U15"))
    ds["motion"].attrs = {"long_name": "kind of motion", "values": list(MOTIONS)}
    ds.attrs["chunks_done"] = int(done.sum())
    ds.attrs["chunks_total"] = int(done.size)
    return ds


# -- running --------------------------------------------------------------------------------------
class _Progress:
    """Chunks done and time left, on stderr (tqdm when it is there)."""

    def __init__(self, total, done, enabled):
        self.bar = None
        if enabled:
            try:
                from tqdm import tqdm
                self.bar = tqdm(total=total, initial=done, unit="chunk", desc="sweep",
                                file=sys.stderr)
            except ImportError:      # pragma: no cover
                pass

    def step(self):
        if self.bar is not None:
            self.bar.update(1)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _run_local(plan, group, todo, bar):
    """Chunk after chunk on all cores, the kernel kept busy: it runs here and releases the
    GIL, while one background thread prepares the next batch (rows, start states) and
    finishes the previous one (exponents, periods, motions, the chunk's write, the bar)."""
    steps = _BatchSteps(plan)
    threads = numba.get_num_threads()      # this thread's: the kernel runs here

    def finish(batch):
        if steps.finish(plan, batch):
            _write_chunk(group, plan, batch.chunk.block, batch.chunk.result())
            bar.step()

    _overlapped((b for block in todo for b in _batches(plan, block, threads)),
                lambda b: steps.prepare(plan, b), lambda b: b.run.compute(), finish)


def _overlapped(items, prepare, compute, finish) -> None:
    """prepare, compute and finish each item, compute in this thread and the others in one
    background thread, overlapped: while item i computes, item i-1 finishes and then item
    i+1 is prepared (at most three items alive; what a finish frees, the next prepare reuses).

    An error in the background is raised here.  On an error or Ctrl-C here, the queued
    background tasks are dropped and the one running ends (a chunk being written is written
    whole, data first and its done mark last) before the exception goes on."""
    pool = ThreadPoolExecutor(1, thread_name_prefix="stickslip-sweep")
    ready = finished = None
    try:
        item = next(items, None)
        ready = None if item is None else pool.submit(prepare, item)
        while ready is not None:
            item = ready.result()
            following = next(items, None)
            ready = None if following is None else pool.submit(prepare, following)
            compute(item)
            if finished is not None:
                finished.result()
            finished = pool.submit(finish, item)
        if finished is not None:
            finished.result()
    except BaseException as e:
        pool.shutdown(wait=True, cancel_futures=True)
        for f in (ready, finished):           # an error there too: say so, do not lose it
            if f is not None and not f.cancelled() and f.exception() not in (None, e):
                e.add_note(f"the sweep's background thread failed too: {f.exception()!r}")
        raise
    pool.shutdown()


def _run_dask(plan, todo, client, bar):
    from distributed import as_completed
    from distributed.comm import get_address_host
    host_threads = {}
    for addr, w in client.scheduler_info()["workers"].items():
        host = get_address_host(addr)
        host_threads[host] = host_threads.get(host, 0) + w["nthreads"]
    futures = [client.submit(_chunk_task, plan, block, host_threads, pure=False)
               for block in todo]
    for fut in as_completed(futures):
        fut.result()                 # re-raises a worker's error here
        bar.step()


def sweep(osc: Oscillator, grid: dict, n: int = 2000, transient: int = 500,
          store="map.zarr", chunks=None, client=None, *, x0=0.0, v0=None, t0=0.0,
          max_period: int = MAX_PERIOD, progress: bool | None = None,
          storage_options: dict | None = None):
    """The map over a parameter grid, streamed to a Zarr store; returns its Dataset.

    Parameters
    ----------
    osc : Oscillator
        The fixed parameters.
    grid : dict {parameter: 1-D values}
        The axes, in this order: Oscillator fields (AXES; M, N integers) or, for a general
        forcing, "amplitudes[k]" / "phases[k]" (dims "amplitudes_k" ...), each value checked
        as bifurcation() checks it.
    n, transient : int
        Map iterates used per point (exponent over all n) after `transient` discarded ones.
    store : str or path
        A local path or any fsspec URL (``storage_options`` for its filesystem).
    chunks : int or tuple, optional
        Points per axis in a chunk, the unit of work and of resumption (default 64; a store
        keeps the chunks it was made with).
    client : distributed.Client, optional
        None: all cores of this machine, no server.  A client: chunks go to its cluster,
        whose workers compute them and write them to the store (so it must be reachable
        from them).  Each task uses its worker's share of the host's cores.
    x0, v0, t0 : the start of every point (default stuck on the belt at x = 0, tau = 0).
    max_period : longest map period looked for (window of the last 2 max_period + 1 points).
    progress : bool, optional
        A bar of chunks done and time left on stderr (default: when stderr is a terminal).

    Returns
    -------
    xarray.Dataset (lazy, from the store) with the variables of the module docstring over
    the grid dims; attributes: every fixed parameter and setting, chunks_done/chunks_total.

    Re-running the same call resumes: chunks marked done are kept, the others computed.
    Ctrl-C (or a kill) loses only the chunks in progress.
    """
    plan = _make_plan(osc, grid, n, transient, store, chunks, x0, v0, t0, max_period,
                      storage_options)
    plan, group = _prepare_store(plan, chunks is not None)
    done = group["done"][...]
    todo = [b for b in np.ndindex(*plan.nblocks) if not done[b]]
    bar = _Progress(done.size, int(done.sum()),
                    sys.stderr.isatty() if progress is None else progress)
    try:
        if client is None:
            _run_local(plan, group, todo, bar)
        else:
            _run_dask(plan, todo, client, bar)
    finally:
        bar.close()
    return open_sweep(plan.url, plan.storage_options)
