"""The event search of the n-DOF engine: exponential-polynomial switching functions.

On one segment (one stick/slip mode, u = time since the segment began) every switching
function is

    g_i(u) = Re sum_j a_ij e^{lam_j u}  +  p_i + l_i u  +  Re sum_h P_ih e^{i w_h u}

(the modal path), or, where the mode's first-order matrix A has (nearly) repeated
eigenvalues, the same with the first sum replaced by L_i . e^{A u} c0 (the safe path:
e^{A u} by scaling and squaring of a Taylor series, no eigenvectors).  Each g_i is kept
non-negative on the segment (the caller flips signs); a zero is an event.

No zero is ever stepped over: with b_i >= |g_i''| on the step, Taylor's theorem gives
g(u + h) >= g + g' h - b h^2 / 2, so g has no zero before that quadratic's positive root
h_safe = 2 g / (-g' + sqrt(g'^2 + 2 b g)).  The bound b is rigorous:

* modal: |d^2/du^2 Re a e^{lam u}| <= |a| |lam|^2 e^{Re lam u}, and Re lam <= 0 for a
  structure with M, K > 0 and C >= 0, so the bound at the current u holds for all later u
  (a mode with Re lam > 0 from rounding is bounded over the window w = 1 / rho);
* harmonics: |P| w^2;  the linear part adds nothing;
* safe path: |L A^2 e^{A (u + s)} c0| <= ||L A^2|| e^{mu s} |e^{A u} c0| for 0 <= s <= w,
  mu = max(0, the logarithmic 2-norm of A), the step capped at w = 1 / ||A||.

A root is bracketed once the upper quadratic g + g' h + b h^2 / 2 reaches zero at h_up:
g decreases on [0, h_up] (g' + b h < 0 there), so its zero there is unique and is the first
event when no other function can vanish before h_up; it is then found by Newton steps
kept inside the bracket, to rounding (``_locate``: the last step is proved by the curvature
bound, not evaluated).  Every loop is bounded (``max_steps``).

Look-ahead (``_reach``; the 1-DOF engine's lever, ``events.back_reach``).  Where a function's
safe step h limits the step, the next evaluation is at u + y, y = min(LOOK h, window,
u_max - u), not at u + h.  b (from u) holds on all of [u, u + window] (the bound list above:
the modal bound for every later u, or over the window; the safe path's over the window),
so Taylor's theorem taken backwards from u + y bounds each g_i below on [u, u + y] by a
concave quadratic; where it is positive back to the end of g_i's own safe step, g_i > 0 on
all of [u, u + y] and the evaluation there is kept as the next point.  Otherwise the search
goes on from the farthest point proved for every function (at least u + h), evaluated
afresh: the backward bound's root where u + y overshot a zero.  For a g with constant
curvature the backward proof covers less than twice the safe step, so LOOK < 2 (1.5: the
fewest evaluations, measured, as in the 1-DOF engine).
"""

import cmath
import math

import numpy as np
from numba import njit

from .codegen import compile_scalar

FOUND = 0       # an event at the returned u, function index returned
NO_EVENT = 1    # none in (0, u_max]
STEP_LIMIT = 2  # max_steps safe steps without reaching u_max or an event

_EPS = 2.220446049250313e-16
# the look-ahead point: at most LOOK safe steps beyond the search's point
LOOK = 1.5


@njit(cache=True, _nrt=False, inline="always")
def _dot(x, y):
    """sum_i x_i y_i, summed in index order: one sum for the CPU and CUDA, which has no
    np.dot.  (The CPU's BLAS dot gave the same bits below 16 terms, i.e. modes with fewer
    than 8 free coordinates; from 16 on it sums in another order.)"""
    s = 0.0
    for i in range(x.size):
        s += x[i] * y[i]
    return s


