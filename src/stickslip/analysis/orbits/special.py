"""Special points of a branch: folds, period doublings and grazings, located exactly.

On a piece of branch where the signature is constant, m(s) is smooth in the arclength s,
so a fold (m = +1) or a period doubling (m = -1) between two converged points A, B is a
root of m(s) -+ 1; each trial s is a converged branch point (the corrector from A on the
hyperplane t_A.(u - u_A) = s, |R| <= 1e-12), so the defining system R = 0, m -+ 1 = 0 is
solved, by the Illinois variant of regula falsi.

Where the signature changes (a discontinuity-induced bifurcation, di Bernardo et al. 2008)
the switch is located by bisection along the branch on the predicate "the corrector
converges with A's signature", down to a bracket of 5e-12 in arclength (the parameter moves
by at most as much).  Its kind is read off the grazing functions of the orbit at the
located point: the one closest to 0 (``GRAZINGS``; shared/notes/orbits-and-grazing.md
numbers them 1-4).
"""

from __future__ import annotations

import math

import numpy as np

from ...core._engine import PER_HI, REVERSAL, SLIP_STICK, STICK_SLIP, segment_state
from ...core.model import Oscillator
from ...core.physics import (breakaway_x, needed_friction, needed_friction_along,
                              needed_friction_derivative, slip_at_belt_speed, stick_margin)
from ..parameters import oscillators_along
from .find import _minimal_period, newton, orbit_of
from .kinds import Kind
from .residual import Walk, wrap
from .search import bisect, regula_falsi

GRAZINGS = {
    Kind.GRAZING_SLIP: "a slip touches belt speed without crossing it (z = the interior "
                    "minimum of |x' - x_v| over a slip, > 0, or how deep it dips past belt "
                    "speed where it crosses, < 0)",
    Kind.GRAZING_STICK: "the needed friction touches +-x_fs inside a stick "
                     "(z = x_fs - interior maximum of |G|; H jumps there)",
    Kind.STICK_REVERSAL: "the needed friction equals x_fs at a belt-speed crossing, so a stick "
                      "turns into a reversal or back (z = x_fs - |G| at the slip's end)",
    Kind.TANGENT_BREAKAWAY: "G' = 0 at a breakaway: H' is unbounded there (z = how far G "
                         "would pass x_fs, G'^2 / 2|G''|)",
}
MAX_ROOT = 100            # regula falsi iterations
MAX_BISECT = 80           # bisections of a grazing bracket
S_BRACKET = 5e-12         # final width in s of a grazing bracket
M_TOL = 1e-13             # |m -+ 1| accepted as a root
F_FAIL = 1e-6             # |m -+ 1| left this large: f has no root between the points
M_ROUND = 1e-14           # rounding allowance of m, per breakaway of the orbit
R_ROUND = 1e-15           # rounding allowance of R (a difference of two phases < 2 pi)
SAMPLES = 256             # samples per segment when searching the grazing extrema
GOLDEN = 60               # golden-section steps refining one extremum (to ~1e-12 relative)
BORN_EPS = (2e-2, 5e-2, 1e-1)   # offsets from a doubling, in units of 1 / |dm/dmu| there
BORN_DELTA = (1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1)  # phase offsets of the guesses
BORN_M = 0.5              # the born orbit's multiplier is this close to +1
BORN_H = 1e-10            # relative step of dm/dmu at a doubling
BORN_NEAR = 0.2           # the born orbit's point lies this close (rad) to the doubling's


