"""Typed result objects: what each function returns, with named fields and short reprs
(arrays are shown by their first and last values and their length, never in full)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from .._kernels import engine as _eng
from .._kernels import events as _evt
from ._runner import split_times
from .periods import MAX_PERIOD, detect_period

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


def _brief(value) -> str:
    """A value in a few characters: arrays by their ends and length."""
    if isinstance(value, np.ndarray):
        if value.size <= 3:
            return np.array2string(value.ravel(), precision=6, separator=", ")
        return f"[{_brief(value.flat[0])}, ..., {_brief(value.flat[-1])}] ({value.size})"
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.6g}"
    if isinstance(value, np.integer):
        return str(int(value))
    if isinstance(value, (tuple, list)):
        return "(" + ", ".join(_brief(v) for v in value) + ")"
    if isinstance(value, (str, np.str_)):
        return repr(str(value))
    if isinstance(value, Events):
        return f"<{len(value)} events>"
    return repr(value)


class _ShortRepr:
    """A repr of one or two lines whatever the size of the result."""

    def __repr__(self) -> str:
        shown = ", ".join(f"{f.name}={_brief(getattr(self, f.name))}" for f in fields(self)
                          if f.repr)
        return f"{type(self).__name__}({shown})"


def check_span(t, lo: float, hi: float) -> np.ndarray:
    """The times ``t`` (array) of a dense solution over [lo, hi], else a ValueError naming
    ``t``, the span and the offending values (plain numbers)."""
    tq = np.asarray(t, dtype=float)
    bad = tq[~(np.isfinite(tq) & (tq >= lo) & (tq <= hi))]
    if bad.size:
        shown = ", ".join(repr(float(x)) for x in bad[:3]) + (", ..." if bad.size > 3 else "")
        raise ValueError(f"t must be finite and in [{lo!r}, {hi!r}] (the simulated span); "
                         f"got {shown}")
    return tq


@dataclass(frozen=True, repr=False)
class Events(_ShortRepr):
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

    def of_kind(self, kind: str) -> Events:
        """The events of one kind ("slip-stick", "stick-slip" or "reversal"), in time order.
        (The boolean mask is ``events.kind == kind``.)"""
        if kind not in EVENT_KINDS.values():
            raise ValueError(f"kind must be one of {', '.join(map(repr, EVENT_KINDS.values()))}"
                             f"; got {kind!r}")
        mask = self.kind == kind
        return Events(time=self.time[mask], x=self.x[mask], v=self.v[mask],
                      kind=self.kind[mask], mode=self.mode[mask])

    def __repr__(self) -> str:
        counts = ", ".join(f"{int(np.sum(self.kind == k))} {k}" for k in EVENT_KINDS.values())
        span = f"; tau in [{self.time[0]:.6g}, {self.time[-1]:.6g}]" if len(self) else ""
        return f"Events({len(self)} events: {counts}{span})"


@dataclass(frozen=True, repr=False)
class Trajectory(_ShortRepr):
    """Result of :func:`stickslip.simulate`.

    events : every switching event in [t0 + transient, t_end] (a release at t0 is included);
    t, x, v : dense samples every dt from t0 + transient (empty when dt is None);
    final : (tau, x, v, mode) at t_end or where the run stopped;
    stop_reason : None; "permanent slip" / "permanent stick" when it is proved that no
    switch happens any more (the samples still reach t_end, in closed form); otherwise why
    it stopped before t_end;
    start : (tau, x, v, mode) where the returned span begins (t0 + transient).

    The trajectory is also its own dense solution: ``traj(t)`` is the state (x, x') at any
    time(s) t in [start tau, final tau], shape (2,) + shape(t), evaluated from the closed
    form of the segment (between two events) that holds t -- as the ``sol`` of
    ``scipy.integrate.solve_ivp(..., dense_output=True)``, but exact.
    """
    events: Events
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    final: tuple
    stop_reason: str | None
    start: tuple | None = None
    _row: np.ndarray | None = field(default=None, repr=False, compare=False)

    def __call__(self, t) -> np.ndarray:
        if self._row is None or self.start is None:
            raise ValueError("this Trajectory has no dense solution: make it with simulate()")
        lo, hi = float(self.start[0]), float(self.final[0])
        tq = check_span(t, lo, hi)
        ev = self.events
        seg_t = np.concatenate([[lo], ev.time])
        seg_x = np.concatenate([[self.start[1]], ev.x])
        seg_v = np.concatenate([[self.start[2]], ev.v])
        seg_mode = np.concatenate([[self.start[3]], ev.mode]).astype(np.int64)
        seg_k, seg_r = split_times(self._row, seg_t)
        flat = tq.ravel()
        which = np.maximum(np.searchsorted(seg_t, flat, side="right") - 1, 0)
        k, r = split_times(self._row, flat)
        out = np.empty((2, flat.size))
        _eng.segment_states(self._row, seg_k, seg_r, seg_x, seg_v, seg_mode, which, k, r,
                            out[0], out[1])
        return out.reshape((2,) + tq.shape)


@dataclass(frozen=True, repr=False)
class MapOrbit(_ShortRepr):
    """Result of :func:`stickslip.stick_slip_map`: n breakaways (stick-to-slip events).

    t : breakaway times tau_n;  phi : phase omega tau_n mod 2 pi (eq. 16);
    x : breakaway position (eq. 19);  direction : +1 (x' > x_v after) or -1;
    derivative : H'(phi_n) = d phi_{n+1}/d phi_n, analytic (nan where the next breakaway
    was not reached);  stop_reason : None, or why fewer than n were found;
    final_state : (k, r, x, v, mode), the engine state at the last event, to continue from;
    period : the map's period over these iterates (0: none).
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

    @property
    def period(self) -> int:
        """Period of the map at the end of this orbit: the smallest p <= MAX_PERIOD (64)
        with |phi_{i+p} - phi_i| <= PERIOD_TOL (on the circle) over the last 2 p_max + 1
        breakaways (p_max = min(64, (n - 1) // 2)); 0 when there is none (chaos, a longer
        period, or a transient too short).  The test of the sweeps
        (:func:`stickslip.core.periods.detect_period`)."""
        p_max = min(MAX_PERIOD, (len(self.phi) - 1) // 2)
        if p_max < 1:
            return 0
        return int(detect_period(self.phi[-(2 * p_max + 1):], p_max)[0])

    def __repr__(self) -> str:
        span = f", tau in [{self.t[0]:.6g}, {self.t[-1]:.6g}]" if len(self) else ""
        return (f"MapOrbit({len(self)} breakaways{span}, period={self.period}, "
                f"stop_reason={self.stop_reason!r})")


@dataclass(frozen=True, repr=False)
class LyapunovResult(_ShortRepr):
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


@dataclass(frozen=True, repr=False)
class PoincareSection(_ShortRepr):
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
