"""The explorer's parameter plane: Λ, period or motion over two parameters, a sweep store or
a live map refined tile by tile (:mod:`.refine`); hover shows the values, a click picks the
two parameters (snapped to the grid point shown)."""

from __future__ import annotations

from functools import partial

import numpy as np
import panel as pn
from bokeh.events import Tap
from bokeh.models import ColorBar, ColumnDataSource, CustomJSHover, FixedTicker, HoverTool
from bokeh.models import LinearColorMapper
from bokeh.palettes import RdBu11, Turbo256, Viridis256

from ...analysis.classify import MOTIONS
from ...plots.maps import colour_limits, significant_exponent
from . import compute as C
from .base import LABELS, MOTION_COLORS, Panel, empty_image, new_figure
from .refine import Refinement

__all__ = ["Plane", "plane_image"]


def plane_image(ds, var: str):
    """What the plane draws of a plane Dataset (dims x, y): (shown, planes, limits).

    planes: lyapunov, period and the motion's index in MOTIONS (-1: not computed, drawn
    grey) per point; shown: the plane of `var`, nan where not computed.  For lyapunov,
    shown is A as :func:`stickslip.plots.plot_map` draws it (red only where the motion is
    chaotic: :func:`~stickslip.plots.maps.significant_exponent`), each side scaled to [-1, 1]
    by its colour limit, and limits = (lo, hi) of :func:`~stickslip.plots.maps.colour_limits`
    (None for the other variables)."""
    codes = np.vectorize(lambda m: MOTIONS.index(m) if m in MOTIONS else -1,
                         otypes=[float])(ds["motion"].values.astype(str))
    planes = {"lyapunov": ds["lyapunov"].values.astype(float),
              "period": ds["period"].values.astype(float), "motion": codes}
    shown, limits = planes[var].copy(), None
    if var == "lyapunov":
        shown = significant_exponent(ds, shown)
        lo, hi = limits = colour_limits(shown)
        with np.errstate(invalid="ignore"):
            shown = np.clip(np.where(shown < 0, -shown / lo, shown / hi), -1, 1)
    shown[codes < 0] = np.nan
    return shown, planes, limits


