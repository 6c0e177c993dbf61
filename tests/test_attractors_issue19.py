"""Issue 19, attractors and basins: short tails, slip-only motion, resumable stores, size
bounds, clear refusals, figure titles and sweep exports."""

from __future__ import annotations

import numpy as np
import pytest

import stickslip as ss
from stickslip.analysis.attractors import attractors
from stickslip.analysis.classify import classify_motion, min_aperiodic_tail

OSC = ss.Oscillator(eta=2.46, M=1, N=3)


# -- item 5: a tail too short to classify is never chaotic -------------------------------------
def test_short_tails_are_unresolved_never_chaotic():
    """n = 3 with no transient (the two stable period-1 orbits of Fig. 3(b)): the tails are
    the transients, whose expansion read as 'chaotic, A = 0.15 .. 0.43' before."""
    cat = attractors(OSC, starts=64, n=3, transient=0)
    assert all(a.kind not in ("chaotic", "quasi-periodic") for a in cat)
    assert cat.unresolved == 1.0


def test_classify_needs_a_long_enough_tail():
    """The rule itself: the same exponent and error are chaotic over a long tail, unresolved
    below min_aperiodic_tail (which covers the period test's window)."""
    args = ([0, 0], [0.3, 0.0], [0.01, 0.0])
    assert min_aperiodic_tail(64) == 129 and min_aperiodic_tail(1) == 100
    assert classify_motion(*args, tail=129).tolist() == ["chaotic", "quasi-periodic"]
    assert classify_motion(*args, tail=128).tolist() == ["unresolved"] * 2
    assert classify_motion(*args, tail=99, max_period=1).tolist() == ["unresolved"] * 2
    assert classify_motion(*args).tolist() == ["chaotic", "quasi-periodic"]   # unchecked
