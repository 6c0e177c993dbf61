"""Motion classification from a map orbit: period and kind of motion.

One piece of logic for every caller (bifurcation diagrams, parameter-plane sweeps).

Period (:func:`detect_period`, kept in :mod:`stickslip.core.periods` so that the core's
``MapOrbit.period`` uses the same logic).  The smallest p <= max_period such that the map
returns to itself within ``tol`` over the whole window: |phi_{i+p} - phi_i| (on the circle)
<= tol for every i.  The window is the last points of the orbit, at least 2 p + 1 long.
0 means no period was found; a window still converging onto a cycle of a divisor q of p
has period q (``core.periods``).

Kind.  In this order:
    "permanent slip" / "permanent stick"  the engine proved no further breakaway;
    "periodic"        a period was found, or the exponent is clearly negative
                      (A < -exp_tol: the orbit contracts; its period exceeds the window);
    "chaotic"         A > exp_tol and A exceeds its convergence error by a factor 3;
    "quasi-periodic"  |A| <= exp_tol with no period (a neutral, non-repeating orbit);
    "unresolved"      anything else (e.g. a positive exponent within its error).

Short tails.  "chaotic" and "quasi-periodic" say that the orbit has no period p <=
max_period and that its exponent has converged; a tail of n iterates supports them only
when n >= :func:`min_aperiodic_tail` (max_period) = max(2 max_period + 1,
MIN_EXPONENT_ITERATES): the period test must see every p <= max_period (a return of period
p needs 2 p + 1 points) and the exponent's error bar (half the spread of the running mean
over the tail's second half) needs at least MIN_EXPONENT_ITERATES / 2 running means --
over a handful of points the spread measures the transient, not the convergence, and a
contracting transient onto a period-1 orbit reads as A ~ 0.3 +- 0.01.  Given the tail
length (``tail=``), a shorter tail's non-periodic labels become "unresolved".
"""

from __future__ import annotations

import numpy as np

from ..core.periods import MAX_PERIOD, PERIOD_TOL, detect_period

__all__ = ["detect_period", "classify_motion", "min_aperiodic_tail", "PERIOD_TOL",
           "EXPONENT_TOL", "MIN_EXPONENT_ITERATES", "MOTIONS"]

EXPONENT_TOL = 5e-3      # |A| below this (per iterate) counts as zero
MIN_EXPONENT_ITERATES = 100   # shortest tail whose exponent error bar can back a label
MOTIONS = ("periodic", "chaotic", "quasi-periodic", "permanent slip", "permanent stick",
           "unresolved")


def min_aperiodic_tail(max_period: int = MAX_PERIOD) -> int:
    """Shortest tail (iterates) that can be labelled chaotic or quasi-periodic: max(2
    max_period + 1, MIN_EXPONENT_ITERATES) (module docstring: short tails)."""
    return max(2 * int(max_period) + 1, MIN_EXPONENT_ITERATES)


def classify_motion(period, exponent, error=None, stop=None,
                    exp_tol: float = EXPONENT_TOL, tail: int | None = None,
                    max_period: int = MAX_PERIOD) -> np.ndarray:
    """Kind of motion per orbit (see module docstring).

    period : (m,) from detect_period;  exponent : (m,) Lyapunov exponents per iterate;
    error : (m,) their convergence errors (0 if unknown);  stop : (m,) stop reasons
    (None or "permanent slip" / "permanent stick" / other strings);  tail : iterates
    behind the period and exponent (None: not checked), with max_period the longest period
    looked for: below :func:`min_aperiodic_tail` no orbit is chaotic or quasi-periodic.
    """
    aperiodic_ok = tail is None or tail >= min_aperiodic_tail(max_period)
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
        elif not aperiodic_ok:
            pass                          # too short to tell (module docstring)
        elif A[i] > exp_tol and A[i] > 3 * err[i]:
            out[i] = "chaotic"
        elif abs(A[i]) <= exp_tol:
            out[i] = "quasi-periodic"
    return out
