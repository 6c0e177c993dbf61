"""The compiled engine as the layers above core see it: the one door from them to
``_kernels`` (docs/architecture.md), so that a change of the kernels' layout is met here.

Event kinds   SLIP_STICK, STICK_SLIP, REVERSAL (``Events.kind`` names them: EVENT_KINDS)
Row fields    OMEGA, PER_HI (the forcing period T, high part), XV: read from an
              ``Oscillator._row`` or a row of ``maps.pack_rows``
Entry points  resolve_start (settle a start state's mode), segment_state (the closed form
              between two events), run_section_part from SECTION_START (Poincare section,
              in parts: ``_runner.in_parts``), walk / walk_batch (H^p from a breakaway,
              with its events / at many starts), strobe (the state a fixed time later, with
              the fixed-time perturbation), settled_on_cycle (the breakaway after which
              each orbit stays on a cycle: attractor matching), slip_transition (a slip
              carried a given time with its transition matrix: equilibria's eigenvalues;
              its status REACHED when it was carried the whole time)
Bounds        MAX_BETWEEN (switches between two breakaways before "no breakaway")
"""

from .._kernels.engine import (MAX_BETWEEN, REVERSAL, SECTION_START, SLIP_STICK, STICK_SLIP,
                               resolve_start, run_section_part, segment_state,
                               slip_transition)
from .._kernels.events import REACHED
from .._kernels.layout import OMEGA, PER_HI, XV
from .._kernels.orbit_stats import settled_on_cycle
from .._kernels.walk import strobe, walk, walk_batch

__all__ = ["MAX_BETWEEN", "REACHED", "REVERSAL", "SLIP_STICK", "STICK_SLIP", "OMEGA", "PER_HI", "XV", "resolve_start",
           "SECTION_START", "run_section_part", "segment_state", "settled_on_cycle", "slip_transition",
           "strobe",
           "walk", "walk_batch"]
