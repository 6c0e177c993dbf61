"""The explorer's bifurcation diagram (with the exponent under it) and the periodic orbits
drawn over it: two panels."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import panel as pn
from bokeh.events import RangesUpdate
from bokeh.models import ColumnDataSource, HoverTool, LabelSet, LinearColorMapper, Range1d, Span

from ...plots.orbits import special_colour
from . import compute as C
from .base import LABELS, MOTION_COLORS, Panel, empty_image, new_figure

__all__ = ["Diagram", "OrbitsOverlay"]

_BLUES = ["#c6dbef", "#9ecae1", "#6baed6", "#4292c6", "#2171b5", "#08519c", "#08306b"]


def _levels(counts: np.ndarray) -> np.ndarray:
    """Counts per pixel as uint8 levels 1..255 of log(1 + count), 0 where none: a quarter
    of float32's bytes to send to the browser."""
    logs = np.log1p(counts.astype(np.float32))
    top = float(logs.max()) or 1.0
    return np.where(counts > 0, 1 + np.floor(logs / top * 254), 0).astype(np.uint8)


class Diagram(Panel):
    """x_n against the diagram's parameter over ``window``; a drag or pan recomputes the new
    window, ``history`` holds the earlier ones (Back, Reset)."""
    kind = "bifurcation"

    def build(self):
        self.window: C.Window | None = None
        self.history: list[C.Window] = []
        self.bif_x, self.bif_y = Range1d(0, 1), Range1d(0, 1)
        f = new_figure("ss-bif", width=620, height=360, x_range=self.bif_x,
                       y_range=self.bif_y, tools="box_zoom,pan", active_drag="box_zoom",
                       y_axis_label="x_n (breakaway position)",
                       title="bifurcation diagram (drag a box: recomputed there)")
        self.bif_src = ColumnDataSource(empty_image(), name="ss-bif-image")
        # levels 1..255 of log(1 + count); 0 (no point in the pixel) is transparent
        self.bif_map = LinearColorMapper(palette=_BLUES, low=0.5, high=255,
                                         low_color=(0, 0, 0, 0))
        f.image("image", x="x", y="y", dw="dw", dh="dh", source=self.bif_src,
                color_mapper=self.bif_map)
        self.bif_mark = Span(location=0, dimension="height", line_color="#c0392b",
                             line_dash="dashed", line_width=1)
        f.add_layout(self.bif_mark)
        f.on_event(RangesUpdate, self._zoomed)
        self.fig = f
        self.sum_src = ColumnDataSource(dict(p=[], lyapunov=[], period=[], motion=[], color=[]),
                                        name="ss-bif-summary")
        g = new_figure("ss-exp", width=620, height=170, x_range=self.bif_x, tools="",
                       y_axis_label="Λ per iterate")
        g.line("p", "lyapunov", source=self.sum_src, color="#555555", line_width=1)
        dots = g.scatter("p", "lyapunov", source=self.sum_src, color="color", size=3)
        g.add_tools(HoverTool(renderers=[dots], tooltips=[
            ("value", "@p{0.000000}"), ("Λ", "@lyapunov{0.0000}"), ("period", "@period"),
            ("motion", "@motion")]))
        g.add_layout(Span(location=0, dimension="width", line_color="#999999",
                          line_dash="dotted"))
        self.exp_fig = g
        self.back = pn.widgets.Button(name="Back", css_classes=["ss-back"], width=80,
                                      disabled=True)
        self.reset = pn.widgets.Button(name="Reset", css_classes=["ss-reset"], width=80)
        self.back.on_click(self._back)
        self.reset.on_click(self._reset)

    def follow(self, old, point, param):
        """The window for the page's (new) point: a new one for a new parameter or when
        the point left the window (the old one a step back in the history), else the same
        window of the parameter, x_n over its new data range."""
        if self.window is None or self.window.parameter != param:
            self.window, self.history = C.default_window(point, param), []
        elif not self.window.lo <= point.value(param) <= self.window.hi:
            # the point left the window (a click on the map)
            self.history.append(self.window)
            self.window = C.default_window(point, param)
        elif old is not None and point != old:
            self.window = dataclasses.replace(self.window, ylo=None, yhi=None)

    def request(self, *_):
        """The diagram of the window, and the orbits over it."""
        self.submit(C.bifurcation_view, self.page.point, self.window, self.page.n_values)
        self.back.disabled = not self.history
        self.page.panels["orbits"].request()

    def failed(self):
        if self.history:
            self.window = self.history.pop()     # back to the last good window
            self.set_ranges(self.window)

    def _zoomed(self, event):
        """A box zoom or pan in the diagram: recompute that window (unless it is ours)."""
        w = self.window
        new = (event.x0, event.x1, event.y0, event.y1)
        if w is None or self.page.point is None or any(v is None or not math.isfinite(v)
                                                        for v in new):
            return
        if np.allclose(new, (w.lo, w.hi, w.ylo, w.yhi), rtol=1e-9, atol=0):
            return
        try:
            window = C.Window(w.parameter, *new)
        except ValueError as e:
            self.page.message.object = str(e)
            return
        self.history.append(w)
        self.window = window
        self.request()

    def _back(self, *_):
        if self.history:
            self.window = self.history.pop()
            self.page.later(self.set_ranges, self.window)
            self.request()

    def _reset(self, *_):
        if self.page.point is not None:
            self.window = C.default_window(self.page.point, self.page.bif_param.value)
            self.history = []
            self.request()

    def set_ranges(self, w):
        if w.ylo is not None:
            self.bif_x.update(start=w.lo, end=w.hi)
            self.bif_y.update(start=w.ylo, end=w.yhi)

    def show(self, view: C.BifurcationView, seconds):
        w, ds = view.window, view.ds
        self.view = view
        self.window = w
        img = _levels(view.image)
        self.bif_src.data = dict(image=[img], x=[w.lo], y=[w.ylo], dw=[w.hi - w.lo],
                                 dh=[w.yhi - w.ylo], values=[view.values],
                                 points=[int(np.isfinite(ds["x"].values).sum())],
                                 binned=[int(view.image.sum())],
                                 iterates=[view.point.n], seconds=[seconds])
        self.set_ranges(w)
        motion = ds["motion"].values.astype(str)
        self.sum_src.data = dict(p=ds[w.parameter].values, lyapunov=ds["lyapunov"].values,
                                 period=ds["period"].values, motion=motion,
                                 color=[MOTION_COLORS.get(m, "#000000") for m in motion])
        self.fig.xaxis.axis_label = LABELS[w.parameter]
        self.exp_fig.xaxis.axis_label = LABELS[w.parameter]
        kinds, counts = np.unique(motion, return_counts=True)
        self.info.object = (
            f"{LABELS[w.parameter]} in [{w.lo:.6g}, {w.hi:.6g}]: {view.values} values x "
            f"{view.point.n} iterates = {view.values * view.point.n:,} points, "
            f"{seconds:.2f} s; " + ", ".join(f"{k} {c}" for k, c in zip(kinds, counts))
            + (f"  \n**{view.note}**" if view.note else ""))
        self.back.disabled = not self.history
        self.page.mark_point()

    def mark(self, point, parameter):
        self.bif_mark.location = point.value(parameter)