class Plane(Panel):
    """The parameter plane and its controls (variable, axes, ranges)."""
    kind = "plane"

    def build(self):
        page = self.page
        self.key = None                      # what the live plane shown depends on
        self.refinement = Refinement()
        self.info.width = 620
        self.var = pn.widgets.Select(name="map shows", options=list(C.PLANE_VARIABLES),
                                     value="lyapunov", width=110, css_classes=["ss-map-var"])
        self.axes = [pn.widgets.Select(name=f"map {a} axis", options=list(C.SWEEPABLE),
                                       value=v, width=110, css_classes=[f"ss-map-{a}"])
                     for a, v in (("x", "eta"), ("y", "u0"))]
        self.ranges = [pn.widgets.TextInput(name=f"map {a} {e}", value="", width=110,
                                            css_classes=[f"ss-map-{a}{e}"])
                       for a in "xy" for e in ("lo", "hi")]
        for w in self.ranges:
            w.param.watch(page.apply, "value")
        for i, w in enumerate(self.axes):
            w.param.watch(partial(self._new_axis, i), "value")
        self.var.param.watch(lambda e: page.later(self.draw), "value")
        f = new_figure("ss-map", width=500, height=420, tools="tap,box_zoom,reset")
        self.map_src = ColumnDataSource(dict(empty_image(), lyapunov=[], period=[],
                                             motion=[]), name="ss-map-image")
        self.cmap = LinearColorMapper(palette=Viridis256, low=0, high=1, nan_color="#d9d9d9")
        img = f.image("image", x="x", y="y", dw="dw", dh="dh", source=self.map_src,
                      color_mapper=self.cmap)
        motion = CustomJSHover(code=f"return {list(MOTIONS)!r}[value] ?? 'not computed'")
        self.hover = HoverTool(renderers=[img], formatters={"@motion": motion})
        f.add_tools(self.hover)
        self.bar = ColorBar(color_mapper=self.cmap, width=10)
        f.add_layout(self.bar, "right")
        self.map_point = ColumnDataSource(dict(x=[], y=[]), name="ss-map-point")
        f.scatter("x", "y", source=self.map_point, marker="circle_cross", size=14,
                  fill_alpha=0, line_color="#000000", line_width=2)
        f.on_event(Tap, self._tapped)
        self.fig = f

    @property
    def controls(self) -> list:
        return [self.var] + ([] if self.page.store else [*self.axes, *self.ranges])

    def _new_axis(self, i, event):
        """Another parameter on a map axis: its range starts around the point again."""
        with self.page.quietly():
            for w in self.ranges[2 * i:2 * i + 2]:
                w.value = ""
        self.page.apply()

    def parse(self, point):
        """What the live plane depends on; ValueError if a control is bad."""
        (xd, yd) = (a.value for a in self.axes)
        if xd == yd:
            raise ValueError("map x axis and map y axis must be two different parameters")
        for dim, (lo_w, hi_w) in ((xd, self.ranges[:2]), (yd, self.ranges[2:])):
            if not lo_w.value.strip():       # a new axis: the default range around the point
                w = C.default_window(point, dim, width=0.25)
                with self.page.quietly():
                    lo_w.value, hi_w.value = f"{w.lo:.6g}", f"{w.hi:.6g}"
        xr_, yr_ = (C.parse_range(f"map {a} range", lo.value, hi.value)
                    for a, (lo, hi) in (("x", self.ranges[:2]), ("y", self.ranges[2:])))
        fixed = {k: v for k, v in point.osc.params().items() if k not in (xd, yd)}
        return (xd, yd, xr_, yr_, tuple(sorted(fixed.items())), point.n, point.transient,
                tuple(point.start.items()))

    def follow(self, key):
        """Recompute the live plane if what it depends on changed."""
        if key != self.key:
            self.key = key
            self.request()

    def request(self, *_):
        """A new live plane: a new run of the refinement (the old one's tiles refused)."""
        xd, yd, xrange, yrange = self.key[:4]
        self._ask(self.refinement.start(self.page.point, xd, xrange, yd, yrange))

    def _ask(self, tile):
        self.submit(tile.compute)
        (nx, ny), (done, tiles) = self.refinement.shape, self.refinement.progress
        self.info.object = f"computing the map {nx} x {ny}: {done}/{tiles} blocks"

    def load_store(self):
        self.refinement.stop()
        self.submit(C.store_plane_view, self.page.store)

    def show(self, value, seconds):
        if self.page.store is not None:                # the whole plane at once
            self._finished(value, seconds, last=True)
            return
        step = self.refinement.take(*value, seconds)
        if step is None:                               # a tile of an older run
            return
        if step.finished is not None:
            self._finished(step.finished, step.seconds, step.last)
        if step.next is not None:
            self._ask(step.next)

    def _finished(self, view: C.PlaneView, seconds, last):
        self.view = view
        self.draw()
        shape = view.ds["lyapunov"].shape
        self.info.object = (
            f"{view.source} map {shape[0]} x {shape[1]}, {seconds:.2f} s"
            + ("" if last else "; refining ...") + (f"  \n**{view.note}**" if view.note else ""))
        self.page.mark_point()

    def draw(self):
        view = self.view
        if view is None:
            return
        ds, var = view.ds, self.var.value
        xd, yd = view.dims
        xs, ys = ds[xd].values, ds[yd].values
        shown, planes, limits = plane_image(ds, var)
        self._colour(var, shown, limits)
        dx = (xs[-1] - xs[0]) / max(len(xs) - 1, 1) or 1.0
        dy = (ys[-1] - ys[0]) / max(len(ys) - 1, 1) or 1.0
        self.map_src.data = dict(image=[shown.T], lyapunov=[planes["lyapunov"].T],
                                 period=[planes["period"].T], motion=[planes["motion"].T],
                                 x=[xs[0] - dx / 2], y=[ys[0] - dy / 2],
                                 dw=[xs[-1] - xs[0] + dx], dh=[ys[-1] - ys[0] + dy])
        self.hover.tooltips = [(LABELS[xd], "$x{0.0000}"), (LABELS[yd], "$y{0.0000}"),
                               ("Λ", "@lyapunov{0.0000}"), ("period", "@period"),
                               ("motion", "@motion{custom}")]
        self.fig.xaxis.axis_label, self.fig.yaxis.axis_label = LABELS[xd], LABELS[yd]
        self.fig.title.text = f"parameter plane: {var} (click to pick a point)"
        self.fig.x_range.update(start=xs[0] - dx / 2, end=xs[-1] + dx / 2)
        self.fig.y_range.update(start=ys[0] - dy / 2, end=ys[-1] + dy / 2)

    def _colour(self, var, z, limits):
        """The colour map and bar of `var`; lyapunov: z scaled by :func:`plane_image`,
        the bar labelled with the limits (lo, hi) it was scaled by."""
        cm, bar = self.cmap, self.bar
        ok = z[np.isfinite(z)]
        if var == "lyapunov":
            lo, hi = limits
            cm.update(palette=list(RdBu11), low=-1, high=1)
            ticks = [-1, -0.5, 0, 0.5, 1]
            bar.update(ticker=FixedTicker(ticks=ticks), major_label_overrides={
                t: f"{(t * -lo if t < 0 else t * hi):.3g}" for t in ticks})
        elif var == "period":
            hi = float(ok.max()) if ok.size else 1.0
            cm.update(palette=Turbo256, low=0, high=max(hi, 1.0))
            bar.update(ticker=FixedTicker(ticks=sorted({0, int(hi)})), major_label_overrides={})
        else:
            cm.update(palette=[MOTION_COLORS[m] for m in MOTIONS], low=-0.5,
                      high=len(MOTIONS) - 0.5)
            bar.update(ticker=FixedTicker(ticks=list(range(len(MOTIONS)))),
                       major_label_overrides={i: m for i, m in enumerate(MOTIONS)})

    def _tapped(self, event):
        """A click on the map picks the grid point under it (its values exactly)."""
        view = self.view
        if view is None or event.x is None or event.y is None:
            return
        xd, yd = view.dims
        xs, ys = view.ds[xd].values, view.ds[yd].values
        i, j = np.abs(xs - event.x).argmin(), np.abs(ys - event.y).argmin()
        self.page.set_fields(**{xd: xs[i], yd: ys[j]})

    def mark(self, point):
        if self.view is not None:
            xd, yd = self.view.dims
            self.map_point.data = dict(x=[point.value(xd)], y=[point.value(yd)])
