"""Self-describing data files, after the CF conventions: every variable's ``long_name`` and
``units`` ("1" for the paper's dimensionless quantities, "rad" for phases), integer codes
explained by ``flag_values`` / ``flag_meanings``, and each dataset's ``title``, ``source``
(the stickslip version) and ``references`` (the paper).

One table for every file the package writes (simulate, map, lyapunov, poincare,
bifurcation, reproduce's figure data, the sweep store), so that a name means one thing.
Time tau = omega_0 t and position x are the paper's scaled, dimensionless variables (eq. 6).
"""

from __future__ import annotations

from .._version import __version__

__all__ = ["describe", "start_attrs", "variable_attrs", "REFERENCES", "STUCK", "MODE_FLAGS"]

REFERENCES = ("G. Cheng & J.W. Zu, Dynamics of a dry friction oscillator under "
              "two-frequency excitations")
CONVENTIONS = "CF-1.10"
#: v0 = None (a start stuck on the belt, v0 = x_v), in every file (attributes cannot be None)
STUCK = "belt speed (stuck)"

#: motion codes of the engine: 0 stick, +-1 slip with x' > x_v / x' < x_v
MODE_FLAGS = {"flag_values": [-1, 0, 1],
              "flag_meanings": "slip_slower_than_belt stick slip_faster_than_belt"}
_DIRECTION_FLAGS = {"flag_values": [-1, 1],
                    "flag_meanings": "slip_slower_than_belt slip_faster_than_belt"}
_PERIOD_NOTE = ("0: no period up to the longest looked for (not periodic, or a longer "
                "period); -1: not computed (sweep stores only)")

