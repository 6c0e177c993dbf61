"""The explorer's views of the point's own orbit, and its basin of attraction: two
panels."""

from __future__ import annotations

import math

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, CustomJSHover, HoverTool, LinearColorMapper, Span

from ...plots.basins import attractor_colours
from . import compute as C
from .base import Panel, empty_image, new_figure
from .jobs import LIGHT

__all__ = ["OrbitViews", "Basin"]

STICK = "#e67e22"                 # stick samples in the orbit views


class OrbitViews(Panel):
    """Poincare section, convergence of the exponent, time series and phase portrait of
    the point (stick samples in orange); period, motion and exponent in words."""
    kind = "orbit"
    pool = LIGHT

    def build(self):
        size = dict(width=330, height=270)
        self.sec_src = ColumnDataSource(dict(x=[], v=[]), name="ss-section")
        self.ts_src = ColumnDataSource(dict(t=[], x=[], v=[]), name="ss-series")
        self.stick_src = ColumnDataSource(dict(t=[], x=[], v=[]), name="ss-stick")
        self.run_src = ColumnDataSource(dict(i=[], running=[]), name="ss-running")
        self.numbers = ColumnDataSource(dict(exponent=[], error=[], period=[], motion=[],
                                             map_exponent=[], point=[]),
                                        name="ss-orbit-numbers")
        sec = new_figure("ss-section-fig", title="Poincaré section", x_axis_label="x",
                         y_axis_label="x'", tools="box_zoom,pan,reset", **size)
        sec.scatter("x", "v", source=self.sec_src, size=3, color="#1f3b73")
        ts = new_figure("ss-series-fig", title="time series", x_axis_label="τ",
                        tools="box_zoom,pan,reset", **size)
        ts.line("t", "x", source=self.ts_src, color="#1f3b73", legend_label="x")
        ts.line("t", "v", source=self.ts_src, color="#8e44ad", legend_label="x'")
        ts.scatter("t", "x", source=self.stick_src, size=2, color=STICK, legend_label="stick")
        ts.legend.location = "top_left"
        ph = new_figure("ss-phase-fig", title="phase portrait", x_axis_label="x",
                        y_axis_label="x'", tools="box_zoom,pan,reset", **size)
        ph.line("x", "v", source=self.ts_src, color="#1f3b73")
        ph.scatter("x", "v", source=self.stick_src, size=3, color=STICK)
        ly = new_figure("ss-lyap-fig", title="Lyapunov convergence", x_axis_type="log",
                        x_axis_label="iterates", y_axis_label="Λ", tools="box_zoom,pan,reset",
                        **size)
        ly.line("i", "running", source=self.run_src, color="#1f3b73")
        # the exact numbers, in the page for scripts and tests (a source is sent to the
        # browser only when a renderer holds it)
        ly.scatter("exponent", "error", source=self.numbers, visible=False)
        self.lyap_span = Span(location=0, dimension="width", line_color="#c0392b",
                              line_dash="dashed")
        ly.add_layout(self.lyap_span)
        self.figs = [sec, ly, ts, ph]

    def request(self, *_):
        self.submit(C.orbit_view, self.page.point)

    def show(self, view: C.OrbitView, seconds):
        self.view = view
        traj, st, ex = view.trajectory, view.stuck, view.exponent
        self.sec_src.data = dict(x=view.section.x, v=view.section.v)
        self.ts_src.data = dict(t=traj.t, x=traj.x, v=traj.v)
        self.stick_src.data = dict(t=traj.t[st], x=traj.x[st], v=traj.v[st])
        self.run_src.data = dict(i=np.arange(1, len(ex.running) + 1), running=ex.running)
        self.lyap_span.location = ex.exponent if math.isfinite(ex.exponent) else 0.0
        s = view.summary
        self.numbers.data = dict(exponent=[ex.exponent], error=[ex.error],
                                 period=[view.period], motion=[view.motion],
                                 map_exponent=[float(s["lyapunov"].values[0])],
                                 point=[repr(view.point)])
        fp = int(s["forcing_periods"].values[0])
        stop = f"; stopped: {ex.stop_reason}" if ex.stop_reason else ""
        self.info.object = (
            f"**{view.motion}**, period {view.period}"
            + (f" ({fp} forcing periods)" if view.period else "")
            + f"; Λ = {ex.exponent:.6g} ± {ex.error:.2g} per iterate over {ex.n} iterates"
            f"{stop}; {seconds:.2f} s" + (f"  \n**{view.note}**" if view.note else ""))


