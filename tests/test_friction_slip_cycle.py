"""The stick-slip cycle continued from its grazing to the Hopf point (issue 21:
analysis/orbits/slip_cycle.continue_slip_cycle), against independent methods: the Hopf
point's closed form and period, and solve_ivp closing each continued orbit in pure slip."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import stickslip as ss
from stickslip.analysis.orbits.slip_cycle import continue_slip_cycle
from stickslip.friction import Stribeck

S, K, VS, LAM = 1.0, 0.5, 0.5, 0.05


@pytest.fixture(scope="module")
def branch():
    osc = ss.Oscillator(friction=Stribeck(S, K, VS), u0=0.0, lam=LAM, xv=1.0)
    return continue_slip_cycle(ss.cycle_grazing(osc, "xv", (2.5, 3.5)))


def test_cycle_from_its_grazing_meets_the_hopf_point(branch):
    xv_h = VS * math.log((S - K) / (VS * LAM))          # lam + mu'(xv) = 0
    assert branch.meets and branch.hopf is not None
    assert abs(branch.xv_limit - xv_h) <= 1e-8
    assert abs(branch.period_limit - 2 * math.pi) <= 1e-8   # omega_H = 1 (zero damping)
    assert 0 < branch.grazing.value - branch.xv[0] <= 1e-2      # starts next to the grazing
    assert np.all(np.diff(branch.amplitude) < 0) and np.all(np.diff(branch.xv) < 0)


def test_continued_orbits_close_in_pure_slip_under_solve_ivp(branch):
    law = Stribeck(S, K, VS)
    for i in np.linspace(0, len(branch.xv) - 2, 4).astype(int):
        a, xv, T = branch.amplitude[i], branch.xv[i], branch.period[i]
        x_eq = law.mu(xv)                                # w = -xv < 0: sig = -1, x* = mu(xv)

        def rhs(t, y):
            return [y[1], -LAM * y[1] - y[0] + law.mu(xv - y[1])]
        sol = solve_ivp(rhs, (0, T), [x_eq + a, 0.0], method="DOP853", rtol=1e-12,
                        atol=1e-13, dense_output=True)
        assert abs(sol.y[0, -1] - (x_eq + a)) <= 1e-8 and abs(sol.y[1, -1]) <= 1e-8, i
        v = sol.sol(np.linspace(0, T, 4001))[1]
        assert np.all(v < xv), i                         # never reaches belt speed


def test_continue_slip_cycle_refuses_what_is_not_a_grazing():
    eq = ss.find_equilibrium(ss.Oscillator(friction=Stribeck(S, K, VS), u0=0.0, lam=LAM,
                                           xv=1.0))
    with pytest.raises(ValueError, match="grazing must be the SpecialPoint of cycle_grazing"):
        continue_slip_cycle(eq)