@njit(cache=True, _nrt=False)
def _matmul(X, Y, out, m):
    """out = X Y (m x m, each stored flat row-major; out distinct from X and Y)."""
    for i in range(m):
        for j in range(m):
            s = 0.0
            for r in range(m):
                s += X[i * m + r] * Y[r * m + j]
            out[i * m + j] = s


@njit(cache=True, _nrt=False)
def expm_times(A, u, c0, out, wk):
    """out = e^{A u} c0 (Taylor series of e^{A u / 2^k} to rounding, squared k times);
    A: m x m stored flat row-major (m = c0.size; flat, as the mode table holds it: CUDA
    has no reshape); wk: scratch of at least 3 m^2 floats (nothing is allocated)."""
    m = c0.size
    nrm = 0.0
    for i in range(m):
        row = 0.0
        for j in range(m):
            row += abs(A[i * m + j])
        nrm = max(nrm, row)
    k = 0
    x = nrm * abs(u)
    while x > 0.5:
        x *= 0.5
        k += 1
    h = u / 2.0 ** k
    E = wk[:m * m]
    T = wk[m * m:2 * m * m]
    W = wk[2 * m * m:3 * m * m]
    for i in range(m):
        for j in range(m):
            E[i * m + j] = 1.0 if i == j else 0.0
            T[i * m + j] = E[i * m + j]
    for term in range(1, 30):
        _matmul(T, A, W, m)
        tmax = 0.0
        emax = 0.0
        for ij in range(m * m):
            T[ij] = W[ij] * (h / term)
            E[ij] += T[ij]
            tmax = max(tmax, abs(T[ij]))
            emax = max(emax, abs(E[ij]))
        if tmax <= 1e-18 * emax:
            break
    for _ in range(k):
        _matmul(E, E, W, m)
        for ij in range(m * m):
            E[ij] = W[ij]
    for i in range(m):
        s = 0.0
        for j in range(m):
            s += E[i * m + j] * c0[j]
        out[i] = s


@njit(cache=True, _nrt=False, inline="always")
def cexp(x):
    """e^x for complex x (cmath.exp: CUDA has no complex np.exp), with e^0 = 1 without a
    call (the same value: exp(0) cos(0) = 1, exp(0) sin(0) = 0); every segment's closed
    form is taken at u = 0 once."""
    if x == 0:
        return 1.0 + 0.0j
    return cmath.exp(x)


@njit(cache=True, _nrt=False, inline="always")
def cis(y):
    """e^{i y} for real y: cmath.exp(i y) without its exp(0) (the same bits: numba's
    cmath.exp(x + i y) is exp(x) cos y + i exp(x) sin y, here with x = 0, and i w u has
    the imaginary part w u exactly); one exp call fewer per harmonic and evaluation."""
    return complex(math.cos(y), math.sin(y))


@njit(cache=True, _nrt=False, inline="always")
def exponentials(u, lam, w, e, eh):
    """e_j = e^{lam_j u} (lam: the modal path's eigenvalues, or none) and eh_h = e^{i w_h u}.
    e^{conj(lam) u} is conj(e^{lam u}) (the same bits: exp of a conjugate is the conjugate),
    taken so for each conjugate pair."""
    for j in range(lam.size):
        if j > 0 and lam[j].real == lam[j - 1].real and lam[j].imag == -lam[j - 1].imag:
            e[j] = e[j - 1].conjugate()
        else:
            e[j] = cexp(lam[j] * u)
    for h in range(w.size):
        eh[h] = cis(w[h] * u)


