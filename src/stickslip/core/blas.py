"""One BLAS thread for the duration of a call: :func:`one_blas_thread`.

The n-DOF (System) work calls NumPy/SciPy's linear algebra many times on tiny matrices
(2n x 2n, n <= 20): mode decompositions, saltation and Jacobian products, Newton solves,
QR steps.  On such sizes a second OpenBLAS thread does no useful work, but the pool's
threads spin-wait between calls and compete with the computing thread for the cores; on
a loaded machine the n-DOF paths ran about 4x slower with the default thread count than
with one (docs/benchmarks.md), and the results are bit-identical with one thread.

The decorated entry points therefore limit every loaded BLAS to one thread while they run
and put the previous limits back when they return (also on an exception or Ctrl-C); the
user's own setting outside the call is untouched.  Nested decorated calls (simulate inside
a continuation) only count a depth: the outermost call alone touches the libraries.  The
depth is per Python thread, and only the outermost call of a thread restores what it saw:
OpenBLAS's pool is process-wide and threadpoolctl lets only one thread change it, so a
thread that cannot change it reads and restores nothing it did not set.
"""

from __future__ import annotations

import functools
import threading

__all__ = ["one_blas_thread"]

_LOCK = threading.Lock()
_BLAS = None                 # the BLAS libraries' controllers, found once (see _libraries)
_DEPTH = threading.local()   # .n: decorated calls now running in this Python thread


def _libraries() -> list:
    """The loaded BLAS libraries' threadpoolctl controllers, found at the first call.

    Scanning the process's loaded libraries costs milliseconds, and a System simulate is
    called once per start in basins (thousands of calls), so it is done once.  By the first
    call ``import stickslip`` has loaded NumPy's and SciPy's BLAS (``core/_modes`` imports
    scipy.linalg); a BLAS loaded later by another package is not limited.
    """
    global _BLAS
    if _BLAS is None:
        with _LOCK:
            if _BLAS is None:
                from threadpoolctl import ThreadpoolController
                _BLAS = ThreadpoolController().select(user_api="blas").lib_controllers
    return _BLAS


def _limit() -> list:
    """Limit each BLAS to one thread; returns [(library, its previous limit)] of those
    changed (none where every BLAS already has one thread: nothing to do)."""
    changed = [(lib, n) for lib in _libraries() if (n := lib.get_num_threads()) != 1]
    for lib, _ in changed:
        lib.set_num_threads(1)
    return changed


def _restore(changed: list) -> None:
    for lib, n in changed:
        lib.set_num_threads(n)


def one_blas_thread(func):
    """Decorator: ``func`` runs with every BLAS limited to one thread, the previous limits
    restored on exit (return, exception, KeyboardInterrupt).  Re-entrant: only the
    outermost decorated call of a thread changes and restores the limits."""
    @functools.wraps(func)
    def limited(*args, **kwargs):
        depth = getattr(_DEPTH, "n", 0)
        changed = _limit() if depth == 0 else []
        _DEPTH.n = depth + 1
        try:
            return func(*args, **kwargs)
        finally:
            _DEPTH.n = depth
            _restore(changed)
    return limited
