"""What every panel of the explorer's page shares: the :class:`Panel` protocol (build,
request, show, clear) and the figures' common look."""

from __future__ import annotations

import panel as pn
from bokeh.palettes import Category10
from bokeh.plotting import figure

from ...analysis.classify import MOTIONS
from .jobs import HEAVY

__all__ = ["Panel", "new_figure", "empty_image", "LABELS", "MOTION_COLORS"]

MOTION_COLORS = dict(zip(MOTIONS, Category10[10]))
_FIG = dict(toolbar_location="above", background_fill_color="#fbfbfb")
LABELS = {"eta": "η", "u0": "u0", "lam": "λ", "xfk": "x_fk", "xfs": "x_fs", "xv": "x_v",
          "friction": "friction law (empty: Coulomb x_fs, x_fk)",
          "M": "M", "N": "N", "n": "n", "transient": "transient", "x0": "x0",
          "v0": "v0 (empty: stuck)", "t0": "t0", "phase": "section phase φ"}


def new_figure(name: str, **kw):
    """A Bokeh figure named `name`, with `name` as CSS class too (tests find it so)."""
    return figure(name=name, css_classes=[name], **_FIG, **kw)


def empty_image() -> dict:
    return dict(image=[], x=[], y=[], dw=[], dh=[])


class Panel:
    """One view of the page.  ``kind`` names its job and its info line (``ss-<kind>-info``);
    ``pool`` is the worker it computes in; ``view`` is the last view shown (for export).

    build()     its figures, sources and widgets (once, from __init__);
    request()   ask for its view of the page's current state (in a worker);
    show(view, seconds)   draw a view that came back;
    clear()     empty its figures;
    failed()    what else to do when the request failed (the page shows the message).
    """
    kind = ""
    pool = HEAVY

    def __init__(self, page):
        self.page = page
        self.view = None
        self.info = pn.pane.Markdown("", css_classes=[f"ss-{self.kind}-info"], width=620)
        self.build()

    def build(self):
        raise NotImplementedError

    def request(self, *_):
        raise NotImplementedError

    def show(self, view, seconds: float):
        raise NotImplementedError

    def clear(self):
        """Nothing to empty by default."""

    def failed(self):
        """Nothing more by default: the page has shown the message."""

    def submit(self, fn, *args):
        """Compute fn(*args) for this panel, saying so in its info line."""
        self.info.object = f"computing {self.kind} ..."
        self.page.jobs[self.kind].submit(fn, *args)

    def cancel(self):
        self.page.jobs[self.kind].cancel()
