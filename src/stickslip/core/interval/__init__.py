"""Ball-arithmetic enclosures of the seed model's closed form and proven steps of H
(python-flint ``arb``), the model side of ``stickslip.analysis.certify``."""

from .closed_form import BALL_PARAMETERS, PREC, BallModel, hull
from .segments import (BREAKAWAY, REVERSAL, STICK, NotProven, ProvenEvent, ProvenStep, flow,
                       step)

__all__ = ["BALL_PARAMETERS", "PREC", "BallModel", "hull", "NotProven", "ProvenEvent", "ProvenStep", "step", "flow",
           "STICK", "BREAKAWAY", "REVERSAL"]
