"""stickslip: exact event-driven dynamics of dry-friction (stick-slip) oscillators.

Reference system: G. Cheng & J.W. Zu, "Dynamics of a dry friction oscillator under
two-frequency excitations" — a mass on a spring and damper riding a belt at speed x_v with
Coulomb friction (static x_fs > kinetic x_fk), driven by u0 cos(eta tau) + u0 cos(nu eta tau).
"""

from .analysis import lyapunov, poincare_section
from .bifurcation import bifurcation
from .maps import map_batch, stick_slip_map
from .model import Oscillator
from .simulate import simulate
from .solution import Events, LyapunovResult, MapOrbit, PoincareSection, Trajectory
from .sweeps import sweep

__version__ = "0.1.0"

__all__ = ["Oscillator", "simulate", "stick_slip_map", "lyapunov", "poincare_section",
           "bifurcation", "sweep", "map_batch", "Events", "Trajectory", "MapOrbit",
           "LyapunovResult", "PoincareSection"]
