"""Motion classification from a map orbit: period and kind of motion.

One piece of logic for every caller (bifurcation diagrams, parameter-plane sweeps).

Period (:func:`detect_period`, kept in :mod:`stickslip.core.periods` so that the core's
``MapOrbit.period`` uses the same logic).  The smallest p <= max_period such that the map
returns to itself within ``tol`` over the whole window: |phi_{i+p} - phi_i| (on the circle)
<= tol for every i.  The window is the last points of the orbit, at least 2 p + 1 long.
0 means no period was found.

Kind.  In this order:
    "permanent slip" / "permanent stick"  the engine proved no further breakaway;
    "periodic"        a period was found, or the exponent is clearly negative
                      (A < -exp_tol: the orbit contracts; its period exceeds the window);
    "chaotic"         A > exp_tol and A exceeds its convergence error by a factor 3;
    "quasi-periodic"  |A| <= exp_tol with no period (a neutral, non-repeating orbit);
    "unresolved"      anything else (e.g. a positive exponent within its error).
"""

from __future__ import annotations

import numpy as np

from ..core.periods import PERIOD_TOL, detect_period

__all__ = ["detect_period", "classify_motion", "PERIOD_TOL", "EXPONENT_TOL", "MOTIONS"]

EXPONENT_TOL = 5e-3      # |A| below this (per iterate) counts as zero
MOTIONS = ("periodic", "chaotic", "quasi-periodic", "permanent slip", "permanent stick",
           "unresolved")


def classify_motion(period, exponent, error=None, stop=None,
                    exp_tol: float = EXPONENT_TOL) -> np.ndarray:
    """Kind of motion per orbit (see module docstring).

    period : (m,) from detect_period;  exponent : (m,) Lyapunov exponents per iterate;
    error : (m,) their convergence errors (0 if unknown);  stop : (m,) stop reasons
    (None or "permanent slip" / "permanent stick" / other strings).
    """
    period = np.atleast_1d(np.asarray(period))
    A = np.atleast_1d(np.asarray(exponent, dtype=float))
    err = np.zeros_like(A) if error is None else np.nan_to_num(
        np.atleast_1d(np.asarray(error, dtype=float)), nan=0.0)
    stop = [None] * len(A) if stop is None else list(stop)
    out = np.full(len(A), "unresolved", dtype="<U15")
    for i in range(len(A)):
        if stop[i] in ("permanent slip", "permanent stick"):
            out[i] = stop[i]
        elif period[i] > 0 or A[i] < -exp_tol:
            out[i] = "periodic"
        elif A[i] > exp_tol and A[i] > 3 * err[i]:
            out[i] = "chaotic"
        elif abs(A[i]) <= exp_tol:
            out[i] = "quasi-periodic"
    return out
