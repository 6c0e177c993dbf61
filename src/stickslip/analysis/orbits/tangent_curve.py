"""The curve of tangent breakaways in a parameter plane (mu1, mu2).

A branch in mu1 that ends at a tangent breakaway (``tangent``) ends where the defining
system

    G'(phi_c / omega; mu) = 0,      E(mu) = d G(tau_c + K T) - x_fs = 0

holds (phi_c the tangency phase, E the excess of the orbit's return stick).  Both equations
are smooth in (mu1, mu2), so the ends of the one-parameter branches form a curve
E(mu1, mu2) = 0 of the plane: the boundary of the region where the orbit exists.  It is
traced by natural continuation with the parameter switched: each step moves the parameter
along which the curve (scaled by the box) runs faster, by h of its range, and solves E = 0
for the other as ``tangent.locate_tangent_breakaway`` does for one branch (secant steps
to a sign change, then Illinois regula falsi down to 1e-13 relative), from its value
extrapolated along the curve; h grows by GROW after a success and halves after a failure,
down to H_MIN.
The orbit structure (which breakaway is tangent, its direction, the forcing periods K and
the signature) is carried from point to point, so the curve ends, with a reason, where
that structure changes (another switching condition reaches the orbit), where it meets the
curve on which the tangency itself is born (F' = x_v at a maximum of F': there the
branches end at G' = G'' = 0 instead, ``tangent._cusp``) or at the box.
"""

from __future__ import annotations

import math

import numpy as np

from ...core import _runner
from ..parameters import oscillators_along
from .engine import Budget, Outcome, Settings, Tracer
from .kinds import End, Ending, Kind
from .problem import (
    BranchPoint,
    Problem,
    bound_ending,
    check_bounds,
    check_continuable,
    check_plane,
    value_of,
)
from .residual import iterate
from .result import SpecialPoint, branch_attrs, end_point, make_branch
from .tangent import FD_MU, Excess, locate_tangent_breakaway

__all__ = ["continue_tangent_curve"]

GROW = 1.5
H_FIRST = 1e-2            # first step, of the stepped parameter's range
H_MAX = 5e-2              # largest step, of the range
H_MIN = 1e-9              # the curve ends where steps down to this fail, of the range


def continue_tangent_curve(point: SpecialPoint, parameters, bounds,
                           max_points: int = 500) -> object:
    """The curve of tangent breakaways through ``point`` (a "tangent-breakaway" end of a
    branch in parameters[0]) in the plane of parameters (mu1, mu2), bounds ((lo1, hi1),
    (lo2, hi2)).  Returns a Branch along ``s`` (arclength in the plane, negative on the way
    down in mu2) with both parameters, phi (the tangent breakaway's phase), excess (E at
    the located root; residual = |E|, multiplier nan: H' is unbounded there) and error
    (bound on the solved parameter's error); ``special`` holds the two ends."""
    if not isinstance(point, SpecialPoint) or point.kind != Kind.TANGENT_BREAKAWAY:
        raise ValueError(f"point must be a 'tangent-breakaway' SpecialPoint; got "
                         f"{getattr(point, 'kind', point)!r}")
    osc = point.orbit.osc
    names = tuple(check_continuable(osc, p) for p in check_plane(parameters))
    if names[0] != point.parameter:
        raise ValueError(f"parameters must be a pair whose first is the branch's parameter "
                         f"{point.parameter!r}; got {parameters!r}")
    box = [check_bounds(b, v, n) for n, b, v in
           zip(names, bounds, (point.value, value_of(osc, names[1])))]
    max_points = _runner.check_count("max_points", max_points, lo=2, hi=10**6)
    tracer = _TangentSteps(point, names, box)
    tracer.walk0 = tracer.template(point.orbit)
    first = tracer.solve(value_of(osc, names[1]), point.value, tracer.walk0)
    if first is None:
        raise ValueError("point: the tangent breakaway does not solve again in two "
                         "parameters")
    halves, special = [], []
    for sense in (-1.0, 1.0):
        pts, ending = tracer.trace(first, sense, max_points // 2)
        halves.append(pts)
        special.append(end_point(f"{names[0]},{names[1]}", pts[-1]["mu1"], None, ending))
    pts = halves[0][::-1] + halves[1][1:]
    mu = np.array([[q["mu1"], q["mu2"]] for q in pts])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(mu, axis=0).T))])
    s -= s[len(halves[0]) - 1]
    key = [n.replace("[", "_").replace("]", "") for n in names]
    data = {key[0]: ("s", mu[:, 0]), key[1]: ("s", mu[:, 1]),
            "phi": ("s", np.array([q["phi"] for q in pts])),
            "excess": ("s", np.array([q["excess"] for q in pts])),
            # the curves' common variables (plane.join_curves): H' is unbounded on this
            # curve, and its defining system's residual is E
            "multiplier": ("s", np.full(len(pts), np.nan)),
            "residual": ("s", np.abs([q["excess"] for q in pts])),
            "error": ("s", np.array([q["error"] for q in pts]))}
    attrs = branch_attrs(osc, f"{names[0]},{names[1]}", [list(b) for b in box],
                         period=point.orbit.period, curve=str(Kind.TANGENT_BREAKAWAY))
    attrs["bounds"] = str(attrs["bounds"])
    return make_branch(data, {"s": s}, attrs, special)


