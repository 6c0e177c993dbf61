"""Python side of the kernels: start states, limits, argument checks shared by the API."""

from __future__ import annotations

import math
import os
from numbers import Integral

import numpy as np

from .._kernels.engine import MAX_BETWEEN, PAUSED
from .._kernels.layout import PER_HI, PER_LO, XV, two_prod
from .bars import NoBar, progress_bar
from .model import Oscillator, _real

# Bounds that keep every loop finite; each is reported when hit, never hidden.
MAX_STEPS = 200_000          # closed-form evaluations in one search
MAX_EVENTS_PER_ITERATE = MAX_BETWEEN  # switching events between two breakaways (the kernel's)
MAX_POINTS = 10_000_000      # points one call returns (each costs ~40 bytes of memory)
MEMORY_FRACTION = 0.5        # of the physical memory (or the cgroup's limit): one call's cap
# Breakaways one call may compute: ~2.5e5 a second per core were measured (the attractors
# of Fig. 3(b) and Fig. 4), so 1e11 is ~8 hours on 16 cores, ~2.5 days on 2.
MAX_WORK = 10**11
# One kernel call of a single-orbit run makes at most about CHUNK_EVENTS events (~0.1 s at
# the ~2.7e6 events a second measured on the paper's system) and fills at most
# CHUNK_SAMPLES dense samples (~0.1 s): Python turns Ctrl-C into a KeyboardInterrupt only
# between two calls, so this is how long Ctrl-C waits.  A run in parts makes the events of
# one call bit for bit (the kernels carry their whole loop state across).
CHUNK_EVENTS = 1 << 18
CHUNK_SAMPLES = 1 << 20


def s_cap(osc: Oscillator) -> float:
    """Longest time searched for the next switching event before reporting none."""
    return max(1e4, 200.0 * osc.period)


def event_budget(n: int, transient: int) -> int:
    """Bound on the switching events of a run of n + transient breakaways."""
    return MAX_EVENTS_PER_ITERATE * (n + transient + 1)


# A single-orbit run shows its bar (on a terminal) once it has run this long.
BAR_DELAY = 1.0


def in_parts(kernel, *args, start, progress=None):
    """kernel(*args, carry, pause) called from carry = start, each call given CHUNK_EVENTS
    events, until its status (result[1]) is not PAUSED; every call returns its carry last.
    A Ctrl-C during the run is a KeyboardInterrupt at the end of the current part.
    progress : None, or (total, unit, desc, done): a bar over `total` units, on a
    terminal, for a run longer than BAR_DELAY s; done(carry) is the units done so far.
    Returns the last call's results, its carry left out."""
    carry = start
    bar = NoBar() if progress is None else \
        progress_bar(None, progress[0], progress[1], progress[2], delay=BAR_DELAY)
    try:
        while True:
            *out, carry = kernel(*args, carry, CHUNK_EVENTS)
            if out[1] != PAUSED:
                return out
            if progress is not None:
                bar.update(min(int(progress[3](carry)), progress[0]) - bar.n)
    finally:
        bar.close()


def check_oscillator(osc) -> Oscillator:
    if not isinstance(osc, Oscillator):
        raise ValueError(f"osc must be a stickslip.Oscillator; got {type(osc).__name__}")
    return osc


def check_count(name: str, value, lo: int = 1, hi: int = 10**9) -> int:
    if isinstance(value, bool) or not isinstance(value, (Integral, np.integer)):
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}]; got {value!r}")
    if not lo <= value <= hi:
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}]; got {value!r}")
    return int(value)


def memory_limit() -> int:
    """Bytes one call may hold: MEMORY_FRACTION of the physical memory (os.sysconf), or of
    the cgroup's memory.max where that is lower (a container).  Not the free memory: that
    changes from one minute to the next, and a refusal should not."""
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    try:
        with open("/sys/fs/cgroup/memory.max") as f:
            total = min(total, int(f.read()))
    except (OSError, ValueError):          # no cgroup v2 limit ("max") or not Linux
        pass
    return int(MEMORY_FRACTION * total)


def _size(nbytes: float) -> str:
    for unit in ("B", "KB", "MB", "GB", "TB", "PB"):
        if nbytes < 1000 or unit == "PB":
            return f"{nbytes:.3g} {unit}"
        nbytes /= 1000


