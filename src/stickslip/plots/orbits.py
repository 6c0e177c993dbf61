"""Pictures of periodic orbits as objects (issue 12): a branch over the brute-force
bifurcation diagram, a period-doubling cascade, and bifurcation curves over a
parameter-plane map.

draw_branch   x of every breakaway of a continued branch (``stickslip.continuation``)
              against its parameter: stable |m| < 1 solid, unstable dashed; each special
              point (fold m = +1, period doubling m = -1, grazing) marked and labelled with
              its kind and parameter value, over the diagram if one is given.
draw_cascade  the branches of a period-doubling cascade (``fig6_cascade``) over a diagram,
              with an inset on the crowded doublings, beside the convergence of the gaps
              eta_(k+1) - eta_k against Feigenbaum's rate.
draw_curves   fold and period-doubling curves in a plane (two-parameter continuation, one
              file from ``stickslip continue --curve`` or from ``reproduce``) on an Axes,
              e.g. the one ``plot_map`` drew (``plot-map --curves``).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..analysis.orbits.paper import FEIGENBAUM
from .figures import STYLE, _finish, label, new_axes, plot_bifurcation

__all__ = ["draw_branch", "draw_curves", "draw_cascade", "cascade_zoom", "curve_pieces",
           "check_same_oscillator", "SPECIAL_MARKS", "special_mark", "special_colour",
           "CURVE_STYLE", "PERIOD_STYLE",
           "CASCADE_COLOURS"]

#: (marker, colour) of each kind of special point; a grazing kind not listed: a diamond
SPECIAL_MARKS = {"fold": ("o", "tab:red"), "period-doubling": ("s", "tab:purple"),
                 "end": ("x", "0.3")}
_GRAZING_MARK = ("D", "tab:orange")


def special_mark(kind: str) -> tuple[str, str]:
    """(marker, colour) of a special point of this kind (a grazing kind: a diamond)."""
    return SPECIAL_MARKS.get(kind, _GRAZING_MARK)


def special_colour(kind: str) -> str:
    """The colour of :func:`special_mark` as "#rrggbb" (for a web page: the explorer)."""
    from matplotlib.colors import to_hex
    return to_hex(special_mark(kind)[1])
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
    _draw_runs(ax, branch[par].values, branch.x_all.values, branch.stable.values)
    for sp in getattr(branch, "special", ()):
        if sp.orbit is None:
            continue
        marker, colour = special_mark(sp.kind)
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


def _draw_runs(ax, mu, x, stable, color="k", lw=0.9) -> None:
    """x (one column per breakaway) against mu: runs of stable points solid, unstable
    dashed, each run drawn on to the next run's first point (no gap); one Line2D a run, its
    columns apart by NaN (a period-320 branch: not 320 lines a run)."""
    x = np.reshape(x, (len(mu), -1))
    for lo, hi in runs(stable) if len(mu) else ():
        sl = slice(lo, hi + 2)
        m, xs = mu[sl], x[sl]
        gap = np.full((1, xs.shape[1]), np.nan)
        ax.plot(np.tile(np.r_[m, np.nan], xs.shape[1]), np.vstack([xs, gap]).T.ravel(),
                "-" if stable[lo] else "--", color=color, lw=lw)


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


#: colour of each level of a cascade (period 5, 10, 20, ...), and of the diagram under it
CASCADE_COLOURS = ("black", "tab:red", "tab:green", "tab:blue", "tab:purple", "tab:orange",
                   "tab:brown")
_DIAGRAM_GREY = "0.72"


def cascade_zoom(doublings) -> tuple[float, float] | None:
    """The eta window of :func:`draw_cascade`'s inset: the doublings after the first
    (eta_2 ... eta_K, ``doublings`` as ``fig6_cascade``'s [(p, eta, error)]), with room on
    either side; None with fewer than three doublings (nothing crowds)."""
    eta = np.array([e for _, e, _ in doublings], float)
    if eta.size < 3:
        return None
    span = eta[-1] - eta[1]
    return float(eta[1] - 0.5 * span), float(eta[-1] + 0.25 * span)


def draw_cascade(cascade, diagram=None, zoom=None, title=None):
    """A period-doubling cascade (``fig6_cascade``: ``cascade.branches``, the branch of each
    level, period 5, 10, 20, ...; ``cascade.doublings``, [(p, eta_k, error)]) in two panels;
    returns the Figure.

    (a) x of every breakaway of each branch against eta (x rather than phi: it is the
        diagram's axis, so branch and brute force are read on one scale), one colour per
        period, stable solid, unstable dashed; the orbit at each doubling marked (squares)
        and each eta_k a dotted vertical line (gid "doubling") labelled above the axes;
        under them the brute-force diagram in grey, if given.  For a readable picture:
        - a branch born at eta_(k-1) is drawn from there to as far past its own doubling
          eta_k as its stable stretch was long (to eta_k + (eta_k - eta_(k-1))), up to where
          it first leaves that range: the unstable orbits of high period continued on into
          the chaotic band (|m| up to 1e4) would cover it with zigzags.  The period-p branch
          the cascade starts from is drawn whole;
        - the doublings after the first crowd together (eta_K - eta_2 is ~1e-4 of a window
          of ~1e-2), so lines closer than 3 % of the axes' width share one label
          ("eta_2-eta_5"), and an inset above the data magnifies eta_2 ... eta_K
          (:func:`cascade_zoom`) on one cluster of x: the descendants of one breakaway of
          the orbit at eta_2, the cluster that spreads most among those holding their share
          of the last orbit's points (not two clusters crossing), over ``zoom``, a diagram of
          the inset's window, if given.
        Where a solid branch runs through the dots, continuation and brute force agree; a
        dashed branch has no dots (unstable).
    (b) The convergence: log10(eta_(k+1) - eta_k) against k, one point per gap (line gid
        "gaps"), delta_k = (eta_k - eta_(k-1)) / (eta_(k+1) - eta_k) written beside point
        k >= 2, and the line of slope -log10(4.6692...) (Feigenbaum's delta, gid
        "feigenbaum") through the first gap: the gaps of a cascade of a smooth unimodal map
        fall parallel to it as k grows.
    """
    fig = Figure(figsize=(10.0, 5.2), dpi=STYLE["dpi"], layout="constrained")
    ax, conv = fig.subplots(1, 2, width_ratios=(3, 2))
    for a in (ax, conv):
        a.tick_params(labelsize=STYLE["font"], direction="in", top=True, right=True)
    eta = np.array([e for _, e, _ in cascade.doublings], float)
    _cascade_panel(ax, cascade, eta, diagram)
    window = cascade_zoom(cascade.doublings)
    if window is not None:              # above the data: the top 45 % of the axes
        from matplotlib.ticker import FormatStrFormatter, MaxNLocator

        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi + 0.85 * (hi - lo))
        inset = ax.inset_axes((0.1, 0.58, 0.56, 0.38))
        inset.tick_params(labelsize=STYLE["font"] - 2, direction="in")
        _cascade_panel(inset, cascade, eta, zoom, main=False)
        inset.set_xlim(window)
        inset.set_ylim(_cluster(cascade, eta, window))
        inset.xaxis.set_major_locator(MaxNLocator(3))
        inset.xaxis.set_major_formatter(FormatStrFormatter("%.5f"))
        _label_doublings(inset, eta)
        ax.indicate_inset_zoom(inset, edgecolor="0.3")
    gaps = np.diff(eta)
    k = np.arange(1, gaps.size + 1)
    conv.plot(k, np.log10(gaps), "o-", color="k", ms=5, lw=0.9, gid="gaps",
              label=r"$\eta_{k+1} - \eta_k$ (continuation)")
    if gaps.size:
        conv.plot(k, np.log10(gaps[0]) - (k - 1) * np.log10(FEIGENBAUM), "--", color="0.5",
                  lw=0.9, gid="feigenbaum", label=f"slope $-\\log_{{10}}\\,\\delta$, "
                                                  f"$\\delta$ = {FEIGENBAUM:.4f}")
    for j in range(1, gaps.size):
        conv.annotate(f"$\\delta_{{{j + 1}}}$ = {gaps[j - 1] / gaps[j]:.3f}",
                      (k[j], np.log10(gaps[j])), textcoords="offset points", xytext=(6, 4),
                      fontsize=STYLE["font"] - 1)
    conv.set_xticks(k)
    conv.set_xlim(0.6, gaps.size + 0.9)
    conv.legend(fontsize=STYLE["font"] - 1, loc="lower left")
    _finish(conv, "$k$", r"$\log_{10}(\eta_{k+1} - \eta_k)$", None)
    conv.set_title("convergence of the cascade", fontsize=STYLE["font"] + 1)
    if title:
        fig.suptitle(title, fontsize=STYLE["font"] + 1)
    return fig


def _cascade_panel(ax, cascade, eta, diagram, main: bool = True) -> None:
    """Panel (a) of :func:`draw_cascade` on ax: the diagram (grey), the branches, the
    doublings as vertical lines; on the main panel (not the inset) the labels eta_k at the
    top, the legend and the axis labels."""
    if diagram is not None:
        plot_bifurcation(diagram, ax=ax)
        for line in ax.get_lines():
            line.set_color(_DIAGRAM_GREY)
    handles = []
    for i, (b, mu, x, stable) in enumerate(_shown(cascade, eta)):
        colour = CASCADE_COLOURS[i % len(CASCADE_COLOURS)]
        _draw_runs(ax, mu, x, stable, colour)
        handles.append(ax.plot([], [], "-", color=colour, lw=0.9,
                               label=f"period {b.attrs['period']}")[0])
        pd = _doubling(b, eta)
        if pd is not None:
            ax.plot([pd.value] * pd.orbit.period, pd.orbit.x, "s", color=colour, ms=3.5,
                    mfc="none", mew=0.8)
    for e in eta:
        ax.axvline(e, ls=":", color="0.3", lw=0.8, gid="doubling")
    ax.set_xlabel(None)
    ax.set_ylabel(None)
    if main:
        _label_doublings(ax, eta)
        handles.append(ax.plot([], [], "--", color="k", lw=0.9, label="unstable")[0])
        ax.legend(handles=handles, fontsize=STYLE["font"] - 1, loc="upper right")
        _finish(ax, label("eta"), "$x$", None)


def _shown(cascade, eta) -> list:
    """[(branch, mu, x_all, stable)] of what :func:`draw_cascade` draws of each branch: the
    first whole; one born at eta_(k-1) from its start while it stays between there and
    eta_k + (eta_k - eta_(k-1)) (whole when it has no doubling of the cascade)."""
    shown = []
    for i, b in enumerate(cascade.branches):
        mu = b[_parameter(b)].values
        n = mu.size
        if 0 < i < eta.size:
            born, twice = eta[i - 1], 2 * eta[i] - eta[i - 1]
            slack = 1e-3 * abs(twice - born)
            inside = (mu >= min(born, twice) - slack) & (mu <= max(born, twice) + slack)
            n = int(np.argmin(inside)) if not inside.all() else n
        shown.append((b, mu[:n], b.x_all.values[:n], b.stable.values[:n]))
    return shown


def _doubling(branch, eta):
    """The branch's period doubling that is one of the cascade's eta_k, or None."""
    return next((sp for sp in branch.special
                 if sp.kind == "period-doubling" and sp.value in eta), None)


def _label_doublings(ax, eta, close=0.03) -> None:
    """eta_k above each doubling's line inside the axes' limits, lines closer than
    ``close`` of the axes width as one label "eta_first-eta_last"."""
    lo, hi = ax.get_xlim()
    k = np.flatnonzero((eta >= lo) & (eta <= hi))
    groups = np.split(k, np.flatnonzero(np.diff(eta[k]) > close * (hi - lo)) + 1)
    for g in (g for g in groups if g.size):
        text = f"$\\eta_{{{g[0] + 1}}}$" + (f"–$\\eta_{{{g[-1] + 1}}}$" if g.size > 1 else "")
        ax.annotate(text, (eta[g].mean(), 1.0), xycoords=("data", "axes fraction"),
                    xytext=(0, 2), textcoords="offset points", ha="center", va="bottom",
                    fontsize=STYLE["font"] - 1)


def _cluster(cascade, eta, window) -> tuple[float, float]:
    """The x range of the inset: the breakaways of the orbit at eta_2 split x into
    clusters, each point of the last doubling orbit joining the nearest; the cluster whose
    points spread most, widened to every point near it of the branches born in the cascade
    (period 2p and up) inside the window, padded."""
    first, last = (_doubling(cascade.branches[k], eta).orbit.x for k in (1, eta.size - 1))

    def nearest(x):
        return np.argmin(np.abs(np.asarray(x)[..., None] - first), axis=-1)

    near = nearest(last)
    # a cluster that holds its share of the points (one point's descendants, not two
    # clusters crossing), of those the one that spreads most
    share = [j for j in set(near) if np.sum(near == j) == last.size // first.size]
    c = max(share or set(near), key=lambda j: np.ptp(last[near == j]))
    lo, hi = last[near == c].min(), last[near == c].max()
    for _, mu, x, _ in _shown(cascade, eta)[1:]:
        x = x[(mu >= window[0]) & (mu <= window[1])]
        x = x[nearest(x) == c]
        if x.size:
            lo, hi = min(lo, x.min()), max(hi, x.max())
    pad = 0.08 * (hi - lo)
    return float(lo - pad), float(hi + pad)
