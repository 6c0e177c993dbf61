"""Pseudo-arclength continuation of a periodic orbit of H in one parameter (Keller).

Unknowns u = (phi, mu), equation R(phi, mu) = wrap(H^p(phi) - phi) = 0 (see
:mod:`.problem`).  From a converged point A with unit tangent t ⟂ (R_phi, R_mu):

    predictor   u = u_A + ds t
    corrector   Newton on  R(u) = 0,  t.(u - u_A) = ds   (Jacobian [[R_phi, R_mu], t])

so the branch turns around folds (there t_mu = 0, R_phi = 0 and natural continuation in mu
breaks).  Step control: ds grows by GROW after a point that converged in <= 3 iterations and
the tangent turned less than MAX_TURN, and is halved after a failure or a larger turn.

The branch is a problem of the engine (``_BranchSteps``, traced by ``engine.Tracer``).
Between consecutive points A, B its detectors (``DETECTORS``) check for
    a signature change (grazing)       -> located by bisection, kind from the grazing functions
    sgn(m - 1) change, same signature  -> fold, located on R = 0, m = 1
    sgn(m + 1) change, same signature  -> period doubling, located on R = 0, m = -1
A corrector that fails down to ds < DS_DISCONTINUITY is a discontinuity of H^p (a grazing
where the orbit's breakaways change, e.g. a stick turning into a reversal): the branch ends
there, located by bisection like a grazing.  Every run is bounded by max_points and
max_steps; each end has a reason ("end" special points).
"""

from __future__ import annotations

import math

import numpy as np

from ...core.bars import progress_bar
from ..equilibria import Equilibrium
from .curves import continue_curve
from .equilibrium import continue_equilibrium
from .find import _minimal_period, check_minimal_period, subperiod_gap
from .engine import Budget, Detector, Outcome, Settings, Tracer
from .kinds import End, Ending, Kind
from .problem import (
    CONTINUOUS,
    BranchPoint,
    Problem,
    bound_ending,
    check_bounds,
    check_continuable,
    step_settings,
    value_of,
)
from .result import (
    Branch,
    PeriodicOrbit,
    SpecialPoint,
    branch_attrs,
    end_point,
    make_branch,
)
from .special import (
    GRAZINGS,
    born_orbit,
    grazing_functions,
    grazing_kind,
    locate_root,
    locate_switch,
)
from .strobe import StroboscopicOrbit, continue_strobe
from .system_continuation import continue_system
from .system_orbit import SystemOrbit
from .tangent import locate_tangent_breakaway
from .tangent_curve import continue_tangent_curve

__all__ = ["continuation", "Branch"]

GROW = 1.5
MAX_TURN = 0.3            # radians between successive tangents
Z_CONFIRM = 1e-6          # a grazing function this close to 0 confirms a switching point
UNCONFIRMED = "the corrector stopped"
#: a trial point of smaller period q, one step from a point farther than this from every
#: period-q orbit, is a jump of the corrector to another root of R^p, not the branch's end
JUMP_GAP = 1e-6
DS_DISCONTINUITY = 1e-7   # a corrector failing below this step: H^p jumps there
CLOSED = 1e-8             # a branch back at its start lands this close to it (|(phi, mu)|)
RETURN_STEPS = 8          # corrector steps that follow a branch back to its start


