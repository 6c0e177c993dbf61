"""Bifurcation diagrams of an n-DOF System (issue 22) and the one path grammar: each
against an independent method (the seed's diagram of the Oscillator, the solve_ivp
reference, single runs from the carried state)."""

import math

import numpy as np
import pytest
from ndof_reference import reference_run
from test_ndof import TWO

from stickslip import Oscillator, System, bifurcation
from stickslip.analysis.parameters import oscillators_along
from stickslip.analysis.paths import dimension, parse_path
from stickslip.analysis.system_parameters import system_with

OSC = Oscillator(eta=0.55, u0=1.0, lam=0.05)


def test_one_mass_breakaway_diagram_is_the_seed_diagram():
    """The one-mass System's diagram on its breakaway section, along damping[0] (the
    Oscillator's lam), is the seed's diagram along lam: the same breakaway positions and
    phases to 1e-10, directions, periods, and the largest exponent per iterate
    (per unit time times the time per breakaway) equal to the exponent of H."""
    vals = [0.05, 0.12]
    seed = bifurcation(OSC, "lam", vals, n=8, transient=30, progress=False)
    ds = bifurcation(OSC.system, "damping[0]", vals, n=8, transient=30, section="breakaway")
    assert ds.q.dims == ("damping_0", "iterate", "dof")
    np.testing.assert_allclose(ds.q.values[:, :, 0], seed.x.values, rtol=0, atol=1e-10)
    gap = np.remainder(OSC.omega * ds.t.values - seed.phi.values + math.pi, 2 * math.pi) \
        - math.pi
    assert np.abs(gap).max() < 1e-10
    np.testing.assert_array_equal(ds.direction.values, seed.direction.values)
    np.testing.assert_array_equal(ds.period.values, seed.period.values)
    per_iterate = ds.lyapunov.values * np.diff(ds.t.values, axis=1).mean(axis=1)
    np.testing.assert_allclose(per_iterate, seed.lyapunov.values, rtol=0, atol=1e-6)
    assert list(ds.motion.values) == list(seed.motion.values)


def test_strobe_diagram_against_the_reference():
    """On the stroboscopic section the kept states of TWO along forcing[0].amplitude are
    those of the solve_ivp reference at the same whole periods, to 1e-8."""
    T = 2 * math.pi / 1.3
    ds = bifurcation(System(**TWO), "forcing[0].amplitude", [0.6, 0.7], n=2, transient=2,
                     lyapunov=False, v0=[0.3, -0.2])
    for i, a in enumerate([0.6, 0.7]):
        s = system_with(System(**TWO), "forcing[0].amplitude", a)
        for j in range(2):
            _, (q, v) = reference_run(s, (3 + j) * T, np.zeros(2), np.array([0.3, -0.2]))
            np.testing.assert_allclose(ds.q.values[i, j], q, rtol=0, atol=1e-8)
            np.testing.assert_allclose(ds.v.values[i, j], v, rtol=0, atol=1e-8)
    assert np.all(np.isnan(ds.lyapunov.values))


@pytest.mark.parametrize("section", ["strobe", "breakaway"])
def test_follow_carries_the_last_state(section):
    """follow="forward": the second value's points are those of a single run at that
    value from the first value's last point (bit-identical); "both" stacks the two
    sweeps, the backward one starting at the last value."""
    s, vals = System(**TWO), [1.3, 1.32]
    kw = dict(n=3, transient=2, section=section, v0=[0.3, -0.2])
    both = bifurcation(s, "forcing[0].frequency", vals, follow="both", **kw)
    fwd = both.sel(sweep="forward")
    carry = dict(q0=fwd.q.values[0, -1], v0=fwd.v.values[0, -1],
                 t0=float(fwd.t.values[0, -1]) if section == "breakaway" else 0.0)
    one = bifurcation(s, "forcing[0].frequency", vals[1:], **{**kw, **carry})
    for k in ("q", "v", "t", "spectrum"):
        np.testing.assert_array_equal(fwd[k].values[1], one[k].values[0])
    alone = bifurcation(s, "forcing[0].frequency", vals[:1], **kw)
    np.testing.assert_array_equal(fwd.q.values[0], alone.q.values[0])
    back = bifurcation(s, "forcing[0].frequency", vals[::-1], follow="forward", **kw)
    np.testing.assert_array_equal(both.sel(sweep="backward").q.values, back.q.values[::-1])