_TIME = "time tau = omega_0 t (dimensionless, eq. 6)"
_TABLE = {
    # the motion in time
    "tau": (_TIME, "1"),
    "t": (_TIME, "1"),
    "x": ("position x (dimensionless, eq. 6)", "1"),
    "v": ("velocity x' = dx/dtau", "1"),
    "event_time": ("time tau of the switching event", "1"),
    "event_x": ("position x at the switching event", "1"),
    "event_kind": ("kind of switching event: slip-stick, stick-slip or reversal", "1"),
    "event_mode": ("motion after the switching event", "1", MODE_FLAGS),
    "mode": ("motion at the section point", "1", MODE_FLAGS),
    # the map H and its exponent
    "phi": ("phase omega tau_n mod 2 pi of the breakaway (eq. 16)", "rad"),
    "direction": ("slip direction after the breakaway", "1", _DIRECTION_FLAGS),
    "derivative": ("H'(phi_n) = d phi_(n+1) / d phi_n, analytic", "1"),
    "running": ("running mean (1/m) sum ln|H'(phi_p)| (eq. 21)", "1"),
    "lyapunov": ("Lyapunov exponent of H per iterate (eq. 21)", "1"),
    "lyapunov_error": ("convergence error of the Lyapunov exponent", "1"),
    "period": ("period of the map H in iterates", "1", {"comment": _PERIOD_NOTE}),
    "forcing_periods": ("length of the periodic orbit in forcing periods T = 2 pi N / eta "
                        "(0: not periodic)", "1"),
    "motion": ("kind of motion: periodic, chaotic, quasi-periodic, permanent slip, "
               "permanent stick or unresolved ('' or 'not computed': not computed)", "1"),
    "stop_reason": ("why fewer breakaways than asked were found ('': none)", "1"),
    "last_x": ("position x of the last breakaway (eq. 19)", "1"),
    "iterate": ("breakaway number after the transient", "1"),
    "sweep": ("direction of the followed sweep", "1"),
    # reproduce's figure data (Figs. 4 and 8)
    "section_x": ("position x on the Poincare section (eq. 18)", "1"),
    "section_v": ("velocity x' on the Poincare section (eq. 18)", "1"),
    "section_mode": ("motion at the section point", "1", MODE_FLAGS),
    "running_exponent": ("running mean (1/m) sum ln|H'(phi_p)| (eq. 21)", "1"),
    # periodic orbits, branches and curves (issue 12: stickslip continue, reproduce)
    "s": ("pseudo-arclength in (phi, parameter) from the start of the branch", "1"),
    "multiplier": ("multiplier m = prod H'(phi_i) of the periodic orbit (stable: |m| < 1)",
                   "1"),
    "stable": ("the orbit is stable, |m| < 1 (1 true, 0 false)", "1"),
    "signature": ("segments of the orbit over one cycle (slip+, slip-, stick, reversal)",
                  "1"),
    "residual": ("|R| = |wrap(H^p(phi) - phi)| at the solved orbit", "rad"),
    "phi_all": ("phase of each breakaway of the orbit (eq. 16)", "rad"),
    "x_all": ("position x of each breakaway of the orbit (eq. 19)", "1"),
    "direction_all": ("slip direction after each breakaway of the orbit", "1",
                      _DIRECTION_FLAGS),
    "special_kind": ("kind of special point: fold, period-doubling, a grazing kind, end",
                     "1"),
    "special_value": ("parameter value of the special point", "1"),
    "special_error": ("bound on the error of special_value", "1"),
    "special_detail": ("what happens at the special point (an end: why the branch ends)",
                       "1"),
    "curve_index": ("the curve this point belongs to (index along curve)", "1"),
    "curve_kind": ("kind of the curve: fold (m = +1) or period-doubling (m = -1)", "1"),
    "curve_period": ("period p of the orbits along the curve", "1"),
    "curve_ends": ("why the curve ends, at each of its two ends", "1"),
    "curve_start": ("first parameter's value at the special point the curve was "
                    "continued from", "1"),
    "curve_line": ("second parameter's value there (the line it was found on)", "1"),
    "curve_direction": ("slip direction after the breakaway phi along the curve", "1",
                        _DIRECTION_FLAGS),
    "orbit_phi": ("phase of the orbit's first breakaway (eq. 16)", "rad"),
    "orbit_x": ("position x of the orbit's first breakaway (eq. 19)", "1"),
    "orbit_multiplier": ("multiplier m of the orbit", "1"),
    "orbit_stable": ("the orbit is stable, |m| < 1 (1 true, 0 false)", "1"),
    "doubling_eta": ("eta of the period doubling (m = -1)", "1"),
    "doubling_error": ("bound on the error of doubling_eta", "1"),
    "doubling_period": ("period p of the orbit that doubles (to 2p) there", "1"),
    "doubling_multiplier": ("multiplier of the orbit at the located doubling", "1"),
    "doubling_end": ("where the branch of that orbit ends other than at its bounds (a "
                     "grazing; '': at a bound)", "1"),
    "delta": ("ratio delta_k = (eta_k - eta_(k-1)) / (eta_(k+1) - eta_k) of successive "
              "doubling intervals", "1"),
    # the parameters, as grid axes
    "eta": ("frequency ratio eta = omega_1 / omega_0", "1"),
    "u0": ("excitation amplitude u0", "1"),
    "lam": ("viscous damping lambda = c/(m omega_0)", "1"),
    "xfk": ("kinetic friction x_fk", "1"),
    "xfs": ("static friction x_fs", "1"),
    "xv": ("belt speed x_v", "1"),
    "M": ("numerator M of nu = M / N", "1"),
    "N": ("denominator N of nu = M / N", "1"),
}


def variable_attrs(name: str) -> dict:
    """long_name, units (and flags, comment) of a variable by its name; a harmonic's
    amplitude / phase axis ("amplitudes_k", "phases_k") included; {} if unknown."""
    base, _, k = name.rpartition("_")
    if base in ("amplitudes", "phases") and k.isdigit():
        return {"long_name": f"{base[:-1]} of harmonic {k} of the forcing",
                "units": "1" if base == "amplitudes" else "rad"}
    if name not in _TABLE:
        return {}
    long_name, units, *more = _TABLE[name]
    return {"long_name": long_name, "units": units, **(more[0] if more else {})}


def describe(ds, title: str, **attrs):
    """ds with CF attributes: each variable's (kept where the variable has its own), and
    title, source, references, Conventions and ``attrs`` on the dataset.  In place;
    returns ds.  (tests/test_newcomer_files.py checks that every variable of every file
    gets a long_name and units: a new name goes into the table.)"""
    for name, var in ds.variables.items():
        for key, value in variable_attrs(str(name)).items():
            var.attrs.setdefault(key, value)
    ds.attrs.update(title=title, source=f"stickslip {__version__}", references=REFERENCES,
                    Conventions=CONVENTIONS, **attrs)
    return ds


def start_attrs(x0, v0, t0) -> dict:
    """The start of a run as attributes (v0 = None: STUCK)."""
    return {"x0": float(x0), "v0": STUCK if v0 is None else float(v0), "t0": float(t0)}
