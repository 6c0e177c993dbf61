"""Running the chunks of a sweep: on this machine's cores (the kernel overlapped with the
Python work around it) or as tasks on a Dask cluster whose workers write their own chunks."""

from __future__ import annotations

import os
import sys
import time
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
    """Chunks done and time left, on stderr: a tqdm bar in a terminal; when stderr is
    redirected (a log file), a plain line at most every LINE_SECONDS and at the end, never
    the bar's carriage returns."""

    LINE_SECONDS = 30.0

    def __init__(self, total, done, enabled):
        self.bar = None
        self.total, self.done, self.enabled = total, done, enabled
        self.start = self.last = time.monotonic()
        if enabled and sys.stderr.isatty():
            try:
                from tqdm import tqdm
                self.bar = tqdm(total=total, initial=done, unit="chunk", desc="sweep",
                                file=sys.stderr)
            except ImportError:      # pragma: no cover
                pass

    def step(self):
        self.done += 1
        if self.bar is not None:
            self.bar.update(1)
        elif self.enabled:
            now = time.monotonic()
            if now - self.last >= self.LINE_SECONDS or self.done == self.total:
                self.last = now
                print(f"sweep: {self.done}/{self.total} chunks "
                      f"({100 * self.done / max(self.total, 1):.0f} %), "
                      f"{now - self.start:.0f} s", file=sys.stderr, flush=True)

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


def _store_seen(plan: _Plan) -> str:
    """Run on a worker: "" when the store opens there as a sweep store, else what this
    worker finds instead (its host and working folder, which a relative path depends on)."""
    import socket
    try:
        found = "stickslip_sweep" in _open_group(plan, "r").attrs
        what = "a store without the sweep's settings"
    except Exception as e:           # anything that stops the worker opening it
        found, what = False, f"{type(e).__name__}: {e}"
    return "" if found else f"on host {socket.gethostname()} in {os.getcwd()}: {what}"


def _check_reachable(plan: _Plan, client) -> None:
    """ValueError, before any chunk is sent, when a worker cannot open the store that was
    just made here (e.g. a folder only this machine has, or a memory:// store)."""
    seen = client.run(_store_seen, plan)
    blind = {w: s for w, s in seen.items() if s}
    if blind:
        worker, what = next(iter(blind.items()))
        raise ValueError(f"store {plan.url!r} is not reachable from {len(blind)} of "
                         f"{len(seen)} Dask workers (worker {worker} {what}): give a store "
                         "path or URL that every worker can open, e.g. on a shared file "
                         "system")


def _run_dask(plan, todo, client, bar):
    from distributed import as_completed
    from distributed.comm import get_address_host
    _check_reachable(plan, client)
    host_threads = {}
    for addr, w in client.scheduler_info()["workers"].items():
        host = get_address_host(addr)
        host_threads[host] = host_threads.get(host, 0) + w["nthreads"]
    futures = [client.submit(_chunk_task, plan, block, host_threads, pure=False)
               for block in todo]
    for fut in as_completed(futures, loop=client.loop):   # client is not the default one
        fut.result()                 # re-raises a worker's error here
        bar.step()
