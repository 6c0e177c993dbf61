"""The explorer's page: HoloViz Panel around Bokeh figures, one :class:`Explorer` per page.

    parameter plane   image of lyapunov / period / motion; hover shows the values, a click
                      picks the two parameters (snapped to the grid point shown)
    bifurcation       density image of x_n against the chosen parameter; a drag (box zoom)
                      or pan recomputes the new window at full point count; back / reset
                      walk the history; the exponent per value under it (hover: period,
                      motion); "periodic orbits" overlays the branches of the period-p
                      orbits at the point, continued across the window (stable solid,
                      unstable dashed, special points marked and labelled)
    orbit             Poincare section, convergence of the exponent, time series and phase
                      portrait (stick samples in orange), period and motion in words;
                      "basin" computes the basins of attraction at the point over starts
                      (x0, x'0), one colour per attractor (hover and legend name them)
    export            the chosen view as PNG, NetCDF and Python snippet

Every computation runs in :mod:`.jobs` workers; results come back to the page through the
event loop (never the document from a worker thread), then the document's next-tick
callback.  Elements that tests (and users' scripts) find carry stable
CSS classes (``ss-...``) and Bokeh model names (``ss-...``).
"""

from __future__ import annotations

import dataclasses
import math
from contextlib import contextmanager
from functools import partial

import numpy as np
import panel as pn
from bokeh.events import RangesUpdate, Tap
from bokeh.models import (
    ColorBar,
    ColumnDataSource,
    CustomJSHover,
    FixedTicker,
    HoverTool,
    LabelSet,
    LinearColorMapper,
    Range1d,
    Span,
)
from bokeh.palettes import Category10, RdBu11, Turbo256, Viridis256
from bokeh.plotting import figure

from ...analysis.classify import MOTIONS
from ...plots.basins import attractor_colours
from ...plots.maps import _limit
from . import compute as C
from . import export
from .jobs import HEAVY, LIGHT, Latest

__all__ = ["Explorer", "make_page"]

MOTION_COLORS = dict(zip(MOTIONS, Category10[10]))
STICK = "#e67e22"                 # stick samples in the orbit views
_BLUES = ["#c6dbef", "#9ecae1", "#6baed6", "#4292c6", "#2171b5", "#08519c", "#08306b"]
_FIG = dict(toolbar_location="above", background_fill_color="#fbfbfb")
#: colours of the special points of a branch (as stickslip.plots.orbits.SPECIAL_MARKS)
SPECIAL_COLORS = {"fold": "#d62728", "period-doubling": "#9467bd"}
GRAZING_COLOR = "#ff7f0e"


def _figure(name: str, **kw):
    """A Bokeh figure named `name`, with `name` as CSS class too (tests find it so)."""
    return figure(name=name, css_classes=[name], **_FIG, **kw)
_LABELS = {"eta": "η", "u0": "u0", "lam": "λ", "xfk": "x_fk", "xfs": "x_fs", "xv": "x_v",
           "M": "M", "N": "N", "n": "n", "transient": "transient", "x0": "x0",
           "v0": "v0 (empty: stuck)", "t0": "t0", "phase": "section phase φ"}


def _empty_image() -> dict:
    return dict(image=[], x=[], y=[], dw=[], dh=[])


def _levels(counts: np.ndarray) -> np.ndarray:
    """Counts per pixel as uint8 levels 1..255 of log(1 + count), 0 where none: a quarter
    of float32's bytes to send to the browser."""
    logs = np.log1p(counts.astype(np.float32))
    top = float(logs.max()) or 1.0
    return np.where(counts > 0, 1 + np.floor(logs / top * 254), 0).astype(np.uint8)


