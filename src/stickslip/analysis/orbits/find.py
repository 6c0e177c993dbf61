"""Periodic orbits of H: Newton from a guess (find_orbit), and all of them (periodic_orbits).

Both solve R(phi) = wrap(H^p(phi) - phi) = 0 (see :mod:`.residual`) with the analytic slope
R' = m - 1.  ``periodic_orbits`` brackets the sign changes of R on a grid of phases for both
slip directions, refines intervals where two roots could hide between grid points, and
polishes each bracket with a safeguarded Newton (bisection when a step leaves the bracket).
"""

from __future__ import annotations

import math

import numpy as np

from ...core import _runner
from ...core.maps import stick_slip_map
from ...core.physics import is_unforced
from ...core.model import Oscillator, _real
from ...core.system import System
from .residual import (
    TWO_PI,
    Walk,
    check_direction,
    check_period,
    iterate,
    residual_grid,
    wrap,
)
from .result import PeriodicOrbit
from .shooting import STALL, shoot
from .system_orbit import find_section_orbit, find_system_orbit, system_orbits

__all__ = ["find_orbit", "periodic_orbits", "orbit_of", "check_minimal_period"]

TOL = 1e-12               # |R| at a solution
MAX_NEWTON = 60           # Newton iterations from a guess
MAX_HALVINGS = 30         # step halvings in one Newton iteration
MAX_BRACKET = 200         # iterations of the bracketed solver (bisection alone needs ~50)
SAME_POINT = 1e-9         # two breakaways closer than this in phase are the same point
REFINE = 8                # subintervals of a grid interval that may hide two roots
MAX_DEPTH = 4             # refinement levels
#: stop reasons of a map run that mean the motion goes on without sticking
STROBE_REASONS = ("no breakaway", "permanent slip")


def orbit_of(osc: Oscillator, w: Walk) -> PeriodicOrbit:
    """The PeriodicOrbit of a closed walk."""
    p = len(w.derivative)
    phi = w.phi[:p].copy()
    d = w.direction[:p].copy()
    m = w.multiplier
    return PeriodicOrbit(osc=osc, period=p, phi=phi, x=w.x, direction=d,
                         derivative=w.derivative.copy(), multiplier=m, stable=bool(abs(m) < 1),
                         signature=w.signature(), forcing_periods=w.forcing_periods,
                         residual=abs(w.residual))


def newton(osc: Oscillator, phi: float, d: int, p: int, tol: float = TOL,
           max_iter: int = MAX_NEWTON) -> Walk:
    """Newton on R from phi with step halving (|R| must decrease); the closed walk at
    |R| <= tol, else ValueError giving the last residual."""
    w = iterate(osc, phi, d, p)
    for _ in range(max_iter):
        r = w.residual
        if abs(r) <= tol:
            if not w.closes:
                raise ValueError(f"phi: the solution at phi={w.phi[0]:.12g} comes back after "
                                 f"{p} breakaways with direction {w.direction[-1]:+d}, not "
                                 f"{d:+d}: no period-{p} orbit there")
            return w
        step = _newton_step(w)
        for _ in range(MAX_HALVINGS):
            trial = iterate(osc, w.phi[0] + step, d, p) if math.isfinite(step) else w
            if trial.ok and abs(trial.residual) < abs(r):
                w = trial
                break
            step *= 0.5
        else:
            break
    shot = _shot(osc, w, tol)
    if shot is not None:
        return shot
    raise ValueError(f"phi: Newton on R(phi) = wrap(H^{p}(phi) - phi) from phi={phi!r} "
                     f"(direction {d:+d}) did not converge: |R| = {abs(w.residual):.3g} "
                     f"> {tol:g} at phi={w.phi[0]:.12g}"
                     + (f" ({w.reason})" if w.reason else ""))


def _shot(osc, w: Walk, tol: float) -> Walk | None:
    """The closed walk by multiple shooting from w, where single shooting stalled at the
    rounding floor of a long orbit (|R| < STALL, :mod:`.shooting`), else None."""
    if not (w.ok and abs(w.residual) < STALL):
        return None
    got = shoot(w, lambda mu: osc, 0.0, tol)
    return got[0] if got is not None and got[0].closes else None


def _newton_step(w: Walk) -> float:
    slope = w.multiplier - 1.0
    if not w.ok or slope == 0.0 or not math.isfinite(slope):
        return math.nan
    # R is an angle: a step beyond pi can only land on another orbit
    return float(np.clip(-w.residual / slope, -1.0, 1.0))


