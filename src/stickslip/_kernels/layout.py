"""Layout of the flat float64 parameter row that every compiled kernel reads.

One oscillator is one row ``prm`` of length ``HEAD + STRIDE * n_harmonics``; a batch is a
2-D array of such rows (unused harmonics have amplitude 0).  A flat row of plain floats is
what a GPU thread can read as easily as a CPU core, which is why the kernels take nothing
else.  ``derive`` fills every derived constant from the base entries, so the Python side
writes only the paper's quantities.

Base entries (written by :mod:`stickslip.core.model`)
    LAM   lambda = c/(m omega_0), twice the damping ratio        (dimensionless, >= 0)
    XFK   x_fk, kinetic friction displacement mu_k F_N / k       (length)
    XFS   x_fs, static friction displacement  mu_s F_N / k       (length, >= x_fk)
    XV    x_v, belt speed v_0 / omega_0                          (length)
    OMEGA omega, base circular frequency of the forcing, eta/N  (1/time)
    PER_HI, PER_LO  forcing period T = 2 pi / omega as a double-double (hi + lo)
    NH    number of harmonics H
    LAW   the friction law's code (0 Coulomb, 1 Stribeck, 2 Rational, 3 Custom;
          ``core/friction.py``)
    LP0 .. LP3  its parameters: Stribeck (kinetic, vs, shape, viscous), Rational (delta),
          Custom (the addresses of its compiled mu and dmu, ``_kernels/custom_law.py``);
          XFS holds mu(0) and XFK mu(0+), the slip level at belt speed, for every law
    per harmonic k (offset ``HEAD + STRIDE*k``): AMP a_k, MULT n_k, PSI psi_k, so that
          F(tau) = sum_k a_k cos(n_k omega tau + psi_k);  derived: OM = n_k omega, BETA,
          COSTH, SINTH (steady response), COSPSI, SINPSI = e^{i psi_k}.
"""

import math

import numpy as np
from numba import njit

LAM, XFK, XFS, XV, OMEGA, PER_HI, PER_LO, NH = 0, 1, 2, 3, 4, 5, 6, 7
# derived
HLAM = 8      # lambda / 2
KAPPA = 9     # 1 - lambda^2/4: > 0 under-damped, = 0 critical, < 0 over-damped
PFREQ = 10    # sqrt(|kappa|): the paper's p (damped natural frequency) when kappa > 0
CA2 = 11      # |second row of A^2|, A = [[0, 1], [-1, -lambda]]: bounds the free x'''
CA3 = 12      # |second row of A^3|: bounds the free x''''
VP = 13       # sum over standard harmonics of a beta Omega: bound of steady velocity
BP3 = 14      # sum over standard harmonics of a beta Omega^3: bound of steady x'''
BP4 = 15      # sum over standard harmonics of a beta Omega^4
FSUM = 16     # sum |a|: bound of |F|
F1SUM = 17    # sum |a| Omega: bound of |F'|
F2SUM = 18    # sum |a| Omega^2: bound of |F''| (curvature of the stick switching function)
F3SUM = 19    # sum |a| Omega^3
F4SUM = 21    # sum |a| Omega^4
KRES = 20     # index of the harmonic treated in resonant form, or -1
LAW = 22      # friction law code: COULOMB (closed-form slip) or a law of _kernels/series.py
LP0, LP1, LP2, LP3 = 23, 24, 25, 26
KFAST = 27    # the standard harmonic of largest |a| Omega^2, bounded apart in the searches, or -1
HEAD = 28
COULOMB, STRIBECK, RATIONAL, CUSTOM = 0, 1, 2, 3

AMP, MULT, PSI, OM, BETA, COSTH, SINTH, COSPSI, SINPSI = 0, 1, 2, 3, 4, 5, 6, 7, 8
STRIDE = 10

# A harmonic whose response amplitude beta exceeds this is evaluated in the secular
# (resonance-safe) form: the standard particular + homogeneous split would cancel two
# terms of size a*beta and lose log10(beta) digits.
BETA_RESONANT = 64.0
# the lowest frequency of a harmonic that the searches bound apart (``fast_harmonic``)
FAST_OMEGA = 5.0

TWO_PI_HI = 6.283185307179586
TWO_PI_LO = 2.4492935982947064e-16


def row_length(n_harmonics: int) -> int:
    return HEAD + STRIDE * n_harmonics


@njit(cache=True, inline="always")
def two_prod(a, b):
    """Exact product a*b = p + e (Dekker/Veltkamp), no FMA needed."""
    p = a * b
    c = 134217729.0 * a
    ah = c - (c - a)
    al = a - ah
    c = 134217729.0 * b
    bh = c - (c - b)
    bl = b - bh
    e = ((ah * bh - p) + ah * bl + al * bh) + al * bl
    return p, e


