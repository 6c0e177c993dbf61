"""A rigorous bound of one step of the friction-law series method (issue 21), in ball
arithmetic (python-flint ``arb``): the verification path of ``_kernels/series.py``.

The engine's step control (Jorba & Zou: the last two terms at most TOL) estimates the
truncation error of a step; this module bounds it.  For one step [t, t + h] from (x, v),
the engine's polynomials p = (X, V) (degree K = 26, float coefficients taken as exact) have
the defect

    d(tau) = (X' - V,  V' + lam V + X + sig mu(sig (V - x_v)) - F(t + tau)),

and the exact solution y from the same start obeys |y - p|(tau) <= eps (e^{L tau} - 1) / L
(Gronwall, max-norm), eps = sup_{[0, h]} |d|, L >= sup ||J||_inf = 1 + |lam + mu'(s)| on a
tube around p.  Bounding eps:

* d's Taylor coefficients d_k, k < NT = 60, at tau = 0 in ball arithmetic (``arb_series``:
  the law composed on the series of s; exact in balls, so the rounding of the float
  coefficients shows as what it is, ~1e-17);
* the rest by Cauchy's estimate: |d_k| <= M / R^k with M >= sup |d| on the complex disc
  |tau| <= R = 2h (its sup on the circle, by the maximum modulus principle, bounded on
  ARCS ``acb`` boxes that cover the circle: crude, but it enters times 2^-NT), so
  sum_{k >= NT} |d_k| h^k <= 2 M 2^-NT.

The tube: L is taken with mu' bounded on the s-range of p on [0, h] widened by
TUBE = 1e-8, and the bound is kept only if it is below TUBE (a continuation argument:
the error starts at 0 and cannot leave the tube first).  The float evaluation of p(h) (the
engine's next start) is compared with its exact value and the difference added.

Where the law is not analytic on the disc (a Stribeck shape that is not whole, with s = 0
inside it: a slip from belt speed) the disc box gives an infinite M and the bound is inf,
never a wrong finite number.  Custom laws have no series here (``ValueError``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import flint
import numpy as np
from flint import acb, arb, arb_series

from ..._kernels.layout import AMP, HEAD, LAM, NH, OM, PSI, STRIDE, XV
from ..._kernels.series import series_step
from ..._kernels.slip_scratch import N1

NT = 60           # Taylor coefficients of the defect taken exactly (balls)
ARCS = 64         # boxes covering the circle |tau| = 2h (``_circle_sup``)
TUBE = 1e-8       # the a-priori tube around p in which L is bounded
PREC = 128


@dataclass(frozen=True)
class StepBound:
    """One engine step and its bound: the end state (x, v) as the engine has it, after h,
    and bound >= max(|x - x_exact|, |v - v_exact|) at t + h (inf: not bounded)."""

    h: float
    x: float
    v: float
    bound: float


def _mu(law, s):
    """mu(s) for s an arb, acb or arb_series (the law's formula in ball arithmetic)."""
    name = law.name
    if name == "stribeck":
        u = s / arb(law.vs)
        n = int(law.shape)
        if n == law.shape:
            z = u
            for _ in range(n - 1):
                z = z * u
        else:
            z = (u.log() * arb(law.shape)).exp()
        return arb(law.kinetic) + arb(law.static - law.kinetic) * (-z).exp() + arb(law.viscous) * s
    if name == "rational":
        return arb(law.static) / (1 + arb(law.delta) * s)
    if name == "coulomb":
        return arb(law.kinetic) + 0 * s
    raise ValueError(f"friction: the series step bound covers Stribeck, Rational and Coulomb; "
                     f"got a {name} law")


def _dmu(law, s):
    """mu'(s) on an arb ball s."""
    if law.name == "stribeck":
        u = s / arb(law.vs)
        p = arb(law.shape)
        n = int(law.shape)
        if n == law.shape:
            up, um = u ** n, u ** (n - 1)
        else:
            up, um = (u.log() * p).exp(), (u.log() * (p - 1)).exp()
        return -arb(law.static - law.kinetic) * p * um * (-up).exp() / arb(law.vs) + arb(law.viscous)
    if law.name == "rational":
        return -arb(law.static) * arb(law.delta) / (1 + arb(law.delta) * s) ** 2
    return arb(0)


def _forcing(prm, t, tau):
    """F(t + tau) for tau an arb_series or acb, from the row's harmonics (as exact)."""
    f = 0 * tau
    for k in range(int(prm[NH])):
        o = HEAD + STRIDE * k
        a, om, psi = (arb(float(prm[o + i])) for i in (AMP, OM, PSI))
        f = f + a * (om * (arb(float(t)) + tau) + psi).cos()
    return f


def _horner(coeffs, z):
    """sum_k coeffs[k] z^k (coeffs: arb balls)."""
    acc = 0 * z
    for a in reversed(coeffs):
        acc = acc * z + a
    return acc


def _series(coeffs, z):
    """The polynomial with these coefficients as an arb_series in tau (z: the series T)."""
    return arb_series(list(coeffs), prec=NT + 1)


def _up(x) -> float:
    """A float >= every point of the ball x."""
    return math.nextafter(float(x.upper()), math.inf)


def _defect_sup(prm, law, sig, t, cx, cv, h, tau, make):
    """The two defect components (X' - V, V' - f) of the polynomials at tau (``make`` turns
    a coefficient list into the evaluation type's polynomial value at tau)."""
    X, V = make(cx, tau), make(cv, tau)
    dX = make([k * cx[k] for k in range(1, len(cx))], tau)     # exact: balls
    dV = make([k * cv[k] for k in range(1, len(cv))], tau)
    s = arb(sig) * (V - arb(prm[XV]))
    f = -arb(prm[LAM]) * V - X - arb(sig) * _mu(law, s) + _forcing(prm, t, tau)
    return dX - V, dV - f


def _circle_sup(prm, law, sig, t, cx, cv, h, R):
    """Upper bounds of |d_0|, |d_1| on the disc |tau| <= R: by the maximum modulus principle
    their largest values on the circle, covered by ARCS boxes (one box per arc, each
    holding its arc: centre on the circle, half-width the arc's half chord and sagitta)."""
    sup = [0.0, 0.0]
    half = R * math.sin(math.pi / ARCS) * 1.01 + R * (1 - math.cos(math.pi / ARCS))
    for j in range(ARCS):
        a = 2 * math.pi * j / ARCS
        box = acb(arb(R * math.cos(a), half), arb(R * math.sin(a), half))
        for i, comp in enumerate(_defect_sup(prm, law, sig, t, cx, cv, h, box, _horner)):
            m = abs(comp)
            sup[i] = max(sup[i], _up(m) if m.is_finite() else math.inf)
    return sup


def step_bound(osc, t: float, x: float, v: float, sig: int) -> StepBound:
    """The engine's series step from (t, x, v) in slip direction sig and a rigorous bound of
    its error at the step's end (module docstring)."""
    prm, law = osc._row, osc.law
    out = np.zeros((2, N1))
    h, xe, ve = series_step(prm, float(t), float(x), float(v), float(sig), out)
    old = flint.ctx.prec
    flint.ctx.prec = PREC
    try:
        cx, cv = [arb(float(a)) for a in out[0]], [arb(float(a)) for a in out[1]]
        return StepBound(h, xe, ve, _bound(prm, law, sig, t, cx, cv, h, xe, ve))
    finally:
        flint.ctx.prec = old


def _bound(prm, law, sig, t, cx, cv, h, xe, ve) -> float:
    hb = arb(h)
    # eps: the Taylor part exactly, the tail by Cauchy on |tau| <= 2h
    T = arb_series([0, 1], prec=NT + 1)
    d = _defect_sup(prm, law, sig, t, cx, cv, h, T, _series)
    M = _circle_sup(prm, law, sig, t, cx, cv, h, 2.0 * h)
    if not all(math.isfinite(m) for m in M):
        return math.inf
    eps = 0.0
    for comp, m in zip(d, M):
        coeffs = comp.coeffs()[:NT]
        part = sum((abs(a) * hb ** k for k, a in enumerate(coeffs)), arb(0))
        eps = max(eps, _up(part + 2 * arb(m) * arb(2) ** (-NT)))
    # L on the tube: s over [0, h] widened by TUBE
    s_poly = [arb(sig) * (cv[0] - arb(float(prm[XV])))] + [arb(sig) * a for a in cv[1:]]
    s_range = _horner(s_poly, arb(h / 2, h / 2)) + arb(0, TUBE)
    dm = _dmu(law, s_range)
    if not dm.is_finite():
        return math.inf
    L = 1 + abs(arb(float(prm[LAM])) + dm)
    e = _up(arb(eps) * ((L * hb).exp() - 1) / L)
    if not e < TUBE:
        return math.inf
    rounding = max(_up(abs(_horner(cx, hb) - arb(float(xe)))),
                   _up(abs(_horner(cv, hb) - arb(float(ve)))))
    return _up(arb(e) + arb(rounding))
