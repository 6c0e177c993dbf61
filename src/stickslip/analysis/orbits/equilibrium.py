"""Steady sliding continued in one parameter, with its Hopf points (issue 21).

Natural continuation: the equilibrium of ``analysis.equilibria.find_equilibrium`` at each of
`points` parameter values between the bounds (it is explicit, x* = mu(|x_v|), so no
predictor or corrector is needed).  A "hopf" special point is where the largest real part
of the two eigenvalues changes sign between two neighbours with a complex pair there
(|effective damping| < 2); it is located by regula falsi on that real part
(``search.regula_falsi``) until the bracket is below HOPF_TOL.  The eigenvalues come from
the engine's variational matrix (not the linearised formula), so the located point is held
to its closed form by the tests (xv_H = vs ln((static - kinetic) / (vs lam)) for an
exponential Stribeck law).

``cycle_grazing`` finds where the stick-slip cycle stops sticking along a parameter: the
slip from the breakaway state just touches belt speed (grazing-sliding).
"""

from __future__ import annotations

import numpy as np

from ...core import physics as P
from ...core.simulate import simulate
from ..equilibria import Equilibrium, find_equilibrium
from ..parameters import oscillators_along, values_of
from .kinds import End, Kind
from .problem import check_bounds, check_continuable
from .result import Branch, SpecialPoint, special_variables
from .search import bisect, regula_falsi

HOPF_TOL = 1e-12          # width of the final bracket of a Hopf point (relative to 1 + |mu|)
MAX_ITER = 200


def _growth(eq: Equilibrium) -> float:
    """The largest real part of the eigenvalues: < 0 stable, > 0 unstable."""
    return float(eq.eigenvalues.real.max())


def continue_equilibrium(eq: Equilibrium, parameter: str, bounds, points: int = 201) -> Branch:
    """The branch of steady sliding over [lo, hi] of `parameter` (any continuable one,
    ``friction.vs`` included) at `points` values, with its Hopf points and two ends."""
    if not isinstance(eq, Equilibrium):
        raise ValueError(f"eq must be an Equilibrium (find_equilibrium); got {type(eq).__name__}")
    osc = eq.osc
    parameter = check_continuable(osc, parameter)       # law paths ("friction.vs") included
    value = float(values_of([osc], parameter)[0])
    lo, hi = check_bounds(bounds, value, parameter)
    mus = np.linspace(lo, hi, points)
    dim, oscs = oscillators_along(osc, parameter, mus)
    eqs = [find_equilibrium(o) for o in oscs]
    growth = np.array([_growth(e) for e in eqs])
    special = [SpecialPoint(Kind.END, parameter, lo, eqs[0], detail="lower bound",
                            code=End.BOUND)]
    for i in np.flatnonzero(np.sign(growth[:-1]) * np.sign(growth[1:]) < 0):
        if abs(eqs[i].damping) < 2.0 or abs(eqs[i + 1].damping) < 2.0:
            special.append(_hopf(osc, parameter, mus[i], mus[i + 1], growth[i], growth[i + 1]))
    special.append(SpecialPoint(Kind.END, parameter, hi, eqs[-1], detail="upper bound",
                                code=End.BOUND))
    lam = np.array([e.eigenvalues for e in eqs])
    ds = Branch({
        "x": ("s", np.array([e.x for e in eqs])),
        "damping": ("s", np.array([e.damping for e in eqs])),
        "eigenvalue_real": (("s", "eigen"), lam.real),
        "eigenvalue_imag": (("s", "eigen"), lam.imag),
        "stable": ("s", growth < 0),
        **special_variables(special),
    }, coords={dim: ("s", mus), "s": ("s", mus - value)})
    ds.special = special
    return ds


def _at(osc, parameter: str, mu: float):
    """osc with `parameter` set to mu (checked as along a sweep)."""
    return oscillators_along(osc, parameter, [mu])[1][0]


