"""Poincare sections (eq. 18): the state once per forcing period."""

from __future__ import annotations

import math

import numpy as np

from ..core._engine import SECTION_START, run_section_part
from ..core import _runner as R
from ..core.model import Oscillator, _real
from ..core.solution import PoincareSection, stop_reason

__all__ = ["poincare_section"]


def poincare_section(osc: Oscillator, n: int, phase: float = 0.0, transient: int = 200,
                     x0=0.0, v0=None, t0=0.0) -> PoincareSection:
    """Poincare section {(x, x') | phi = phase} (eq. 18): the state once per forcing period
    T = 2 pi N / eta, at tau_j = (phase + 2 pi j)/omega.

    ``transient`` section points are discarded first.  The events are the same as those of
    :func:`simulate` and :func:`stick_slip_map`: sampling never perturbs them.
    """
    osc = R.check_oscillator(osc)
    n = R.check_count("n", n, hi=R.MAX_POINTS)
    transient = R.check_count("transient", transient, lo=0)
    phase = _real("phase", phase, 0.0, 2 * math.pi, rng="in [0, 2*pi)")
    if phase >= 2 * math.pi:
        raise ValueError(f"phase must be in [0, 2*pi); got {phase!r}")
    state = R.start_state(osc, x0, v0, t0)
    row = osc._row
    r_sec = phase / osc.omega
    xs, vs, ms = np.full(n, np.nan), np.full(n, np.nan), np.zeros(n, np.int64)
    k_first = state[0] if r_sec >= state[1] else state[0] + 1
    count, status = R.in_parts(run_section_part, row, n, transient, r_sec, state, xs, vs, ms,
                               R.MAX_STEPS, R.s_cap(osc), R.event_budget(n, transient),
                               start=SECTION_START,
                               progress=(n + transient, "point", "section",
                                         lambda carry: carry[1] + transient))
    j = np.arange(count) + transient + k_first
    t = j * osc.period + r_sec
    return PoincareSection(x=xs[:count], v=vs[:count], t=t, mode=ms[:count], phase=phase,
                           stop_reason=stop_reason(status))
