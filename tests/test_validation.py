"""Bad input raises ValueError whose message names the parameter and its allowed range."""

import math

import numpy as np
import pytest

import stickslip as ss

OSC = ss.Oscillator(eta=2.304, M=3, N=5)
BAD_NUMBERS = [math.nan, math.inf, -math.inf]


def raises(match, f, *args, **kw):
    with pytest.raises(ValueError, match=match):
        f(*args, **kw)


# -- the oscillator ---------------------------------------------------------------------
@pytest.mark.parametrize("name, value, match", [
    ("lam", -0.1, r"lam must be >= 0"),
    ("lam", -1e-300, r"lam must be >= 0"),
    ("eta", 0.0, r"eta must be > 0"),
    ("eta", -2.0, r"eta must be > 0"),
    ("u0", -0.5, r"u0 must be >= 0"),
    ("xfk", -1.0, r"xfk must be >= 0"),
    ("xfs", 2.0, r"xfs must be >= xfk"),           # default xfk = 2.5
    ("M", 0, r"M must be a positive integer"),
    ("M", -3, r"M must be a positive integer"),
    ("N", 2.5, r"N must be a positive integer"),
    ("N", "5", r"N must be a positive integer"),
    ("M", True, r"M must be a positive integer"),
    ("eta", "fast", r"eta must be a real number > 0"),
    ("lam", None, r"lam must be a real number >= 0"),
    ("xv", [1.0], r"xv must be a real number"),
    ("u0", 1 + 2j, r"u0 must be a real number >= 0"),
])
def test_bad_oscillator_parameter(name, value, match):
    raises(match, ss.Oscillator, **{name: value})
    raises(match, OSC.replace, **{name: value})


@pytest.mark.parametrize("name", ["eta", "u0", "lam", "xfk", "xfs", "xv"])
@pytest.mark.parametrize("value", BAD_NUMBERS)
def test_non_finite_parameter(name, value):
    raises(rf"{name} must be finite", ss.Oscillator, **{name: value})


def test_not_coprime():
    raises(r"M and N must be coprime.*M=3, N=5", ss.Oscillator, M=6, N=10)


def test_integer_valued_floats_are_accepted():
    assert ss.Oscillator(M=3.0, N=np.int64(5)).M == 3


def test_unknown_parameter():
    raises(r"unknown parameter.*'mu'.*allowed", OSC.replace, mu=1.0)
    raises(r"unknown parameter.*'eta'", ss.Oscillator.general, 1.0, (1.0,), (1,), eta=2.0)


@pytest.mark.parametrize("kw, match", [
    ({"amplitudes": (1.0, -0.5), "multiples": (1, 2)}, r"amplitudes\[1\] must be >= 0"),
    ({"amplitudes": (1.0,), "multiples": (0,)}, r"multiples\[0\] must be a positive integer"),
    ({"amplitudes": (1.0,), "multiples": (1.5,)}, r"multiples\[0\] must be a positive integer"),
    ({"amplitudes": (1.0,), "multiples": (1,), "phases": (math.nan,)}, r"phases\[0\] must be finite"),
    ({"amplitudes": (math.inf,), "multiples": (1,)}, r"amplitudes\[0\] must be finite"),
    ({"amplitudes": (1.0, 2.0), "multiples": (1,)}, r"same length"),
    ({"amplitudes": (), "multiples": ()}, r"at least one harmonic"),
])
def test_bad_general_forcing(kw, match):
    raises(match, ss.Oscillator.general, 0.7, **kw)


@pytest.mark.parametrize("omega", [0.0, -1.0, math.nan, math.inf])
def test_bad_general_frequency(omega):
    raises(r"omega must be", ss.Oscillator.general, omega, (1.0,), (1,))


# -- starts and run lengths -------------------------------------------------------------
@pytest.mark.parametrize("name", ["x0", "v0", "t0"])
@pytest.mark.parametrize("value", BAD_NUMBERS + ["0"])
def test_bad_start(name, value):
    match = rf"{name} must be (finite|a real number)"
    raises(match, ss.simulate, OSC, 10.0, **{name: value})
    raises(match, ss.stick_slip_map, OSC, 10, **{name: value})
    raises(match, ss.lyapunov, OSC, 10, **{name: value})
    raises(match, ss.poincare_section, OSC, 10, **{name: value})


@pytest.mark.parametrize("value", BAD_NUMBERS + [None, "10"])
def test_bad_t_end(value):
    raises(r"t_end must be (finite|a real number)", ss.simulate, OSC, value)


def test_t_end_before_t0():
    raises(r"t_end must be >= t0", ss.simulate, OSC, 5.0, t0=6.0)
    assert len(ss.simulate(OSC, 6.0, t0=6.0).t) == 0       # t_end == t0 is allowed


@pytest.mark.parametrize("dt", [0.0, -0.1, math.nan, math.inf])
def test_bad_dt(dt):
    raises(r"dt must be", ss.simulate, OSC, 10.0, dt=dt)


def test_a_vast_sample_count_is_one_short_message():
    """A span of 1e300 (or one whose sample count overflows a float) in steps of dt: one
    ValueError naming dt and its bound, not a 300-digit count or an OverflowError."""
    with pytest.raises(ValueError) as e:
        ss.simulate(OSC, 1e300, dt=0.01)
    assert str(e.value).startswith("dt gives 1e+302 samples; dt must be >= ")
    assert len(str(e.value)) < 120
    raises(r"dt gives inf samples; dt must be >= 3.4e\+300", ss.simulate, OSC, 1.7e308,
           dt=1e-3)


def test_a_time_outside_the_trajectory_names_it_as_a_plain_number():
    tr = ss.simulate(OSC, 10.0, dt=0.5)
    raises(r"t must be finite and in \[0.0, 10.0\] \(the simulated span\); got 20.0, "
           r"nan$", tr, [1.0, 20.0, math.nan])


@pytest.mark.parametrize("f", [ss.stick_slip_map, ss.lyapunov, ss.poincare_section])
@pytest.mark.parametrize("n", [0, -5, 2.5, "10", None, True])
def test_bad_n(f, n):
    raises(r"n must be an integer in \[1, ", f, OSC, n)


@pytest.mark.parametrize("f", [ss.stick_slip_map, ss.lyapunov, ss.poincare_section])
@pytest.mark.parametrize("transient", [-1, 1.5, None])
def test_bad_transient(f, transient):
    raises(r"transient must be an integer in \[0, ", f, OSC, 10, transient=transient)


@pytest.mark.parametrize("phase", [-0.1, 2 * math.pi, 7.0, math.nan])
def test_bad_section_phase(phase):
    raises(r"phase must be", ss.poincare_section, OSC, 10, phase=phase)


@pytest.mark.parametrize("f, args", [(ss.simulate, (10.0,)), (ss.stick_slip_map, (10,)),
                                     (ss.lyapunov, (10,)), (ss.poincare_section, (10,))])
def test_not_an_oscillator(f, args):
    raises(r"osc must be a stickslip.Oscillator", f, {"eta": 2.304}, *args)
