"""Parameters of a System by path (issue 22): read one, or the System with it changed.

Paths, as the issue names them:

    "mass[i,j]", "stiffness[i,j]", "damping[i,j]"   a matrix entry ([i] means [i,i]); the
                                                     matrices are symmetric, so setting
                                                     [i,j] sets [j,i] too
    "contacts[c].belt"                               a contact's belt speed
    "contacts[c].friction.static" (or .kinetic, any field of the contact's law)
    "forcing[h].amplitude" (or .frequency, .phase)   a harmonic's field

The System with a changed value is built anew, so every check of ``System`` runs on it
(e.g. a stiffness made indefinite is a ValueError naming ``stiffness``).  The one place
that reads these paths: continuation, sweeps and diagrams of a System go through it.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from ..core.system import System
from .paths import check_values, parse_path

__all__ = ["system_value", "system_with", "systems_along", "describe_system",
           "check_system_record", "check_distinct", "system_difference"]

_FORMS = ('"stiffness[i,j]" (or mass, damping), "contacts[c].belt", '
          '"contacts[c].friction.static", "forcing[h].frequency"')
_MATRICES = {"mass": "M", "stiffness": "K", "damping": "C"}
_FIELDS = {"contacts": ("belt", "friction"), "forcing": ("amplitude", "frequency", "phase")}


def _where(system: System, path):
    """The parsed path (``paths.parse_path``, the one grammar): ("matrix", name, i, j) or
    (group, index, field, subfield)."""
    if not isinstance(path, str):
        raise ValueError(f"parameter must be a path string such as {_FORMS}; got {path!r}")
    steps = parse_path(path)
    if steps and len(steps) == 1 and steps[0].name in _MATRICES \
            and len(steps[0].index) in (1, 2):
        name, idx = steps[0]
        i, j = idx[0], idx[-1]
        if max(i, j) >= system.n:
            raise ValueError(f"parameter {path!r}: indices must be in [0, {system.n - 1}] "
                             f"(the system has {system.n} coordinates)")
        return ("matrix", name, i, j)
    if not (steps and 2 <= len(steps) <= 3 and steps[0].name in _FIELDS
            and len(steps[0].index) == 1 and not any(st.index for st in steps[1:])):
        raise ValueError(f"parameter {path!r} is not a System parameter; the forms are "
                         f"{_FORMS}")
    group, k = steps[0].name, steps[0].index[0]
    fld, sub = steps[1].name, (steps[2].name if len(steps) == 3 else None)
    items = getattr(system, group)
    if k >= len(items):
        raise ValueError(f"parameter {path!r}: {group} index must be in [0, "
                         f"{len(items) - 1}] (the system has {len(items)} {group})")
    item = items[k]
    allowed = _FIELDS[group]
    if fld not in allowed or (fld == "friction") != (sub is not None):
        raise ValueError(f"parameter {path!r}: the fields of {group}[{k}] are "
                         f"{', '.join(allowed)}" + (" (friction.<field>)"
                                                     if group == "contacts" else ""))
    if sub is not None:
        law = item.friction
        names = [f.name for f in dataclasses.fields(law)] if dataclasses.is_dataclass(law) \
            else []
        if sub not in names:
            raise ValueError(f"parameter {path!r}: the fields of contacts[{k}].friction "
                             f"({type(law).__name__}) are {', '.join(names) or 'none'}")
    return (group, k, fld, sub)


def check_distinct(system: System, paths, name: str = "grid") -> None:
    """ValueError where two of ``paths`` set one parameter: "stiffness[0,1]" and
    "stiffness[1,0]" (the matrices are symmetric, setting [i,j] sets [j,i]), or
    "mass[1]" and "mass[1,1]"; a grid over both would silently keep only the last."""
    seen = {}
    for path in paths:
        where = _where(system, path)
        if where[0] == "matrix":                     # [i,j] and [j,i] are one entry
            where = (*where[:2], *sorted(where[2:]))
        if where in seen:
            raise ValueError(f"{name}: {seen[where]!r} and {path!r} are the same parameter"
                             + (" (the matrix is symmetric: [i,j] sets [j,i] too)"
                                if where[0] == "matrix" else "") + "; give it once")
        seen[where] = path


def system_value(system: System, path) -> float:
    """The value of the parameter at ``path`` (see the module's doc)."""
    where = _where(system, path)
    if where[0] == "matrix":
        _, name, i, j = where
        return float(getattr(system, _MATRICES[name])[i, j])
    group, k, fld, sub = where
    item = getattr(system, group)[k]
    return float(getattr(item.friction, sub) if sub else getattr(item, fld))


def system_with(system: System, path, value) -> System:
    """A new System equal to ``system`` but for the parameter at ``path`` set to value
    (validated as any System; a ValueError names what is wrong)."""
    where = _where(system, path)
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer,
                                                         np.floating)) \
            or not math.isfinite(float(value)):
        raise ValueError(f"the value of {path!r} must be a finite real number; got "
                         f"{value!r}")
    value = float(value)
    mats = {"mass": system.M.copy(), "stiffness": system.K.copy(),
            "damping": system.C.copy()}
    contacts, forcing = list(system.contacts), list(system.forcing)
    if where[0] == "matrix":
        _, name, i, j = where
        mats[name][i, j] = mats[name][j, i] = value
    else:
        group, k, fld, sub = where
        items = contacts if group == "contacts" else forcing
        item = items[k]
        items[k] = (dataclasses.replace(item, friction=dataclasses.replace(item.friction,
                                                                         **{sub: value}))
                    if sub else dataclasses.replace(item, **{fld: value}))
    return System(mass=mats["mass"], stiffness=mats["stiffness"], damping=mats["damping"],
                  contacts=contacts, forcing=forcing)


