"""Layer 1, the exact engine and what it returns: the oscillator (:mod:`.model`), the
Python runner around the compiled kernels (:mod:`._runner`), result types
(:mod:`.solution`), :func:`simulate` and the stick-to-slip map H (:mod:`.maps`)."""

from .maps import map_batch, stick_slip_map
from .model import Oscillator
from .simulate import simulate
from .solution import Events, LyapunovResult, MapOrbit, PoincareSection, Trajectory

__all__ = ["Oscillator", "simulate", "stick_slip_map", "map_batch", "Events", "Trajectory",
           "MapOrbit", "LyapunovResult", "PoincareSection"]