class Basin(Panel):
    """The basins of attraction at the point over starts (x0, x'0), one colour per
    attractor (hover and legend name them); computed when the button is pressed."""
    kind = "basin"

    def build(self):
        f = new_figure("ss-basin-fig", title="basins of attraction", x_axis_label="x0",
                       y_axis_label="x'0", tools="box_zoom,pan,reset", width=400, height=320)
        self.basin_src = ColumnDataSource(empty_image(), name="ss-basin-image")
        self.basin_cmap = LinearColorMapper(palette=attractor_colours(0), low=-1.5, high=-0.5)
        img = f.image("image", x="x", y="y", dw="dw", dh="dh", source=self.basin_src,
                      color_mapper=self.basin_cmap)
        self.basin_cat = ColumnDataSource(dict(label=[], name=[], share=[], color=[]),
                                          name="ss-basin-attractors")
        f.scatter("label", "share", source=self.basin_cat, visible=False)  # (sent to the page)
        name = CustomJSHover(args=dict(cat=self.basin_cat), code=(
            "const i = cat.data.label.indexOf(value);"
            " return i < 0 ? 'unresolved' : cat.data.name[i];"))
        f.add_tools(HoverTool(renderers=[img], formatters={"@image": name}, tooltips=[
            ("x0", "$x{0.000}"), ("x'0", "$y{0.000}"), ("attractor", "@image{custom}")]))
        self.basin_start = ColumnDataSource(dict(x=[], y=[]), name="ss-basin-start")
        f.scatter("x", "y", source=self.basin_start, marker="circle_cross", size=14,
                  fill_alpha=0, line_color="#000000", line_width=2)
        self.fig = f
        self.legend = pn.pane.HTML("", css_classes=["ss-basin-legend"], width=400)
        self.info.width = 400
        self.side = pn.widgets.TextInput(name="basin starts per axis",
                                         value=str(C.BASIN_SIDE), width=110,
                                         css_classes=["ss-field-basin-side"])
        self.button = pn.widgets.Button(name="basin", width=80,
                                        css_classes=["ss-basin-button"])
        self.button.on_click(self.request)

    def request(self, *_):
        try:
            side = C.parse_count("basin starts per axis", self.side.value, 2,
                                 C.LIMITS.grid)
        except ValueError as e:
            self.page.message.object = str(e)
            return
        if self.page.point is not None:
            self.submit(C.basin_view, self.page.point, side)

    def forget(self):
        """A new point: its basin is not the old one's."""
        self.cancel()
        self.info.object = "press **basin** to compute the basin of this point"
        self.page.later(self.clear)

    def clear(self):
        for src in (self.basin_src, self.basin_cat, self.basin_start):
            src.data = {k: [] for k in src.data}
        self.legend.object = ""

    failed = clear

    def show(self, view: C.BasinView, seconds):
        self.view = view
        ds, cat = view.ds, view.attractors
        xs, vs = ds["x0"].values, ds["v0"].values
        dx, dv = xs[1] - xs[0], vs[1] - vs[0]
        self.basin_src.data = dict(image=[ds["attractor"].values.T.astype(float)],
                                   x=[xs[0] - dx / 2], y=[vs[0] - dv / 2],
                                   dw=[xs[-1] - xs[0] + dx], dh=[vs[-1] - vs[0] + dv])
        colours = attractor_colours(len(cat))
        self.basin_cmap.update(palette=colours, low=-1.5, high=len(cat) - 0.5)
        self.basin_cat.data = dict(label=[a["label"] for a in cat], name=[a["name"] for a in cat],
                                   share=[a["share"] for a in cat],
                                   color=[colours[a["label"] + 1] for a in cat])
        pt = view.point
        self.basin_start.data = dict(x=[pt.x0], y=[pt.osc.xv if pt.v0 is None else pt.v0])
        unresolved = float(ds.attrs["unresolved"])
        rows = [(colours[a["label"] + 1], a["name"], a["share"]) for a in cat]
        if unresolved > 0:
            rows.append((colours[0], "unresolved", unresolved))
        self.legend.object = "<br>".join(
            f'<span style="color:{c}">&#9632;</span> {n} ({s:.1%})' for c, n, s in rows)
        entropy = (f"; S_b = {ds.attrs['basin_entropy']:.3f}" if "basin_entropy" in ds.attrs
                   else "")
        self.info.object = (
            f"{len(cat)} attractors over {view.side} x {view.side} starts (x0, x'0) at "
            f"τ0 = {pt.t0:g}, n = {pt.n}, transient = {pt.transient}{entropy}; "
            f"{seconds:.2f} s" + (f"  \n**{view.note}**" if view.note else ""))
