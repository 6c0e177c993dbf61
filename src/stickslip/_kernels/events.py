"""Event detection that cannot miss a switching event.

Every switching function g (relative velocity during slip, distance of the needed friction
from +-x_fs during stick) is kept non-negative on the current segment.  At a point where g,
g' are known and g'' >= -b on the step, Taylor's theorem gives

    g(s + h) >= g + g' h - b h^2 / 2,

so g has no zero before the smallest positive root of the right-hand side:

    h_safe = 2 g / (-g' + sqrt(g'^2 + 2 b g))      (written without cancellation).

Stepping by h_safe can never jump over a root, two close roots included, and a tangency
(grazing) is either reached (g falls below the rounding level with g' <= 0) or passed
(g' turns positive).  b comes from the closed form, never from a sampling step: the global
bound B of |g''| (``closed_form.slip_bounds``; F'' bound during stick) or, on a window of
length w, b = B3 w - g''(s) with B3 a bound of |g'''| (``window_step``): near a root the
step then converges like Newton's method with the true curvature.

Fewer evaluations per event come from three proofs that need no extra evaluation:

* look-ahead (``look_ahead``, ``back_reach``): the next evaluation is placed beyond the safe
  step, at the root of the Taylor model g + g' u + g'' u^2/2 or LOOK safe steps away.  The
  same bound taken backwards from that point p proves g > 0 on [p - w, p]; with the forward
  step that covers the whole stretch, and the point is kept.  If p overshot the root, the
  backward bound still places the first root in [p - u1, p] and the search restarts at
  p - u1, proved root-free up to it;
* the certificate (``certified``): once |g'''| r^3 <= 3 eps |g'| at the root r of the
  Taylor model, the first root is within rounding of r and the state is carried there to
  second order, without a further evaluation;
* the fast harmonic bounded apart (``slip_split_step``, ``stick_split_step``): where one
  harmonic f of high frequency (``layout.fast_harmonic``) dominates the curvature bound, g is
  split as g_r + g_f with |g_f| <= A for ever (A = |a| beta Omega of its steady velocity
  during slip, |a| during stick), and g(s + u) >= g_r(s) - A + g_r'(s) u - b_r u^2/2 with b_r
  the curvature bound without f.  Away from the threshold that step is many times the one of
  the full curvature; the longer of the two proofs is kept (no evaluation of its own: the
  phase of f comes with every evaluation, ``closed_form.forced_terms``);
* carried starts: a stick starts where a slip ended, with F ... F''' carried from the slip's
  root; a slip starts at a breakaway with the steady response and F carried from the stick's
  root (``carry_forcing``, ``carry_breakaway``).  Neither segment start is evaluated again.

Every search is bounded by a step count and reports why it stopped.
"""

import math

from numba import njit

from .closed_form import (NO_FWD, forced_response, slip_bounds, slip_eval, slip_setup,
                          slip_state, stick_eval)
from .layout import (AMP, BETA, BP3, CA3, COSTH, F2SUM, F3SUM, F4SUM, FSUM, HEAD, HLAM, KAPPA,
                     KFAST, KRES, LAM, OM, PER_HI, SINTH, STRIDE, VP, XFK, XFS, XV)

# search outcomes
FOUND = 0        # a root of the switching function
REACHED = 1      # reached s_max without a root
PERM_SLIP = 2    # proved: slip never reaches belt speed again
PERM_STICK = 3   # proved: the needed friction never reaches x_fs again
STEP_LIMIT = 4   # gave up after max_steps steps (should not happen; reported, never hidden)
NONFINITE = 5    # a NaN or inf appeared (reported, never hidden)

EPS = 2.220446049250313e-16
# rounding level of a switching function relative to its scale; small enough that a
# graze missed or touched by 1e-14 is still told apart at unit scale
ROUND = 4.0 * EPS
# window of the curvature-based step: this many times the last step
GROW = 2.0
# look-ahead point: at most LOOK safe steps away
LOOK = 1.5
# look-ahead from a slip start: this many times the (half-bound) leaving step
LEAVE = 3.0


