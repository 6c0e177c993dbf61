"""What every stage of ``reproduce`` shares: Ctrl-C passed on, never swallowed.

``bifurcation()`` catches Ctrl-C itself and returns the values finished so far, with
``attrs["interrupted"] = 1`` (the API's promise to a caller who wants part of a long
diagram).  A stage of ``reproduce`` that went on with such a half-finished diagram would
draw its figure from part of the data (the cascade's figure lost its background), and the
run would go on to the end and exit 0 as if Ctrl-C had never been pressed.  So every stage
computes its diagrams through :func:`diagram`, which turns the flag back into the
KeyboardInterrupt it was; ``reproduce()`` handles that in one place: the stages finished
before are kept and reported, the interrupted one keeps nothing.  (Every other computation
of a stage lets KeyboardInterrupt through as it is.)
"""

from __future__ import annotations

from ...analysis.bifurcation import bifurcation

__all__ = ["diagram"]


def diagram(*args, **kwargs):
    """``bifurcation(*args, **kwargs)`` computed whole, or KeyboardInterrupt where Ctrl-C
    stopped it."""
    ds = bifurcation(*args, **kwargs)
    if ds.attrs["interrupted"]:
        raise KeyboardInterrupt
    return ds
