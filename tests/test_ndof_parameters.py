"""Parameters of a System by path: read, and the System with one changed, against Systems
built by hand with that value."""

import numpy as np
import pytest
from test_ndof import TWO, THREE

from stickslip import Contact, Harmonic, System, find_orbit, simulate
from stickslip.analysis.system_map import stroboscopic_map
from stickslip.analysis.system_parameters import system_value, system_with
from stickslip.friction import Coulomb


def _by_hand(**changes):
    return System(**{**TWO, **changes})


C0, C1 = TWO["contacts"]
CASES = [
    ("forcing[0].frequency", 1.4,
     dict(forcing=[Harmonic(dof=0, amplitude=0.6, frequency=1.4, phase=0.0)])),
    ("forcing[0].amplitude", 0.7,
     dict(forcing=[Harmonic(dof=0, amplitude=0.7, frequency=1.3, phase=0.0)])),
    ("stiffness[0,1]", -0.4, dict(stiffness=[[1.5, -0.4], [-0.4, 0.8]])),
    ("stiffness[1]", 0.9, dict(stiffness=[[1.5, -0.5], [-0.5, 0.9]])),
    ("damping[1,1]", 0.08, dict(damping=[[0.05, 0.0], [0.0, 0.08]])),
    ("mass[0]", 1.1, dict(mass=[1.1, 1.2])),
    ("contacts[1].belt", 0.9, dict(contacts=[C0, Contact(dof=1, belt=0.9,
                                                         friction=C1.friction)])),
    ("contacts[0].friction.static", 1.3,
     dict(contacts=[Contact(dof=0, belt=1.0, friction=Coulomb(static=1.3, kinetic=0.8)),
                    C1])),
    ("contacts[0].friction.kinetic", 0.75,
     dict(contacts=[Contact(dof=0, belt=1.0, friction=Coulomb(static=1.2, kinetic=0.75)),
                    C1])),
]


@pytest.mark.parametrize("path, value, changes", CASES, ids=[c[0] for c in CASES])
def test_a_changed_parameter_is_the_system_built_with_it(path, value, changes):
    """The changed System equals the one written by hand with the new value: the same
    matrices, contacts and forcing, the same events bit for bit; the path reads back the
    value, and the original is unchanged."""
    s = System(**TWO)
    before = system_value(s, path)
    got, want = system_with(s, path, value), _by_hand(**changes)
    assert system_value(got, path) == value and system_value(s, path) == before != value
    for name in ("M", "K", "C", "D"):
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name))
    assert got.forcing == want.forcing
    assert [(c.belt, c.friction.static, c.friction.kinetic) for c in got.contacts] == \
        [(c.belt, c.friction.static, c.friction.kinetic) for c in want.contacts]
    a, b = simulate(got, 30.0), simulate(want, 30.0)
    assert len(a.events) > 5
    np.testing.assert_array_equal(a.events.time, b.events.time)


def test_a_direction_contact_keeps_its_direction():
    s = System(**THREE)
    got = system_with(s, "contacts[1].friction.static", 0.6)
    np.testing.assert_array_equal(got.D, s.D)
    assert got.contacts[1].direction == (0.0, 1.0, -1.0) and got.static[1] == 0.6


def test_an_orbit_followed_by_a_small_step_in_frequency():
    """The period-2 orbit at frequency 1.3, used as the start at 1.31 (a natural
    continuation step through system_with), converges to a nearby orbit."""
    s = System(**TWO)
    near = stroboscopic_map(s, [0.0, 0.0], [0.3, -0.2], periods=30)
    orb = find_orbit(s, q0=near.q, v0=near.v, periods=2)
    nxt = find_orbit(system_with(s, "forcing[0].frequency", 1.31), q0=orb.q, v0=orb.v,
                     periods=2)
    gap = np.abs(np.concatenate([nxt.q - orb.q, nxt.v - orb.v])).max()
    assert 0 < gap < 0.05 and nxt.segments == orb.segments


@pytest.mark.parametrize("path, value, words", [
    ("stiffness[2,0]", 1.0, "indices must be in [0, 1]"),
    ("stiff[0,0]", 1.0, "is not a System parameter"),
    (3, 1.0, "parameter must be a path string"),
    ("contacts[5].belt", 1.0, "contacts index must be in [0, 1]"),
    ("contacts[0].speed", 1.0, "the fields of contacts[0] are belt, friction"),
    ("contacts[0].friction", 1.0, "the fields of contacts[0] are belt, friction"),
    ("contacts[0].friction.bogus", 1.0, "fields of contacts[0].friction (Coulomb) are"),
    ("forcing[0].speed", 1.0, "the fields of forcing[0] are amplitude, frequency, phase"),
    ("forcing[0].frequency", float("nan"), "must be a finite real number"),
    ("stiffness[0,1]", -5.0, "stiffness must be positive definite"),
    ("contacts[0].friction.static", 0.1, "static must be >= kinetic"),
    ("forcing[0].frequency", -1.0, "frequency must be >= 0"),
])
def test_bad_paths_and_values_name_the_parameter(path, value, words):
    with pytest.raises(ValueError) as e:
        system_with(System(**TWO), path, value)
    assert words in str(e.value)