@njit(cache=True, inline="always")
def safe_step(g, gp, b):
    """Largest h with g + gp h - b h^2/2 > 0 on [0, h) (g >= 0)."""
    if gp >= 0.0:
        if b <= 0.0:
            return math.inf
        return (gp + math.sqrt(gp * gp + 2.0 * b * g)) / b
    den = -gp + math.sqrt(gp * gp + 2.0 * b * g)
    return 2.0 * g / den if den > 0.0 else 0.0


@njit(cache=True, inline="always")
def window_step(g, gp, gpp, b2, b3, wnd):
    """A safe step that uses the curvature at the point itself, within a window wnd.

    With |g'''| <= b3, g''(s + u) >= gpp - b3 u >= gpp - b3 wnd on [0, wnd], so the
    quadratic lower bound holds on the window with b = b3 wnd - gpp when that is below the
    global bound b2 of |g''|.  Near a root b -> max(-g'', 0): the step converges like
    Newton's method with the true curvature, not its global bound.  gpp must already carry
    its rounding allowance (lowered by it).
    """
    b = b3 * wnd - gpp
    if b < b2:
        return min(safe_step(g, gp, max(b, 0.0)), wnd)
    return safe_step(g, gp, b2)


@njit(cache=True, inline="always")
def look_ahead(g, gp, gpp, h):
    """Where to look beyond the safe step h: LOOK h, or the root of the Taylor model
    g + gp u + gpp u^2/2 where it comes first; 0 where that root is within h (the safe step
    lands close to it anyway).  Only a guess: nothing is trusted before ``back_reach``.
    """
    u = LOOK * h
    if g + u * (gp + 0.5 * gpp * u) > 0.0:
        return u
    if g + h * (gp + 0.5 * gpp * h) <= 0.0:
        return 0.0
    disc = max(gp * gp - 2.0 * gpp * g, 0.0)
    if gp < 0.0:
        return 2.0 * g / (-gp + math.sqrt(disc))
    return (gp + math.sqrt(disc)) / -gpp     # gp >= 0: the model turns down, gpp < 0


@njit(cache=True, inline="always")
def back_reach(g, gp, gpp, b2, b3, w, tol):
    """What g, g', g'' at a look-ahead point p prove about [p - w, p] (bounds as in window_step).

    Looking back from p, g(p - u) >= L(u) = g - gp u - b u^2/2, b = min(b3 w - gpp, b2).
    L is concave, so L(w) > tol (above the rounding level) proves L > 0 on [0, w] when
    g > 0.  Returns -1 when nothing is proved, else the smaller root u1 of L clipped to 0:
    0 means g > 0 on [p - w, p) (a g within rounding of 0 is a root at p), u1 > 0 that
    g > 0 on [p - w, p - u1) and the first root after p - w lies in [p - u1, p] (p overshot).
    """
    b = max(min(b3 * w - gpp, b2), 0.0)
    a = -gp
    if g + w * (a - 0.5 * b * w) <= tol:
        # a root at p to rounding, with a stretch before it too short for g to change
        # beyond rounding, is that root (the case of a look-ahead just past a safe step
        # that had already converged)
        return 0.0 if abs(g) <= tol and a > 0.0 and a * w <= tol else -1.0
    if g >= -tol:
        return 0.0
    # L(0) < 0 < L(w): one root in between (a > 0)
    return -2.0 * g / (a + math.sqrt(a * a + 2.0 * b * g))


@njit(cache=True, inline="always")
def pair_step(da, ga, ba, db, gb, bb):
    """min(safe_step(da, ga, ba), safe_step(db, gb, bb)), one square root when it can.

    The farther function needs no square root when it stays clearly positive over the
    nearer one's step h: d + g u - b u^2/2 >= d - |g| h - b h^2/2 > 0 on [0, h].
    """
    if da > db:
        da, ga, ba, db, gb, bb = db, gb, bb, da, ga, ba
    h = safe_step(da, ga, ba)
    if h < math.inf and db - abs(gb) * h - 0.5 * bb * h * h > 0.0:
        return h
    return min(h, safe_step(db, gb, bb))


