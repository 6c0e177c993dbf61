"""Symmetries of the equation of motion, as tests (issue 6).

* mirror: x -> -x with x_v -> -x_v and F -> -F (every harmonic's phase + pi) maps solutions to
  solutions, so the events keep their times and kinds, x and the mode change sign;
* scaling: x, x_v, x_fk, x_fs and every amplitude times c > 0 leaves the equation invariant
  with x -> c x and the same time, so every event time is unchanged;
* shift: F has period T = 2 pi N / eta, so starting a whole number of periods later shifts
  every breakaway by that time and leaves the map (phases, positions) unchanged.

A heavier random version of each runs in ``python -m verification.fuzz --heavy``.
"""

import math

import numpy as np
import pytest

import stickslip as ss
from verification.symmetries import mirror, scaled


def _general(osc):
    """The same oscillator written as a general forcing."""
    amps, mults, phases = osc.harmonics()
    return ss.Oscillator.general(osc.omega, amps, mults, phases, lam=osc.lam, xfk=osc.xfk,
                                 xfs=osc.xfs, xv=osc.xv)


CASES = [
    ss.Oscillator(eta=2.304, M=3, N=5),                          # the paper's chaotic case
    ss.Oscillator(eta=1.97, u0=0.3, lam=0.05),
    ss.Oscillator.general(0.8, [0.6, 0.4, 0.2], [1, 2, 5], [0.3, 1.1, 4.0], lam=0.4,
                          xfk=1.0, xfs=1.7, xv=0.6),
    ss.Oscillator.general(1.0, [2.0, 0.5], [1, 3], [0.0, 2.0], lam=2.0, xfk=0.5, xfs=1.5,
                          xv=-0.3),                              # critical damping, x_v < 0
]
STARTS = [dict(), dict(x0=0.7, v0=-1.3, t0=2.0)]


def _events(osc, t_end, **start):
    tr = ss.simulate(osc, t_end, max_events=60, **start)
    assert len(tr.events) >= 10
    return tr.events


def test_the_general_form_of_the_paper_forcing_is_the_same_oscillator():
    osc = CASES[0]
    a, b = _events(osc, 80.0), _events(_general(osc), 80.0)
    assert len(a) == len(b)
    np.testing.assert_allclose(a.time, b.time, rtol=0, atol=1e-12)
    assert (a.kind == b.kind).all()


@pytest.mark.parametrize("osc", CASES)
@pytest.mark.parametrize("start", STARTS)
def test_mirror_maps_the_motion_exactly(osc, start):
    m = mirror(osc)
    mstart = {k: -v if k in ("x0", "v0") else v for k, v in start.items()}
    a, b = _events(osc, 80.0, **start), _events(m, 80.0, **mstart)
    n = min(len(a), len(b), 40)
    assert (a.kind[:n] == b.kind[:n]).all()
    assert (a.mode[:n] == -b.mode[:n]).all()
    np.testing.assert_allclose(a.time[:n], b.time[:n], rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.x[:n], -b.x[:n], rtol=0, atol=1e-10)


@pytest.mark.parametrize("osc", CASES)
@pytest.mark.parametrize("c", [2.0, 0.37, 1e3])
def test_scaling_scales_x_and_keeps_every_event_time(osc, c):
    s = scaled(osc, c)
    start = dict(x0=0.7, v0=-1.3, t0=2.0)
    a = _events(osc, 80.0, **start)
    b = _events(s, 80.0, x0=c * 0.7, v0=c * -1.3, t0=2.0)
    n = min(len(a), len(b), 40)
    assert (a.kind[:n] == b.kind[:n]).all()
    np.testing.assert_allclose(a.time[:n], b.time[:n], rtol=0, atol=1e-10)
    np.testing.assert_allclose(c * a.x[:n], b.x[:n], rtol=0, atol=1e-10 * c)


def test_power_of_two_scaling_is_bitwise():
    """c = 2 is exact in binary: every event time must agree to the last bit or close."""
    osc = CASES[0]
    a, b = _events(osc, 80.0), _events(scaled(osc, 2.0), 80.0)
    np.testing.assert_allclose(a.time, b.time, rtol=0, atol=4e-15 * 80)


@pytest.mark.parametrize("osc", CASES[:3])
@pytest.mark.parametrize("k", [1, 7, 1000])
def test_shift_by_whole_periods_leaves_the_map_unchanged(osc, k):
    T = osc.period
    a = ss.stick_slip_map(osc, 40, transient=0, x0=0.3, t0=0.5)
    b = ss.stick_slip_map(osc, 40, transient=0, x0=0.3, t0=0.5 + k * T)
    assert len(a) == len(b) == 40
    d = (a.phi - b.phi + math.pi) % (2 * math.pi) - math.pi
    assert np.max(np.abs(d)) < 1e-9
    np.testing.assert_allclose(b.t - a.t, k * T, rtol=0, atol=1e-9 * (1 + k * T) * 1e-3)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-9)
    assert (a.direction == b.direction).all()
