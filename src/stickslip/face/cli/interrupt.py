"""Ctrl-C: never lost, and never waiting for a long kernel call.

A KeyboardInterrupt that Python raises inside a ``__del__`` method or a weakref callback
(run by the garbage collector at any moment) is only printed ("Exception ignored in ...")
and lost: ``kept_interrupts`` delivers it again to the code that was running.

Python turns SIGINT into KeyboardInterrupt only between bytecodes, never inside a compiled
kernel call.  A single-orbit command (simulate, map, lyapunov, poincare) therefore runs its
orbit in parts of about 0.1 s each (``core._runner.CHUNK_EVENTS``): Ctrl-C ends it at the
end of the current part, with the command's one ``stickslip: interrupted:`` line (exit 130),
and the process ends at once (``end_now``; ``options.nothing_written_yet``).  Nothing is
written then: an orbit cut short is not the run that was asked for.
"""

from __future__ import annotations

import _thread
import contextlib
import os
import sys
import threading

__all__ = ["NOTHING_KEPT", "kept_interrupts", "end_now"]

NOTHING_KEPT = "nothing was written; run the same command again"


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


def end_now(code: int) -> None:
    """End the process now, with exit code `code`, without waiting for its other threads:
    the interpreter's exit joins every worker thread, and one in a long kernel call cannot
    be stopped (the explorer after Ctrl-C, whose server writes no files, so nothing is
    lost).  Python's output buffers are flushed first."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