def locate_root(problem, a, s_b, f):
    """Root s in (0, s_b) of f(point(s)) for a converged point a; (point, error in mu) or None.

    f(a) and f(point(s_b)) have opposite signs.  Regula falsi (``search.regula_falsi``),
    each trial s the corrector's point from a; stops at |f| <= M_TOL or a bracket below
    1e-10 in s.  error: |t_mu| (|f| + p M_ROUND) / |df/ds|, the parameter change over the
    distance in s that the remaining |f| allows (~0 at a fold, where t_mu = 0), plus the
    shift |R|/|R_mu| the residual allows."""
    b = problem.correct(a, s_b)
    if b is None:
        return None
    f_lo, f_hi = f(a), f(b)
    near = {"best": (a, 0.0) if abs(f_lo) < abs(f_hi) else (b, s_b),
            "slope": (f_hi - f_lo) / s_b}

    def value(s):
        pt = problem.correct(a, s, tight=True)
        if pt is None:
            return None
        fs = f(pt)
        best, s_best = near["best"]
        if abs(fs) < abs(f(best)):
            if s != s_best:
                near["slope"] = (fs - f(best)) / (s - s_best)
            near["best"] = pt, s
        return fs

    def done(lo, hi, f_lo, f_hi, last):
        return last is not None and (abs(last) <= M_TOL or hi - lo < 1e-10)

    lo, hi, _, _, failed = regula_falsi(value, 0.0, s_b, f_lo, f_hi, done, MAX_ROOT)
    best, slope = near["best"][0], near["slope"]
    if failed or not problem.tangent(best, a.tangent) or abs(f(best)) > F_FAIL:
        # no root there after all (f jumped between a and b without passing 0)
        return None
    # f itself is known to ~p M_ROUND (rounding of the product of the p factors H')
    ds = (abs(f(best)) + problem.p * M_ROUND) / abs(slope) if slope else hi - lo
    return best, abs(best.tangent[1]) * ds + _shift(a, best)


def locate_switch(problem, a, s_b, good):
    """Bisection on good(point) along the branch: good(a) is True, good at the corrector's
    point s_b from a is False.  Each trial is corrected from the last good point (its own
    tangent, a step of half the remaining width), so that the predictor never jumps
    across a discontinuity of H that the branch has not reached yet.  The bisection runs
    on [0, 1] in units of s_b: its dyadic positions are exact, so each trial's step is
    exactly s_b 2^-k.

    Returns (last good point, last bad point or None where the corrector failed, error
    bound in mu: the final width, |dmu/ds| <= 1, plus the residual's shift)."""
    def probe(x, lo, base):
        pt = problem.correct(base, (x - lo) * s_b, tight=True)
        return pt is not None and good(pt) and problem.tangent(pt, base.tangent), pt

    lo, hi, base, bad = bisect(probe, 0.0, 1.0, a, S_BRACKET, MAX_BISECT, scale=s_b)
    return base, bad, (hi - lo) * s_b + _shift(a, base)


def _shift(a, pt) -> float:
    """(|R| + R_ROUND) / |R_mu|: how far in mu the residual left at pt, and the rounding
    of R itself, can move the point."""
    return (abs(pt.walk.residual) + R_ROUND) / abs(a.r_mu) if a.r_mu else 0.0


# -- branch switching at a period doubling --------------------------------------------------

def born_orbit(pd):
    """(the period-2p orbit born at the period doubling pd, its side: +1 / -1 where it exists
    for larger / smaller parameter values).

    Near the doubling at (phi*, mu*) the new orbit's points sit at phi*_i +- delta_i with
    delta_i ~ |v_i| sqrt(|mu - mu*|), v the doubling's eigenvector along the cycle (v_{i+1}
    = H'(phi*_i) v_i), and its multiplier m_2p leaves +1 at the rate 4 |dm/dmu| of the
    period-p orbit's multiplier.  So the offsets in mu are taken in units of that orbit's
    own scale 1 / |dm/dmu| (``_doubling_scale``: it shrinks like Feigenbaum's delta^-k down
    a cascade, 2e-6 at the fifth doubling of Fig. 6), BORN_EPS of it: Newton on R^{2p} from
    phi*_i +- delta at mu* +- eps for the offsets BORN_DELTA in turn.  The first solution of
    minimal period 2p within BORN_NEAR of phi*_i (not the period-p orbit itself, also a root
    of R^{2p}) with |m_2p - 1| < BORN_M is it.  The search starts at the orbit's first point
    i = 0 and goes on, where none is found there, at the other points of the cycle in
    increasing order of |v_i| (where delta_i is largest the born orbit can lie beyond
    BORN_NEAR at every eps): so it does not depend on the point the cycle was solved at."""
    o, mu = pd.orbit, pd.value
    scale = _doubling_scale(pd)
    for i in _search_order(o):
        found = _born_at(o, pd.parameter, mu, scale, float(o.phi[i]), int(o.direction[i]))
        if found is not None:
            return found
    raise ValueError(f"at: no period-{2 * o.period} orbit found next to the period doubling "
                     f"at {pd.parameter} = {mu!r} from any of its {o.period} points")


