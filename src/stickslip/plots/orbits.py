"""Pictures of periodic orbits as objects (issue 12): a branch over the brute-force
bifurcation diagram, and bifurcation curves over a parameter-plane map.

draw_branch   x of every breakaway of a continued branch (``stickslip.continuation``)
              against its parameter: stable |m| < 1 solid, unstable dashed; each special
              point (fold m = +1, period doubling m = -1, grazing) marked and labelled with
              its kind and parameter value, over the diagram if one is given.
draw_curves   fold and period-doubling curves in a plane (two-parameter continuation, one
              file from ``stickslip continue --curve`` or from ``reproduce``) on an Axes,
              e.g. the one ``plot_map`` drew (``plot-map --curves``).
"""

from __future__ import annotations

import numpy as np

from .figures import STYLE, label, new_axes, plot_bifurcation

__all__ = ["draw_branch", "draw_curves", "curve_pieces", "check_same_oscillator",
           "SPECIAL_MARKS", "CURVE_STYLE", "PERIOD_STYLE"]

#: (marker, colour) of each kind of special point; a grazing kind not listed: a diamond
SPECIAL_MARKS = {"fold": ("o", "tab:red"), "period-doubling": ("s", "tab:purple"),
                 "end": ("x", "0.3")}
_GRAZING_MARK = ("D", "tab:orange")
#: colour of each kind of curve in a plane, and line style of each period (all drawn on a
#: white halo, so that they show on every colour of a map)
CURVE_STYLE = {"fold": "black", "period-doubling": "#C00000"}
PERIOD_STYLE = {1: ("-", 2.2), 2: ("-", 1.4), 3: ("--", 1.4)}

def _parameter(ds) -> str:
    """The branch's parameter variable: the file attribute, written as a variable name."""
    return ds.attrs["parameter"].replace("[", "_").replace("]", "")


def draw_branch(branch, diagram=None, title=None, ax=None, values=True):
    """x of every breakaway of the branch against the parameter: stable solid, unstable
    dashed, special points marked and labelled ("fold 2.42625", ...; ``values=False``: the
    kind only); over the brute-force diagram (a ``bifurcation`` Dataset) if given.
    Returns the Axes."""
    if diagram is not None:
        ax = plot_bifurcation(diagram, ax=ax, title=title)
    else:
        ax = new_axes(ax)
    par = _parameter(branch)
    mu, x, stable = branch[par].values, branch.x_all.values, branch.stable.values
    for lo, hi in runs(stable):
        sl = slice(lo, hi + 2)           # on to the next run's first point: no gap
        ax.plot(mu[sl], x[sl], "-" if stable[lo] else "--", color="k", lw=0.9)
    for sp in getattr(branch, "special", ()):
        if sp.orbit is None:
            continue
        marker, colour = SPECIAL_MARKS.get(sp.kind, _GRAZING_MARK)
        ax.plot([sp.value] * sp.orbit.period, sp.orbit.x, marker, color=colour, ms=6,
                mfc="none", mew=1.5)
        if sp.kind != "end":             # an end at a grazing carries the grazing's label
            text = f"{sp.kind} {sp.value:.6g}" if values else sp.kind
            ax.annotate(text, (sp.value, sp.orbit.x[0]), textcoords="offset points",
                        xytext=(4, 4), fontsize=STYLE["font"] - 1, color=colour)
    handles = [ax.plot([], [], "-", color="k", lw=0.9, label="stable orbit")[0],
               ax.plot([], [], "--", color="k", lw=0.9, label="unstable orbit")[0]]
    old = ax.get_legend()
    if old is not None:                  # keep the diagram's legend beside the branch's
        ax.add_artist(old)
    ax.legend(handles=handles, fontsize=STYLE["font"] - 1, loc="lower left")
    ax.set_xlabel(label(par))
    ax.set_ylabel("$x$")
    if title and diagram is None:
        ax.set_title(title, fontsize=STYLE["font"] + 1, wrap=True)
    return ax


def runs(flags) -> list[tuple[int, int]]:
    """(first, last) index of each run of equal values."""
    edges = np.flatnonzero(flags[1:] != flags[:-1])
    return list(zip(np.r_[0, edges + 1], np.r_[edges, len(flags) - 1]))


def curve_pieces(curves, xname: str, yname: str) -> list:
    """[(kind, period, x, y)] of each curve in a curves Dataset, x and y its values of the
    parameters xname, yname.  A file of one curve (``continuation(point, (p1, p2), ...)``)
    has the attributes ``curve`` (kind) and ``period``; a file of several (``reproduce``)
    numbers each point's curve in ``curve_index`` and lists ``curve_kind`` and
    ``curve_period`` along ``curve``.  ValueError when the file lacks either parameter."""
    missing = [n for n in (xname, yname) if n not in curves.variables]
    if missing:
        raise ValueError(f"--curves: the file has no {' or '.join(missing)} (it has "
                         f"{', '.join(sorted(map(str, curves.data_vars)))}): its curves "
                         f"must lie in the map's ({xname}, {yname}) plane")
    x, y = curves[xname].values, curves[yname].values
    if "curve_index" not in curves:
        return [(str(curves.attrs.get("curve", "curve")), int(curves.attrs.get("period", 0)),
                 x, y)]
    idx = curves["curve_index"].values
    return [(str(curves["curve_kind"].values[k]), int(curves["curve_period"].values[k]),
             x[idx == k], y[idx == k]) for k in range(curves.sizes["curve"])]


FIXED = ("M", "N", "eta", "u0", "lam", "xfk", "xfs", "xv")


def check_same_oscillator(map_attrs, curves, plane) -> None:
    """ValueError naming the first fixed parameter (not one of the plane's) that the map
    and the curves file both record with different values: curves of another oscillator
    would be drawn over the map."""
    for k in FIXED:
        if k in plane or k not in map_attrs or k not in curves.attrs:
            continue
        a, b = float(np.asarray(map_attrs[k])), float(np.asarray(curves.attrs[k]))
        if not np.isclose(a, b, rtol=1e-12, atol=0.0):
            raise ValueError(f"--curves: the curves are for {k} = {b:g}, the map for "
                             f"{k} = {a:g}: compute them at the map's fixed parameters")


def draw_curves(curves, ax, xname: str, yname: str, legend: bool = True):
    """Draw every curve of a curves Dataset (:func:`curve_pieces`) on ax: folds black,
    period doublings red, period 1 thick, 2 solid, 3 dashed, each on a white halo; the
    axes' limits are kept (a curve may leave the map).  legend: one entry per kind and
    period, in a figure legend below the panels (the map keeps its own legend; call with
    legend=True for one panel of a figure only).  Returns ax."""
    from matplotlib import patheffects

    xlim, ylim = ax.get_xlim(), ax.get_ylim()
    lines = {}
    for kind, period, x, y in curve_pieces(curves, xname, yname):
        style, lw = PERIOD_STYLE.get(period, (":", 1.4))
        name = f"{kind}, period {period}" if period else kind
        lines[name] = ax.plot(x, y, style, color=CURVE_STYLE.get(kind, "tab:orange"), lw=lw,
                              path_effects=[patheffects.Stroke(linewidth=lw + 2,
                                                               foreground="white"),
                                            patheffects.Normal()])[0]
    ax.set_xlim(xlim)
    ax.set_ylim(ylim)
    if legend and lines:
        names = sorted(lines)                     # by kind, then period
        ax.figure.legend([lines[n] for n in names], names, fontsize="small",
                         loc="outside lower center", ncols=min(len(names), 3),
                         frameon=False)
    return ax
