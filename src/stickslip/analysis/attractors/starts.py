"""Start states (x0, v0, t0) of one parameter point: the start box, seeded random starts,
checks, the canonical order of matching, and the engine states they begin in."""

from __future__ import annotations

import numpy as np

from ...core import _runner as R
from ...core.model import Oscillator
from ...core.physics import stuck_bound


def start_box(osc: Oscillator) -> tuple[float, float]:
    """(X, V): starts are drawn with |x0| <= X and |v0 - x_v| <= V.

    X = x_fs + sum|a_k| + |lam x_v| bounds every position where the mass can stay stuck
    (|G| = |-lam x_v - x + F| <= x_fs); V = X is the velocity of a free oscillation of
    amplitude X (natural frequency 1)."""
    X = stuck_bound(osc)
    return X, X


def random_starts(osc: Oscillator, k: int, seed: int = 0) -> np.ndarray:
    """k seeded random starts (k, 3) of (x0, v0, t0): the first ceil(k/2) stuck on the belt
    (v0 = x_v), the others slipping; x0 uniform in [-X, X], v0 - x_v in [-V, V], t0 in
    [0, T) (X, V from :func:`start_box`, T the forcing period)."""
    k = R.check_count("starts", k)
    rng = np.random.default_rng(R.check_count("seed", seed, lo=0, hi=2**63 - 1))
    X, V = start_box(osc)
    out = np.empty((k, 3))
    out[:, 0] = rng.uniform(-X, X, k)
    out[:, 1] = osc.xv + rng.uniform(-V, V, k)
    out[:, 2] = rng.uniform(0.0, osc.period, k)
    out[: (k + 1) // 2, 1] = osc.xv
    return out


def check_starts(osc, starts, seed=0) -> np.ndarray:
    """starts as an (m, 3) array: k >= 1 seeded random ones, or given rows, all finite."""
    if isinstance(starts, (int, np.integer)) and not isinstance(starts, bool):
        if starts < 1:
            raise ValueError(f"starts must be an integer >= 1 (number of random starts) or an "
                             f"(m, 3) array of (x0, v0, t0); got {starts!r}")
        return random_starts(osc, int(starts), seed)
    try:
        arr = np.asarray(starts, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("starts must be an integer >= 1 or an (m, 3) array of (x0, v0, t0)"
                         f"; got {type(starts).__name__}") from None
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] == 0:
        raise ValueError(f"starts must be an integer >= 1 or a non-empty (m, 3) array of "
                         f"(x0, v0, t0); got shape {arr.shape}")
    bad = ~np.all(np.isfinite(arr), axis=1)
    if bad.any():
        raise ValueError(f"starts must be finite (x0, v0, t0); row {int(np.argmax(bad))} is "
                         f"{arr[np.argmax(bad)].tolist()}")
    return arr


def canonical_order(starts: np.ndarray) -> np.ndarray:
    """The indices that sort starts (m, 3) into the canonical order of matching: by x0,
    then v0, then t0."""
    return np.lexsort(starts.T[::-1])


def engine_states(osc: Oscillator, x0, v0, t0) -> np.ndarray:
    """(m, 5) engine states [k, r, x, v, mode] of m starts (arrays of equal length, checked
    finite by the caller); v0 == x_v is stuck on the belt (mode 0, the engine decides at
    once whether the mass is released)."""
    k, r = R.split_times(osc._row, np.asarray(t0, dtype=float))
    v0 = np.asarray(v0, dtype=float)
    mode = np.where(v0 == osc.xv, 0.0, np.sign(v0 - osc.xv))
    return np.stack([k, r, np.asarray(x0, dtype=float), v0, mode], axis=1)


def start_count(starts) -> int:
    """How many starts ``starts`` asks for (k, or the rows of an array), without making
    them; 0 where it is neither (check_starts then refuses it)."""
    if isinstance(starts, (int, np.integer)) and not isinstance(starts, bool):
        return int(starts)
    try:
        return int(np.shape(starts)[0])
    except (TypeError, ValueError, IndexError):
        return 0

