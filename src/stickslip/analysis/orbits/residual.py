"""The orbit equation R(phi; mu) = wrap(H^p(phi) - phi) and its derivatives.

A breakaway is fixed by its phase phi (eq. 16) and its slip direction d = +-1 (eq. 19), so a
period-p orbit of the map H (eq. 20) that starts in direction d is a root of

    R(phi) = wrap(H^p(phi) - phi),      wrap: into (-pi, pi],

with the direction after p breakaways equal to d again.  Its slope is R'(phi) = m - 1 with
m = prod_{i<p} H'(phi_i) the multiplier (H' analytic, from the engine).  Lifted to the line,
H^p(phi) - phi = 2 pi k + wrap(...) where k is the number of forcing periods T = 2 pi N/eta the
orbit spans (``forcing_periods``).

The signature is the sequence of segments over the p breakaways, read off the engine's
events: "slip+" / "slip-" (x' > x_v / x' < x_v), "stick", and "reversal" (slip turns around
at belt speed without sticking).  H^p is smooth in (phi, mu) while the signature stays the same.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core import _engine as _eng
from ...core import _runner
from ...core.model import Oscillator
from ...core.solution import stop_reason
from ...core._engine import walk, walk_batch

TWO_PI = 2.0 * math.pi
EVENTS_KEPT = 64          # switching events recorded per breakaway (for the signature);
#                           a walk with more switches between two breakaways stops there
#                           ("no breakaway"): such motion is left to the stroboscopic map
MAX_SOLVED_PERIOD = 1000  # longest orbit (in breakaways) the solvers accept


def wrap(angle):
    """angle into (-pi, pi] (vectorised)."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), TWO_PI)


def check_period(period) -> int:
    return _runner.check_count("period", period, lo=1, hi=MAX_SOLVED_PERIOD)


def check_direction(direction) -> int:
    if direction not in (1, -1) or isinstance(direction, bool):
        raise ValueError(f"direction must be +1 (slip with x' > x_v after the breakaway) or "
                         f"-1 (x' < x_v); got {direction!r}")
    return int(direction)


@dataclass(frozen=True)
class Walk:
    """p iterates of H from the breakaway (phi[0], direction[0]).

    phi, direction : (p + 1,) the start and the p breakaways after it;
    derivative : (p,) H'(phi_i), i < p;  periods : whole forcing periods up to breakaway p;
    events : (kind, k, r, x, mode) arrays of the switching events on the way;
    reason : None, or why fewer than p breakaways were found (engine stop reason);
    residual : R = wrap(H^p(phi_0) - phi_0);  multiplier : m = prod H'(phi_i) = R' + 1
    (both nan when the walk stopped early).
    """
    phi: np.ndarray
    direction: np.ndarray
    derivative: np.ndarray
    periods: float
    events: tuple
    reason: str | None
    residual: float = math.nan
    multiplier: float = math.nan

    @property
    def ok(self) -> bool:
        return self.reason is None

    @property
    def closes(self) -> bool:
        """The direction after p breakaways is the start's (needed for an orbit)."""
        return self.ok and self.direction[-1] == self.direction[0]

    @property
    def forcing_periods(self) -> int:
        """Forcing periods spanned: round((H^p(phi) - phi lifted) / 2 pi)."""
        lifted = TWO_PI * self.periods + self.phi[-1] - self.phi[0]
        return int(round(lifted / TWO_PI))

    @property
    def x(self) -> np.ndarray:
        """(p,) positions (eq. 19) of the orbit's breakaways, from the engine's events:
        point i >= 1 is breakaway i, point 0 the closing breakaway p."""
        kinds, xs = self.events[0], self.events[3]
        at = xs[kinds == _eng.STICK_SLIP]
        return np.roll(at, 1)

    def signature(self) -> tuple:
        """Segments from the start to the p-th breakaway (see the module docstring)."""
        kinds, modes = self.events[0], self.events[4]
        return segments(self.direction[0], kinds[:-1], modes[:-1])   # last: breakaway p


