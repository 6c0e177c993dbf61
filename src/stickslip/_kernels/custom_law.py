"""The slip of a user's friction law (``Custom(mu, dmu)``, issue 21): DOP853 with dense output.

A Custom law gives mu(s) and mu'(s) as compiled functions of one float, nothing more: no
Taylor coefficients along a slip (the series method of ``series.py`` needs them).  So its
slip is integrated by the explicit Runge-Kutta pair DOP853 of Dormand & Prince (order 8,
embedded error estimators of orders 5 and 3, Hairer, Norsett & Wanner, Solving ODEs I,
II.10; the coefficients are scipy's ``dop853_coefficients``), on the state and the two
variational columns (y = x, v, p1, q1, p2, q2; C = lam + mu'(s), ``series.py``):

    x' = v,  v' = -lam v - x - sig mu(s) + F(t),  p' = q,  q' = -C q - p,   s = sig (v - x_v).

Error.  A step is accepted when the DOP853 error norm (scipy's ``_estimate_error_norm``)
with scale ATOL + RTOL max(|y|, |y_new|) (RTOL = ATOL = 1e-13) is at most 1: the local
error of a step is about 1e-13 relative.  This is an estimate, not a bound (no explicit RK
error is a bound without derivative bounds that a user's function does not give); it is
checked against a run at 1e-15 and an mpmath Taylor integration
(tests/test_friction_custom.py).

Dense output and events.  Each accepted step's 7th-degree dense output (the DOP853
interpolant, three extra stages) is written as monomial coefficients in the step's scaled
time sigma = u / h into the series scratch (X, V, S, P1 .. Q2; higher terms zero), where
``series.law_slip_search`` bounds the switching polynomial S between the steps exactly as
for the series laws (``series.first_root``: a bound of |S''| on the whole step, never a
sampled sign).  A root found there is polished by Newton's method on steps that end at it
(``land``), so that no stage ever samples the law past belt speed (where mu(|w|) has a
kink that the interpolant would smear).

The law's functions are called by address (``call``): the row holds the addresses of the
two compiled C callbacks (``layout.LP0``, ``LP1``; core/friction.py keeps them alive).
"""

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic
from scipy.integrate._ivp import dop853_coefficients as dc

from .events import EPS
from .layout import AMP, HEAD, LAM, LP0, LP1, NH, OM, PSI, STRIDE, XV
from .slip_scratch import (N1, ORDER, P1, P2, Q1, Q2, S, V, X, at, forcing_series, get, put,
                           scratch)

RTOL = 1e-13
ATOL = 1e-13
DENSE_TOL = 1e-12     # allowance of the dense output's error in the root search (series: tolg)
NS = dc.N_STAGES              # 12 stages; K has one more row (f at the step's end)
A = np.ascontiguousarray(dc.A)
B = np.ascontiguousarray(dc.B)
C = np.ascontiguousarray(dc.C)
E3 = np.ascontiguousarray(dc.E3)
E5 = np.ascontiguousarray(dc.E5)
D = np.ascontiguousarray(dc.D)
NK = dc.N_STAGES_EXTENDED     # 16 with the dense output's three extra stages
NY = 6
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
FIRST_STEP = 1e-3
# the work scratch of a step (a stack array, no allocator: the kernels run with _nrt=False):
# the stages K (NK rows of NY), y, y_new, a temporary, the dense output's F and polynomial
KW, YW, NW, TW, FW, PW = 0, NK * NY, NK * NY + NY, NK * NY + 2 * NY, NK * NY + 3 * NY, \
    NK * NY + 3 * NY + 7
WSIZE = 129


@intrinsic
def call(typingctx, address, s):
    """f(s) for the C function double f(double) at an address given as a float64."""
    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType()])
        ptr = builder.inttoptr(builder.fptoui(args[0], ir.IntType(64)), fnty.as_pointer())
        return builder.call(ptr, [args[1]])
    return types.float64(types.float64, types.float64), codegen


