"""A branch end at a tangent breakaway, located on its defining system.

A breakaway in direction d at time tau_b is where the needed friction of a stick,

    G(tau) = -lam x_v - x(tau) + F(tau),   x(tau) = x_s + x_v (tau - tau_s)  (stuck since tau_s),

first reaches d G = x_fs.  It is tangent when d G'(tau_b) = d (F'(tau_b) - x_v) = 0 (with
d F''(tau_b) < 0: d G has a maximum there).  There H' ~ 1/G' is unbounded, so R(phi) =
wrap(H^p(phi) - phi) has a square-root branch point and the branch ends without m passing
+-1 (shared/notes/orbits-and-grazing.md, case 4).  Newton on R cannot converge next to it
(|R| <= 1e-12 would need phi to 1e-12 / |m|), so the end is not a root of R there.

The defining system, smooth in (phi, mu):

    G'(phi_c / omega) = 0                        the breakaway phase phi_c is the forcing's
                                                 tangency phase (F' = x_v), a function of mu;
    E(mu) = d G(tau_c + K T) - x_fs = 0          the orbit from the breakaway (phi_c, d),
                                                 after its other p - 1 breakaways, sticks
                                                 with G touching d x_fs at the return time.

E uses the stick's closed form (x linear in time), not the engine's breakaway search, so it
stays smooth through the tangency: it is solved in mu alone (phi_c(mu) by Newton on
F' - x_v) by secant steps, then regula falsi (Illinois) on a bracket of sign change down
to a width of WIDTH max(1, |mu|).  Error bound: that width plus the shift that the rounding
of E allows, E_ROUND p (1 + |E_phi|) / |E_mu| (E_phi, E_mu its slopes in phi_c and mu).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core._engine import PER_HI, SLIP_STICK, STICK_SLIP
from ...core.physics import breakaway_excess, needed_friction, needed_friction_derivative
from .residual import iterate, segments
from .search import regula_falsi

__all__ = ["TangentEnd", "Excess", "tangent_phase", "stick_excess", "locate_tangent_breakaway"]

MAX_TANGENT = 30          # Newton iterations for the tangency phase F'(tau) = x_v
MAX_SECANT = 20           # secant steps looking for a sign change of E
MAX_ILLINOIS = 100        # regula falsi iterations on the bracket
WIDTH = 1e-13             # final bracket width in mu (relative to max(1, |mu|))
FD_MU = 1e-7              # relative step of the slopes E_mu, E_phi
E_ROUND = 1e-15           # rounding of E per breakaway of the orbit (a friction, ~x_fs eps)
REACH = 1e-3              # the root is searched within REACH max(1, |mu|) of the start
CUSP_NEAR = 0.05          # rad: a breakaway this close to a double root of F' - x_v


@dataclass(frozen=True)
class TangentEnd:
    """The tangent breakaway ending a branch.

    value : the parameter there;  error : bound on |value - true value|;
    index : which breakaway of the orbit (0 .. p-1, from its phi[0]) becomes tangent;
    phi : its phase (F' = x_v there);  direction : its slip direction d;
    excess : E at value (d G - x_fs at the return time, ~0);  bracket : (lo, hi) of mu
    with E of opposite signs at the two ends."""
    value: float
    error: float
    index: int
    phi: float
    direction: int
    excess: float
    bracket: tuple

    def __repr__(self) -> str:
        return (f"TangentEnd(value={self.value:.13g}, error={self.error:.1e}, "
                f"index={self.index}, phi={self.phi:.12g}, direction={self.direction:+d})")


def tangent_phase(osc, phi: float, d: int) -> float | None:
    """The phase phi_c near phi where d G' = d (F' - x_v) = 0 with d G'' = d F'' < 0 (a
    maximum of d G): Newton on F'(tau) - x_v in tau; None if it does not converge or the
    extremum is a minimum."""
    om = osc.omega
    tau = phi / om
    for _ in range(MAX_TANGENT):
        f1 = needed_friction_derivative(osc, tau, 1)
        f2 = needed_friction_derivative(osc, tau, 2)
        if f2 == 0.0 or not math.isfinite(f1 / f2):
            return None
        step = f1 / f2
        tau -= step
        if abs(step) <= 4e-16 * max(1.0, abs(tau)):
            break
    else:
        return None
    if d * needed_friction_derivative(osc, tau, 2) >= 0.0 or abs(om * tau - phi) > 0.5:
        return None
    return om * tau


def stick_excess(osc, phi_c: float, d: int, p: int, K: int):
    """(E, signature up to the last stick) for the walk from the breakaway (phi_c, d): the
    stick that follows its (p - 1)-th further breakaway, continued in closed form to the
    time K forcing periods after the start, gives E = d G - x_fs there; None if the walk
    does not reach that stick or the stick starts after that time."""
    w = iterate(osc, phi_c, d, p)
    kinds, ks, rs, xs, modes = w.events
    breaks = np.flatnonzero(kinds == STICK_SLIP)
    if len(breaks) < p - 1:
        return None
    after = int(breaks[p - 2]) + 1 if p > 1 else 0
    sticks = np.flatnonzero(kinds[after:] == SLIP_STICK)
    if len(sticks) == 0:
        return None
    i = after + int(sticks[0])
    r_c = float(w.phi[0]) / osc.omega        # the start's time within the period (wrapped)
    dur = (K - ks[i]) * osc._row[PER_HI] + (r_c - rs[i])
    if dur <= 0.0:
        return None
    G = needed_friction(osc, r_c, xs[i] + osc.xv * dur)
    return breakaway_excess(osc, G, d), segments(d, kinds[:i + 1], modes[:i + 1])


def _critical(osc, w) -> int:
    """The breakaway of the walk closest to tangency: smallest G'^2 / (2 |G''|)."""
    depth = []
    for phi, d in zip(w.phi[:-1], w.direction[:-1]):
        tau = phi / osc.omega
        g1 = d * needed_friction_derivative(osc, tau, 1)
        g2 = d * needed_friction_derivative(osc, tau, 2)
        depth.append(g1 * g1 / (-2.0 * g2) if g2 < 0 else math.inf)
    return int(np.argmin(depth))