@njit(cache=True, inline="always")
def slip_split_step(prm, sig, g, gp, b3, cf, sf, tol):
    """A safe step of the slip function g = sig (x' - x_v) with the fast harmonic f bounded
    apart (0 where it proves nothing; cf + i sf its phase at s, ``closed_form.forced_terms``).

    g = g_r + g_f with g_f = sig v_f, v_f = -a beta Omega sin(alpha - theta) its steady
    velocity, so |g_f| <= A = |a| beta Omega for ever, and |g_r''| <= b3 - A Omega^2 (b3 of
    ``slip_bounds`` is a sum of the parts' bounds, A Omega^2 the part of f).  Hence
    g(s + u) >= g_r(s) - A + g_r'(s) u - b_r u^2/2 on [0, cap]: a fast harmonic of small
    velocity no longer limits the step by its large curvature.  tol (the rounding level of
    g) is taken off g_r - A, ROUND b3 is added to b_r.
    """
    kf = int(prm[KFAST])
    if kf < 0 or math.isnan(cf):
        return 0.0
    o = HEAD + STRIDE * kf
    om = prm[o + OM]
    ab = prm[o + AMP] * prm[o + BETA]
    ct = prm[o + COSTH]
    st = prm[o + SINTH]
    vf = -ab * om * (sf * ct - cf * st)
    af = -ab * om * om * (cf * ct + sf * st)
    A = abs(ab) * om
    d = g - sig * vf - A * (1.0 + ROUND) - tol
    if not d > 0.0:
        return 0.0
    return safe_step(d, gp - sig * af, b3 * (1.0 + ROUND) - A * om * om)


@njit(cache=True, inline="always")
def stick_split_step(prm, dp, dm, G1, cf, sf, tol):
    """A safe step of both stick thresholds dp = x_fs - G, dm = x_fs + G with the fast
    harmonic f bounded apart (0 where it proves nothing), as ``slip_split_step``.

    G = G_r + F_f with F_f = a cos(alpha_f), |F_f| <= |a|, |G_r''| <= F2SUM - |a| Omega^2, so
    dp(s + u) >= dp(s) + F_f(s) - |a| - G_r'(s) u - b_r u^2/2 and likewise for dm.
    """
    kf = int(prm[KFAST])
    if kf < 0 or math.isnan(cf):
        return 0.0
    o = HEAD + STRIDE * kf
    a = prm[o + AMP]
    om = prm[o + OM]
    ff = a * cf
    slope = G1 + a * om * sf              # G_r' = G' - F_f'
    A = abs(a) * (1.0 + ROUND) + tol
    dpr = dp + ff - A
    dmr = dm - ff - A
    if not (dpr > 0.0 and dmr > 0.0):
        return 0.0
    b = prm[F2SUM] * (1.0 + ROUND) - abs(a) * om * om
    return pair_step(dpr, -slope, b, dmr, slope, b)


@njit(cache=True, inline="always")
def certified(g, gp, gpp, bc):
    """Root r of the Taylor model g + gp u + gpp u^2/2 if it is the first root of g to
    rounding, else -1.

    With |g'''| <= bc the model is off by at most bc u^3/6, and where |gpp| r <= |g'|/2 the
    slope stays above |g'|/2, so the first root lies within bc r^3/(3 |g'|) of r: accepted
    when that is below eps.  bc also bounds the third-order terms dropped when the state is
    carried from s to s + r to second order, so no further evaluation is needed.
    """
    a = -gp
    if not a > 0.0:
        return -1.0
    # an accepted r is >= 0.8 g/a: reject cheaply, without the square root
    if bc * g * g * g > 6.0 * EPS * a * a * a * a:
        return -1.0
    disc = a * a - 2.0 * gpp * g
    if disc < 0.0:
        return -1.0
    r = 2.0 * g / (a + math.sqrt(disc))
    if abs(gpp) * r <= 0.5 * a and bc * r * r * r <= 3.0 * EPS * a:
        return r
    return -1.0