def _search_order(o) -> list:
    """The points of the cycle o to search from: 0, then the others by increasing |v_i|,
    v_i = prod_{k<i} H'(phi_k) (the doubling's eigenvector, v_0 = 1)."""
    v = np.abs(np.cumprod(np.concatenate([[1.0], o.derivative[:-1]])))
    return [0] + sorted(range(1, o.period), key=lambda i: (v[i], i))


def _born_at(o, parameter, mu, scale, phi, d):
    """(the born orbit, its side) by Newton on R^{2p} from phi +- delta (direction d, a
    point of the period-p cycle o) at mu +- eps scale (``born_orbit``), or None."""
    p = 2 * o.period
    for eps in BORN_EPS:
        for side in (1, -1):
            osc = oscillators_along(o.osc, parameter, [mu + side * eps * scale])[1][0]
            for delta in BORN_DELTA:
                for sgn in (1, -1):
                    try:
                        w = newton(osc, phi + sgn * delta, d, p)
                    except ValueError:
                        continue
                    if (_minimal_period(w) == p and abs(wrap(w.phi[0] - phi)) < BORN_NEAR
                            and abs(w.multiplier - 1.0) < BORN_M):
                        return orbit_of(osc, w), side
    return None


def _doubling_scale(pd) -> float:
    """1 / |dm/dmu| of the period-p orbit at its doubling (central difference of m along
    it, each side's orbit by Newton from the doubling's phase), or 1e-6 max(1, |mu|) where
    that cannot be evaluated."""
    o, mu = pd.orbit, pd.value
    unit = max(1.0, abs(mu))
    h = BORN_H * unit
    ms = []
    for v in (mu + h, mu - h):
        try:
            osc = oscillators_along(o.osc, pd.parameter, [v])[1][0]
            ms.append(newton(osc, o.phi[0], int(o.direction[0]), o.period).multiplier)
        except ValueError:
            return 1e-6 * unit
    slope = abs(ms[0] - ms[1]) / (2.0 * h)
    near = all(abs(m + 1.0) < 0.1 for m in ms)       # both on the doubling's orbit
    if not (near and math.isfinite(slope) and slope * h > BORN_H):
        return 1e-6 * unit
    return min(1.0 / slope, 1e-2 * unit)


# -- grazing functions ---------------------------------------------------------------------

def grazing_functions(osc: Oscillator, w: Walk, only: str | None = None) -> dict:
    """The grazing function of each kind (GRAZINGS) on the orbit of walk w: its signed value
    closest to 0 over the orbit's segments (inf where the orbit has no such segment).
    only: compute that kind alone (the others are left inf)."""
    start = (w.phi[0] / osc.omega, float(breakaway_x(osc, w.phi[0], w.direction[0])), osc.xv,
             int(w.direction[0]))
    return segment_grazings(osc, start, w.events, only)


def segment_grazings(osc: Oscillator, start, events, only: str | None = None) -> dict:
    """grazing_functions of the motion from start = (r0, x0, v0, mode0) (r0: time within
    the forcing period) through events = (kind, k, r, x, mode after) arrays."""
    z = _All({k: math.inf for k in GRAZINGS})
    if only is not None:
        z = _Only(z, only)
    for mode, r0, x0, v0, dur, end_kind, r1, x1, after in _segments(osc, start, events):
        if mode == 0:
            if z.wants(Kind.GRAZING_STICK):
                _keep(z, Kind.GRAZING_STICK, _stick_margin(osc, r0, x0, dur))
            if end_kind == STICK_SLIP:
                _keep(z, Kind.TANGENT_BREAKAWAY, _breakaway_depth(osc, after, r1))
            continue
        if z.wants(Kind.GRAZING_SLIP):
            _keep(z, Kind.GRAZING_SLIP, _slip_margin(osc, mode, r0, x0, v0, dur))
        if end_kind in (SLIP_STICK, REVERSAL):
            G = needed_friction(osc, r1, x1)
            _keep(z, Kind.STICK_REVERSAL, stick_margin(osc, G))
            _keep(z, Kind.GRAZING_SLIP, _crossing_depth(osc, mode, G, r1))
    return z


