"""The period of a map orbit, where the core can use it (``MapOrbit.period``); the analysis
layer's classification (:mod:`stickslip.analysis.classify`) takes it from here.

Period.  The smallest p <= max_period such that the map returns to itself within ``tol``
over the whole window: |phi_{i+p} - phi_i| (on the circle) <= tol for every i.  The window is
the points given, at least 2 p + 1 long.  0 means no period was found.  Where the window is
still converging geometrically onto a cycle of a divisor q of that p, the period is q
(``orbit_stats.converging_to_divisor``: a slow alternating approach to a period-q cycle
passes the test for 2q first).
"""

from __future__ import annotations

import numpy as np

from .._kernels.orbit_stats import row_periods

__all__ = ["detect_period", "period_window", "circle_distance", "PERIOD_TOL", "MAX_PERIOD"]

PERIOD_TOL = 1e-6        # rad: returns of the map closer than this count as the same point
MAX_PERIOD = 64          # longest period MapOrbit.period looks for (as the sweeps)


def circle_distance(d):
    """|d| taken on the circle: the distance of two phases d apart, in [0, pi]."""
    return np.abs((d + np.pi) % (2 * np.pi) - np.pi)


def period_window(length: int, max_period: int) -> tuple[int, int]:
    """(window, p_max) of the period test on an orbit of `length` points: the test looks at
    the last min(length, 2 max_period + 1) of them, for periods up to min(max_period,
    (window - 1) // 2) (a period p needs 2 p + 1 points)."""
    window = min(length, 2 * max_period + 1)
    return window, min(max_period, (window - 1) // 2)


def detect_period(phi: np.ndarray, max_period: int | None = None,
                  tol: float = PERIOD_TOL) -> np.ndarray:
    """Period of each orbit (rows of phi, time order, nan = missing); 0 when none.

    phi : (m, L) or (L,) phases of consecutive breakaways; p goes up to max_period (at most
    (L - 1) // 2).  Compiled (:func:`stickslip._kernels.orbit_stats.row_periods`).
    """
    phi = np.atleast_2d(np.asarray(phi, dtype=float))
    m, L = phi.shape
    max_period = (L - 1) // 2 if max_period is None else period_window(L, max_period)[1]
    period = np.zeros(m, dtype=np.int64)
    row_periods(phi, max_period, float(tol), period)
    return period