@njit(cache=True, inline="always")
def leaving_step(gp, gpp, b3):
    """A first step away from a root at s = 0 when the function leaves it (g = 0).

    Uses g(h) >= gp h + gpp h^2/2 - b3 h^3/6 and takes half the first positive root of the
    right-hand side, so that g at the new point is clearly above the rounding level.
    """
    c2 = 0.5 * gpp
    c3 = b3 / 6.0
    if c3 <= 0.0:
        return math.inf
    # root of gp + c2 h - c3 h^2 = 0
    disc = c2 * c2 + 4.0 * c3 * gp
    if disc < 0.0:
        return 0.0
    return 0.5 * (c2 + math.sqrt(disc)) / (2.0 * c3)


@njit(cache=True, _nrt=False)
def steady_margin(prm, sig):
    """Rigorous lower bound of sigma (v_p(t) - x_v) over one forcing period.

    v_p is the steady velocity of the standard harmonics.  Sampled on a grid of spacing h, a
    function with |f''| <= B lies at most B h^2 / 8 below the chord between two samples.
    """
    per = prm[PER_HI]
    b = prm[BP3]
    n = 256
    if b > 0.0:
        n = max(n, min(200000, int(per * math.sqrt(b / (8.0 * 1e-6))) + 1))
    h = per / n
    lo = math.inf
    for i in range(n):
        xp, vp, f0, f1, f2, f3 = forced_response(prm, i * h)
        lo = min(lo, sig * (vp - prm[XV]))
    return lo - b * h * h / 8.0


@njit(cache=True, inline="always")
def carry_forcing(ds, f1, f2, f3):
    """(F', F'', F''') carried ds ahead to second order in ds (the next stick starts there)."""
    return f1 + ds * (f2 + 0.5 * ds * f3), f2 + ds * f3, f3


@njit(cache=True, inline="always")
def carry_breakaway(prm, ds, xp, vp, f0, f1, f2, f3):
    """fwd = (xp, vp, F, F', F'', F''') carried ds ahead: the slip that starts at a breakaway
    there needs no evaluation of its own.

    The steady response obeys xp'' + lam xp' + xp = F (every harmonic standard), which gives
    its higher derivatives; xp to fourth order, vp to third, F to third.  Not carried (xp =
    nan) where xp is not known or one harmonic is kept in resonant form.
    """
    if prm[KRES] >= 0 or math.isnan(xp):
        return NO_FWD
    lam = prm[LAM]
    ap = f0 - xp - lam * vp
    jp = f1 - vp - lam * ap
    sp = f2 - ap - lam * jp
    F1, F2, F3 = carry_forcing(ds, f1, f2, f3)
    return (xp + ds * (vp + ds * (0.5 * ap + ds * (jp / 6.0 + ds * sp / 24.0))),
            vp + ds * (ap + ds * (0.5 * jp + ds * sp / 6.0)),
            f0 + ds * (f1 + ds * (0.5 * f2 + ds * f3 / 6.0)), F1, F2, F3)


@njit(cache=True, inline="always")
def carry_slip(prm, ds, x, v, acc, ec, eS, f1, f2):
    """(x, v, acc, ec, eS) carried from a slip point to the root ds ahead (v = x_v there).

    x to third order; acc from the equation of motion at the root with F to second order,
    acc(s + ds) = acc + lam (v - x_v) - dx + F' ds + F'' ds^2/2; the free transition
    (ec, eS) to second order along its own linear equation.
    """
    lam = prm[LAM]
    hl = prm[HLAM]
    kappa = prm[KAPPA]
    x3 = -lam * acc - v + f1
    dx = ds * (v + ds * (0.5 * acc + ds * x3 / 6.0))
    acc_r = acc + lam * (v - prm[XV]) - dx + ds * (f1 + 0.5 * ds * f2)
    c1 = -(hl * ec + kappa * eS)
    s1 = ec - hl * eS
    c2 = -(hl * c1 + kappa * s1)
    s2 = c1 - hl * s1
    return (x + dx, prm[XV], acc_r, ec + ds * (c1 + 0.5 * ds * c2),
            eS + ds * (s1 + 0.5 * ds * s2))


