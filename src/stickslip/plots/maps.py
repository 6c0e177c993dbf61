"""Pictures of parameter-plane sweeps (:func:`stickslip.sweep`): one panel per variable.

lyapunov         heat map, diverging colours centred on A = 0 (blue contracting /
                 periodic, red chaotic), each side scaled to its 99th percentile of |A|;
                 red is kept for the points classified chaotic (A > 0 beyond its error,
                 :func:`stickslip.analysis.classify.classify_motion`): a positive A within
                 its error (quasi-periodic, unresolved) is drawn white, as A = 0;
period, motion   categorical maps: one colour per value (the most frequent periods, the rest
                 "other"), a legend instead of a colour bar; qualitative palettes in which
                 neighbouring values differ (each motion keeps its colour on every map);
lyapunov_error, last_x   sequential heat maps.
Points where the map stopped early (permanent slip or stick, nan exponent) are grey.
"""

from __future__ import annotations

import numpy as np

from ..analysis.classify import MOTIONS, classify_motion

__all__ = ["plot_map", "save_map", "MAP_VARIABLES", "MULTISTART_VARIABLES", "colour_limits",
           "significant_exponent"]

MAP_VARIABLES = ("lyapunov", "period", "motion", "lyapunov_error", "last_x")
MULTISTART_VARIABLES = ("n_attractors", "largest_basin")   # of a sweep made with starts=k
_CATEGORICAL = ("period", "motion", "n_attractors")
MAX_PERIOD_COLOURS = 12          # periods beyond the most frequent ones share "other"
# one colour per kind of motion (Paul Tol's "bright" scheme: distinct, colour-blind safe)
MOTION_COLOURS = {"periodic": "#4477AA", "chaotic": "#EE6677", "quasi-periodic": "#228833",
                  "permanent slip": "#CCBB44", "permanent stick": "#66CCEE",
                  "unresolved": "#AA3377"}
# periods in increasing order: neighbours far apart in hue and lightness (Tol "muted" and
# Okabe-Ito); "none" dark grey, "other" brown, grid points not computed light grey
PERIOD_COLOURS = ("#332288", "#DDCC77", "#CC6677", "#117733", "#88CCEE", "#882255",
                  "#E69F00", "#44AA99", "#AA4499", "#999933", "#0072B2", "#F0E442")
_NONE, _OTHER, _BAD = "0.25", "#8B5A2B", "0.85"
_LABELS = {"eta": r"$\eta$", "u0": r"$u_0$", "lam": r"$\lambda$", "xfk": r"$x_{fk}$",
           "xfs": r"$x_{fs}$", "xv": r"$x_v$", "M": "$M$", "N": "$N$",
           "lyapunov": "Lyapunov exponent $\\Lambda$", "lyapunov_error": "error of $\\Lambda$",
           "last_x": "last stick-slip $x$", "period": "period", "motion": "motion",
           "n_attractors": "attractors", "largest_basin": "share of the largest basin"}


def _plane(ds, var):
    da = ds[var]
    if da.ndim == 1:
        raise ValueError(f"plot-map needs a 2-D sweep (two grid axes); this one has the "
                         f"single axis {da.dims[0]!r}: plot it against that axis, e.g. "
                         f"open_sweep(store).{var}.plot(), or sweep a second axis")
    if da.ndim != 2:
        first = ", ".join(f"{d}=0" for d in da.dims[2:])
        raise ValueError(f"plot-map needs a 2-D sweep (two grid axes); {var!r} has dims "
                         f"{da.dims}: select a plane first, e.g. ds.isel({first})")
    xdim, ydim = da.dims
    return (np.asarray(ds[xdim].values), np.asarray(ds[ydim].values),
            np.asarray(da.values).T, xdim, ydim)


def _categories(z, var):
    """(codes, names) of the categorical values of z."""
    codes = np.full(z.shape, np.nan)
    if var == "motion":
        names = [m for m in MOTIONS if (z == m).any()]
        for i, m in enumerate(names):
            codes[z == m] = i
        return codes, names
    vals, counts = np.unique(z[z > 0], return_counts=True)
    shown = np.sort(vals[np.argsort(-counts, kind="stable")[:MAX_PERIOD_COLOURS]])
    names = ["none"] + [str(int(p)) for p in shown]
    codes[z == 0] = 0
    for i, p in enumerate(shown, start=1):
        codes[z == p] = i
    if len(shown) < len(vals):
        codes[(z > 0) & np.isnan(codes)] = len(names)
        names.append("other")
    return codes, names


def _limit(z, sign):
    """Colour limit on one side of 0: the 99th percentile of |A| there (chaos, A ~ 0.05,
    stays visible beside strongly contracting orbits, A ~ -1)."""
    side = np.abs(z[np.isfinite(z) & (sign * z > 0)])
    return sign * (float(np.percentile(side, 99)) if side.size else 1e-3)


def colour_limits(z) -> tuple[float, float]:
    """(lo < 0 < hi): the exponent map's colour limits, each side by :func:`_limit`."""
    return _limit(z, -1), _limit(z, +1)


