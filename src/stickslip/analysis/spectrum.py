"""The Lyapunov spectrum of an n-DOF friction system: all 2n exponents per unit time.

Benettin's method on the exact tangent flow: the Jacobian of the motion is a product of
the modes' flow Jacobians (closed form, ``Mode.flow_jacobian``) and of the saltation
matrices of the events (``SystemTrajectory.tangent_pieces``); an orthonormal frame is
carried through it and re-orthonormalised (QR) after every factor, and the exponents are
the mean growth rates ln |R_ii| per unit time.  A stick makes the tangent flow singular (a
stuck coordinate forgets its velocity): an exponent whose R_ii vanished is -inf.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core._runner import check_count
from ..core.blas import one_blas_thread
from ..core.model import _real
from ..core.simulate_system import as_system, simulate_system
from ..core.solution import _ShortRepr

__all__ = ["lyapunov_spectrum", "SpectrumResult"]

COLLAPSED = 1e-12       # |R_ii| below this (relative to the frame) is a lost direction


@dataclass(frozen=True, repr=False)
class SpectrumResult(_ShortRepr):
    """Result of :func:`lyapunov_spectrum`.

    exponents : the 2n exponents per unit time, largest first (-inf: a direction lost in
    a stick);  error : per exponent, half the spread of its running estimate over the last
    half of the periods (a convergence estimate);  running : (periods, 2n) the estimates
    after each period;  period : the time of one period;  n : periods used;  stop_reason :
    as for simulate.
    """
    exponents: np.ndarray
    error: np.ndarray
    running: np.ndarray
    period: float
    n: int
    stop_reason: str | None


def _period(system) -> float:
    """The first harmonic's period, or one time unit without forcing."""
    for h in system.forcing:
        if h.frequency > 0:
            return 2.0 * math.pi / h.frequency
    return 1.0


def lyapunov_spectrum(system, n: int = 1000, transient: int = 100, q0=None, v0=None,
                      t0: float = 0.0) -> SpectrumResult:
    """All 2n Lyapunov exponents of ``system`` (a System, or an Oscillator) per unit time.

    n, transient : periods of the first harmonic (one time unit without forcing) averaged
    over and skipped first;  q0, v0, t0 : the start, as for ``simulate``.
    """
    system = as_system(system)
    n = check_count("n", n)
    transient = check_count("transient", transient, lo=0)
    t0 = _real("t0", t0)
    T = _period(system)
    t_keep = t0 + transient * T
    tr = simulate_system(system, t_keep + n * T, q0, v0, t0, transient=transient * T)
    cuts = t_keep + T * np.arange(1, n + 1)
    exps, err, running = spectrum_along(tr, t_keep, cuts)
    if not len(running):
        # a run stopped before one period was averaged: its "exponents" are the log of
        # one event's saltation over a sliver of time (e.g. 5.7e5), not a spectrum
        raise ValueError(f"lyapunov_spectrum: the run stopped at t = {float(tr.final[0]):.6g}"
                         f" ({tr.stop_reason}), before one of the n = {n} periods after the "
                         f"transient (from t = {t_keep:.6g}) was done: no exponent can be "
                         f"given")
    order = np.argsort(-exps, kind="stable")
    return SpectrumResult(exponents=exps[order], error=err[order], running=running[:, order],
                          period=T, n=len(running), stop_reason=tr.stop_reason)


@one_blas_thread
def spectrum_along(tr, t_from: float, cuts) -> tuple:
    """(exponents, errors, running estimates) of the run ``tr`` over [t_from, cuts[-1]]
    (or its end, if it stopped earlier), unsorted: Benettin's QR after every factor of
    the exact tangent flow (``tr.tangent_pieces``), a running estimate at each cut.  The
    errors are half the spread of the running estimates over the last half of the cuts."""
    cuts = np.asarray(cuts, float)
    dim = 2 * tr._segments.system.n
    Q, logs, running, k = np.eye(dim), np.zeros(dim), [], 0
    for a, b, factor in tr.tangent_pieces([t_from, *cuts[:-1]]):
        if b < t_from or (a < b == t_from):          # before the window
            continue
        if a >= cuts[-1]:                              # after it
            break
        Q, R = np.linalg.qr(factor @ Q)
        d = np.abs(np.diag(R))
        with np.errstate(divide="ignore"):
            logs += np.where(d > COLLAPSED, np.log(np.maximum(d, 1e-300)), -np.inf)
        while k < len(cuts) and b >= cuts[k] * (1 - 1e-15):
            running.append(logs / (cuts[k] - t_from))
            k += 1
    span = min(float(tr.final[0]), float(cuts[-1])) - t_from
    exps = logs / span if span > 0 else np.full(dim, np.nan)
    running = np.array(running).reshape(-1, dim)
    tail = running[len(running) // 2:]
    with np.errstate(invalid="ignore"):
        err = (0.5 * (tail.max(axis=0) - tail.min(axis=0)) if len(tail) > 1
               else np.full(dim, np.nan))
    err = np.where(np.isneginf(exps), 0.0, err)
    return exps, err, running