def continuation(orb, parameter: str | None = None, bounds=None, ds: float | None = None,
                 ds_max: float | None = None, max_points: int = 2000,
                 max_steps: int | None = None, progress: bool | None = None,
                 at=None) -> Branch:
    """Continue a periodic orbit of H in one parameter by pseudo-arclength, both ways.

    Parameters
    ----------
    orb : PeriodicOrbit (from find_orbit / periodic_orbits); with ``at``: a Branch
    parameter : str
        Any continuous sweepable parameter: "eta", "u0", "lam", "xfk", "xfs", "xv", or
        "amplitudes[k]" / "phases[k]" of a general forcing.
    bounds : (lo, hi) containing the orbit's parameter value; the branch stops at them.
    ds : first step in arclength of (phi [rad], mu), in (0, hi - lo]; default (hi - lo) /
        200; at most ds_max.
    ds_max : largest step; default (hi - lo) / 20 (it may exceed hi - lo: the arclength
        counts phi too).
    max_points : bound on the points of the whole branch; max_steps: on the corrector
        calls (default 4 max_points).
    at : a "period-doubling" SpecialPoint of the Branch ``orb``: branch switching.  The
        period-2p orbit born there is found by Newton on R^{2p} next to the doubling point
        (``born_orbit``) and continued away from it, in the branch's parameter and bounds
        unless others are given.

    A "fold", "period-doubling" or grazing SpecialPoint with two parameters, e.g.
    ``continuation(fold, ("eta", "u0"), ((2.3, 2.6), (0.2, 0.3)))``, gives the curve of
    such points in that plane (``curves.continue_curve``); a "tangent-breakaway" one, the
    curve of tangent breakaways (``tangent_curve.continue_tangent_curve``).

    An Equilibrium (steady sliding of an unforced oscillator, ``find_equilibrium``) is
    continued at 201 parameter values with its "hopf" points located to 1e-12
    (``equilibrium.continue_equilibrium``).

    A System's orbit (a SystemOrbit from find_orbit(system, ...)) is continued along a
    parameter path ("forcing[0].frequency", "contacts[1].belt", ...) by pseudo-arclength
    in (q, v, mu), with its folds, period doublings, Neimark-Sacker points and per-contact
    grazings located to 1e-10 (``system_continuation.continue_system``).

    An orbit that never sticks (a StroboscopicOrbit, fixed point of the stroboscopic map)
    is continued by natural continuation instead (``strobe.continue_strobe``; ds is then
    the parameter step).

    Returns a Branch (xarray.Dataset) along ``s`` (arclength from the start, negative on the
    way down) with the parameter, phi (phase of the first breakaway), x (eq. 19), direction,
    multiplier m, stable (|m| < 1), signature, residual; variables along ``point`` hold all p
    breakaways.  ``branch.special`` lists the folds, period doublings, grazings and the two
    ends, each with its parameter value (<= 1e-10) and orbit, in their order along the
    branch (increasing s: the end at the most negative s first, the other end last), not
    by parameter value (the branch turns at folds).
    """
    settings = dict(ds=ds, ds_max=ds_max, max_points=max_points, max_steps=max_steps,
                    progress=progress)
    _not_for_a_system_yet(orb, at)
    if at is not None:
        return _switch(orb, at, parameter, bounds, settings)
    if isinstance(orb, Equilibrium):
        return continue_equilibrium(orb, parameter, bounds)
    if isinstance(orb, SpecialPoint) and orb.kind == Kind.TANGENT_BREAKAWAY:
        return continue_tangent_curve(orb, parameter, bounds, max_points=max_points)
    if isinstance(orb, SpecialPoint):
        return continue_curve(orb, parameter, bounds, ds=ds, ds_max=ds_max,
                              max_points=max_points)
    if isinstance(orb, StroboscopicOrbit):
        return continue_strobe(orb, parameter, bounds, step=ds, max_points=max_points)
    if isinstance(orb, SystemOrbit):
        return continue_system(orb, parameter, bounds, ds=ds, ds_max=ds_max,
                               max_points=max_points, max_steps=max_steps)
    if not isinstance(orb, PeriodicOrbit):
        raise ValueError(f"orb must be a PeriodicOrbit (from find_orbit or periodic_orbits) "
                         f"or a StroboscopicOrbit (find_strobe_orbit); got "
                         f"{type(orb).__name__}")
    return _continue(orb, parameter, bounds, (-1.0, 1.0), **settings)


