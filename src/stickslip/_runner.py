"""Python side of the kernels: start states, limits, argument checks shared by the API."""

from __future__ import annotations

import math
from numbers import Integral

import numpy as np

from ._kernels.layout import PER_HI, PER_LO, XV
from .model import Oscillator, _real

# Bounds that keep every loop finite; each is reported when hit, never hidden.
MAX_STEPS = 200_000          # closed-form evaluations in one search
MAX_EVENTS_PER_ITERATE = 10_000  # switching events between two breakaways


def s_cap(osc: Oscillator) -> float:
    """Longest time searched for the next switching event before reporting none."""
    return max(1e4, 200.0 * osc.period)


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


def split_time(row: np.ndarray, t) -> tuple[float, float]:
    """tau -> (k, r) with tau = k T + r, 0 <= r < T (T as a double-double)."""
    per = row[PER_HI]
    k = math.floor(t / per)
    r = (t - k * per) - k * row[PER_LO]
    if r < 0.0:
        k -= 1
        r = (t - k * per) - k * row[PER_LO]
    return float(k), float(r)


def split_times(row: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    per = row[PER_HI]
    k = np.floor(t / per)
    r = (t - k * per) - k * row[PER_LO]
    neg = r < 0
    k[neg] -= 1
    r[neg] = (t[neg] - k[neg] * per) - k[neg] * row[PER_LO]
    return k, r


def start_state(osc: Oscillator, x0, v0, t0) -> np.ndarray:
    """Engine state [k, r, x, v, mode] of a start; v0=None: stuck on the belt (v0 = xv)."""
    x0 = _real("x0", x0)
    t0 = _real("t0", t0)
    row = osc._row
    xv = row[XV]
    v0 = xv if v0 is None else _real("v0", v0)
    k, r = split_time(row, t0)
    mode = 0 if v0 == xv else (1 if v0 > xv else -1)
    return np.array([k, r, x0, v0, mode], dtype=float)


def finite_or_raise(name: str, arr: np.ndarray) -> None:
    if not np.all(np.isfinite(arr)):
        raise FloatingPointError(f"{name} has non-finite values: report this as a bug")


__all__ = ["MAX_STEPS", "MAX_EVENTS_PER_ITERATE", "s_cap", "check_oscillator", "check_count",
           "split_time", "split_times", "start_state", "finite_or_raise"]
