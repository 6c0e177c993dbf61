"""The self-excited (unforced, u0 = 0) oscillator: steady sliding and the stick-slip cycle.

Without forcing the system is autonomous.  Two attractors compete (models-and-proofs.md,
section 1):

* steady sliding: the mass at rest at x* = mu(x_v) (belt ahead, w = -x_v), stable while the
  effective damping lam + mu'(x_v) is positive; on the falling part of a Stribeck or
  Rational law it can be negative: a Hopf point where it crosses 0;
* the stick-slip limit cycle.  Every breakaway leaves from the same state (x' = x_v,
  G = -lam x_v - x = +-mu(0)), so the first breakaway puts the motion on the cycle: the
  one-point map H is a rotation by omega times the cycle's period, H' = 1 (the map tools
  run on it; the phase phi = omega tau is then only a clock, omega = eta/N).

``find_equilibrium`` gives steady sliding with its eigenvalues; they come from the engine's
variational matrix Psi(s) of a short slip at the equilibrium (lambda = ln(mu)/s for its
eigenvalues mu), not from the linearised formula, which the tests hold them to.
``stick_slip_cycle`` runs a start and says which attractor it ends on, with the cycle's
period, amplitude and segment durations.
"""

from __future__ import annotations

import cmath
from dataclasses import dataclass

import numpy as np

from ..core import _engine as E
from ..core import _runner as R
from ..core import physics as P
from ..core.model import Oscillator
from ..core.simulate import simulate

__all__ = ["Equilibrium", "StickSlipCycle", "find_equilibrium", "stick_slip_cycle"]


@dataclass(frozen=True)
class Equilibrium:
    """Steady sliding of an unforced oscillator.

    x, v : the state (v = 0, the mass at rest; the belt slides under it);
    direction : sgn(w) = sgn(-x_v), the slip direction;  damping : lam + mu'(|x_v|);
    eigenvalues : the two eigenvalues of the linearised slip (complex);
    stability : "stable" (both Re < 0), "unstable" (one Re > 0) or "neutral".
    """
    osc: Oscillator
    x: float
    v: float
    direction: int
    damping: float
    eigenvalues: np.ndarray
    stability: str


def _check_autonomous(osc, what):
    osc = R.check_oscillator(osc)
    if not P.is_unforced(osc):
        raise ValueError(f"{what} needs an unforced oscillator (u0=0, no harmonics): a forced "
                         "one has no steady sliding state")
    if osc.xv == 0.0:
        raise ValueError(f"{what} needs a moving belt, xv != 0 (with xv = 0 the mass rests "
                         "stuck)")
    return osc


def find_equilibrium(osc: Oscillator) -> Equilibrium:
    """The steady-sliding state of an unforced oscillator, its eigenvalues and stability."""
    osc = _check_autonomous(osc, "find_equilibrium")
    x, sig = P.steady_sliding(osc)
    damping = P.sliding_damping(osc)
    # a short slip: |Im lambda| s < pi, so the principal logarithm is the eigenvalue
    s = 0.5 / (1.0 + abs(damping))
    st, x1, v1, a11, a12, a21, a22 = E.slip_transition(osc._row, 0.0, x, 0.0, float(sig), s)
    if st == E.REACHED:
        mus = np.linalg.eigvals(np.array([[a11, a12], [a21, a22]]))
        lams = [cmath.log(m) / s for m in mus]
    else:
        # the slip search proved at its start that the slip never ends (the Coulomb closed
        # form at its equilibrium: no homogeneous part) and carried no transition matrix
        # (it returned the identity: eigenvalues 0, 'neutral' whatever the damping); the
        # linearization is x'' + damping x' + x = 0, so the roots of l^2 + damping l + 1
        lams = list(np.roots([1.0, damping, 1.0]).astype(complex))
    lams = np.array(sorted(lams, key=lambda z: (z.real, z.imag)))
    re = lams.real
    tol = 1e-12 * (1.0 + np.abs(lams).max())
    stability = ("unstable" if re.max() > tol else "stable" if re.max() < -tol
                 else "neutral")
    return Equilibrium(osc=osc, x=x, v=0.0, direction=sig, damping=damping,
                       eigenvalues=lams, stability=stability)


@dataclass(frozen=True)
class StickSlipCycle:
    """Where a start of an unforced oscillator ends.

    attractor : "stick-slip" (the limit cycle), "steady sliding" or "undecided";
    period : the cycle's period (time between two breakaways), nan off the cycle;
    x_min, x_max : the cycle's range of x;  amplitude : (x_max - x_min) / 2;
    stick_time, slip_time : the durations of the cycle's stick and slip segments (sums);
    segments : ((mode, duration), ...) in the order of one cycle from a breakaway;
    trajectory : the run it was read from.
    """
    attractor: str
    period: float
    x_min: float
    x_max: float
    amplitude: float
    stick_time: float
    slip_time: float
    segments: tuple
    trajectory: object


def stick_slip_cycle(osc: Oscillator, x0=0.0, v0=None, t_max: float = 2000.0,
                     samples: int = 2001) -> StickSlipCycle:
    """Run an unforced oscillator from (x0, v0) (default: stuck on the belt at x0) for up
    to t_max and say which attractor it ends on.

    Two breakaways make the cycle (each leaves from the same state): its period is their
    distance, its segments the events between them, its range of x from `samples` points of
    the dense solution over one period.  No breakaway in the last half of the run: "steady
    sliding" when the last state is nearer the equilibrium than the first, else "undecided".
    """
    osc = _check_autonomous(osc, "stick_slip_cycle")
    traj = simulate(osc, t_max, x0=x0, v0=v0)
    ev = traj.events
    brk = np.flatnonzero(ev.kind == "stick-slip")
    if len(brk) >= 2 and ev.time[brk[-1]] >= 0.5 * t_max:
        i, j = brk[-2], brk[-1]
        t = ev.time[i:j + 1]
        segs = tuple((int(m), float(d)) for m, d in zip(ev.mode[i:j], np.diff(t)))
        grid = np.linspace(t[0], t[-1], samples)
        xs = traj(grid)[0]
        stick = sum(d for m, d in segs if m == 0)
        return StickSlipCycle("stick-slip", float(t[-1] - t[0]), float(xs.min()),
                              float(xs.max()), float(xs.max() - xs.min()) / 2, stick,
                              float(t[-1] - t[0]) - stick, segs, traj)
    x_eq, _ = P.steady_sliding(osc)
    start = traj.start if traj.start is not None else (0.0, x0, osc.xv, 0)
    d0 = abs(start[1] - x_eq) + abs(start[2])
    d1 = abs(traj.final[1] - x_eq) + abs(traj.final[2])
    kind = "steady sliding" if traj.final[3] != 0 and d1 < d0 else "undecided"
    nan = float("nan")
    return StickSlipCycle(kind, nan, nan, nan, nan, nan, nan, (), traj)