def _continue(orb, parameter, bounds, senses, ds, ds_max, max_points, max_steps, progress):
    """continuation of a PeriodicOrbit along the given senses of the tangent (-1: towards
    smaller parameter values at the start, +1: larger)."""
    parameter = check_continuable(orb.osc, parameter)
    lo, hi = check_bounds(bounds, value_of(orb.osc, parameter), parameter)
    span = hi - lo
    ds, ds_max, max_points, max_steps = step_settings(span, ds, ds_max, max_points,
                                                      max_steps, per=20)

    problem = Problem(orb.osc, parameter, orb.period, int(orb.direction[0]))
    for b in (lo, hi):
        problem.oscillator(b)          # a ValueError naming the parameter if out of range
    problem.checked = (lo, hi) if parameter in CONTINUOUS else None
    mu0 = value_of(orb.osc, parameter)
    start = problem.at_value(BranchPoint(u=np.array([orb.phi[0], mu0]), walk=None), mu0)
    if start is None or not problem.tangent(start, None):
        raise ValueError("orb: the orbit does not converge again at its own parameter value")
    check_minimal_period(start.walk, "orb")
    bar = _progress(progress, max_points)
    halves, specials = [], []
    steps = _BranchSteps(problem, (lo, hi))
    tracer = Tracer(Settings(ds=ds, ds_max=ds_max, ds_min=DS_DISCONTINUITY, grow=GROW),
                    Budget(max_points - 1, max_steps, bar=bar), DETECTORS)
    for k, sense in enumerate(senses):
        first = BranchPoint(u=start.u.copy(), walk=start.walk, r_mu=start.r_mu,
                            tangent=sense * start.tangent)
        share = 0.5 if k < len(senses) - 1 else 1.0
        pts, spec, ending = tracer.trace(steps, first, share)
        halves.append(pts)
        specials.append(spec + [steps.end_point(pts, ending)])
        if ending.code is End.CLOSED_LOOP:
            break
    bar.close()
    down, up = halves if len(halves) == 2 else (halves[0][:1], halves[0])
    points = down[::-1] + up[1:]
    s = np.concatenate([-_arclength(down)[::-1], _arclength(up)[1:]])
    # along the branch (increasing s): each half's points come in the order traced
    special = specials[0][::-1] + specials[1] if len(specials) == 2 else specials[0]
    return _dataset(problem, points, s, special, (lo, hi))


def _not_for_a_system_yet(orb, at) -> None:
    """ValueError for what the guide lists as not done for a System yet, before the
    Oscillator's code meets a SystemOrbit where it reads a PeriodicOrbit (an
    AttributeError): branch switching (at=) and the curves of special points."""
    sp, name = (at, "at") if at is not None else (orb, "orb")
    if isinstance(sp, SpecialPoint) and isinstance(sp.orbit, SystemOrbit):
        what = ("branch switching at a period doubling (at=)" if at is not None else
                "curves of special points in two parameters")
        raise ValueError(f"{name}: not available for a System yet: {what}; continue the "
                         f"System's orbit (find_orbit) in one parameter")


def _switch(branch, at, parameter, bounds, settings):
    """The period-2p branch born at the period doubling `at` of `branch`."""
    if not isinstance(branch, Branch) or not hasattr(branch, "special"):
        raise ValueError("with at=, the first argument must be the Branch that holds it")
    if not isinstance(at, SpecialPoint) or at.kind != Kind.PERIOD_DOUBLING:
        raise ValueError(f"at must be a 'period-doubling' SpecialPoint of the branch; got "
                         f"{getattr(at, 'kind', at)!r}")
    # the same point (or a copy of it: kind, parameter and value equal)
    if not any(sp is at or (sp.kind, sp.parameter, sp.value) == (at.kind, at.parameter,
                                                                at.value)
               for sp in branch.special):
        doublings = [f"{sp.value:.10g}" for sp in branch.special if sp.kind == at.kind]
        raise ValueError(f"at: the period doubling at {at.parameter} = {at.value:.10g} "
                         f"(period {at.orbit.period}) is not on this branch (period "
                         f"{branch.attrs['period']}, its period doublings: "
                         f"{', '.join(doublings) or 'none'}); pass the branch it was found on")
    parameter = parameter or branch.attrs["parameter"]
    bounds = bounds if bounds is not None else tuple(branch.attrs["bounds"])
    child, side = born_orbit(at)
    return _continue(child, parameter, bounds, (side,), **settings)