class _TangentSteps:
    """The curve of tangent breakaways as a problem of the engine: F = (G', E) in (mu1, mu2),
    solved in one parameter with the other held (``solve``: the tangency phase by Newton,
    E by secant steps and regula falsi); natural continuation with the parameter switched
    (``step``).  Points are dicts (mu1, mu2, phi, excess, error, walk)."""

    def __init__(self, point, names, box):
        orb = point.orbit
        self.base, self.p = orb.osc, orb.period
        self.names, self.box = names, box
        self.span = np.array([hi - lo for lo, hi in box])
        self.cusp = None          # (mu1, mu2) of the last double root met (``solve``)
        self.walk0 = None         # the start's walk: the structure residual() keeps
        self.t = None             # the trace's unit tangent, in box-scaled units

    def template(self, orb):
        """A walk of the orbit's structure: from its first breakaway."""
        return iterate(orb.osc, float(orb.phi[0]), int(orb.direction[0]), self.p)

    def solve(self, mu2, guess, walk, free=1):
        """The tangent breakaway with parameter ``free`` (0: mu1, 1: mu2) held at mu2 (its
        value) and the other next to ``guess``, of the walk's structure: a dict (mu1, mu2,
        phi, excess, error, walk) or None."""
        held, solved = self.names[free], self.names[1 - free]
        try:
            osc = oscillators_along(self.base, held, [float(mu2)])[1][0]
            problem = Problem(osc, solved, self.p, int(walk.direction[0]))
        except ValueError:
            return None
        good = BranchPoint(u=np.array([walk.phi[0], guess]), walk=walk)
        end = locate_tangent_breakaway(problem, good, 1.0)
        if end is not None and not math.isfinite(end.excess):
            # the tangency itself is born here (G' = G'' = 0): the end of a branch, but on
            # another curve (F' = x_v at a maximum of F'); this one ends at it
            self.cusp = (float(mu2), end.value) if free == 1 else (end.value, float(mu2))
            return None
        if end is None or not math.isfinite(end.value):
            return None
        try:
            at = problem.oscillator(end.value)
        except ValueError:
            return None
        # the next step's structure: the walk from the tangent breakaway itself
        nxt = iterate(at, end.phi, end.direction, self.p)
        if not nxt.ok:
            return None
        mu = [0.0, 0.0]
        mu[free], mu[1 - free] = float(mu2), end.value
        return {"mu1": mu[0], "mu2": mu[1], "phi": end.phi, "excess": end.excess,
                "error": end.error, "walk": nxt}

    def trace(self, first, sense, limit):
        """Natural continuation with the parameter switched (``step``), by the engine's
        tracer: h grows by GROW after a step, halves after a failure down to H_MIN.
        Returns (points, ending)."""
        self.cusp = None
        self.t = np.array([0.0, sense])            # unit tangent, in box-scaled units
        tracer = Tracer(Settings(ds=H_FIRST, ds_max=H_MAX, ds_min=2 * H_MIN, grow=GROW,
                                 inclusive=True), Budget(limit))
        pts, _, ending = tracer.trace(self, first)
        return pts, ending

    def residual(self, u):
        """E at (mu1, mu2) = u for the structure of the start's orbit (``tangent.Excess``),
        or None."""
        try:
            o = self.base
            for name, v in zip(self.names, u):
                o = oscillators_along(o, name, [float(v)])[1][0]
        except ValueError:
            return None
        got = Excess(self.base, self.walk0, self.p).at(o)
        return None if got is None else got[0]

    def jacobian(self, u):
        """(E_mu1, E_mu2) by central differences (steps FD_MU of the box's spans)."""
        cols = []
        for k, h in enumerate(FD_MU * self.span):
            e = np.zeros(2)
            e[k] = h
            up, down = self.residual(u + e), self.residual(u - e)
            if up is None or down is None:
                return None
            cols.append((up - down) / (2 * h))
        return np.array(cols)

    def valid(self, u) -> bool:
        return self.residual(u) is not None

    def step(self, a, h, points):
        """Move the parameter along which the curve (scaled by the box) runs faster by h of
        its range and solve for the other, so that the curve's turns in either are
        passed; None where the solution is not found or lies more than 4 h away."""
        lo, hi = np.array(self.box).T
        t = self.t
        here = np.array([a["mu1"], a["mu2"]])
        free = int(np.argmax(np.abs(t)))
        target = here[free] + np.sign(t[free]) * h * self.span[free]
        if not lo[free] <= target <= hi[free]:
            edge = hi[free] if t[free] > 0 else lo[free]
            if here[free] == edge:
                return Outcome(ending=bound_ending(self.names[free], edge, edge))
            target = edge
        guess = here[1 - free] + (target - here[free]) * (
            t[1 - free] * self.span[1 - free]) / (t[free] * self.span[free])
        got = self.solve(target, guess, a["walk"], free)
        moved = None if got is None else (np.array([got["mu1"], got["mu2"]]) - here)
        if moved is None or np.linalg.norm(moved / self.span) > 4 * h:
            return None
        other = 1 - free
        if not lo[other] <= moved[other] + here[other] <= hi[other]:
            return Outcome(ending=Ending(End.LEFT_BOX, f"left {self.names[other]} in "
                                         f"[{lo[other]:g}, {hi[other]:g}]"))
        step = moved / self.span
        self.t = step / np.linalg.norm(step)
        return Outcome(point=got)

    def stuck(self, a, h, points):
        where = f"({self.names[0]}, {self.names[1]}) = ({a['mu1']:.10g}, {a['mu2']:.10g})"
        if self.cusp is not None:
            return Outcome(ending=Ending(End.MEETS_CUSP, (
                f"meets the curve where the tangency itself is born (F' = x_v at a maximum "
                f"of F', G' = G'' = 0) at {where}")))
        return Outcome(ending=Ending(End.STRUCTURE_CHANGES, (
            f"no tangent breakaway of this orbit's structure beyond {where} (steps down to "
            f"{H_MIN:.0e} of the range fail): another switching condition reaches the orbit")))

    def may_grow(self, a, b) -> bool:
        return True
