"""Starting the explorer: a Panel (Bokeh/Tornado) server, on 127.0.0.1 unless told
otherwise, one :class:`~.app.Explorer` per browser page."""

from __future__ import annotations

import sys

__all__ = ["serve", "LOCAL", "need_panel"]

LOCAL = "127.0.0.1"
PATH = "explore"


def need_panel():
    """panel (and bokeh), or ImportError saying how to install them."""
    try:
        import panel
    except ImportError as e:
        raise ImportError("the explorer needs panel: pip install 'stickslip[explore]'") from e
    return panel


def serve(fields: dict | None = None, store=None, host: str = LOCAL, port: int = 5006,
          show: bool = True, threaded: bool = False):
    """Serve the explorer at http://host:port/explore.

    fields : the page's start values (text, see compute.FIELDS); store : a sweep store for
    the parameter plane (its fixed parameters replace the fields').  threaded=True returns
    the running server thread (tests); otherwise this blocks until Ctrl-C.
    """
    pn = need_panel()
    from . import compute
    from .app import make_page
    if store is not None:
        fields = compute.store_fields(_attrs(store), dict(compute.DEFAULTS, **(fields or {})))
    if host != LOCAL:
        print(f"stickslip explore: warning: listening on {host}, not only on this machine "
              f"({LOCAL}): anyone who can reach it can run computations here",
              file=sys.stderr)
    # only pages served from here may open the websocket (a page of another site that the
    # browser shows must not drive the server)
    origins = [f"{h}:{port}" for h in ("localhost", LOCAL, host)]
    print(f"stickslip explore: http://{host}:{port}/{PATH}  (Ctrl-C stops)", flush=True)
    return pn.serve({PATH: lambda: make_page(fields, store)}, address=host, port=port,
                    show=show, threaded=threaded, title="stickslip explore",
                    websocket_origin=origins, start=True, verbose=False)


def _attrs(store) -> dict:
    """The store's own attributes (fixed parameters and run settings)."""
    from ...sweeps import open_sweep
    ds = open_sweep(store)
    mid = {d: float(ds[d].values[len(ds[d]) // 2]) for d in ds["lyapunov"].dims}
    return {**ds.attrs, **mid}