@njit(cache=True, inline="always")
def slip_curvature(prm, sig, v, acc, f1):
    """g'' of the slip switching function g = sig (x' - x_v), from the equation of motion
    (x''' = -lam x'' - x' + F'), and the same lowered by its rounding allowance (what the
    lower bounds take)."""
    lam_acc = prm[LAM] * acc
    gpp = sig * (-lam_acc - v + f1)
    return gpp, gpp - ROUND * (abs(lam_acc) + abs(v) + abs(f1))


@njit(cache=True, _nrt=False, inline="always")
def slip_look(prm, t0, sig, X, V, c0, s0, s, u, cov, b3, b4, tol):
    """Evaluate the slip at the look-ahead point s + u and try to prove g > 0 up to it.

    [s, s + cov) is already proved; the bounds b3, b4 hold on [s, s + cap].  Returns
    (u_kept, evaluations, state): u_kept = u, or less when u overshot the root (the state
    is then re-evaluated at the proved point just before it), or -1 when nothing is proved.
    """
    q = slip_eval(prm, t0, sig, X, V, c0, s0, s + u)
    gppq = slip_curvature(prm, sig, q[1], q[2], q[7])[1]
    lo = back_reach(sig * (q[1] - prm[XV]), sig * q[2], gppq, b3, b4, u - cov, tol)
    if lo > 0.0:
        u -= lo
        return u, 2, slip_eval(prm, t0, sig, X, V, c0, s0, s + u)
    return (u if lo == 0.0 else -1.0), 1, q


