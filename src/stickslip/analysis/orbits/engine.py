"""The continuation engine: a problem protocol, one tracer with its settings, and detectors.

A continuation problem is a system F(u, mu) = 0 with n unknowns and n - 1 equations on a
one-dimensional solution set (a branch, a curve in a plane).  The four problems of
:mod:`stickslip.analysis.orbits` are

    periodic orbits of H    F = R(phi; mu) = wrap(H^p(phi) - phi)       (``problem``)
    stroboscopic orbits     F = P^k(u; mu) - u, u = (x, x')              (``strobe``)
    two-parameter curves    F = (R, m - c) or (R, z)  in (phi, mu1, mu2) (``curves``)
    tangent breakaways      F = (G', E)  in (mu1, mu2)                   (``tangent_curve``)

Each says what the tracer needs (``Problem``): its residual, Jacobian and validity test
(the maths), and how one step goes from a converged point with a step length ds
(predictor and corrector: pseudo-arclength along the tangent, or natural continuation in
one parameter).  ``Tracer`` walks the branch: it keeps the budget of points and steps,
shrinks ds after a failed step (down to ``Settings.ds_min``, then asks the problem why
it is stuck), grows it after a good one (up to ``ds_max``), lets the detectors look at
each step, and records why the trace ended (an ``Ending``: a code and a message).

A detector (``Detector``) finds special points between two consecutive points of a
trace: a sign change of a test function (m - 1 at a fold, m + 1 at a period doubling) or
a change of the orbit's signature (a grazing).  A new kind of special point is one more
``Kind`` and one more detector class.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

from .kinds import End, Ending

__all__ = ["Problem", "Settings", "Outcome", "Budget", "Tracer", "Detector", "detect"]


class Problem(Protocol):
    """What the tracer needs from a continuation problem.

    residual(u) : F at the unknowns u (None where F cannot be evaluated);
    jacobian(u) : dF/du there;  valid(u) : u is a point of the problem's domain (the
        orbit closes, keeps its signature, the parameters are valid);
    step(a, ds, points) : the next point from the converged point a with step ds, as an
        ``Outcome`` (None: the step failed, try a shorter one); points is the trace so far;
    stuck(a, ds, points) : the Outcome once a step of ds <= ds_min has failed (why the
        trace ends there, and the point where it ends);
    may_grow(a, b) : the step may grow after the step a -> b.
    """

    def residual(self, u): ...

    def jacobian(self, u): ...

    def valid(self, u) -> bool: ...

    def step(self, a, ds: float, points: list) -> Outcome | None: ...

    def stuck(self, a, ds: float, points: list) -> Outcome: ...

    def may_grow(self, a, b) -> bool: ...


@dataclass(frozen=True)
class Settings:
    """Step control of a trace.

    ds : the first step;  ds_max : the largest;  grow : factor after a good step;
    shrink : factor after a failed one, retried while ds > ds_min (ds >= ds_min with
    inclusive), after which the problem is stuck.  Natural continuation with a fixed step
    and no retry: grow = 1, ds_max = ds_min = inf."""
    ds: float
    ds_max: float = math.inf
    ds_min: float = math.inf
    grow: float = 1.0
    shrink: float = 0.5
    inclusive: bool = False

    def retry(self, ds: float) -> bool:
        """A failed step of ds is retried shorter."""
        return ds >= self.ds_min if self.inclusive else ds > self.ds_min


@dataclass
class Outcome:
    """One step's result.  point : the new point (None: none added);  ending : why the
    trace ends with this step (None: it goes on);  special : special points found by the
    problem itself (at a stuck end);  detect : run the detectors on the step to point;
    counted : the point counts against the budget of points."""
    point: object = None
    ending: Ending | None = None
    special: list = field(default_factory=list)
    detect: bool = True
    counted: bool = True


class Budget:
    """Points and steps left to a continuation (shared by its traces: each half of a branch
    takes its share of the points, the second what the first left).  steps_code: the
    end's code once the steps are spent, with its message."""

    def __init__(self, points: int, steps: float = math.inf,
                 steps_ending: Ending = Ending(End.MAX_STEPS, "max_steps reached"),
                 bar=None):
        self.points, self.steps, self.steps_ending, self.bar = points, steps, steps_ending, bar

    def limit(self, share: float) -> int:
        """The points a trace may add: its share of those left."""
        return int(self.points * share) if share < 1 else self.points

    def count(self):
        self.points -= 1
        if self.bar is not None:
            self.bar.update(1)


class Detector:
    """Finds special points of one kind (or family) between consecutive trace points.

    between(problem, a, b) -> [(position along the step, SpecialPoint)];  exclusive: where
    it finds one, the detectors after it are not asked (a switch of signature: the test
    functions of the others may jump across it without a root)."""
    exclusive = False

    def between(self, problem, a, b) -> list:
        raise NotImplementedError


def detect(detectors, problem, a, b) -> list:
    """The special points of every detector between a and b, in their order along the
    step (stable: ties keep the detectors' order)."""
    found = []
    for det in detectors:
        got = det.between(problem, a, b)
        if got and det.exclusive:
            return [sp for _, sp in got]
        found += got
    return [sp for _, sp in sorted(found, key=lambda e: e[0])]


class Tracer:
    """One trace of a branch from a converged point: steps of the problem under the step
    control of the settings, with the detectors run on every step, until the problem, the
    budget or a stuck step ends it.  Returns (points, special points, ending)."""

    def __init__(self, settings: Settings, budget: Budget, detectors=()):
        self.settings, self.budget, self.detectors = settings, budget, tuple(detectors)

    def trace(self, problem, start, share: float = 1.0):
        s, budget = self.settings, self.budget
        limit = budget.limit(share)
        a, ds = start, s.ds
        points, special = [start], []
        while True:
            if budget.steps <= 0:
                ending = budget.steps_ending
                break
            if len(points) - 1 >= limit:
                ending = Ending(End.MAX_POINTS, "max_points reached")
                break
            budget.steps -= 1
            out = problem.step(a, ds, points)
            if out is None:
                if s.retry(ds):
                    ds *= s.shrink
                    continue
                out = problem.stuck(a, ds, points)
            if out.point is not None:
                if out.detect:
                    special += detect(self.detectors, problem, a, out.point)
                points.append(out.point)
                if out.counted:
                    budget.count()
            special += out.special
            if out.ending is not None:
                ending = out.ending
                break
            if problem.may_grow(a, out.point):
                ds = min(ds * s.grow, s.ds_max)
            a = out.point
        return points, special, ending
