"""Computer-assisted proofs of periodic orbits of H, in ball arithmetic (python-flint arb).

``certify(orbit)`` takes a float PeriodicOrbit and proves, for the exact system its parameters
define (``core/interval``):

1. **The event sequence on a box.**  Over the phase box X = phi_0 +- radius, every step of H^p
   follows the float orbit's events, each proven a simple root with its crossing sign and no
   other zero of a switching function before it (``core.interval.segments.step``).  The boxes
   of the later breakaways are the mean-value images X_{i+1} = H(c_i) + H'(X_i)(X_i - c_i)
   (intersected with the direct enclosure).  So H^p is smooth on X, with
   (H^p)'(X) inside M(X) = prod_i H'(X_i).
2. **Existence and uniqueness.**  R(phi) = H^p(phi) - phi - 2 pi k (the lift; k forcing
   periods) with R' = m - 1: the interval Newton operator N(X) = c - R(c) / (M(X) - 1) inside
   X proves exactly one zero of R in X, lying in N(X) (Moore; Tucker, Validated Numerics,
   2011).  N is applied twice more on N(X) to tighten it.
3. **The orbit and its multiplier.**  H^p on the final enclosure gives the proven phases,
   events and m = prod H'(phi_i); ``stable`` is True only where |m| < 1 is proven.

What fails is reported, never raised: ``ok = False`` with ``reason`` naming the first failed
step.  A ValueError is only for bad input (not a PeriodicOrbit, a bad radius).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from flint import arb, ctx

from ..core._engine import REVERSAL, SLIP_STICK, STICK_SLIP
from ..core.interval import (BALL_PARAMETERS, BREAKAWAY, PREC, REVERSAL as REV, STICK,
                             BallModel, NotProven, ProvenEvent, flow, hull, step)
from ..core.model import _real
from .orbits.residual import _wrap1, iterate
from .orbits.result import PeriodicOrbit, SpecialPoint
from .orbits.strobe import StroboscopicOrbit, stroboscopic_map

__all__ = ["certify", "paper_proofs", "OrbitProof", "StrobeProof", "SpecialProof", "ProvenEvent",
           "RADIUS"]

RADIUS = 1e-7            # default half-width of the phase box of the uniqueness proof
KIND = {SLIP_STICK: STICK, STICK_SLIP: BREAKAWAY, REVERSAL: REV}


@dataclass(frozen=True)
class OrbitProof:
    """What ``certify`` proved about a periodic orbit of H.

    ok, reason : True and "" where every step was proven; else False and the first step
        that failed (the other fields then hold what was proven before it, or are empty);
    phi : (p,) proven enclosures (arb balls) of the breakaway phases in [0, 2 pi), phi[0] the
        orbit's own start;
    direction : (p,) the slip directions after them;
    multiplier : enclosure of m = prod H'(phi_i);  stable : |m| < 1 proven;
    derivative : (p,) enclosures of H'(phi_i);
    events : every switching event over one cycle (``ProvenEvent``: kind "stick",
        "reversal" or "breakaway", enclosure of its absolute time tau from the orbit's
        start at tau = phi_0 / omega, the mode after it and the proven crossing slope);
    unique_in : the phase box (an arb ball) in which phi_0 is the only period-p point of
        this event sequence;  forcing_periods : k of the lift;
    orbit : the float orbit that was certified.
    """
    ok: bool
    reason: str
    phi: tuple = ()
    direction: tuple = ()
    multiplier: arb | None = None
    stable: bool = False
    derivative: tuple = ()
    events: tuple = ()
    unique_in: arb | None = None
    forcing_periods: int = 0
    orbit: PeriodicOrbit | None = field(default=None, repr=False)

    def __repr__(self) -> str:
        if not self.ok:
            return f"OrbitProof(ok=False, reason={self.reason!r})"
        return (f"OrbitProof(ok=True, period={len(self.phi)}, phi={list(self.phi)}, "
                f"multiplier={self.multiplier}, stable={self.stable}, "
                f"unique_in={self.unique_in})")


def certify(orbit, radius: float = RADIUS) -> OrbitProof:
    """Prove a periodic orbit of H (existence, uniqueness in a box, events, multiplier).

    Parameters
    ----------
    orbit : PeriodicOrbit or StroboscopicOrbit
        From ``find_orbit``, ``periodic_orbits`` or a continuation branch; or an orbit that
        never sticks, a fixed point of the stroboscopic map (``find_strobe_orbit``).
    radius : float in (0, 0.1]
        Half-width of the box in which uniqueness is proven: phi_0 +- radius (H), or
        (x, v) +- radius (the stroboscopic map).

    Returns an ``OrbitProof`` (a ``StrobeProof`` for a StroboscopicOrbit); ``proof.ok`` is
    False with ``proof.reason`` where a step is not proven (never an exception for "not
    proven").
    """
    if isinstance(orbit, SpecialPoint):
        if str(orbit.kind) not in ("fold", "period-doubling") or \
                not isinstance(orbit.orbit, PeriodicOrbit):
            raise ValueError(f"orbit: a SpecialPoint must be a fold or a period doubling of a "
                             f"branch of H-orbits; got {str(orbit.kind)!r}")
        with ctx.workprec(PREC):
            return _certify_special(orbit)
    if not isinstance(orbit, (PeriodicOrbit, StroboscopicOrbit)):
        raise ValueError(f"orbit must be a PeriodicOrbit (from find_orbit, periodic_orbits or "
                         f"a continuation branch) or a StroboscopicOrbit (find_strobe_orbit); "
                         f"got {type(orbit).__name__}")
    radius = _real("radius", radius, 0.0, 0.1, lo_open=True)
    with ctx.workprec(PREC):
        if isinstance(orbit, StroboscopicOrbit):
            return _certify_strobe(orbit, radius)
        return _certify(orbit, radius)


def _certify(orbit, radius) -> OrbitProof:
    osc = orbit.osc
    phi0, d0, p = float(orbit.phi[0]), int(orbit.direction[0]), int(orbit.period)
    try:
        model = _model(osc)
        guides, k = _walk_guides(osc, phi0, d0, p)
        X = arb(phi0, radius)
        N, times, ders, events = _prove_orbit(model, X, d0, guides, k)
    except NotProven as e:
        return OrbitProof(False, str(e), orbit=orbit)
    two_pi = 2 * arb.pi()
    phis = [N] + [model.phase(t) for t in times[:-1]]
    phis = tuple(ph - two_pi * math.floor(float(ph.mid() / two_pi)) for ph in phis)
    m = _product(ders)
    return OrbitProof(True, "", phi=phis, direction=tuple(int(v) for v in orbit.direction),
                      multiplier=m, stable=bool(abs(m) < 1), derivative=tuple(ders),
                      events=events, unique_in=X, forcing_periods=k, orbit=orbit)


def _model(osc, balls=None) -> BallModel:
    model = BallModel(osc, balls)
    if model.unsupported:
        raise NotProven(model.unsupported)
    return model


def _walk_guides(osc, phi0, d0, p):
    """(guides, k): the float walk's events per step and the forcing periods of the lift."""
    w = iterate(osc, phi0, d0, p)
    if not w.ok:
        raise NotProven(f"the float walk from phi_0 stops: {w.reason}")
    return _guides(osc, w), w.forcing_periods


def _prove_orbit(model, X, d0, guides, k):
    """The unique zero of the lift R in the phase box X by interval Newton, tightened:
    (its enclosure N, breakaway times, H' enclosures and events of the cycle from N)."""
    p = len(guides)
    try:
        box = _chain(model, X, d0, guides)
    except NotProven as e:
        raise NotProven(f"event sequence on the box {X}: {e}") from None
    if box[1] != d0:
        raise NotProven(f"the direction after {p} breakaways is {box[1]:+d}, not {d0:+d}: "
                        f"not a period-{p} orbit")
    slope = _product(box[2]) - 1                      # R'(X) = M(X) - 1
    if slope.contains(0):
        raise NotProven(f"R' = m - 1 = {slope} on the box is not proven nonzero (a fold, or "
                        "the box is too wide)")
    try:
        N = _newton(model, arb(X.mid()), d0, guides, k, slope)
    except NotProven as e:
        raise NotProven(f"at the box's centre: {e}") from None
    if not (bool(N > X.lower()) and bool(N < X.upper())):
        raise NotProven(f"interval Newton: N(X) = {N} is not inside the box X = {X}: no "
                        "orbit proven there")
    try:
        for _ in range(2):                            # tighten inside X
            N = N.intersection(_newton(model, arb(N.mid()), d0, guides, k, slope))
        times, _, ders, events = _chain(model, N, d0, guides)
    except NotProven as e:
        raise NotProven(f"on the orbit's enclosure {N}: {e}") from None
    return N, times, ders, events


def _guides(osc, w) -> list:
    """The float walk's events, one list of (kind, tau, mode after) per step of H, tau the
    absolute time (the walk starts at tau = phi_0 / omega)."""
    kinds, ks, rs, _, modes = w.events
    out, cur = [], []
    for kind, kk, r, mode in zip(kinds, ks, rs, modes):
        cur.append((KIND[int(kind)], float(kk) * osc.period + float(r), int(mode)))
        if kind == STICK_SLIP:
            out.append(cur)
            cur = []
    return out


def _chain(model, X, d, guides):
    """H^p on the phase ball X: (breakaway time balls, final direction, H' enclosures,
    proven events), each step's image tightened by the mean-value form."""
    T = model.time(X)
    times, ders, events = [], [], []
    for g in guides:
        s = step(model, T, d, g)
        nxt = s.time
        if T.rad() > 0:
            c = arb(T.mid())
            nxt = nxt.intersection(step(model, c, d, g).time + s.derivative * (T - c))
        times.append(nxt)
        ders.append(s.derivative)
        events += list(s.events)
        T, d = nxt, s.direction
    return times, d, ders, tuple(events)


def _newton(model, c, d, guides, k, slope) -> arb:
    """N = c - R(c) / slope, R(c) = omega tau_p(c) - c - 2 pi k at the thin point c."""
    times, _, _, _ = _chain(model, c, d, guides)
    R = model.phase(times[-1]) - c - 2 * k * arb.pi()
    return c - R / slope


def _product(balls) -> arb:
    out = arb(1)
    for b in balls:
        out *= b
    return out



# -- orbits that never stick: the stroboscopic map P^k, Krawczyk in (x, v) ------------------

@dataclass(frozen=True)
class StrobeProof:
    """What ``certify`` proved about a fixed point u = (x, v) of P^k (an orbit of the flow).

    ok, reason : as OrbitProof;  x, v : proven enclosures of the fixed point at the orbit's
    phase;  jacobian : 2 x 2 enclosure of DP^k there;  stable : both Floquet multipliers
    proven inside the unit circle (|det| < 1 and |tr| < 1 + det, Jury);  events : the proven
    switching events over one cycle (ProvenEvent);  unique_in : (x box, v box) in which the
    fixed point is the only one;  amplitude : enclosure of the largest |x| at a reversal
    (the amplitude of a motion that turns round without stopping);  orbit : the float orbit.
    """
    ok: bool
    reason: str
    x: arb | None = None
    v: arb | None = None
    jacobian: tuple = ()
    stable: bool = False
    events: tuple = ()
    unique_in: tuple = ()
    amplitude: arb | None = None
    orbit: StroboscopicOrbit | None = field(default=None, repr=False)


def _certify_strobe(orbit, radius) -> StrobeProof:
    """Krawczyk: K(U) = c - Y F(c) + (I - Y F'(U))(U - c), F = P^k - id, Y ~ F'(c)^-1;
    K(U) inside U proves one fixed point in U, lying in K(U)."""
    osc = orbit.osc
    model = BallModel(osc)
    if model.unsupported:
        return StrobeProof(False, model.unsupported, orbit=orbit)
    _, jac, ev, why = stroboscopic_map(osc, orbit.x, orbit.v, orbit.phase, orbit.periods)
    if why is not None:
        return StrobeProof(False, f"the float map from (x, v) stops: {why}", orbit=orbit)
    kinds, ks, rs, _, modes, mode0 = ev
    guide = [(KIND[int(k)], float(kk) * osc.period + float(r), int(m))
             for k, kk, r, m in zip(kinds, ks, rs, modes)]
    t0 = model.time(math.fmod(orbit.phase, 2 * math.pi) % (2 * math.pi))
    t_end = t0 + orbit.periods * model.period
    try:
        Y = np.linalg.inv(np.asarray(jac) - np.eye(2))
    except np.linalg.LinAlgError:
        return StrobeProof(False, "DP^k - I is singular at the float orbit (a multiplier 1): "
                                  "no Krawczyk proof", orbit=orbit)
    Y = [[arb(float(Y[i][j])) for j in range(2)] for i in range(2)]
    U = (arb(orbit.x, radius), arb(orbit.v, radius))

    def krawczyk(U, J):
        c = (arb(U[0].mid()), arb(U[1].mid()))
        px, pv, _, _ = flow(model, t0, c[0], c[1], int(mode0), guide, t_end)
        Fc = (px - c[0], pv - c[1])
        d = (U[0] - c[0], U[1] - c[1])
        M = [[(1 if i == j else 0) - sum(Y[i][k] * (J[k][j] - (1 if k == j else 0))
                                         for k in range(2)) for j in range(2)]
             for i in range(2)]
        return tuple(c[i] - sum(Y[i][k] * Fc[k] for k in range(2))
                     + sum(M[i][j] * d[j] for j in range(2)) for i in range(2))

    try:
        _, _, J, _ = flow(model, t0, U[0], U[1], int(mode0), guide, t_end)
        K = krawczyk(U, J)
        if not all(bool(K[i] > U[i].lower()) and bool(K[i] < U[i].upper()) for i in range(2)):
            return StrobeProof(False, f"Krawczyk: K(U) = {K} is not inside the box U = {U}: "
                                      "no fixed point proven there", orbit=orbit)
        for _ in range(2):
            K = tuple(K[i].intersection(krawczyk(K, J)[i]) for i in range(2))
        _, _, JK, events = flow(model, t0, K[0], K[1], int(mode0), guide, t_end)
    except NotProven as e:
        return StrobeProof(False, f"event sequence on the box: {e}", orbit=orbit)
    det = JK[0][0] * JK[1][1] - JK[0][1] * JK[1][0]
    tr = JK[0][0] + JK[1][1]
    amp = None
    for e in events:
        if e.kind == REV:
            amp = abs(e.x) if amp is None else amp.max(abs(e.x))
    return StrobeProof(True, "", x=K[0], v=K[1], jacobian=JK,
                       stable=bool(abs(det) < 1) and bool(abs(tr) < 1 + det),
                       events=events, unique_in=U, amplitude=amp, orbit=orbit)


# -- folds and period doublings of H^p: a proven parameter interval -------------------------

@dataclass(frozen=True)
class SpecialProof:
    """What ``certify`` proved about a fold or period doubling of a branch of H^p orbits.

    ok, reason : as OrbitProof;  kind : "fold" or "period-doubling";  parameter : its name;
    value : the proven parameter interval (an arb ball) holding a point of the defining
    system R = 0, m = +1 (fold) or m = -1 (doubling);  phi : the phase box holding its
    phi_0;  point : the SpecialPoint that was certified.
    """
    ok: bool
    reason: str
    kind: str = ""
    parameter: str = ""
    value: arb | None = None
    phi: arb | None = None
    point: object = field(default=None, repr=False)


def _certify_special(sp) -> SpecialProof:
    """Fold: Poincare-Miranda on (R, m - 1) over a box in (phi, mu).  Doubling: interval
    Newton over a parameter ball gives the unique orbit phi(mu) of every mu in it (a
    continuous branch, R' = m - 1 ~ -2 away from 0), and m + 1 of opposite proven signs at
    the two ends of the ball gives a zero of m + 1 on it (intermediate values)."""
    kind, name, mu0, orbit = str(sp.kind), sp.parameter, float(sp.value), sp.orbit
    out = {"kind": kind, "parameter": name, "point": sp}
    phi0, d0, p = float(orbit.phi[0]), int(orbit.direction[0]), int(orbit.period)
    if name not in BALL_PARAMETERS or (name == "u0" and orbit.osc.is_general):
        return SpecialProof(False, f"the parameter {name!r} cannot be taken as a ball (proofs "
                                   f"over {', '.join(BALL_PARAMETERS)})", **out)
    try:
        guides, k = _walk_guides(orbit.osc, phi0, d0, p)
        rates = _float_rates(orbit.osc, name, mu0, phi0, d0, p)
        prove = _fold_box if kind == "fold" else _doubling_ball
        value, phi = prove(orbit.osc, name, mu0, phi0, d0, guides, k, rates)
    except NotProven as e:
        return SpecialProof(False, str(e), **out)
    return SpecialProof(True, "", value=value, phi=phi, **out)


def _float_rates(osc, name, mu0, phi0, d0, p):
    """Float estimates (|dm/dphi|, |dR/dmu|, |dm/dmu|) by central differences: they only
    size the boxes, the proof does not rest on them."""
    h = 1e-6

    def walk(dphi, dmu):
        try:
            o = osc.replace(**{name: mu0 + dmu}) if dmu else osc
        except ValueError as e:          # the point sits at the edge of the parameter's range
            raise NotProven(f"next to the point: {e}") from None
        w = iterate(o, phi0 + dphi, d0, p)
        return w.residual, w.multiplier
    (_, ma), (_, mb) = walk(-h, 0), walk(h, 0)
    (ra, na), (rb, nb) = walk(0, -h * max(1.0, abs(mu0))), walk(0, h * max(1.0, abs(mu0)))
    hm = 2 * h * max(1.0, abs(mu0))
    rates = (abs(mb - ma) / (2 * h), abs(_wrap1(rb - ra)) / hm, abs(nb - na) / hm)
    if not all(math.isfinite(r) for r in rates):
        raise NotProven("the float walk does not run next to the point")
    return rates


def _fold_box(osc, name, mu0, phi0, d0, guides, k, rates):
    """A box [a, b] x [lo, hi] with R of opposite proven signs on mu = lo, hi and m - 1 of
    opposite proven signs on phi = a, b, H^p smooth on it (its events proven): by the
    Poincare-Miranda theorem (R, m - 1) has a zero in it."""
    m_phi, r_mu, m_mu = (max(r, 1e-300) for r in rates)
    why = "no box tried"
    best = None
    for delta in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
        # R's spread over a phi face ~ m_phi delta^2 must be below r_mu eps, and m's spread
        # over a mu face ~ m_mu eps below m_phi delta: eps between the two
        eps = math.sqrt(2 * m_phi * delta ** 2 / r_mu * m_phi * delta / (2 * m_mu))
        a, b, lo, hi = phi0 - delta, phi0 + delta, mu0 - eps, mu0 + eps
        try:
            whole = _model(osc, {name: hull(lo, hi)})
            _chain(whole, hull(a, b), d0, guides)          # H^p smooth on the whole box
            R = [_residual(_model(osc, {name: arb(mu)}), hull(a, b), d0, guides, k)
                 for mu in (lo, hi)]
            m = [_product(_chain(whole, arb(ph), d0, guides)[2]) - 1 for ph in (a, b)]
        except NotProven as e:
            why = f"box phi0 +- {delta:g}, mu0 +- {eps:.3g}: {e}"
            if best is not None:
                break
            continue
        if _opposite(*R) and _opposite(*m):
            best = (hull(lo, hi), hull(a, b))       # go on: a smaller box, a narrower interval
            continue
        why = (f"box phi0 +- {delta:g}, mu0 +- {eps:.3g}: R on the mu faces {R[0]}, {R[1]} "
               f"and m - 1 on the phi faces {m[0]}, {m[1]} are not of opposite signs")
        if best is not None:
            break
    if best is None:
        raise NotProven(f"fold not proven: {why}")
    return best


def _doubling_ball(osc, name, mu0, phi0, d0, guides, k, rates):
    """A ball [lo, hi] of the parameter with one orbit phi(mu) in a phase box for each mu in
    it, and m + 1 of opposite proven signs at lo and hi."""
    r_mu = rates[1]
    why = "no ball tried"
    best = None
    for eps in (1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
        lo, hi = mu0 - eps, mu0 + eps
        got = None
        # dphi/dmu = R_mu / (1 - m) ~ R_mu / 2 along the branch; the ball evaluation of R
        # over the parameter ball overestimates it, hence the wider tries
        for grow in (4, 40, 400):
            X = arb(phi0, grow * r_mu * eps + 1e-10)
            try:
                _prove_orbit(_model(osc, {name: hull(lo, hi)}), X, d0, guides, k)
                m = [_product(_prove_orbit(_model(osc, {name: arb(mu)}), X, d0, guides,
                                           k)[2]) + 1 for mu in (lo, hi)]
            except NotProven as e:
                why = f"mu0 +- {eps:g}: {e}"
                continue
            if _opposite(*m):
                got = (hull(lo, hi), X)
                break
            why = f"mu0 +- {eps:g}: m + 1 at the ends {m[0]}, {m[1]} not of opposite signs"
        if got is None and best is not None:
            break                        # the last, narrower ball failed: keep the one before
        best = got or best
    if best is None:
        raise NotProven(f"period doubling not proven: {why}")
    return best


def _residual(model, X, d0, guides, k) -> arb:
    """R over the phase ball X by the mean-value form R(c) + (M(X) - 1)(X - c)."""
    c = arb(X.mid())
    slope = _product(_chain(model, X, d0, guides)[2]) - 1
    times = _chain(model, c, d0, guides)[0]
    return model.phase(times[-1]) - c - 2 * k * arb.pi() + slope * (X - c)


def _opposite(a: arb, b: arb) -> bool:
    """a and b of opposite signs, proven."""
    return (bool(a < 0) and bool(b > 0)) or (bool(a > 0) and bool(b < 0))


# -- the paper's claims, proven (for reproduce's proofs section) ------------------------------

def paper_proofs(loop, cascade) -> list:
    """The proofs of the paper's periodic-orbit claims, from ``orbits.paper``'s studies:
    Fig. 3(b)'s loop (``fig3b_loop()``: the two folds bounding it and the orbits between the
    attractors at eta_mid, two of them stable) and Fig. 6's cascade (``fig6_cascade()``:
    the period doubling first met on each continued branch).  A list of (claim, proof)."""
    out = [(f"Fig. 3(b): {sp.kind} of the period-1 branch at eta = {sp.value:.12g}",
            certify(sp)) for sp in loop.ends if str(sp.kind) in ("fold", "period-doubling")]
    out += [(f"Fig. 3(b): period-1 orbit at eta = {loop.eta_mid:g}, phi = {o.phi[0]:.9g}",
             certify(o)) for o in loop.between]
    for b in cascade.branches:
        pds = [sp for sp in b.special if str(sp.kind) == "period-doubling"]
        if pds:
            pd = min(pds, key=lambda sp: sp.value)
            out.append((f"Fig. 6: period doubling of the period-{pd.orbit.period} orbit at "
                        f"eta = {pd.value:.12g}", certify(pd)))
    return out