def grazing_kind(osc: Oscillator, w: Walk) -> tuple[str, float]:
    """(kind, z) of the grazing function closest to 0 on the orbit of w."""
    z = grazing_functions(osc, w)
    kind = min(z, key=lambda k: abs(z[k]))
    return kind, z[kind]


def _keep(z, kind, value):
    if abs(value) < abs(z[kind]) and z.wants(kind):
        z[kind] = value


class _All(dict):
    """Grazing values of every kind."""
    def wants(self, kind) -> bool:
        return True


class _Only(_All):
    """Grazing values of one kind (the rest stay inf, not computed)."""
    def __init__(self, z, only):
        super().__init__(z)
        self.only = only

    def wants(self, kind) -> bool:
        return kind == self.only


def _segments(osc, start, events):
    """(mode, r0, x0, v0, duration, end kind, r1, x1, mode after) of each segment from the
    start through the events; r is time within the forcing period, v = x_v after every
    event."""
    T = osc._row[PER_HI]
    kinds, ks, rs, xs, modes = events
    r0, x0, v0, mode = start
    k0 = 0.0
    for kind, k, r, x, m in zip(kinds, ks, rs, xs, modes):
        dur = (k - k0) * T + (r - r0)
        yield mode, r0, x0, v0, dur, int(kind), r, x, int(m)
        k0, r0, x0, v0, mode = k, r, x, osc.xv, int(m)


def _interior_extrema(fun, dur):
    """Values of the interior local minima of fun on (0, dur), refined by golden section."""
    s = np.linspace(0.0, dur, SAMPLES)
    g = np.array([fun(v) for v in s])
    out = []
    for i in range(1, SAMPLES - 1):
        if g[i] <= g[i - 1] and g[i] <= g[i + 1]:
            out.append(_golden(fun, s[i - 1], s[i + 1]))
    return out


def _golden(fun, a, b):
    q = 0.5 * (math.sqrt(5.0) - 1.0)
    c, d = b - q * (b - a), a + q * (b - a)
    fc, fd = fun(c), fun(d)
    for _ in range(GOLDEN):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - q * (b - a)
            fc = fun(c)
        else:
            a, c, fc = c, d, fd
            d = a + q * (b - a)
            fd = fun(d)
    return min(fc, fd)


def _slip_margin(osc, mode, r0, x0, v0, dur):
    """min over the slip's interior of sgn(x' - x_v)(x' - x_v) (>= 0; 0 at a graze)."""
    prm, xv = osc._row, osc.xv

    def g(s):
        return mode * (segment_state(prm, mode, r0, x0, v0, s)[1] - xv)
    mins = _interior_extrema(g, dur)
    return min(mins) if mins else math.inf


def _stick_margin(osc, r0, x0, dur):
    """x_fs - max over the stick's interior of |G| (> 0; 0 when G touches +-x_fs)."""
    G = needed_friction_along(osc, r0, x0)

    def neg_abs_g(s):
        return -abs(G(s))
    maxima = _interior_extrema(neg_abs_g, dur)
    return stick_margin(osc, -min(maxima)) if maxima else math.inf


def _crossing_depth(osc, sig, G, r):
    """How deep g = sig (x' - x_v) dips below 0 past the slip's end at belt speed, on the
    slip's closed form continued: g ~ g1 s + g2 s^2 / 2, depth -g1^2 / (2 g2) (< 0; -> 0 as
    the crossing becomes a tangency, linearly in the parameter, while g1 -> 0 only as its
    square root).  g1 = sig x'', g2 = sig x''' with x'' = G - sig x_fk and
    x''' = -lam x'' - x_v + F' at belt speed."""
    acc, jerk = slip_at_belt_speed(osc, r, G, sig)
    g1 = sig * acc
    g2 = sig * jerk
    return -g1 * g1 / (2.0 * g2) if g2 > 0 else -math.inf


def _breakaway_depth(osc, d, tau):
    """How far the needed friction G would have gone past d x_fs at a breakaway, had it
    stayed stuck: G1^2 / (2 |G2|) with G1 = F' - x_v, G2 = F'' (> 0; -> 0 linearly as the
    breakaway becomes tangent, G1 = 0)."""
    g1 = d * needed_friction_derivative(osc, tau, 1)
    g2 = d * needed_friction_derivative(osc, tau, 2)
    return g1 * g1 / (2.0 * -g2) if g2 < 0 else math.inf
