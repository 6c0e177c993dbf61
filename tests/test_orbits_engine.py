"""The continuation engine on its own (issue 20): the string Enums of kinds and end codes,
the root locator and the bisection against known roots, and the tracer with a detector on
a toy problem whose answers are known in closed form (the unit circle, folds at mu = +-1)."""

import math
from dataclasses import dataclass

import numpy as np
import pytest
from test_orbits import HYST

from stickslip import continuation, find_orbit
from stickslip.analysis.orbits import SpecialPoint
from stickslip.analysis.orbits.engine import (
    Budget,
    Detector,
    Outcome,
    Settings,
    Tracer,
    detect,
)
from stickslip.analysis.orbits.kinds import CROSSINGS, End, Ending, Kind
from stickslip.analysis.orbits.result import special_variables
from stickslip.analysis.orbits.search import bisect, regula_falsi


# -- kinds and end codes --------------------------------------------------------------------

def test_kind_is_its_string_everywhere():
    k = Kind.PERIOD_DOUBLING
    assert k == "period-doubling" and "period-doubling" == k
    assert str(k) == "period-doubling" and f"{k}" == "period-doubling"
    assert f"{k:>16}" == f"{'period-doubling':>16}"
    assert repr(k) == repr("period-doubling") and type(str(k)) is str
    assert {"period-doubling": 1}[k] == 1 and {k: 2}["period-doubling"] == 2
    assert Kind("fold") is Kind.FOLD
    assert [Kind(c).multiplier for c in CROSSINGS] == [1.0, -1.0]


def test_special_point_takes_a_string_kind_and_prints_as_before():
    sp = SpecialPoint("fold", "eta", 2.5, None, detail="m = 1")
    assert sp.kind is Kind.FOLD and sp.code is None
    assert repr(sp) == "SpecialPoint('fold', eta=2.5, m = 1)"
    arr = special_variables([sp])["special_kind"][1]
    assert arr.dtype.kind == "U" and arr[0] == "fold" and type(arr.tolist()[0]) is str
    with pytest.raises(ValueError):
        SpecialPoint("no-such-kind", "eta", 2.5, None)
    end = SpecialPoint("end", "eta", 2.5, None, code="max-points")
    assert end.code is End.MAX_POINTS and end.code.capped and not End.BOUND.capped


def test_branch_ends_carry_codes_not_only_text():
    orb = find_orbit(HYST, period=1)
    full = continuation(orb, "eta", (2.3, 2.6))
    ends = [sp for sp in full.special if sp.kind == Kind.END]
    assert [sp.code for sp in ends] == [End.BOUND, End.BOUND]
    short = continuation(orb, "eta", (2.3, 2.6), max_points=6)
    assert {sp.code for sp in short.special if sp.kind == "end"} == {End.MAX_POINTS}
    steps = continuation(orb, "eta", (2.3, 2.6), max_steps=3)
    assert End.MAX_STEPS in {sp.code for sp in steps.special}


# -- the searches -----------------------------------------------------------------------------

def _count(f):
    calls = []

    def g(x):
        calls.append(x)
        return f(x)
    return g, calls


@pytest.mark.parametrize("f, a, b, root", [
    (lambda x: x ** 3 - 2.0, 0.0, 2.0, 2.0 ** (1 / 3)),
    (lambda x: math.cos(x) - x, 0.0, 1.0, 0.7390851332151607),
    (lambda x: math.exp(x) - 10.0, 3.0, 0.0, math.log(10.0)),      # a bracket given high-low
])
def test_regula_falsi_finds_known_roots(f, a, b, root):
    g, calls = _count(f)
    def stop(a, b, fa, fb, last):
        return abs(b - a) <= 1e-14 or fa == 0 or fb == 0

    lo, hi, f_lo, f_hi, failed = regula_falsi(g, a, b, f(a), f(b), stop, 100)
    assert not failed and min(lo, hi) <= root + 1e-15 and root - 1e-15 <= max(lo, hi)
    assert abs(hi - lo) <= 1e-14 or 0.0 in (f_lo, f_hi)
    assert (f_lo, f_hi) == (f(lo), f(hi))          # the true values, not the weighted ones
    assert len(calls) < 20                         # superlinear


