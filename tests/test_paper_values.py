"""The paper's numbers: the Lyapunov exponent of Fig. 4b and the period-doubling route of Fig. 6.

Lyapunov exponent, M = 3, N = 5, eta = 2.304 (paper: A -> 0.051).  The exponent is a time
average over a chaotic orbit; its statistical error is measured here, not assumed: the
n = 500 000 terms ln|H'| are cut into 50 blocks of 10 000 (much longer than the correlation
time of the map, so the block means are nearly independent) and the standard error of the
mean is std(block means)/sqrt(50), ~4e-4.  Measured here (n = 5e5, starts x0 = 0, 1, -2):
0.05089, 0.05171, 0.05201 (+-0.00035 each), mean 0.05154 +- 0.00021; with n = 1e6 and four
starts (x0 = 0, 1, -2, 3): 0.0511, 0.0518, 0.0519, 0.0513, each +-0.00027.  The paper quotes
3 digits (+-0.0005).  Each
start must agree with 0.051 within 0.0005 + 4 standard errors, and their mean within
0.0005 + 4 standard errors of the mean.

Period doubling, M = N = 1, eta in [1.955, 1.980] (Fig. 6): located with this engine
(map_batch over a grid, 4000 points after 20 000-40 000 transient breakaways, period by
classify.detect_period): period 5 up to eta ~ 1.95910, 10 up to ~1.96016, 20 up to ~1.960243,
40 up to ~1.960263, 80 up to ~1.960268, then chaos (A ~ +0.04 to +0.13 over [1.9604, 1.9633]).
The test checks the structure at one eta inside each window.
"""

import numpy as np

import stickslip as ss
from stickslip.analysis.classify import detect_period
from stickslip.core.maps import map_batch, pack_rows, start_states

PAPER_A = 0.051
PAPER_DIGITS = 0.0005
N_LYAP = 500_000
BLOCKS = 50


def block_error(res):
    """Standard error of the exponent from block means of ln|H'|."""
    terms = np.diff(res.running * np.arange(1, res.n + 1), prepend=0.0)
    means = terms[: res.n // BLOCKS * BLOCKS].reshape(BLOCKS, -1).mean(axis=1)
    return means.std(ddof=1) / np.sqrt(BLOCKS)


def test_lyapunov_exponent_fig4b(paper_osc):
    values, errors = [], []
    for x0 in (0.0, 1.0, -2.0):
        res = ss.lyapunov(paper_osc, n=N_LYAP, transient=1000, x0=x0)
        assert res.stop_reason is None and res.n == N_LYAP
        err = block_error(res)
        print(f"x0={x0}: A = {res.exponent:.5f} +- {err:.5f} (running-mean spread "
              f"{res.error:.5f}); flow exponent {res.flow_exponent:.5f} per unit time")
        assert err < 1e-3
        assert abs(res.exponent - PAPER_A) <= PAPER_DIGITS + 4 * err
        assert res.exponent > 5 * err          # positive: chaos
        values.append(res.exponent)
        errors.append(err)
    mean, err = np.mean(values), np.sqrt(np.sum(np.square(errors))) / len(values)
    print(f"mean A = {mean:.5f} +- {err:.5f}")
    assert abs(mean - PAPER_A) <= PAPER_DIGITS + 4 * err


# (eta, expected period of the map H, 0 = chaos), one eta inside each window
CASCADE = [(1.9580, 5), (1.9596, 10), (1.96020, 20), (1.960255, 40), (1.9610, 0),
           (1.9625, 0)]


def test_period_doubling_route_fig6():
    oscs = [ss.Oscillator(eta=eta) for eta, _ in CASCADE]
    n = 4000
    orbits = map_batch(pack_rows(oscs), n, 30_000, start_states(oscs), keep=1024)
    A = orbits.exponents(n)
    period = detect_period(orbits.phi, max_period=320, tol=1e-7)
    for (eta, expect), p, a in zip(CASCADE, period, A):
        print(f"eta = {eta}: period {p}, A = {a:+.4f}")
    assert list(period) == [p for _, p in CASCADE]
    # periodic windows contract, the chaotic ones stretch (A well above 0)
    assert np.all(A[:4] < 0) and np.all(A[4:] > 0.02)