# -- a System as data: what a result's attrs["system"] holds ---------------------------------
def test_a_system_written_as_data_is_the_same_system():
    """to_dict -> JSON -> from_dict gives a System with the same matrices, contacts and
    forcing to the last bit (a direction contact and forcing phases included), so its
    motion has the same events bit for bit; a diagram's and a branch's attrs["system"]
    rebuild the System that made them (the diagram recomputed from it is identical)."""
    import json

    from stickslip import bifurcation, continuation
    for spec in (TWO, THREE):
        s = System(**spec)
        back = System.from_dict(json.loads(json.dumps(s.to_dict())))
        for name in ("M", "K", "C", "D"):
            np.testing.assert_array_equal(getattr(back, name), getattr(s, name))
        assert [repr(c.friction) for c in back.contacts] == [repr(c.friction) for c in s.contacts]
        assert back.forcing == s.forcing
        a, b = simulate(s, 60.0), simulate(back, 60.0)
        np.testing.assert_array_equal(a.events.time, b.events.time)
        np.testing.assert_array_equal(a.events.contact, b.events.contact)
    s = System(**TWO)
    ds = bifurcation(s, "forcing[0].frequency", [1.3, 1.35], n=4, transient=5)
    again = bifurcation(System.from_dict(json.loads(ds.attrs["system"])),
                        "forcing[0].frequency", [1.3, 1.35], n=4, transient=5)
    np.testing.assert_array_equal(again.q.values, ds.q.values)
    near = stroboscopic_map(s, [0.0, 0.0], [0.3, -0.2], periods=30)
    orb = find_orbit(s, q0=near.q, v0=near.v, periods=2)
    br = continuation(orb, "forcing[0].frequency", (1.29, 1.31), max_points=3)
    assert System.from_dict(json.loads(br.attrs["system"])).to_dict() == orb.system.to_dict()


ONE = {"mass": [1.0, 1.0], "stiffness": [1.0, 1.0]}
C0 = {"dof": 0, "belt": 1.0, "friction": "Coulomb(1, 0.5)"}


@pytest.mark.parametrize("data, words", [
    ([1.0], "system must be a mapping"),
    ({"mass": [1.0]}, "system: missing key 'stiffness'"),
    ({"mass": [1.0], "stiffness": [1.0], "contact": []}, "unknown key 'contact'"),
    ({"mass": [1.0], "stiffness": [1.0], "contacts": [{"dof": 0}]},
     "contacts[0]: missing key 'friction'"),
    ({"mass": [1.0], "stiffness": [1.0], "contacts": [{"dof": 0, "friction": "Cou(1)"}]},
     "contacts[0].friction must be"),
    ({"mass": [1.0], "stiffness": [1.0], "contacts": [{"dof": 0, "friction": "Coulomb(1, 0.5)"}],
      "forcing": [{"dof": 0, "amplitude": 1.0}]}, "forcing[0]: missing key 'frequency'"),
    ({"mass": [1.0], "stiffness": [-1.0], "contacts": [{"dof": 0, "friction": "Coulomb(1, 0.5)"}]},
     "stiffness must be positive definite"),
    # a contact's or a harmonic's own check, led by where it stands in the data
    ({**ONE, "contacts": [C0, {"dof": 1, "friction": None}]},
     "contacts[1].friction must be a friction law"),
    ({**ONE, "contacts": [{**C0, "dof": -1}]}, "contacts[0].dof must be an integer >= 0"),
    ({**ONE, "contacts": [{**C0, "belt": "fast"}]}, "contacts[0].belt must be a finite"),
    ({**ONE, "contacts": [{"friction": C0["friction"]}]},
     "contacts[0]: a Contact needs exactly one of dof="),
    ({**ONE, "contacts": [C0], "forcing": [{"dof": 0, "amplitude": 1.0, "frequency": -2.0}]},
     "forcing[0].frequency must be >= 0"),
    ({**ONE, "contacts": C0}, "contacts must be a list of mappings (a JSON array); got dict"),
    ({**ONE, "contacts": [C0], "forcing": 5}, "forcing must be a list of mappings"),
])
def test_a_system_from_bad_data_names_the_key(data, words):
    with pytest.raises(ValueError) as e:
        System.from_dict(data)
    assert words in str(e.value)
