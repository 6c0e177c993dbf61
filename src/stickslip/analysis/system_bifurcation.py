"""Bifurcation diagrams of an n-DOF System (issue 22): the states on a Poincare section
against one parameter, given by path (``system_parameters``: "forcing[0].frequency",
"contacts[1].belt", "stiffness[0,1]", ...).

For each value the section map is iterated ``transient`` times, then m = max(n, n_lyap)
times, of which the last n states are kept:
    section="strobe"     the state (q, v) every forcing period T from t0 (every frequency
                         an integer multiple of the first);
    section="breakaway"  the state at each breakaway of ``contact`` (with its time and the
                         slip direction after it), forced or not.
The Lyapunov spectrum (per unit time) comes from the same run (QR of the exact tangent
flow over the m iterates, ``spectrum.spectrum_along``); the period is the smallest p with
|x_{i+p} - x_i| <= PERIOD_TOL (1 + |x|) over the kept window; the motion label is
``classify.classify_motion`` on that period and the largest exponent per iterate.
``bifurcation`` hands a System here; the follow modes are the Oscillator's (the carried
state: the last (q, v), at t0 on the strobe section, at its breakaway's time on the
breakaway section).
"""

from __future__ import annotations

import math

import numpy as np

from .._version import __version__
from ..core.simulate_system import _start, simulate_system
from ..core.system import System
from .classify import EXPONENT_TOL, PERIOD_TOL, classify_motion
from .orbits.system_orbit import check_forcing
from .paths import dimension
from .spectrum import _period, spectrum_along
from .system_map import breakaway_run, slip_direction
from .system_parameters import describe_system, system_value, systems_along

__all__ = ["system_bifurcation", "state_period", "point", "summary"]

MAX_PERIOD = 64        # longest period looked for (as the Oscillator's diagrams)