class Explorer:
    """One page: its widgets, figures, current point, diagram window and history."""

    def __init__(self, fields: dict | None = None, store=None):
        from tornado.ioloop import IOLoop
        self.doc = pn.state.curdoc
        self.loop = IOLoop.current()          # the server's event loop (built on it)
        self.store = store
        self.point: C.Point | None = None
        self.window: C.Window | None = None
        self.history: list[C.Window] = []
        self.views: dict = {}
        self.n_values: int | None = None
        self._plane_key = None
        self._quiet = False
        self.jobs = {k: Latest(pool, partial(self._deliver, k)) for k, pool in
                     (("bifurcation", HEAVY), ("plane", HEAVY), ("orbit", LIGHT),
                      ("orbits", HEAVY), ("basin", HEAVY))}
        pn.state.on_session_destroyed(self._closed)
        self._controls(dict(C.DEFAULTS, **(fields or {})))
        self._bifurcation_figures()
        self._plane_figure()
        self._orbit_figures()
        self._basin_figure()
        self._export_controls()
        self.layout = self._layout()
        self.apply()

    # -- results come back ---------------------------------------------------------------
    def _closed(self, session_context):
        """The page was closed: drop its waiting work and the map's next levels."""
        for job in self.jobs.values():
            job.cancel()

    def _later(self, fn, *args):
        """Run fn on the event loop with the document locked: Bokeh models may be changed
        only so from a widget's callback (Panel runs those unlocked)."""
        self.doc.add_next_tick_callback(partial(fn, *args))

    def _deliver(self, kind, outcome):
        """(In a worker thread.)  Hand the outcome to the event loop, which passes it on to
        the document: never the document itself from here.  Panel holds the document
        ("combine") while it runs a callback, and Bokeh queues a callback added meanwhile
        in the held events; unhold() in the loop's thread swaps that list for a new one
        without a lock, so a callback added from another thread at that moment landed in
        the new list and was never run: the view waited for its result for ever (the
        flaky browser tests of issue 19, item 16).  The loop's add_callback is
        thread-safe."""
        self.loop.add_callback(self._hand_over, kind, outcome)

    def _hand_over(self, kind, outcome):
        """(On the event loop.)  The outcome to the document, with its lock held."""
        try:
            self.doc.add_next_tick_callback(partial(self._arrived, kind, outcome))
        except RuntimeError:                 # the page was closed meanwhile
            pass

    def _arrived(self, kind, outcome):
        if outcome.ticket != self.jobs[kind].newest:
            return                                   # superseded while on its way
        if outcome.error is not None:
            self.message.object = f"**{kind}:** {outcome.error}"
            self.info[kind].object = f"{kind}: failed ({outcome.error})"
            if kind == "bifurcation" and self.history:
                self.window = self.history.pop()     # back to the last good window
                self._set_ranges(self.window)
            if kind in ("orbits", "basin"):
                getattr(self, f"_clear_{kind}")()
            return
        getattr(self, f"_show_{kind}")(outcome.value, outcome.seconds)
        if kind != "plane":                            # (a plane may be one block of it)
            self.views[kind] = outcome.value
        self._update_snippet()

    # -- controls ------------------------------------------------------------------------
    def _controls(self, fields):
        self.inputs = {k: pn.widgets.TextInput(name=_LABELS[k], value=str(fields[k]),
                                               width=110, css_classes=[f"ss-field-{k}"])
                       for k in C.FIELDS}
        self.points = pn.widgets.TextInput(name="values per diagram", value="1000", width=110,
                                           css_classes=["ss-field-points"])
        self.bif_param = pn.widgets.Select(name="diagram along", options=list(C.SWEEPABLE),
                                           value="eta", width=110, css_classes=["ss-bif-param"])
        self.map_var = pn.widgets.Select(name="map shows", options=list(C.PLANE_VARIABLES),
                                         value="lyapunov", width=110, css_classes=["ss-map-var"])
        self.map_axes = [pn.widgets.Select(name=f"map {a} axis", options=list(C.SWEEPABLE),
                                           value=v, width=110, css_classes=[f"ss-map-{a}"])
                         for a, v in (("x", "eta"), ("y", "u0"))]
        self.map_range = [pn.widgets.TextInput(name=f"map {a} {e}", value="", width=110,
                                               css_classes=[f"ss-map-{a}{e}"])
                          for a in "xy" for e in ("lo", "hi")]
        for w in [*self.inputs.values(), self.points, *self.map_range]:
            w.param.watch(self.apply, "value")
        for i, w in enumerate(self.map_axes):
            w.param.watch(partial(self._new_axis, i), "value")
        self.bif_param.param.watch(self._new_parameter, "value")
        self.map_var.param.watch(lambda e: self._later(self._draw_plane), "value")
        self.message = pn.pane.Markdown("", css_classes=["ss-message"], width=900,
                                        styles={"color": "#b03a2e"})
        self.info = {k: pn.pane.Markdown("", css_classes=[f"ss-{k}-info"], width=620)
                     for k in ("bifurcation", "plane", "orbit", "orbits", "basin")}
        self.orbits_on = pn.widgets.Toggle(name="periodic orbits", value=False, width=130,
                                           css_classes=["ss-orbits-toggle"])
        self.orbit_period = pn.widgets.TextInput(name="orbit period p", value="1", width=110,
                                                 css_classes=["ss-field-orbit-period"])
        self.orbits_on.param.watch(self._request_orbits, "value")
        self.orbit_period.param.watch(self._request_orbits, "value")
        self.basin_side = pn.widgets.TextInput(name="basin starts per axis",
                                               value=str(C.BASIN_SIDE), width=110,
                                               css_classes=["ss-field-basin-side"])
        self.basin_button = pn.widgets.Button(name="basin", width=80,
                                              css_classes=["ss-basin-button"])
        self.basin_button.on_click(self._request_basin)
        self.back = pn.widgets.Button(name="Back", css_classes=["ss-back"], width=80,
                                      disabled=True)
        self.reset = pn.widgets.Button(name="Reset", css_classes=["ss-reset"], width=80)
        self.back.on_click(self._back)
        self.reset.on_click(self._reset)

    @contextmanager
    def _quietly(self):
        """Set widgets without applying each change (apply once after)."""
        self._quiet = True
        try:
            yield
        finally:
            self._quiet = False

    def _new_axis(self, i, event):
        """Another parameter on a map axis: its range starts around the point again."""
        with self._quietly():
            for w in self.map_range[2 * i:2 * i + 2]:
                w.value = ""
        self.apply()

    def _fields(self) -> dict:
        return {k: w.value for k, w in self.inputs.items()}

    def apply(self, *_):
        """Read every control; show the first error, or recompute what changed."""
        if self._quiet:
            return
        try:
            point = C.parse_point(self._fields())
            points = C.parse_count("values per diagram", self.points.value, 2, C.LIMITS.points)
            plane = None if self.store else self._plane_request(point)
        except ValueError as e:
            self.message.object = str(e)
            return
        self.message.object = ""
        param = self.bif_param.value
        same = (point, points, param) == (self.point, self.n_values,
                                          getattr(self.window, "parameter", None))
        old, self.point, self.n_values = self.point, point, points
        if not same:                           # (not again on Enter in an unchanged field)
            self._new_point(old, param)
        if plane is not None and plane != self._plane_key:
            self._plane_key = plane
            self._refine_plane(0)

    def _new_point(self, old, param):
        """The diagram's window for the (new) point, and every view of it recomputed."""
        point = self.point
        if self.window is None or self.window.parameter != param:
            self.window, self.history = C.default_window(point, param), []
        elif not self.window.lo <= point.value(param) <= self.window.hi:
            # the point left the window (a click on the map): a window around it, the old
            # one a step back in the history
            self.history.append(self.window)
            self.window = C.default_window(point, param)
        elif old is not None and point != old:
            # another point: the same window of the parameter, x_n over its new data range
            self.window = dataclasses.replace(self.window, ylo=None, yhi=None)
        self._request_bifurcation()
        self._request("orbit", C.orbit_view, point)
        self.jobs["basin"].cancel()                 # the basin is of the old point
        self.info["basin"].object = "press **basin** to compute the basin of this point"
        self._later(self._clear_basin)
        self._later(self._mark_point)

    def _request(self, kind, fn, *args):
        self.info[kind].object = f"computing {kind} ..."
        self.jobs[kind].submit(fn, *args)

    def _set_fields(self, **values):
        """Set some fields at once and apply them once."""
        with self._quietly():
            for k, v in values.items():
                self.inputs[k].value = repr(float(v))
        self.apply()

    # -- bifurcation diagram -------------------------------------------------------------
    def _bifurcation_figures(self):
        self.bif_x, self.bif_y = Range1d(0, 1), Range1d(0, 1)
        f = _figure("ss-bif", width=620, height=360, x_range=self.bif_x,
                    y_range=self.bif_y, tools="box_zoom,pan", active_drag="box_zoom",
                    y_axis_label="x_n (breakaway position)",
                    title="bifurcation diagram (drag a box: recomputed there)")
        self.bif_src = ColumnDataSource(_empty_image(), name="ss-bif-image")
        # levels 1..255 of log(1 + count); 0 (no point in the pixel) is transparent
        self.bif_map = LinearColorMapper(palette=_BLUES, low=0.5, high=255,
                                         low_color=(0, 0, 0, 0))
        f.image("image", x="x", y="y", dw="dw", dh="dh", source=self.bif_src,
                color_mapper=self.bif_map)
        self.bif_mark = Span(location=0, dimension="height", line_color="#c0392b",
                             line_dash="dashed", line_width=1)
        f.add_layout(self.bif_mark)
        f.on_event(RangesUpdate, self._zoomed)
        self.bif_fig = f
        self._orbits_overlay(f)
        self.sum_src = ColumnDataSource(dict(p=[], lyapunov=[], period=[], motion=[], color=[]),
                                        name="ss-bif-summary")
        g = _figure("ss-exp", width=620, height=170, x_range=self.bif_x, tools="",
                    y_axis_label="Λ per iterate")
        g.line("p", "lyapunov", source=self.sum_src, color="#555555", line_width=1)
        dots = g.scatter("p", "lyapunov", source=self.sum_src, color="color", size=3)
        g.add_tools(HoverTool(renderers=[dots], tooltips=[
            ("value", "@p{0.000000}"), ("Λ", "@lyapunov{0.0000}"), ("period", "@period"),
            ("motion", "@motion")]))
        g.add_layout(Span(location=0, dimension="width", line_color="#999999",
                          line_dash="dotted"))
        self.exp_fig = g

    def _orbits_overlay(self, f):
        """Branches of periodic orbits over the diagram: stable solid, unstable dashed (one
        line per breakaway of each run), special points marked, labelled and hovered."""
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

    def _request_orbits(self, *_):
        """The periodic orbits of the point over the current window, if the toggle is on."""
        self._later(self._clear_orbits)
        if not self.orbits_on.value or self.point is None or self.window is None:
            self.jobs["orbits"].cancel()
            self.info["orbits"].object = ""
            return
        try:
            p = C.parse_count("orbit period", self.orbit_period.value, 1, C.MAX_ORBIT_PERIOD)
        except ValueError as e:
            self.message.object = str(e)
            self.jobs["orbits"].cancel()
            return
        self._request("orbits", C.orbits_view, self.point, self.window, p)

    def _clear_orbits(self):
        for src in (*self.orb_src.values(), self.orb_special):
            src.data = {k: [] for k in src.data}

    def _show_orbits(self, view: C.OrbitsView, seconds):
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
            color=[SPECIAL_COLORS.get(m[1], GRAZING_COLOR) for m in marks])
        w, stable = view.window, sum(o.stable for o in view.orbits)
        seen = sorted({(m[1], m[2]) for m in marks}, key=lambda m: m[1])
        failed = "".join(f"  \norbit {i}: continuation failed: {e}" for i, e in view.failed)
        self.info["orbits"].object = (
            f"period-{view.period} orbits at {_LABELS[w.parameter]} = "
            f"{view.point.value(w.parameter):.6g}: {len(view.orbits)} ({stable} stable) on "
            f"{len(view.branches)} branches over [{w.lo:.6g}, {w.hi:.6g}]; "
            + (", ".join(f"{k} {v:.10g}" for k, v in seen) or "no special points")
            + f"; {seconds:.2f} s" + failed + (f"  \n**{view.note}**" if view.note else ""))

    def _new_parameter(self, event):
        self.window, self.point = None, None       # a new diagram: recompute everything
        self.apply()

    def _request_bifurcation(self):
        self._request("bifurcation", C.bifurcation_view, self.point, self.window,
                      self.n_values)
        self.back.disabled = not self.history
        self._request_orbits()

    def _zoomed(self, event):
        """A box zoom or pan in the diagram: recompute that window (unless it is ours)."""
        w = self.window
        new = (event.x0, event.x1, event.y0, event.y1)
        if w is None or self.point is None or any(v is None or not math.isfinite(v)
                                                   for v in new):
            return
        if np.allclose(new, (w.lo, w.hi, w.ylo, w.yhi), rtol=1e-9, atol=0):
            return
        try:
            window = C.Window(w.parameter, *new)
        except ValueError as e:
            self.message.object = str(e)
            return
        self.history.append(w)
        self.window = window
        self._request_bifurcation()

    def _back(self, *_):
        if self.history:
            self.window = self.history.pop()
            self._later(self._set_ranges, self.window)
            self._request_bifurcation()

    def _reset(self, *_):
        if self.point is not None:
            self.window, self.history = C.default_window(self.point, self.bif_param.value), []
            self._request_bifurcation()

    def _set_ranges(self, w):
        if w.ylo is not None:
            self.bif_x.update(start=w.lo, end=w.hi)
            self.bif_y.update(start=w.ylo, end=w.yhi)

    def _show_bifurcation(self, view: C.BifurcationView, seconds):
        w, ds = view.window, view.ds
        self.window = w
        img = _levels(view.image)
        self.bif_src.data = dict(image=[img], x=[w.lo], y=[w.ylo], dw=[w.hi - w.lo],
                                 dh=[w.yhi - w.ylo], values=[view.values],
                                 points=[int(np.isfinite(ds["x"].values).sum())],
                                 binned=[int(view.image.sum())],
                                 iterates=[view.point.n], seconds=[seconds])
        self._set_ranges(w)
        motion = ds["motion"].values.astype(str)
        self.sum_src.data = dict(p=ds[w.parameter].values, lyapunov=ds["lyapunov"].values,
                                 period=ds["period"].values, motion=motion,
                                 color=[MOTION_COLORS.get(m, "#000000") for m in motion])
        self.bif_fig.xaxis.axis_label = _LABELS[w.parameter]
        self.exp_fig.xaxis.axis_label = _LABELS[w.parameter]
        kinds, counts = np.unique(motion, return_counts=True)
        self.info["bifurcation"].object = (
            f"{_LABELS[w.parameter]} in [{w.lo:.6g}, {w.hi:.6g}]: {view.values} values x "
            f"{view.point.n} iterates = {view.values * view.point.n:,} points, "
            f"{seconds:.2f} s; " + ", ".join(f"{k} {c}" for k, c in zip(kinds, counts))
            + (f"  \n**{view.note}**" if view.note else ""))
        self.back.disabled = not self.history
        self._mark_point()

    def _mark_point(self):
        if self.point is not None:
            self.bif_mark.location = self.point.value(self.bif_param.value)
            if self.views.get("plane") is not None:
                xd, yd = self.views["plane"].dims
                self.map_point.data = dict(x=[self.point.value(xd)], y=[self.point.value(yd)])

    # -- parameter plane -----------------------------------------------------------------
    def _plane_figure(self):
        f = _figure("ss-map", width=500, height=420, tools="tap,box_zoom,reset")
        self.map_src = ColumnDataSource(dict(_empty_image(), lyapunov=[], period=[],
                                             motion=[]), name="ss-map-image")
        self.map_cmap = LinearColorMapper(palette=Viridis256, low=0, high=1,
                                          nan_color="#d9d9d9")
        img = f.image("image", x="x", y="y", dw="dw", dh="dh", source=self.map_src,
                      color_mapper=self.map_cmap)
        motion = CustomJSHover(code=f"return {list(MOTIONS)!r}[value] ?? 'not computed'")
        self.map_hover = HoverTool(renderers=[img], formatters={"@motion": motion})
        f.add_tools(self.map_hover)
        self.map_bar = ColorBar(color_mapper=self.map_cmap, width=10)
        f.add_layout(self.map_bar, "right")
        self.map_point = ColumnDataSource(dict(x=[], y=[]), name="ss-map-point")
        f.scatter("x", "y", source=self.map_point, marker="circle_cross", size=14,
                  fill_alpha=0, line_color="#000000", line_width=2)
        f.on_event(Tap, self._tapped)
        self.map_fig = f

    def _plane_request(self, point):
        """What the live plane depends on (None: nothing to compute); ValueError if bad."""
        (xd, yd) = (a.value for a in self.map_axes)
        if xd == yd:
            raise ValueError("map x axis and map y axis must be two different parameters")
        for dim, (lo_w, hi_w) in ((xd, self.map_range[:2]), (yd, self.map_range[2:])):
            if not lo_w.value.strip():       # a new axis: the default range around the point
                w = C.default_window(point, dim, width=0.25)
                with self._quietly():
                    lo_w.value, hi_w.value = f"{w.lo:.6g}", f"{w.hi:.6g}"
        xr_, yr_ = (C.parse_range(f"map {a} range", lo.value, hi.value)
                    for a, (lo, hi) in (("x", self.map_range[:2]), ("y", self.map_range[2:])))
        fixed = {k: v for k, v in point.osc.params().items() if k not in (xd, yd)}
        return (xd, yd, xr_, yr_, tuple(sorted(fixed.items())), point.n, point.transient,
                tuple(point.start.items()))

    def _refine_plane(self, level):
        """Compute the live plane at grid level `level`, block of rows after block (the
        next level follows, unless a new request came first)."""
        xd, yd, (x0, x1), (y0, y1) = self._plane_key[:4]
        levels, note = C.grid_levels(self.point)
        nx, ny = levels[level]
        xs = np.linspace(x0, x1, nx)
        self._plane_todo = dict(level=level, last=level == len(levels) - 1, xs=xs,
                                blocks=C.plane_blocks(self.point, xs, np.linspace(y0, y1, ny)),
                                parts=[], note=note if level == len(levels) - 1 else "")
        self._next_block()

    def _next_block(self):
        todo = self._plane_todo
        xd, yd = self._plane_key[:2]
        ys = todo["blocks"][len(todo["parts"])]
        self._request("plane", C.plane_view, self.point, xd, todo["xs"], yd, ys)
        self.info["plane"].object = (f"computing the map {len(todo['xs'])} x "
                                     f"{sum(map(len, todo['blocks']))}: "
                                     f"{len(todo['parts'])}/{len(todo['blocks'])} blocks")

    def load_store(self):
        self._plane_todo = None
        self._request("plane", C.store_plane_view, self.store)

    def _show_plane(self, part: C.PlaneView, seconds):
        todo = self._plane_todo
        if todo is None:                               # a store: the whole plane at once
            self._draw_finished_plane(part, seconds, last=True)
            return
        todo["parts"].append(part)
        todo["seconds"] = todo.get("seconds", 0.0) + seconds
        if len(todo["parts"]) < len(todo["blocks"]):
            self._next_block()
            return
        view = C.join_planes(todo["parts"], todo["note"])
        self._draw_finished_plane(view, todo["seconds"], todo["last"])
        if not todo["last"]:
            self._refine_plane(todo["level"] + 1)

    def _draw_finished_plane(self, view: C.PlaneView, seconds, last):
        self.views["plane"] = view
        self._draw_plane()
        shape = view.ds["lyapunov"].shape
        self.info["plane"].object = (
            f"{view.source} map {shape[0]} x {shape[1]}, {seconds:.2f} s"
            + ("" if last else "; refining ...") + (f"  \n**{view.note}**" if view.note else ""))
        self._mark_point()

    def _draw_plane(self):
        view = self.views.get("plane")
        if view is None:
            return
        ds, var = view.ds, self.map_var.value
        xd, yd = view.dims
        xs, ys = ds[xd].values, ds[yd].values
        codes = np.vectorize(lambda m: MOTIONS.index(m) if m in MOTIONS else -1,
                             otypes=[float])(ds["motion"].values.astype(str))
        planes = {"lyapunov": ds["lyapunov"].values.astype(float),
                  "period": ds["period"].values.astype(float), "motion": codes}
        shown = planes[var].copy()
        if var == "lyapunov":
            shown = self._two_sided(shown)
        shown[planes["motion"] < 0] = np.nan
        self._color_plane(var, shown)
        dx = (xs[-1] - xs[0]) / max(len(xs) - 1, 1) or 1.0
        dy = (ys[-1] - ys[0]) / max(len(ys) - 1, 1) or 1.0
        self.map_src.data = dict(image=[shown.T], lyapunov=[planes["lyapunov"].T],
                                 period=[planes["period"].T], motion=[codes.T],
                                 x=[xs[0] - dx / 2], y=[ys[0] - dy / 2],
                                 dw=[xs[-1] - xs[0] + dx], dh=[ys[-1] - ys[0] + dy])
        self.map_hover.tooltips = [(_LABELS[xd], "$x{0.0000}"), (_LABELS[yd], "$y{0.0000}"),
                                   ("Λ", "@lyapunov{0.0000}"), ("period", "@period"),
                                   ("motion", "@motion{custom}")]
        self.map_fig.xaxis.axis_label, self.map_fig.yaxis.axis_label = _LABELS[xd], _LABELS[yd]
        self.map_fig.title.text = f"parameter plane: {var} (click to pick a point)"
        self.map_fig.x_range.update(start=xs[0] - dx / 2, end=xs[-1] + dx / 2)
        self.map_fig.y_range.update(start=ys[0] - dy / 2, end=ys[-1] + dy / 2)

    def _two_sided(self, z):
        """A scaled to [-1, 1], each side by its 99th percentile of |A| (as
        :func:`stickslip.plots.plot_map`): chaos (A ~ 0.05) stays visible beside strongly
        contracting orbits (A ~ -1)."""
        lo, hi = _limit(z, -1), _limit(z, +1)
        self._lyap_limits = (lo, hi)
        with np.errstate(invalid="ignore"):
            return np.clip(np.where(z < 0, -z / lo, z / hi), -1, 1)

    def _color_plane(self, var, z):
        cm, bar = self.map_cmap, self.map_bar
        ok = z[np.isfinite(z)]
        if var == "lyapunov":                # z was scaled to [-1, 1] by _two_sided
            lo, hi = self._lyap_limits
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
        view = self.views.get("plane")
        if view is None or event.x is None or event.y is None:
            return
        xd, yd = view.dims
        xs, ys = view.ds[xd].values, view.ds[yd].values
        i, j = np.abs(xs - event.x).argmin(), np.abs(ys - event.y).argmin()
        self._set_fields(**{xd: xs[i], yd: ys[j]})

    # -- orbit views ---------------------------------------------------------------------
    def _orbit_figures(self):
        size = dict(width=330, height=270)
        self.sec_src = ColumnDataSource(dict(x=[], v=[]), name="ss-section")
        self.ts_src = ColumnDataSource(dict(t=[], x=[], v=[]), name="ss-series")
        self.stick_src = ColumnDataSource(dict(t=[], x=[], v=[]), name="ss-stick")
        self.run_src = ColumnDataSource(dict(i=[], running=[]), name="ss-running")
        self.numbers = ColumnDataSource(dict(exponent=[], error=[], period=[], motion=[],
                                             map_exponent=[], point=[]),
                                        name="ss-orbit-numbers")
        sec = _figure("ss-section-fig", title="Poincaré section", x_axis_label="x",
                      y_axis_label="x'", tools="box_zoom,pan,reset", **size)
        sec.scatter("x", "v", source=self.sec_src, size=3, color="#1f3b73")
        ts = _figure("ss-series-fig", title="time series", x_axis_label="τ",
                     tools="box_zoom,pan,reset", **size)
        ts.line("t", "x", source=self.ts_src, color="#1f3b73", legend_label="x")
        ts.line("t", "v", source=self.ts_src, color="#8e44ad", legend_label="x'")
        ts.scatter("t", "x", source=self.stick_src, size=2, color=STICK, legend_label="stick")
        ts.legend.location = "top_left"
        ph = _figure("ss-phase-fig", title="phase portrait", x_axis_label="x",
                     y_axis_label="x'", tools="box_zoom,pan,reset", **size)
        ph.line("x", "v", source=self.ts_src, color="#1f3b73")
        ph.scatter("x", "v", source=self.stick_src, size=3, color=STICK)
        ly = _figure("ss-lyap-fig", title="Lyapunov convergence", x_axis_type="log",
                     x_axis_label="iterates", y_axis_label="Λ", tools="box_zoom,pan,reset",
                     **size)
        ly.line("i", "running", source=self.run_src, color="#1f3b73")
        # the exact numbers, in the page for scripts and tests (a source is sent to the
        # browser only when a renderer holds it)
        ly.scatter("exponent", "error", source=self.numbers, visible=False)
        self.lyap_span = Span(location=0, dimension="width", line_color="#c0392b",
                              line_dash="dashed")
        ly.add_layout(self.lyap_span)
        self.orbit_figs = [sec, ly, ts, ph]

    def _show_orbit(self, view: C.OrbitView, seconds):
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
        self.info["orbit"].object = (
            f"**{view.motion}**, period {view.period}"
            + (f" ({fp} forcing periods)" if view.period else "")
            + f"; Λ = {ex.exponent:.6g} ± {ex.error:.2g} per iterate over {ex.n} iterates"
            f"{stop}; {seconds:.2f} s" + (f"  \n**{view.note}**" if view.note else ""))

    # -- the basin of the point ---------------------------------------------------------
    def _basin_figure(self):
        f = _figure("ss-basin-fig", title="basins of attraction", x_axis_label="x0",
                    y_axis_label="x'0", tools="box_zoom,pan,reset", width=400, height=320)
        self.basin_src = ColumnDataSource(_empty_image(), name="ss-basin-image")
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
        self.basin_fig = f
        self.basin_legend = pn.pane.HTML("", css_classes=["ss-basin-legend"], width=400)
        self.info["basin"].width = 400

    def _request_basin(self, *_):
        try:
            side = C.parse_count("basin starts per axis", self.basin_side.value, 2,
                                 C.LIMITS.grid)
        except ValueError as e:
            self.message.object = str(e)
            return
        if self.point is not None:
            self._request("basin", C.basin_view, self.point, side)

    def _clear_basin(self):
        for src in (self.basin_src, self.basin_cat, self.basin_start):
            src.data = {k: [] for k in src.data}
        self.basin_legend.object = ""

    def _show_basin(self, view: C.BasinView, seconds):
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
        self.basin_legend.object = "<br>".join(
            f'<span style="color:{c}">&#9632;</span> {n} ({s:.1%})' for c, n, s in rows)
        entropy = (f"; S_b = {ds.attrs['basin_entropy']:.3f}" if "basin_entropy" in ds.attrs
                   else "")
        self.info["basin"].object = (
            f"{len(cat)} attractors over {view.side} x {view.side} starts (x0, x'0) at "
            f"τ0 = {pt.t0:g}, n = {pt.n}, transient = {pt.transient}{entropy}; "
            f"{seconds:.2f} s" + (f"  \n**{view.note}**" if view.note else ""))

    # -- export --------------------------------------------------------------------------
    def _export_controls(self):
        self.export_view = pn.widgets.Select(name="export", options=["bifurcation", "orbit",
                                                                     "plane"],
                                             value="bifurcation", width=130,
                                             css_classes=["ss-export-view"])
        self.downloads = {
            kind: pn.widgets.FileDownload(callback=partial(self._export, kind),
                                          filename=f"bifurcation.{ext}", label=label,
                                          button_type="default", width=120,
                                          css_classes=[f"ss-export-{kind}"])
            for kind, ext, label in (("png", "png", "PNG"), ("netcdf", "nc", "NetCDF"),
                                     ("python", "py", "Python"))}
        self.code = pn.pane.Markdown("", css_classes=["ss-snippet"], width=900)
        self.export_view.param.watch(lambda e: self._update_snippet(), "value")

    def _export(self, kind):
        import io
        view = self.views.get(self.export_view.value)
        if view is None:
            self.message.object = f"nothing to export yet: the {self.export_view.value} " \
                                  "view is still being computed"
            return None
        make = {"png": export.png, "netcdf": export.netcdf,
                "python": lambda v: export.snippet(v).encode()}[kind]
        return io.BytesIO(make(view))

    def _update_snippet(self):
        view = self.views.get(self.export_view.value)
        stem = self.export_view.value
        for kind, ext in (("png", "png"), ("netcdf", "nc"), ("python", "py")):
            self.downloads[kind].filename = f"{stem}.{ext}"
        self.code.object = ("```python\n" + export.snippet(view) + "```") if view else ""

    # -- the page ------------------------------------------------------------------------
    def _layout(self):
        side = pn.Column("### point", *self.inputs.values(), "### diagram", self.bif_param,
                         self.points, "### map", self.map_var,
                         *([] if self.store else [*self.map_axes, *self.map_range]),
                         width=140, css_classes=["ss-controls"])
        bif = pn.Column(pn.pane.Bokeh(self.bif_fig), pn.pane.Bokeh(self.exp_fig),
                        pn.Row(self.back, self.reset, self.orbits_on, self.orbit_period),
                        self.info["bifurcation"], self.info["orbits"])
        plane = pn.Column(pn.pane.Bokeh(self.map_fig), self.info["plane"])
        basin = pn.Row(pn.pane.Bokeh(self.basin_fig),
                       pn.Column(pn.Row(self.basin_button, self.basin_side),
                                 self.basin_legend, self.info["basin"], width=420))
        orbit = pn.Column(pn.Row(*(pn.pane.Bokeh(f) for f in self.orbit_figs)),
                          self.info["orbit"], basin)
        export_row = pn.Column(pn.Row(self.export_view, *self.downloads.values()), self.code)
        main = pn.Column(self.message, pn.Row(plane, bif), orbit, export_row)
        header = pn.pane.Markdown("## stickslip explore: dry-friction oscillator "
                                  "(Cheng & Zu)", css_classes=["ss-title"])
        return pn.Column(header, pn.Row(side, main), css_classes=["ss-page"])


def make_page(fields: dict | None = None, store=None):
    """A new page (called by the server for every browser session)."""
    ex = Explorer(fields, store)
    if store is not None:
        ex.load_store()
    return ex.layout
