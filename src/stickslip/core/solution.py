"""Typed result objects: what each function returns, with named fields."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._kernels import engine as _eng
from .._kernels import events as _evt

__all__ = ["Events", "Trajectory", "MapOrbit", "LyapunovResult", "PoincareSection",
           "EVENT_KINDS", "stop_reason"]

MAX_EVENTS = 100   # Python-side status: simulate stopped at its max_events bound

EVENT_KINDS = {_eng.SLIP_STICK: "slip-stick", _eng.STICK_SLIP: "stick-slip",
               _eng.REVERSAL: "reversal"}

_REASONS = {
    _eng.EVENT: None,
    _eng.END: None,
    _evt.PERM_SLIP: "permanent slip",
    _evt.PERM_STICK: "permanent stick",
    _evt.STEP_LIMIT: "step limit",
    _evt.NONFINITE: "non-finite state",
    _eng.NO_EVENT: "no switching event",
    _eng.NO_BREAKAWAY: "no breakaway",
    MAX_EVENTS: "max_events reached",
}


def stop_reason(status: int) -> str | None:
    """Why a run stopped early (None: it did what was asked).

    "permanent slip" / "permanent stick": proved that no switch (breakaway) happens again;
    "no switching event": none within the search horizon ``_runner.s_cap`` (undamped motion
    that may never return to belt speed); "no breakaway": 10 000 switches (reversals) in a
    row without a stick, the mass keeps slipping; "max_events reached": simulate's bound;
    "step limit" / "non-finite state": a search gave up or the state overflowed (should not
    happen: please report it).
    """
    return _REASONS[int(status)]


@dataclass(frozen=True)
class Events:
    """Switching events in time order.

    time : event times tau;  x, v : state at the event (v = x_v at every switch);
    kind : "slip-stick", "stick-slip" or "reversal";  mode : motion after the event
    (0 stick, +1 slip with x' > x_v, -1 slip with x' < x_v).
    """
    time: np.ndarray
    x: np.ndarray
    v: np.ndarray
    kind: np.ndarray
    mode: np.ndarray

    def __len__(self) -> int:
        return len(self.time)

    def of_kind(self, kind: str) -> np.ndarray:
        """Boolean mask of events of one kind."""
        return self.kind == kind


@dataclass(frozen=True)
class Trajectory:
    """Result of :func:`stickslip.simulate`.

    events : every switching event in (t0, t_end] (a release at t0 is included);
    t, x, v : dense samples every dt (empty when dt is None);
    final : (tau, x, v, mode) at t_end or where the run stopped;
    stop_reason : None; "permanent slip" / "permanent stick" when it is proved that no
    switch happens any more (the samples still reach t_end, in closed form); otherwise why
    it stopped before t_end.
    """
    events: Events
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    final: tuple
    stop_reason: str | None


@dataclass(frozen=True)
class MapOrbit:
    """Result of :func:`stickslip.stick_slip_map`: n breakaways (stick-to-slip events).

    t : breakaway times tau_n;  phi : phase omega tau_n mod 2 pi (eq. 16);
    x : breakaway position (eq. 19);  direction : +1 (x' > x_v after) or -1;
    derivative : H'(phi_n) = d phi_{n+1}/d phi_n, analytic (nan where the next breakaway
    was not reached);  stop_reason : None, or why fewer than n were found;
    final_state : (k, r, x, v, mode), the engine state at the last event, to continue from.
    """
    t: np.ndarray
    phi: np.ndarray
    x: np.ndarray
    direction: np.ndarray
    derivative: np.ndarray
    stop_reason: str | None
    final_state: np.ndarray

    def __len__(self) -> int:
        return len(self.t)


@dataclass(frozen=True)
class LyapunovResult:
    """Result of :func:`stickslip.lyapunov`.

    exponent : A of eq. (21), per iterate of the map H;  running : the partial means
    (1/m) sum_{p<m} ln|H'(phi_p)|, m = 1..n;  error : half the spread of the running mean
    over the last half of the iterates (a convergence estimate);  n : iterates used;
    flow_exponent : A / <delta tau>, the largest exponent of the flow per unit time;
    stop_reason : as for MapOrbit.
    """
    exponent: float
    running: np.ndarray
    error: float
    n: int
    flow_exponent: float
    stop_reason: str | None


@dataclass(frozen=True)
class PoincareSection:
    """Result of :func:`stickslip.poincare_section`: states at phi = phase (eq. 18).

    x, v : state at tau_j = (phase + 2 pi j)/omega;  t : those times;
    mode : motion there (0 stick, +-1 slip);  stop_reason : as for MapOrbit.
    """
    x: np.ndarray
    v: np.ndarray
    t: np.ndarray
    mode: np.ndarray
    phase: float
    stop_reason: str | None
