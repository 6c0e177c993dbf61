"""Pictures of parameter-plane sweeps (:func:`stickslip.sweep`): one panel per variable.

lyapunov         heat map, diverging colours centred on A = 0 (blue contracting /
                 periodic, red chaotic), each side scaled to its 99th percentile of |A|;
period, motion   categorical maps: one colour per value (the most frequent periods, the rest
                 "other"), a legend instead of a colour bar;
lyapunov_error, last_x   sequential heat maps.
Points where the map stopped early (permanent slip or stick, nan exponent) are grey.
"""

from __future__ import annotations

import numpy as np

from ..analysis.classify import MOTIONS

__all__ = ["plot_map", "save_map", "MAP_VARIABLES"]

MAP_VARIABLES = ("lyapunov", "period", "motion", "lyapunov_error", "last_x")
MAX_PERIOD_COLOURS = 12          # periods beyond the most frequent ones share "other"
_LABELS = {"eta": r"$\eta$", "u0": r"$u_0$", "lam": r"$\lambda$", "xfk": r"$x_{fk}$",
           "xfs": r"$x_{fs}$", "xv": r"$x_v$", "M": "$M$", "N": "$N$",
           "lyapunov": "Lyapunov exponent $\\Lambda$", "lyapunov_error": "error of $\\Lambda$",
           "last_x": "last stick-slip $x$", "period": "period", "motion": "motion"}


def _plane(ds, var):
    da = ds[var]
    if da.ndim != 2:
        raise ValueError(f"plot-map needs a 2-D sweep (two grid axes); {var!r} has dims "
                         f"{da.dims}: select the others first, e.g. ds.isel(M=0)")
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


def plot_map(ds, var: str = "lyapunov", ax=None):
    """Draw one variable of a 2-D sweep Dataset on ax (a new figure if None); returns ax."""
    import matplotlib.pyplot as plt
    from matplotlib import colors

    if var not in MAP_VARIABLES:
        raise ValueError(f"var must be one of {', '.join(MAP_VARIABLES)}; got {var!r}")
    x, y, z, xdim, ydim = _plane(ds, var)
    if ax is None:
        _, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    if var in ("period", "motion"):
        codes, names = _categories(z, var)
        first = ["0.25"] if names[0] == "none" else []      # no period: dark grey
        cmap = colors.ListedColormap((first + list(plt.get_cmap("tab20").colors))[:len(names)])
        cmap = cmap.with_extremes(bad="0.85")
        ax.pcolormesh(x, y, np.ma.masked_invalid(codes), cmap=cmap, vmin=-0.5,
                      vmax=len(names) - 0.5, shading="nearest", rasterized=True)
        handles = [plt.Rectangle((0, 0), 1, 1, color=cmap(i)) for i in range(len(names))]
        ax.legend(handles, names, title=_LABELS[var], fontsize="small", loc="center left",
                  bbox_to_anchor=(1.01, 0.5), frameon=False)
    else:
        cmap = plt.get_cmap("RdBu_r" if var == "lyapunov" else "viridis").copy()
        cmap = cmap.with_extremes(bad="0.85")
        if var == "lyapunov":
            norm = colors.TwoSlopeNorm(vcenter=0.0, vmin=_limit(z, -1), vmax=_limit(z, +1))
        else:
            norm = None
        mesh = ax.pcolormesh(x, y, np.ma.masked_invalid(z), cmap=cmap, norm=norm,
                             shading="nearest", rasterized=True)
        ax.figure.colorbar(mesh, ax=ax, label=_LABELS[var], extend="both")
    ax.set_xlabel(_LABELS.get(xdim, xdim))
    ax.set_ylabel(_LABELS.get(ydim, ydim))
    fixed = ", ".join(f"{k}={ds.attrs[k]}" for k in ("M", "N", "eta", "u0")
                      if k in ds.attrs and k not in (xdim, ydim))
    ax.set_title(fixed, fontsize="medium")
    return ax


def save_map(ds, path, variables=("lyapunov", "period")) -> list:
    """One figure with a panel per variable, saved to path (PNG, PDF, ... by suffix)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(variables), figsize=(6.4 * len(variables), 4.8),
                             constrained_layout=True, squeeze=False)
    for ax, var in zip(axes[0], variables):
        plot_map(ds, var, ax=ax)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return [str(path)]
