"""The fold and period-doubling curves of the period-1 to period-p orbits in a parameter
plane (mu1, mu2), gathered from lines mu2 = const (issue 12, "curves over the map").

On each line, every period-p orbit (``periodic_orbits`` at a few values of mu1) is continued
in mu1 over the plane's range; each fold (m = +1) and period doubling (m = -1) found on
those branches is continued in (mu1, mu2) (``curves.continue_curve``).  A branch or a curve
already traced is not traced again: an orbit whose phase lies on a computed branch where
that branch passes its mu1, or a special point on a computed curve of its kind and period
where that curve crosses its line, is skipped.  The curves end at the plane's edges or
where Newton fails (a cusp, or a grazing: H^p is not smooth there).

Every loop is bounded: lines x start values x orbits, and each continuation by its point
limit.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..parameters import oscillators_along
from .continuation import continuation
from .curves import _Curve, _on_edge, continue_curve
from .find import periodic_orbits
from .kinds import CROSSINGS, Kind
from .problem import value_of
from .result import branch_attrs
from .tangent_curve import continue_tangent_curve

__all__ = ["plane_curves", "curves_through", "join_curves"]

SAME_MU = 1e-7           # a curve's exact crossing of a line this close in mu1 (and
SAME_PHI = 1e-5          # rad in phase) to a special point: the point is on that curve
BRANCH_PHI = 0.05        # rad: a branch's interpolated phase this close to an orbit's


def plane_curves(osc, parameters, bounds, lines, periods=(1, 2, 3), starts: int = 6,
                 max_points: int = 400, n_grid: int = 1024, ds_min: float = 1e-8):
    """The fold and period-doubling curves of the orbits of the given periods in the plane
    parameters = (mu1, mu2) over bounds = ((lo1, hi1), (lo2, hi2)).

    lines : values of mu2 whose lines are searched; starts : values of mu1 per line at which
    every orbit is found (``periodic_orbits`` with n_grid phases); max_points : bound on
    each branch and each curve; ds_min : the step at which a curve whose Newton keeps
    failing ends (its end is then located to about that, in arclength).  Returns (curves,
    points): the curves as Branch datasets (``continue_curve``) and the special points
    they were started from."""
    (name1, name2), ((lo1, hi1), _) = parameters, bounds
    curves, points, branches = [], [], []
    for mu2 in lines:
        line = oscillators_along(osc, name2, [float(mu2)])[1][0]
        for p in periods:
            for mu1 in np.linspace(lo1, hi1, starts + 2)[1:-1]:
                at = oscillators_along(line, name1, [float(mu1)])[1][0]
                for orb in periodic_orbits(at, period=p, n_grid=n_grid):
                    if any(_on_branch(b, mu1, orb.phi) for b in branches):
                        continue
                    b = continuation(orb, name1, (lo1, hi1), max_points=max_points)
                    branches.append(b)
                    curves_through(b.special, parameters, bounds, max_points, ds_min,
                                   curves, points)
    return curves, points


def curves_through(special, parameters, bounds, max_points: int = 400,
                   ds_min: float = 1e-8, curves=None, points=None, kinds=CROSSINGS):
    """The curve through each special point of the given kinds (default: each fold and
    period doubling; ``curves.GRAZING_CURVES`` for the grazings) among the special points
    of a branch, in the plane parameters over bounds, skipping a point on a curve already
    in ``curves`` (those of other points, or given).  Returns (curves, points), the lists
    given extended.  The points are taken by increasing parameter value (a branch lists
    them along its arclength), so a curve through several of them starts at the lowest."""
    curves = [] if curves is None else curves
    points = [] if points is None else points
    for sp in sorted(special, key=lambda sp: sp.value):
        if sp.kind in kinds and not _known(curves, points, sp, parameters, bounds):
            if sp.kind == Kind.TANGENT_BREAKAWAY:
                curves.append(continue_tangent_curve(sp, parameters, bounds,
                                                     max_points=max_points))
            else:
                curves.append(continue_curve(sp, parameters, bounds, max_points=max_points,
                                             ds_min=ds_min))
            points.append(sp)
    return curves, points


def _crossings(mu, phi, at):
    """(mu, phi) where the polyline (mu, phi) passes mu = at, by linear interpolation."""
    k = np.flatnonzero(np.sign(mu[1:] - at) != np.sign(mu[:-1] - at))
    w = (at - mu[k]) / (mu[k + 1] - mu[k])
    d = np.angle(np.exp(1j * (phi[k + 1] - phi[k])))       # the short way on the circle
    return phi[k] + w * d


def _close_phase(a, phis, tol) -> bool:
    """Some phase of a is within tol of some phase of phis, on the circle."""
    d = np.asarray(a, float)[:, None] - np.asarray(phis, float)[None, :]
    return bool(np.any(np.abs(np.angle(np.exp(1j * d))) < tol))


def _on_branch(branch, mu1, phis) -> bool:
    """An orbit (its p phases phis, at mu1) lies on the branch: a breakaway of the branch
    passes mu1 at one of the phases."""
    if branch.attrs["period"] != len(phis):
        return False
    mu = branch[_var(branch.attrs["parameter"])].values
    return any(_close_phase(_crossings(mu, branch.phi_all.values[:, j], mu1), phis,
                            BRANCH_PHI)
               for j in range(branch.sizes["point"]))


def _known(curves, points, sp, parameters, bounds) -> bool:
    """The special point sp (a fold or doubling at mu1 = sp.value on its line mu2) lies on
    a computed curve of its kind and period: where that curve crosses the line, Newton on
    the curve's system with mu2 fixed (``curves._on_edge``) lands within SAME_MU of
    sp.value, at one of the orbit's phases (within SAME_PHI)."""
    orb = sp.orbit
    mu2 = value_of(orb.osc, parameters[1])
    for c, start in zip(curves, points):
        if c.attrs["curve"] != sp.kind or c.attrs["period"] != orb.period:
            continue
        u = np.column_stack([np.unwrap(c.phi.values), c[_var(parameters[0])].values,
                             c[_var(parameters[1])].values])
        system = _Curve(start, parameters, [tuple(b) for b in bounds])
        for k in np.flatnonzero(np.sign(u[1:, 2] - mu2) != np.sign(u[:-1, 2] - mu2)):
            got = _on_edge(system, u[k], u[k + 1], 1, mu2)
            if got is not None and abs(got[0][1] - sp.value) < SAME_MU \
                    and _close_phase([got[0][0]], orb.phi, SAME_PHI):
                return True
    return False


