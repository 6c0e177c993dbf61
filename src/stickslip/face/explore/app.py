"""The explorer's page: HoloViz Panel around Bokeh figures, one :class:`Explorer` per page,
made of one panel per view (:class:`~.base.Panel`: build, request, show, clear):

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

The panels are :class:`~.plane.Plane`, :class:`~.diagram.Diagram` and
:class:`~.diagram.OrbitsOverlay`, :class:`~.orbit.OrbitViews` and :class:`~.orbit.Basin`.
Every computation runs in :mod:`.jobs` workers; results come back to their panel through
the event loop (never the document from a worker thread), then the document's next-tick
callback.  Elements that tests (and users' scripts) find carry stable
CSS classes (``ss-...``) and Bokeh model names (``ss-...``).
"""

from __future__ import annotations

from contextlib import contextmanager
from functools import partial

import panel as pn

from . import compute as C
from . import export
from .base import LABELS
from .diagram import Diagram, OrbitsOverlay
from .jobs import Latest
from .orbit import Basin, OrbitViews
from .plane import Plane

__all__ = ["Explorer", "make_page"]


class Explorer:
    """One page: the point's controls, its panels (one per view, by kind), the export and
    the delivery of results from the workers to the panels."""

    def __init__(self, fields: dict | None = None, store=None):
        from tornado.ioloop import IOLoop
        self.doc = pn.state.curdoc
        self.loop = IOLoop.current()          # the server's event loop (built on it)
        self.store = store
        self.point: C.Point | None = None
        self.n_values: int | None = None
        self._quiet = False
        self.message = pn.pane.Markdown("", css_classes=["ss-message"], width=900,
                                        styles={"color": "#b03a2e"})
        self._controls(dict(C.DEFAULTS, **(fields or {})))
        self.plane, self.diagram = Plane(self), Diagram(self)
        self.orbits, self.orbit, self.basin = (OrbitsOverlay(self, self.diagram),
                                               OrbitViews(self), Basin(self))
        self.panels = {p.kind: p for p in (self.diagram, self.plane, self.orbit, self.orbits,
                                           self.basin)}
        self.jobs = {k: Latest(p.pool, partial(self._deliver, k))
                     for k, p in self.panels.items()}
        pn.state.on_session_destroyed(self._closed)
        self._export_controls()
        self.layout = self._layout()
        self.apply()

    @property
    def window(self) -> C.Window | None:
        """The diagram's window."""
        return self.diagram.window

    # -- results come back ---------------------------------------------------------------
    def _closed(self, session_context):
        """The page was closed: drop its waiting work and the map's next levels."""
        self.plane.refinement.stop()
        for job in self.jobs.values():
            job.cancel()

    def later(self, fn, *args):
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
        """(On the document's next tick.)  The outcome to its panel, unless superseded."""
        if outcome.ticket != self.jobs[kind].newest:
            return                                   # superseded while on its way
        panel = self.panels[kind]
        if outcome.error is not None:
            self.message.object = f"**{kind}:** {outcome.error}"
            panel.info.object = f"{kind}: failed ({outcome.error})"
            panel.failed()
            return
        panel.show(outcome.value, outcome.seconds)
        self._update_snippet()

    # -- controls ------------------------------------------------------------------------
    def _controls(self, fields):
        self.inputs = {k: pn.widgets.TextInput(name=LABELS[k], value=str(fields[k]),
                                               width=110, css_classes=[f"ss-field-{k}"])
                       for k in C.FIELDS}
        self.points = pn.widgets.TextInput(name="values per diagram", value="1000", width=110,
                                           css_classes=["ss-field-points"])
        self.bif_param = pn.widgets.Select(name="diagram along", options=list(C.SWEEPABLE),
                                           value="eta", width=110, css_classes=["ss-bif-param"])
        for w in [*self.inputs.values(), self.points]:
            w.param.watch(self.apply, "value")
        self.bif_param.param.watch(self._new_parameter, "value")

    @contextmanager
    def quietly(self):
        """Set widgets without applying each change (apply once after)."""
        self._quiet = True
        try:
            yield
        finally:
            self._quiet = False

    def _fields(self) -> dict:
        return {k: w.value for k, w in self.inputs.items()}

    def apply(self, *_):
        """Read every control; show the first error, or recompute what changed."""
        if self._quiet:
            return
        try:
            point = C.parse_point(self._fields())
            points = C.parse_count("values per diagram", self.points.value, 2, C.LIMITS.points)
            plane = None if self.store else self.plane.parse(point)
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
        if plane is not None:
            self.plane.follow(plane)

    def _new_point(self, old, param):
        """The diagram's window for the (new) point, and every view of it recomputed."""
        self.diagram.follow(old, self.point, param)
        self.diagram.request()
        self.orbit.request()
        self.basin.forget()
        self.later(self.mark_point)

    def _new_parameter(self, event):
        self.diagram.window, self.point = None, None   # a new diagram: recompute everything
        self.apply()

    def set_fields(self, **values):
        """Set some fields at once and apply them once."""
        try:
            new = C.fields_with(self._fields(), values)   # a law's parameter: its field
        except ValueError as e:
            self.message.object = str(e)
            return
        with self.quietly():
            for k, v in new.items():
                if self.inputs[k].value != v:
                    self.inputs[k].value = v
        self.apply()

    def mark_point(self):
        """The point on the diagram and on the plane."""
        if self.point is not None:
            self.diagram.mark(self.point, self.bif_param.value)
            self.plane.mark(self.point)

    def load_store(self):
        self.plane.load_store()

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
        view = self.panels[self.export_view.value].view
        if view is None:
            self.message.object = f"nothing to export yet: the {self.export_view.value} " \
                                  "view is still being computed"
            return None
        make = {"png": export.png, "netcdf": export.netcdf,
                "python": lambda v: export.snippet(v).encode()}[kind]
        return io.BytesIO(make(view))

    def _update_snippet(self):
        view = self.panels[self.export_view.value].view
        stem = self.export_view.value
        for kind, ext in (("png", "png"), ("netcdf", "nc"), ("python", "py")):
            self.downloads[kind].filename = f"{stem}.{ext}"
        self.code.object = ("```python\n" + export.snippet(view) + "```") if view else ""

    # -- the page ------------------------------------------------------------------------
    def _layout(self):
        d, b = self.diagram, self.basin
        side = pn.Column("### point", *self.inputs.values(), "### diagram", self.bif_param,
                         self.points, "### map", *self.plane.controls,
                         width=140, css_classes=["ss-controls"])
        bif = pn.Column(pn.pane.Bokeh(d.fig), pn.pane.Bokeh(d.exp_fig),
                        pn.Row(d.back, d.reset, self.orbits.toggle, self.orbits.period),
                        d.info, self.orbits.info)
        plane = pn.Column(pn.pane.Bokeh(self.plane.fig), self.plane.info)
        basin = pn.Row(pn.pane.Bokeh(b.fig),
                       pn.Column(pn.Row(b.button, b.side), b.legend, b.info, width=420))
        orbit = pn.Column(pn.Row(*(pn.pane.Bokeh(f) for f in self.orbit.figs)),
                          self.orbit.info, basin)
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
