"""The slip of a friction law with no closed form: a Taylor series method (issue 21).

Slip in direction sig = sgn(w), w = x' - x_v, s = sig w = |w| >= 0:

    x' = v,   v' = -lam v - x - sig mu(s) + F(t),

and the variational equation of the state (for H', nonsmooth-sensitivity.md): with
C(t) = lam + mu'(s(t)) (d s / d v = sig, sig^2 = 1),

    p' = q,   q' = -C q - p        (two columns, from the identity at the segment start).

Coefficients.  On each step the Taylor coefficients at the step start t follow by
recurrences (automatic differentiation, Jorba & Zou, Exp. Math. 14 (2005) 99):
x_{k+1} = v_k/(k+1), v_{k+1} = (-lam v_k - x_k - sig mu_k + F_k)/(k+1), where mu_k comes
from the law's own recurrence:

* Stribeck, mu = kinetic + (static - kinetic) e + b s, e = exp(-z), z = u^p, u = s/vs;
  k e_k = -sum_{j=1..k} j z_j e_{k-j};  mu' = -(static - kinetic) p u^{p-1} e / vs + b.
  A whole p = 1..4 takes its powers by Cauchy products (u = 0 at a breakaway is no
  singularity); any other real p in [1, 16] by the power recurrence where u > 0 and a
  frozen start (z = 0, within TOL mu(0)) where u is at rounding level (``power_terms``),
  with the coefficients scaled to the last step (``expand``'s H);
* Rational, mu = q = static / d, d = 1 + delta s: d_0 q_k = -sum_{j=1..k} d_j q_{k-j}
  (k >= 1); mu' = -delta q^2 / static;
* the forcing F_k = sum_h Re(a_h e^{i(Om_h t + psi_h)} (i Om_h)^k) / k!, in closed form.

Order and error.  ORDER = 26 terms.  The step is h = min_j (TOL / |c_j|)^{1/j}, j = K-1, K,
over the scaled series of x, v and the variational columns (Jorba & Zou's step control):
the last kept terms are at most TOL = 1e-16 relative, so where the coefficients decay at
the geometric rate the last two show (h at most 0.25 of the radius they indicate), the
truncation error of a step is at most 2 TOL relative: near rounding.  That rule is an
estimate.  The rigorous bound is the verification path ``core/interval/series_step.py``
(``step_bound``): in ball arithmetic, the defect d = p' - f(p) of a step's polynomials
(Taylor coefficients to order 60 exactly, the rest by Cauchy's estimate with sup |d| on
the circle |tau| = 2h), then Gronwall, |y - p| <= sup|d| (e^{Lh} - 1)/L, plus the float
evaluation's rounding; inf where the law is not analytic on the disc (a real shape's start
at belt speed).  tests/test_friction_step_bound.py: on 60 random steps the bound holds
against a 30-digit mpmath integration and is below 1e-13 where finite (56 of 60; most
below 1e-15); tests/test_friction_engine.py checks event times against mpmath.

Events.  On a step, g(u) = s(t + u) is the polynomial sum s_k u^k (plus the truncation
tail, below TOL relative).  Its first root on [0, h] is bracketed as the Coulomb engine does
(``events.safe_step``): with B a bound of |g''| on the whole step from the coefficients
(sum k (k-1) |s_k| h^{k-2}), g > 0 is proved on [u, u + safe_step(g, g', B)); the walk goes
on to h or to a point where g is within its rounding and tail allowance and falling (the
root), then Newton's method on the polynomial polishes it.  A slip that starts at belt
speed (a breakaway, a reversal) has g(0) = 0: the leading coefficients at rounding level are
dropped and the walk runs on g(u)/u^m, m the order of the first kept one.  For a law
continuous at w = 0 a breakaway has g'(0) = x'' = G - sig mu(0) = 0 too: the slip leaves the
belt tangentially, g ~ (G'/2) u^2 (models-and-proofs.md, section 1), m = 2.

Scratch.  The coefficients live on the stack (``slip_scratch.py``).  A Custom law fills the
same scratch from DOP853's dense output instead (``custom_law.py``), and the search below
runs on it unchanged.
"""

