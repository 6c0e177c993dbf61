"""The stroboscopic Poincare map of an n-DOF friction system, with its exact Jacobian.

P(q, v) = the state one forcing period T later (sampled at a fixed forcing phase: start at
t0 and advance by T); its Jacobian is the product of the modes' flow Jacobians and the
events' saltation matrices over that period (``SystemTrajectory.jacobian``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core._runner import check_count
from ..core.model import _real
from ..core.simulate_system import as_system, simulate_system
from ..core.solution import _ShortRepr
from .spectrum import _period

__all__ = ["stroboscopic_map", "StrobeStep"]


@dataclass(frozen=True, repr=False)
class StrobeStep(_ShortRepr):
    """Result of :func:`stroboscopic_map`: the state ``periods`` periods after t0.

    t : the time reached;  q, v : the state there;  jacobian : d(q, v)/d(q0, v0) (2n x 2n),
    exact;  events : how many events were passed;  stop_reason : as for simulate.
    """
    t: float
    q: np.ndarray
    v: np.ndarray
    jacobian: np.ndarray
    events: int
    stop_reason: str | None


def stroboscopic_map(system, q0, v0=None, t0: float = 0.0, periods: int = 1) -> StrobeStep:
    """P^periods(q0, v0): the state after ``periods`` periods T of the first harmonic (one
    time unit without forcing), with its exact Jacobian.  v0=None: stuck on the belts."""
    system = as_system(system)
    periods = check_count("periods", periods)
    t0 = _real("t0", t0)
    tr = simulate_system(system, t0 + periods * _period(system), q0, v0, t0)
    t, q, v, _ = tr.final
    return StrobeStep(t=float(t), q=np.asarray(q), v=np.asarray(v), jacobian=tr.jacobian(),
                      events=len(tr.events), stop_reason=tr.stop_reason)
