"""The signature of an attractor: its motions over one cycle, named as every orbit's are
(periodic orbits of H: ``Walk.signature``, stroboscopic orbits: ``StrobeOrbit.signature``)
by :func:`..orbits.residual.segments`, the one function that turns the engine's events into
segment names ("slip+", "slip-", "stick", and "reversal" between two slips)."""

from __future__ import annotations

import numpy as np

from ..orbits.residual import iterate, segment, segments


def attractor_signature(osc, kind: str, period: int, key: int, orbit, direction,
                        strobe: tuple | None = None) -> tuple:
    """The segments of an attractor of kind ``kind``:
        periodic        those of p = period iterates of H from its first breakaway
                        (orbit[0], direction[0]): the signature its periodic orbit of H has
                        (``find_orbit``), from the same walk of the engine;
        permanent slip  ``strobe``, the segments of its stroboscopic orbit (slip-only with
                        reversals), else the one slip of direction ``key``;
        permanent stick ("stick",);
        non-periodic    the slip directions its breakaways take (slip- before slip+)."""
    if kind == "periodic":
        return iterate(osc, float(orbit[0]), int(direction[0]), period).signature()
    if kind == "permanent slip":
        return strobe or segments(key, (), ())
    if kind == "permanent stick":
        return segments(0, (), ())
    return tuple(segment(d) for d in np.unique(direction))