import math

from numba import njit

from .custom_law import DENSE_TOL, FIRST_STEP, custom_step, land
from .events import EPS, FOUND, NONFINITE, REACHED, ROUND, STEP_LIMIT, safe_step
from .layout import CUSTOM, LAM, LAW, LP0, LP1, LP2, LP3, RATIONAL, STRIBECK, XFS, XV
from .slip_scratch import (FF, FROZEN, MU, N1, ORDER, P1, P2, Q1, Q2, S, TOL, U1, V, WP, X,
                           SIZE, ZP, D, E, T, at, forcing_series, get, put, scratch)


ZMAX = 2.0              # largest move of a Stribeck exponent over one step (exponent_step)
ZCUT = 40.0             # exp(-ZCUT): an exponential term below this level is negligible
MAX_WALK = 400          # safe steps on one polynomial before the step is cut to the proved part


@njit(cache=True, inline="always")
def cauchy(c, a, b, k, j0):
    """sum_{j=j0..k} a_j b_{k-j}: the k-th coefficient of a product (j0 = 0), or its part
    without the term that holds the unknown (j0 = 1)."""
    acc = 0.0
    for j in range(j0, k + 1):
        acc += get(c, at(a, j)) * get(c, at(b, k - j))
    return acc


@njit(cache=True, _nrt=False)
def law_terms(prm, c, k):
    """mu_k and mu'_k (series MU, D) from s_0 .. s_k (series S), the law's recurrences."""
    s_k = get(c, at(S, k))
    if prm[LAW] == RATIONAL:
        delta = prm[LP0]
        static = prm[XFS]
        put(c, at(U1, k), (1.0 if k == 0 else 0.0) + delta * s_k)          # d
        q = ((static if k == 0 else 0.0) - cauchy(c, U1, MU, k, 1)) / get(c, at(U1, 0))
        put(c, at(MU, k), q)
        put(c, at(T, k), cauchy(c, MU, MU, k, 0))                           # q^2
        put(c, at(D, k), -delta / static * get(c, at(T, k)) if static > 0.0 else 0.0)
        return
    # Stribeck: LP0 kinetic, LP1 vs, LP2 shape p, LP3 viscous b
    kin = prm[LP0]
    vs = prm[LP1]
    p = prm[LP2]
    n = int(p)
    b = prm[LP3]
    drop = prm[XFS] - kin
    put(c, at(U1, k), s_k / vs)
    if not scaled_law(prm):
        for m in range(1, n):                                              # u^(m+1)
            put(c, at(U1 + m, k), cauchy(c, U1 + m - 1, U1, k, 0))
        z = U1 + n - 1
        w = U1 + n - 2                                                     # u^(n-1)
    else:
        power_terms(prm, c, k, p, drop)
        z = ZP
        w = WP
    if k == 0:
        e = math.exp(-get(c, at(z, 0)))
    else:
        acc = 0.0
        for j in range(1, k + 1):
            acc += j * get(c, at(z, j)) * get(c, at(E, k - j))
        e = -acc / k
    put(c, at(E, k), e)
    put(c, at(MU, k), (kin if k == 0 else 0.0) + drop * e + b * s_k)
    tk = e if n == 1 and p == 1.0 else cauchy(c, w, E, k, 0)              # u^(p-1) e
    put(c, at(T, k), tk)
    put(c, at(D, k), -drop * p / vs * tk + (b if k == 0 else 0.0))


