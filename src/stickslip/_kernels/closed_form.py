"""Closed-form motion between switching events (paper section 3.1, eqs. 8-12).

Slip in direction sigma = sgn(x' - x_v) obeys the linear equation

    x'' + lam x' + x = -sigma x_fk + F(t),   F(t) = sum_k a_k cos(Omega_k t + psi_k).

Its solution from a segment start (t0, x0, v0) is written as

    x(t0 + s) = -sigma x_fk + x_h(s) + sum_{k standard} a_k beta_k cos(Omega_k t - theta_k + psi_k)
                + x_res(s)

* the steady response of each standard harmonic (eq. 8), beta_k = 1/|1 - Omega_k^2 + i lam Omega_k|,
  theta_k = atan2(lam Omega_k, 1 - Omega_k^2) (atan2, not tan^-1: the lag exceeds pi/2 above
  resonance);
* the free motion x_h with the initial values that make the sum match (x0, v0) (eqs. 9-10),
  written with c(s) = cos ps | 1 | cosh ps and S(s) = sin(ps)/p | s | sinh(ps)/p for
  lam < 2 | = 2 | > 2, which is continuous through critical damping:

      x_h(s) = e^{-lam s/2} [X c + (V + lam X/2) S],
      v_h(s) = e^{-lam s/2} [V c - (X + lam V/2) S];

* at most one harmonic close to resonance (beta_k > BETA_RESONANT) in secular form: its response
  from zero initial values, Re[A0 g(s)] with g = int_0^s h(s-u) e^{i Omega u} du and
  h(t) = e^{-lam t/2} sin(pt)/p.  g is built from phi1(z) = (e^z - 1)/z evaluated without
  cancellation, so that exact resonance (lam = 0, Omega = 1) gives the secular term s e^{is}/2i
  and nearby frequencies lose no digits.

Stick (eq. 12): x = x0 + x_v s, and the friction needed to hold the mass on the belt is
G(t) = -lam x_v - x + F(t); stick lasts while |G| <= x_fs (eq. 14).

``t`` is always time within the forcing period plus the segment's own time, never the
absolute time: the kernels reduce absolute time modulo T = 2 pi / omega so that the
arguments of cos/sin stay small for tau up to 1e7 and beyond.
"""

import math

from numba import njit

from .layout import (AMP, BETA, BP3, BP4, CA2, CA3, COSPSI, COSTH, HEAD, HLAM, KAPPA, KFAST,
                     KRES, LAM, MULT, NH, OM, OMEGA, PFREQ, PSI, SINPSI, SINTH, STRIDE, XFK, XV)

# values at a segment start carried from the previous segment's end, in the order
# (xp, vp, F, F', F'', F'''); nan where not known (then they are evaluated)
NO_FWD = (math.nan,) * 6


@njit(cache=True, _nrt=False)
def forced_response(prm, t):
    """Steady response of the standard harmonics and the full forcing at t: the first six
    values of ``forced_terms``."""
    q = forced_terms(prm, t)
    return q[0], q[1], q[2], q[3], q[4], q[5]


@njit(cache=True, _nrt=False, inline="always")
def forced_terms(prm, t):
    """Steady response of the standard harmonics and the full forcing at t.

    Returns (xp, vp, F, F', F'', F''', cf, sf) where xp, vp exclude the resonant harmonic and
    the constant -sigma x_fk, F ... F''' include every harmonic, and cf + i sf =
    e^{i(Omega_f t + psi_f)} is the phase of the fast harmonic f = KFAST (nan if none), which
    the searches bound apart (``events.slip_split_step``, ``events.stick_split_step``).  One sin/cos pair per
    harmonic serves all six: cos(alpha - theta) = cos(alpha) cos(theta) + sin(alpha) sin(theta).

    The pairs come from one: e^{i alpha_k} = e^{i psi_k} z^{n_k}, z = e^{i omega t}, the
    powers by repeated squaring from the previous harmonic's (multiples ascending).  Its
    phase error, n_k times that of omega t plus a few roundings, is the size of the direct
    cos(Omega_k t + psi_k)'s, whose argument Omega_k t carries the same n_k-fold error.
    """
    kres = int(prm[KRES])
    kfast = int(prm[KFAST])
    xp = vp = f0 = f1 = f2 = f3 = 0.0
    cf = sf = math.nan
    wt = prm[OMEGA] * t
    zc = math.cos(wt)
    zs = math.sin(wt)
    pc, ps, n_prev = 1.0, 0.0, 0         # z^n_prev
    for k in range(int(prm[NH])):
        o = HEAD + STRIDE * k
        a = prm[o + AMP]
        om = prm[o + OM]
        n = int(prm[o + MULT])
        d = n - n_prev
        if d < 0:                        # multiples out of order: start again from z^0
            pc, ps, d = 1.0, 0.0, n
        n_prev = n
        bc, bs = zc, zs
        while d > 0:                     # z^n = z^n_prev * z^d
            if d & 1:
                pc, ps = pc * bc - ps * bs, pc * bs + ps * bc
            d >>= 1
            if d > 0:
                bc, bs = bc * bc - bs * bs, 2.0 * bc * bs
        c = pc * prm[o + COSPSI] - ps * prm[o + SINPSI]
        sn = pc * prm[o + SINPSI] + ps * prm[o + COSPSI]
        f0 += a * c
        f1 -= a * om * sn
        f2 -= a * om * om * c
        f3 += a * om * om * om * sn
        if k == kfast:
            cf, sf = c, sn
        if k != kres:
            ab = a * prm[o + BETA]
            ct = prm[o + COSTH]
            st = prm[o + SINTH]
            xp += ab * (c * ct + sn * st)
            vp -= ab * om * (sn * ct - c * st)
    return xp, vp, f0, f1, f2, f3, cf, sf


