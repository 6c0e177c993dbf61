"""Running the chunks of a sweep: on this machine's cores (the kernel overlapped with the
Python work around it) or as tasks on a Dask cluster whose workers write their own chunks."""

from __future__ import annotations

import os
import sys
from concurrent.futures import ThreadPoolExecutor

import numba

from .compute import _batches, _BatchSteps, _compute_chunk
from .plan import _Plan
from .store import _open_group, _write_chunk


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
