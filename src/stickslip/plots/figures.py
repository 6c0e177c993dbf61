"""Figures in one style: bifurcation diagrams, Poincare sections, Lyapunov curves, time series.

Every function draws on a matplotlib Axes (a new Figure if none is given) and returns the
Axes; :func:`save` writes PNG and/or PDF.  Figures are built without pyplot (no GUI backend
is needed, e.g. on a cluster).  Bifurcation diagrams have hundreds of thousands of points:
they are drawn as small rasterized markers so that a PDF stays small.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

__all__ = ["STYLE", "label", "new_axes", "save", "plot_bifurcation", "plot_exponents",
           "plot_poincare", "plot_lyapunov", "plot_time_series", "plot_phase_portrait",
           "parameter_title", "FORMATS", "PUBLICATION_DPI"]

STYLE = {"figsize": (6.0, 3.6), "dpi": 110, "marker": ",", "point_alpha": 0.6,
         "colors": ("#1f3b73", "#c0392b"), "font": 9}
FORMATS = ("png", "pdf", "svg")
PUBLICATION_DPI = 300    # vector formats: the resolution of their rasterized point clouds
# the two sweeps of a follow="both" diagram: (colour, marker, size, face) each; the forward
# branch as open circles under the backward's dots, so that both show where they coincide
_SWEEP_STYLE = {"forward": ("#1f77b4", "o", 2.6, "none"), "backward": ("#d95f02", ".", 1.6, None)}
# the markers of switching events on a time series
_EVENT_STYLE = {"slip-stick": ("v", "#2ca02c"), "stick-slip": ("^", "#9467bd"),
                "reversal": ("D", "#8c564b")}
_PARAM_ORDER = ("eta", "M", "N", "u0", "lam", "xfk", "xfs", "xv")

_LABELS = {"eta": r"$\eta$", "u0": r"$u_0$", "lam": r"$\lambda$", "xfk": r"$x_{fk}$",
           "xfs": r"$x_{fs}$", "xv": r"$x_v$", "M": "$M$", "N": "$N$"}


_EXPONENT = r"Lyapunov exponent $\Lambda$"


def label(name: str) -> str:
    """Axis label of a parameter in the paper's symbols."""
    return _LABELS.get(name, name)


def parameter_title(params: dict, skip=()) -> str:
    """The oscillator's parameters as a title line, e.g. "eta=2.304, M=3, N=5, u0=0.25,
    ..." in the paper's symbols; ``params`` as Oscillator.params() or a dataset's
    attributes (a general forcing's harmonics as A cos(n omega tau + psi) terms)."""
    parts = []
    for k in _PARAM_ORDER:
        if k in params and k not in skip and not (k in ("M", "u0") and "amplitudes" in params):
            v = params[k]
            # no space around "=": a long title wraps between parameters, not inside one
            parts.append(f"{label(k)}={v:.6g}" if isinstance(v, float) else f"{label(k)}={v}")
    if "amplitudes" in params and "amplitudes" not in skip:
        terms = [f"{a:g} cos({int(n)}ωτ{'' if p == 0 else f' + {p:g}'})" for a, n, p in
                 zip(*(np.ravel(params[k]) for k in ("amplitudes", "multiples", "phases")))]
        parts.append("F = " + " + ".join(terms))
    return ", ".join(parts)


def new_axes(ax=None, figsize=None):
    """ax itself, or the single Axes of a new Figure in the package style."""
    if ax is not None:
        return ax
    fig = Figure(figsize=figsize or STYLE["figsize"], dpi=STYLE["dpi"], layout="constrained")
    ax = fig.add_subplot()
    ax.tick_params(labelsize=STYLE["font"], direction="in", top=True, right=True)
    return ax


def save(ax_or_fig, path, formats=None, dpi=None) -> list[Path]:
    """Write the figure to ``path`` (its suffix picks the format, .png when it has none) or,
    with ``formats`` (e.g. ("png", "pdf")), to path with each suffix.  dpi: pixels per inch
    of a PNG (default STYLE["dpi"]) and of the rasterized point clouds of a PDF or SVG
    (default PUBLICATION_DPI).  Returns the paths written."""
    fig = getattr(ax_or_fig, "figure", ax_or_fig)
    path = Path(path)
    if formats:
        targets = [path.with_suffix("." + f) for f in formats]
    else:
        targets = [path if path.suffix else path.with_suffix(".png")]
    for p in targets:
        fmt = p.suffix[1:].lower()
        if fmt not in FORMATS:
            raise ValueError(f"figure format must be one of {', '.join(FORMATS)}; got "
                             f"{p.name!r}")
        p.parent.mkdir(parents=True, exist_ok=True)
        default = STYLE["dpi"] if fmt == "png" else PUBLICATION_DPI
        fig.savefig(p, dpi=default if dpi is None else dpi, format=fmt)
    return targets


def _finish(ax, xlabel, ylabel, title):
    f = STYLE["font"] + 1
    ax.set_xlabel(xlabel, fontsize=f)
    if ylabel:
        ax.set_ylabel(ylabel, fontsize=f)
    if title:
        ax.set_title(title, fontsize=f, wrap=True)   # long parameter lists: two lines
    return ax


def _sweeps(ds, var):
    """[(name or None, DataArray)] per sweep of a bifurcation dataset."""
    if "sweep" not in ds.dims:
        return [(None, ds[var])]
    return [(s, ds[var].sel(sweep=s)) for s in ds["sweep"].values]