def sample_times(dt, t_keep: float, t_end: float, limit: int) -> np.ndarray:
    """The sample times t_keep + i dt <= t_end (none when dt is None), refused beyond `limit`
    samples before any is made.  The 1 + 1e-12 keeps an end a whole number of steps away
    that rounding puts a hair short of it."""
    if dt is None:
        return np.empty(0)
    dt = _real("dt", dt, 0.0, lo_open=True)
    ratio = (t_end - t_keep) / dt * (1 + 1e-12)
    n = int(np.floor(ratio)) + 1 if np.isfinite(ratio) else np.inf    # 1e308 / 1e-3: inf
    if n > limit:
        count = str(n) if n < 10**12 else f"{float(n):.3g}"     # not 300 digits
        raise ValueError(f"dt gives {count} samples; dt must be >= "
                         f"{(t_end - t_keep) / limit:g} (at most {limit:,} samples)")
    return t_keep + dt * np.arange(max(n, 0))


def check_size(option: str, nbytes: float = 0.0, work: float = 0.0,
               memory_hint: str = "") -> None:
    """Refuse, before any work, a call estimated to need more than MAX_WORK breakaways or
    memory_limit() bytes: one ValueError naming the option, the estimate and the limit.
    Work is checked first; a memory refusal adds memory_hint (e.g. a store to stream to),
    which is so given only where the work would be allowed."""
    if work > MAX_WORK:
        raise ValueError(f"{option} is too large: it needs about {work:.3g} breakaways of "
                         f"work, above the limit of {MAX_WORK:.3g}")
    limit = memory_limit()
    if nbytes > limit:
        raise ValueError(f"{option} is too large: it needs about {_size(nbytes)} of memory, "
                         f"above the limit of {_size(limit)} ({MEMORY_FRACTION:g} of this "
                         "machine's)" + (f"; {memory_hint}" if memory_hint else ""))


def _remainder(row: np.ndarray, t, k):
    """t - k T, with k T exact as p + e (two_prod): a rounded k*T_hi would misplace a start
    at tau ~ 1e7 by half an ulp of tau (~1e-9).  The plain Python function (no dispatch
    cost); under NUMBA_DISABLE_JIT (the CUDA simulator) two_prod is that function already."""
    p, e = getattr(two_prod, "py_func", two_prod)(k, row[PER_HI])
    return ((t - p) - e) - k * row[PER_LO]


def split_time(row: np.ndarray, t) -> tuple[float, float]:
    """tau -> (k, r) with tau = k T + r, 0 <= r < T (T as a double-double)."""
    k = math.floor(t / row[PER_HI])
    r = _remainder(row, t, k)
    if r < 0.0:
        k -= 1
        r = _remainder(row, t, k)
    return float(k), float(r)


def split_times(row: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """split_time elementwise: row is one row, or rows.T (one period per entry of t)."""
    k = np.floor(t / row[PER_HI])
    r = _remainder(row, t, k)
    neg = r < 0
    if neg.any():
        k = np.where(neg, k - 1, k)
        r = np.where(neg, _remainder(row, t, k), r)
    return k, r


def start_state(osc: Oscillator, x0, v0, t0) -> np.ndarray:
    """Engine state [k, r, x, v, mode] of a start; v0=None: stuck on the belt (v0 = xv)."""
    return start_states(osc._row[None], x0, v0, t0)[0]


def start_states(rows: np.ndarray, x0, v0, t0) -> np.ndarray:
    """(m, 5) start_state of one start for each parameter row, at once (a row enters
    through its period and belt speed only)."""
    x0 = _real("x0", x0)
    t0 = _real("t0", t0)
    xv = rows[:, XV]
    v0 = xv if v0 is None else np.full(len(rows), _real("v0", v0))
    k, r = split_times(rows.T, np.full(len(rows), t0))
    mode = np.where(v0 == xv, 0.0, np.where(v0 > xv, 1.0, -1.0))
    return np.stack([k, r, np.full(len(rows), x0), v0, mode], axis=1)


def finite_or_raise(name: str, arr: np.ndarray) -> None:
    if not np.all(np.isfinite(arr)):
        raise FloatingPointError(f"{name} has non-finite values: report this as a bug")


__all__ = ["MAX_STEPS", "MAX_EVENTS_PER_ITERATE", "MAX_WORK", "CHUNK_EVENTS", "CHUNK_SAMPLES",
           "in_parts", "check_size", "memory_limit",
           "event_budget", "s_cap", "check_oscillator",
           "check_count", "split_time", "split_times", "start_state", "start_states",
           "finite_or_raise"]
