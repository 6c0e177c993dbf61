"""Newton's method for a fixed point of a map with its Jacobian: P(u) = u.

Shared by the seed's stroboscopic orbits (:mod:`.strobe`) and the n-DOF System's
(:mod:`.system_orbit`): one safeguarded iteration, so both behave alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["FixedPoint", "newton_fixed_point"]


@dataclass(frozen=True)
class FixedPoint:
    """What :func:`newton_fixed_point` reached: the last u, DP there, the map's extra
    output there, |P(u) - u| (max norm; nan where the map failed), why the map failed
    (None) and whether |P(u) - u| <= tol."""
    u: np.ndarray
    jacobian: np.ndarray
    extra: object
    residual: float
    reason: str | None
    converged: bool


def newton_fixed_point(mapping, u, tol: float, max_iter: int,
                       max_halvings: int = 30) -> FixedPoint:
    """Newton on P(u) - u = 0 with the Jacobian DP - I, at most max_iter iterations; each
    step is halved (at most max_halvings times) until the max-norm residual decreases.

    mapping(u) -> (P(u), DP(u), extra, reason): reason None, or why the map could not be
    evaluated there (then the other entries are not used).  Shared by the seed's map P
    and the n-DOF system's (:mod:`.system_orbit`).  Returns a FixedPoint, converged or
    not (the caller words the failure)."""
    p_u, jac, extra, reason = mapping(u)
    for _ in range(max_iter):
        if reason is not None:
            break
        f = p_u - u
        res = float(np.max(np.abs(f)))
        if res <= tol:
            return FixedPoint(u, jac, extra, res, None, True)
        try:
            du = np.linalg.solve(jac - np.eye(len(f)), -f)
        except np.linalg.LinAlgError:
            break
        for _ in range(max_halvings):
            trial = mapping(u + du)
            if trial[3] is None and np.max(np.abs(trial[0] - (u + du))) < res:
                break
            du *= 0.5
        else:
            break
        u = u + du
        p_u, jac, extra, reason = trial
    res = float(np.max(np.abs(p_u - u))) if reason is None else math.nan
    return FixedPoint(u, jac, extra, res, reason, False)
