"""Orbits that never stick: the stroboscopic map P and its fixed points.

An orbit without a breakaway has no map H.  P maps the state u = (x, x') at the phase phi0
(tau = phi0/omega + j T, T = 2 pi N/eta) to the state k forcing periods later; a fixed point
of P^k is a periodic orbit of the flow whatever its events.  DP is carried by the engine as
the fixed-time perturbation (dx, dv) through every segment: the transition matrix of each
slip times the saltation matrix of each switch (shared/notes/nonsmooth-sensitivity.md), so
its eigenvalues are the Floquet multipliers.  A stick collapses the velocity (saltation
[[1, 0], [0, 0]] at slip -> stick), so for an orbit that sticks DP has rank 1 and its
nonzero eigenvalue is the multiplier of H^p.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...core._engine import REVERSAL, SLIP_STICK, resolve_start, strobe
from ...core import _runner
from ...core.model import Oscillator, _real
from ...core.physics import needed_friction, state_dimension, stick_margin
from ...core.solution import stop_reason
from ..parameters import oscillators_along
from .engine import Budget, Detector, Outcome, Settings, Tracer
from .fixed_point import newton_fixed_point
from .kinds import End, Ending, Kind
from .problem import bound_ending, check_bounds, check_continuable, first_step, value_of
from .residual import EVENTS_KEPT, cyclic, segments
from .result import SpecialPoint, branch_attrs, end_point, make_branch
from .search import bisect
from .special import segment_grazings

__all__ = ["StroboscopicOrbit", "stroboscopic_map", "find_strobe_orbit", "continue_strobe"]

TOL = 1e-12               # |P(u) - u| (max norm) at a solution
MAX_NEWTON = 60
MAX_HALVINGS = 30


@dataclass(frozen=True)
class StroboscopicOrbit:
    """A fixed point u = (x, v) of P^k at the phase `phase`: a periodic orbit of the flow.

    periods : k, forcing periods per cycle;  jacobian : DP^k (2 x 2);
    multipliers : its eigenvalues (Floquet multipliers, complex);  stable : all |.| < 1;
    signature : the segments over one cycle from the phase on ("slip+", "slip-", "stick",
    "reversal");  residual : |P^k(u) - u| (max norm);  reversal_x : x at each reversal;
    stop_margin : x_fs - |G| at the belt-speed crossing nearest the boundary, G the needed
    friction there (< 0 a reversal, > 0 a stick; 0 where stops begin or end);
    motion : (start (r0, x, v, mode), events (kind, k, r, x, mode after)) over one cycle.
    """
    osc: Oscillator = field(repr=False)
    phase: float
    periods: int
    x: float
    v: float
    jacobian: np.ndarray = field(repr=False)
    multipliers: np.ndarray
    stable: bool
    signature: tuple
    residual: float
    reversal_x: np.ndarray = field(repr=False)
    stop_margin: float = math.nan
    motion: tuple = field(default=(), repr=False)

    def __repr__(self) -> str:
        ms = ", ".join(f"{m:.6g}" for m in self.multipliers)
        return (f"StroboscopicOrbit(periods={self.periods}, phase={self.phase:g}, "
                f"x={self.x:.10g}, v={self.v:.10g}, multipliers=[{ms}], "
                f"{'stable' if self.stable else 'unstable'}, signature="
                f"'{' '.join(self.signature)}', residual={self.residual:.1e})")


def stroboscopic_map(osc: Oscillator, x: float, v: float, phase: float = 0.0,
                     periods: int = 1):
    """P^k(x, v) and DP^k at the phase (radians, eq. 16), k = periods.

    Returns (u, DP, events, reason): u the state k T later, DP its 2 x 2 Jacobian, events
    (kind, k, r, x, mode after) of the switches on the way (tau = k T + r) and the start's
    mode, reason None or why the run stopped early.
    """
    row = osc._row
    state = np.array([0.0, float(np.mod(phase, 2 * math.pi)) / osc.omega, x, v, 0.0])
    resolve_start(row, state)       # a stuck start that cannot stay stuck is released
    span = periods * osc.period
    cap = EVENTS_KEPT * max(periods, 1) * 4
    cols, end = [], None
    for dx0, dv0 in ((1.0, 0.0), (0.0, 1.0)):
        ev = (np.empty(cap, np.int64), np.empty(cap), np.empty(cap), np.empty(cap),
              np.empty(cap, np.int64))
        st, _k, _r, x1, v1, _m, dx, dv, n_ev = strobe(row, *state[:4], int(state[4]), span,
                                                      dx0, dv0, *ev, _runner.MAX_STEPS,
                                                      _runner.s_cap(osc),
                                                      _runner.MAX_EVENTS_PER_ITERATE * periods)
        if st != 0:
            return None, None, None, stop_reason(st)
        if n_ev > cap:
            return None, None, None, f"more than {cap} switching events in {periods} periods"
        cols.append((dx, dv))
        end = (x1, v1, tuple(e[:n_ev] for e in ev), int(state[4]))
    x1, v1, events, mode0 = end
    return np.array([x1, v1]), np.array(cols).T, events + (mode0,), None


def find_strobe_orbit(osc: Oscillator, x: float, v: float, phase: float = 0.0,
                      periods: int = 1) -> StroboscopicOrbit:
    """The fixed point of P^k near (x, v) by Newton on P^k(u) - u with the Jacobian DP^k - I
    (steps halved until the residual decreases); ValueError giving the residual if it does
    not converge."""
    _runner.check_oscillator(osc)
    periods = _runner.check_count("periods", periods, lo=1, hi=1000)
    u = np.array([_real("x", x), _real("v", v)])
    phase = _real("phase", phase)
    got = _newton(osc, u, phase, periods)
    if got.converged and _ends_stuck_starts_slipping(osc, got):
        # the cycle ends stuck on the belt at the section, so the mass is stuck there: the
        # slipping start (x' a rounding away from x_v) is a fixed point only of the slip
        # branch of P, reached as x' -> x_v, and would need a release with |G| < x_fs.  The
        # orbit through that state is the one from the stuck start (x, x_v) (P is
        # discontinuous at x' = x_v, and the stuck branch forgets x': Newton keeps x_v)
        stuck = _newton(osc, np.array([got.u[0], osc.xv]), phase, periods)
        if not stuck.converged:
            raise ValueError(f"x, v: Newton on P^{periods}(u) - u from ({x!r}, {v!r}) "
                             f"reached x' = x_v + {got.u[1] - osc.xv:.3g} with a slipping "
                             f"start whose cycle ends stuck there (a fixed point only of "
                             f"the slip branch of P: the stuck mass is not released); from "
                             f"the stuck state Newton does not converge: |P(u) - u| = "
                             f"{stuck.residual:.3g}")
        got = stuck
    if got.converged:
        return _orbit(osc, phase, periods, got.u, got.jacobian, got.extra, got.residual)
    raise ValueError(f"x, v: Newton on P^{periods}(u) - u from ({x!r}, {v!r}) did not "
                     f"converge: |P(u) - u| = {got.residual:.3g}"
                     + (f" ({got.reason})" if got.reason else ""))


def _newton(osc, u, phase, periods):
    return newton_fixed_point(lambda w: stroboscopic_map(osc, *w, phase, periods), u, TOL,
                              MAX_NEWTON, MAX_HALVINGS)


def _ends_stuck_starts_slipping(osc, got) -> bool:
    """Whether the converged fixed point starts slipping a rounding away from belt speed
    (|x' - x_v| <= 1e-9 max(1, |x_v|)) while its cycle ends stuck (the mode after its last
    event, or its start's, is stick)."""
    kinds, _ks, _rs, _xs, modes, mode0 = got.extra
    end = int(modes[len(kinds) - 1]) if len(kinds) else mode0
    near = abs(got.u[1] - osc.xv) <= 1e-9 * max(1.0, abs(osc.xv))
    return near and mode0 != 0 and end == 0


def _orbit(osc, phase, periods, u, jac, events, res):
    kinds, _ks, rs, xs, modes, mode0 = events
    mult = np.linalg.eigvals(jac)
    ends = (kinds == REVERSAL) | (kinds == SLIP_STICK)
    margins = stick_margin(osc, needed_friction(osc, rs[ends], xs[ends]))
    margin = float(margins[np.argmin(np.abs(margins))]) if len(margins) else math.inf
    start = (float(np.mod(phase, 2 * math.pi)) / osc.omega, float(u[0]), float(u[1]), mode0)
    return StroboscopicOrbit(osc=osc, phase=phase, periods=periods, x=float(u[0]),
                             v=float(u[1]), jacobian=jac, multipliers=mult,
                             stable=bool(np.all(np.abs(mult) < 1)),
                             signature=segments(mode0, kinds, modes), residual=res,
                             reversal_x=xs[kinds == REVERSAL], stop_margin=margin,
                             motion=(start, events[:5]))


# -- continuation of a stroboscopic orbit ----------------------------------------------------

BISECT = 60               # bisections of a parameter bracket (to ~1e-18 of it)
MU_TOL = 1e-11            # final width of a located parameter bracket


def continue_strobe(orb: StroboscopicOrbit, parameter: str, bounds, step=None,
                    max_points: int = 2000):
    """Natural continuation of a fixed point of P^k in one parameter (both ways from the
    start): at each step Newton from the previous point, extrapolated linearly.  Between
    consecutive points, a change of signature (e.g. where stops begin: stop_margin = 0) and
    max |multiplier| crossing 1 (fold: +1, period doubling: -1, Neimark-Sacker: a complex
    pair) are located by bisection on the parameter to MU_TOL.  A Newton failure ends the
    branch (a fold of P cannot be passed this way: use the H-map continuation for orbits
    that stick).  Returns a Branch along ``point`` with the parameter, the fixed point (x, v),
    the multipliers, stability, signature, stop_margin, residual and x_extreme (the largest
    |x| at a reversal: the amplitude of a motion that turns round without stopping)."""
    parameter = check_continuable(orb.osc, parameter)
    mu0 = value_of(orb.osc, parameter)
    lo, hi = check_bounds(bounds, mu0, parameter)
    step = first_step(step, math.inf, hi - lo, (hi - lo) / 100)
    max_points = _runner.check_count("max_points", max_points, lo=2, hi=10**7)

    solve = _Solve(orb, parameter)

    halves, special = [], []
    steps = _StrobeSteps(solve, parameter, (lo, hi))
    for sense in (-1.0, 1.0):
        steps.sense = sense
        tracer = Tracer(Settings(ds=step), Budget(max_points // 2 - 1), DETECTORS)
        trace, found, ending = tracer.trace(steps, (mu0, orb))
        special += found
        special.append(end_point(parameter, trace[-1][0], trace[-1][1], ending))
        halves.append(([o for _, o in trace], [mu for mu, _ in trace]))
    (dp, dm), (up, um) = halves
    pts, mus = dp[::-1] + up[1:], dm[::-1] + um[1:]
    special.sort(key=lambda sp: sp.value)
    mult = np.array([o.multipliers for o in pts])
    data = {parameter.replace("[", "_").replace("]", ""): ("point", np.array(mus)),
            "x": ("point", np.array([o.x for o in pts])),
            "v": ("point", np.array([o.v for o in pts])),
            "multiplier_abs": ("point", np.abs(mult).max(axis=1)),
            "multiplier_re": (("point", "floquet"), mult.real),
            "multiplier_im": (("point", "floquet"), mult.imag),
            "stable": ("point", np.array([o.stable for o in pts])),
            "signature": ("point", np.array([" ".join(o.signature) for o in pts], dtype=str)),
            "stop_margin": ("point", np.array([o.stop_margin for o in pts])),
            "x_extreme": ("point", np.array([np.max(np.abs(o.reversal_x))
                                             if len(o.reversal_x) else np.nan for o in pts])),
            "residual": ("point", np.array([o.residual for o in pts]))}
    attrs = branch_attrs(orb.osc, parameter, (lo, hi), periods=orb.periods, phase=orb.phase,
                         map="stroboscopic")
    return make_branch(data, {}, attrs, special)


class _Solve:
    """The fixed point of P^k of orb's family at a parameter value, from a guess."""

    def __init__(self, orb, parameter):
        self.base, self.parameter = orb.osc, parameter
        self.phase, self.periods = orb.phase, orb.periods

    def osc(self, mu):
        return oscillators_along(self.base, self.parameter, [mu])[1][0]

    def __call__(self, mu, u):
        return find_strobe_orbit(self.osc(mu), *u, self.phase, self.periods)


class _StrobeSteps:
    """Fixed points of P^k in one parameter as a problem of the engine: F = P^k(u) - u,
    Jacobian DP^k - I, valid where the run reaches k T; natural continuation, a step of
    ds in the parameter towards `sense` (clamped to the bounds) with Newton from the last
    two points extrapolated.  Points are (mu, StroboscopicOrbit)."""

    def __init__(self, solve, parameter, bounds):
        self.solve, self.parameter, self.bounds, self.sense = solve, parameter, bounds, 1.0

    def residual(self, u):
        p_u, _, _, reason = stroboscopic_map(self.solve.osc(u[2]), u[0], u[1],
                                             self.solve.phase, self.solve.periods)
        return None if reason is not None else p_u - u[:2]

    def jacobian(self, u):
        osc = self.solve.osc(u[2])
        _, jac, _, reason = stroboscopic_map(osc, u[0], u[1], self.solve.phase,
                                             self.solve.periods)
        return None if reason is not None else jac - np.eye(state_dimension(osc))

    def valid(self, u) -> bool:
        return self.residual(u) is not None

    def step(self, a, ds, points):
        lo, hi = self.bounds
        mu = min(max(a[0] + self.sense * ds, lo), hi)
        guess = np.array([points[-1][1].x, points[-1][1].v])
        if len(points) > 1:
            guess = 2 * guess - np.array([points[-2][1].x, points[-2][1].v])
        try:
            o = self.solve(mu, guess)
        except ValueError as e:
            return Outcome(ending=Ending(End.NEWTON_FAILED, f"Newton failed at "
                                         f"{self.parameter} = {mu:.12g} ({e})"))
        at_bound = bound_ending(self.parameter, mu, mu) if mu in (lo, hi) else None
        return Outcome(point=(mu, o), ending=at_bound)

    def stuck(self, a, ds, points):
        raise AssertionError("a natural step ends the trace where it fails")

    def may_grow(self, a, b) -> bool:
        return True


class Grazing(Detector):
    """A change of signature between a and b (e.g. where stops begin: stop_margin = 0),
    located by bisection on the parameter to MU_TOL, named by the grazing function closest
    to 0.  Exclusive: the multipliers may jump across the switch, not a crossing.

    Signatures compare as cycles (``residual.cyclic``): an event that moves across the
    section phase only changes where the cycle is read from ('slip- stick slip-' becomes
    'stick slip- stick'), the orbit is smooth there, and it is no special point."""
    exclusive = True

    def between(self, steps, a, b) -> list:
        (mu_a, a), (mu_b, b) = a, b
        want = cyclic(a.signature)
        if cyclic(b.signature) == want:
            return []
        good, mu_g, err = _bisect(steps.solve, mu_a, a, mu_b,
                                  lambda o: cyclic(o.signature) == want)
        z = segment_grazings(good.osc, *good.motion)
        kind = min(z, key=lambda k: abs(z[k]))
        return [(0.0, SpecialPoint(kind, steps.parameter, mu_g, good, error=err,
                                   detail=f"z = {z[kind]:.2e}; signature "
                                          f"'{' '.join(a.signature)}' -> "
                                          f"'{' '.join(b.signature)}'"))]


class Floquet(Detector):
    """max |multiplier| crossing 1 between a and b, located by bisection on the parameter:
    a fold (+1), period doubling (-1) or Neimark-Sacker point (a complex pair), named by
    the leading multiplier there."""

    def between(self, steps, a, b) -> list:
        (mu_a, a), (mu_b, b) = a, b
        ma, mb = np.max(np.abs(a.multipliers)), np.max(np.abs(b.multipliers))
        if not (ma - 1) * (mb - 1) < 0:
            return []
        inside = ma < 1
        good, mu_c, err = _bisect(steps.solve, mu_a, a, mu_b,
                                  lambda o: (np.max(np.abs(o.multipliers)) < 1) == inside)
        lead = good.multipliers[np.argmax(np.abs(good.multipliers))]
        kind = (Kind.NEIMARK_SACKER if abs(lead.imag) > 1e-8 else
                Kind.FOLD if lead.real > 0 else Kind.PERIOD_DOUBLING)
        return [(0.0, SpecialPoint(kind, steps.parameter, mu_c, good, error=err,
                                   detail=f"multiplier {lead:.6g}"))]


#: the detectors of a stroboscopic branch, in the order they are asked
DETECTORS = (Grazing(), Floquet())


def _bisect(solve, mu_a, a, mu_b, good):
    """Bisection on the parameter between a (good) and mu_b (not good): (last good orbit,
    its parameter, bracket width).  Each trial is solved from the last good orbit."""
    def probe(mu, lo, best):
        try:
            o = solve(mu, (best.x, best.v))
        except ValueError:
            return False, None
        return good(o), o

    lo, hi, best, _ = bisect(probe, mu_a, mu_b, a, MU_TOL, BISECT)
    return best, lo, abs(hi - lo)
