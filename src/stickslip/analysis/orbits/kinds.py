"""The names of the continuation engine: kinds of special points and codes of branch ends.

Both are string Enums that behave as their plain value: ``Kind.FOLD == "fold"``, they hash,
print, format and repr as that string, and numpy stores them as it (``dtype=str``).  So a
SpecialPoint's kind compares and prints as before, while code that decides something
reads a member, never free text.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

__all__ = ["Kind", "End", "Ending", "CROSSINGS"]


class _Name(str, Enum):
    """A str Enum indistinguishable from its value in use (==, hash, str, format, repr)."""
    __str__ = str.__str__
    __format__ = str.__format__
    __hash__ = str.__hash__

    def __repr__(self) -> str:
        return repr(self.value)


class Kind(_Name):
    """What a special point is.  A new kind of special point is a member here and a
    detector class (``engine.Detector``)."""
    FOLD = "fold"                          # m = +1
    PERIOD_DOUBLING = "period-doubling"    # m = -1
    NEIMARK_SACKER = "neimark-sacker"      # a complex pair of multipliers on |.| = 1
    GRAZING_SLIP = "grazing-slip"
    GRAZING_STICK = "grazing-stick"
    STICK_REVERSAL = "stick-reversal"
    TANGENT_BREAKAWAY = "tangent-breakaway"
    HOPF = "hopf"                          # an equilibrium's complex pair crosses Re = 0
    END = "end"                            # an end of the branch or curve

    @property
    def multiplier(self) -> float:
        """The multiplier c of a fold (+1) or period doubling (-1): m - c = 0 on it."""
        return {Kind.FOLD: 1.0, Kind.PERIOD_DOUBLING: -1.0}[self]


#: the kinds located by a multiplier crossing c (m - c = 0 with c = ``Kind.multiplier``)
CROSSINGS = (Kind.FOLD, Kind.PERIOD_DOUBLING)


class End(_Name):
    """Why a branch or curve ends: the code of its "end" SpecialPoint (``code``); its
    ``detail`` is the message for people."""
    BOUND = "bound"                        # reached a bound of the parameter range
    SHORT_OF_BOUND = "short-of-bound"      # the point on the bound did not converge
    LEFT_BOX = "left-box"                  # the other parameter of a curve left its range
    MAX_POINTS = "max-points"
    MAX_STEPS = "max-steps"
    DISCONTINUITY = "discontinuity"        # H^p jumps at a located grazing
    UNCONFIRMED = "unconfirmed"            # the corrector stopped, no switching condition
    SUBPERIOD = "subperiod"                # the orbit became one of smaller period
    CLOSED_LOOP = "closed-loop"            # back at the start
    NEWTON_FAILED = "newton-failed"        # the corrector fails, no switch located
    MEETS_GRAZING = "meets-grazing"        # a curve meets a codimension-two grazing point
    MEETS_CUSP = "meets-cusp"              # a tangent-breakaway curve meets G' = G'' = 0
    STRUCTURE_CHANGES = "structure-changes"  # the orbit's structure changes (tangent curve)

    @property
    def capped(self) -> bool:
        """The end comes from a budget (max_points, max_steps), not from the branch."""
        return self in (End.MAX_POINTS, End.MAX_STEPS)


@dataclass(frozen=True)
class Ending:
    """How a trace ended: its code, the message, and where the end point is placed when it
    is not the last point of the trace (value, with the error of that value)."""
    code: End
    message: str
    value: float | None = None
    error: float = 0.0
