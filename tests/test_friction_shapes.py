"""Stribeck laws of any real shape in [1, 16] (issue 21): the power recurrence of
_kernels/series.py (z = u^shape by g f' = p g' f where u > 0, a frozen start where u = 0)
against an independent 20-digit reference, and H' against finite differences.

The reference is classical RK4 at 20 digits with Richardson extrapolation
(tests/friction_reference.py: rk4_slip_root), not a Taylor series: for a shape that is not
whole the slip from belt speed is not analytic in t (s^shape, s ~ t at a reversal), and
mpmath.odefun's Taylor steps crawl there.
"""

import numpy as np
import pytest
from friction_reference import LawReference, rk4_slip_root

import stickslip as ss
from stickslip.friction import Stribeck

FORCED = dict(u0=0.6, eta=0.9, lam=0.1, xv=0.4)
SHAPES = {
    "1.5 forced": (Stribeck(1.0, 0.4, 0.3, shape=1.5, viscous=0.05), FORCED),
    "1.25 forced": (Stribeck(1.0, 0.4, 0.3, shape=1.25), FORCED),
    "2.7 unforced": (Stribeck(1.0, 0.4, 0.3, shape=2.7, viscous=0.05),
                     dict(u0=0.0, lam=0.05, xv=0.3)),
    "9.5 forced": (Stribeck(1.0, 0.4, 0.3, shape=9.5, viscous=0.05), FORCED),
}


@pytest.mark.parametrize("name", list(SHAPES))
def test_real_shape_event_times_match_20_digit_reference(name):
    law, kw = SHAPES[name]
    osc = ss.Oscillator(friction=law, **kw)
    ev = ss.simulate(osc, t_end=40.0).events
    assert len(ev) >= 4
    ref = LawReference(osc)
    kinds = ref.check_event_times(ev, 3, h=5e-4)
    assert "stick-slip" in kinds            # a frozen start from belt speed was met


def test_whole_shape_by_power_recurrence_matches_cauchy_products():
    """Shape 5 (whole, above 4) takes the power recurrence and the frozen start too: a law
    1e-9 away in shape gives events within 1e-7 (the recurrence is continuous in the shape,
    no branch of it changes at whole shapes)."""
    base = ss.simulate(ss.Oscillator(friction=Stribeck(1.0, 0.4, 0.3, shape=5.0), **FORCED),
                       t_end=60.0).events
    near = ss.simulate(ss.Oscillator(friction=Stribeck(1.0, 0.4, 0.3, shape=5.0 - 1e-9),
                                     **FORCED), t_end=60.0).events
    assert len(base) == len(near) >= 8 and list(base.kind) == list(near.kind)
    assert np.max(np.abs(base.time - near.time)) <= 1e-7


@pytest.mark.parametrize("shape", [1.5, 3.3])
def test_real_shape_map_derivative_against_finite_differences(shape):
    osc = ss.Oscillator(friction=Stribeck(1.2, 0.5, 0.3, shape=shape, viscous=0.05),
                        u0=0.4, eta=0.5, lam=0.1, xv=0.3)
    orbit = ss.stick_slip_map(osc, 4, transient=3)
    assert orbit.stop_reason is None and len(orbit.t) == 4
    d = 1e-6
    for t, direction, der in zip(orbit.t, orbit.direction, orbit.derivative):
        nxt = []
        for t0 in (t - d, t + d):
            x0 = float(ss.core.physics.breakaway_x(osc, osc.omega * t0, int(direction)))
            ev = ss.simulate(osc, t_end=t0 + 100.0, x0=x0, t0=t0).events
            nxt.append(ev.time[(ev.kind == "stick-slip") & (ev.time > t0 + 1e-9)][0])
        fd = (nxt[1] - nxt[0]) / (2 * d)
        assert abs(der - fd) <= 1e-5 * max(1.0, abs(fd)), (t, der, fd)


@pytest.mark.parametrize("shape", [0.5, 0.999, 16.01, float("nan")])
def test_shapes_outside_the_range_are_refused_naming_shape(shape):
    with pytest.raises(ValueError, match=r"shape must be a finite real number in \[1, 16\]"):
        Stribeck(1.0, 0.5, 0.5, shape=shape)


def test_shape_near_one_after_a_reversal_runs_through():
    """Shape 1.0069 from a reversal (s ~ t, u^p at rounding level): the frozen start holds
    u above the rounding level of s, else the step does not move v and the run hits the
    step limit (the fuzz campaign's case 774, seed 21); checked by the fuzz checker."""
    from test_friction_law import check_run
    osc = ss.Oscillator(eta=1.8965052747698554, M=2, N=7, u0=1.8120896788925116,
                        lam=0.47560206505212993, xv=1.747291643352459,
                        friction=Stribeck(0.3732260244751169, 0.20272475342944596,
                                          0.5352801206278296, shape=1.0069005852159458,
                                          viscous=0.22713533354241228))
    check_run(osc, -3.1479196560785816, 0.8908162480313142, 2.0994676948259072, 20.0)


def test_real_shape_does_not_step_past_a_return_to_belt_speed():
    """Shape 4.39 on a sharp law (fuzz seed 22, case 744): u^p's series diverges past the
    next zero of u; a step that went there passed the return to belt speed by.  The first
    slip's end against the 20-digit reference."""
    law = Stribeck(1.8556119101707809, 0.087727546134794, 0.0966535492878912,
                   shape=4.392421205111561, viscous=0.16083395582584392)
    osc = ss.Oscillator(eta=1.0196058123287275, u0=1.469526775040161,
                        lam=0.05818388450845746, xv=-0.4878771441361913, friction=law)
    t0, x0 = 24.590203749763322, -0.08751496350836341
    ev = ss.simulate(osc, t0 + 5.0, x0=x0, t0=t0).events
    t_ref, _, _ = rk4_slip_root(LawReference(osc), t0, x0, osc.xv, 1, t0 + 2.3, h=2e-3)
    assert abs(float(t_ref) - ev.time[1]) <= 1e-10


def test_real_shape_release_is_not_taken_for_a_root():
    """Shape 1.077 released off belt speed (fuzz seed 22, case 886): after the frozen first
    step the root walk's allowance must scale with the step (the scaled series)."""
    from test_friction_law import check_run
    osc = ss.Oscillator(eta=2.9924314938810603, M=3, N=1, u0=0.592091393264241,
                        lam=2.2695883212299295, xv=0.0688970321942906,
                        friction=Stribeck(0.16806166410620574, 0.09303500443987706,
                                          0.16492946931052177, shape=1.076961961164147,
                                          viscous=0.3185983220635382))
    check_run(osc, -4.9636593430347355, 0.0, 49.04138364580027, 20.0)
