"""The coefficient scratch of a slip step (issue 21): where ``series.py`` (Taylor series)
and ``custom_law.py`` (DOP853's dense output) put a step's polynomials, in the scaled time
sigma = u / H (the k-th coefficient held is a_k H^k), for ``series.law_slip_search``'s
root search and evaluation.

The coefficients live on the stack (``scratch``: an LLVM alloca of a fixed size, no
allocator: the kernels run with _nrt=False), read and written by ``get`` / ``put``; series
``ser`` holds N1 coefficients from index ``at(ser, 0)``.
"""

import math

from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from .layout import AMP, HEAD, NH, OM, PSI, STRIDE

ORDER = 26              # K: the series' degree
N1 = ORDER + 1          # coefficients per series
TOL = 1e-16             # relative size of the last kept terms (step control)
# the series, each N1 coefficients: state, |w|, powers of u (Stribeck) or d (Rational),
# exp(-z), mu, mu', a product, forcing, two variational columns
X, V, S, U1 = 0, 1, 2, 3    # U1 .. U1 + 3 hold u, u^2, u^3, u^4 (Rational: d in U1)
ZP, WP, FROZEN = 4, 5, 6    # a real shape p: u^p, u^(p-1), the frozen flag (power_terms)
E, MU, D, T, FF, P1, Q1, P2, Q2 = 7, 8, 9, 10, 11, 12, 13, 14, 15
NSER = 16
SIZE = 432              # NSER * N1, a literal for the stack array


@intrinsic
def scratch(typingctx, n):
    """A stack array of n (a literal) float64, as a pointer (no allocator involved)."""
    if not isinstance(n, types.IntegerLiteral):
        return None
    size = n.literal_value

    def codegen(context, builder, signature, args):
        return cgutils.alloca_once(builder, ir.DoubleType(), size=size)
    return types.CPointer(types.float64)(n), codegen


@intrinsic
def get(typingctx, p, i):
    """p[i] of a scratch pointer."""
    def codegen(context, builder, signature, args):
        return builder.load(builder.gep(args[0], [args[1]]))
    return types.float64(p, types.intp), codegen


@intrinsic
def put(typingctx, p, i, v):
    """p[i] = v on a scratch pointer."""
    def codegen(context, builder, signature, args):
        builder.store(args[2], builder.gep(args[0], [args[1]]))
        return context.get_dummy_value()
    return types.void(p, types.intp, types.float64), codegen


@njit(cache=True, inline="always")
def at(ser, k):
    return ser * N1 + k


@njit(cache=True, _nrt=False)
def forcing_series(prm, c, t, H):
    """F_k H^k at t, k = 0..K, into series FF (H the time scale, ``expand``)."""
    for k in range(N1):
        put(c, at(FF, k), 0.0)
    for h in range(int(prm[NH])):
        o = HEAD + STRIDE * h
        om = prm[o + OM]
        alpha = om * t + prm[o + PSI]
        omh = om * H
        re = prm[o + AMP] * math.cos(alpha)
        im = prm[o + AMP] * math.sin(alpha)
        for k in range(N1):
            put(c, at(FF, k), get(c, at(FF, k)) + re)
            # times i Om H / (k + 1)
            re, im = -im * omh / (k + 1), re * omh / (k + 1)


assert SIZE == NSER * N1
