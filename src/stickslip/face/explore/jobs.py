"""Computing off the server's event loop, newest request first.

Each view of a page owns a :class:`Latest`: a request runs in a worker thread (the kernels
release the GIL, so the event loop keeps serving); a request made while one runs waits,
replacing any request that waited before it (stale work is never started); a result that
is stale when it arrives (a newer request was made meanwhile) is dropped.  So at most one
running and one waiting request per view, whatever the user does.

The heavy views (diagrams, planes: all cores through the batch kernel) share one worker
thread for the whole server, the orbit views another: two pages never run two batch
kernels at once.
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

__all__ = ["Latest", "Outcome", "HEAVY", "LIGHT"]

HEAVY = ThreadPoolExecutor(max_workers=1, thread_name_prefix="stickslip-explore-heavy")
LIGHT = ThreadPoolExecutor(max_workers=1, thread_name_prefix="stickslip-explore-light")


@dataclass(frozen=True)
class Outcome:
    """What a request gave: ``value`` or ``error`` (its message), after ``seconds``;
    ``ticket`` numbers the requests of one Latest."""
    ticket: int
    value: object = None
    error: str | None = None
    seconds: float = 0.0


class Latest:
    """Run the newest request of one view; ``deliver(outcome)`` is called (in the worker
    thread: hand it to the event loop) for every request that is still the newest when
    it finishes."""

    def __init__(self, pool: ThreadPoolExecutor, deliver):
        self._pool, self._deliver = pool, deliver
        self._lock = threading.Lock()
        self._ticket = 0
        self._running = False
        self._waiting = None

    def submit(self, fn, *args) -> int:
        """Request fn(*args); returns its ticket."""
        with self._lock:
            self._ticket += 1
            job = (self._ticket, fn, args)
            if self._running:
                self._waiting = job          # replaces an older waiting request
                return self._ticket
            self._running = True
        self._pool.submit(self._run, job)
        return job[0]

    def cancel(self) -> None:
        """Drop the waiting request, and the running one's result."""
        with self._lock:
            self._ticket += 1
            self._waiting = None

    @property
    def newest(self) -> int:
        return self._ticket

    def _run(self, job):
        while job is not None:
            ticket, fn, args = job
            t = time.perf_counter()
            try:
                outcome = Outcome(ticket, value=fn(*args), seconds=time.perf_counter() - t)
            except (ValueError, FloatingPointError, MemoryError) as e:
                outcome = Outcome(ticket, error=str(e), seconds=time.perf_counter() - t)
            except Exception as e:           # the page shows it; the server keeps serving
                outcome = Outcome(ticket, error=f"{type(e).__name__}: {e}",
                                  seconds=time.perf_counter() - t)
            try:
                if ticket == self._ticket:
                    self._deliver(outcome)
            except Exception:                # a closed page: nothing to show it in
                pass
            with self._lock:
                job, self._waiting = self._waiting, None
                if job is None:
                    self._running = False