class Excess:
    """E as a function of the oscillator, for the structure of the orbit of walk w at osc:
    its breakaway j closest to tangency (direction d, near phase guess), K forcing
    periods, and the signature of the walk from that breakaway (``rotated``)."""

    def __init__(self, osc, w, p: int):
        self.osc, self.p = osc, p
        self.j = _critical(osc, w)
        self.d, self.K = int(w.direction[self.j]), w.forcing_periods
        self.guess = float(w.phi[self.j])
        self.rotated = iterate(osc, self.guess, self.d, p).signature()

    def at(self, o, shift: float = 0.0):
        """(E, phi_c) at the oscillator o (phi_c its tangency phase near the structure's,
        E of the walk from phi_c + shift), or None where there is no tangency phase, the
        walk does not reach its return stick, or it changes signature."""
        phi_c = tangent_phase(o, self.guess * self.osc.omega / o.omega, self.d)
        if phi_c is None:
            return None
        got = stick_excess(o, phi_c + shift, self.d, self.p, self.K)
        if got is None or got[1] != self.rotated:
            return None
        return got[0], phi_c


def locate_tangent_breakaway(problem, good, sense: float) -> TangentEnd | None:
    """Solve the defining system (module docstring) next to the converged branch point
    `good` (the branch heading towards sign(sense) in mu).  None where it does not apply:
    no breakaway of the orbit is close to tangency, the walk from the tangency phase
    changes signature, or no sign change of E lies within REACH."""
    p = problem.p
    osc = problem.oscillator(good.mu)
    structure = Excess(osc, good.walk, p)
    j, d, guess = structure.j, structure.d, structure.guess

    def excess(mu, shift=0.0):
        try:
            o = problem.oscillator(mu)
        except ValueError:
            return None
        return structure.at(o, shift)

    mu0 = good.mu
    first = excess(mu0)
    if first is None:
        return _cusp(problem, osc, j, d, guess, mu0)
    scale = max(1.0, abs(mu0))
    h = FD_MU * scale * (1.0 if sense >= 0 else -1.0)
    nxt = excess(mu0 + h)
    if nxt is None:
        return None
    slope = (nxt[0] - first[0]) / h
    found = _bracket(excess, (mu0, first[0]), (mu0 + h, nxt[0]), mu0, REACH * scale)
    if found is None:
        return None
    (lo, e_lo), (hi, e_hi) = found
    lo, hi, e_lo, e_hi, _ = regula_falsi(
        lambda mu: _first(excess(mu)), lo, hi, e_lo, e_hi,
        lambda a, b, fa, fb, last: abs(b - a) <= WIDTH * scale or fa == 0.0 or fb == 0.0,
        MAX_ILLINOIS)
    mu, e = (lo, e_lo) if abs(e_lo) <= abs(e_hi) else (hi, e_hi)
    at = excess(mu)
    if at is None:
        return None
    phi_c = at[1]
    side = excess(mu, FD_MU)
    e_phi = (side[0] - at[0]) / FD_MU if side is not None else 0.0
    if mu != mu0:
        # E is close to linear: its slope over the distance from the start (the values at
        # the bracket's ends are within the rounding of E of each other)
        slope = (first[0] - e) / (mu0 - mu)
    error = abs(hi - lo) + E_ROUND * p * (1.0 + abs(e_phi)) / abs(slope) if slope else math.inf
    return TangentEnd(value=float(mu), error=float(error), index=j,
                      phi=float(np.mod(phi_c, 2 * math.pi)), direction=d, excess=float(e),
                      bracket=(float(min(lo, hi)), float(max(lo, hi))))