@njit(cache=True, _nrt=False, inline="always")
def evaluate(u, lam, acoef, p, l, P, w, modal, A, L, LA, c0, z, g, g1, e, eh, wk, i0, i1):
    """g_i(u) and g_i'(u) for the functions i0 <= i < i1; z = e^{A u} c0 on the safe path.
    e, eh: ``exponentials`` at u (sizes lam, w, filled here: the state at an event reads
    them), wk: scratch for ``expm_times``: nothing is allocated."""
    exponentials(u, lam if modal else lam[:0], w, e, eh)
    if modal:
        for i in range(i0, i1):
            s0 = 0.0
            s1 = 0.0
            for j in range(lam.size):
                t = acoef[i, j] * e[j]
                s0 += t.real
                s1 += (t * lam[j]).real
            g[i] = s0
            g1[i] = s1
    else:
        expm_times(A, u, c0, z, wk)
        for i in range(i0, i1):
            g[i] = _dot(L[i], z)
            g1[i] = _dot(LA[i], z)
    for i in range(i0, i1):
        s0 = p[i] + l[i] * u
        s1 = l[i]
        for h in range(w.size):
            t = P[i, h] * eh[h]
            s0 += t.real
            s1 += (t * (1j * w[h])).real
        g[i] += s0
        g1[i] += s1


@njit(cache=True, _nrt=False, inline="always")
def curvature_bounds(u, lam, lam2, absA, bP, modal, LA2n, mu, window, z, b):
    """b_i >= |g_i''| on [u, u + window] (see the module text), from the segment's
    constants (``curvature_constants``): bP_i = sum_h |P_ih| w_h^2, absA_ij = |a_ij|,
    lam2_j = |lam_j|^2 (modal path); a conjugate pair shares its growth factor (the same
    real part).  The safe path adds ||L_i A^2|| e^{mu window} |e^{A u} c0| (z)."""
    nf = b.size
    for i in range(nf):
        b[i] = bP[i]
    if modal:
        grow = 1.0
        for j in range(lam.size):
            if j == 0 or lam[j].real != lam[j - 1].real:
                x = lam[j].real * (u + window) if lam[j].real > 0 else lam[j].real * u
                grow = 1.0 if x == 0.0 else math.exp(x)
            r2 = lam2[j] * grow
            for i in range(nf):
                b[i] += absA[i, j] * r2
    else:
        zn = math.sqrt(_dot(z, z)) * math.exp(mu * window)
        for i in range(nf):
            b[i] += LA2n[i] * zn


@njit(cache=True, _nrt=False, inline="always")
def curvature_constants(i, acoef, P, w, nl, absA, bP, sc):
    """Function i's constants of ``curvature_bounds`` (absA_ij = |a_ij| for j < nl, bP_i),
    taken once per segment, not at every safe step; returns sc + sum_h |P_ih| + sum_j
    |a_ij| (added in that order: the function's scale)."""
    bp = 0.0
    for h in range(w.size):
        ap = abs(P[i, h])
        sc += ap
        bp += ap * w[h] * w[h]
    bP[i] = bp
    for j in range(nl):
        aa = abs(acoef[i, j])
        absA[i, j] = aa
        sc += aa
    return sc


@njit(cache=True, _nrt=False, inline="always")
def _safe(g, g1, b):
    """The positive root of g + g1 h - b h^2 / 2 (g >= 0): no zero of g before it."""
    if g <= 0.0:
        if g1 <= 0.0:
            return 0.0
        return 2.0 * g1 / b if b > 0.0 else np.inf
    root = math.sqrt(g1 * g1 + 2.0 * b * g)
    if g1 <= 0.0:                         # the two forms of one root, each free of
        den = root - g1                   # cancellation on its side; den = 0: g' = 0
        return 2.0 * g / den if den > 0.0 else np.inf   # and g'' = 0, g constant > 0
    return (g1 + root) / b if b > 0.0 else np.inf


@njit(cache=True, _nrt=False, inline="always")
def _bracket(g, g1, b):
    """The smaller positive root of g + g1 h + b h^2 / 2 (inf if none): g <= 0 there."""
    if g1 >= 0.0:
        return np.inf
    disc = g1 * g1 - 2.0 * b * g
    if disc < 0.0:
        return np.inf
    return 2.0 * max(g, 0.0) / (-g1 + math.sqrt(disc))