@njit(cache=True, _nrt=False)
def slip_search(prm, t0, x0, v0, sig, s_max, max_steps, fwd):
    """First time s in (0, s_max] at which x' = x_v during slip in direction sig.

    Returns (outcome, s, x, v, acc, ec, eS, acc0, steps, F', F'', F'''): the state at s (at the
    root v = x_v exactly), the free transition (ec, eS) at s and the acceleration acc0 at the
    start, both needed by the map derivative, and the forcing's derivatives at s (a stick
    that starts there needs no evaluation of its own).  fwd: the start's steady response
    and forcing if known (``closed_form.NO_FWD``); steps counts every evaluation.
    """
    xv = prm[XV]
    X, V, c0, s0, f0, f1, f2, f3, extra = slip_setup(prm, t0, x0, v0, sig, fwd)
    # the state at s = 0 is the start itself (free transition = identity, resonant part 0)
    x, v, ec, eS, nh, nr = x0, v0, 1.0, 0.0, math.sqrt(X * X + V * V), 0.0
    cf = sf = math.nan           # the fast harmonic's phase: known from the first evaluation
    acc = -prm[LAM] * v - x - sig * prm[XFK] + f0
    acc0 = acc
    g = sig * (v - xv)
    gp = sig * acc
    scale = abs(xv) + abs(v) + nh + prm[VP] + nr
    tol = ROUND * scale
    # the resonant part's bound holds for steps up to cap; the others for any step
    cap = math.pi if prm[KRES] >= 0 else math.inf
    margin = -sig * xv - prm[VP]        # crude steady margin, refined below if needed
    refined = False
    undamped = prm[LAM] == 0.0
    s = 0.0
    h = 0.0
    wnd = math.inf
    if g <= tol:
        # leaving the belt speed (after a breakaway or a reversal)
        b3, b4 = slip_bounds(prm, nh, nr, cap)
        gpp = slip_curvature(prm, sig, v, acc, f1)[0]
        h = min(leaving_step(gp, gpp, b4), cap)
        bounded = h > 0.0
        if not bounded:
            h = 1e-9 * (1.0 + abs(t0))
        # the cubic bound behind that step stays positive up to twice it: look beyond
        # (not past a fallback step, which no bound covers)
        u = LEAVE * h
        if bounded and u <= cap and s + u < s_max:
            u, n, q = slip_look(prm, t0, sig, X, V, c0, s0, s, u, 1.9 * h, b3, b4, tol)
            extra += n
            if u >= 0.0:
                s = u
                wnd = GROW * u
                x, v, acc, ec, eS, nh, nr, f1, f2, f3, cf, sf = q
                g = sig * (v - xv)
                gp = sig * acc
                h = -1.0
    else:
        h = -1.0
    for step in range(max_steps):
        if h < 0.0:
            # test the current point, then choose the next step
            if not (math.isfinite(g) and math.isfinite(gp)):
                return NONFINITE, s, x, v, acc, ec, eS, acc0, step + extra, f1, f2, f3
            if g < 0.0 or (g <= tol and gp <= 0.0):
                # polish: the residual g/|g'| is a few ulps, or more at a shallow crossing,
                # so the state is carried there consistently (the next stick starts from it)
                ds = g / -gp if gp < 0.0 else 0.0
                x, v, acc, ec, eS = carry_slip(prm, ds, x, v, acc, ec, eS, f1, f2)
                F1, F2, F3 = carry_forcing(ds, f1, f2, f3)
                return FOUND, s + ds, x, v, acc, ec, eS, acc0, step + extra, F1, F2, F3
            # a proof needs a margin above the rounding level of nh (exact tangency: R = margin)
            if prm[KRES] < 0 and margin > 0.0 and nh < margin - tol:
                return PERM_SLIP, s, x, v, acc, ec, eS, acc0, step + extra, f1, f2, f3
            if (step == 256 and not undamped and not refined and prm[KRES] < 0):
                margin = steady_margin(prm, sig)
                refined = True
            b3, b4 = slip_bounds(prm, nh, nr, cap)
            gpp0, gpp = slip_curvature(prm, sig, v, acc, f1)
            if gp < 0.0:
                # approaching a root: the window need not reach far beyond it
                wnd = min(wnd, GROW * g / -gp)
            h = min(window_step(g, gp, gpp, b3, b4, wnd), cap)
            # b4 bounds g''', F3SUM the third-order terms of the carried acc, CA3 those of
            # the carried (ec, eS)
            ds = certified(g, gp, gpp0, max(max(b4, prm[F3SUM]), prm[CA3]))
            if ds >= 0.0 and s + ds <= s_max:
                x, v, acc, ec, eS = carry_slip(prm, ds, x, v, acc, ec, eS, f1, f2)
                F1, F2, F3 = carry_forcing(ds, f1, f2, f3)
                return FOUND, s + ds, x, v, acc, ec, eS, acc0, step + extra, F1, F2, F3
            # look ahead: a point p beyond the safe step, kept if g > 0 up to it is proved
            # from both ends (the bounds at s hold on [s, s + cap]); the step with the fast
            # harmonic bounded apart proves [s, s + hs): the longer proof is kept, and no
            # look-ahead is tried where it reaches p
            u = look_ahead(g, gp, gpp, h)
            hs = slip_split_step(prm, sig, g, gp, b3, cf, sf, tol)
            h = max(h, min(hs, cap))
            if u > h and u <= cap and s + u < s_max:
                u, n, q = slip_look(prm, t0, sig, X, V, c0, s0, s, u, h, b3, b4, tol)
                if u >= 0.0:
                    extra += n - 1
                    s += u
                    wnd = GROW * u
                    x, v, acc, ec, eS, nh, nr, f1, f2, f3, cf, sf = q
                    g = sig * (v - xv)
                    gp = sig * acc
                    h = -1.0
                    continue
                extra += n
        if s + h >= s_max:
            h = s_max - s
            s = s_max
            x, v, acc, ec, eS, nh, nr, f1, f2, f3 = slip_state(prm, t0, sig, X, V, c0, s0, s)
            return REACHED, s, x, v, acc, ec, eS, acc0, step + extra, f1, f2, f3
        if t0 + (s + h) == t0 + s and step > 0:
            # the safe step is below the resolution of time: the root is here
            return FOUND, s, x, xv, acc, ec, eS, acc0, step + extra, f1, f2, f3
        s += h
        wnd = GROW * h
        x, v, acc, ec, eS, nh, nr, f1, f2, f3, cf, sf = slip_eval(prm, t0, sig, X, V, c0, s0,
                                                                   s)
        g = sig * (v - xv)
        gp = sig * acc
        h = -1.0
    return STEP_LIMIT, s, x, v, acc, ec, eS, acc0, max_steps + extra, f1, f2, f3


