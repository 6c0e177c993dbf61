"""Pictures of coexisting attractors and their basins (:func:`stickslip.attractors`,
:func:`stickslip.basins`): one colour per attractor, the same in both, a legend naming each
attractor with its share of the starts; unresolved starts are grey."""

from __future__ import annotations

import json

import numpy as np

from .figures import STYLE, _finish, label, new_axes, parameter_title

__all__ = ["attractor_colours", "plot_attractors", "plot_basins"]

_PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2",
            "#17becf", "#bcbd22", "#7f7f7f")
_UNRESOLVED = "#c8c8c8"
_LABELS = {"x0": r"$x_0$", "v0": r"$x'_0$", "t0": r"$\tau_0$"}


def attractor_colours(k: int) -> list[str]:
    """Colours of labels -1 (unresolved, grey), 0, ..., k-1 (the palette, repeated)."""
    return [_UNRESOLVED] + [_PALETTE[i % len(_PALETTE)] for i in range(k)]


def _is_dataset(obj) -> bool:
    return isinstance(getattr(obj, "attrs", None), dict)


def _records(obj) -> list[dict]:
    """The attractors as dicts, from a Catalogue or a Dataset with a ``catalogue`` attribute."""
    if _is_dataset(obj):
        return json.loads(obj.attrs["catalogue"])["attractors"]
    return [a.to_dict() for a in obj]


def _legend(ax, records, colours, unresolved):
    from matplotlib.patches import Patch
    handles = [Patch(color=colours[a["label"] + 1], label=f"{a['name']}  ({a['share']:.1%})")
               for a in records]
    if unresolved > 0:
        handles.append(Patch(color=_UNRESOLVED, label=f"unresolved  ({unresolved:.1%})"))
    ax.legend(handles=handles, fontsize=STYLE["font"] - 1, loc="upper left",
              bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, frameon=False)


def plot_basins(ds, ax=None, title=None):
    """The basin picture of a :func:`stickslip.basins` Dataset: each start coloured by its
    attractor on the plane's two axes; titled (by default) with the oscillator's parameters
    and the basin entropies."""
    from matplotlib.colors import BoundaryNorm, ListedColormap
    records = _records(ds)
    da = ds["attractor"]
    xdim, ydim = da.dims
    colours = attractor_colours(len(records))
    cmap = ListedColormap(colours)
    norm = BoundaryNorm(np.arange(-1.5, len(records)), cmap.N)
    ax = new_axes(ax, figsize=(7.2, 4.0))
    ax.pcolormesh(ds[xdim].values, ds[ydim].values, np.asarray(da.values).T, cmap=cmap,
                  norm=norm, shading="nearest", rasterized=True)
    _legend(ax, records, colours, float(ds.attrs.get("unresolved", 0.0)))
    if title is None:
        title = parameter_title(ds.attrs)
        if "basin_entropy" in ds.attrs:
            title += (f"\n$S_b$ = {ds.attrs['basin_entropy']:.3f}, $S_{{bb}}$ = "
                      f"{ds.attrs['boundary_basin_entropy']:.3f} ({ds.attrs['entropy_box']}x"
                      f"{ds.attrs['entropy_box']} boxes)")
    return _finish(ax, _LABELS.get(xdim, label(xdim)), _LABELS.get(ydim, label(ydim)), title)


def plot_attractors(cat, ax=None, title=None):
    """Breakaway phase phi against position x (eq. 19) of each attractor of a Catalogue (or
    of the Dataset of ``Catalogue.to_dataset``), in the colours of :func:`plot_basins`;
    attractors without breakaways (permanent slip or stick) appear in the legend only, but
    a slip-only orbit with reversals is drawn at its reversals;
    titled (by default) with the oscillator's parameters."""
    records = _records(cat)
    colours = attractor_colours(len(records))
    ax = new_axes(ax, figsize=(7.2, 4.0))
    for a in records:
        phi, x = np.asarray(a["orbit"]), np.asarray(a["x"])
        if len(phi):
            few = len(phi) < 200
            ax.plot(phi, x, "o" if few else ",", ms=5 if few else None,
                    color=colours[a["label"] + 1], alpha=1.0 if few else STYLE["point_alpha"],
                    rasterized=True)
    ax.set_xlim(0, 2 * np.pi)
    unresolved = cat.attrs["unresolved"] if _is_dataset(cat) else cat.unresolved
    _legend(ax, records, colours, float(unresolved))
    if title is None:
        title = parameter_title(cat.attrs if _is_dataset(cat) else cat.settings["oscillator"])
    # a slip-only orbit with reversals shows its reversals (it has no breakaway)
    # (a periodic attractor's signature names its reversals too, but it is drawn at its
    # breakaways)
    what = "breakaway / reversal" if any(a["kind"] == "permanent slip" and "reversal" in
                                         a["signature"] for a in records) else "breakaway"
    return _finish(ax, rf"{what} phase $\varphi$ (eq. 16)", rf"{what} position $x$ (eq. 19)",
                   title)
