"""Parameter-plane sweeps: the map at every point of a grid, streamed to a chunked Zarr store.

For every grid point p (axes: any Oscillator fields, or harmonics of a general forcing, as
in :func:`stickslip.bifurcation`) the stick-to-slip map H is
iterated n times after `transient` discarded breakaways, from the same start state, with
the engine's batch kernel (:func:`stickslip.core.maps.map_batch`).  Per point the store holds

    lyapunov        A = (1/n) sum ln|H'(phi_i)| (eq. 21), nan where the map stopped early;
    lyapunov_error  half the spread of the running mean over the last half of the iterates
                    (the convergence estimate of :func:`stickslip.lyapunov`);
    period          smallest return period of H over the last 2 max_period + 1 points
                    (:func:`stickslip.analysis.classify.detect_period`), 0 when none, -1 not computed;
    motion          :func:`stickslip.analysis.classify.classify_motion` label, a string in
                    the store and in the Dataset returned ("" where not computed);
    last_x          position of the last breakaway (eq. 19).

Guarantees.  Each point depends only on its own parameters and the fixed settings (start
state, n, transient, one search cap s_cap for the whole grid), never on its neighbours,
so results are bit-identical whatever the chunk shape, the number of workers or where the
chunks run.  A chunk is written data first and then its cell of the ``_progress/done``
array (bookkeeping in a subgroup that ``xarray.open_zarr`` does not show; one
object per chunk, written last): a chunk interrupted while being written is not marked
and is computed again, so re-running the same call after a kill resumes.  A store made with
other parameters is refused.  Memory stays flat: a chunk is computed in row batches of
at most BATCH_BYTES of orbit tails, and written before the next one (a local sweep holds
two batches' arrays: it prepares the next batch and finishes the last while the kernel
runs).
"""

from __future__ import annotations

import sys

import numpy as np

from ..analysis.orbits.find import _differs
from ..core.backend import check_backend
from ..core.model import Oscillator
from ..core.system import System
from .execute import _Progress, _run_dask, _run_local
from .plan import MAX_PERIOD, _make_plan
from .store import _prepare_store, done_marks, open_sweep
from .system import system_sweep

__all__ = ["sweep"]


def _system(system, grid, n, transient, store, chunks, client, x0, v0, t0, max_period,
            progress, storage_options, backend, starts, seed, q0, section, contact):
    """sweep for a System: the Oscillator-only arguments refused, then ``system_sweep``."""
    for name, value, default in (("x0", x0, 0.0), ("max_period", max_period, MAX_PERIOD),
                                 ("progress", progress, None),
                                 ("storage_options", storage_options, None),
                                 ("backend", backend, "cpu"), ("starts", starts, None),
                                 ("seed", seed, 0)):
        if _differs(value, default):
            raise ValueError(f"{name} is for an Oscillator's sweep; a System's starts "
                             f"from q0, v0, t0 on the CPU, to a local store")
    return system_sweep(system, grid, n, transient, store, chunks, client, q0=q0, v0=v0,
                        t0=t0, section=section, contact=contact)


def sweep(osc: Oscillator, grid: dict, n: int = 2000, transient: int = 500,
          store="map.zarr", chunks=None, client=None, *, x0=0.0, v0=None, t0=0.0,
          max_period: int = MAX_PERIOD, progress: bool | None = None,
          storage_options: dict | None = None, backend: str = "cpu", starts=None,
          seed: int = 0, q0=None, section: str = "strobe", contact: int = 0):
    """The map over a parameter grid, streamed to a Zarr store; returns its Dataset.

    Parameters
    ----------
    osc : Oscillator
        The fixed parameters.
    grid : dict {parameter: 1-D values}
        The axes, in this order: Oscillator fields (AXES; M, N integers) or, for a general
        forcing, "amplitudes[k]" / "phases[k]" (dims "amplitudes_k" ...), each value checked
        as bifurcation() checks it.  M and N need not be coprime across the grid: a point
        whose M and N share a factor g (e.g. M = 3 at N = 3) is computed as M/g, N/g, the
        same forcing with the map phase over its shortest period 2 pi (N/g)/eta; the store
        lists such points in its ``coprime_reduced`` attribute ("3/3 -> 1/1; ...").
    n, transient : int
        Map iterates used per point (exponent over all n) after `transient` discarded ones.
    store : str or path
        A local path or any fsspec URL (``storage_options`` for its filesystem).  A local
        path is made absolute here, so that Dask workers find the same folder; a store
        that is a file or a folder of other data is refused (ValueError).
    chunks : int or tuple, optional
        Points per axis in a chunk, the unit of work and of resumption (default 64; a store
        keeps the chunks it was made with).
    client : distributed.Client, optional
        None: all cores of this machine, no server.  A client: chunks go to its cluster,
        whose workers compute them and write them to the store (so it must be reachable
        from them: checked on every worker before any chunk is sent, ValueError naming the
        store and what a worker finds).  Each task uses its worker's share of the host's
        cores.
    x0, v0, t0 : the start of every point (default stuck on the belt at x = 0, tau = 0).
    max_period : longest map period looked for (window of the last 2 max_period + 1 points).
    progress : bool, optional
        A bar of chunks done and time left on stderr (default: when stderr is a terminal).
    starts, seed : multistability (issue 13).  starts = k >= 1: k starts at every point,
        seeded random (``analysis.attractors.random_starts`` of the point's oscillator and
        ``seed``), or an (k, 3) array of fixed (x0, v0, t0); the store gains n_attractors
        (distinct attractors they reach, identified as :func:`stickslip.attractors` does)
        and largest_basin (share of the k starts on the most frequent one).  The other
        variables still come from the start x0, v0, t0, bit for bit as without starts.
    backend : "cpu" or "cuda" (``core.backend``): where each batch of a chunk's points runs,
        here or on every worker of the client (each checks that it has a GPU; an error,
        never a fallback).  Not yet measured on a GPU: a batch holds 64 MiB of orbit tails
        (about 1700 points at n = 2000), which may leave much of a GPU idle.

    Returns
    -------
    xarray.Dataset (lazy, from the store) with the variables of the module docstring over
    the grid dims; attributes: every fixed parameter and setting, chunks_done/chunks_total.

    Re-running the same call resumes: chunks marked done are kept, the others computed.
    Ctrl-C (or a kill) loses only the chunks in progress.

    For a :class:`~stickslip.System`: the grid's axes are parameter paths
    ("forcing[0].frequency", "contacts[1].belt", ...), the start (q0, v0, t0), the map
    that of ``section`` ("strobe" or "breakaway" of ``contact``), n and transient its
    iterates; the store holds lyapunov (largest, per unit time), lyapunov_error, period
    and motion (:mod:`.system`; local store path, CPU).
    """
    if isinstance(osc, System):
        return _system(osc, grid, n, transient, store, chunks, client, x0, v0, t0,
                       max_period, progress, storage_options, backend, starts, seed, q0,
                       section, contact)
    if client is None:
        check_backend(backend)
    plan = _make_plan(osc, grid, n, transient, store, chunks, x0, v0, t0, max_period,
                      storage_options, backend, starts, seed)
    plan, group = _prepare_store(plan, chunks is not None)
    done = done_marks(group)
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