@njit(cache=True)
def search_work(nf, nz, nl, nh):
    """The scratch arrays of ``search`` for nf functions (z: nz, e^{lam u}: nl, harmonics
    nh): allocated once by a caller that searches many segments."""
    return (np.empty(nz), np.empty(nf), np.empty(nf), np.empty(nf), np.empty(nf),
            np.empty(nf), np.empty(nf), np.empty(nl, np.complex128),
            np.empty(nh, np.complex128), np.empty(3 * nz * nz))


@njit(cache=True, _nrt=False, inline="always")
def search(t0, u_start, u_max, lam, acoef, p, l, P, w, modal, A, L, LA, LA2n, mu, window,
           c0, curv, max_steps, work):
    """The first zero in (u_start, u_max] of the non-negative switching functions.

    Returns (status, u, index, steps).  At u_start a function with g <= 0 counts only if it
    is not moving away from zero (g' <= 0): a contact that has just switched starts at 0.
    curv = (lam2, absA, bP): the segment's constants of ``curvature_bounds``.
    ``work``: ``search_work``'s arrays (at least as long as asked; the first p.size used).
    """
    lam2, absA, bP = curv
    nf = p.size
    zw, gw, g1w, bw, hsw, glw, gl1w, e, eh, wk = work
    z = zw[:c0.size]
    g = gw[:nf]
    g1 = g1w[:nf]
    b = bw[:nf]
    hs = hsw[:nf]
    gl = glw[:nf]
    gl1 = gl1w[:nf]
    u = u_start
    y = 0.0     # > 0: the evaluation is at the look-ahead point u + y (the module text)
    for step in range(max_steps):
        evaluate(u + y, lam, acoef, p, l, P, w, modal, A, L, LA, c0, z, g, g1, e, eh, wk, 0,
                 nf)
        if y > 0.0:
            # hs, b still from u, g, g1 at u + y: proved to u + r
            r = y
            for i in range(nf):
                r = min(r, _reach(g[i], g1[i], hs[i], y, b[i]))
            if r < y:
                u += r          # proved to there, not evaluated there
                y = 0.0
                continue
            if y >= u_max - u:
                return NO_EVENT, u_max, -1, step
            u += y              # proved to u + y: the point is kept, with its evaluation
            y = 0.0
        curvature_bounds(u, lam, lam2, absA, bP, modal, LA2n, mu, window, z, b)
        tol = 4.0 * _EPS * (abs(t0) + u + 1.0)       # time resolution at this u
        h = min(u_max - u, window)
        first = -1
        for i in range(nf):
            hs[i] = _safe(g[i], g1[i], b[i])
            if hs[i] < h:
                h = hs[i]
                first = i
        if first >= 0 and hs[first] <= tol:
            return FOUND, u, first, step          # at the zero to rounding
        # a bracketed zero that no other function can precede
        for i in range(nf):
            up = _bracket(g[i], g1[i], b[i])
            if up > u_max - u or up > window:
                continue
            ok = True
            for j in range(nf):
                if j != i and hs[j] < up:
                    ok = False
                    break
            if ok:
                return FOUND, _locate(i, u, g[i], g1[i], u + hs[i], u + up, b[i],
                                      -(g1[i] + b[i] * up), t0, lam, acoef, p, l, P, w,
                                      modal, A, L, LA, c0, z, gl, gl1, e, eh, wk), i, step
        if first < 0 and h >= u_max - u:
            return NO_EVENT, u_max, -1, step
        # look ahead beyond the safe step (kept if proved) unless the window or u_max
        # limits the step
        y = min(LOOK * h, window, u_max - u)
        if first < 0 or not y > h:
            u += h
            y = 0.0
    return STEP_LIMIT, u, -1, max_steps