class _BranchSteps:
    """The periodic orbits of H in one parameter as a problem of the engine: F = R(phi, mu),
    the Jacobian (R_phi, R_mu) = (m - 1, R_mu), valid where the walk closes; one step is
    the pseudo-arclength predictor and corrector of ``problem.Problem``, and the ends are
    the bounds, a discontinuity of H^p (a grazing located by bisection), an orbit of
    smaller period and a closed loop."""

    def __init__(self, problem, bounds):
        self.problem, self.bounds = problem, bounds

    def residual(self, u):
        w = self.problem.walk(u[0], u[1])
        return None if w is None else w.residual

    def jacobian(self, u):
        w = self.problem.walk(u[0], u[1])
        return None if w is None else np.array(
            [w.multiplier - 1.0, self.problem.r_mu(u[0], u[1], w.residual, w)])

    def valid(self, u) -> bool:
        w = self.problem.walk(u[0], u[1])
        return w is not None and w.closes

    def step(self, a, ds, points):
        """The corrector's point at ds along a's tangent; a landing on the bound the
        predictor crosses (or the corrector's point passes); None: retry shorter (the
        corrector failed, or the tangent turned by more than MAX_TURN)."""
        problem, (lo, hi) = self.problem, self.bounds
        edge = _edge_ahead(a, ds, lo, hi)
        if edge is not None and a.mu == edge:
            return Outcome(ending=bound_ending(problem.parameter, edge, a.mu))
        b = problem.correct(a, ds)
        if b is not None and not problem.tangent(b, a.tangent):
            b = None
        if b is None and edge is not None:
            land = edge     # the predictor left the range (the parameter may be invalid)
        elif b is None or (b.tangent @ a.tangent < math.cos(MAX_TURN)
                           and ds > DS_DISCONTINUITY):
            return None
        else:
            land = None if lo <= b.mu <= hi else (hi if b.mu > hi else lo)
        if land is not None:
            last = problem.at_value(a, land)
            if last is not None and problem.tangent(last, a.tangent):
                return Outcome(point=last, ending=bound_ending(problem.parameter, land, last.mu),
                               counted=False)
            return Outcome(ending=bound_ending(problem.parameter, land, points[-1].mu))
        q = _minimal_period(b.walk)
        if q < problem.p and subperiod_gap(a.walk, q) > JUMP_GAP:
            # a is nowhere near a period-q orbit: the corrector jumped to another root of
            # R^p (the period-q orbit traversed p/q times, deep in a cascade): retry shorter
            return None
        if q < problem.p:
            # the branch has met the orbit of period q | p traversed p/q times (where that
            # orbit doubles): beyond, its m = m_q^(p/q) would give false folds
            return Outcome(ending=Ending(End.SUBPERIOD, f"the orbit becomes the period-{q} "
                                         f"orbit traversed {problem.p // q} times"))
        if _returned(problem, points + [b], ds):
            return Outcome(point=b, ending=Ending(
                End.CLOSED_LOOP, "closed loop (the branch returns to its start)"))
        return Outcome(point=b)

    def stuck(self, a, ds, points):
        """The corrector fails at any step: H^p jumps ahead, the branch ends there."""
        graze, last, confirmed = _grazing(self.problem, a, ds)
        if not confirmed:
            return Outcome(point=last, ending=Ending(End.UNCONFIRMED, graze.detail,
                                                    graze.value, graze.error),
                           detect=False, counted=False)
        message = (f"H^{self.problem.p} discontinuous at a {graze.kind} "
                   f"({GRAZINGS[graze.kind]})")
        return Outcome(point=last, special=[graze], detect=False, counted=False,
                       ending=Ending(End.DISCONTINUITY, message, graze.value, graze.error))

    def may_grow(self, a, b) -> bool:
        return b.tangent @ a.tangent > math.cos(MAX_TURN / 3)

    def end_point(self, pts, ending) -> SpecialPoint:
        """The "end" SpecialPoint of a trace."""
        problem = self.problem
        return end_point(problem.parameter, pts[-1].mu, problem.orbit(pts[-1]), ending)


