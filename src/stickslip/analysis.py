"""Lyapunov exponent of the map (eq. 21) and Poincare sections (eq. 18)."""

from __future__ import annotations

import math

import numpy as np

from . import _runner as R
from ._kernels.engine import run_section
from .maps import stick_slip_map
from .model import Oscillator, _real
from .solution import LyapunovResult, PoincareSection, stop_reason

__all__ = ["lyapunov", "poincare_section"]


def lyapunov(osc: Oscillator, n: int = 10_000, transient: int = 500, x0=0.0, v0=None,
             t0=0.0) -> LyapunovResult:
    """Lyapunov exponent of the one-point map H (eq. 21):

        A = lim (1/n) sum_{p=0}^{n-1} ln |H'(phi_p)|,

    with H' analytic (see :func:`stick_slip_map`).  A > 0 means chaos.  The exponent is per
    iterate of H; ``flow_exponent`` = A / <tau_{n+1} - tau_n> is the largest exponent of the
    flow per unit time (the other two are 0 and -inf, lost in the reduction to H).
    """
    orbit = stick_slip_map(osc, n, transient, x0, v0, t0)
    der = orbit.derivative
    ok = np.isfinite(der)
    logs = np.log(np.abs(der[ok]))
    m = len(logs)
    if m == 0:
        return LyapunovResult(exponent=math.nan, running=np.empty(0), error=math.nan, n=0,
                              flow_exponent=math.nan,
                              stop_reason=orbit.stop_reason or "no breakaway")
    running = np.cumsum(logs) / np.arange(1, m + 1)
    tail = running[m // 2:]
    error = 0.5 * float(tail.max() - tail.min()) if len(tail) > 1 else math.nan
    A = float(running[-1])
    dtau = np.diff(orbit.t).mean() if len(orbit.t) > 1 else math.nan
    return LyapunovResult(exponent=A, running=running, error=error, n=m,
                          flow_exponent=A / dtau if dtau > 0 else math.nan,
                          stop_reason=orbit.stop_reason)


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
    count, status = run_section(row, n, transient, r_sec, state, xs, vs, ms, R.MAX_STEPS,
                                R.s_cap(osc), R.event_budget(n, transient))
    j = np.arange(count) + transient + k_first
    t = j * osc.period + r_sec
    return PoincareSection(x=xs[:count], v=vs[:count], t=t, mode=ms[:count], phase=phase,
                           stop_reason=stop_reason(status))