@njit(cache=True, _nrt=False)
def stick_search(prm, t0, x0, s_max, max_steps, fwd):
    """First time s in [0, s_max] at which |G| = x_fs while stuck (eq. 14).

    fwd: F ... F''' at the start when known (carried from the slip that ended there,
    ``closed_form.NO_FWD``).  Returns (outcome, s, x, direction, G', F', steps, fwd):
    direction = sgn G is the slip direction entered; G' and F' at the breakaway feed the map
    derivative; steps counts the evaluations, the start's included; fwd carries the values
    at the breakaway on to the slip.  With x_v = 0 the needed friction is periodic, so one
    period without a breakaway proves permanent stick.
    """
    xv = prm[XV]
    xfs = prm[XFS]
    per = prm[PER_HI]
    b = prm[F2SUM]
    extra = 0
    if math.isnan(fwd[2]):
        G, G1, f0, f1, f2, f3, xp, vp, cf, sf = stick_eval(prm, t0, x0)
        extra = 1
    else:
        xp, vp, f0, f1, f2, f3 = fwd
        G, G1 = -prm[LAM] * xv - x0 + f0, -xv + f1
        cf = sf = math.nan       # the fast harmonic's phase: known from the first evaluation
    if xv == 0.0 and abs(x0) + prm[FSUM] < xfs:
        return PERM_STICK, 0.0, x0, 0, G1, f1, extra, NO_FWD
    scale = xfs + abs(prm[LAM] * xv) + abs(x0) + prm[FSUM]
    tol = ROUND * scale
    s = 0.0
    x = x0
    wnd = math.inf
    # distances to the two breakaway thresholds, both kept >= 0
    for step in range(max_steps):
        if not (math.isfinite(G) and math.isfinite(G1)):
            return NONFINITE, s, x, 0, G1, f1, step + extra, NO_FWD
        dp = xfs - G
        dm = xfs + G
        if step == 0:
            # at the start a root counts only if the mass is pushed out of the stick band
            if dp <= tol and (-G1 < 0.0 or (G1 == 0.0 and -f2 < 0.0)):
                return (FOUND, s, x, 1, G1, f1, step + extra,
                        carry_breakaway(prm, 0.0, xp, vp, f0, f1, f2, f3))
            if dm <= tol and (G1 < 0.0 or (G1 == 0.0 and f2 < 0.0)):
                return (FOUND, s, x, -1, G1, f1, step + extra,
                        carry_breakaway(prm, 0.0, xp, vp, f0, f1, f2, f3))
        else:
            if dp < 0.0 or (dp <= tol and G1 >= 0.0):
                ds = dp / G1 if G1 > 0.0 else 0.0
                return (FOUND, s + ds, x + xv * ds, 1, G1, f1, step + extra,
                        carry_breakaway(prm, ds, xp, vp, f0, f1, f2, f3))
            if dm < 0.0 or (dm <= tol and G1 <= 0.0):
                ds = dm / -G1 if G1 < 0.0 else 0.0
                return (FOUND, s + ds, x + xv * ds, -1, G1, f1, step + extra,
                        carry_breakaway(prm, ds, xp, vp, f0, f1, f2, f3))
        if xv == 0.0 and s > per:
            return PERM_STICK, s, x, 0, G1, f1, step + extra, NO_FWD
        if dp <= tol or dm <= tol:
            # starting on a threshold and moving inwards
            c = prm[F3SUM]
            if dp <= tol:
                h = leaving_step(-G1, -f2, c)
            else:
                h = leaving_step(G1, f2, c)
            if not h > 0.0:
                h = 1e-9 * (1.0 + abs(t0))
            if dp > tol:
                h = min(h, safe_step(dp, -G1, b))
            if dm > tol:
                h = min(h, safe_step(dm, G1, b))
        else:
            # curvatures -F'' of dp and +F'' of dm bounded on the window as in window_step
            # (|F'''| <= F3SUM), the global bound b where that is smaller
            bw = prm[F3SUM] * wnd + ROUND * b
            if bw - abs(f2) < b:
                h = min(pair_step(dp, -G1, max(min(bw + f2, b), 0.0),
                                  dm, G1, max(min(bw - f2, b), 0.0)), wnd)
            else:
                h = pair_step(dp, -G1, b, dm, G1, b)
            near, slope, dirn = (dp, -G1, 1) if dp < dm else (dm, G1, -1)
            # F3SUM bounds the threshold's third derivative, F4SUM the terms G', F' drop
            ds = certified(near, slope, -dirn * f2, max(prm[F3SUM], prm[F4SUM]))
            if ds >= 0.0 and s + ds <= s_max:
                # breakaway at s + ds; G' and F' carried there to second order
                dG = ds * (f2 + 0.5 * ds * f3)
                return (FOUND, s + ds, x0 + xv * (s + ds), dirn, G1 + dG, f1 + dG,
                        step + extra, carry_breakaway(prm, ds, xp, vp, f0, f1, f2, f3))
            # look ahead as in slip_search, both thresholds proved from both ends, and the
            # longer proof of the step with the fast harmonic bounded apart kept
            u = min(look_ahead(dp, -G1, -f2, h), look_ahead(dm, G1, f2, h))
            h = max(h, stick_split_step(prm, dp, dm, G1, cf, sf, tol))
            if u > h and s + u < s_max and (xv != 0.0 or u <= per):
                xq = x0 + xv * (s + u)
                q = stick_eval(prm, t0 + s + u, xq)
                Gq, G1q, f2q = q[0], q[1], q[4]
                tq = ROUND * b
                lp = back_reach(xfs - Gq, -G1q, -f2q - tq, b, prm[F3SUM], u - h, tol)
                lm = back_reach(xfs + Gq, G1q, f2q - tq, b, prm[F3SUM], u - h, tol)
                if lp >= 0.0 and lm >= 0.0:
                    lo = max(lp, lm)
                    if lo > 0.0:
                        # overshot a threshold: restart just before it
                        extra += 1
                        u -= lo
                        xq = x0 + xv * (s + u)
                        q = stick_eval(prm, t0 + s + u, xq)
                    s += u
                    wnd = GROW * u
                    x = xq
                    G, G1, f0, f1, f2, f3, xp, vp, cf, sf = q
                    continue
                extra += 1
        if xv == 0.0:
            h = min(h, per)
        if s + h >= s_max:
            s = s_max
            x = x0 + xv * s
            return REACHED, s, x, 0, G1, f1, step + extra, NO_FWD
        if t0 + (s + h) == t0 + s and step > 0:
            # below the resolution of time: the threshold is reached here
            return (FOUND, s, x, (1 if dp < dm else -1), G1, f1, step + extra,
                    carry_breakaway(prm, 0.0, xp, vp, f0, f1, f2, f3))
        s += h
        wnd = GROW * h
        x = x0 + xv * s
        G, G1, f0, f1, f2, f3, xp, vp, cf, sf = stick_eval(prm, t0 + s, x)
    return STEP_LIMIT, s, x, 0, G1, f1, max_steps + extra, NO_FWD
