"""Continuation of a System's periodic orbit in one parameter (issue 22), on the engine.

The orbit is a fixed point of the stroboscopic map P^k, or of the breakaway map of one
contact (``system_orbit``: then u holds the breakaway time first where there is forcing);
along a parameter mu given by path ("forcing[0].frequency", "contacts[1].belt", ...) the
branch is the curve F(u, mu) = P^k(u; mu) - u = 0 in (u, mu), u = (q, v), traced by
pseudo-arclength
(so it turns at folds): from a converged point a with unit tangent t_a (the null vector
of [DP - I, F_mu]), the predictor a + ds t_a and Newton on (F = 0, t_a . (y - a) = ds),
with DP exact (flow Jacobians and saltation matrices) and F_mu by central differences at a
(the corrector converges on |F| <= 1e-12 whatever F_mu's rounding).

Special points between consecutive points, each located on the branch to 1e-10 in mu:
    fold             a real multiplier crosses +1: test  prod (m_i - 1)
    period-doubling  a real multiplier crosses -1: test  prod (m_i + 1)
    neimark-sacker   a complex pair crosses |m| = 1: test  prod_{i<j} (m_i m_j - 1) (the
                     bialternate product; a real reciprocal pair, a neutral saddle, is not
                     reported)
located by regula falsi on the step length (each trial a corrected point); and, per
contact, a change of its segment sequence (``SystemOrbit.segments``): a stick that appears
or vanishes ("grazing-slip": a slip's relative velocity extremum touches the belt, or a
stick shrinks to zero length), a stick replaced by a reversal ("stick-reversal"), any
other change ("grazing-stick"), located by bisection on the step length.  Across such a
point the multipliers jump, so the multiplier tests are not asked on that step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize_scalar

from ..._version import __version__
from ...core.blas import one_blas_thread
from ...core.simulate_system import simulate_system
from ..paths import dimension
from ..system_parameters import describe_system, system_value, system_with
from .engine import Budget, Detector, Outcome, Settings, Tracer
from .fixed_point import FixedPoint
from .kinds import End, Ending, Kind
from .problem import bound_ending, check_bounds, step_settings
from .result import SpecialPoint, end_point, make_branch
from .search import bisect, regula_falsi
from .system_orbit import (TOL, SystemOrbit, _orbit, _section_mapping, _section_orbit,
                           _strobe, check_forcing, cycle, find_section_orbit,
                           find_system_orbit)

__all__ = ["continue_system"]

MAX_CORRECTOR = 12       # Newton iterations of one corrector ...
# ... and on the breakaway section at most this many while each halves the residual at
# least: that map is only one-sidedly smooth at the section itself (a start inside the
# static limit sticks first, one outside slips at once), so Newton's iterates on the other
# side converge linearly (factors 0.15-0.3 per iteration measured): cut off at 12, the
# steps shrank to 1e-4 and a one-mass branch in damping[0] crawled (2000 points, 290 s).
# (On the stroboscopic map slow convergence means a grazing ahead, where the branch ends.)
MAX_LINEAR = 40
MU_TOL = 1e-11           # final width of a located parameter bracket
S_TOL = 1e-11            # final width of a located step-length bracket (a crossing)
LOCATE = 80              # iterations of a location
FD_STEP = 1e-6           # relative step of the central difference F_mu
GROW, DS_MIN = 1.5, 1e-7
REANCHOR = 1e-4          # an event this close (in periods) to the section's time moves it


@dataclass
class Point:
    """A converged point of the branch: y = (u, mu), its orbit, the unit tangent and F_mu
    there (the corrector's, frozen)."""
    y: np.ndarray
    orbit: SystemOrbit
    tangent: np.ndarray | None = field(default=None, repr=False)
    f_mu: np.ndarray | None = field(default=None, repr=False)

    @property
    def mu(self) -> float:
        return float(self.y[-1])


class SystemBranch:
    """F(u, mu) = P^k(u; mu) - u of one orbit's family, as a problem of the engine
    (``engine.Problem``): residual, Jacobian, the corrector and the step."""

    def __init__(self, orb: SystemOrbit, parameter: str, bounds):
        self.base, self.parameter, self.bounds = orb.system, parameter, bounds
        self.t0, self.periods, self.sense = orb.t0, orb.periods, 1.0
        self.section, self.contact = orb.section, orb.contact
        # on the breakaway section of a forced system the time is an unknown too
        self.forced = any(h.frequency > 0 for h in orb.system.forcing)
        self.off = 1 if self.section == "breakaway" and self.forced else 0

    # -- the maths ---------------------------------------------------------------------
    def system(self, mu):
        return system_with(self.base, self.parameter, float(mu))

    def unknowns(self, orb: SystemOrbit) -> np.ndarray:
        """u of an orbit: (q, v), with its breakaway time first on a forced breakaway
        section."""
        return np.concatenate([[orb.t0]] * self.off + [orb.q, orb.v])

    def _period(self, s) -> float:
        return check_forcing(s) if self.forced else math.inf

    def evaluate(self, y):
        """(P^k(u) - u, DP^k, the map's run) at y = (u, mu), or None where it fails."""
        try:
            s = self.system(y[-1])             # its period: the frequency may be mu
            mapping = (_strobe(s, check_forcing(s), self.t0, self.periods)
                       if self.section == "strobe" else
                       _section_mapping(s, self.contact, self.periods, self.forced,
                                        self._period(s)))
            p, jac, extra, reason = mapping(y[:-1])
        except ValueError:
            return None
        return None if reason is not None else (p - y[:-1], jac, extra)

    def orbit(self, y, jac, extra, res) -> SystemOrbit:
        """The SystemOrbit at a converged y."""
        s = self.system(y[-1])
        got = FixedPoint(y[:-1].copy(), jac, extra, res, None, True)
        if self.section == "strobe":
            return _orbit(s, self.t0, self.periods, check_forcing(s), got)
        return _section_orbit(s, self.contact, self.periods, self.forced, self._period(s),
                              got)

    def solve_at(self, mu, u) -> SystemOrbit:
        """The orbit at mu by Newton from the unknowns u (ValueError where none)."""
        n, o = self.base.n, self.off
        q, v = u[o:o + n], u[o + n:o + 2 * n]
        if self.section == "strobe":
            return find_system_orbit(self.system(mu), q, v, self.t0, self.periods)
        return find_section_orbit(self.system(mu), q, v, float(u[0]) if o else 0.0,
                                  self.periods, self.contact)

    def residual(self, y):
        got = self.evaluate(y)
        return None if got is None else got[0]

    def jacobian(self, y):
        """[DP - I, F_mu] (2n x 2n+1)."""
        got, f_mu = self.evaluate(y), self.f_mu(y)
        if got is None or f_mu is None:
            return None
        return np.column_stack([got[1] - np.eye(len(got[0])), f_mu])

    def f_mu(self, y):
        """dF/dmu by the central difference; where one side leaves the parameter's range
        (the System is refused there: a damping within h of its bound 0), the one-sided
        difference on the other (F_mu steers the corrector and the tangent only: the
        corrector converges on |F| <= TOL whatever its error)."""
        h = FD_STEP * max(1.0, abs(y[-1]))
        up, down = (self.residual(np.append(y[:-1], y[-1] + d)) for d in (h, -h))
        if up is not None and down is not None:
            return (up - down) / (2 * h)
        mid = self.residual(y) if (up is None) != (down is None) else None
        if mid is None:
            return None
        return (up - mid) / h if up is not None else (mid - down) / h

    def valid(self, y) -> bool:
        return self.residual(y) is not None

    def tangent(self, p: Point, previous=None, jac=None) -> bool:
        """The unit null vector of [DP - I, F_mu] at p, oriented as ``previous`` (or with
        the sense in mu at the start); False where it cannot be taken.  jac: DP at p, when
        known; F_mu is kept on p for its corrector."""
        if jac is None:
            got = self.evaluate(p.y)
            jac = None if got is None else got[1]
        p.f_mu = self.f_mu(p.y)
        if jac is None or p.f_mu is None:
            return False
        t = np.linalg.svd(np.column_stack([jac - np.eye(len(jac)), p.f_mu]))[2][-1]
        ref = previous if previous is not None else np.eye(len(t))[-1] * self.sense
        p.tangent = t if t @ ref >= 0 else -t
        return True

    def correct(self, a: Point, ds: float, with_tangent: bool = True) -> Point | None:
        """Newton on (F(y) = 0, t . (y - a.y) = ds) from a.y + ds t (t: a's tangent),
        F_mu frozen at a; the point (with its tangent unless with_tangent is False: a
        trial of a location), or None."""
        t, f_mu = a.tangent, a.f_mu
        y = a.y + ds * t
        last = math.inf
        for k in range(MAX_LINEAR if self.section == "breakaway" else MAX_CORRECTOR):
            got = self.evaluate(y)
            if got is None:
                return None
            f, jac, tr = got
            res = float(np.abs(f).max())
            if res <= TOL:
                p = Point(y.copy(), self.orbit(y, jac, tr, res))
                return p if not with_tangent or self.tangent(p, t, jac) else None
            if k >= MAX_CORRECTOR and not res <= 0.5 * last:
                return None                     # (not converging, even linearly)
            last = res
            A = np.vstack([np.column_stack([jac - np.eye(len(f)), f_mu]), t])
            try:
                y = y + np.linalg.solve(A, -np.append(f, t @ (y - a.y) - ds))
            except np.linalg.LinAlgError:
                return None
        return None

    # -- the engine's step -------------------------------------------------------------
    def step(self, a: Point, ds: float, points: list) -> Outcome | None:
        b = self.correct(a, ds)
        lo, hi = self.bounds
        if b is None:
            # a corrector that failed on a step past a bound (e.g. the edge of the
            # parameter's range, where the System is refused): the point on the bound
            pred = Point(a.y + ds * a.tangent, a.orbit)
            if lo <= pred.mu <= hi:
                return None
            got = self._on_bound(a, pred, hi if pred.mu > hi else lo)
            return got if got.point is not None else None
        if lo <= b.mu <= hi:
            return Outcome(point=b)
        return self._on_bound(a, b, hi if b.mu > hi else lo)

    def _on_bound(self, a: Point, b: Point, bound: float) -> Outcome:
        """The last point, on the bound: Newton at mu = bound from the state interpolated
        between a and b (the step passed it)."""
        w = (bound - a.mu) / (b.mu - a.mu)
        try:
            orb = self.solve_at(bound, a.y[:-1] + w * (b.y[:-1] - a.y[:-1]))
        except ValueError:
            return Outcome(ending=bound_ending(self.parameter, bound, a.mu))
        c = Point(np.append(self.unknowns(orb), bound), orb)
        if not self.tangent(c, a.tangent):
            return Outcome(ending=bound_ending(self.parameter, bound, a.mu))
        return Outcome(point=c, ending=bound_ending(self.parameter, bound, bound))

    def stuck(self, a, ds, points) -> Outcome:
        """A step of ds_min failed.  Where an event of the orbit lies at the section's
        time (the map is not smooth there, the orbit is), the section is moved into the
        middle of the orbit's longest event-free stretch and the trace goes on from the
        same orbit cut there (a point not counted, no detection across it); else the
        branch ends, at the grazing its functions extrapolate to (``_grazing_end``)."""
        moved = self._reanchor(a)
        if moved is not None:
            return Outcome(point=moved, detect=False, counted=False)
        return _grazing_end(self, a, points)

    def _reanchor(self, a: Point, force: bool = False) -> Point | None:
        """a's orbit cut at a better section time (``anchor_time``), where the present
        one has an event at it or a contact stuck (the map is not smooth there: a stuck
        start slips at once under a perturbation of its velocity or its belt); None where
        it is fine already (unless force) or the orbit cannot be cut again."""
        tr = self._run(a) if self.section == "strobe" else None
        if tr is None:                  # (a breakaway section sits at an event: smooth)
            return None
        t_new, bad = anchor_time(a.orbit, tr)
        if not (bad or force) or t_new == a.orbit.t0:
            return None
        state = tr(t_new)
        old_t0, self.t0 = self.t0, t_new
        p = self.correct_at(Point(np.concatenate([state[0], state[1], [a.mu]]), a.orbit))
        if p is None or not self.tangent(p, np.eye(len(a.y))[-1] * np.sign(
                a.tangent[-1] if a.tangent is not None else self.sense)):
            self.t0 = old_t0
            return None
        return p

    def _run(self, a: Point):
        got = self.evaluate(a.y)
        return None if got is None else got[2]

    def correct_at(self, p: Point) -> Point | None:
        """p's orbit at the (new) section time: Newton at p's mu from its state."""
        try:
            orb = self.solve_at(p.mu, p.y[:-1])
        except ValueError:
            return None
        return Point(np.append(self.unknowns(orb), p.mu), orb)

    def may_grow(self, a, b) -> bool:
        return True


def anchor_time(orb: SystemOrbit, tr) -> tuple[float, bool]:
    """(the best section time of the orbit, whether its own is bad).  Its cycle from t0
    is cut at its events; the best time is the middle of the longest stretch on which no
    contact is stuck (of the longest stretch, if every one has a stick).  The own time is
    bad where a contact is stuck at it or an event lies within REANCHOR periods."""
    period = orb.period_time
    ev = tr.events.time[(tr.events.time > orb.t0) & (tr.events.time < orb.t0 + period)]
    cuts = np.concatenate([[orb.t0], ev, [orb.t0 + period]])
    recs = tr._segments.rec
    starts = np.array([r[0] for r in recs])
    mids = 0.5 * (cuts[:-1] + cuts[1:])
    stuck = [bool(recs[max(int(np.searchsorted(starts, m, side="right")) - 1, 0)][1])
             for m in mids]
    gaps = np.diff(cuts)
    free = np.where(np.array(stuck), -np.inf, gaps)
    k = int(np.argmax(free)) if np.isfinite(free).any() else int(np.argmax(gaps))
    near = len(ev) and min(ev[0] - orb.t0, orb.t0 + period - ev[-1]) < REANCHOR * period
    return float(mids[k]), bool(stuck[0] or stuck[-1] or near)


def _grazing_end(branch, a: Point, points) -> Outcome:
    """The end of a branch whose corrector fails away from the section time: where a
    grazing function of the orbit (``grazings``) heads to zero, the end is placed at its
    zero, extrapolated linearly in mu from the last two points (``_same_cut``), then
    refined by the secant on orbits solved at fixed mu towards it (``_refine_zero``), and
    reported as that grazing."""
    ending = Ending(End.NEWTON_FAILED, f"the corrector failed at {branch.parameter} = "
                                       f"{a.mu:.12g}")
    pts = _same_cut(branch, a, points)
    if len(pts) < 2:
        return Outcome(ending=ending)
    zs = [grazings(branch.system(p.mu), p.orbit) for p in pts]
    za, zb = zs[-1], zs[-2]
    best = None
    for key in za.keys() & zb.keys():
        mu_g = _zero(pts[-2].mu, zb[key], a.mu, za[key])
        if mu_g is not None and (best is None or abs(mu_g - a.mu) < abs(best[1] - a.mu)):
            best = (key, mu_g)
    if best is None or abs(best[1] - a.mu) > 10 * abs(a.mu - pts[-2].mu):
        return Outcome(ending=ending)
    # the error: how far the zero moves when the extrapolation uses the points before
    older = (_zero(pts[-3].mu, zs[0].get(best[0], math.nan), pts[-2].mu,
                   zb[best[0]]) if len(zs) == 3 else None)
    err = abs(best[1] - older) if older is not None else abs(best[1] - a.mu)
    mu_g, err, orb = _refine_zero(branch, a, best[0], (pts[-2].mu, zb[best[0]]),
                                  (a.mu, za[best[0]]), best[1], err)
    kind, c, what = best[0]
    sp = SpecialPoint(kind, branch.parameter, mu_g, orb, error=err,
                      detail=f"contact {c}: {what} reaches zero; the branch ends there")
    return Outcome(ending=Ending(End.DISCONTINUITY, f"the orbit meets a grazing at "
                                 f"contact {c} ({what}) at {branch.parameter} = "
                                 f"{mu_g:.12g}", value=mu_g, error=sp.error), special=[sp])


def _same_cut(branch, a: Point, points) -> list:
    """Up to three orbits at distinct mu, a last, all cut at a's section time: the
    grazing functions are named by their events' order from that time, so orbits cut
    elsewhere (before a re-anchoring, ``_reanchor``) do not compare.  Where a was just
    re-anchored, two orbits solved at fixed mu on the way back to the point before
    (``solve_at`` from a, with a's segments) stand in for them."""
    pts = [p for p in points[-4:] if p is not a and p.mu != a.mu
           and p.orbit.t0 == a.orbit.t0][-2:]
    if not pts:
        prev = next((p for p in reversed(points) if p.mu != a.mu), None)
        for f in ((1.0, 0.5) if prev is not None else ()):
            mu = a.mu + f * (prev.mu - a.mu)
            try:
                orb = branch.solve_at(mu, a.y[:-1])
            except ValueError:
                continue
            if cycle(orb) == cycle(a.orbit):
                pts.append(Point(np.append(branch.unknowns(orb), mu), orb))
    return pts + [a]


def _refine_zero(branch, a: Point, key, prev, last, mu_g, err):
    """(mu, error, orbit) of the zero of the grazing function ``key`` (smooth along the
    branch on its own side), by the secant in mu: each iterate is an orbit solved by
    Newton at fixed mu from the nearest one (``solve_at``), kept only while it has a's
    segments (past the zero the orbit is another one); an iterate past the zero is
    halved back towards the last kept mu.  The error is the last move of the zero's
    estimate (the secant converges superlinearly); the start's (mu_g, err) where no
    iterate can be kept."""
    orb, y = a.orbit, a.y[:-1]
    want = cycle(a.orbit)
    for _ in range(LOCATE):
        mu_t = mu_g
        for _ in range(40):              # back towards the last kept mu until one holds
            got = _graze_at(branch, mu_t, y, key, want)
            if got is not None:
                break
            mu_t = last[0] + 0.5 * (mu_t - last[0])
        else:
            break
        prev, last = last, (mu_t, got[0])
        orb, y = got[1], branch.unknowns(got[1])
        new = _zero(*prev, *last)
        if new is None:
            break
        mu_g, err = new, abs(new - mu_g)
        if err <= 0.1 * MU_TOL or abs(last[1]) <= 1e-15:
            break
    return mu_g, err, orb


def _graze_at(branch, mu, u, key, want):
    """(the grazing function ``key``, the orbit) at fixed mu from the unknowns u, or None
    where Newton fails or the orbit's segments are not ``want``."""
    try:
        orb = branch.solve_at(mu, u)
    except ValueError:
        return None
    if cycle(orb) != want:
        return None
    z = grazings(branch.system(mu), orb).get(key)
    return None if z is None or not math.isfinite(z) else (z, orb)


def _zero(mu0, z0, mu1, z1):
    """The zero of the line through (mu0, z0), (mu1, z1), or None (flat, or not finite)."""
    if not (math.isfinite(z0) and math.isfinite(z1)) or z0 == z1 or mu0 == mu1:
        return None
    return mu1 - z1 * (mu1 - mu0) / (z1 - z0)


def grazings(system, orb: SystemOrbit) -> dict:
    """The grazing functions of the orbit, per contact, that vanish where its segments
    change: {(kind, contact, what): value}.
    * at a reversal of contact c: static_c - |phi_c|, the margin of the force that would
      keep it stuck there (zero: the reversal becomes a stick, "stick-reversal");
    * inside a stick of contact c: static_c - max |phi_c| (zero: the needed force touches
      the limit inside the stick, which splits, "grazing-stick");
    * inside a slip: the least sigma_c w_c at an interior minimum (zero: the slip's speed
      touches the belt, a stick is born, "grazing-slip": sticking onset)."""
    from ...core._modes import ModeCache
    tr = simulate_system(system, orb.t0 + orb.period_time, orb.q, orb.v, orb.t0)
    modes, n, out = ModeCache(system), system.n, {}
    ev, recs = tr.events, tr._segments.rec
    for i in range(len(ev)):
        c = int(ev.contact[i])
        if ev.kind[i] == "reversal":
            rec = next(r for r in recs[::-1] if r[0] <= ev.time[i])
            full = tuple(sorted(set(rec[1]) | {c}))
            sigma = np.array(rec[4], float)
            sigma[c] = 0.0                      # c held, the others slip on as they do
            seg = modes(full).segment(system, ev.time[i], ev.q[i], ev.v[i], sigma)
            phi = seg.outputs(0.0)[3 * n + full.index(c), 0]
            out[(Kind.STICK_REVERSAL, c, f"the stick margin at reversal {i}")] = \
                float(system.static[c] - abs(phi))
    ends = [r[0] for r in recs[1:]] + [float(tr.final[0])]
    for c in range(len(system.contacts)):
        k = 0
        for j, (r, end) in enumerate(zip(recs, ends)):
            if end <= r[0]:
                continue
            seg = tr._segments[j]
            if c in r[1]:                 # a stick: its force's largest |phi| inside
                row = 3 * n + r[1].index(c)
                out[(Kind.GRAZING_STICK, c, f"the stick margin inside stick {k}")] = \
                    float(system.static[c]) - _interior_max(
                        lambda u: np.abs(seg.outputs(u)[row]), end - r[0])
            else:                         # a slip: its relative speed's least value inside
                d, sig, b = system.D[c], r[4][c], system.belts[c]
                out[(Kind.GRAZING_SLIP, c, f"the slip speed inside segment {k}")] = \
                    -_interior_max(lambda u: -sig * (d @ seg.outputs(u)[n:2 * n] - b),
                                   end - r[0])
            k += 1
    return out


def _interior_max(f, length: float, samples: int = 64) -> float:
    """The largest interior local maximum of f on [0, length] (at an end the function is
    at its switching value, not a grazing): each local maximum of ``samples`` points
    refined by a bounded search between its neighbours; -inf where there is none."""
    u = np.linspace(0.0, length, samples)
    vals = f(u)
    best = -math.inf
    for k in range(1, samples - 1):
        if vals[k] >= vals[k - 1] and vals[k] >= vals[k + 1]:
            got = minimize_scalar(lambda x: -float(f(np.array([x]))[0]),
                                  bounds=(u[k - 1], u[k + 1]), method="bounded",
                                  options={"xatol": 1e-12 * max(1.0, length)})
            best = max(best, float(-got.fun), float(vals[k]))
    return best


# -- detectors --------------------------------------------------------------------------
def _bialternate(m) -> float:
    """prod_{i<j} (m_i m_j - 1), real for a real matrix's eigenvalues."""
    m = np.asarray(m)
    i, j = np.triu_indices(len(m), 1)
    return float(np.prod(m[i] * m[j] - 1.0).real)


TESTS = {Kind.FOLD: lambda m: float(np.prod(m - 1.0).real),
         Kind.PERIOD_DOUBLING: lambda m: float(np.prod(m + 1.0).real),
         Kind.NEIMARK_SACKER: _bialternate}


class Segments(Detector):
    """A change of the segments of a contact between a and b, located by bisection on the
    step length to MU_TOL in mu.  Exclusive: the multipliers jump across it."""
    exclusive = True

    def between(self, branch, a, b) -> list:
        if cycle(a.orbit) == cycle(b.orbit):
            return []
        ds = float(a.tangent @ (b.y - a.y))

        def probe(x, lo, good):
            p = branch.correct(a, x, with_tangent=False)
            return (p is not None and cycle(p.orbit) == cycle(a.orbit)), p
        lo, hi, good, bad = bisect(probe, 0.0, ds, a, MU_TOL, LOCATE,
                                   scale=max(abs(a.tangent[-1]), 1e-3))
        bad = bad if bad is not None else b
        err = abs(bad.mu - good.mu)
        out = []
        for c, (sa, sb) in enumerate(zip(cycle(good.orbit), cycle(bad.orbit))):
            if sa != sb:
                out.append((0.0, SpecialPoint(
                    _grazing_kind(sa, sb), branch.parameter, good.mu, good.orbit, error=err,
                    detail=f"contact {c}: '{' '.join(sa)}' -> '{' '.join(sb)}'")))
        return out


def _grazing_kind(sa, sb) -> Kind:
    """What a change of one contact's segments is (see the module's doc)."""
    if sa.count("stick") != sb.count("stick"):
        if sa.count("reversal") != sb.count("reversal"):
            return Kind.STICK_REVERSAL
        return Kind.GRAZING_SLIP
    return Kind.GRAZING_STICK


class Multipliers(Detector):
    """A sign change of a test function (TESTS) between a and b, located by regula falsi
    on the step length (each trial a corrected point) until its bracket is S_TOL."""

    def between(self, branch, a, b) -> list:
        out = []
        ds = float(a.tangent @ (b.y - a.y))
        for kind, test in TESTS.items():
            fa, fb = test(a.orbit.multipliers), test(b.orbit.multipliers)
            if not fa * fb < 0:
                continue
            found = {}

            def f(x, test=test):
                p = branch.correct(a, x, with_tangent=False)
                if p is None:
                    return None
                found[x] = p
                return test(p.orbit.multipliers)

            def stop(x0, x1, f0, f1, last):
                # on the step length, not mu: at a fold mu stands still while m moves
                return abs(x1 - x0) <= S_TOL
            x0, x1, f0, f1, failed = regula_falsi(f, 0.0, ds, fa, fb, stop, LOCATE)
            if failed:
                continue
            p0, p1 = found.get(x0, a), found.get(x1, b)
            p = p0 if abs(f0) <= abs(f1) else p1
            sp = _crossing(kind, branch.parameter, p, abs(p1.mu - p0.mu))
            if sp is not None:
                out.append((x0 / ds if ds else 0.0, sp))
        return out


def _crossing(kind, parameter, p, err):
    """The SpecialPoint of a located crossing, named by its multiplier(s); None for a
    bialternate zero that is not a complex pair on the unit circle."""
    m = p.orbit.multipliers
    if kind == Kind.NEIMARK_SACKER:
        pair = m[np.abs(m.imag) > 1e-8]
        if not pair.size or abs(abs(pair[0]) - 1) > 1e-6:
            return None
        lead = pair[0]
    else:
        lead = m[np.argmin(np.abs(m - kind.multiplier))]
    return SpecialPoint(kind, parameter, p.mu, p.orbit, error=err,
                        detail=f"multiplier {complex(lead):.6g}")


DETECTORS = (Segments(), Multipliers())


# -- the public entry -------------------------------------------------------------------
@one_blas_thread
def continue_system(orb: SystemOrbit, parameter: str, bounds, ds=None, ds_max=None,
                    max_points: int = 2000, max_steps=None):
    """The branch of the System orbit ``orb`` (either section) along ``parameter``
    (a path) within bounds, both ways, by pseudo-arclength in (q, v, mu); see the
    module's doc.  ds : first arclength step (default (hi - lo) / 100), at most ds_max
    (default (hi - lo) / 10).  Returns a Branch along ``point`` (ordered along the
    branch) with the parameter, q and v (point, dof), the multipliers, stable, segments,
    residual and s; ``branch.special`` the special points and the two ends."""
    if isinstance(parameter, (tuple, list)):
        raise ValueError(f"parameter: a System's orbit is continued in one parameter (a path "
                         f"string); curves in two parameters are not available for a System "
                         f"yet; got {parameter!r}")
    mu0 = system_value(orb.system, parameter)
    lo, hi = check_bounds(bounds, mu0, parameter)
    for b in (lo, hi):
        system_with(orb.system, parameter, b)         # a ValueError names the parameter
    span = hi - lo
    ds, ds_max, max_points, max_steps = step_settings(span, ds, ds_max, max_points,
                                                      max_steps, per=10)
    branch = SystemBranch(orb, parameter, (lo, hi))
    start = Point(np.append(branch.unknowns(orb), mu0), orb)
    tracer = Tracer(Settings(ds=ds, ds_max=ds_max, ds_min=DS_MIN, grow=GROW),
                    Budget(max_points - 1, max_steps), DETECTORS)
    halves, special = [], []
    if not branch.tangent(start):
        raise ValueError("orb: the orbit's map cannot be evaluated at its own parameter "
                         "value")
    start = branch._reanchor(start) or start          # a smooth section time first
    t_start = branch.t0
    for sense in (-1.0, 1.0):
        branch.sense, branch.t0 = sense, t_start
        first = Point(start.y.copy(), start.orbit)
        if not branch.tangent(first):
            raise ValueError("orb: the orbit's map cannot be evaluated at its own parameter "
                             "value")
        trace, found, ending = tracer.trace(branch, first, share=0.5 if sense < 0 else 1.0)
        special += found if sense > 0 else found[::-1]
        special.insert(0 if sense < 0 else len(special),
                       end_point(parameter, trace[-1].mu, trace[-1].orbit, ending))
        halves.append(trace)
    down, up = halves
    pts = down[::-1] + up[1:]
    return _branch(start.orbit, parameter, (lo, hi), pts, len(down) - 1, special)


def _branch(orb, parameter, bounds, pts, start, special):
    n = orb.system.n
    ys = np.array([p.y for p in pts])
    o = 1 if ys.shape[1] == 2 * n + 2 else 0           # a breakaway time first
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(ys, axis=0), axis=1))])
    s -= s[start]                                  # 0 at the start, negative below it
    mult = np.array([p.orbit.multipliers for p in pts])
    data = {dimension(parameter): ("point", ys[:, -1]),
            "q": (("point", "dof"), ys[:, o:o + n]),
            "v": (("point", "dof"), ys[:, o + n:o + 2 * n]),
            "s": ("point", s),
            "multiplier_abs": ("point", np.abs(mult).max(axis=1)),
            "multiplier_re": (("point", "floquet"), mult.real),
            "multiplier_im": (("point", "floquet"), mult.imag),
            "stable": ("point", np.array([p.orbit.stable for p in pts])),
            "segments": ("point", np.array(["; ".join(" ".join(x) for x in p.orbit.segments)
                                            for p in pts], dtype=str)),
            "residual": ("point", np.array([p.orbit.residual for p in pts])),
            "t0": ("point", np.array([p.orbit.t0 for p in pts]))}
    attrs = {"parameter": parameter, "bounds": list(bounds),
             "map": "stroboscopic" if orb.section == "strobe" else
                    f"breakaways of contact {orb.contact}",
             "periods": orb.periods, "t0": orb.t0, "n": n,
             "system": describe_system(orb.system), "stickslip_version": __version__}
    return make_branch(data, {}, attrs, special)