@njit(cache=True, _nrt=False)
def frozen_level(prm, c, p, drop):
    """U_f = max((TOL mu(0) / drop)^(1/p), U_r): while u = s/vs <= U_f, the term
    drop (1 - e^{-u^p}) that a frozen step leaves out of mu is at most TOL mu(0), or
    drop U_r^p where U_r = 256 EPS (|v| + |x_v|) / vs is the rounding level of u itself
    (s = sig (v - x_v) is known no better: for p near 1 the first bound is below it, and a
    frozen step would not move v).  That force acts for a time ~ U_r vs / |s'|, so the
    state's error stays ~ U_r^2: far below rounding.  inf when drop = 0 (exact)."""
    if drop <= 0.0:
        return math.inf
    u_r = 256.0 * EPS * (abs(get(c, at(V, 0))) + abs(prm[XV])) / prm[LP1]
    return max((TOL * max(prm[XFS], 1e-300) / drop) ** (1.0 / p), u_r)


@njit(cache=True, _nrt=False)
def power_terms(prm, c, k, p, drop):
    """z = u^p and w = u^(p-1) (series ZP, WP) for a real shape p >= 1 (not 1..4).

    Where u_0 > 0 by the power recurrence of f = g^a (g f' = a g' f):
        f_0 = g_0^a,   k g_0 f_k = sum_{j=1..k} (a j - (k - j)) g_j f_{k-j}.
    At u_0 = 0 (a slip that starts at belt speed) u^p is not analytic in t (u ~ t^2 at a
    breakaway, t^{2p} is a branch point), and no series exists.  There the step is frozen
    (flag FROZEN, decided at k = 0 while u_0 <= U_f / 4, ``frozen_level``): z = w = 0, so
    mu = mu(0) + b s, and ``frozen_step`` keeps u <= U_f on the step, so the force left out
    is at most TOL mu(0), or its value at u's rounding level for a time of that order
    (``frozen_level``; the state's error is that of the series).  H' leaves out
    drop p u^(p-1) / vs in mu' there: at most drop p U_f^(p-1) / vs on a time <= the frozen
    part of the slip, a relative error of H' that is ~1e-16 for p >= 2 and grows to
    ~1e-8 as p -> 1 (tests/test_friction_shapes.py checks H' against finite differences).
    """
    u = get(c, at(U1, 0))
    if k == 0:
        frozen = u <= 0.25 * frozen_level(prm, c, p, drop)
        put(c, at(FROZEN, 0), 1.0 if frozen else 0.0)
    if get(c, at(FROZEN, 0)) != 0.0:
        put(c, at(ZP, k), 0.0)
        put(c, at(WP, k), 0.0)
        return
    for f, a in ((ZP, p), (WP, p - 1.0)):
        if k == 0:
            put(c, at(f, 0), u ** a)
            continue
        acc = 0.0
        for j in range(1, k + 1):
            acc += (a * j - (k - j)) * get(c, at(U1, j)) * get(c, at(f, k - j))
        put(c, at(f, k), acc / (k * u))


@njit(cache=True, _nrt=False)
def frozen_step(prm, c, h):
    """h halved until the majorant U(h) = |u_0| + sum_{k>=1} |u_k| h^k of u on the step is
    at most U_f (``power_terms``): the frozen law is then within TOL mu(0) on the step."""
    p = prm[LP2]
    uf = frozen_level(prm, c, p, prm[XFS] - prm[LP0])
    for it in range(200):
        big = 0.0
        for k in range(ORDER, 0, -1):
            big = big * h + abs(get(c, at(U1, k)))
        if abs(get(c, at(U1, 0))) + big * h <= uf:
            return h
        h *= 0.5
    return h