def _edge_ahead(a, ds, lo, hi):
    """The bound the predictor from a crosses (None if it stays inside)."""
    mu = a.mu + ds * a.tangent[1]
    return hi if mu > hi else lo if mu < lo else None


def _returned(problem, pts, ds) -> bool:
    """The last step passed the start again (phi on the circle), after leaving it.  The
    start lies near the chord of the last step (within a quarter step: the chord leaves
    the curve by ~ curvature ds^2 / 8) heading the same way as at the start (the other
    sheet near a fold heads back) -- a necessary condition only (a long step passes
    near the start from another sheet).  It is confirmed where the step's end lies just
    ahead of the start on the start's own piece of branch: ahead along the start's
    tangent, and reached by following the branch forward from the start (``_reaches``)."""
    if len(pts) < 4:
        return False
    a, b, start = pts[-2].u, pts[-1].u, pts[0].u
    # distance of the start from the segment a-b, phi taken mod 2 pi
    shift = np.array([2 * math.pi * round((a[0] - start[0]) / (2 * math.pi)), 0.0])
    d, ab = start + shift - a, b - a
    t = np.clip(d @ ab / (ab @ ab), 0.0, 1.0)
    same_way = pts[-1].tangent @ pts[0].tangent > 0.9
    if not (np.hypot(*(d - t * ab)) < 0.25 * ds and same_way):
        return False
    end = b - shift
    return bool(pts[0].tangent @ (end - start) > 0) and _reaches(problem, pts[0], end)


def _reaches(problem, a, target) -> bool:
    """Following the branch forward from a meets target: RETURN_STEPS corrector steps, each
    from the last point along its own tangent by a share of the remaining distance along
    it (short steps cannot jump to another sheet: the corrector refuses a point that
    drifts farther than its step), the last onto the hyperplane through target, which it
    must meet at target itself (within CLOSED)."""
    pt = a
    for left in range(RETURN_STEPS, 0, -1):
        nxt = problem.correct(pt, float(pt.tangent @ (target - pt.u)) / left)
        if nxt is None or not problem.tangent(nxt, pt.tangent):
            return False
        pt = nxt
    return bool(np.hypot(*(pt.u - target)) < CLOSED)


class Crossing(Detector):
    """A fold (m = +1) or period doubling (m = -1) on a piece of branch of one signature:
    m - c changes sign between a and b; located on R = 0, m = c by regula falsi
    (``special.locate_root``)."""

    def __init__(self, kind: Kind):
        self.kind, self.c = kind, kind.multiplier

    def between(self, steps, a, b) -> list:
        problem = steps.problem
        if (a.multiplier - self.c) * (b.multiplier - self.c) >= 0:
            return []
        found = locate_root(problem, a, float(a.tangent @ (b.u - a.u)),
                            lambda p: p.multiplier - self.c)
        if found is None:
            return []
        pt, err = found
        return [(float(a.tangent @ (pt.u - a.u)),
                 SpecialPoint(self.kind, problem.parameter, pt.mu, problem.orbit(pt),
                              error=err, detail=f"m = {pt.multiplier:.15g}"))]


class Grazing(Detector):
    """A change of the orbit's signature between a and b: the switch located by bisection,
    its kind (a grazing, or a tangent breakaway located on its own defining system) from
    the grazing functions there (``_grazing``).  Exclusive: the multipliers may jump
    across the switch without a root of m -+ 1."""
    exclusive = True

    def between(self, steps, a, b) -> list:
        if a.signature == b.signature:
            return []
        return [(0.0, _grazing(steps.problem, a, float(a.tangent @ (b.u - a.u)))[0])]


#: the detectors of a branch of H, in the order they are asked
DETECTORS = (Grazing(), Crossing(Kind.FOLD), Crossing(Kind.PERIOD_DOUBLING))