def test_regula_falsi_illinois_beats_the_stale_end():
    """f = x^10 - 0.5 on [0, 1] is convex: plain regula falsi keeps the end at 1 for ever
    and creeps (1000 steps leave the bracket wider than 1e-13); halving the stale end's
    weight closes the bracket."""
    def f(x):
        return x ** 10 - 0.5

    g, calls = _count(f)
    lo, hi, *_ = regula_falsi(g, 0.0, 1.0, f(0.0), f(1.0),
                              lambda a, b, fa, fb, last: abs(b - a) <= 1e-13, 200)
    assert abs(lo - 0.5 ** 0.1) < 1e-13 and len(calls) < 40


def test_regula_falsi_stops_where_f_cannot_be_evaluated():
    lo, hi, _, _, failed = regula_falsi(lambda x: None, 0.0, 1.0, -1.0, 1.0,
                                        lambda *a: False, 10)
    assert failed and (lo, hi) == (0.0, 1.0)


def test_bisect_narrows_a_switch_exactly_and_corrects_from_the_good_end():
    seen = []

    def probe(x, lo, good):
        seen.append((x, lo, good))
        return x * x < 2.0, x

    lo, hi, good, bad = bisect(probe, 1.0, 2.0, "start", 1e-12, 100)
    assert lo < math.sqrt(2.0) < hi and hi - lo <= 1e-12 and good == lo and bad == hi
    assert seen[0] == (1.5, 1.0, "start")
    # each trial is corrected from the last good end, with its payload
    assert all(g == ("start" if l == 1.0 else l) for _, l, g in seen)
    # dyadic positions: every width is an exact power of two
    lo, hi, *_ = bisect(lambda x, lo, g: (x < 1 / 3, None), 0.0, 1.0, None, 1e-9, 100)
    assert math.log2(hi - lo) == int(math.log2(hi - lo))


def test_bisect_keeps_the_given_bad_end_when_no_trial_is_bad():
    lo, hi, good, bad = bisect(lambda x, lo, g: (True, x), 0.0, 1.0, 0.0, 0.1, 100,
                               bad="given")
    assert bad == "given" and 1.0 - lo <= 0.1


# -- the tracer on a toy problem: the unit circle ---------------------------------------------

@dataclass
class P:
    u: np.ndarray
    t: np.ndarray


class Circle:
    """F(x, mu) = x^2 + mu^2 - 1 = 0, pseudo-arclength in (x, mu) with mu in [lo, hi]:
    folds in mu where F_x = 2x = 0 (mu = +-1)."""

    def __init__(self, lo, hi, wall=math.inf):
        self.lo, self.hi, self.wall, self.calls = lo, hi, wall, []

    def residual(self, u):
        return u[0] ** 2 + u[1] ** 2 - 1.0

    def jacobian(self, u):
        return np.array([2 * u[0], 2 * u[1]])

    def valid(self, u):
        return True

    def point(self, u, previous):
        J = self.jacobian(u)
        t = np.array([-J[1], J[0]]) / np.hypot(*J)
        return P(u, t if t @ previous >= 0 else -t)

    def correct(self, a, ds):
        pred = a.u + ds * a.t
        u = pred.copy()
        for _ in range(20):
            F = np.array([self.residual(u), a.t @ (u - pred)])
            if np.max(np.abs(F)) < 1e-15:
                break
            u = u - np.linalg.solve(np.vstack([self.jacobian(u), a.t]), F)
        return self.point(u, a.t)

    def step(self, a, ds, points):
        self.calls.append(ds)
        if a.u[1] + ds * a.t[1] > self.wall:
            return None                 # a corrector that fails beyond the wall
        b = self.correct(a, ds)
        if not self.lo <= b.u[1] <= self.hi:
            edge = self.hi if b.u[1] > self.hi else self.lo
            x = math.copysign(math.sqrt(1 - edge ** 2), b.u[0])
            return Outcome(point=self.point(np.array([x, edge]), a.t), counted=False,
                           ending=Ending(End.BOUND, f"reached mu = {edge:g}"))
        return Outcome(point=b)

    def stuck(self, a, ds, points):
        return Outcome(ending=Ending(End.NEWTON_FAILED, f"stuck at ds = {ds:g}"))

    def may_grow(self, a, b):
        return True