@pytest.mark.parametrize("call, words", [
    (lambda s: bifurcation(s, "stiff[0]", [1.0]), "is not a System parameter"),
    (lambda s: bifurcation(s, "forcing[0].frequency", [1.3, -1.0]),
     "values[1] = -1.0: frequency must be >= 0"),
    (lambda s: bifurcation(s, "forcing[0].frequency", []), "values must be a non-empty"),
    (lambda s: bifurcation(s, "contacts[0].belt", [1.0], x0=0.5), "x0 is for an Oscillator"),
    (lambda s: bifurcation(s, "contacts[0].belt", [1.0], section="x"), "section must be"),
    (lambda s: bifurcation(s, "contacts[0].belt", [1.0], contact=3),
     "contact must be an integer in [0, 1]"),
    (lambda s: bifurcation(s, "contacts[0].belt", [1.0], q0=[0.0]), "q0 must be a finite"),
    (lambda s: bifurcation(System(**{**TWO, "forcing": []}), "contacts[0].belt", [1.0]),
     "without forcing use section='breakaway'"),
    (lambda s: bifurcation(Oscillator(), "lam", [0.1], section="breakaway"),
     "section is for a System"),
], ids=lambda x: x if isinstance(x, str) else "")
def test_bad_input_names_the_parameter(call, words):
    with pytest.raises(ValueError) as e:
        call(System(**TWO))
    assert words in str(e.value)


# -- one grammar ------------------------------------------------------------------------
@pytest.mark.parametrize("path, steps, dim", [
    ("eta", [("eta", ())], "eta"),
    ("amplitudes[2]", [("amplitudes", (2,))], "amplitudes_2"),
    ("friction.vs", [("friction", ()), ("vs", ())], "friction_vs"),
    ("stiffness[0,1]", [("stiffness", (0, 1))], "stiffness_0_1"),
    (" contacts[1].friction.static", [("contacts", (1,)), ("friction", ()),
                                      ("static", ())], "contacts_1_friction_static"),
    ("q0[ 0 ]", [("q0", (0,))], "q0_0"),
])
def test_one_grammar_for_every_path(path, steps, dim):
    assert [tuple(s) for s in parse_path(path)] == steps and dimension(path) == dim


@pytest.mark.parametrize("path", ["a..b", "x[", "3x", "x[1]y", "", "x[-1]"])
def test_not_a_path(path):
    assert parse_path(path) is None


def test_both_models_read_the_same_grammar():
    """Blanks in the brackets are the grammar's: the Oscillator's harmonic path and the
    System's matrix path take them alike (the Oscillator's coordinate name unchanged)."""
    osc = Oscillator.general(0.8, (1.0, 0.5), (1, 2), lam=0.05)
    dim, oscs = oscillators_along(osc, "amplitudes[ 1 ]", [0.4])
    assert dim == "amplitudes_1" and oscs[0].amplitudes == (1.0, 0.4)
    assert system_with(System(**TWO), "stiffness[ 0 , 1 ]", -0.4).K[1, 0] == -0.4


def test_system_only_arrays_with_an_oscillator_are_one_clear_error(tmp_path):
    """An array given for a System-only argument with an Oscillator (or the reverse) is
    the one ValueError naming it, not numpy's ambiguous truth value."""
    from stickslip import sweep
    with pytest.raises(ValueError, match="q0 is for a System"):
        bifurcation(OSC, "lam", [0.1], q0=np.array([0.0, 1.0]))
    with pytest.raises(ValueError, match="x0 is for an Oscillator"):
        bifurcation(System(**TWO), "contacts[0].belt", [1.0], x0=np.array([0.5, 1.0]))
    with pytest.raises(ValueError, match="starts is for an Oscillator's sweep"):
        sweep(System(**TWO), {"contacts[0].belt": [1.0]}, store=str(tmp_path / "s"),
              starts=np.zeros((2, 3)))
