"""The stick-slip cycle continued from its grazing to the Hopf point of steady sliding
(issue 21: where the cycle begins and ends along a parameter).

Unforced, on a velocity-weakening law: steady sliding is stable above the Hopf point
x_v,H and its Hopf bifurcation is subcritical, so an unstable periodic orbit of pure slip
(the mass never reaches belt speed) surrounds it above x_v,H.  That orbit grows with x_v
until it touches belt speed: there (``cycle_grazing``) it is the stick-slip cycle's own
orbit, whose slip leaves the breakaway state and comes back to it tangentially.  So the
stick-slip cycle, followed past its grazing, is this slip orbit, and continuing it toward
smaller amplitude says whether it ends on the Hopf point (amplitude -> 0 at x_v,H, period
-> 2 pi / omega_H) or fails to.

The orbit: the slip in direction sig = sgn(-x_v) from (x*(x_v) + a, 0) (x* the equilibrium,
a > 0 the amplitude at the section x' = 0) closes after T:

    F(x_v, T; a) = (x(T) - x*(x_v) - a,  x'(T)) = 0,

solved by Newton's method in (x_v, T) at each amplitude (natural continuation in a: near
the Hopf point x_v - x_v,H ~ a^2, so x_v as the parameter would fold there and a would
not).  dF/dT is the vector field at T; the state part of the Jacobian is the engine's
variational matrix Psi(T) (``slip_transition``); dF/dx_v alone is a central difference (the
engine has no parameter sensitivity).  The orbit must stay in slip over [0, T] (the engine's
event search finds no return to belt speed), else the step fails.

The trace runs on the continuation engine (``engine.Tracer``, this module's ``Problem``)
from the grazing down to a = A_END a_G; the meeting point is the limit a -> 0 of the last
three points (x_v and T as quadratics in a^2, the Hopf normal form), compared with the
"hopf" point of ``continuation(find_equilibrium(osc), "xv", ...)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core import _engine as E
from ...core import physics as P
from ...core.model import Oscillator
from ..equilibria import find_equilibrium, stick_slip_cycle
from .engine import Budget, Outcome, Settings, Tracer
from .equilibrium import continue_equilibrium
from .kinds import End, Ending, Kind
from .result import SpecialPoint

__all__ = ["CycleToHopf", "continue_slip_cycle"]

NEWTON_TOL = 1e-12
NEWTON_ITER = 30
A_END = 1e-4              # the trace stops at this fraction of the grazing amplitude
MEET_TOL = 1e-6           # |x_v(a -> 0) - x_v,H| allowed to say the branch meets Hopf


@dataclass(frozen=True)
class CycleToHopf:
    """The slip orbit continued from the grazing of the stick-slip cycle.

    amplitude, xv, period : the branch (amplitude a at the section x' = 0, decreasing);
    grazing : the grazing-slip SpecialPoint it starts from;  hopf : the "hopf" SpecialPoint
    of steady sliding in the branch's x_v range (None: none there);  xv_limit, period_limit :
    the branch's limit a -> 0;  meets : it ends on the Hopf point (|xv_limit - x_v,H| <=
    MEET_TOL (1 + |x_v,H|)); ending : why the trace ended (an ``Ending``); detail : text.
    """
    amplitude: np.ndarray
    xv: np.ndarray
    period: np.ndarray
    grazing: SpecialPoint
    hopf: SpecialPoint | None
    xv_limit: float
    period_limit: float
    meets: bool
    ending: Ending
    detail: str


def _closing(osc: Oscillator, a: float, T: float):
    """(F, Psi, f(T)) of the slip orbit at amplitude a over T (None if it reaches the belt
    or the engine fails)."""
    x_eq, sig = P.steady_sliding(osc)
    x0 = x_eq + a
    st, x1, v1, a11, a12, a21, a22 = E.slip_transition(osc._row, 0.0, x0, 0.0, float(sig), T)
    if st != E.REACHED or not (math.isfinite(x1) and math.isfinite(v1)):
        return None
    acc = P.slip_acceleration(osc, T, x1, v1, sig)
    return np.array([x1 - x0, v1]), np.array([[a11, a12], [a21, a22]]), np.array([v1, acc])


class SlipCycleProblem:
    """The continuation problem of the slip orbit in its amplitude (module docstring):
    points are (a, x_v, T)."""

    def __init__(self, osc: Oscillator, a_end: float):
        self.osc, self.a_end = osc, a_end

    def residual(self, u):
        a, xv, T = u
        got = _closing(self.osc.replace(xv=xv), a, T)
        return None if got is None else got[0]

    def jacobian(self, u):
        """dF/d(x_v, T): the x_v column by a central difference, the T column f(T)."""
        a, xv, T = u
        got = _closing(self.osc.replace(xv=xv), a, T)
        if got is None:
            return None
        d = 1e-7 * (1.0 + abs(xv))
        up, dn = (_closing(self.osc.replace(xv=xv + e), a, T) for e in (d, -d))
        if up is None or dn is None:
            return None
        return np.column_stack([(up[0] - dn[0]) / (2 * d), got[2]])

    def valid(self, u) -> bool:
        return self.residual(u) is not None

    def newton(self, a, xv, T):
        """(x_v, T) of the orbit at amplitude a from a guess, or None."""
        for _ in range(NEWTON_ITER):
            F = self.residual((a, xv, T))
            J = self.jacobian((a, xv, T))
            if F is None or J is None:
                return None
            try:
                dxv, dT = np.linalg.solve(J, -F)
            except np.linalg.LinAlgError:
                return None
            xv, T = xv + dxv, T + dT
            if abs(dxv) <= NEWTON_TOL * (1 + abs(xv)) and abs(dT) <= NEWTON_TOL * (1 + T):
                return (xv, T) if self.valid((a, xv, T)) else None
        return None

    def step(self, p, ds, points):
        a_new = max(p[0] - ds, self.a_end)
        if len(points) >= 2:              # secant predictor in a
            q = points[-2]
            r = (a_new - p[0]) / (p[0] - q[0])
            guess = (p[1] + r * (p[1] - q[1]), p[2] + r * (p[2] - q[2]))
        else:
            guess = (p[1], p[2])
        got = self.newton(a_new, *guess)
        if got is None:
            return None
        end = (Ending(End.BOUND, f"reached amplitude {a_new:.3g} (A_END of the grazing's)")
               if a_new <= self.a_end else None)
        return Outcome(point=(a_new, *got), ending=end)

    def stuck(self, p, ds, points):
        return Outcome(ending=Ending(End.NEWTON_FAILED,
                                     f"no slip orbit found below amplitude {p[0]:.6g} "
                                     f"(x_v = {p[1]:.12g})"))

    def may_grow(self, a, b) -> bool:
        return True


def _grazing_orbit(osc, g: SpecialPoint):
    """(a, x_v, T) of the slip orbit at the grazing: the stick-slip cycle just below it
    (its stick is nil there) read at its largest x, Newton-refined at that amplitude."""
    xv = g.value - 10 * max(g.error, 1e-12) * (1 + abs(g.value))
    cyc = stick_slip_cycle(osc.replace(xv=xv))
    if cyc.attractor != "stick-slip":
        raise ValueError(f"no stick-slip cycle just below the grazing at x_v = {g.value:.12g}")
    x_eq, _ = P.steady_sliding(osc.replace(xv=xv))
    return cyc.x_max - x_eq, xv, cyc.period


def _limit(a, y) -> float:
    """y at a -> 0 from the last three points, by a quadratic in a^2 (the Hopf normal form:
    x_v - x_v,H and T - T_H are even in the amplitude)."""
    k = min(len(a), 3)
    return float(np.polyval(np.polyfit(a[-k:] ** 2, y[-k:], k - 1), 0.0))


def continue_slip_cycle(grazing: SpecialPoint, points: int = 200) -> CycleToHopf:
    """The stick-slip cycle continued from its grazing (``cycle_grazing(osc, "xv", ...)``)
    as the slip orbit it becomes, toward smaller amplitude, and where it meets the Hopf
    point of steady sliding or fails to (module docstring)."""
    if not isinstance(grazing, SpecialPoint) or grazing.kind != Kind.GRAZING_SLIP:
        raise ValueError("grazing must be the SpecialPoint of cycle_grazing (kind "
                         f"'grazing-slip'); got {grazing!r}")
    if grazing.parameter != "xv":
        raise ValueError(f"continue_slip_cycle continues along xv; the grazing is along "
                         f"{grazing.parameter!r}")
    osc = grazing.orbit.osc
    a0, xv0, T0 = _grazing_orbit(osc, grazing)
    problem = SlipCycleProblem(osc, A_END * a0)
    first = problem.newton(a0 * (1 - 1e-3), xv0, T0)
    if first is None:
        raise ValueError(f"the slip orbit at the grazing x_v = {grazing.value:.12g} did not "
                         "converge")
    start = (a0 * (1 - 1e-3), *first)
    tracer = Tracer(Settings(ds=a0 / 50, ds_max=a0 / 20, ds_min=a0 * 1e-6, grow=1.5),
                    Budget(points))
    pts, _, ending = tracer.trace(problem, start)
    a, xv, T = (np.array(c) for c in zip(*pts))
    lo, hi = float(xv.min()), float(xv.max())
    branch = continue_equilibrium(find_equilibrium(osc.replace(xv=hi)), "xv",
                                  (lo - 0.5 * (hi - lo) - 1e-3, hi), points=101)
    hopf = next((sp for sp in branch.special if sp.kind == Kind.HOPF), None)
    xv_lim, T_lim = _limit(a, xv), _limit(a, T)
    meets = (ending.code == End.BOUND and hopf is not None
             and abs(xv_lim - hopf.value) <= MEET_TOL * (1 + abs(hopf.value)))
    if meets:
        detail = (f"meets the Hopf point x_v = {hopf.value:.12g} (limit {xv_lim:.12g}, "
                  f"period {T_lim:.10g})")
    else:
        detail = (f"does not reach the Hopf point: {ending.message}"
                  + ("" if hopf is None else f"; the Hopf point is at x_v = {hopf.value:.12g}"))
    return CycleToHopf(a, xv, T, grazing, hopf, xv_lim, T_lim, meets, ending, detail)