def state_period(states: np.ndarray, tol: float = PERIOD_TOL,
                 max_period: int = MAX_PERIOD) -> int:
    """The smallest p <= max_period (and <= (len - 1) // 2) such that every kept state
    returns to itself after p iterates within tol (1 + max |x|), max norm; 0: none."""
    states = np.asarray(states, float)
    scale = tol * (1.0 + np.abs(states).max()) if states.size else tol
    for p in range(1, min(max_period, (len(states) - 1) // 2) + 1):
        if np.abs(states[p:] - states[:-p]).max() <= scale:
            return p
    return 0


def system_bifurcation(system: System, parameter, values, n: int, transient: int,
                       sweeps: tuple, n_lyap: int, q0=None, v0=None, t0: float = 0.0,
                       section: str = "strobe", contact: int = 0):
    """The diagram of ``system`` along ``parameter`` (see the module's doc); n, transient,
    sweeps (the follow modes, parsed) and n_lyap (0: no spectrum) as ``bifurcation``
    checks them.  Returns an xarray Dataset with dims (parameter, iterate, dof) [and
    ``sweep`` for follow="both"]."""
    dim = dimension(parameter)
    systems = systems_along(system, parameter, values)
    if section == "strobe":
        for s in systems:
            check_forcing(s)
    _start(system, q0, v0)                        # the start checked before any run
    m = max(n, n_lyap)
    runs = []
    for order in sweeps or ("independent",):
        idx = range(len(systems))[::-1] if order == "backward" else range(len(systems))
        start, got = (q0, v0, t0), [None] * len(systems)
        for i in idx:
            got[i] = _one(systems[i], start, transient, m, n, n_lyap, section, contact)
            if order != "independent":
                start = got[i]["carry"]
        runs.append(got)
    coord = np.array([system_value(s, parameter) for s in systems])
    return _dataset(system, parameter, dim, coord, runs, sweeps, n, transient, n_lyap,
                    section, contact, (q0, v0, t0))


def _one(system, start, transient, m, n, n_lyap, section, contact) -> dict:
    """One value: the kept states, times, directions, spectrum, stop reason, carry."""
    points = _strobe_points if section == "strobe" else _breakaway_points
    tr, times, q, v, dirs, t_from, carry_t, found = points(system, start, transient, m,
                                                           contact)
    reason = tr.stop_reason or ("" if len(times) == m else
                                f"{len(times)} of {m} iterates: " + (
                                    f"contact {contact} broke away {found} time(s) in "
                                    f"{tr.final[0] - start[2]:g} time units"
                                    if section == "breakaway" else "the run ended"))
    lyap = _spectrum(tr, t_from, times[-n_lyap:], 2 * system.n) if n_lyap else None
    return dict(t=times[-n:], q=q[-n:], v=v[-n:], direction=dirs[-n:], lyap=lyap,
                reason=reason, count=len(times),
                span=times[-1] - t_from if len(times) else math.nan,
                carry=(q[-1], v[-1], carry_t) if len(times) else start)


def _strobe_points(system, start, transient, m, contact):
    """The states every period T after transient periods (the dense exact solution)."""
    q0, v0, t0 = start
    T = _period(system)
    t_keep = t0 + transient * T
    tr = simulate_system(system, t_keep + m * T, q0, v0, t0, transient=transient * T)
    times = t_keep + T * np.arange(1, m + 1)
    times = times[times <= tr.final[0]]
    st = tr(times) if times.size else np.empty((2, system.n, 0))
    return (tr, times, st[0].T, st[1].T, np.zeros(len(times), np.int8), t_keep, t0,
            len(times))


def _breakaway_points(system, start, transient, m, contact):
    """The states at the breakaways of ``contact`` after ``transient`` of them."""
    q0, v0, t0 = start
    # a contact that sticks no more ends the search after about 1000 periods
    tr, idx, _ = breakaway_run(system, q0, v0, t0, contact, transient + m,
                               _period(system) * (1000.0 + 10.0 * (transient + m)))
    idx = idx[:transient + m]
    times = tr.events.time[idx]
    dirs = np.array([slip_direction(tr, t, contact) for t in times], dtype=np.int8)
    t_from = times[transient] if len(times) > transient else math.nan
    carry_t = float(times[-1]) if len(times) else t0
    k = slice(transient, None)          # the exponent's window starts at the first kept
    return (tr, times[k], tr.events.q[idx][k], tr.events.v[idx][k], dirs[k], t_from,
            carry_t, len(idx))


def _spectrum(tr, t_from, cuts, dim):
    """(exponents sorted largest first, their errors) over [t_from, cuts[-1]]."""
    cuts = np.asarray(cuts, float)
    cuts = cuts[cuts > t_from]
    if not cuts.size:
        return None
    exps, err, _ = spectrum_along(tr, t_from, cuts)
    order = np.argsort(-exps, kind="stable")
    return exps[order], err[order]


def point(system, start, transient, n, n_lyap, section="strobe", contact=0) -> tuple:
    """One parameter point's summary (``summary``) of the run from start = (q0, v0, t0):
    what a sweep stores per point, the numbers of one value of a diagram."""
    r = _one(system, start, transient, max(n, n_lyap), n, n_lyap, section, contact)
    return summary(r, n, n_lyap, system.n) + (r["reason"],)


def summary(r, n, n_lyap, nd) -> tuple:
    """(spectrum, errors, period, motion) of one run's kept points (``_one``): the
    spectrum per unit time (nan where not computed), the kept states' period
    (``state_period``), the label of ``classify_motion`` on the largest exponent per
    iterate."""
    spec, err = r["lyap"] if r["lyap"] is not None else (np.full(2 * nd, math.nan),) * 2
    kept = np.concatenate([np.asarray(r["q"]).reshape(-1, nd),
                           np.asarray(r["v"]).reshape(-1, nd)], axis=1)
    period = state_period(kept[np.all(np.isfinite(kept), axis=1)])
    per_iterate = r["span"] / max(r["count"] - 1, 1)              # time per map iterate
    motion = classify_motion([period], [spec[0] * per_iterate], [err[0] * per_iterate],
                             [r["reason"] or None], tail=min(n_lyap or n, r["count"]))[0]
    return spec, err, period, str(motion)


def _stack(runs, key, n, shape, fill, dtype=float):
    """(sweeps, values, n) + shape array of one field, the missing iterates ``fill``."""
    out = np.full((len(runs), len(runs[0]), n) + shape, fill, dtype=dtype)
    for s, got in enumerate(runs):
        for i, r in enumerate(got):
            a = np.asarray(r[key])
            out[s, i, n - len(a):] = a
    return out


def _dataset(system, parameter, dim, coord, runs, sweeps, n, transient, n_lyap, section,
             contact, start):
    import xarray as xr      # here: `import stickslip` stays light
    nd = system.n
    q = _stack(runs, "q", n, (nd,), math.nan)
    v = _stack(runs, "v", n, (nd,), math.nan)
    t = _stack(runs, "t", n, (), math.nan)
    direction = _stack(runs, "direction", n, (), 0, np.int8)
    spec = np.full((len(runs), len(coord), 2 * nd), math.nan)
    err = np.full_like(spec, math.nan)
    period = np.zeros((len(runs), len(coord)), np.int64)
    motion = np.full(period.shape, "", dtype="<U15")
    reason = np.full(period.shape, "", dtype=object)
    for s, got in enumerate(runs):
        for i, r in enumerate(got):
            spec[s, i], err[s, i], period[s, i], motion[s, i] = summary(r, n, n_lyap, nd)
            reason[s, i] = r["reason"]
    both = len(sweeps) > 1
    lead = ("sweep", dim) if both else (dim,)
    pick = (lambda a: a) if both else (lambda a: a[0])
    it = lead + ("iterate",)
    data = {
        "q": (it + ("dof",), pick(q), {"long_name": "positions on the section"}),
        "v": (it + ("dof",), pick(v), {"long_name": "velocities on the section"}),
        "t": (it, pick(t), {"long_name": "time of the section point"}),
        "lyapunov": (lead, pick(spec[..., 0]), {"long_name": "largest Lyapunov exponent "
                                                "per unit time"}),
        "lyapunov_error": (lead, pick(err[..., 0]), {"long_name": "its convergence error"}),
        "spectrum": (lead + ("exponent",), pick(spec), {"long_name": "the 2n Lyapunov "
                     "exponents per unit time, largest first (-inf: lost in a stick)"}),
        "period": (lead, pick(period), {"long_name": "period of the section map (0: none "
                                                     "found)"}),
        "motion": (lead, pick(motion).astype(str), {"long_name": "kind of motion"}),
        "stop_reason": (lead, pick(reason).astype(str),
                        {"long_name": "why fewer than n iterates were found"}),
    }
    if section == "breakaway":
        data["direction"] = (it, pick(direction), {"long_name": "slip direction after "
                                                   "the breakaway"})
    coords = {dim: coord, "iterate": np.arange(n), "dof": np.arange(nd),
              "exponent": np.arange(2 * nd)}
    if both:
        coords["sweep"] = list(sweeps)
    q0, v0, t0 = start
    attrs = {"title": f"stickslip bifurcation diagram of a System: the {section} section "
                      f"against {parameter}", "parameter": parameter, "section": section,
             "n": n, "transient": transient, "lyapunov_iterates": n_lyap,
             "follow": ",".join(sweeps) or "independent", "t0": float(t0),
             "q0": "zero" if q0 is None else np.asarray(q0, float),
             "v0": "stuck on the belts" if v0 is None else np.asarray(v0, float),
             "period_tol": PERIOD_TOL, "exponent_tol": EXPONENT_TOL,
             "system": describe_system(system), "stickslip_version": __version__}
    if section == "breakaway":
        attrs["contact"] = contact
    ds = xr.Dataset({k: (d, a, at) for k, (d, a, at) in data.items()}, coords=coords,
                    attrs=attrs)
    ds[dim].attrs["long_name"] = parameter
    return ds