def plot_map(ds, var: str = "lyapunov", ax=None):
    """Draw one variable of a 2-D sweep Dataset on ax (a new figure if None); returns ax."""
    import matplotlib.pyplot as plt
    from matplotlib import colors

    if var not in MAP_VARIABLES + MULTISTART_VARIABLES:
        raise ValueError(f"var must be one of "
                         f"{', '.join(MAP_VARIABLES + MULTISTART_VARIABLES)}; got {var!r}")
    if var not in ds:
        raise ValueError(f"var {var!r} is not in this store: it needs a sweep made with "
                         "starts=k (stickslip sweep --starts K)")
    x, y, z, xdim, ydim = _plane(ds, var)
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    if var in _CATEGORICAL:
        codes, names = _categories(z, var)
        cmap = colors.ListedColormap(_category_colours(names) or [_BAD])
        cmap = cmap.with_extremes(bad=_BAD)
        ax.pcolormesh(x, y, np.ma.masked_invalid(codes), cmap=cmap, vmin=-0.5,
                      vmax=len(names) - 0.5, shading="nearest", rasterized=True)
        handles = [plt.Rectangle((0, 0), 1, 1, color=cmap(i)) for i in range(len(names))]
        ax.legend(handles, names, title=_LABELS[var], fontsize="small", loc="center left",
                  bbox_to_anchor=(1.01, 0.5), frameon=False)
    else:
        cmap = plt.get_cmap("RdBu_r" if var == "lyapunov" else "viridis").copy()
        cmap = cmap.with_extremes(bad="0.85")
        norm = ticks = None
        if var == "lyapunov":
            z = significant_exponent(ds, z.T).T
            lo, hi = colour_limits(z)
            norm = colors.TwoSlopeNorm(vcenter=0.0, vmin=lo, vmax=hi)
            ticks = _two_sided_ticks(lo, hi)
        mesh = ax.pcolormesh(x, y, np.ma.masked_invalid(z), cmap=cmap, norm=norm,
                             shading="nearest", rasterized=True)
        bar = ax.figure.colorbar(mesh, ax=ax, label=_LABELS[var], extend="both", ticks=ticks)
        if ticks is not None:
            bar.ax.set_yticklabels([f"{t:.2g}" for t in ticks])
    ax.set_xlabel(_LABELS.get(xdim, xdim))
    ax.set_ylabel(_LABELS.get(ydim, ydim))
    fixed = ", ".join(f"{k}={ds.attrs[k]}" for k in ("M", "N", "eta", "u0")
                      if k in ds.attrs and k not in (xdim, ydim))
    ax.set_title(fixed, fontsize="medium")
    return ax


def significant_exponent(ds, z):
    """The exponent plane as drawn: A > 0 kept only where the motion is "chaotic"; z and
    the result indexed as ds's own variables (x, y).

    A positive exponent that does not exceed its convergence error cannot be told from 0
    (issue 19: a quasi-periodic point with A = 8.3e-4 +- 5.2e-3 was drawn darkest red).  The
    motion is the store's own label; a Dataset without one is classified here by the rule
    that labelled the sweeps."""
    if "motion" in ds:
        motion = np.asarray(ds["motion"].values)
    else:
        err = np.asarray(ds["lyapunov_error"].values) if "lyapunov_error" in ds else None
        period = np.asarray(ds["period"].values) if "period" in ds else np.zeros(z.shape)
        motion = classify_motion(period.ravel(), z.ravel(),
                                 None if err is None else err.ravel()).reshape(z.shape)
    return np.where((z > 0) & (motion != "chaotic"), 0.0, z)


def _category_colours(names) -> list:
    """Colours of the categories of a period or motion map, in the order of names."""
    if names and names[0] != "none" and names[0] in MOTION_COLOURS:
        return [MOTION_COLOURS[m] for m in names]
    periods = iter(PERIOD_COLOURS)
    return [_NONE if n == "none" else _OTHER if n == "other" else next(periods)
            for n in names]


def _two_sided_ticks(lo: float, hi: float) -> list:
    """Colour-bar ticks of a TwoSlopeNorm centred on 0: some on each side, since the sides
    have their own scales (chaos, A ~ 0.05, beside contraction, A ~ -1)."""
    return sorted(set(np.round(np.r_[np.linspace(lo, 0.0, 4), np.linspace(0.0, hi, 4)[1:]],
                               12).tolist()))


def grid_shape(panels: int) -> tuple[int, int]:
    """(rows, columns) of a figure of several panels: at most 3 in a row, 2 x 2 for 4."""
    cols = 2 if panels == 4 else min(panels, 3)
    return -(-panels // cols), cols


def save_map(ds, path, variables=("lyapunov", "period"), curves=None) -> list:
    """One figure with a panel per variable, in a grid of at most three columns, saved to
    path (PNG, PDF, ... by suffix).  curves: a Dataset of bifurcation curves in the map's
    plane (``stickslip continue --curve``, ``reproduce``), drawn over every panel
    (:func:`stickslip.plots.orbits.draw_curves`)."""
    import matplotlib.pyplot as plt

    from .orbits import check_same_oscillator, draw_curves

    if curves is not None:
        check_same_oscillator(ds.attrs, curves, ds[variables[0]].dims)

    rows, cols = grid_shape(len(variables))
    fig, axes = plt.subplots(rows, cols, figsize=(6.4 * cols, 4.8 * rows),
                             constrained_layout=True, squeeze=False)
    for k, (ax, var) in enumerate(zip(axes.flat, variables)):
        plot_map(ds, var, ax=ax)
        if curves is not None:
            draw_curves(curves, ax, *ds[var].dims, legend=k == 0)
    for ax in axes.flat[len(variables):]:
        ax.remove()
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return [str(path)]