class Fold(Detector):
    """dmu/ds = 0 between a and b: F_x = 2x changes sign; located by regula falsi on the
    arclength s from a, each trial the corrector's point."""

    def between(self, problem, a, b):
        fa, fb = a.u[0], b.u[0]
        if fa * fb >= 0:
            return []
        s_b = float(a.t @ (b.u - a.u))
        lo, hi, f_lo, f_hi, _ = regula_falsi(
            lambda s: problem.correct(a, s).u[0], 0.0, s_b, fa, fb,
            lambda lo, hi, f_lo, f_hi, last: abs(hi - lo) < 1e-14 or 0.0 in (f_lo, f_hi), 100)
        pt = problem.correct(a, lo if abs(f_lo) < abs(f_hi) else hi)
        return [(lo, SpecialPoint(Kind.FOLD, "mu", float(pt.u[1]), None))]


def trace(problem, sense, settings, points=1000, detectors=(Fold(),)):
    start = problem.point(np.array([1.0, 0.0]), np.array([0.0, sense]))
    return Tracer(settings, Budget(points), detectors).trace(problem, start)


def test_tracer_follows_the_circle_round_its_fold_to_the_bound():
    pts, special, ending = trace(Circle(-0.5, 2.0), 1.0, Settings(ds=0.01, ds_max=0.1,
                                                                  grow=1.5))
    u = np.array([p.u for p in pts])
    assert np.all(np.abs(u[:, 0] ** 2 + u[:, 1] ** 2 - 1) < 1e-14)
    assert ending.code is End.BOUND and pts[-1].u[1] == -0.5 and pts[-1].u[0] < 0
    assert [sp.kind for sp in special] == ["fold"]
    assert abs(special[0].value - 1.0) < 1e-12          # the fold of the circle at mu = 1
    # the other way: straight to the lower bound, no fold
    pts, special, ending = trace(Circle(-0.5, 2.0), -1.0, Settings(ds=0.01, ds_max=0.1,
                                                                   grow=1.5))
    assert special == [] and ending.code is End.BOUND and pts[-1].u[1] == -0.5


def test_tracer_grows_the_step_to_ds_max_and_keeps_the_budget():
    c = Circle(-2.0, 2.0)
    pts, _, ending = trace(c, 1.0, Settings(ds=0.01, ds_max=0.05, grow=2.0), points=6)
    assert c.calls == [0.01, 0.02, 0.04, 0.05, 0.05, 0.05]
    assert ending == Ending(End.MAX_POINTS, "max_points reached") and len(pts) == 7


def test_tracer_shrinks_a_failed_step_then_asks_the_problem_why_it_is_stuck():
    c = Circle(-2.0, 2.0, wall=0.5)
    pts, _, ending = trace(c, 1.0, Settings(ds=0.1, ds_max=0.1, ds_min=1e-3))
    assert ending.code is End.NEWTON_FAILED and pts[-1].u[1] <= 0.5
    failed = [ds for ds in c.calls if ds < 0.1]
    assert failed and min(failed) <= 1e-3 < 2 * min(failed)   # halved down past ds_min
    assert ending.message == f"stuck at ds = {min(c.calls):g}"


def test_natural_settings_never_retry_and_keep_the_step():
    s = Settings(ds=0.1)
    assert not s.retry(0.1) and min(0.1 * s.grow, s.ds_max) == 0.1
    inclusive = Settings(ds=1.0, ds_min=0.25, inclusive=True)
    assert inclusive.retry(0.25) and not Settings(ds=1.0, ds_min=0.25).retry(0.25)


def test_detect_orders_by_position_and_an_exclusive_detector_wins():
    class At(Detector):
        def __init__(self, where, kind, exclusive=False):
            self.where, self.kind, self.exclusive = where, kind, exclusive

        def between(self, problem, a, b):
            return [(self.where, SpecialPoint(self.kind, "mu", self.where, None))]

    got = detect([At(0.7, "fold"), At(0.2, "period-doubling")], None, None, None)
    assert [sp.kind for sp in got] == ["period-doubling", "fold"]
    got = detect([At(0.5, "grazing-stick", exclusive=True), At(0.2, "fold")], None, None,
                 None)
    assert [sp.kind for sp in got] == ["grazing-stick"]


# -- the problem protocol of the orbit problems --------------------------------------------

