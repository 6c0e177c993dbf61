"""Parameter paths: one grammar for the Oscillator's parameters, a System's, and start
states (issue 22).

    path  := step ("." step)*
    step  := name [ "[" integer ("," integer)* "]" ]

e.g. "eta", "amplitudes[2]", "friction.vs" (an Oscillator); "stiffness[0,1]",
"contacts[1].belt", "contacts[0].friction.static", "forcing[0].frequency" (a System);
"q0[0]", "v0[1]" (a start state).  Outer blanks and blanks inside the brackets are allowed.
``parse_path`` only splits a path into its steps; what each step may be is the model's
(``analysis/parameters.py`` for both the Oscillator and the System).
"""

from __future__ import annotations

import re
from typing import NamedTuple

import numpy as np

__all__ = ["Step", "parse_path", "dimension"]

_STEP = re.compile(r"([A-Za-z_]\w*)(?:\[\s*(\d+)\s*((?:,\s*\d+\s*)*)\])?")


class Step(NamedTuple):
    """One step of a path: a name and its indices (empty without brackets)."""
    name: str
    index: tuple


def parse_path(path) -> tuple[Step, ...] | None:
    """The steps of ``path``, or None where it is not a string of this grammar."""
    if not isinstance(path, str):
        return None
    steps = []
    for part in path.strip().split("."):
        m = _STEP.fullmatch(part)
        if m is None:
            return None
        index = () if m.group(2) is None else (int(m.group(2)), *(
            int(x) for x in m.group(3).replace(" ", "").split(",")[1:]))
        steps.append(Step(m.group(1), index))
    return tuple(steps)


def dimension(path: str) -> str:
    """The coordinate name of a path (a NetCDF-safe name): ``friction.vs`` ->
    ``friction_vs``, ``amplitudes[2]`` -> ``amplitudes_2``, ``stiffness[0,1]`` ->
    ``stiffness_0_1``, ``contacts[1].belt`` -> ``contacts_1_belt``."""
    out = []
    for step in parse_path(path) or ():
        out.append("_".join([step.name, *map(str, step.index)]))
    return "_".join(out) if out else str(path)


def check_values(values, name: str) -> np.ndarray:
    """The values of a diagram's or a sweep's axis along parameter ``name``: a non-empty
    1-D array of finite reals (ValueError naming the parameter otherwise)."""
    arr = np.asarray(values)
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"values must be a non-empty 1-D sequence of {name} values; got "
                         f"shape {arr.shape}")
    if arr.dtype.kind not in "iuf" or not np.all(np.isfinite(arr)):
        raise ValueError(f"values of {name} must be finite real numbers")
    return arr