@njit(cache=True, _nrt=False)
def expand(prm, c, t, x0, v0, sig, p10, q10, p20, q20, H):
    """Every series at time t from the state (x0, v0) and the variational columns, in the
    scaled time sigma = u / H: the k-th coefficient held is a_k H^k.  H = 1 (the plain
    coefficients) but for a real Stribeck shape (``scaled_law``), where the coefficients
    near a slip's start grow like (1/t)^k and would overflow unscaled.  The law's
    recurrences are homogeneous in the scaling (Cauchy products, powers); the ODE's
    (x_{k+1} = v_k / (k+1), ...) take the factor H."""
    lam = prm[LAM]
    xv = prm[XV]
    forcing_series(prm, c, t, H)
    put(c, at(X, 0), x0)
    put(c, at(V, 0), v0)
    put(c, at(P1, 0), p10)
    put(c, at(Q1, 0), q10)
    put(c, at(P2, 0), p20)
    put(c, at(Q2, 0), q20)
    for k in range(N1):
        vk = get(c, at(V, k))
        put(c, at(S, k), sig * (vk - xv) if k == 0 else sig * vk)
        law_terms(prm, c, k)
        if k == ORDER:
            break
        r = 1.0 / (k + 1)
        put(c, at(X, k + 1), vk * r * H)
        put(c, at(V, k + 1), (-lam * vk - get(c, at(X, k)) - sig * get(c, at(MU, k))
                              + get(c, at(FF, k))) * r * H)
        for pp, qq in ((P1, Q1), (P2, Q2)):
            cq = cauchy(c, D, qq, k, 0) + lam * get(c, at(qq, k))
            put(c, at(pp, k + 1), get(c, at(qq, k)) * r * H)
            put(c, at(qq, k + 1), -(cq + get(c, at(pp, k))) * r * H)


@njit(cache=True, _nrt=False)
def step_size(prm, c):
    """Jorba & Zou's step: the last two terms of each scaled series at most TOL; for
    Stribeck also the exponent's bound (``exponent_step``)."""
    h = math.inf
    for ser in (X, V, P1, Q1, P2, Q2):
        scale = max(abs(get(c, at(ser, 0))), 1.0)
        for j in (ORDER - 1, ORDER):
            a = abs(get(c, at(ser, j)))
            if a > 0.0:
                h = min(h, (TOL * scale / a) ** (1.0 / j))
    if prm[LAW] != RATIONAL:
        if not scaled_law(prm):
            h = exponent_step(c, U1 + int(prm[LP2]) - 1, h)
        else:
            if get(c, at(FROZEN, 0)) != 0.0:
                h = frozen_step(prm, c, h)
            else:
                # u^p has a branch point where u = 0 (the next return to belt speed, or a
                # complex zero): its series converges only inside the largest disc where
                # u != 0, and the terms kept do not show it (x, v feel u^p through
                # e^{-u^p}, negligible where u^p is large, so their terms allow long steps).
                # Keep |u - u_0| <= u_0 / 2 on the step: u^p analytic there, its series
                # convergent beyond the step.
                h = majorant_step(c, U1, h, 0.5 * get(c, at(U1, 0)))
            h = exponent_step(c, ZP, h)
    return h


@njit(cache=True, inline="always")
def scaled_law(prm):
    """A Stribeck law of a real shape (not 1..4): the power recurrence, scaled series."""
    p = prm[LP2]
    return prm[LAW] == STRIBECK and not (int(p) == p and p <= 4.0)


@njit(cache=True, _nrt=False)
def exponent_step(c, z, h):
    """h cut so that the exponent z of e = exp(-z) moves by at most
    D(h) = sum_{j>=1} |z_j| h^j <= max(ZMAX, z_0 - ZCUT) on the step.

    Why: the coefficients of e are e^{-z_0} (dz)^k / k!-like; where z falls by far more
    than the order over a step (a fast slip back from s >> vs), the last two terms are
    still tiny (e^{-z_0}) and say nothing of the terms near k ~ dz that bring e up to
    e^{-z(h)}: the step rule above would take that step and miss its truncation error.
    With dz <= ZMAX = 2 the terms beyond ORDER are below 2^27/27! ~ 1e-20 of e's largest
    value on the step; with dz <= z_0 - ZCUT, e and its partial sums stay below
    e^{-ZCUT} = 4e-18 on the whole step (negligible in mu).  D is convex and increasing in
    h, so Newton's method from above converges to the largest allowed h from the right (stopped within 0.1 %).
    """
    return majorant_step(c, z, h, max(ZMAX, get(c, at(z, 0)) - ZCUT))