class OrbitsOverlay(Panel):
    """Branches of periodic orbits over the diagram: stable solid, unstable dashed (one
    line per breakaway of each run), special points marked, labelled and hovered; computed
    while the toggle is on, for the point and the diagram's window."""
    kind = "orbits"

    def __init__(self, page, diagram: Diagram):
        self.diagram = diagram
        super().__init__(page)

    def build(self):
        f = self.diagram.fig
        self.orb_src = {stable: ColumnDataSource(dict(xs=[], ys=[], branch=[]),
                                                 name=f"ss-orbits-{name}")
                        for stable, name in ((True, "stable"), (False, "unstable"))}
        for stable, dash in ((True, "solid"), (False, "dashed")):
            f.multi_line("xs", "ys", source=self.orb_src[stable], line_color="#111111",
                         line_width=1.6, line_dash=dash)
        self.orb_special = ColumnDataSource(dict(x=[], y=[], kind=[], value=[], error=[],
                                                 detail=[], branch=[], label=[], color=[]),
                                            name="ss-orbits-special")
        marks = f.scatter("x", "y", source=self.orb_special, marker="circle", size=9,
                          fill_alpha=0, line_color="color", line_width=2)
        f.add_layout(LabelSet(x="x", y="y", text="label", source=self.orb_special,
                              x_offset=5, y_offset=4, text_font_size="9pt",
                              text_color="color"))
        f.add_tools(HoverTool(renderers=[marks], tooltips=[
            ("special point", "@kind"), ("value", "@value{0.0000000000}"),
            ("error", "@error{0.0e}"), ("x", "@y{0.000000}"), ("", "@detail")]))
        self.toggle = pn.widgets.Toggle(name="periodic orbits", value=False, width=130,
                                        css_classes=["ss-orbits-toggle"])
        self.period = pn.widgets.TextInput(name="orbit period p", value="1", width=110,
                                           css_classes=["ss-field-orbit-period"])
        self.toggle.param.watch(self.request, "value")
        self.period.param.watch(self.request, "value")

    def request(self, *_):
        """The periodic orbits of the point over the current window, if the toggle is on."""
        page, window = self.page, self.diagram.window
        page.later(self.clear)
        if not self.toggle.value or page.point is None or window is None:
            self.cancel()
            self.info.object = ""
            return
        try:
            p = C.parse_count("orbit period", self.period.value, 1, C.MAX_ORBIT_PERIOD)
        except ValueError as e:
            page.message.object = str(e)
            self.cancel()
            return
        self.submit(C.orbits_view, page.point, window, p)

    def clear(self):
        for src in (*self.orb_src.values(), self.orb_special):
            src.data = {k: [] for k in src.data}

    failed = clear

    def show(self, view: C.OrbitsView, seconds):
        self.view = view
        lines = C.branch_lines(view)
        for stable, src in self.orb_src.items():
            mine = [ln for ln in lines if ln[1] == stable]
            src.data = dict(xs=[ln[2] for ln in mine], ys=[ln[3] for ln in mine],
                            branch=[ln[0] for ln in mine])
        marks = C.special_marks(view)
        self.orb_special.data = dict(
            x=[m[2] for m in marks], y=[m[3] for m in marks], kind=[m[1] for m in marks],
            value=[m[2] for m in marks], error=[m[4] for m in marks],
            detail=[m[5] for m in marks], branch=[m[0] for m in marks],
            label=[f"{m[1]} {m[2]:.6g}" for m in marks],
            color=[special_colour(m[1]) for m in marks])
        w, stable = view.window, sum(o.stable for o in view.orbits)
        seen = sorted({(m[1], m[2]) for m in marks}, key=lambda m: m[1])
        failed = "".join(f"  \norbit {i}: continuation failed: {e}" for i, e in view.failed)
        self.info.object = (
            f"period-{view.period} orbits at {LABELS[w.parameter]} = "
            f"{view.point.value(w.parameter):.6g}: {len(view.orbits)} ({stable} stable) on "
            f"{len(view.branches)} branches over [{w.lo:.6g}, {w.hi:.6g}]; "
            + (", ".join(f"{k} {v:.10g}" for k, v in seen) or "no special points")
            + f"; {seconds:.2f} s" + failed + (f"  \n**{view.note}**" if view.note else ""))