@njit(cache=True)
def fast_harmonic(prm, kres):
    """The standard harmonic (not kres, a != 0) of largest |a| Omega^2 if its Omega is at
    least FAST_OMEGA, else -1: its term dominates the curvature of both switching functions,
    and the searches bound it apart by its amplitude (``events.slip_split_step``,
    ``events.stick_split_step``).  Below FAST_OMEGA that proves no longer steps than the
    searches' own and only costs time (measured: Omega = 4.15 -2%, 6.9 +4%, 20.7 +46%)."""
    best = -1
    top = 0.0
    for k in range(int(prm[NH])):
        o = HEAD + STRIDE * k
        w = abs(prm[o + AMP]) * prm[o + OM] * prm[o + OM]
        if k != kres and prm[o + AMP] != 0.0 and w > top:
            best = k
            top = w
    if best >= 0 and prm[HEAD + STRIDE * best + OM] < FAST_OMEGA:
        return -1
    return best


@njit(cache=True)
def derive(prm):
    """Fill the derived constants of one row in place (see module docstring)."""
    lam = prm[LAM]
    omega = prm[OMEGA]
    # T = 2 pi / omega in double-double: q = hi/omega, correct with the exact residual.
    q = TWO_PI_HI / omega
    p, e = two_prod(q, omega)
    resid = ((TWO_PI_HI - p) - e + TWO_PI_LO) / omega
    hi = q + resid
    prm[PER_HI] = hi
    prm[PER_LO] = resid - (hi - q)

    prm[HLAM] = 0.5 * lam
    kappa = 1.0 - 0.25 * lam * lam
    prm[KAPPA] = kappa
    prm[PFREQ] = math.sqrt(abs(kappa))
    prm[CA2] = math.sqrt(lam * lam + (lam * lam - 1.0) ** 2)
    prm[CA3] = math.sqrt((1.0 - lam * lam) ** 2 + (2.0 * lam - lam ** 3) ** 2)

    nh = int(prm[NH])
    kres = -1
    best = BETA_RESONANT
    for k in range(nh):
        o = HEAD + STRIDE * k
        om = prm[o + MULT] * omega
        prm[o + OM] = om
        re = 1.0 - om * om
        im = lam * om
        beta = 1.0 / math.hypot(re, im) if (re != 0.0 or im != 0.0) else math.inf
        prm[o + BETA] = beta
        # theta = atan2: the response lags by more than pi/2 above resonance
        th = math.atan2(im, re)
        prm[o + COSTH] = math.cos(th)
        prm[o + SINTH] = math.sin(th)
        prm[o + COSPSI] = math.cos(prm[o + PSI])
        prm[o + SINPSI] = math.sin(prm[o + PSI])
        if beta > best and prm[o + AMP] != 0.0 and kappa > 0.0:
            best = beta
            kres = k
    prm[KRES] = kres
    prm[KFAST] = fast_harmonic(prm, kres)

    vp = bp3 = bp4 = fs = f1 = f2 = f3 = f4 = 0.0
    for k in range(nh):
        o = HEAD + STRIDE * k
        a = abs(prm[o + AMP])
        om = prm[o + OM]
        fs += a
        f1 += a * om
        f2 += a * om * om
        f3 += a * om ** 3
        f4 += a * om ** 4
        if k != kres:
            ab = a * prm[o + BETA]
            vp += ab * om
            bp3 += ab * om ** 3
            bp4 += ab * om ** 4
    prm[VP] = vp
    prm[BP3] = bp3
    prm[BP4] = bp4
    prm[FSUM] = fs
    prm[F1SUM] = f1
    prm[F2SUM] = f2
    prm[F3SUM] = f3
    prm[F4SUM] = f4


def new_row(lam, xfk, xfs, xv, omega, amps, mults, phases, nh_max=None,
            law=(COULOMB, 0.0, 0.0, 0.0, 0.0)):
    """A fresh derived row (NumPy) from the paper's quantities; law = (code, LP0 .. LP3)."""
    nh = len(amps)
    row = np.zeros(row_length(nh if nh_max is None else nh_max))
    row[LAM], row[XFK], row[XFS], row[XV], row[OMEGA], row[NH] = lam, xfk, xfs, xv, omega, nh
    row[LAW], row[LP0], row[LP1], row[LP2], row[LP3] = law
    for k in range(nh):
        o = HEAD + STRIDE * k
        row[o + AMP], row[o + MULT], row[o + PSI] = amps[k], mults[k], phases[k]
    derive(row)
    return row