@njit(cache=True, _nrt=False)
def free_transition(prm, s):
    """(e^{-lam s/2} c(s), e^{-lam s/2} S(s)): the two functions of the free motion.

    The state transition matrix of y' = A y, A = [[0, 1], [-1, -lam]], is
    Psi(s) = [[ec + lam eS/2, eS], [-eS, ec - lam eS/2]].
    """
    hl = prm[HLAM]
    kappa = prm[KAPPA]
    p = prm[PFREQ]
    if kappa > 0.0:
        e = math.exp(-hl * s) if hl != 0.0 else 1.0
        ps = p * s
        return e * math.cos(ps), e * math.sin(ps) / p
    if kappa == 0.0:
        e = math.exp(-hl * s)
        return e, e * s
    ps = p * s
    if ps < 20.0:
        e = math.exp(-hl * s)
        return e * math.cosh(ps), e * math.sinh(ps) / p
    # over-damped, long times: combine exponents so cosh cannot overflow; p - lam/2 is
    # written as -1/(lam/2 + p) to avoid cancellation for lam >> 2
    slow = math.exp(-s / (hl + p))
    fast = math.exp(-(hl + p) * s)
    return 0.5 * (slow + fast), 0.5 * (slow - fast) / p


@njit(cache=True, _nrt=False)
def _phi1(zr, zi):
    """phi1(z) = (e^z - 1)/z for complex z = zr + i zi, without cancellation."""
    if zr * zr + zi * zi < 1e-8:
        z = complex(zr, zi)
        return 1.0 + z * (0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z / 120.0)))
    em1 = math.expm1(zr)
    hs = math.sin(0.5 * zi)
    num = complex(em1 * math.cos(zi) - 2.0 * hs * hs, math.exp(zr) * math.sin(zi))
    return num / complex(zr, zi)


@njit(cache=True, _nrt=False)
def resonant_response(prm, s, c0, s0, ca, sa, ec, eS):
    """(x_r, v_r): the resonant harmonic's response from zero initial values at s = 0.

    c0 + i s0 = e^{i(Omega t0 + psi)} at the segment start, ca + i sa = e^{i(Omega t + psi)}
    at t = t0 + s, (ec, eS) from ``free_transition``.  Only used for kappa > 0.
    """
    kres = int(prm[KRES])
    o = HEAD + STRIDE * kres
    a = prm[o + AMP]
    om = prm[o + OM]
    hl = prm[HLAM]
    p = prm[PFREQ]
    a0 = complex(a * c0, a * s0)
    eiw = complex(ca, sa) * complex(c0, -s0)            # e^{i Omega s}
    er1 = complex(ec, p * eS)                           # e^{r1 s}, r1 = -lam/2 + i p
    er2 = complex(ec, -p * eS)                          # e^{r2 s}
    e1 = s * er1 * _phi1(hl * s, (om - p) * s)
    e2 = (eiw - er2) / complex(hl, om + p)
    r1 = complex(-hl, p)
    r2 = complex(-hl, -p)
    d = complex(0.0, 2.0 * p)
    g = (e1 - e2) / d
    gp = (r1 * e1 - r2 * e2) / d
    return (a0 * g).real, (a0 * gp).real