def _check_forced(osc) -> Oscillator:
    """An oscillator with forcing: unforced, H is a rotation (every breakaway leaves from
    the same state, H' = 1), whose fixed points are not its orbits."""
    osc = _runner.check_oscillator(osc)
    if is_unforced(osc):
        raise ValueError("osc is unforced (u0=0): its map H is a rotation by the stick-slip "
                         "cycle's period (H' = 1) and has no periodic orbits in phi; use "
                         "stickslip.stick_slip_cycle for the cycle and find_equilibrium for "
                         "steady sliding")
    return osc


def find_orbit(osc: Oscillator, phi=None, period: int = 1, direction=None,
               transient: int = 500, *, q0=None, v0=None, t0=0.0, periods: int = 1,
               max_iter: int = 60, section: str = "strobe", contact: int = 0) -> PeriodicOrbit:
    """The period-p orbit of H through a guess, by Newton on R(phi) = wrap(H^p(phi) - phi).

    For a :class:`~stickslip.System` (``osc`` is one): the orbit as a fixed point of the
    stroboscopic map, P^k(u) = u, u = (q, v) at t0, k = ``periods`` forcing periods, by
    Newton from (q0, v0) with the exact Jacobian, at most max_iter iterations; a
    ``SystemOrbit`` with every Floquet multiplier and each contact's segments
    (:func:`.system_orbit.find_system_orbit`).  phi, period, direction and transient are
    the Oscillator's (refused with a System); q0, v0, t0, periods, max_iter the System's.
    ``section="breakaway"``: the orbit as a fixed point of the map at the breakaways of
    ``contact`` instead, periods = its breakaways per cycle
    (:func:`.system_orbit.find_section_orbit`; with or without forcing).

    Parameters
    ----------
    osc : Oscillator
    phi : float, optional
        Guess of one breakaway phase (eq. 16, radians).  None: the attractor reached after
        ``transient`` breakaways from the default start gives phi and direction.
    period : int in [1, 1000]
        p, breakaways per cycle: the orbit's minimal period.  An orbit of smaller period q
        (a divisor of p: also a root of R^p, traversed p/q times) is refused with a
        ValueError naming q (``check_minimal_period``).
    direction : +1 or -1, optional
        Slip direction after the breakaway (eq. 19 sign).  None with phi given: both are
        tried and the one that converges (from the smaller initial |R|) is returned.

    Returns a PeriodicOrbit with |R| <= 1e-12.  Raises ValueError naming the parameter for
    bad input, when Newton does not converge (the message gives the residual) and when it
    converges to an orbit of smaller period.  Where the motion from the default start
    never sticks (no breakaway: slip with reversals only), the message points to
    ``find_strobe_orbit``, the orbit as a fixed point of the stroboscopic map.
    """
    if isinstance(osc, System):
        _only_for_oscillator(phi=phi, period=period, direction=direction,
                             transient=transient)
        if check_section(section) == "breakaway":
            return find_section_orbit(osc, q0, v0, t0, periods, contact, max_iter)
        _only_for_section(contact=contact)
        return find_system_orbit(osc, q0, v0, t0, periods, max_iter)
    _only_for_system(q0=q0, v0=v0, t0=t0, periods=periods, max_iter=max_iter,
                     section=section, contact=contact)
    osc = _check_forced(osc)
    p = check_period(period)
    transient = _runner.check_count("transient", transient, lo=0)
    att = None                # the run from the default start, made once where needed
    if phi is None:
        att = stick_slip_map(osc, 1, transient=transient)
        if len(att.phi) == 0:
            raise ValueError(f"phi: no breakaway after {transient} from the default start "
                             f"({att.stop_reason}); "
                             + (_strobe_hint(att) or "give a guess phi"))
        phi = float(att.phi[0])
        direction = int(att.direction[0]) if direction is None else direction
    phi = _real("phi", phi)
    dirs = (1, -1) if direction is None else (check_direction(direction),)
    dirs = sorted(dirs, key=lambda d: _abs_residual(osc, phi, d, p))
    errors = []
    for d in dirs:
        try:
            w = newton(osc, phi, d, p)
            check_minimal_period(w, "period")
            return orbit_of(osc, w)
        except ValueError as e:
            errors.append(str(e))
    if att is None:
        att = stick_slip_map(osc, 1, transient=transient)
    hint = _strobe_hint(att)
    raise ValueError("; ".join(errors) + (f"; and from the default start {hint}" if hint
                                          else ""))


