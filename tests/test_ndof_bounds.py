"""The n-DOF search's curvature bound b_i >= |g_i''| (``_kernels.ndof.curvature_bounds``),
the premise of "no event is stepped over", against g'' computed independently: SciPy's
matrix exponential on the safe path, the modal sum on the modal path, sampled over the
whole step window."""

import numpy as np
from scipy.linalg import expm

from stickslip._kernels.ndof import curvature_bounds, curvature_constants

RNG = np.random.default_rng(5)
EMPTY_C = np.zeros((3, 0), np.complex128)


def bounds(u, lam, acoef, P, w, modal, LA2n, mu, window, z):
    """b of the kernel's curvature_bounds at u, its per-segment constants taken as the
    event loop takes them (curvature_constants per function, |lam_j|^2)."""
    nf, nl = acoef.shape
    absA, bP = np.empty((nf, nl)), np.empty(nf)
    for i in range(nf):
        curvature_constants(i, acoef, P, w, nl, absA, bP, 0.0)
    b = np.empty(nf)
    curvature_bounds(u, lam, np.abs(lam) ** 2, absA, bP, modal, LA2n, mu, window, z, b)
    return b


def _safe_case():
    """A first-order matrix with a repeated eigenvalue (a Jordan block: the safe path's
    reason to exist), a start c0, three rows L and the bound's constants as the mode table
    makes them: ||L_i A^2||, mu = max(0, log 2-norm of A), window 1 / ||A||."""
    J = np.array([[-0.1, 1.0, 0, 0], [0, -0.1, 0, 0], [0, 0, -0.3, 2.0], [0, 0, -2.0, -0.3]])
    S = RNG.normal(size=(4, 4))
    A = S @ J @ np.linalg.inv(S)
    L = RNG.normal(size=(3, 4))
    c0 = RNG.normal(size=4)
    LA2n = np.linalg.norm(L @ A @ A, axis=1)
    mu = max(0.0, float(np.linalg.eigvalsh(0.5 * (A + A.T)).max()))
    return A, L, c0, LA2n, mu, 1.0 / np.linalg.norm(A, 2)


def test_safe_path_bound_holds_over_its_window():
    """On the safe path g_i'' = L_i A^2 e^{A u} c0: the bound at u covers |g_i''| on
    [u, u + window] (sampled, from scipy.linalg.expm), and it is not vacuous (it is within
    a factor 100 of the largest sample: a bound that dropped the e^{A u} c0 term would be
    0 here, with no harmonics)."""
    A, L, c0, LA2n, mu, window = _safe_case()
    for u in (0.0, 0.7, 3.0):
        z = expm(A * u) @ c0
        b = bounds(u, np.zeros(0, np.complex128), EMPTY_C, EMPTY_C, np.zeros(0), False,
                   LA2n, mu, window, z)
        s = np.linspace(0.0, window, 201)
        g2 = np.array([L @ A @ A @ expm(A * (u + x)) @ c0 for x in s])
        assert np.all(np.abs(g2) <= b * (1 + 1e-12)), (u, np.abs(g2).max(0), b)
        assert np.all(b <= 100 * np.abs(g2).max(0))


def test_modal_path_bound_holds_over_its_window():
    """On the modal path with harmonics, g_i'' = Re sum_j a_ij lam_j^2 e^{lam_j u} - Re
    sum_h P_ih w_h^2 e^{i w_h u}: covered by the bound at u over the window."""
    lam = np.array([-0.05 + 1.3j, -0.05 - 1.3j, -0.4 + 0.2j, -0.4 - 0.2j])
    a = RNG.normal(size=(3, 2)) + 1j * RNG.normal(size=(3, 2))
    acoef = np.column_stack([a[:, 0], a[:, 0].conj(), a[:, 1], a[:, 1].conj()])
    P = RNG.normal(size=(3, 2)) + 1j * RNG.normal(size=(3, 2))
    w = np.array([0.9, 2.1])
    window = 2.0
    for u in (0.0, 1.5, 6.0):
        b = bounds(u, lam, acoef, P, w, True, np.zeros(3), 0.0, window, np.zeros(4))
        s = u + np.linspace(0.0, window, 401)
        g2 = (np.einsum("ij,j,jk->ik", acoef, lam ** 2, np.exp(np.outer(lam, s)))
              - np.einsum("ih,h,hk->ik", P, w ** 2, np.exp(1j * np.outer(w, s)))).real
        assert np.all(np.abs(g2).max(1) <= b * (1 + 1e-12)), (u, np.abs(g2).max(1), b)