@njit(cache=True, _nrt=False)
def slip_setup(prm, t0, x0, v0, sig, fwd):
    """Initial values (X, V) of the free part, e^{i(Omega t0 + psi)} of the resonant one, and
    F(t0) ... F'''(t0) (the start's acceleration follows from them: no second evaluation).

    The steady part and F come from fwd where known (see ``NO_FWD``), else from one
    evaluation; returns the number of evaluations last."""
    n = 0
    if math.isnan(fwd[0]):
        xp, vp, f0, f1, f2, f3 = forced_response(prm, t0)
        n = 1
    else:
        xp, vp, f0, f1, f2, f3 = fwd
    X = x0 + sig * prm[XFK] - xp
    V = v0 - vp
    kres = int(prm[KRES])
    c0 = s0 = 0.0
    if kres >= 0:
        o = HEAD + STRIDE * kres
        alpha = prm[o + OM] * t0 + prm[o + PSI]
        c0 = math.cos(alpha)
        s0 = math.sin(alpha)
    return X, V, c0, s0, f0, f1, f2, f3, n


@njit(cache=True, _nrt=False)
def slip_state(prm, t0, sig, X, V, c0, s0, s):
    """Slip state at t0 + s: the first ten values of ``slip_eval``."""
    q = slip_eval(prm, t0, sig, X, V, c0, s0, s)
    return q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7], q[8], q[9]


@njit(cache=True, _nrt=False, inline="always")
def slip_eval(prm, t0, sig, X, V, c0, s0, s):
    """Slip state at t0 + s.

    Returns (x, v, acc, ec, eS, nh, nr, F', F'', F''', cf, sf) with acc = x'' from the equation
    of motion, (ec, eS) the free transition at s, nh = |(x_h, v_h)| and nr = |(x_r, v_r)| the
    sizes of the free and resonant parts (they bound the higher derivatives, see ``events``),
    cf + i sf the fast harmonic's phase (``forced_terms``).
    """
    t = t0 + s
    ec, eS = free_transition(prm, s)
    hl = prm[HLAM]
    xh = ec * X + (V + hl * X) * eS
    vh = ec * V - (X + hl * V) * eS
    xp, vp, f0, f1, f2, f3, cf, sf = forced_terms(prm, t)
    x = -sig * prm[XFK] + xh + xp
    v = vh + vp
    nr = 0.0
    kres = int(prm[KRES])
    if kres >= 0:
        o = HEAD + STRIDE * kres
        alpha = prm[o + OM] * t + prm[o + PSI]
        xr, vr = resonant_response(prm, s, c0, s0, math.cos(alpha), math.sin(alpha), ec, eS)
        x += xr
        v += vr
        nr = math.hypot(xr, vr)
    acc = -prm[LAM] * v - x - sig * prm[XFK] + f0
    # sqrt, not hypot (3x slower): nh only scales bounds, |xh|, |vh| are far from overflow
    return x, v, acc, ec, eS, math.sqrt(xh * xh + vh * vh), nr, f1, f2, f3, cf, sf


@njit(cache=True, _nrt=False)
def slip_bounds(prm, nh, nr, h):
    """Bounds of |x'''| and |x''''| over [s, s + h] during slip.

    The free part's energy x_h^2 + v_h^2 never grows (d/ds = -2 lam v_h^2), so
    |x_h^(m+1)| <= |row 2 of A^m| * nh at any later time.  The resonant part is driven by
    a_r cos(...): its size grows by at most a_r h over the step.
    """
    b3 = prm[CA2] * nh + prm[BP3]
    b4 = prm[CA3] * nh + prm[BP4]
    kres = int(prm[KRES])
    if kres >= 0:
        o = HEAD + STRIDE * kres
        a = abs(prm[o + AMP])
        om = prm[o + OM]
        lam = prm[LAM]
        ny = nr + a * h
        b3 += prm[CA2] * ny + a * (lam + om)
        b4 += prm[CA3] * ny + a * (abs(lam * lam - 1.0) + lam * om + om * om)
    return b3, b4


@njit(cache=True, _nrt=False)
def needed_friction(prm, t, x):
    """(G, G', F, F', F'', F''', xp, vp): the first eight values of ``stick_eval``."""
    q = stick_eval(prm, t, x)
    return q[0], q[1], q[2], q[3], q[4], q[5], q[6], q[7]


@njit(cache=True, _nrt=False, inline="always")
def stick_eval(prm, t, x):
    """(G, G', F, F', F'', F''', xp, vp, cf, sf): G = -lam x_v - x + F(t) is the friction
    force that holds the mass on the belt (eq. 14); G' = -x_v + F'(t) while stuck; the steady
    response (xp, vp) for the slip that follows a breakaway; cf + i sf the fast harmonic's
    phase (``forced_terms``)."""
    xp, vp, f0, f1, f2, f3, cf, sf = forced_terms(prm, t)
    return -prm[LAM] * prm[XV] - x + f0, -prm[XV] + f1, f0, f1, f2, f3, xp, vp, cf, sf