def _strobe_hint(att) -> str:
    """Where the map run att (from the default start) found no breakaway because the motion
    never sticks (it slips on, reversing at belt speed): the pointer to the stroboscopic
    map's orbits, which need no breakaway; else ''."""
    if len(att.phi) or att.stop_reason not in STROBE_REASONS:
        return ""
    return ("the motion never sticks, so it has no orbit of H (eq. 20, breakaway to "
            "breakaway): find its periodic orbit as a fixed point of the stroboscopic map, "
            "find_strobe_orbit(osc, x, v, phase=0.0, periods=k) from a guess (x, v) of the "
            "state at that phase (e.g. the end of a simulate run)")


def _abs_residual(osc, phi, d, p) -> float:
    r = iterate(osc, phi, d, p).residual
    return abs(r) if math.isfinite(r) else math.inf


#: the defaults of the arguments that belong to one kind of model only
_OSC_DEFAULTS = dict(phi=None, period=1, direction=None, transient=500, n_grid=2048)
_SYS_DEFAULTS = dict(q0=None, v0=None, t0=0.0, periods=1, max_iter=60, starts=None,
                     section="strobe", contact=0)
SECTIONS = ("strobe", "breakaway")


def check_section(section) -> str:
    """A System's Poincare section: "strobe" (a forcing phase) or "breakaway" (the
    breakaways of one contact); else ValueError naming it."""
    if section not in SECTIONS:
        raise ValueError(f"section must be one of {', '.join(SECTIONS)}; got {section!r}")
    return section


def _only_for_section(**given) -> None:
    """ValueError naming a breakaway-section argument given with section="strobe"."""
    for name, value in given.items():
        if _differs(value, _SYS_DEFAULTS[name]):
            raise ValueError(f"{name} is for section='breakaway' (the breakaways of one "
                             f"contact); the stroboscopic section has no contact")


def _differs(value, default) -> bool:
    """Whether an argument was given other than its default (None, a number or a name;
    any other value, e.g. an array, differs)."""
    if default is None or value is None:
        return value is not default
    if isinstance(default, str):
        return not (isinstance(value, str) and value == default)
    return not (isinstance(value, (int, float, np.integer, np.floating))
                and value == default)


def _only_for_oscillator(**given) -> None:
    """ValueError naming an Oscillator-only argument given (not its default) with a System."""
    for name, value in given.items():
        if _differs(value, _OSC_DEFAULTS[name]):
            raise ValueError(f"{name} is for an Oscillator's breakaway map H; a System's "
                             f"orbits take q0, v0, t0, periods (forcing periods)")


def _only_for_system(**given) -> None:
    """ValueError naming a System-only argument given (not its default) with an Oscillator."""
    for name, value in given.items():
        if _differs(value, _SYS_DEFAULTS[name]):
            raise ValueError(f"{name} is for a System; an Oscillator's orbits of H take phi,"
                             f" period, direction (or pass osc.system for the stroboscopic "
                             f"orbits of the one-mass System)")


def periodic_orbits(osc: Oscillator, period: int = 1, n_grid: int = 2048, *, starts=None,
                    t0=0.0, periods: int = 1, section: str = "strobe",
                    contact: int = 0) -> list:
    """Every period-p orbit of H (minimal period p), stable and unstable.

    For a :class:`~stickslip.System`: the distinct period-k orbits (k = ``periods``
    forcing periods, minimal) that Newton reaches from the ``starts``, a sequence of (q0, v0)
    pairs (:func:`.system_orbit.system_orbits`); a System has no grid of all orbits.
    ``section="breakaway"``: orbits with ``periods`` breakaways of ``contact`` per cycle.

    R(phi) is evaluated at n_grid phases for each slip direction (all cores).  A sign change
    between neighbours (not a jump of the wrap by 2 pi) is a bracket; an interval where
    |R| is smaller than its slope times the spacing is split REFINE-fold (up to MAX_DEPTH
    times) so that two close roots are not missed.  Each bracket is solved to |R| <= 1e-12;
    a bracket that closes onto a discontinuity of H (|R| does not go to 0) is not an orbit.
    Orbits are returned once (cyclic shifts removed), each starting at its smallest phase,
    sorted by that phase and direction.  Roots where R touches 0 without changing sign
    (exactly at a fold) are not found.
    """
    if isinstance(osc, System):
        _only_for_oscillator(period=period, n_grid=n_grid)
        if check_section(section) == "strobe":
            _only_for_section(contact=contact)
        return system_orbits(osc, starts, t0, periods, section, contact)
    _only_for_system(starts=starts, t0=t0, periods=periods, section=section,
                     contact=contact)
    osc = _check_forced(osc)
    p = check_period(period)
    n_grid = _runner.check_count("n_grid", n_grid, lo=16, hi=10**6)
    orbits = []
    for d in (1, -1):
        for a, b in _brackets(osc, d, p, n_grid):
            w = _bracketed(osc, a, b, d, p)
            if w is None or _known(orbits, w.phi[0], d) or _minimal_period(w) < p:
                continue
            orbits.append(_canonical(osc, w))
    return sorted(orbits, key=lambda o: (o.phi[0], o.direction[0]))


