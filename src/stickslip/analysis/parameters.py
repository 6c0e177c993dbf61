"""Sweepable parameters: names, and the oscillators along one parameter axis.

One piece of logic for the bifurcation diagrams and the parameter-plane sweeps.  A parameter
is an Oscillator field (PARAMETERS) or one harmonic of a general forcing, written
``amplitudes[k]`` / ``phases[k]`` (its coordinate is then named ``amplitudes_k``), or a
parameter of the friction law, written ``friction.vs``, ``friction.static``, ... (coordinate
``friction_vs``; the law's names: ``core.model.LAW_PARAMETERS``).
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from ..core.model import LAW_PARAMETERS, Oscillator
from .paths import check_values, dimension, parse_path

__all__ = ["PARAMETERS", "iter_oscillators_along", "oscillators_along", "values_of"]

PARAMETERS = ("eta", "u0", "lam", "xfk", "xfs", "xv", "M", "N")


def _harmonic(parameter):
    """(field, k) of a path "amplitudes[k]" / "phases[k]" (``paths`` grammar), else None."""
    steps = parse_path(parameter)
    if steps and len(steps) == 1 and steps[0].name in ("amplitudes", "phases") \
            and len(steps[0].index) == 1:
        return steps[0].name, steps[0].index[0]
    return None


def _law(parameter):
    """The law's parameter name of a path "friction.<name>", else None."""
    steps = parse_path(parameter)
    if steps and len(steps) == 2 and steps[0] == ("friction", ()) and not steps[1].index:
        return steps[1].name
    return None


def oscillators_along(osc: Oscillator, parameter, values) -> tuple[str, list[Oscillator]]:
    """(dimension name, one validated Oscillator per value)."""
    dim, oscs = iter_oscillators_along(osc, parameter, values)
    return dim, list(oscs)


def iter_oscillators_along(osc: Oscillator, parameter, values) -> tuple[str, Iterator[Oscillator]]:
    """(dimension name, an iterator of one validated Oscillator per value).

    The name, shape and finiteness are checked at once; each value's own checks (its range)
    run as the iterator reaches it, so a long grid axis is checked without keeping an
    Oscillator per value (issue 19, item 17).
    """
    if not isinstance(parameter, str):
        raise ValueError(f"parameter must be a string, one of {', '.join(PARAMETERS)} or "
                         f"'amplitudes[k]' / 'phases[k]'; got {parameter!r}")
    arr = check_values(values, parameter)
    h = _harmonic(parameter)
    if h:
        return _harmonic_oscillators(osc, h[0], h[1], arr)
    if _law(parameter):
        law = osc.law
        parameter = f"friction.{_law(parameter)}"          # the written form, unblanked
        if _law(parameter) not in LAW_PARAMETERS[law.name]:
            raise ValueError(f"parameter {parameter!r}: the {law.name} law has "
                             + ", ".join(f"friction.{n}" for n in LAW_PARAMETERS[law.name]))
        return dimension(parameter), (osc.replace(**{parameter: v.item()}) for v in arr)
    if parameter not in PARAMETERS:
        raise ValueError(f"parameter must be one of {', '.join(PARAMETERS)} or "
                         f"'amplitudes[k]' / 'phases[k]' (general forcing); got {parameter!r}")
    if osc.is_general and parameter in ("u0", "M"):
        raise ValueError(f"parameter {parameter!r} is unused by a general forcing; sweep "
                         "'amplitudes[k]' instead")
    # .item(): a Python number; M and N are then checked to be whole by the Oscillator
    return parameter, (osc.replace(**{parameter: v.item()}) for v in arr)


def _harmonic_oscillators(osc, field, k, arr):
    if not osc.is_general:
        raise ValueError(f"parameter '{field}[{k}]' needs a general forcing "
                         "(Oscillator.general); for the paper's forcing sweep 'u0'")
    base = getattr(osc, field)
    if k >= len(base):
        raise ValueError(f"parameter '{field}[{k}]': k must be in [0, {len(base) - 1}]")

    def with_harmonic(v):
        new = list(base)
        new[k] = float(v)
        return osc.replace(**{field: tuple(new)})
    return dimension(f"{field}[{k}]"), (with_harmonic(v) for v in arr)


def values_of(oscs, parameter) -> np.ndarray:
    """The value of `parameter` in each oscillator (the coordinate of a sweep); `oscs` may
    be an iterator, consumed one oscillator at a time."""
    h = _harmonic(parameter)
    if h:
        field, k = h
        return np.array([getattr(o, field)[k] for o in oscs])
    law = _law(parameter)
    if law:
        return np.array([getattr(o.law, law) for o in oscs])
    return np.array([getattr(o, parameter) for o in oscs])
