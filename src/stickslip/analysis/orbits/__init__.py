"""Periodic orbits of the stick-to-slip map H as objects: find them all, continue them in a
parameter, locate their folds, period doublings and grazings (issue 12).

    periodic_orbits(osc, period=p)        every period-p orbit, stable and unstable
    find_orbit(osc, phi, period, direction)   Newton from a guess (or from the attractor)
    continuation(orb, parameter, (lo, hi))    pseudo-arclength branch, xarray.Dataset
    find_strobe_orbit(osc, x, v, phase, periods)  an orbit that never sticks (map P)
    find_orbit(system, q0=, v0=, periods=k)   a System's orbit: a fixed point of P^k
    Kind, End                              special-point kinds and end codes (string Enums)
"""

from .continuation import continuation
from .find import find_orbit, periodic_orbits
from .kinds import End, Kind
from .result import Branch, PeriodicOrbit, SpecialPoint
from .strobe import StroboscopicOrbit, find_strobe_orbit, stroboscopic_map
from .system_orbit import SystemOrbit

__all__ = ["find_orbit", "periodic_orbits", "continuation", "Branch", "PeriodicOrbit",
           "SpecialPoint", "StroboscopicOrbit", "SystemOrbit", "find_strobe_orbit", "stroboscopic_map", "Kind",
           "End"]
