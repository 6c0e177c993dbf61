"""stickslip: exact event-driven dynamics of dry-friction (stick-slip) oscillators.

Reference system: G. Cheng & J.W. Zu, "Dynamics of a dry friction oscillator under
two-frequency excitations" — a mass on a spring and damper riding a belt at speed x_v with
Coulomb friction (static x_fs > kinetic x_fk), driven by u0 cos(eta tau) + u0 cos(nu eta tau).

The layers, each importing only from those below it: ``_kernels`` (compiled) -> ``core``
(model, simulate, maps) -> ``analysis`` -> ``sweeps`` -> ``plots`` -> ``face`` (CLI,
reproduce).  This module re-exports the public API.
"""

from ._version import __version__  # noqa: F401  (stickslip.__version__)
from .analysis import bifurcation, lyapunov, poincare_section
from .analysis.attractors import AttractorMapper, attractors
from .analysis.basins import basins
from .analysis.certify import certify
from .analysis.chaos import certify_chaos
from .analysis.equilibria import find_equilibrium, stick_slip_cycle
from .analysis.orbits import continuation, find_orbit, periodic_orbits
from .analysis.orbits.equilibrium import cycle_grazing
from .analysis.orbits.slip_cycle import continue_slip_cycle
from .analysis.spectrum import lyapunov_spectrum
from .core import (Events, LyapunovResult, MapOrbit, Oscillator, PoincareSection, Trajectory,
                   map_batch, simulate, stick_slip_map)
from .core.backend import BackendUnavailable
from .core.system import Contact, Harmonic, System
from .sweeps import sweep

__all__ = ["Oscillator", "simulate", "stick_slip_map", "lyapunov", "poincare_section",
           "bifurcation", "sweep", "map_batch", "Events", "Trajectory", "MapOrbit",
           "LyapunovResult", "PoincareSection", "periodic_orbits", "find_orbit",
           "continuation", "attractors", "AttractorMapper", "basins", "BackendUnavailable",
           "certify", "certify_chaos", "System", "Contact", "Harmonic", "lyapunov_spectrum",
           "find_equilibrium", "stick_slip_cycle", "cycle_grazing", "continue_slip_cycle"]
