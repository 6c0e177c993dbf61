"""Layer 2, built on the core: Lyapunov exponents (:mod:`.exponents`), Poincare sections
(:mod:`.sections`), period and motion labels (:mod:`.classify`), the sweepable parameters
(:mod:`.parameters`) and bifurcation diagrams (:mod:`.bifurcation`)."""

from .bifurcation import bifurcation
from .classify import classify_motion, detect_period
from .exponents import lyapunov
from .sections import poincare_section

__all__ = ["lyapunov", "poincare_section", "bifurcation", "detect_period", "classify_motion"]
