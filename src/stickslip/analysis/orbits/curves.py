"""Two-parameter curves of folds, period doublings and grazings (codimension one in a plane).

Unknowns u = (phi, mu1, mu2); equations

    R(phi; mu1, mu2) = wrap(H^p(phi) - phi) = 0,     m(phi; mu1, mu2) - c = 0,

c = +1 on a fold curve, -1 on a period-doubling curve.  Pseudo-arclength as for a branch:
tangent t = the null vector of the 2 x 3 Jacobian (cross product of its rows), predictor
u + ds t, Newton corrector on (R, m - c, t.(u - u_pred)).  R_phi = m - 1 is analytic; the
other five entries are central differences (step FD_STEP max(1, |.|)), good to ~1e-9,
enough for Newton to converge linearly to |R| <= 1e-12, |m - c| <= M_CURVE.

A grazing curve ("grazing-stick", "grazing-slip", "stick-reversal") replaces m - c by the
grazing function z of its kind on the orbit (``special.grazing_functions``: x_fs - the
interior maximum of |G| over a stick, the interior minimum of |x' - x_v| over a slip, ...),
and the curve is R = 0, z = 0.  H^p is smooth only on the side of the curve where the orbit
keeps its signature (z > 0 there; across it a segment appears or H jumps), so there the
differences are one-sided where the central one would cross, and each Newton step is
halved until the point keeps the signature, z stays finite and |(R, z, arclength)|
decreases; Newton aims at z = Z_AIM, just on the valid side (at z = 0 rounding decides
the side).  Converged points have |R| <= 1e-12, |z - Z_AIM| <= Z_CURVE.

Where a fold or period-doubling curve ends.  Its system is smooth only while the orbit
keeps its signature; where the corrector fails at every step down to ds_min the curve
typically meets a grazing (a codimension-two point: R = 0, m = c, z = 0).  ``_end`` brackets
the switch by bisection in arclength from the last point, each trial corrected onto the
curve at fixed arclength by chord Newton (the last point's Jacobian, one-sided on the side
of its signature), to a width END_WIDTH; the grazing function closest to 0 there names it
(|z| <= END_Z).  The end point is added to
the curve, its "end" entry names the grazing, and the grazing is added to ``special`` as a
SpecialPoint of its kind.  Where no grazing function is near 0 the reason stays a Newton
failure, with the place located.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from ...core import _runner
from ...core.model import _real
from ..parameters import oscillators_along
from .engine import Budget, Outcome, Settings, Tracer
from .find import TOL, newton, orbit_of
from .kinds import CROSSINGS, End, Ending, Kind
from .problem import (
    CONTINUOUS,
    FD_STEP,
    bound_ending,
    check_bounds,
    check_continuable,
    check_plane,
    first_step,
    value_of,
)
from .residual import iterate, wrap
from .result import SpecialPoint, branch_attrs, end_point, make_branch
from .search import bisect
from .special import GRAZINGS, grazing_functions

__all__ = ["continue_curve"]

M_CURVE = 1e-11           # |m - c| on the curve
DS_MIN = 1e-8             # a curve ends where Newton fails at every step down to this
MAX_NEWTON = 20
#: grazings whose curve is continued on R = 0, z = 0 (a tangent breakaway has no smooth R
#: at the curve: its z is not a root of R's family, see ``tangent``)
GRAZING_CURVES = tuple(k for k in GRAZINGS if k != Kind.TANGENT_BREAKAWAY)
Z_CURVE = 1e-11           # |z - Z_AIM| on a grazing curve
Z_AIM = 1e-13             # the z a grazing curve's Newton aims at (> 0: the valid side)
MAX_HALVINGS = 40         # step halvings of one Newton step on a grazing curve
STEP_FRACTIONS = (1.0, 1 - 1e-3, 0.99, 0.9)
JUMP = 1e-3               # a change of R this large over a difference step: H^p jumped
VALID_TRIES = 16          # offsets 1e-10 4^k (in z) of a predictor across a grazing curve
# where a fold or period-doubling curve ends (``_end``)
END_PROBES = 1e-4         # trials at ds, 2 ds, 4 ds, ... beyond the last point, up to this
END_WIDTH = 1e-10         # the end is bracketed to this width in arclength
MAX_END_BISECT = 200      # bisections of that bracket (~20 from END_PROBES)
END_REACH = 10.0          # a trial converging farther than this times its step: not good
END_Z = 1e-8              # a grazing function this close to 0 at the end names it
MAX_CHORD = 30            # chord-Newton iterations of one trial
BEYOND = 1e-6             # arclength past the end at which the orbit there is described
BEYOND_PHI = 1e-3         # rad: an orbit there this close to the end's phase is its own


class _Curve:
    def __init__(self, point: SpecialPoint, parameters, bounds):
        orb = point.orbit
        self.base, self.p, self.d = orb.osc, orb.period, int(orb.direction[0])
        self.kind = point.kind
        self.grazing = point.kind in GRAZING_CURVES
        self.c = 0.0 if self.grazing else point.kind.multiplier
        self.tol = Z_CURVE if self.grazing else M_CURVE
        self.signature = orb.signature
        self.names = parameters
        self.bounds = bounds
        self.checked = all(n in CONTINUOUS for n in parameters) and all(
            self._valid(corner) for corner in itertools.product(*bounds))

    def osc(self, mu):
        if self.checked and all(lo <= v <= hi for v, (lo, hi) in zip(mu, self.bounds)):
            # inside the box, whose corners were validated (as Problem.oscillator does):
            # building a validated Oscillator costs more than the H^p it is used for
            return self.base._prechecked(**{n: float(v) for n, v in zip(self.names, mu)})
        o = self.base
        for name, v in zip(self.names, mu):
            o = oscillators_along(o, name, [float(v)])[1][0]
        return o

    def _valid(self, mu) -> bool:
        try:
            self.base.replace(**{n: float(v) for n, v in zip(self.names, mu)})
        except ValueError:
            return False
        return True

    def f(self, u):
        """(R, m - c) (or (R, z) on a grazing curve) at u, or None where no orbit can
        close (or, on a grazing curve, where the orbit's signature is not the point's or
        z is not finite: the far side of the curve)."""
        try:
            osc = self.osc(u[1:])
            w = iterate(osc, u[0], self.d, self.p)
        except ValueError:
            return None
        if not w.closes:
            return None
        if not self.grazing:
            return np.array([w.residual, w.multiplier - self.c]), w
        if w.signature() != self.signature:
            return None
        z = grazing_functions(osc, w, only=self.kind)[self.kind]
        # aimed just inside the valid side: z = 0 itself is where rounding decides the side
        return (np.array([w.residual, z - Z_AIM]), w) if math.isfinite(z) else None

    def jacobian(self, u, f0, valid=None):
        """J of (R, m - c) (or (R, z)) at u: R_phi = m - 1 analytic, the rest central
        differences.  valid(g): which difference points count; where it rejects one side
        (it keeps another signature, H^p jumped), that column is one-sided from the other.
        None where a column has no side (valid None: where either side is missing).  On a
        grazing curve, valid defaults to 'H^p did not jump' (R changes by < JUMP)."""
        if valid is None and self.grazing:
            def valid(g):
                return abs(g[0][0] - f0[0][0]) <= JUMP
        J = np.empty((2, 3))
        J[0, 0] = f0[1].multiplier - 1.0 if self.grazing else f0[0][1] + self.c - 1.0
        for j in range(3):
            h = FD_STEP * max(1.0, abs(u[j]))
            e = np.zeros(3)
            e[j] = h
            a, b = self.f(u + e), self.f(u - e)
            if valid is not None:
                a, b = (g if g is not None and valid(g) else None for g in (a, b))
            if a is None and b is None or (valid is None and (a is None or b is None)):
                return None
            if a is None or b is None:
                # next to the curve's end: one-sided, from the side that keeps the orbit
                col = (a[0] - f0[0]) / h if b is None else (f0[0] - b[0]) / h
            else:
                col = (a[0] - b[0]) / (2 * h)
            J[1, j] = col[1]
            if j > 0:
                J[0, j] = col[0]
        return J


def continue_curve(point: SpecialPoint, parameters, bounds, ds=None, ds_max=None,
                   max_points: int = 500, ds_min: float = DS_MIN):
    """Continue the fold, period-doubling or grazing `point` (of a branch; grazing kinds:
    GRAZING_CURVES) in two parameters.

    parameters : (name1, name2), the first being the branch's parameter;
    bounds : ((lo1, hi1), (lo2, hi2)) holding the point.  Both ways from the point, until a
    bound, a Newton failure at every step down to ds_min (reason given) or max_points.
    Returns a Branch along ``s``
    with both parameters, phi, x (eq. 19) and the multiplier; ``special`` holds the two
    ends (kind "end", the lower then the upper one in s; value: name1 there, error: its
    bound, detail: the reason) and then, for a fold or period-doubling curve, the grazing
    at each end where it meets one (kind: the grazing kind, value: name1, detail: name2
    and what happens beyond; module docstring).
    """
    if not isinstance(point, SpecialPoint) or point.kind not in (*CROSSINGS, *GRAZING_CURVES):
        raise ValueError(f"a two-parameter curve starts at a SpecialPoint of kind "
                         f"{', '.join(map(repr, (*CROSSINGS, *GRAZING_CURVES)))}; got "
                         f"{getattr(point, 'kind', point)!r}")
    parameters = check_plane(parameters)
    if isinstance(bounds, str) or len(bounds) != 2:
        raise ValueError(f"bounds must be a pair of ranges ((lo1, hi1), (lo2, hi2)); got "
                         f"{bounds!r}")
    if point.parameter != parameters[0]:
        raise ValueError(f"parameters[0] must be the branch's parameter {point.parameter!r}; "
                         f"got {parameters[0]!r}")
    osc = point.orbit.osc
    names = tuple(check_continuable(osc, p) for p in parameters)
    box = [check_bounds(b, value_of(osc, n), n) for n, b in zip(names, bounds)]
    span = min(hi - lo for lo, hi in box)
    ds_max = span / 10 if ds_max is None else _real("ds_max", ds_max, 0.0, lo_open=True)
    ds = first_step(ds, ds_max, span, span / 100)
    max_points = _runner.check_count("max_points", max_points, lo=2, hi=10**6)
    ds_min = _real("ds_min", ds_min, 0.0, lo_open=True)
    curve = _Curve(point, names, box)
    u0 = np.array([point.orbit.phi[0], *(value_of(osc, n) for n in names)])
    start = _correct(curve, u0, None, u0)
    if start is None:
        raise ValueError(f"point: the {point.kind} does not converge in two parameters")
    halves, special, met = [], [], []
    for sense in (-1.0, 1.0):
        tracer = Tracer(Settings(ds=ds, ds_max=ds_max, ds_min=ds_min, grow=1.5, inclusive=True),
                        Budget(max_points // 2, 4 * (max_points // 2), steps_ending=Ending(
                            End.MAX_POINTS, "max_points reached")))
        pts, found, ending = tracer.trace(_CurveSteps(curve, start, sense, box), start[:2])
        halves.append(pts)
        special.append(end_point(f"{names[0]},{names[1]}", float(pts[-1][0][1]), None,
                                 ending))
        met += found
    special += met             # the codimension-two points where the curve ends
    pts = halves[0][::-1] + halves[1][1:]
    u = np.array([p[0] for p in pts])
    walks = [p[1] for p in pts]
    s = np.concatenate([-_arclength(halves[0])[::-1], _arclength(halves[1])[1:]])
    data = {names[0].replace("[", "_").replace("]", ""): ("s", u[:, 1]),
            names[1].replace("[", "_").replace("]", ""): ("s", u[:, 2]),
            "phi": ("s", np.mod(u[:, 0], 2 * math.pi)),
            "multiplier": ("s", np.array([w.multiplier for w in walks])),
            "residual": ("s", np.array([abs(w.residual) for w in walks]))}
    if curve.grazing:
        z = [grazing_functions(curve.osc(v[1:]), w, only=curve.kind)[curve.kind]
             for v, w in zip(u, walks)]
        data["z"] = ("s", np.array(z))
    attrs = branch_attrs(osc, f"{names[0]},{names[1]}", [list(b) for b in box],
                         period=curve.p, curve=str(point.kind))
    attrs["bounds"] = str(attrs["bounds"])
    return make_branch(data, {"s": s}, attrs, special)


def _on_edge(curve, u, u1, j, edge, J=None):
    """The curve point where parameter j equals edge, between u (inside) and u1: Newton on
    (R, m - c, mu_j - edge) from the linear interpolation.  On a grazing curve with J (the
    Jacobian at u) given, the interpolation is first moved to the side where the orbit
    keeps its signature (``_valid_side``: the chord of a curved grazing curve can leave
    it, and the corrector needs a start there)."""
    w = (edge - u[1 + j]) / (u1[1 + j] - u[1 + j])
    on = u + w * (u1 - u)             # on the edge: the corrector's target hyperplane
    guess = _valid_side(curve, on, J) if curve.grazing and J is not None else on
    if guess is None:
        return None
    e = np.zeros(3)
    e[1 + j] = 1.0
    got = _correct(curve, guess, e, on)
    return None if got is None else got[:2]


def _tangent(J, previous):
    t = np.cross(J[0], J[1])
    t /= np.linalg.norm(t)
    return t if previous is None or t @ previous >= 0 else -t


def _correct(curve, u, t, pred):
    """Newton on (R, m - c[, t.(u - pred)]) from u; (u, walk, J) or None."""
    for _ in range(MAX_NEWTON):
        f0 = curve.f(u)
        if f0 is None:
            return None
        F, w = f0
        if abs(F[0]) <= TOL and abs(F[1]) <= curve.tol:
            J = curve.jacobian(u, f0)
            return None if J is None else (u, w, J)
        J = curve.jacobian(u, f0)
        if J is None:
            return None
        if t is None:
            # the start: fix the second parameter (move phi and the first)
            du2 = np.linalg.lstsq(J[:, :2], -F, rcond=None)[0]
            du = np.array([du2[0], du2[1], 0.0])
        else:
            A = np.vstack([J, t])
            du = np.linalg.solve(A, np.concatenate([-F, [-(t @ (u - pred))]]))
        if not np.all(np.isfinite(du)) or np.linalg.norm(du) > 0.5:
            return None
        if not curve.grazing:
            u = u + du
            continue
        u = _damped(curve, u, du, F, t, pred)
        if u is None:
            return None
    return None


def _valid_side(curve, pred, J):
    """A start for the corrector at the predictor pred of a grazing curve: pred itself if
    the orbit there keeps its signature, else pred moved off the curve to the side where
    z > 0 (along v with J v = (0, 1), so R and the arclength condition stay as they are),
    by growing amounts; None if none works."""
    if curve.f(pred) is not None:
        return pred
    v = np.linalg.lstsq(J, np.array([0.0, 1.0]), rcond=None)[0]
    for k in range(VALID_TRIES):
        trial = pred + 1e-10 * 4.0 ** k * v
        if curve.f(trial) is not None:
            return trial
    return None


def _damped(curve, u, du, F, t, pred):
    """u + w du for the first fraction w of STEP_FRACTIONS, then halved, at which the point
    keeps its signature (curve.f not None) and the norm of (R, z[, t.(u - pred)])
    decreases; None if MAX_HALVINGS do not get there.  A full step aims at z = 0 and its
    quadratic error lands beyond the curve about half the time: slightly shorter steps
    stay on the valid side and still cut z by about 1 - w."""
    def merit(v, Fv):
        extra = [t @ (v - pred)] if t is not None else []
        return np.linalg.norm(np.concatenate([Fv, extra]))
    now = merit(u, F)
    fractions = [*STEP_FRACTIONS, *(0.5 ** k for k in range(1, MAX_HALVINGS))]
    for w in fractions:
        got = curve.f(u + w * du)
        if got is not None and merit(u + w * du, got[0]) < now:
            return u + w * du
    return None


class _CurveSteps:
    """A two-parameter curve as a problem of the engine: F = (R, m - c) or (R, z - Z_AIM)
    in u = (phi, mu1, mu2) (``_Curve.f``, ``_Curve.jacobian``), valid where the orbit
    closes (and, on a grazing curve, keeps its signature).  One step: the predictor along
    the tangent (null vector of J), moved to the valid side on a grazing curve, and the
    Newton corrector on (F, t.(u - pred)); the curve ends at the box and, where the
    corrector fails down to ds_min, where ``_end`` locates why.  Points are (u, walk);
    the tangent t and Jacobian J of the last one are kept here."""

    def __init__(self, curve, start, sense, box):
        self.curve, self.box = curve, box
        self.J = start[2]
        self.t = sense * _tangent(self.J, None)

    def residual(self, u):
        got = self.curve.f(u)
        return None if got is None else got[0]

    def jacobian(self, u):
        got = self.curve.f(u)
        return None if got is None else self.curve.jacobian(u, got)

    def valid(self, u) -> bool:
        return self.curve.f(u) is not None

    def step(self, a, ds, points):
        curve, t, J = self.curve, self.t, self.J
        u = a[0]
        pred = u + ds * t
        begin = _valid_side(curve, pred, J) if curve.grazing else pred
        got = None if begin is None else _correct(curve, begin, t, pred)
        if got is None:
            return None
        u1, w1, J1 = got
        box = self.box
        out = [j for j, (v, (lo, hi)) in enumerate(zip(u1[1:], box)) if not lo <= v <= hi]
        if out:
            j = out[0]
            edge = min(max(u1[1 + j], box[j][0]), box[j][1])
            last = _on_edge(curve, u, u1, j, edge, J)
            at = (last if last is not None else a)[0][1 + j]
            return Outcome(point=last, ending=bound_ending(curve.names[j], edge, float(at)))
        self.t, self.J = _tangent(J1, t), J1
        return Outcome(point=(u1, w1))

    def stuck(self, a, ds, points):
        reason = f"Newton failed (step {ds:.1e}): a cusp, a grazing or the range edge"
        if self.curve.grazing:
            return Outcome(ending=Ending(End.NEWTON_FAILED, reason))
        found = _end(self.curve, points, self.t, ds, self.box)
        if found is None:
            return Outcome(ending=Ending(End.NEWTON_FAILED, reason))
        last, reason, end = found
        if end is None:
            return Outcome(point=last, ending=Ending(End.NEWTON_FAILED, reason), detect=False)
        return Outcome(point=last, special=[end], detect=False,
                       ending=Ending(End.MEETS_GRAZING, reason, error=end.error))

    def may_grow(self, a, b) -> bool:
        return True


# -- where a fold or period-doubling curve ends ---------------------------------------------

def _end(curve, pts, t, ds, box):
    """Where and why the curve ends beyond its last point, the corrector having failed at
    every step down to ds.  Returns (the located end point or None, reason, the grazing
    met there as a SpecialPoint or None where it is not located: ``_unreached``), or None
    where the trials leave the box (the reason stays "Newton failed").

    Trial points on the hyperplanes t.(u - u_last) = s are corrected by chord Newton
    (``_chord``) with the Jacobian of the last point taken from the side that keeps its
    signature (``_end_jacobian``; the corrector's central differences span the switch
    once within FD_STEP of it).  A trial is good where it converges near its predictor with
    the last point's signature.  Trials at s = ds, 2 ds, 4 ds, ... <= END_PROBES find a bad
    one; bisection in s between the last good and the first bad one narrows the switch to
    END_WIDTH in arclength (so in each parameter).  Its kind: the grazing function closest
    to 0 on the last good orbit (|z| <= END_Z; a tangent breakaway is one of them)."""
    u0, w0 = pts[-1]
    sig = w0.signature()
    f0 = curve.f(u0)
    J = None if f0 is None else _end_jacobian(curve, u0, f0, sig)
    if J is None:
        return None
    # the trace's tangent came from central differences, which may span the switch
    t = _tangent(J, t)

    def good_at(s, base):
        """(good, (u, walk) or None, out of the box) of the trial at s, corrected from the
        good point base at s_base: good where it converges with the signature sig."""
        (ub, _), s_base = base
        got = _chord(curve, J, t, u0, s, ub + (s - s_base) * t,
                     END_REACH * (s - s_base) + 1e-9)
        inside = got is not None and all(lo <= v <= hi for v, (lo, hi) in zip(got[0][1:], box))
        return inside and got[1].signature() == sig, got, got is not None and not inside

    good, bad, s_bad = ((u0, w0), 0.0), None, None
    for k in range(1 + max(0, int(math.log2(END_PROBES / ds)))):
        s = ds * 2.0 ** k
        ok, got, out = good_at(s, good)
        if out:
            return None         # the curve leaves the box there: not an end of its own
        if not ok:
            bad, s_bad = got, s
            break
        good = (got, s)
    n1, n2 = curve.names
    if s_bad is None:
        return _unreached(curve, pts, t, ds, J, good[1])
    sg, s_bad, (ug, wg), bad = bisect(lambda s, s_good, got: good_at(s, (got, s_good))[:2],
                                      good[1], s_bad, good[0], END_WIDTH, MAX_END_BISECT,
                                      bad=bad)
    osc = curve.osc(ug[1:])
    z = {k: v for k, v in grazing_functions(osc, wg).items() if math.isfinite(v)}
    kind = min(z, key=lambda k: abs(z[k])) if z else None
    if kind is not None and abs(z[kind]) > END_Z:
        kind = None
    if kind is None:
        # no switching condition holds where the trials stop: not located
        return _unreached(curve, pts, t, ds, J, None)
    zk = z[kind]
    # error: the bracket, the shift the residuals left allow, and (where z is not yet 0
    # at the last good point) the distance to z = 0 extrapolated from the point before
    F = np.array([wg.residual, wg.multiplier - curve.c])
    error = (s_bad - sg) + float(np.linalg.norm(np.linalg.pinv(J) @ F))
    if len(pts) > 1:
        (up, wp) = pts[-2]
        zp = grazing_functions(curve.osc(up[1:]), wp, only=kind)[kind]
        slope = (zk - zp) / np.linalg.norm(ug - up)
        if math.isfinite(slope) and slope * zk < 0:
            error += abs(zk / slope)
    last = (ug, wg) if sg > 0 else None
    where = f"{n1} = {ug[1]:.10f}, {n2} = {ug[2]:.10f} (error {error:.0e})"
    what = _beyond(curve, ug, wg, t, bad)
    detail = f"z = {zk:.1e}"
    orbit = f"orbit '{' '.join(wg.signature())}'"
    reason = (f"the {curve.kind} curve meets a {kind} ({GRAZINGS[kind]}) at {where}: "
              f"{detail}, {orbit}; beyond, {what}")
    point = SpecialPoint(kind, f"{n1},{n2}", float(ug[1]), orbit_of(osc, wg), error=error,
                         detail=(f"where the {curve.kind} curve ends: {n2} = {ug[2]:.12g}; "
                                 f"{detail}, {orbit}; beyond, {what}"))
    return last, reason, point


def _unreached(curve, pts, t, ds, J, further):
    """The reason of an end whose switch could not be located: the corrector (and the
    chord trials) fail at the last point pts[-1] without any grazing function at 0 there.
    Named is the grazing function closest to 0 and, where it falls towards 0 from the
    point before, where it would reach 0 along the tangent t (linear extrapolation in
    arclength: an estimate, not a location); |grad m| (J's second row) says how steep
    H^p is.  further: the arclength beyond pts[-1] at which a chord trial still converged
    with the orbit's signature (None: none did).  Returns (None, reason, None)."""
    (u, w), (n1, n2) = pts[-1], curve.names
    head = f"Newton failed (step {ds:.1e}) at {n1} = {u[1]:.10f}, {n2} = {u[2]:.10f}"
    z = {k: v for k, v in grazing_functions(curve.osc(u[1:]), w).items()
         if math.isfinite(v)}
    steep = float(np.linalg.norm(J[1]))
    goes = (f"; the orbit goes on at least {further:.0e} further (chord trials converge)"
            if further else "")
    if not z:
        return None, f"{head}: no grazing function on the orbit{goes}", None
    kind = min(z, key=lambda k: abs(z[k]))
    text = f"{head}: nearest switch a {kind} (z = {z[kind]:.1e}"
    if len(pts) > 1:
        up, wp = pts[-2]
        zp = grazing_functions(curve.osc(up[1:]), wp, only=kind)[kind]
        slope = (z[kind] - zp) / np.linalg.norm(u - up)
        if math.isfinite(slope) and slope * z[kind] < 0:
            gap = abs(z[kind] / slope)
            at = u + gap * t
            text += (f", falling: 0 about {gap:.0e} further, near {n1} = {at[1]:.6f}, "
                     f"{n2} = {at[2]:.6f}, extrapolated")
    return None, (f"{text}); H^p is steep there (|grad m| = {steep:.0e}), the corrector "
                  f"fails before it, not located{goes}"), None


def _end_jacobian(curve, u, f0, sig):
    """The curve's Jacobian at u with one-sided differences where the other side changes
    the signature sig, H^p jumps or no orbit closes; None if both sides do."""
    return curve.jacobian(u, f0, valid=lambda g: g[1].signature() == sig
                          and abs(g[0][0] - f0[0][0]) <= JUMP)


def _chord(curve, J, t, base, s, guess, reach):
    """The curve point on the hyperplane t.(u - base) = s: chord Newton from guess on
    (R, m - c, t.(u - base) - s) with the Jacobian J (its R_phi = m - 1 updated at each
    iterate); (u, walk), or None where it does not converge to |R| <= 1e-12,
    |m - c| <= M_CURVE in MAX_CHORD iterations within reach of guess."""
    A = np.vstack([J, t])
    v = guess.copy()
    for _ in range(MAX_CHORD):
        got = curve.f(v)
        if got is None:
            return None
        F, w = got
        if abs(F[0]) <= TOL and abs(F[1]) <= curve.tol:
            return v, w
        A[0, 0] = w.multiplier - 1.0
        try:
            dv = np.linalg.solve(A, np.concatenate([-F, [s - t @ (v - base)]]))
        except np.linalg.LinAlgError:
            return None
        v = v + dv
        if not np.all(np.isfinite(v)) or np.linalg.norm(v - guess) > reach:
            return None
    return None


def _beyond(curve, u, w, t, bad) -> str:
    """What the orbit is just beyond the end u: the bad trial's signature where it
    converged on the curve's system, else the period-p orbit at the parameters BEYOND
    further along t (Newton in phi alone, within BEYOND_PHI of the phase there): its
    signature and multiplier, or none."""
    sig = " ".join(w.signature())
    if bad is not None and bad[1].signature() != w.signature():
        return f"the curve's orbit has signature '{' '.join(bad[1].signature())}'"
    v = u + BEYOND * t
    try:
        got = newton(curve.osc(v[1:]), float(v[0]), curve.d, curve.p)
    except ValueError:
        got = None
    if got is None or abs(wrap(got.phi[0] - v[0])) > BEYOND_PHI:
        return f"no period-{curve.p} orbit near its phase {BEYOND:g} further"
    other = " ".join(got.signature())
    return (f"the period-{curve.p} orbit {BEYOND:g} further has m = {got.multiplier:.6g} "
            f"and signature '{other}'" + ("" if other != sig else " (the same)"))


def _arclength(pts):
    u = np.array([p[0] for p in pts])
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(u, axis=0), axis=1))])