def _cusp(problem, osc, j, d, phi, mu0) -> TangentEnd | None:
    """The end where the tangency itself is born: d F' reaches d x_v at a maximum of d F'
    (F' - x_v = 0 and F'' = 0, a double root), so that G' and G'' vanish together at the
    breakaway and no tangency phase exists on one side (``tangent_phase`` finds none).
    Newton on (F'(tau; mu) - x_v(mu), F''(tau; mu)) in (tau, mu) from the breakaway j of the
    last converged orbit (phase phi); mu-derivatives by central differences.  Accepted
    within REACH of mu0 with the breakaway within CUSP_NEAR of the double root.  For
    F = 2 u0 cos(eta tau) (M = N = 1) it is u0 = x_v / (2 eta), exactly."""
    om = osc.omega
    tau, mu = phi / om, mu0
    scale = max(1.0, abs(mu0))
    step = np.array([math.inf, math.inf])
    for _ in range(MAX_TANGENT):
        f, J = _cusp_system(problem, tau, mu, scale)
        if f is None:
            return None
        try:
            step = np.linalg.solve(J, -f)
        except np.linalg.LinAlgError:
            return None
        tau, mu = tau + step[0], mu + step[1]
        if abs(step[1]) <= WIDTH * scale and abs(step[0]) <= 4e-16 * max(1.0, abs(tau)):
            break
    else:
        return None
    at = problem.oscillator(mu)
    phi_c = float(np.mod(at.omega * tau, 2 * math.pi))
    near = abs(math.remainder(phi_c - phi * at.omega / om, 2 * math.pi))
    if not (abs(mu - mu0) <= REACH * scale and near <= CUSP_NEAR):
        return None
    error = abs(step[1]) + FD_MU ** 2 * scale + WIDTH * scale
    return TangentEnd(value=float(mu), error=float(error), index=j, phi=phi_c, direction=d,
                      excess=math.nan, bracket=(float(mu), float(mu)))


def _cusp_system(problem, tau, mu, scale):
    """((F' - x_v, F''), its Jacobian in (tau, mu)) at (tau, mu), or (None, None)."""
    def f(m):
        o = problem.oscillator(m)
        return np.array([needed_friction_derivative(o, tau, 1),
                         needed_friction_derivative(o, tau, 2)]), o
    h = FD_MU * scale
    try:
        (f0, o), (fp, _), (fm, _) = f(mu), f(mu + h), f(mu - h)
    except ValueError:
        return None, None
    J = np.array([[f0[1], (fp[0] - fm[0]) / (2 * h)],
                  [needed_friction_derivative(o, tau, 3), (fp[1] - fm[1]) / (2 * h)]])
    return f0, J


def _first(got):
    """E of excess()'s (E, phi_c), or None."""
    return None if got is None else got[0]


def _bracket(excess, a, b, mu0, reach):
    """Secant steps from the two points a, b = (mu, E) until E changes sign; the pair of
    opposite signs, or None (E undefined, no sign change within reach of mu0)."""
    for _ in range(MAX_SECANT):
        if np.sign(a[1]) != np.sign(b[1]):
            return a, b
        if b[1] == a[1]:
            return None
        mu = b[0] - b[1] * (b[0] - a[0]) / (b[1] - a[1])
        # overshoot a little: the sign change is then caught by the next point
        mu = b[0] + 1.01 * (mu - b[0])
        if not abs(mu - mu0) <= reach:
            return None
        got = excess(mu)
        if got is None:
            return None
        a, b = b, (mu, got[0])
    return None
