"""Friction laws: their values and their checks at the boundary."""

import pytest

from stickslip.friction import Coulomb


def test_coulomb_has_static_limit_at_rest_and_kinetic_level_in_slip():
    law = Coulomb(static=4.0, kinetic=2.5)
    assert law.static_limit == 4.0
    assert [law.mu(s) for s in (1e-12, 0.3, 50.0)] == [2.5, 2.5, 2.5]


@pytest.mark.parametrize("kw, words", [
    (dict(static=1.0, kinetic=2.0), ["static must be >= kinetic", "static=1.0", "kinetic=2.0"]),
    (dict(static=1.0, kinetic=-0.1), ["kinetic must be >= 0"]),
    (dict(static=float("nan"), kinetic=0.5), ["static must be a finite real number"]),
])
def test_coulomb_refuses_bad_levels_naming_them(kw, words):
    with pytest.raises(ValueError) as e:
        Coulomb(**kw)
    for w in words:
        assert w in str(e.value)
