"""Lyapunov exponent of the one-point map H (eq. 21)."""

from __future__ import annotations

import math

import numpy as np

from ..core.maps import map_orbit
from ..core.model import Oscillator
from ..core.solution import LyapunovResult

__all__ = ["lyapunov"]


def lyapunov(osc: Oscillator, n: int = 10_000, transient: int = 500, x0=0.0, v0=None,
             t0=0.0) -> LyapunovResult:
    """Lyapunov exponent of the one-point map H (eq. 21):

        A = lim (1/n) sum_{p=0}^{n-1} ln |H'(phi_p)|,

    with H' analytic (see :func:`stick_slip_map`).  A > 0 means chaos.  The exponent is per
    iterate of H; ``flow_exponent`` = A / <tau_{n+1} - tau_n> is the largest exponent of the
    flow per unit time (the other two are 0 and -inf, lost in the reduction to H).
    """
    orbit = map_orbit(osc, n, transient, x0, v0, t0, "lyapunov")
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
