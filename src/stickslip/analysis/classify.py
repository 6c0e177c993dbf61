"""Motion classification from a map orbit: period and kind of motion.

One piece of logic for every caller (bifurcation diagrams, parameter-plane sweeps).

Period.  The smallest p <= max_period such that the map returns to itself within ``tol``
over the whole window: |phi_{i+p} - phi_i| (on the circle) <= tol for every i.  The window is
the last points of the orbit, at least 2 p + 1 long.  0 means no period was found.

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

__all__ = ["detect_period", "classify_motion", "PERIOD_TOL", "EXPONENT_TOL", "MOTIONS"]

PERIOD_TOL = 1e-6        # rad: returns of the map closer than this count as the same point
EXPONENT_TOL = 5e-3      # |A| below this (per iterate) counts as zero
MOTIONS = ("periodic", "chaotic", "quasi-periodic", "permanent slip", "permanent stick",
           "unresolved")


def _circ(d):
    return np.abs((d + np.pi) % (2 * np.pi) - np.pi)


def detect_period(phi: np.ndarray, max_period: int | None = None,
                  tol: float = PERIOD_TOL) -> np.ndarray:
    """Period of each orbit (rows of phi, time order, nan = missing); 0 when none.

    phi : (m, L) or (L,) phases of consecutive breakaways.
    """
    phi = np.atleast_2d(np.asarray(phi, dtype=float))
    m, L = phi.shape
    max_period = (L - 1) // 2 if max_period is None else min(max_period, (L - 1) // 2)
    period = np.zeros(m, dtype=np.int64)
    undecided = np.all(np.isfinite(phi), axis=1)
    for p in range(1, max_period + 1):
        if not undecided.any():
            break
        rows = np.nonzero(undecided)[0]
        w = phi[rows]
        ok = np.all(_circ(w[:, p:] - w[:, :-p]) <= tol, axis=1)
        period[rows[ok]] = p
        undecided[rows[ok]] = False
    return period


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
