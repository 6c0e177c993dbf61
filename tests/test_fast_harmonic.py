"""The searches' step with the fast harmonic bounded apart (issue 23).

``events.slip_split_step`` and ``events.stick_split_step`` claim that the switching function
stays positive for the whole step they return.  Checked here on random oscillators with a fast
harmonic, against the closed form sampled densely over each step: a step that is too long
(say one that forgets the fast harmonic's amplitude) shows up as a sampled point where the
switching function is already negative.  And the point of the lever: a fast harmonic no
longer costs a dozen evaluations per event.
"""

import numpy as np
import pytest

import stickslip as ss
from stickslip.core import _runner as R
from stickslip._kernels.closed_form import (NO_FWD, needed_friction, slip_bounds, slip_eval,
                                            slip_setup, slip_state, stick_eval)
from stickslip._kernels.engine import run_map
from stickslip._kernels.events import ROUND, slip_split_step, stick_split_step
from stickslip._kernels.layout import KFAST, XFS, XV

SAMPLES = 400


def fast_oscillators(rng, n):
    """Random two-harmonic oscillators whose second harmonic is fast (Omega >= 5)."""
    out = []
    while len(out) < n:
        osc = ss.Oscillator(eta=float(rng.uniform(0.5, 3.0)), M=int(rng.integers(5, 30)),
                            N=1, u0=float(rng.uniform(0.1, 2.0)),
                            lam=float(rng.choice([0.0, rng.uniform(0.0, 1.5)])),
                            xv=float(rng.uniform(-2.0, 2.0)))
        if osc._row[KFAST] >= 0:
            out.append(osc)
    return out


def test_kfast_marks_only_fast_harmonics():
    assert ss.Oscillator(eta=2.304, M=9, N=1)._row[KFAST] == 1       # Omega = 20.7
    assert ss.Oscillator(eta=2.304, M=3, N=5)._row[KFAST] == -1      # the paper: 2.3, 1.4
    assert ss.Oscillator(eta=2.304, M=3, N=5, u0=0.0)._row[KFAST] == -1


@pytest.mark.parametrize("seed", range(2))
def test_slip_split_step_never_jumps_a_root(seed):
    rng = np.random.default_rng(seed)
    proved = 0
    for osc in fast_oscillators(rng, 12):
        prm = osc._row
        for _ in range(40):
            sig = float(rng.choice([-1.0, 1.0]))
            t0 = float(rng.uniform(0.0, 10.0))
            x0, v0 = rng.normal(0.0, 2.0, 2)
            X, V, c0, s0 = slip_setup(prm, t0, x0, v0, sig, NO_FWD)[:4]
            s = float(rng.uniform(0.0, 3.0))
            q = slip_eval(prm, t0, sig, X, V, c0, s0, s)
            g = sig * (q[1] - prm[XV])
            if not g > 0.0:
                continue
            tol = ROUND * (abs(prm[XV]) + abs(q[1]) + q[5])
            b3 = slip_bounds(prm, q[5], q[6], np.inf)[0]
            h = slip_split_step(prm, sig, g, sig * q[2], b3, q[10], q[11], tol)
            if not 0.0 < h < np.inf:
                continue
            proved += 1
            for u in np.linspace(0.0, h, SAMPLES, endpoint=False)[1:]:
                v = slip_state(prm, t0, sig, X, V, c0, s0, s + u)[1]
                assert sig * (v - prm[XV]) > 0.0, (osc, sig, t0, x0, v0, s, u, h)
    assert proved > 50         # the step proved something often enough to be tested


@pytest.mark.parametrize("seed", range(2))
def test_stick_split_step_never_jumps_a_threshold(seed):
    rng = np.random.default_rng(100 + seed)
    proved = 0
    for osc in fast_oscillators(rng, 12):
        prm = osc._row
        xfs, xv = prm[XFS], prm[XV]
        for _ in range(40):
            t = float(rng.uniform(0.0, 10.0))
            x = float(rng.uniform(-xfs, xfs))
            q = stick_eval(prm, t, x)
            dp, dm = xfs - q[0], xfs + q[0]
            if not (dp > 0.0 and dm > 0.0):
                continue
            tol = ROUND * (xfs + abs(x) + 3.0)
            h = stick_split_step(prm, dp, dm, q[1], q[8], q[9], tol)
            if not 0.0 < h < np.inf:
                continue
            proved += 1
            for u in np.linspace(0.0, h, SAMPLES, endpoint=False)[1:]:
                G = needed_friction(prm, t + u, x + xv * u)[0]
                assert abs(G) < xfs, (osc, t, x, u, h)
    assert proved > 50


def evaluations_per_event(osc, n=3000):
    out = [np.empty(n) for _ in range(5)]
    st = R.start_state(osc, 0.0, None, 0.0)
    count, status, _, events, evals = run_map(osc._row, n, 0, st, *out, R.MAX_STEPS,
                                              R.s_cap(osc), R.event_budget(n, 0))
    assert count == n and status == 0
    return evals / events


def test_fast_harmonic_costs_few_evaluations_per_event():
    # 12.8 evaluations per event before the fast harmonic was bounded apart
    assert evaluations_per_event(ss.Oscillator(eta=2.304, M=9, N=1)) < 9.0
