"""The engine's two one-dimensional searches: a root locator and a bisection.

``regula_falsi`` brackets a sign change of a scalar f and closes it by the Illinois variant
of regula falsi: the secant through the bracket's ends, with the value kept at a stale end
(one that stayed put for two steps) halved, so the bracket shrinks from both sides
(superlinear, ~1.44 order).  It locates a fold or period doubling (m -+ 1 along a branch)
and a tangent breakaway (the stick excess E in the parameter).

``bisect`` narrows the switch of a predicate between a good and a bad position by halving:
a grazing along a branch, a change of signature at the end of a curve, a change of the
multipliers' modulus on a stroboscopic branch.
"""

from __future__ import annotations

import numpy as np

__all__ = ["regula_falsi", "bisect"]


def regula_falsi(f, a, b, fa, fb, stop, max_iter: int):
    """Illinois regula falsi on the bracket a, b (fa, fb of opposite signs).

    f(x) : the value at x, or None where it cannot be evaluated (the search stops there,
        ``failed``);
    stop(a, b, fa, fb, last) : True when done, asked before each step with the bracket's
        true values and the last value found (None before the first step).

    Returns (a, b, fa, fb, failed): the final bracket with the true values of f at its
    ends (the modification only weights the values the steps use)."""
    wa, wb = fa, fb                     # the weighted values the steps use
    side, last = 0, None
    for _ in range(max_iter):
        if stop(a, b, fa, fb, last):
            break
        x = b - wb * (b - a) / (wb - wa)
        if not min(a, b) < x < max(a, b):
            x = 0.5 * (a + b)
        fx = f(x)
        if fx is None:
            return a, b, fa, fb, True
        last = fx
        if np.sign(fx) == np.sign(fa):
            a, fa, wa = x, fx, fx
            wb = 0.5 * wb if side == -1 else wb      # b stayed put twice: halve its weight
            side = -1
        else:
            b, fb, wb = x, fx, fx
            wa = 0.5 * wa if side == 1 else wa
            side = 1
    return a, b, fa, fb, False


def bisect(probe, lo, hi, good, tol: float, max_iter: int, scale: float = 1.0, bad=None):
    """Bisection between lo (good, with its payload `good`) and hi (bad, payload `bad`).

    probe(x, lo, good) -> (ok, payload) at the midpoint x (lo and good: the current good
    end, from which a trial may be corrected).  Stops once |hi - lo| scale <= tol, or the
    midpoint is no longer strictly inside (the bracket is a few ulps wide).

    Returns (lo, hi, good payload, last bad payload)."""
    for _ in range(max_iter):
        if abs(hi - lo) * scale <= tol:
            break
        x = 0.5 * (lo + hi)
        if not min(lo, hi) < x < max(lo, hi):
            break
        ok, got = probe(x, lo, good)
        if ok:
            lo, good = x, got
        else:
            hi, bad = x, got
    return lo, hi, good, bad