def test_the_orbit_problems_answer_the_protocol_on_their_own_points():
    """F, its Jacobian and the validity test of the H-branch and the curve problems, at
    points they traced: F ~ 0 there, valid, and J annihilates the step to the next point
    to second order (it is the tangent's normal)."""
    from stickslip.analysis.orbits.continuation import _BranchSteps
    from stickslip.analysis.orbits.curves import _correct, _Curve, _CurveSteps
    from stickslip.analysis.orbits.problem import Problem

    branch = continuation(find_orbit(HYST, period=1), "eta", (2.3, 2.6))
    steps = _BranchSteps(Problem(HYST, "eta", 1, int(branch.direction_all.values[0, 0])),
                         (2.3, 2.6))
    u = np.column_stack([np.unwrap(branch.phi.values), branch.eta.values])
    for k in (3, len(u) // 2, len(u) - 4):
        assert abs(steps.residual(u[k])) <= 1e-12 and steps.valid(u[k])
        J, du = steps.jacobian(u[k]), u[k + 1] - u[k]
        assert abs(J @ du) <= 1e-2 * np.linalg.norm(J) * np.linalg.norm(du)
    assert not steps.valid(np.array([u[3, 0], -1.0]))          # eta < 0: no oscillator

    fold = min((sp for sp in branch.special if sp.kind == Kind.FOLD), key=lambda s: s.value)
    box = [(2.0, 3.0), (0.15, 0.4)]
    curve = _Curve(fold, ("eta", "u0"), box)
    u0 = np.array([fold.orbit.phi[0], fold.value, fold.orbit.osc.u0])
    start = _correct(curve, u0, None, u0)
    cs = _CurveSteps(curve, start, 1.0, box)
    F = cs.residual(start[0])
    assert cs.valid(start[0]) and abs(F[0]) <= 1e-12 and abs(F[1]) <= 1e-11
    assert cs.jacobian(start[0]).shape == (2, 3)
    assert np.linalg.norm(cs.jacobian(start[0]) @ cs.t) < 1e-6 * np.linalg.norm(start[2])


def test_the_strobe_and_tangent_problems_answer_the_protocol_on_their_own_points():
    """The same for the stroboscopic branch (F = P(u) - u) and the tangent-breakaway curve
    (F = E(mu1, mu2) for the start's orbit structure)."""
    from stickslip import Oscillator, periodic_orbits
    from stickslip.analysis.orbits import find_strobe_orbit
    from stickslip.analysis.orbits.strobe import _Solve, _StrobeSteps
    from stickslip.analysis.orbits.tangent_curve import _TangentSteps

    osc = Oscillator.general(0.8, (1.0,), (1,), lam=0.0, xfk=0.6, xfs=0.6, xv=0.0)
    orb = find_strobe_orbit(osc, 1.0, 0.5)
    branch = continuation(orb, "eta", (0.55, 0.95), ds=0.01)
    steps = _StrobeSteps(_Solve(orb, "eta"), "eta", (0.55, 0.95))
    for k in (0, branch.sizes["point"] // 2, -1):
        u = np.array([branch.x.values[k], branch.v.values[k], branch.eta.values[k]])
        assert steps.valid(u) and np.max(np.abs(steps.residual(u))) <= 1e-12
        assert steps.jacobian(u).shape == (2, 2)

    start = Oscillator(eta=2.5, M=1, N=1)
    o = min(periodic_orbits(start, period=1), key=lambda o: abs(o.phi[0] - 1.09))
    end = next(sp for sp in continuation(o, "eta", (2.3, 3.0)).special
               if sp.kind == Kind.TANGENT_BREAKAWAY)
    box = [(2.3, 3.0), (0.05, 0.6)]
    curve = continuation(end, ("eta", "u0"), box)
    ts = _TangentSteps(end, ("eta", "u0"), box)
    ts.walk0 = ts.template(end.orbit)
    k0 = int(np.flatnonzero(curve.s.values == 0.0)[0])
    u = np.column_stack([curve.eta.values, curve.u0.values])
    for k in (k0, k0 + 1, k0 - 1):
        assert ts.valid(u[k]) and abs(ts.residual(u[k])) <= 1e-9
    J = ts.jacobian(u[k0])
    assert abs(J @ (u[k0 + 1] - u[k0])) <= 1e-2 * np.linalg.norm(J) * np.linalg.norm(
        u[k0 + 1] - u[k0])