@njit(cache=True, _nrt=False)
def majorant_step(c, z, h, allowed):
    """h cut so that D(h) = sum_{j>=1} |z_j| h^j <= allowed (``exponent_step``)."""
    if not math.isfinite(h):
        h = 1.0
    for it in range(60):
        d = 0.0
        dd = 0.0
        for j in range(ORDER, 0, -1):
            dd = dd * h + j * abs(get(c, at(z, j)))
            d = d * h + abs(get(c, at(z, j)))
        d *= h
        if d <= 1.001 * allowed:
            return h
        h -= (d - allowed) / dd
    return h


@njit(cache=True, inline="always")
def poly(c, ser, u, m):
    """(sum_{k>=m} a_k u^(k-m), its derivative in u) by Horner's rule."""
    p = 0.0
    dp = 0.0
    for k in range(ORDER, m - 1, -1):
        dp = dp * u + p
        p = p * u + get(c, at(ser, k))
    return p, dp


@njit(cache=True, inline="always")
def deriv(c, ser, u, d):
    """d-th derivative of series ser at u (d = 0..3)."""
    p = 0.0
    for k in range(ORDER, d - 1, -1):
        f = 1.0
        for i in range(d):
            f *= k - i
        p = p * u + f * get(c, at(ser, k))
    return p


@njit(cache=True, _nrt=False)
def first_root(c, h, m, tolg):
    """First root of g = S's polynomial on [0, h] (g(u)/u^m with m leading terms dropped).

    Returns (found, u): found = True and the root, or False and the end of the part of
    [0, h] where g > 0 is proved (h, or less after MAX_WALK safe steps).
    """
    b2 = 0.0
    hp = 1.0
    for k in range(m + 2, ORDER + 1):
        b2 += (k - m) * (k - m - 1) * abs(get(c, at(S, k))) * hp
        hp *= h
    u = 0.0
    for it in range(MAX_WALK):
        g, gp = poly(c, S, u, m)
        if not (math.isfinite(g) and math.isfinite(gp)):
            return False, u
        if g <= tolg and (gp <= 0.0 or g < 0.0):
            return True, polish(c, u, h)
        du = safe_step(max(g - tolg, 0.0), gp, b2)
        if u + du >= h:
            return False, h
        if u + du == u:
            return True, polish(c, u, h)
        u += du
    return False, u


@njit(cache=True, _nrt=False)
def polish(c, u, h):
    """Newton's method on g from u (below the first root, g falling), kept in [u, h]."""
    r = u
    for it in range(8):
        g, gp = poly(c, S, r, 0)
        if gp >= 0.0:
            break
        dr = -g / gp
        r = min(max(r + dr, u), h)
        if abs(dr) <= 4.0 * EPS * max(r, 1.0):
            break
    return r