def _dim(ds) -> str:
    return next(d for d in ds["x"].dims if d not in ("sweep", "iterate"))


def plot_bifurcation(ds, ax=None, title=None):
    """Breakaway position x (eq. 19) against the parameter: every kept iterate of every value
    as one small point (Figs. 3, 5, 6a, 7, 9).  A follow="both" dataset is drawn in two
    colours and markers, the forward branch as open circles under the backward one's dots,
    with a legend, so that coexisting branches show and coinciding ones show both."""
    ax = new_axes(ax)
    dim = _dim(ds)
    sweeps = _sweeps(ds, "x")
    for s, (name, x) in enumerate(sweeps):
        x = x.values
        p = np.broadcast_to(ds[dim].values[:, None], x.shape)
        ok = np.isfinite(x)
        if name in _SWEEP_STYLE:
            colour, marker, ms, face = _SWEEP_STYLE[name]
            ax.plot(p[ok], x[ok], marker, ms=ms, mfc=face, mew=0.5, ls="none",
                    color=colour, alpha=0.8, rasterized=True, label=name)
        else:
            marker, ms = _cloud_marker(ax, int(ok.sum()))
            ax.plot(p[ok], x[ok], marker, ms=ms, mew=0, ls="none",
                    color=STYLE["colors"][s % 2], alpha=STYLE["point_alpha"],
                    rasterized=True, label=name)
    if sweeps[0][0] is not None:
        ax.legend(fontsize=STYLE["font"], markerscale=3, loc="best", title="followed")
    ax.set_xlim(ds[dim].values.min(), ds[dim].values.max())
    return _finish(ax, label(ds[dim].attrs.get("long_name", dim)), "$x$", title)


def _cloud_marker(ax, points: int) -> tuple[str, float | None]:
    """Marker of a cloud of points: dots whose ink covers at most a third of the axes
    (a dense periodic window stays readable), single pixels when even those would cover
    more (hundreds of thousands of points)."""
    fig = ax.figure
    box = ax.get_position()
    w, h = fig.get_size_inches()
    area_px = box.width * w * box.height * h * fig.dpi ** 2
    diameter_px = np.sqrt(area_px / (3 * max(points, 1)) * 4 / np.pi)
    if diameter_px < 1.0:
        return STYLE["marker"], None
    return "o", float(min(diameter_px, 3.0) * 72 / fig.dpi)


def plot_exponents(ds, ax=None, title=None):
    """Lyapunov exponent of H against the parameter (Fig. 6b), zero line dashed."""
    ax = new_axes(ax)
    dim = _dim(ds)
    for s, (name, A) in enumerate(_sweeps(ds, "lyapunov")):
        ax.plot(ds[dim].values, A.values, "-", lw=0.8, color=STYLE["colors"][s % 2],
                label=name)
    ax.axhline(0.0, color="0.5", lw=0.6, ls="--")
    return _finish(ax, label(ds[dim].attrs.get("long_name", dim)), _EXPONENT, title)


def plot_poincare(section, ax=None, title=None):
    """Poincare section {(x, x') | phi = phi_0} (eq. 18, Figs. 4a and 8a)."""
    ax = new_axes(ax, figsize=(4.2, 3.6))
    ax.plot(section.x, section.v, ".", ms=1.0, color=STYLE["colors"][0], rasterized=True)
    return _finish(ax, "$x$", "$x'$", title)


def plot_lyapunov(result, ax=None, title=None):
    """Running mean (1/n) sum ln|H'| against the number of iterates n (Figs. 4b and 8b)."""
    ax = new_axes(ax, figsize=(4.2, 3.6))
    n = np.arange(1, len(result.running) + 1)
    ax.semilogx(n, result.running, "-", lw=0.8, color=STYLE["colors"][0])
    ax.axhline(result.exponent, color=STYLE["colors"][1], lw=0.6, ls="--",
               label=rf"$\Lambda$ = {result.exponent:.4f}")
    ax.legend(fontsize=STYLE["font"])
    return _finish(ax, "iterates $n$", _EXPONENT, title)


def plot_time_series(traj, ax=None, title=None):
    """x(tau) and x'(tau) from the dense samples of a Trajectory, its switching events
    marked on x (one marker per kind: slip-stick, stick-slip, reversal)."""
    ax = new_axes(ax)
    ax.plot(traj.t, traj.x, lw=0.8, color=STYLE["colors"][0], label="$x$")
    ax.plot(traj.t, traj.v, lw=0.8, color=STYLE["colors"][1], label="$x'$")
    ev = traj.events
    for kind, (marker, colour) in _EVENT_STYLE.items():
        sel = ev.kind == kind
        if sel.any():
            ax.plot(ev.time[sel], ev.x[sel], marker, ms=3.5, ls="none", color=colour,
                    mfc="none", mew=0.8, label=kind)
    ax.legend(fontsize=STYLE["font"] - 1, ncols=2, loc="best")
    return _finish(ax, r"$\tau$", None, title)


def plot_phase_portrait(traj, ax=None, title=None):
    """(x, x') of a Trajectory; stick phases are the horizontal segments x' = x_v."""
    ax = new_axes(ax, figsize=(4.2, 3.6))
    ax.plot(traj.x, traj.v, lw=0.6, color=STYLE["colors"][0])
    return _finish(ax, "$x$", "$x'$", title)