def _grazing(problem, a, s_b):
    """Where a's signature stops holding between a and the point s_b from it (bisection,
    ``special.locate_switch``), its kind from the grazing functions there; returns (the
    grazing point, the last point with a's signature, whether a switching condition
    holds there: False where the corrector merely stopped, ``UNCONFIRMED``)."""
    good, bad, err = locate_switch(problem, a, s_b, lambda p: p.signature == a.signature)
    kind, z = grazing_kind(problem.oscillator(good.mu), good.walk)
    err = max(err, _extrapolation_gap(problem, a, good, kind, z))
    what = (f"signature '{' '.join(a.signature)}' -> '{' '.join(bad.signature)}'"
            if bad is not None else f"no period-{problem.p} orbit nearby beyond it")
    problem.tangent(good, a.tangent)
    value, detail, confirmed = good.mu, f"z = {z:.2e}; {what}", True
    if kind == Kind.TANGENT_BREAKAWAY:
        # the corrector stops short of it (m ~ 1/G' grows without bound): solve the
        # smooth defining system G' = 0, E = 0 instead (``tangent``)
        end = locate_tangent_breakaway(problem, good, (good.mu - a.mu) or good.tangent[1])
        if end is not None:
            value, err = end.value, end.error
            system = ("G' = 0, d G = x_fs" if math.isfinite(end.excess) else
                      "G' = 0, G'' = 0: the tangency itself is born at the breakaway")
            detail += (f"; located on {system} (breakaway {end.index}, phi = "
                       f"{end.phi:.12f}); the orbit given is the last converged one")
        elif bad is None and z > Z_CONFIRM:
            # no switching condition holds where the corrector stopped: not a grazing
            confirmed = False
            detail = (f"{UNCONFIRMED} (|R| <= 1e-12 not reached at any step beyond "
                      f"{problem.parameter} = {good.mu:.10f}), and no switching condition "
                      f"holds there: the nearest, a tangent breakaway, is z = {z:.1e} away; "
                      "the orbit may go on")
    return SpecialPoint(kind, problem.parameter, value, problem.orbit(good), error=err,
                        detail=detail), good, confirmed


def _extrapolation_gap(problem, a, good, kind, z) -> float:
    """|mu where z extrapolates to 0 - good.mu|, z linear in mu through a and good: the
    distance to the grazing left where the corrector stopped converging before z = 0
    (e.g. near a tangent breakaway, where m grows without bound)."""
    if good.mu == a.mu:
        return 0.0
    za = grazing_functions(problem.oscillator(a.mu), a.walk)[kind]
    slope = (z - za) / (good.mu - a.mu)
    return abs(z / slope) if slope and math.isfinite(slope) else 0.0


def _arclength(pts):
    steps = [np.hypot(*(b.u - a.u)) for a, b in zip(pts[:-1], pts[1:])]
    return np.concatenate([[0.0], np.cumsum(steps)])


def _dataset(problem, points, s, special, bounds) -> Branch:
    p = problem.p
    orbs = [problem.orbit(pt) for pt in points]
    mu = np.array([pt.mu for pt in points])
    data = {
        problem.parameter.replace("[", "_").replace("]", ""): ("s", mu),
        "phi": ("s", np.array([o.phi[0] for o in orbs])),
        "x": ("s", np.array([o.x[0] for o in orbs])),
        "multiplier": ("s", np.array([o.multiplier for o in orbs])),
        "stable": ("s", np.array([o.stable for o in orbs])),
        "signature": ("s", np.array([" ".join(o.signature) for o in orbs], dtype=str)),
        "residual": ("s", np.array([o.residual for o in orbs])),
        "phi_all": (("s", "point"), np.array([o.phi for o in orbs]).reshape(-1, p)),
        "x_all": (("s", "point"), np.array([o.x for o in orbs]).reshape(-1, p)),
        "direction_all": (("s", "point"), np.array([o.direction for o in orbs]).reshape(-1, p)),
    }
    attrs = branch_attrs(problem.osc, problem.parameter, bounds, period=p, map="H")
    return make_branch(data, {"s": s}, attrs, special)


def _progress(progress, total):
    """A bar over the branch's points, by default for more than 200 (a point is ~1e4
    breakaways of Newton's runs, so this is LONG_WORK's rule)."""
    return progress_bar(progress, total, "point", "continuation", work=total * 10_000)