def _brackets(osc, d, p, n_grid):
    """Intervals [a, b] of phase where R changes sign (direction d)."""
    lo = np.arange(n_grid) * (TWO_PI / n_grid)
    hi = np.append(lo[1:], TWO_PI)
    out = []
    for depth in range(MAX_DEPTH + 1):
        m = len(lo)
        res, slope = residual_grid(osc, np.concatenate([lo, hi]), np.full(2 * m, d), p)
        ra, rb = res[:m], res[m:]
        ok = np.isfinite(ra) & np.isfinite(rb) & (np.abs(ra - rb) < math.pi)
        change = ok & (np.sign(ra) != np.sign(rb))
        out += list(zip(lo[change], hi[change]))
        # |R| below |R'| h at both ends: R may dip through 0 and back inside
        reach = np.maximum(np.abs(slope[:m]), np.abs(slope[m:])) * (hi - lo)
        hidden = ok & ~change & (np.minimum(np.abs(ra), np.abs(rb)) < reach)
        if not hidden.any() or depth == MAX_DEPTH:
            break
        edges = lo[hidden, None] + (hi - lo)[hidden, None] * np.linspace(0, 1, REFINE + 1)
        lo, hi = edges[:, :-1].ravel(), edges[:, 1:].ravel()
    return out


def _bracketed(osc, a, b, d, p) -> Walk | None:
    """Safeguarded Newton inside [a, b] (R(a), R(b) of opposite signs); None if the bracket
    closes on a jump of R or the root does not close in direction."""
    wa = iterate(osc, a, d, p)
    ra = wa.residual
    w = iterate(osc, 0.5 * (a + b), d, p)
    for _ in range(MAX_BRACKET):
        r = w.residual
        if not math.isfinite(r):
            return None
        if abs(r) <= TOL:
            return w if w.closes else None
        x = w.phi[0]
        if np.sign(r) == np.sign(ra):
            a, ra = x, r
        else:
            b = x
        step = _newton_step(w)
        nxt = x + step if math.isfinite(step) else math.nan
        if not (min(a, b) < nxt < max(a, b)):
            nxt = 0.5 * (a + b)
        if abs(b - a) < 4e-16 * TWO_PI:
            return None
        w = iterate(osc, nxt, d, p)
    return None


def _known(orbits, phi, d) -> bool:
    for o in orbits:
        close = np.abs(wrap(o.phi - phi)) < SAME_POINT
        if np.any(close & (o.direction == d)):
            return True
    return False


def check_minimal_period(w: Walk, name: str) -> None:
    """ValueError (naming `name`) where the closed walk w is an orbit of smaller period q
    than its p breakaways, traversed p/q times: its multiplier is then m_q^(p/q), so a
    continuation of it would see m = +1 (a false fold) wherever the period-q orbit doubles."""
    p, q = len(w.derivative), _minimal_period(w)
    if q < p:
        raise ValueError(f"{name}: the orbit found at phi = {w.phi[0]:.12g} (direction "
                         f"{int(w.direction[0]):+d}) has minimal period {q}, not {p}: it is "
                         f"the period-{q} orbit traversed {p // q} times; ask for "
                         f"period={q}")


def _minimal_period(w: Walk) -> int:
    """The least q dividing p at which the walk's breakaway repeats (phase within
    SAME_POINT, same direction)."""
    p = len(w.derivative)
    for q in range(1, p):
        if p % q == 0 and abs(wrap(w.phi[q] - w.phi[0])) < SAME_POINT and \
                w.direction[q] == w.direction[0]:
            return q
    return p


def subperiod_gap(w: Walk, q: int) -> float:
    """max_i |phi_{i+q} - phi_i| (on the circle) over the walk's p breakaways: how far the
    orbit is from being a period-q orbit traversed p/q times (0 where it is one)."""
    p = len(w.derivative)
    phi = np.asarray(w.phi[:p], float)
    return float(np.max(np.abs(wrap(np.roll(phi, -q) - phi))))


def _canonical(osc, w: Walk) -> PeriodicOrbit:
    """The orbit re-solved from its smallest phase (a cyclic shift of the same orbit)."""
    p = len(w.derivative)
    j = int(np.argmin(w.phi[:p]))
    if j == 0:
        return orbit_of(osc, w)
    return orbit_of(osc, newton(osc, float(w.phi[j]), int(w.direction[j]), p))