@njit(cache=True, _nrt=False)
def law_slip_search(prm, t0, x0, v0, sig, s_max, max_steps):
    """First time s in (0, s_max] at which x' = x_v during a slip of a law with no closed
    form (series method above): the entry next_event takes in place of events.slip_search.

    Returns (outcome, s, x, v, acc, a11, a12, a21, a22, acc0, steps, F', F'', F''') with the
    state at s (v = x_v exactly at a root), acc = x'' there, the variational matrix
    [[a11, a12], [a21, a22]] from the start to s, acc0 = x'' at the start and the forcing's
    derivatives at s (the stick that starts there takes them over).
    """
    c = scratch(SIZE)
    xv = prm[XV]
    s = 0.0
    x, v = x0, v0
    p1, q1, p2, q2 = 1.0, 0.0, 0.0, 1.0
    acc0 = math.nan
    scaled = scaled_law(prm)
    custom = prm[LAW] == CUSTOM  # DOP853's dense output (custom_law.py) in place of a series
    tail = DENSE_TOL if custom else 2.0 * TOL
    h_next = FIRST_STEP
    H = 1.0                      # the time scale of the coefficients (expand): the last step
    for step in range(max_steps):
        if custom:
            # s_max = s (a state asked at the segment's start): a step of FIRST_STEP, read
            # at its start only (h = 0 below), so that H > 0
            H, h_next, ok = custom_step(prm, c, t0 + s, x, v, sig, p1, q1, p2, q2, h_next,
                                        s_max - s if s_max > s else FIRST_STEP)
            if not ok:
                return NONFINITE, s, x, v, math.nan, p1, p2, q1, q2, acc0, step, 0.0, 0.0, 0.0
            h = min(1.0, max(s_max - s, 0.0) / H)           # the whole step, scaled
        else:
            expand(prm, c, t0 + s, x, v, sig, p1, q1, p2, q2, H)
            h = min(step_size(prm, c) * H, s_max - s) / H   # in the scaled time
        if step == 0:
            acc0 = get(c, at(V, 1)) / H
        g0 = get(c, at(S, 0))
        scale = abs(v) + abs(xv) + abs(x) + prm[XFS] + abs(get(c, at(FF, 0)))
        tolg = ROUND * scale + tail * max(abs(v), 1.0)
        m = 0
        if g0 <= tolg:
            # at belt speed: drop the terms at rounding level (g, then g' = x'')
            m = 1
            if abs(get(c, at(S, 1))) <= 64.0 * ROUND * scale * H:
                m = 2
            if get(c, at(S, m)) <= 0.0:
                m = 0                    # it goes back at once: the root is here
        if not math.isfinite(g0):
            return NONFINITE, s, x, v, math.nan, p1, p2, q1, q2, acc0, step, 0.0, 0.0, 0.0
        # first_root walks on g(sigma)/sigma^m, whose coefficients are H^m times those in
        # u: its allowance scales so (H = 1 for the plain series)
        found, u = ((True, 0.0) if (m == 0 and g0 <= tolg)
                    else first_root(c, h, m, tolg * H ** m))
        if custom and found and u > 0.0:
            H = land(prm, c, t0 + s, x, v, sig, p1, q1, p2, q2, u * H)
            u = 1.0
        x = deriv(c, X, u, 0)
        v = deriv(c, V, u, 0)
        p1, q1 = deriv(c, P1, u, 0), deriv(c, Q1, u, 0)
        p2, q2 = deriv(c, P2, u, 0), deriv(c, Q2, u, 0)
        s += u * H
        if found or s >= s_max:
            acc = deriv(c, V, u, 1) / H
            f1 = deriv(c, FF, u, 1) / H
            f2 = deriv(c, FF, u, 2) / (H * H)
            f3 = deriv(c, FF, u, 3) / (H * H * H)
            if found:
                return FOUND, s, x, xv, acc, p1, p2, q1, q2, acc0, step + 1, f1, f2, f3
            return REACHED, s, x, v, acc, p1, p2, q1, q2, acc0, step + 1, f1, f2, f3
        if scaled and u > 0.0:
            H = min(1.0, u * H)
    return (STEP_LIMIT, s, x, v, math.nan, p1, p2, q1, q2, acc0, max_steps, 0.0, 0.0, 0.0)



@njit(cache=True, _nrt=False)
def series_step(prm, t, x, v, sig, out):
    """One step of the series method from (t, x, v) in direction sig, as a slip's first
    step (identity variational columns, H = 1): the coefficients of X and V into out[0],
    out[1] (N1 each) and (h, x(h), v(h)) evaluated as law_slip_search does.  For the
    interval verification of a step (``core/interval/series_step.py``)."""
    c = scratch(SIZE)
    expand(prm, c, t, x, v, sig, 1.0, 0.0, 0.0, 1.0, 1.0)
    h = step_size(prm, c)
    for k in range(N1):
        out[0, k] = get(c, at(X, k))
        out[1, k] = get(c, at(V, k))
    return h, deriv(c, X, h, 0), deriv(c, V, h, 0)