def _var(name: str) -> str:
    """The variable of a parameter in a branch or curve file ("amplitudes[1]" ->
    "amplitudes_1")."""
    return name.replace("[", "_").replace("]", "")


def join_curves(curves, points, osc, parameters, bounds) -> xr.Dataset:
    """The curves (continued from the special points ``points``) as one Dataset along
    ``s`` (all points, curve after curve): mu1, mu2, phi, multiplier, residual and
    ``curve_index`` (the point's curve); along ``curve``: curve_kind, curve_period,
    curve_direction (slip direction after the breakaway phi), curve_start and curve_line
    (mu1 and mu2 of the special point) and curve_ends (why each of its two ends is
    there, one line each)."""
    n1, n2 = (_var(n) for n in parameters)
    cat = {v: np.concatenate([c[v].values for c in curves] or [np.zeros(0)])
           for v in (n1, n2, "phi", "multiplier", "residual")}
    index = np.concatenate([np.full(c.sizes["s"], k, np.int32)
                            for k, c in enumerate(curves)] or [np.zeros(0, np.int32)])
    attrs = branch_attrs(osc, f"{parameters[0]},{parameters[1]}",
                         [list(b) for b in bounds], map="H", curves=len(curves))
    attrs["bounds"] = str(attrs["bounds"])
    for k in parameters:
        attrs.pop(k, None)              # varied along the curves, not fixed
    return xr.Dataset(
        {**{v: ("s", a) for v, a in cat.items()}, "curve_index": ("s", index),
         "curve_kind": ("curve", np.array([c.attrs["curve"] for c in curves], dtype=str)),
         "curve_period": ("curve", np.array([c.attrs["period"] for c in curves], np.int32)),
         "curve_direction": ("curve", np.array([int(sp.orbit.direction[0]) for sp in points],
                                               np.int32)),
         "curve_start": ("curve", np.array([sp.value for sp in points], float)),
         "curve_line": ("curve", np.array([value_of(sp.orbit.osc, parameters[1])
                                           for sp in points], float)),
         "curve_ends": ("curve", np.array(["\n".join(sp.detail for sp in c.special
                                                     if sp.kind == Kind.END)
                                           for c in curves], dtype=str))},
        attrs=attrs)
