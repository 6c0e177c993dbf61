"""Bifurcation diagrams of the stick-to-slip map (paper Figs. 3, 5, 6, 7, 9).

For each value p of one parameter the map H (eq. 20) is iterated ``transient`` times, then
``n`` breakaways are kept: their positions x_n (eq. 19, the y-axis of Figs. 3 and 7) and
phases phi_n (eq. 16).  Per value the Lyapunov exponent (eq. 21, H' analytic), the period and
the kind of motion are computed (:mod:`stickslip.analysis.classify`).

Two ways to sweep:
    follow=False    every value starts from the same state (x0, v0, t0), all values run in
                    parallel on all cores: the diagram of the attractor reached from that start.
    follow=True     values in the given order, each starting from the final state of the
                    previous one (a slow experimental sweep): shows hysteresis and jumps.
                    "backward" sweeps the values in reverse order; "both" does both (a
                    ``sweep`` dimension "forward"/"backward"): where they differ, two
                    attractors coexist.

The carried state keeps the mass's (x, x') and the forcing phase phi = omega tau; when the
frequency changes, tau is rescaled so that phi is continuous.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass

import numpy as np

from ..core._engine import OMEGA, PER_HI, XV
from .._version import __version__
from ..core import _runner as R
from ..core.backend import check_backend
from ..core.bars import progress_bar
from ..core.maps import map_batch, pack_rows, start_states
from ..core.model import Oscillator
from .classify import EXPONENT_TOL, PERIOD_TOL, classify_motion, detect_period
from ..core.model import _real
from ..core.system import System
from .orbits.find import _differs, check_section
from .parameters import oscillators_along, values_of
from .system_bifurcation import system_bifurcation

__all__ = ["bifurcation"]

NOT_COMPUTED = "not computed"
_CHUNK = 64          # values per parallel batch (progress and Ctrl-C granularity)


def bifurcation(osc: Oscillator, parameter: str, values, n: int = 200, transient: int = 500,
                follow=False, lyapunov=True, x0=0.0, v0=None, t0=0.0,
                progress: bool | None = None, backend: str = "cpu", *, q0=None,
                section: str = "strobe", contact: int = 0):
    """Bifurcation diagram of the breakaway position x against one parameter.

    For a :class:`~stickslip.System` (``osc`` is one): the states on a Poincare section,
    ``section="strobe"`` (every forcing period from t0) or ``"breakaway"`` (at each
    breakaway of ``contact``), against a parameter given by path ("forcing[0].frequency",
    "contacts[1].belt", ...), from the start (q0, v0) at t0; n, transient, follow and
    lyapunov count section points (:mod:`.system_bifurcation`: dims (parameter, iterate,
    dof), variables q, v, t, lyapunov (per unit time), spectrum, period, motion).  x0,
    progress and backend are the Oscillator's.

    Parameters
    ----------
    osc : Oscillator
        The fixed parameters; ``parameter`` is replaced by each of ``values``.
    parameter : str
        An Oscillator field: "eta", "u0", "lam", "xfk", "xfs", "xv" (also "M", "N" with
        integer values), or a harmonic of a general forcing, "amplitudes[k]" / "phases[k]".
    values : 1-D sequence of parameter values (each validated as the Oscillator would).
    n : int >= 1
        Breakaways kept per value (the ``iterate`` dimension).
    transient : int >= 0
        Breakaways discarded first (per value, also when following).
    follow : False, True (= "forward"), "forward", "backward" or "both"
        See the module docstring.
    lyapunov : bool or int
        True: the exponent over the n kept iterates; an int L >= n: over L iterates (the last
        n are kept); False: no exponent (motion then rests on the period alone).
    x0, v0, t0 : start state (default: stuck on the belt at x = 0, tau = 0).
    progress : show a progress bar (default: when stderr is a terminal and the sweep is long).
    backend : "cpu" (all cores) or "cuda" (one GPU thread per value; ``core.backend``: an
        error, never a silent fallback, where no GPU is present).

    Returns
    -------
    xarray.Dataset with dims (parameter, iterate) [and ``sweep`` if follow="both"]:
        x, phi, direction   breakaway position (eq. 19), phase (eq. 16), slip direction +-1
        lyapunov            exponent A per iterate (eq. 21), nan where not computed
        lyapunov_error      half the spread of the running mean over the last iterates
        period              smallest p with |phi_{i+p} - phi_i| <= period_tol over the kept
                            window (0: none found)
        forcing_periods     length of a periodic orbit in forcing periods T = 2 pi N / eta
        motion              classify.classify_motion label, "not computed" after Ctrl-C
        stop_reason         "" or why fewer than n breakaways were found
    Attributes hold every fixed parameter and the settings; ``interrupted`` is 1 when
    Ctrl-C stopped the sweep (the values finished so far are kept).
    """
    if isinstance(osc, System):
        return _system_diagram(osc, parameter, values, n, transient, follow, lyapunov,
                               x0, v0, t0, progress, backend, q0, section, contact)
    _only_oscillator(q0=q0, section=section, contact=contact)
    osc = R.check_oscillator(osc)
    n = R.check_count("n", n)
    transient = R.check_count("transient", transient, lo=0)
    n_lyap = _lyapunov_count(lyapunov, n)
    sweeps = _sweeps(follow)
    _check_size(np.size(values) * max(len(sweeps), 1), n, max(n, n_lyap) + transient)
    dim, oscs = oscillators_along(osc, parameter, values)
    plan = _Plan(n, n_lyap, transient, max(R.s_cap(o) for o in oscs), check_backend(backend))
    rows = pack_rows(oscs)
    states = start_states(oscs, x0, v0, t0)
    res = _Results(len(sweeps) or 1, len(oscs), n)
    bar = _progress_bar(progress, len(oscs) * max(len(sweeps), 1), max(n, n_lyap) + transient)
    try:
        if sweeps:
            _run_followed(rows, states, sweeps, plan, res, bar)
        else:
            _run_independent(rows, states, plan, res, bar)
    except KeyboardInterrupt:
        res.interrupted = True
        warnings.warn("bifurcation sweep interrupted: returning the values finished so far",
                      RuntimeWarning, stacklevel=2)
    finally:
        bar.close()
    return _dataset(osc, parameter, dim, values_of(oscs, parameter), res, sweeps, n,
                    transient, n_lyap, follow, (x0, v0, t0), rows[:, PER_HI])


def _system_diagram(system, parameter, values, n, transient, follow, lyapunov, x0, v0, t0,
                    progress, backend, q0, section, contact):
    """bifurcation for a System: the arguments checked, then :mod:`.system_bifurcation`."""
    for name, value, default in (("x0", x0, 0.0), ("progress", progress, None),
                                 ("backend", backend, "cpu")):
        if _differs(value, default):
            raise ValueError(f"{name} is for an Oscillator; a System's diagram starts from "
                             f"q0, v0, t0 and runs on the CPU")
    n = R.check_count("n", n)
    transient = R.check_count("transient", transient, lo=0)
    n_lyap = _lyapunov_count(lyapunov, n)
    sweeps = _sweeps(follow)
    section = check_section(section)
    contact = R.check_count("contact", contact, lo=0, hi=len(system.contacts) - 1)
    t0 = _real("t0", t0)
    return system_bifurcation(system, parameter, values, n, transient, sweeps, n_lyap,
                              q0, v0, t0, section, contact)


def _only_oscillator(**given):
    """ValueError naming a System-only argument given with an Oscillator."""
    defaults = dict(q0=None, section="strobe", contact=0)
    for name, value in given.items():
        if _differs(value, defaults[name]):
            raise ValueError(f"{name} is for a System; an Oscillator's diagram is on its "
                             f"breakaways, from x0, v0, t0")


# held per kept point: x, t, phi (float64) and the direction (int8)
_POINT_BYTES = 3 * 8 + 1


def _check_size(runs: int, kept: int, per_run: int) -> None:
    """Refused before the oscillators are even built: `runs` values (times the sweeps),
    each iterated `per_run` times and keeping `kept` points (core._runner.check_size)."""
    R.check_size("values (with n and transient)", runs * kept * _POINT_BYTES,
                 float(runs) * per_run)


def _sweeps(follow) -> tuple[str, ...]:
    if isinstance(follow, (bool, np.bool_)):
        return ("forward",) if follow else ()
    if isinstance(follow, str) and follow in ("forward", "backward", "both"):
        return ("forward", "backward") if follow == "both" else (follow,)
    raise ValueError(f"follow must be False, True, 'forward', 'backward' or 'both'; "
                     f"got {follow!r}")


def _lyapunov_count(lyapunov, n: int) -> int:
    """Iterates used for the exponent (0: none)."""
    if isinstance(lyapunov, (bool, np.bool_)):
        return n if lyapunov else 0
    return R.check_count("lyapunov (number of iterates)", lyapunov, lo=n)


# -- the runs --------------------------------------------------------------------------
@dataclass(frozen=True)
class _Plan:
    """Per value: `transient` discarded breakaways, then max(n, n_lyap) iterates of which
    the last n are kept; s_cap as _runner.s_cap for the longest forcing period."""
    n: int
    n_lyap: int
    transient: int
    s_cap: float
    backend: str = "cpu"

    def run(self, rows, states):
        return map_batch(rows, max(self.n, self.n_lyap), self.transient, states, keep=self.n,
                         s_cap=self.s_cap, backend=self.backend)


class _Results:
    """Output arrays (sweeps, values, n), filled as values finish."""

    def __init__(self, s, m, n):
        self.x = np.full((s, m, n), np.nan)
        self.t = np.full((s, m, n), np.nan)
        self.phi = np.full((s, m, n), np.nan)
        self.direction = np.zeros((s, m, n), np.int8)
        self.exponent = np.full((s, m), np.nan)
        self.error = np.full((s, m), np.nan)
        self.count = np.zeros((s, m), np.int64)
        self.reason = np.full((s, m), NOT_COMPUTED, dtype=object)
        self.done = np.zeros((s, m), bool)
        self.interrupted = False

    def store(self, s, idx, orbits, n_lyap):
        """Store batch ``orbits`` (rows in the order of idx) for sweep s."""
        self.x[s, idx] = orbits.x
        self.t[s, idx] = orbits.t
        self.phi[s, idx] = orbits.phi
        self.direction[s, idx] = np.nan_to_num(orbits.direction).astype(np.int8)
        self.count[s, idx] = orbits.count
        self.reason[s, idx] = [r or "" for r in orbits.reasons()]
        if n_lyap:
            A, err = orbits.exponents_with_error(n_lyap)
            self.exponent[s, idx] = A
            self.error[s, idx] = err
        self.done[s, idx] = True


def _run_independent(rows, states, plan, res, bar):
    m = len(rows)
    for lo in range(0, m, _CHUNK):
        idx = np.arange(lo, min(lo + _CHUNK, m))
        res.store(0, idx, plan.run(rows[idx], states[idx]), plan.n_lyap)
        bar.update(len(idx))


def _run_followed(rows, states, sweeps, plan, res, bar):
    """Sweeps side by side (one row each, in parallel), value after value."""
    m = len(rows)
    orders = [np.arange(m) if s == "forward" else np.arange(m)[::-1] for s in sweeps]
    idx = np.array([o[0] for o in orders])
    cur = states[idx].copy()
    for step in range(m):
        if step:
            prev, idx = idx, np.array([o[step] for o in orders])
            _carry(cur, rows[prev], rows[idx])
        orbits = plan.run(rows[idx], cur)
        for s in range(len(sweeps)):
            res.store(s, idx[s:s + 1], _select(orbits, s), plan.n_lyap)
        cur = orbits.final_states.copy()
        bar.update(len(sweeps))


def _select(orbits, s):
    """Row s of a BatchOrbits as a one-row BatchOrbits."""
    return dataclasses.replace(orbits, **{f.name: getattr(orbits, f.name)[s:s + 1]
                                          for f in dataclasses.fields(orbits)})


def _carry(states, old_rows, new_rows):
    """Make final states of old parameters start states for new ones, in place.

    tau = k T + r is rescaled so that the phase phi = omega r is kept; a mass moving at belt
    speed is put "on the belt" (mode 0) so that the engine decides, for the new parameters,
    whether it sticks or is released.
    """
    r = states[:, 1] * old_rows[:, OMEGA] / new_rows[:, OMEGA]
    over = r >= new_rows[:, PER_HI]
    r[over] -= new_rows[over, PER_HI]
    states[over, 0] += 1.0
    states[:, 1] = np.maximum(r, 0.0)
    on_belt = states[:, 3] == new_rows[:, XV]
    states[on_belt, 4] = 0.0
    states[~on_belt, 4] = np.sign(states[~on_belt, 3] - new_rows[~on_belt, XV])
    return states


def _progress_bar(progress, total, per_value):
    return progress_bar(progress, total, "value", "bifurcation", work=total * per_value)


# -- the result ------------------------------------------------------------------------
def _forcing_periods(res, period, T):
    """Length of the periodic orbit in forcing periods T: (t_last - t_{last-p}) / T."""
    s, m, n = res.t.shape
    p = np.where(period > 0, period, 0)
    last = res.t[:, :, -1]
    back = np.take_along_axis(res.t, (n - 1 - p)[:, :, None], axis=2)[:, :, 0]
    with np.errstate(invalid="ignore"):
        q = np.rint((last - back) / T[None, :])
    return np.where((period > 0) & np.isfinite(q), q, 0).astype(np.int64)


def _dataset(osc, parameter, dim, values, res, sweeps, n, transient, n_lyap, follow, start,
             T):
    period = detect_period(res.phi.reshape(-1, n)).reshape(res.done.shape)
    stop = [None if r == "" else r for r in res.reason.ravel()]
    motion = classify_motion(period.ravel(), res.exponent.ravel(), res.error.ravel(), stop)
    motion = np.where(res.done.ravel(), motion, NOT_COMPUTED).reshape(res.done.shape)
    period = np.where(res.done, period, 0)
    import xarray as xr      # here: `import stickslip` stays light
    both = len(sweeps) > 1
    lead = ("sweep", dim) if both else (dim,)
    pick = (lambda a: a) if both else (lambda a: a[0])
    data = {
        "x": (lead + ("iterate",), pick(res.x), {"long_name": "stick-to-slip displacement x_n"
                                                  " (eq. 19)"}),
        "phi": (lead + ("iterate",), pick(res.phi), {"long_name": "phase omega tau_n mod 2 pi"
                                                      " (eq. 16)", "units": "rad"}),
        "direction": (lead + ("iterate",), pick(res.direction),
                      {"long_name": "slip direction after breakaway: +1 x'>x_v, -1 x'<x_v"}),
        "lyapunov": (lead, pick(res.exponent), {"long_name": "Lyapunov exponent of H per "
                                                "iterate (eq. 21)"}),
        "lyapunov_error": (lead, pick(res.error), {"long_name": "convergence error of the "
                                                   "exponent"}),
        "period": (lead, pick(period), {"long_name": "period of the map (0: none found)"}),
        "forcing_periods": (lead, pick(_forcing_periods(res, period, T)),
                            {"long_name": "length of the periodic orbit in forcing periods "
                                          "T = 2 pi N / eta (0: not periodic)"}),
        "motion": (lead, pick(motion).astype(str), {"long_name": "kind of motion"}),
        "stop_reason": (lead, pick(res.reason).astype(str),
                        {"long_name": "why fewer than n breakaways were found"}),
    }
    coords = {dim: values, "iterate": np.arange(n)}
    if both:
        coords["sweep"] = list(sweeps)
    attrs = _attributes(osc, parameter, n, transient, n_lyap, follow, start)
    attrs["interrupted"] = int(res.interrupted)
    ds = xr.Dataset({k: (d, v, a) for k, (d, v, a) in data.items()}, coords=coords,
                    attrs=attrs)
    ds[dim].attrs["long_name"] = parameter
    return ds


def _attributes(osc, parameter, n, transient, n_lyap, follow, start):
    """Every fixed parameter and setting, as NetCDF-safe attributes."""
    attrs = {"title": f"stickslip bifurcation diagram: x against {parameter}",
             "parameter": parameter}
    for k, v in osc.params().items():
        if k != parameter and not (k == "u0" and osc.is_general):
            attrs[k] = np.asarray(v, dtype=float) if isinstance(v, tuple) else v
    x0, v0, t0 = start
    attrs.update(n=n, transient=transient, lyapunov_iterates=n_lyap,
                 follow=str(follow if follow is not True else "forward"),
                 x0=float(x0), v0="belt speed (stuck)" if v0 is None else float(v0),
                 t0=float(t0), period_tol=PERIOD_TOL, exponent_tol=EXPONENT_TOL,
                 reference="G. Cheng, J.W. Zu, Dynamics of a dry friction oscillator under "
                           "two-frequency excitations")
    attrs["stickslip_version"] = __version__
    return attrs