def _modal_case(rng):
    """A random 2-mode exponential polynomial with two harmonics, a constant and a slope:
    g(s) = Re sum_j a_j e^{lam_j s} + p + l s + Re sum_h P_h e^{i w_h s} (one function)."""
    lam = np.array([-0.05 + 1.3j, -0.05 - 1.3j, -0.4 + 0.2j, -0.4 - 0.2j])
    a = rng.normal(size=2) + 1j * rng.normal(size=2)
    acoef = np.array([[a[0], a[0].conj(), a[1], a[1].conj()]])
    P = (rng.normal(size=2) + 1j * rng.normal(size=2))[None, :]
    w = np.array([0.9, 2.1])
    return lam, acoef, P, w, rng.normal(), 0.05 * rng.normal()


def _g(s, lam, acoef, P, w, p, l):
    """g and g' at the times s (numpy, independent of the kernel's evaluate)."""
    e, eh = np.exp(np.outer(lam, s)), np.exp(1j * np.outer(w, s))
    g = (acoef[0] @ e).real + p + l * s + (P[0] @ eh).real
    g1 = (acoef[0] @ (lam[:, None] * e)).real + l + (P[0] @ (1j * w[:, None] * eh)).real
    return g, g1


def _look_ahead_claims(weaken, trials=400):
    """For random functions and points u shortly before a zero: the look-ahead's proved
    reach r (``ndof._reach`` at u + LOOK h_safe, given the kernel's curvature bound b
    divided by ``weaken``; h_safe from b itself) against g sampled on [u + h_safe, u + r).
    Returns (claims beyond the safe step, claims that a sampled zero contradicts)."""
    from stickslip._kernels.ndof import LOOK, _reach, _safe
    rng = np.random.default_rng(11)
    window = 2.0
    claims = wrong = 0
    grid = np.linspace(0.0, 8.0, 8001)
    for _ in range(trials):
        lam, acoef, P, w, p, l = _modal_case(rng)
        gs = _g(grid, lam, acoef, P, w, p, l)[0]
        down = np.flatnonzero((gs[:-1] > 0.0) & (gs[1:] <= 0.0))
        if down.size == 0:
            continue
        u = max(0.0, grid[rng.choice(down)] - rng.uniform(0.0, 1.0))
        g0, g10 = _g(np.array([u]), lam, acoef, P, w, p, l)
        if g0[0] <= 0.0:
            continue
        b = bounds(u, lam, acoef, P, w, True, np.zeros(1), 0.0, window, np.zeros(4))[0]
        hs = _safe(g0[0], g10[0], b)
        y = min(LOOK * hs, window)
        if not y > hs:
            continue
        gy, g1y = _g(np.array([u + y]), lam, acoef, P, w, p, l)
        r = _reach(gy[0], g1y[0], hs, y, b / weaken)
        if r > hs:
            claims += 1
            s = u + hs + (r - hs) * np.linspace(0.0, 1.0, 2001)[:-1]
            wrong += bool(np.any(_g(s, lam, acoef, P, w, p, l)[0] <= 0.0))
    return claims, wrong


def test_look_ahead_proves_only_root_free_stretches():
    """The look-ahead's backward bound (``ndof._reach``): wherever it proves a function
    positive beyond its safe step (the whole look-ahead stretch, or up to the backward
    bound's root where the point overshot a zero), sampling finds no zero there; the claim
    is made often (not vacuous), and given half the curvature bound the same check finds
    false claims (it catches a proof too weak for its bound)."""
    claims, wrong = _look_ahead_claims(1.0)
    assert claims >= 200 and wrong == 0, (claims, wrong)
    assert _look_ahead_claims(2.0)[1] > 0