def systems_along(system: System, path, values) -> list:
    """One validated System per value of the parameter at ``path`` (a grid axis of a
    diagram or a sweep); the path is checked first, then each value as ``system_with``
    checks it (a ValueError names the value's position)."""
    _where(system, path)
    arr = check_values(values, path)
    out = []
    for i, v in enumerate(arr):
        try:
            out.append(system_with(system, path, v.item()))
        except ValueError as e:
            raise ValueError(f"values[{i}] = {v.item()!r}: {e}") from None
    return out


def describe_system(system: System) -> str:
    """The System as JSON text (``System.to_dict``; ``System.from_dict(json.loads(text))``
    rebuilds it): what a result's ``attrs["system"]`` holds, and the part of a store's
    spec that says which System made it (a resumed store must have been made with the
    same)."""
    return json.dumps(system.to_dict())


def check_system_record(store, recorded, wanted, version=None) -> None:
    """Refuse (ValueError) a store whose System record ``recorded`` (its spec's "system"
    text; None: the store has none, left to the caller's own check) is not in the format
    of ``wanted`` (``describe_system``'s text of the call resuming it): such a store was
    made by an older stickslip (before ``System.to_dict`` the record held "M", "K", "C"
    and repr texts), its spec can never equal this version's, and "made with other
    settings" would wrongly tell a user who repeats the same call that the call differs."""
    if not isinstance(recorded, str):  # no System record: not a System's store, said apart
        return
    try:
        keys = set(json.loads(recorded))
    except (TypeError, ValueError):
        keys = None
    if keys == set(json.loads(wanted)):
        return
    said = f" (its stickslip_version: {version})" if version else ""
    raise ValueError(f"store {store!r} was made by an older stickslip{said} that recorded "
                     f"its System in the format before System.to_dict, which this version "
                     f"cannot resume: remove the store to recompute it, or choose another "
                     f"store")


def system_difference(recorded: str, wanted: str) -> str:
    """What differs between two ``describe_system`` texts, by path, e.g. "system
    (contacts[1].belt: 1.0 there, 0.9 here)" (a store's record against the call resuming
    it): the two whole Systems as JSON would bury the one number that differs."""
    have, want = json.loads(recorded), json.loads(wanted)
    parts = []
    for name in ("mass", "stiffness", "damping"):
        a, b = np.array(have.get(name), float), np.array(want.get(name), float)
        if a.shape != b.shape:
            parts.append(f"{name}: {a.shape[0]} x {a.shape[0]} there, {b.shape[0]} x "
                         f"{b.shape[0]} here")
        elif not np.array_equal(a, b):
            i, j = np.argwhere(a != b)[0]
            parts.append(f"{name}[{i},{j}]: {float(a[i, j])!r} there, {float(b[i, j])!r} "
                         f"here")
    for group in ("contacts", "forcing"):
        a, b = have.get(group, []), want.get(group, [])
        if len(a) != len(b):
            parts.append(f"{group}: {len(a)} there, {len(b)} here")
            continue
        parts += [f"{group}[{k}].{f}: {x.get(f)!r} there, {y.get(f)!r} here"
                  for k, (x, y) in enumerate(zip(a, b)) for f in sorted(set(x) | set(y))
                  if x.get(f) != y.get(f)]
    return f"system ({'; '.join(parts)})"