@njit(cache=True, _nrt=False)
def forcing_value(prm, t):
    """F(t) = sum_h a_h cos(Om_h t + psi_h)."""
    f = 0.0
    for h in range(int(prm[NH])):
        o = HEAD + STRIDE * h
        f += prm[o + AMP] * math.cos(prm[o + OM] * t + prm[o + PSI])
    return f


@njit(cache=True, inline="always")
def kk(j, i):
    """Index of stage j, component i in the work scratch."""
    return KW + j * NY + i


@njit(cache=True, _nrt=False)
def rhs(prm, sig, t, w, src, dst):
    """The slip's right side at (t, y = w[src .. src+5]) into w[dst ..] (module docstring)."""
    y1 = get(w, src + 1)
    s = sig * (y1 - prm[XV])
    a = abs(s)
    lam = prm[LAM]
    cc = lam + call(prm[LP1], a)
    put(w, dst, y1)
    put(w, dst + 1, -lam * y1 - get(w, src) - sig * call(prm[LP0], a) + forcing_value(prm, t))
    for col in (2, 4):
        q = get(w, src + col + 1)
        put(w, dst + col, q)
        put(w, dst + col + 1, -cc * q - get(w, src + col))


@njit(cache=True, _nrt=False)
def stage_range(prm, sig, t, h, w, first, upto):
    """Stages K[first .. upto-1] of a step h from (t, y = w[YW ..]), K[0 .. first-1] known."""
    for s in range(first, upto):
        for i in range(NY):
            acc = 0.0
            for j in range(s):
                acc += A[s, j] * get(w, kk(j, i))
            put(w, TW + i, get(w, YW + i) + h * acc)
        rhs(prm, sig, t + C[s] * h, w, TW, kk(s, 0))


@njit(cache=True, _nrt=False)
def rk_step(prm, sig, t, h, w):
    """The DOP853 step h from (t, y): K[1 .. NS-1], y_new = y + h B.K (into w[NW ..]) and
    f at the end (K[NS], first same as last); K[0] = f(t, y) given."""
    stage_range(prm, sig, t, h, w, 1, NS)
    for i in range(NY):
        acc = 0.0
        for j in range(NS):
            acc += B[j] * get(w, kk(j, i))
        put(w, NW + i, get(w, YW + i) + h * acc)
    rhs(prm, sig, t + h, w, NW, kk(NS, 0))


@njit(cache=True, _nrt=False)
def error_norm(w, h):
    """DOP853's error norm of the step in w (scipy's _estimate_error_norm)."""
    e5 = 0.0
    e3 = 0.0
    for i in range(NY):
        scale = ATOL + RTOL * max(abs(get(w, YW + i)), abs(get(w, NW + i)))
        a5 = 0.0
        a3 = 0.0
        for j in range(NS + 1):
            a5 += E5[j] * get(w, kk(j, i))
            a3 += E3[j] * get(w, kk(j, i))
        e5 += (a5 / scale) ** 2
        e3 += (a3 / scale) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * NY)