@njit(cache=True, _nrt=False, inline="always")
def _reach(gy, g1y, hs, y, b):
    """How far one function's g, g' at the look-ahead point u + y prove it positive, with
    its safe step hs from u (g > 0 on [u, u + hs)) and b >= |g''| on [u, u + window]
    (y <= window): g > 0 on [u, u + r) for the r returned (y: on all of [u, u + y]).

    Looking back from u + y, Taylor's theorem gives g(u + y - d) >= L(d) = gy - g1y d -
    b d^2 / 2 for 0 <= d <= y.  L is concave: L(0) = gy > 0 and L(D) > 0 at D = y - hs
    make L > 0 on [0, D] (a concave function lies above its chord), so g > 0 on
    [u + hs, u + y] too.  With gy <= 0 < L(D) (u + y overshot a zero), L crosses zero once
    in [0, D), upwards, at its smaller root u1 (written without cancellation: a = -g1y > 0,
    as L(D) > 0 >= gy needs): g > 0 on [u + hs, u + y - u1), and the search goes on from
    there.  hs >= y: the safe step alone covers [u, u + y] (a gy <= 0 there is a zero to
    rounding, found at u + y as at the end of any safe step).  Anything else proves
    nothing beyond hs.
    """
    if hs >= y:
        return y
    d = y - hs
    a = -g1y
    if not gy + d * (a - 0.5 * b * d) > 0.0:
        return hs
    if gy > 0.0:
        return y
    return max(hs, y + 2.0 * gy / (a + math.sqrt(max(a * a + 2.0 * b * gy, 0.0))))


@njit(cache=True, _nrt=False, inline="always")
def _locate(i, x, gx, g1x, lo, hi, b, m1, t0, lam, acoef, p, l, P, w, modal, A, L, LA, c0, z,
            g, g1, e, eh, wk):
    """The unique zero of g_i in [lo, hi] to rounding, only g_i evaluated.

    The bracket is proven, not evaluated (the module text): g_i(lo) >= 0 by the safe step's
    lower quadratic, g_i(hi) <= 0 by the upper one, both from the search's point x < lo
    (g_i(x) = gx, g_i'(x) = g1x < 0), and on [x, hi] |g_i''| <= b and g_i' <= -m1 < 0 (m1:
    minus the upper quadratic's slope at hi).  Newton steps start from x: the first lands
    in [lo, hi] (x + gx / |g1x| lies between the two quadratics' roots).  After a Newton
    step d from an evaluated point, Taylor's theorem gives |g_i(x + d)| <= b d^2 / 2, so the
    zero is within b d^2 / (2 m1) of x + d: once that (or d itself) is below the time
    resolution, x + d is returned without evaluating it.  Otherwise each evaluation narrows
    the bracket by its sign; a step that leaves the bracket becomes a secant between
    evaluated ends, or the midpoint while an end is unevaluated.
    """
    glo, ghi = 0.0, 0.0
    has_lo, has_hi = False, False
    for _ in range(200):
        res = 2.0 * _EPS * (abs(t0) + hi)
        if hi - lo <= res:
            break
        if g1x < 0.0:
            d = -gx / g1x
            xn = x + d
            if abs(d) <= res or (lo <= xn <= hi and b * d * d <= res * m1):
                return min(max(xn, lo), hi)       # the zero to rounding (see above)
        else:
            xn = lo
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
            if has_lo and has_hi:
                xs = (lo * ghi - hi * glo) / (ghi - glo)
                if lo < xs < hi:
                    xn = xs
        evaluate(xn, lam, acoef, p, l, P, w, modal, A, L, LA, c0, z, g, g1, e, eh, wk, i,
                 i + 1)
        x, gx, g1x = xn, g[i], g1[i]
        if gx > 0.0:
            lo, glo, has_lo = x, gx, True
        elif gx < 0.0:
            hi, ghi, has_hi = x, gx, True
        else:
            return x
    if has_lo and has_hi:
        return hi if -ghi < glo else lo
    return hi if has_hi else lo


compile_scalar(globals())       # every kernel above with scalar, rolled loops (``codegen``)
