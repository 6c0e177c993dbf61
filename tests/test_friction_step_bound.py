"""The rigorous bound of a series step (core/interval/series_step.py, issue 21) against a
30-digit mpmath Taylor integration (mpmath.odefun) of the same step from the same start, on
random laws, forcings and starts: the bound holds on every step and is meaningful (finite
and below 1e-13 for the laws analytic on the step)."""

import mpmath as mp
import numpy as np
import pytest
from friction_reference import law_mu

import stickslip as ss
from stickslip._kernels.layout import AMP, HEAD, NH, OM, PSI, STRIDE
from stickslip.core.interval.series_step import step_bound
from stickslip.friction import Custom, Rational, Stribeck

CASES = 60


def _random_case(rng):
    static = rng.uniform(0.5, 2.0)
    if rng.random() < 0.3:
        law = Rational(static, rng.uniform(0.0, 2.0))
    else:
        shape = float(rng.integers(1, 5)) if rng.random() < 0.7 else rng.uniform(1.0, 6.0)
        law = Stribeck(static, static * rng.uniform(0, 1), rng.uniform(0.1, 1.0), shape=shape,
                       viscous=rng.uniform(0, 0.3))
    osc = ss.Oscillator(friction=law, u0=rng.uniform(0, 1.5), eta=rng.uniform(0.3, 2.0),
                        M=int(rng.integers(1, 4)), N=1, lam=rng.uniform(0, 0.4),
                        xv=rng.uniform(-0.5, 0.5))
    sig = int(rng.choice([-1, 1]))
    v = osc.xv + sig * rng.uniform(0.05, 1.5)       # off belt speed: s > 0 on the step
    return osc, rng.uniform(0, 20), rng.uniform(-2, 2), v, sig


def _reference(osc, t, x, v, sig, h):
    """(x, v) at t + h by mpmath.odefun at 30 digits, the row's forcing taken as exact."""
    mp.mp.dps = 30
    prm = osc.row
    harm = [(mp.mpf(float(prm[o + AMP])), mp.mpf(float(prm[o + OM])), mp.mpf(float(prm[o + PSI])))
            for o in (HEAD + STRIDE * k for k in range(int(prm[NH])))]
    lam, xv, mu = mp.mpf(osc.lam), mp.mpf(osc.xv), law_mu(osc.law)
    F = lambda tt: sum((a * mp.cos(om * tt + p) for a, om, p in harm), mp.mpf(0))  # noqa: E731
    sol = mp.odefun(lambda tt, y: [y[1], -lam * y[1] - y[0] - sig * mu(sig * (y[1] - xv))
                                   + F(tt)], mp.mpf(t), [mp.mpf(x), mp.mpf(v)])
    return sol(mp.mpf(t) + mp.mpf(h))


def test_step_bound_holds_against_30_digits_on_random_steps():
    rng = np.random.default_rng(2121)
    finite = 0
    for i in range(CASES):
        osc, t, x, v, sig = _random_case(rng)
        b = step_bound(osc, t, x, v, sig)
        assert b.h > 0 and b.bound > 0
        y = _reference(osc, t, x, v, sig, b.h)
        err = max(abs(float(y[0] - b.x)), abs(float(y[1] - b.v)))
        assert err <= b.bound, (i, osc, err, b)
        if b.bound < float("inf"):
            finite += 1
            assert b.bound <= 1e-13, (i, osc, b)
    assert finite >= 0.9 * CASES


def test_step_bound_is_infinite_where_the_law_is_not_analytic():
    # a real shape at belt speed: s^1.5 with s = 0 on the disc (the frozen start)
    osc = ss.Oscillator(friction=Stribeck(1.0, 0.4, 0.3, shape=1.5), u0=0.6, eta=0.9,
                        lam=0.1, xv=0.4)
    assert step_bound(osc, 0.3, 0.1, 0.4, 1).bound == float("inf")


def test_step_bound_refuses_a_custom_law():
    osc = ss.Oscillator(friction=Custom(lambda s: 1.0, lambda s: 0.0), u0=0.5)
    with pytest.raises(ValueError, match="covers Stribeck, Rational and Coulomb"):
        step_bound(osc, 0.0, 0.0, 1.5, 1)
