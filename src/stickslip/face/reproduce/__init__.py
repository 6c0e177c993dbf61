"""``stickslip reproduce``: every figure of Cheng & Zu, its data, and a report on each claim.
The figure list (:mod:`.figures`) is data that the run (:mod:`.run`) and the report
(:mod:`.report`) both read."""

from .figures import DIAGRAMS, Diagram, Grid
from .run import Reproduction, reproduce

__all__ = ["reproduce", "Reproduction", "DIAGRAMS", "Grid", "Diagram"]
