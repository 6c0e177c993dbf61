"""One branch problem: R(phi, mu) = 0 for a fixed period, start direction and parameter.

u = (phi, mu): phi the phase of the orbit's first breakaway (lifted, continuous along a
branch), mu the value of the continuation parameter.  R_phi = m - 1 is analytic; R_mu is a
central difference (R(phi, mu + h) - R(phi, mu - h)) / 2h with h = FD_STEP max(1, |mu|):
its error is O(h^2 R_mu''') + O(eps_R/h) ~ 1e-9 (eps_R ~ 1e-15 the rounding of R).  That
is enough for the tangent and the chord Newton
corrector; special points are located by solving on converged points (|R| <= 1e-12), so the
1e-9 of R_mu does not enter their location.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core import _runner
from ...core.model import Oscillator, _real
from ..parameters import PARAMETERS, oscillators_along, values_of
from .find import MAX_HALVINGS, TOL, newton, orbit_of
from .kinds import End, Ending
from .residual import Walk, iterate, wrap
from .shooting import STALL, images, shoot

FD_STEP = 1e-6
FD_AGREE = 1e-2           # one-sided differences agreeing this well: no jump in between
FD_SHRINK = 100.0
FD_TRIES = 2
MAX_CORRECTOR = 12        # Newton iterations of the corrector
POLISH = 3                # further iterations of a tight correction
CONTINUOUS = tuple(p for p in PARAMETERS if p not in ("M", "N"))
DRIFT = 1.0               # a corrected point lies within DRIFT |s| of its predictor
SECANT_DR = 1e-9          # a change of R this small says nothing of R_mu (rounding 1e-15 p)
CACHE = 8                 # oscillators kept (the corrector and R_mu reuse a few values)


def check_continuable(osc: Oscillator, parameter) -> str:
    """A parameter that can be continued: a real Oscillator field or a harmonic."""
    if parameter in ("M", "N"):
        raise ValueError(f"parameter {parameter!r} takes integer values and cannot be "
                         f"continued; continue one of {', '.join(CONTINUOUS)} or "
                         "'amplitudes[k]' / 'phases[k]'")
    oscillators_along(osc, parameter, [value_of(osc, parameter)])   # names it if invalid
    return parameter


def check_bounds(bounds, value, parameter) -> tuple[float, float]:
    """(lo, hi) of a continuation, holding the start's value."""
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ValueError(f"bounds must be a pair (lo, hi) of {parameter} values; "
                         f"got {bounds!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"bounds must be finite with lo < hi; got {bounds!r}")
    if not lo <= value <= hi:
        raise ValueError(f"bounds ({lo:g}, {hi:g}) exclude the start: the orbit has "
                         f"{parameter} = {value!r}")
    return lo, hi


def check_plane(parameters, labels=("parameters[0]", "parameters[1]")) -> tuple[str, str]:
    """The two names of a parameter plane: a pair, the second not the first (a curve of
    codimension one needs two parameters; with one repeated, its system has one).  labels:
    how the two are named in the message (the CLI's options)."""
    try:
        if isinstance(parameters, str):
            raise TypeError
        first, second = parameters
    except (TypeError, ValueError):
        raise ValueError(f"parameters must be a pair of names (mu1, mu2); got "
                         f"{parameters!r}") from None
    if first == second:
        raise ValueError(f"{labels[1]} must differ from {labels[0]} ({first!r}): a curve is "
                         f"traced in a plane of two different parameters")
    return first, second


def bound_ending(name: str, bound: float, value: float) -> Ending:
    """The end at a bound: "reached name = bound" (End.BOUND) where the last point is on
    it (to 1e-12 relative), else the value at which the curve stopped short of it (the
    point on the bound did not converge; End.SHORT_OF_BOUND), to the digits that tell the
    two apart."""
    if abs(value - bound) <= 1e-12 * max(1.0, abs(bound)):
        return Ending(End.BOUND, f"reached {name} = {bound:g}")
    return Ending(End.SHORT_OF_BOUND,
                  f"stopped at {name} = {value:.10g}, short of the bound {bound:g} (the "
                  "point on the bound did not converge)")


def bound_reason(name: str, bound: float, value: float) -> str:
    """The message of ``bound_ending``."""
    return bound_ending(name, bound, value).message


def first_step(ds, ds_max: float, span: float, default: float) -> float:
    """The first arclength step of a continuation over a parameter range of width span:
    ds in (0, span] (ValueError beyond: a first step longer than the range leaves it at
    once, past its folds and its end), `default` where None, and at most ds_max (the step
    control's cap holds from the first step)."""
    if ds is None:
        ds = default
    else:
        ds = _real("ds", ds, 0.0, span, lo_open=True,
                   rng=f"in (0, {span:g}] (at most the width of the bounds)")
    return min(ds, ds_max)


def step_settings(span: float, ds, ds_max, max_points, max_steps, per: float):
    """(ds, ds_max, max_points, max_steps) of a branch over a parameter range of width
    span, each checked: ds_max defaults to span / per, the first step to a tenth of that,
    max_steps to 4 max_points (a step may be retried shorter several times)."""
    ds_max = _real("ds_max", ds_max, 0.0, lo_open=True) if ds_max is not None else span / per
    ds = first_step(ds, ds_max, span, span / (10 * per))
    max_points = _runner.check_count("max_points", max_points, lo=2, hi=10**7)
    max_steps = (4 * max_points if max_steps is None
                 else _runner.check_count("max_steps", max_steps, lo=1, hi=10**8))
    return ds, ds_max, max_points, max_steps


def value_of(osc: Oscillator, parameter: str) -> float:
    if not isinstance(parameter, str):
        raise ValueError(f"parameter must be a string, one of {', '.join(CONTINUOUS)} or "
                         f"'amplitudes[k]' / 'phases[k]'; got {parameter!r}")
    try:
        return float(values_of([osc], parameter)[0])
    except (AttributeError, TypeError, IndexError):
        # oscillators_along gives the full message
        oscillators_along(osc, parameter, [0.0])
        raise


def _secant_r_mu(r_mu, du, w, trial) -> float:
    """R_mu updated from a corrector step du between the walks w and trial (Broyden on the
    R row, R_phi = m - 1 known at both ends): where R_mu changes fast along the branch
    (R_mu'' ~ 1e8 on the period-80 branch of Fig. 6) the base point's value stalls the
    chord iteration.  Kept where the step is mostly in phi or R changed by too little
    to measure (SECANT_DR)."""
    dr = trial.residual - w.residual
    if abs(du[1]) < 0.1 * np.hypot(*du) or abs(dr) < SECANT_DR:
        return r_mu
    slope = (dr - 0.5 * (w.multiplier + trial.multiplier - 2.0) * du[0]) / du[1]
    return float(slope) if math.isfinite(slope) else r_mu


@dataclass
class BranchPoint:
    """A converged point of a branch: u = (phi, mu), the walk there, R_mu and the tangent."""
    u: np.ndarray
    walk: Walk
    r_mu: float = math.nan
    tangent: np.ndarray | None = None

    @property
    def mu(self) -> float:
        return float(self.u[1])

    @property
    def multiplier(self) -> float:
        return self.walk.multiplier

    @property
    def signature(self) -> tuple:
        return self.walk.signature()


class Problem:
    """R(phi, mu) for the orbit family of `orbit` in `parameter`."""

    def __init__(self, osc: Oscillator, parameter: str, period: int, direction: int):
        self.osc, self.parameter, self.p, self.d = osc, parameter, period, direction
        # (lo, hi) validated at both ends: a field checked alone, or with one other
        # (xfk <= xfs), is then valid on the whole interval, so values inside skip the
        # checks (as a sweep does, Oscillator._prechecked); None: check every value
        self.checked = None
        self._last = {}

    def oscillator(self, mu: float) -> Oscillator:
        mu = float(mu)
        osc = self._last.get(mu)
        if osc is None:
            if self.checked is not None and self.checked[0] <= mu <= self.checked[1]:
                osc = self.osc._prechecked(**{self.parameter: mu})
            else:
                osc = oscillators_along(self.osc, self.parameter, [mu])[1][0]
            if len(self._last) >= CACHE:
                self._last.pop(next(iter(self._last)))
            self._last[mu] = osc
        return osc

    def walk(self, phi: float, mu: float) -> Walk | None:
        """H^p from (phi, d) at mu; None where the parameter is invalid or no orbit can close."""
        try:
            osc = self.oscillator(mu)
        except ValueError:
            return None
        w = iterate(osc, phi, self.d, self.p)
        return w if w.ok else None

    def r_mu(self, phi: float, mu: float, r0: float, walk: Walk | None = None) -> float:
        """dR/dmu, r0 = R(phi, mu).  With the walk at (phi, mu) and p >= 2, by the chain rule
        along the orbit (:meth:`r_mu_chain`) where its one-step differences are smooth;
        else by central differences of R itself (module docstring).

        Where H jumps within h of mu (an orbit close to a discontinuity), the two one-sided
        differences disagree: the step is cut by FD_SHRINK (up to FD_TRIES times), and
        then the one-sided difference of smaller size is taken (the other spans the jump).
        One-sided also where mu - h or mu + h is outside the parameter's range."""
        chain = self.r_mu_chain(walk, mu) if walk is not None and self.p >= 2 else None
        if chain is not None:
            return chain
        h = FD_STEP * max(1.0, abs(mu))
        for _ in range(FD_TRIES):
            a, b = self.walk(phi, mu + h), self.walk(phi, mu - h)
            if a is None or b is None:
                # at the edge of the parameter's range (lam = 0, u0 = 0, ...): one-sided
                if a is None and b is None:
                    return math.nan
                return (a.residual - r0) / h if b is None else (r0 - b.residual) / h
            up, down = (a.residual - r0) / h, (r0 - b.residual) / h
            if abs(up - down) <= FD_AGREE * max(abs(up), abs(down), 1.0):
                return (a.residual - b.residual) / (2.0 * h)
            h /= FD_SHRINK
        return up if abs(up) < abs(down) else down

    def r_mu_chain(self, walk: Walk, mu: float) -> float | None:
        """dR/dmu = sum_i H_mu(phi_i) prod_{j>i} H'(phi_j) (d phi_{i+1}/d mu = H_mu(phi_i) +
        H'(phi_i) d phi_i/d mu, d phi_0/d mu = 0), with H' analytic and each one-step H_mu a
        central difference.  A difference of H^p itself is too coarse on a long orbit:
        R_mu'' grows like the partial products of H' (the period-80 branch of Fig. 6: R_mu
        = 3.68, its central difference at h = 2e-6 gives 31, the one-sided ones 146 and
        -83).  The steps are cut by FD_SHRINK while the one-sided differences of some
        step disagree (FD_AGREE; a jump of H within h); None if they still do, or a step
        cannot be taken (the parameter's range edge)."""
        p = self.p
        phis, dirs = walk.phi[:p], walk.direction[:p]
        here = walk.phi[1:p + 1]               # H(phi_i) = phi_{i+1}, to the rounding
        h = FD_STEP * max(1.0, abs(mu))
        for _ in range(FD_TRIES):
            up, down = (images(self.oscillator, phis, dirs, m) for m in (mu + h, mu - h))
            if up is None or down is None:
                return None
            a, b = wrap(up - here) / h, wrap(here - down) / h
            if np.all(np.abs(a - b) <= FD_AGREE * np.maximum(np.maximum(abs(a), abs(b)), 1.0)):
                g = 0.0
                for h_mu, d in zip(0.5 * (a + b), walk.derivative):
                    g = h_mu + d * g
                return float(g)
            h /= FD_SHRINK
        return None

    def tangent(self, pt: BranchPoint, previous: np.ndarray | None, sense: float = 1.0) -> bool:
        """Fill pt.r_mu and the unit tangent t ⟂ (R_phi, R_mu), oriented along `previous`
        (or with t_mu of sign `sense` at the start).  False if R_mu cannot be evaluated."""
        pt.r_mu = self.r_mu(pt.u[0], pt.mu, pt.walk.residual, pt.walk)
        if not math.isfinite(pt.r_mu):
            return False
        t = np.array([-pt.r_mu, pt.multiplier - 1.0])
        t /= np.hypot(*t)
        ref = previous if previous is not None else np.array([0.0, sense])
        pt.tangent = t if t @ ref >= 0 else -t
        return True

    def correct(self, base: BranchPoint, s: float, tight: bool = False) -> BranchPoint | None:
        """The branch point on the hyperplane t.(u - base.u) = s, t = base.tangent: chord
        Newton on (R, t.(u - pred)) with R_mu from base, each step halved until |R|
        decreases (R jumps where H does: a full step could land across); None if |R| <=
        1e-12 is not reached in MAX_CORRECTOR iterations.  tight: iterate on while |R|
        halves (up to POLISH more times), for special points.  None as well where the
        point found lies farther than DRIFT |s| from the predictor (not the next point of
        the branch: the curve there bends more than a step this long allows)."""
        t = base.tangent
        u = base.u + s * t
        w = self.walk(u[0], u[1])
        if w is None or not w.closes:
            return None
        best, extra = None, 0
        r_mu = base.r_mu
        for _ in range(MAX_CORRECTOR + POLISH):
            r = w.residual
            if abs(r) <= TOL:
                best = BranchPoint(u=u.copy(), walk=w)
                extra += 1
                if not tight or r == 0.0 or extra > POLISH:
                    break
            J = np.array([[w.multiplier - 1.0, r_mu], [t[0], t[1]]])
            try:
                du = np.linalg.solve(J, [-r, s - t @ (u - base.u)])
            except np.linalg.LinAlgError:
                break
            if not np.all(np.isfinite(du)):
                break
            du *= min(1.0, 0.5 / np.hypot(*du))      # R is an angle: no step beyond 0.5
            for _ in range(MAX_HALVINGS):
                trial = self.walk(u[0] + du[0], u[1] + du[1])
                if trial is not None and trial.closes and abs(trial.residual) < abs(r):
                    break
                du *= 0.5
            else:
                break
            r_mu = _secant_r_mu(r_mu, du, w, trial)
            u, w = u + du, trial
        if best is None and w.ok and abs(w.residual) < STALL:
            # stalled at the rounding floor of a long orbit: close it one breakaway at a time
            lift = u[0] - w.phi[0]               # the walk's phases are taken in [0, 2 pi)
            got = shoot(w, self.oscillator, float(u[1]), TOL, row=t,
                        target=s + t @ base.u - t[0] * lift)
            if got is not None and got[0].closes:
                best = BranchPoint(u=np.array([u[0] + wrap(got[0].phi[0] - w.phi[0]),
                                               got[1]]), walk=got[0])
        if best is not None and np.hypot(*(best.u - base.u - s * t)) > DRIFT * abs(s):
            # the hyperplane meets the solution set again far away (the branch beyond a
            # jump of H, another branch): not the point next to base; a smaller step
            return None
        return best

    def at_value(self, base: BranchPoint, mu: float) -> BranchPoint | None:
        """The branch point at parameter mu near base (Newton in phi at fixed mu)."""
        phi = base.u[0] + (mu - base.mu) * base.tangent[0] / base.tangent[1] \
            if base.tangent is not None and base.tangent[1] != 0 else base.u[0]
        try:
            osc = self.oscillator(mu)
        except ValueError:
            return None
        try:
            w = newton(osc, phi, self.d, self.p)
        except ValueError:
            return None
        lifted = base.u[0] + float(np.mod(w.phi[0] - base.u[0] + math.pi, 2 * math.pi) - math.pi)
        return BranchPoint(u=np.array([lifted, mu]), walk=w)

    def orbit(self, pt: BranchPoint):
        return orbit_of(self.oscillator(pt.mu), pt.walk)
