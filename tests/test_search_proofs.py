"""The lemmas behind the event search, checked on random cubics with known derivatives.

Each helper of ``stickslip._kernels.events`` turns g, g', g'' at one point and bounds of
|g''| and |g'''| into a statement about g on a stretch of time.  For a cubic q the bounds can
be made exact (|q'''| = 6 |c3|, |q''| at the window's ends), which is the tightest case the
lemmas allow: any statement that is too strong shows up as a sampled point where it fails.
(The window step keeps a factor 3 in hand on a cubic, u^2 w/2 against u^3/6: a window term
cut to a quarter fails here, one cut in half still holds.)
"""

import numpy as np
import pytest

from stickslip._kernels.events import (EPS, back_reach, certified, look_ahead, safe_step,
                                       window_step)

N_CASES = 4000
HORIZON = 20.0


def cubic(rng, scale=1.0):
    """Coefficients c0..c3 of a random cubic (c0 > 0: the function starts positive)."""
    c = rng.normal(0.0, scale, 4)
    c[0] = abs(c[0]) * 10.0 ** rng.uniform(-8, 0)
    return c


def value(c, u):
    return c[0] + u * (c[1] + u * (c[2] + u * c[3]))


def curvature_bound(c, w):
    """max |q''| on [0, w] (q'' is linear) and |q'''|."""
    return max(abs(2 * c[2]), abs(2 * c[2] + 6 * c[3] * w)), 6 * abs(c[3])


@pytest.mark.parametrize("seed", range(3))
def test_window_step_never_jumps_a_root(seed):
    rng = np.random.default_rng(seed)
    checked = 0
    for _ in range(N_CASES):
        c = cubic(rng)
        c[3] = -abs(c[3])           # a falling curvature: the window term is the worst case
        # b2 is a bound of |g''| for any step (here: up to the horizon checked)
        b2, b3 = curvature_bound(c, HORIZON)
        # windows about as long as the distance to the first root (as in the search near
        # a root), where an overlong step would show
        roots = np.roots(c[::-1])
        real = roots[(abs(roots.imag) < 1e-12) & (roots.real > 0)].real
        if len(real) == 0:
            continue
        wnd = real.min() * rng.uniform(0.7, 1.5)
        h = window_step(c[0], c[1], 2 * c[2], b2, b3, wnd)
        if not 0.0 < h <= HORIZON:
            continue
        u = np.linspace(0.0, h, 2001)[:-1]
        assert np.all(value(c, u) > -1e-15 * (1 + np.abs(c).sum())), (c, wnd, h)
        checked += 1
    assert checked > N_CASES // 2


@pytest.mark.parametrize("seed", range(3))
def test_back_reach_proves_only_what_holds(seed):
    """q(u) = g(p - u): 0 means q > 0 on (0, w]; u1 > 0 means q > 0 on [u1, w] and a root of
    q in [0, u1] (the first root after p - w)."""
    rng = np.random.default_rng(100 + seed)
    outcomes = {"covered": 0, "overshoot": 0, "refused": 0}
    for _ in range(N_CASES):
        c = cubic(rng)
        if rng.random() < 0.3:
            c[0] = -c[0]                              # p beyond a root
        w = 10.0 ** rng.uniform(-3, 0.5)
        b2, b3 = curvature_bound(c, w)
        tol = 4 * EPS
        # g(p) = q(0), g'(p) = -q'(0), g''(p) = q''(0)
        lo = back_reach(c[0], -c[1], 2 * c[2], b2, b3, w, tol)
        u = np.linspace(0.0, w, 4001)
        q = value(c, u)
        if lo < 0.0:
            outcomes["refused"] += 1
        elif lo == 0.0:
            outcomes["covered"] += 1
            assert np.all(q[1:] > 0.0) and q[0] >= -tol, (c, w)
        else:
            outcomes["overshoot"] += 1
            assert c[0] < 0.0 and lo <= w
            assert np.all(q[u >= lo] > 0.0), (c, w, lo)
            assert value(c, lo) >= -1e-15 and c[0] < 0.0      # a root in [0, lo]
    assert min(outcomes.values()) > 50, outcomes


@pytest.mark.parametrize("seed", range(3))
def test_certified_root_is_the_first_root_to_rounding(seed):
    rng = np.random.default_rng(200 + seed)
    accepted = 0
    for _ in range(N_CASES):
        a = 10.0 ** rng.uniform(-2, 1)                 # |g'| at the point
        d = 10.0 ** rng.uniform(-9, -3)                # distance to the root, roughly
        c2, c3 = rng.normal(0.0, 1.0, 2)
        c = np.array([a * d, -a, c2, c3])
        r = certified(c[0], c[1], 2 * c[2], 6 * abs(c[3]) * (1 + rng.random()))
        if r < 0.0:
            continue
        accepted += 1
        roots = np.roots(c[::-1])
        real = np.sort(roots[(abs(roots.imag) < 1e-30) & (roots.real > 0)].real)
        first = real[0]
        # one Newton step on the cubic in long double polishes numpy's root
        cl = c.astype(np.longdouble)
        f = cl[0] + first * (cl[1] + first * (cl[2] + first * cl[3]))
        fp = cl[1] + first * (2 * cl[2] + first * 3 * cl[3])
        first = float(np.longdouble(first) - f / fp)
        assert abs(r - first) <= 2 * EPS + 4 * np.spacing(first), (c, r, first)
    assert accepted > N_CASES // 4


def test_look_ahead_stays_within_reach():
    """The guess is beyond the safe step only by at most LOOK safe steps (or 0: none)."""
    from stickslip._kernels.events import LOOK
    rng = np.random.default_rng(7)
    for _ in range(N_CASES):
        c = cubic(rng)
        h = safe_step(c[0], c[1], 2 * abs(c[2]) + 1.0)
        u = look_ahead(c[0], c[1], 2 * c[2], h)
        assert u == 0.0 or (0.0 < u <= LOOK * h * (1 + 1e-15)), (c, h, u)