@njit(cache=True, _nrt=False)
def dense_into(prm, sig, c, t, h, w):
    """The step's dense output as monomial coefficients in sigma = u / h, into the scratch
    series X, V, S, P1 .. Q2 of c (terms above 7 zero), the forcing series scaled by h.

    y(sigma) = y0 + sigma (F0 + (1-sigma)(F1 + sigma (F2 + (1-sigma)(F3 + ...)))), the
    F of scipy's Dop853DenseOutput, expanded by multiplying by sigma and by (1 - sigma);
    the first two coefficients set to y0 and h f(t, y0) (their exact values)."""
    stage_range(prm, sig, t, h, w, NS + 1, NK)
    ser = (X, V, P1, Q1, P2, Q2)
    for i in range(NY):
        dy = get(w, NW + i) - get(w, YW + i)
        put(w, FW, dy)
        put(w, FW + 1, h * get(w, kk(0, i)) - dy)
        put(w, FW + 2, 2.0 * dy - h * (get(w, kk(NS, i)) + get(w, kk(0, i))))
        for r in range(4):
            acc = 0.0
            for j in range(NK):
                acc += D[r, j] * get(w, kk(j, i))
            put(w, FW + 3 + r, h * acc)
        for k in range(8):
            put(w, PW + k, 0.0)
        for r in range(6, -1, -1):
            put(w, PW, get(w, PW) + get(w, FW + r))
            if r % 2 == 0:                      # times sigma
                for k in range(7, 0, -1):
                    put(w, PW + k, get(w, PW + k - 1))
                put(w, PW, 0.0)
            else:                               # times (1 - sigma)
                for k in range(7, 0, -1):
                    put(w, PW + k, get(w, PW + k) - get(w, PW + k - 1))
        put(w, PW, get(w, YW + i))
        put(w, PW + 1, h * get(w, kk(0, i)))
        for k in range(N1):
            put(c, at(ser[i], k), get(w, PW + k) if k < 8 else 0.0)
    xv = prm[XV]
    for k in range(N1):
        vk = get(c, at(V, k))
        put(c, at(S, k), sig * (vk - xv) if k == 0 else sig * vk)
    forcing_series(prm, c, t, h)


@njit(cache=True, _nrt=False)
def start(prm, sig, t, x, v, p1, q1, p2, q2, w):
    """y = the state and columns into w, K[0] = f(t, y)."""
    put(w, YW, x)
    put(w, YW + 1, v)
    put(w, YW + 2, p1)
    put(w, YW + 3, q1)
    put(w, YW + 4, p2)
    put(w, YW + 5, q2)
    rhs(prm, sig, t, w, YW, kk(0, 0))


@njit(cache=True, _nrt=False)
def custom_step(prm, c, t, x, v, sig, p1, q1, p2, q2, h_try, h_max):
    """One accepted DOP853 step from (t, state) of at most h_max, its dense output written
    into the scratch c (``dense_into``).  Returns (h taken, the next step's try, ok): ok is
    False where a step's error norm is not finite or 200 tries gave no accepted step."""
    w = scratch(WSIZE)
    start(prm, sig, t, x, v, p1, q1, p2, q2, w)
    h = min(h_try, h_max)
    for it in range(200):
        rk_step(prm, sig, t, h, w)
        err = error_norm(w, h)
        if not math.isfinite(err):
            # a NaN or inf from the law (a user's function undefined there): reported as a
            # non-finite state, not shrunk around (the step would creep up to it forever)
            return h, h, False
        if err <= 1.0:
            grow = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** (-1.0 / 8.0))
            dense_into(prm, sig, c, t, h, w)
            return h, h * max(grow, 1.0), True
        h *= max(MIN_FACTOR, SAFETY * err ** (-1.0 / 8.0))
    return h, h, False


@njit(cache=True, _nrt=False)
def land(prm, c, t, x, v, sig, p1, q1, p2, q2, u):
    """A root u of a step's dense output polished by Newton's method on single steps that
    end at it (w(t + u) = 0, w' = v' there), so that no stage samples the law past belt
    speed.  Leaves the last step's dense output in c (the root at sigma = 1); returns u."""
    w = scratch(WSIZE)
    start(prm, sig, t, x, v, p1, q1, p2, q2, w)
    xv = prm[XV]
    for it in range(6):
        rk_step(prm, sig, t, u, w)
        gap = get(w, NW + 1) - xv
        a = get(w, kk(NS, 1))
        if a == 0.0 or not math.isfinite(gap):
            break
        du = -gap / a
        if u + du <= 0.0:
            break
        u += du
        if abs(du) <= 32.0 * EPS * u:
            break
    rk_step(prm, sig, t, u, w)
    dense_into(prm, sig, c, t, u, w)
    return u


assert ORDER >= 7 and WSIZE == PW + 8