def _hopf(osc, parameter, a, b, fa, fb) -> SpecialPoint:
    def growth_at(mu):
        return _growth(find_equilibrium(_at(osc, parameter, mu)))

    def stop(a, b, fa, fb, last):
        return abs(b - a) <= HOPF_TOL * (1.0 + abs(a)) or last == 0.0

    a, b, fa, fb, failed = regula_falsi(growth_at, a, b, fa, fb, stop, MAX_ITER)
    mu = a if abs(fa) <= abs(fb) else b
    eq = find_equilibrium(_at(osc, parameter, mu))
    return SpecialPoint(Kind.HOPF, parameter, float(mu), eq, error=float(abs(b - a)),
                        detail=f"a complex pair crosses the imaginary axis at "
                               f"+-{abs(eq.eigenvalues.imag).max():.6g} i")


# the grazing of the stick-slip cycle
GRAZE_TOL = 1e-11         # width of the final bracket (relative to 1 + |mu|)
WINDOW = 6.0 * np.pi      # the first slip is watched this long (three free oscillations)
DT = 0.01                 # samples of it, to tell a first approach that turns back


def first_slip_returns(osc) -> bool:
    """True when the slip that leaves the belt at a breakaway of the unforced cycle comes
    back to belt speed on its first approach (the cycle sticks); False when |w| turns up
    again short of 0 (a sampled interior minimum of |w|: the slip passes the belt by).

    The engine decides the return (its event search: a touch to rounding counts), so the
    grazing it brackets is the engine's; the samples only tell the two shapes apart.
    """
    d = -1 if osc.xv > 0 else 1            # the slip a stick on a moving belt ends in
    x_b = float(P.breakaway_x(osc, 0.0, d))
    traj = simulate(osc, WINDOW, x0=x_b, dt=DT)
    ev = traj.events
    end = ev.time[1] if len(ev) > 1 else np.inf
    inside = (traj.t > ev.time[0]) & (traj.t < end)
    s = d * (traj.v[inside] - osc.xv)      # |w| on the first slip
    turned = np.any((s[1:-1] < s[:-2]) & (s[1:-1] <= s[2:]))
    return bool(len(ev) > 1 and not turned)


def cycle_grazing(osc, parameter: str, bounds) -> SpecialPoint:
    """Where along `parameter` in bounds (lo, hi) the stick-slip cycle of an unforced
    oscillator stops sticking: its slip just touches belt speed (a "grazing-slip"),
    located by bisection on ``first_slip_returns`` to GRAZE_TOL.  The bounds must bracket
    it (the cycle sticks at one end and not at the other)."""
    eq = find_equilibrium(osc)                  # the checks: unforced, moving belt
    try:
        first = float(bounds[0])
    except (TypeError, ValueError, IndexError):
        first = 0.0                             # check_bounds names the bad bounds
    lo, hi = check_bounds(bounds, first, parameter)   # need not hold osc's own value

    def at(mu):
        return first_slip_returns(_at(eq.osc, parameter, mu))
    a, b = at(lo), at(hi)
    if a == b:
        raise ValueError(f"bounds ({lo:g}, {hi:g}) do not bracket a grazing: the cycle "
                         f"{'sticks' if a else 'does not stick'} at both ends")
    good, bad = (lo, hi) if a else (hi, lo)
    good, bad, _, _ = bisect(lambda x, g, p: (at(x), None), good, bad, None, GRAZE_TOL,
                             MAX_ITER, scale=1.0 / (1.0 + abs(good)))
    mid = 0.5 * (good + bad)
    return SpecialPoint(Kind.GRAZING_SLIP, parameter, float(mid),
                        find_equilibrium(_at(eq.osc, parameter, mid)),
                        error=float(abs(bad - good)),
                        detail=f"the stick-slip cycle sticks on the {parameter} = "
                               f"{good:.12g} side and slips past the belt on the other")