def segments(mode0, kinds, modes) -> tuple:
    """Segment names from a start in mode0 (0 stick, +-1 slip) through events (kind, mode
    after it); a reversal is named between its two slips."""
    segs = [segment(mode0)]
    for kind, mode in zip(kinds, modes):
        if kind == _eng.REVERSAL:
            segs.append("reversal")
        segs.append(segment(mode))
    return tuple(segs)


def cyclic(names) -> tuple:
    """Segment names over one cycle as a cyclic sequence, independent of where the cycle was
    cut: the last segment joined to the first where they are the same motion (the cut fell
    inside it), then the rotation that is least in order.  Two orbits of one branch whose
    section time moved across a segment's end compare equal."""
    names = list(names)
    if len(names) > 1 and names[0] == names[-1]:
        names = names[:-1]
    return min([tuple(names[i:] + names[:i]) for i in range(len(names))] or [()])


def segment(mode) -> str:
    """The name of the motion in engine mode ``mode``: 0 "stick", +1 "slip+", -1 "slip-"."""
    return "stick" if mode == 0 else ("slip+" if mode > 0 else "slip-")


def iterate(osc: Oscillator, phi: float, direction: int, period: int) -> Walk:
    """p = period iterates of H from the breakaway (phi, direction), with every event."""
    p = period
    phi = math.fmod(phi, TWO_PI)
    phi = phi + TWO_PI if phi < 0 else phi
    out = np.empty((3, p))                      # phase, H', whole periods
    dirs = np.empty(p, np.int64)
    cap = EVENTS_KEPT * p
    ev = np.empty((3, cap))                     # k, r, x
    ev_i = np.empty((2, cap), np.int64)         # kind, mode
    found, status, n_ev = walk(osc._row, phi, direction, p, out[0], dirs, out[1], out[2],
                               ev_i[0], ev[0], ev[1], ev[2], ev_i[1], _runner.MAX_STEPS,
                               _runner.s_cap(osc), EVENTS_KEPT)
    reason = stop_reason(status) if found < p else None
    if reason is None and n_ev > cap:
        reason = f"more than {cap} switching events in {p} breakaways"
    n = min(n_ev, cap)
    phis = np.empty(found + 1)
    phis[0], phis[1:] = phi, out[0, :found]
    der = out[1, :found]
    res = mult = math.nan
    if reason is None:
        res = _wrap1(phis[-1] - phi)
        mult = math.prod(der.tolist())
    return Walk(phi=phis, direction=np.concatenate([[direction], dirs[:found]]).astype(np.int8),
                derivative=der, periods=float(out[2, found - 1]) if found else 0.0,
                events=(ev_i[0, :n], ev[0, :n], ev[1, :n], ev[2, :n], ev_i[1, :n]),
                reason=reason, residual=res, multiplier=mult)


def _wrap1(a: float) -> float:
    """wrap for one float."""
    return math.pi - (math.pi - a) % TWO_PI


def residual_grid(osc: Oscillator, phis: np.ndarray, directions: np.ndarray, period: int):
    """R and R' = m - 1 at many starts at once (all cores); nan where no orbit can close
    (the walk stopped early or the direction after p breakaways differs)."""
    m = len(phis)
    p = period
    out = [np.zeros((m, p)), np.zeros((m, p), np.int64), np.zeros((m, p)), np.zeros((m, p))]
    found = np.zeros(m, np.int64)
    status = np.zeros(m, np.int64)
    phis = np.mod(np.asarray(phis, dtype=float), TWO_PI)
    walk_batch(osc._row, phis,
               np.ascontiguousarray(directions, dtype=np.int64), p, *out, found, status,
               _runner.MAX_STEPS, _runner.s_cap(osc), EVENTS_KEPT)
    good = (found == p) & (out[1][:, -1] == directions)
    res = np.where(good, wrap(out[0][:, -1] - phis), np.nan)
    slope = np.where(good, np.prod(out[2], axis=1) - 1.0, np.nan)
    return res, slope
