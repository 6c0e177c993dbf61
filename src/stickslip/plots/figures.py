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
           "plot_poincare", "plot_lyapunov", "plot_time_series", "plot_phase_portrait"]

STYLE = {"figsize": (6.0, 3.6), "dpi": 110, "marker": ",", "point_alpha": 0.6,
         "colors": ("#1f3b73", "#c0392b"), "font": 9}

_LABELS = {"eta": r"$\eta$", "u0": r"$u_0$", "lam": r"$\lambda$", "xfk": r"$x_{fk}$",
           "xfs": r"$x_{fs}$", "xv": r"$x_v$", "M": "$M$", "N": "$N$"}


_EXPONENT = r"Lyapunov exponent $\Lambda$"


def label(name: str) -> str:
    """Axis label of a parameter in the paper's symbols."""
    return _LABELS.get(name, name)


def new_axes(ax=None, figsize=None):
    """ax itself, or the single Axes of a new Figure in the package style."""
    if ax is not None:
        return ax
    fig = Figure(figsize=figsize or STYLE["figsize"], dpi=STYLE["dpi"], layout="constrained")
    ax = fig.add_subplot()
    ax.tick_params(labelsize=STYLE["font"], direction="in", top=True, right=True)
    return ax


def save(ax_or_fig, path, formats=None) -> list[Path]:
    """Write the figure to ``path`` (its suffix picks the format) or, with ``formats``
    (e.g. ("png", "pdf")), to path with each suffix.  Returns the paths written."""
    fig = getattr(ax_or_fig, "figure", ax_or_fig)
    path = Path(path)
    targets = [path] if not formats else [path.with_suffix("." + f) for f in formats]
    for p in targets:
        p.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(p, dpi=STYLE["dpi"] if p.suffix == ".png" else 300)
    return targets


def _finish(ax, xlabel, ylabel, title):
    f = STYLE["font"] + 1
    ax.set_xlabel(xlabel, fontsize=f)
    if ylabel:
        ax.set_ylabel(ylabel, fontsize=f)
    if title:
        ax.set_title(title, fontsize=f)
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
    colours, forward then backward, so that coexisting branches show."""
    ax = new_axes(ax)
    dim = _dim(ds)
    sweeps = _sweeps(ds, "x")
    for s, (name, x) in enumerate(sweeps):
        x = x.values
        p = np.broadcast_to(ds[dim].values[:, None], x.shape)
        ok = np.isfinite(x)
        # pixels for dense diagrams; visible dots when there are few points
        few = ok.sum() < 100_000
        ax.plot(p[ok], x[ok], "." if few else STYLE["marker"], ms=1.5 if few else None,
                color=STYLE["colors"][s % 2], alpha=STYLE["point_alpha"], rasterized=True,
                label=name)
    if sweeps[0][0] is not None:
        ax.legend(fontsize=STYLE["font"], markerscale=6, loc="best")
    ax.set_xlim(ds[dim].values.min(), ds[dim].values.max())
    return _finish(ax, label(ds[dim].attrs.get("long_name", dim)), "$x$", title)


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
    """x(tau) and x'(tau) from the dense samples of a Trajectory."""
    ax = new_axes(ax)
    ax.plot(traj.t, traj.x, lw=0.8, color=STYLE["colors"][0], label="$x$")
    ax.plot(traj.t, traj.v, lw=0.8, color=STYLE["colors"][1], label="$x'$")
    ax.legend(fontsize=STYLE["font"])
    return _finish(ax, r"$\tau$", None, title)


def plot_phase_portrait(traj, ax=None, title=None):
    """(x, x') of a Trajectory; stick phases are the horizontal segments x' = x_v."""
    ax = new_axes(ax, figsize=(4.2, 3.6))
    ax.plot(traj.x, traj.v, lw=0.6, color=STYLE["colors"][0])
    return _finish(ax, "$x$", "$x'$", title)
