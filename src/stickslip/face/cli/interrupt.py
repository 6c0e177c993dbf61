"""Ctrl-C: never lost, and never waiting for a long kernel call.

A KeyboardInterrupt that Python raises inside a ``__del__`` method or a weakref callback
(run by the garbage collector at any moment) is only printed ("Exception ignored in ...")
and lost: ``kept_interrupts`` delivers it again to the code that was running.

Python turns SIGINT into KeyboardInterrupt only between bytecodes, and a single-orbit
command (simulate, map, lyapunov, poincare) spends its whole run in one compiled kernel call
that holds the interpreter: Ctrl-C would wait for the end of the run.  For a long run a
C-level SIGINT handler is installed instead, which writes the command's one
``stickslip: interrupted:`` line and exits with code 130 at once (nothing was written yet,
so nothing is lost).  It is compiled (about 0.5 s, it cannot be cached) only for a run of at
least LONG_RUN steps, and Python's own handler is put back before the results are written.
"""

from __future__ import annotations

import _thread
import contextlib
import ctypes
import os
import signal
import sys
import threading

import numpy as np

__all__ = ["LONG_RUN", "NOTHING_KEPT", "exit_at_once", "restore", "kept_interrupts",
           "end_now"]

LONG_RUN = 10**6          # breakaways, periods or samples: about a second of kernel time
NOTHING_KEPT = "nothing was written; run the same command again"
_previous = []            # Python's C handler, while ours is installed


@contextlib.contextmanager
def kept_interrupts():
    """While a command runs: a KeyboardInterrupt lost in a ``__del__`` or weakref callback is
    raised again in the main thread (as if Ctrl-C were pressed once more), not printed."""
    default = sys.unraisablehook

    def hook(unraisable):
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            # from another thread, a moment later: here it would be raised in this hook
            threading.Timer(0.01, _thread.interrupt_main).start()
        else:
            default(unraisable)
    sys.unraisablehook = hook
    try:
        yield
    finally:
        sys.unraisablehook = default


def _steps(args) -> float:
    """What the run costs, roughly: iterates and transient (map, lyapunov, poincare), or
    samples and time span (simulate)."""
    steps = sum(getattr(args, k, 0) or 0 for k in ("n", "transient", "transient_periods"))
    if getattr(args, "t_end", None) is not None and args.dt > 0:   # else refused anyway
        span = args.t_end - args.t0 + (getattr(args, "transient_time", 0) or 0)
        steps += span / args.dt + span
    return steps


def exit_at_once(args) -> None:
    """Install the handler when the run is long (POSIX only; elsewhere Ctrl-C waits)."""
    if os.name != "posix" or _previous or _steps(args) < LONG_RUN:
        return
    handler = _compiled_handler(f"stickslip: interrupted: {NOTHING_KEPT}\n".encode())
    libc = _libc()
    _previous.append((libc, libc.signal(signal.SIGINT, handler.address), handler))


def restore() -> None:
    """Python's SIGINT handler back (from here on Ctrl-C is a KeyboardInterrupt again)."""
    if _previous:
        libc, old, _ = _previous.pop()
        libc.signal(signal.SIGINT, old)


def end_now(code: int) -> None:
    """End the process now, with exit code `code`, without waiting for its other threads:
    the interpreter's exit joins every worker thread, and one in a long kernel call cannot
    be stopped (the explorer after Ctrl-C, whose server writes no files, so nothing is
    lost).  Python's output buffers are flushed first."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def _libc():
    libc = ctypes.CDLL(None, use_errno=True)
    libc.signal.restype = ctypes.c_void_p
    libc.signal.argtypes = [ctypes.c_int, ctypes.c_void_p]
    return libc


def _compiled_handler(line: bytes):
    """void handler(int): write(2, line) and _exit(130), both async-signal-safe."""
    import numba
    libc = _libc()
    write, _exit = libc.write, libc._exit
    write.argtypes, write.restype = [ctypes.c_int, ctypes.c_void_p, ctypes.c_size_t], \
        ctypes.c_ssize_t
    _exit.argtypes, _exit.restype = [ctypes.c_int], None
    text = np.frombuffer(line, np.uint8)     # frozen into the compiled code as a constant

    @numba.cfunc(numba.types.void(numba.types.int32))
    def handler(sig):
        write(2, text.ctypes.data, text.size)
        _exit(130)
    return handler
