"""Starting the explorer: a Panel (Bokeh/Tornado) server, on 127.0.0.1 unless told
otherwise, one :class:`~.app.Explorer` per browser page."""

from __future__ import annotations

import errno
import signal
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
    the running server thread (tests); otherwise this blocks until Ctrl-C, and then
    raises KeyboardInterrupt (see :func:`_until_ctrl_c`).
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
    try:
        server = pn.serve({PATH: lambda: make_page(fields, store)}, address=host, port=port,
                          show=show, threaded=threaded, title="stickslip explore",
                          websocket_origin=origins, start=threaded, verbose=False)
    except OSError as e:                      # binding the port (not a file's error)
        raise ValueError(_unusable(e, host, port)) from None
    return server if threaded else _until_ctrl_c(server)


def _unusable(e: OSError, host: str, port: int) -> str:
    """Why the server cannot listen on host:port, and what to do."""
    if e.errno == errno.EADDRINUSE:
        return (f"--port {port}: the port is in use on {host} (another explorer or program "
                "listens there); choose another --port")
    if e.errno == errno.EACCES:
        return (f"--port {port}: not allowed to listen on it (ports below 1024 need "
                "administrator rights); choose another --port")
    if e.errno == errno.EADDRNOTAVAIL:
        return f"--host must be an address of this machine (0.0.0.0: all); got {host!r}"
    return f"cannot listen on {host}:{port}: {e.strerror or e}; choose another --port or --host"


def _until_ctrl_c(server):
    """Run the server's event loop until Ctrl-C, then raise KeyboardInterrupt.

    Panel's own SIGINT handler (installed by pn.serve) only stops the loop: serve then
    returned as if the server had finished, and the command exited 0 without a word.  This
    handler records the Ctrl-C and only asks the loop to stop (it runs between two
    bytecodes of whatever the main thread does); the KeyboardInterrupt is raised here, once
    the loop has stopped, not inside a callback that might swallow it.
    """
    loop, pressed = server.io_loop, []

    def on_sigint(signum, frame):
        pressed.append(signum)
        # call_soon_threadsafe wakes the loop from its select(); tornado's add_callback,
        # called from the loop's own thread, would not: the stop waited for the next timer
        loop.asyncio_loop.call_soon_threadsafe(loop.stop)
    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        server.start()
        loop.start()
    finally:
        signal.signal(signal.SIGINT, previous)
    if pressed:
        raise KeyboardInterrupt
    return server


def _attrs(store) -> dict:
    """The store's own attributes (fixed parameters and run settings)."""
    from ...sweeps import open_sweep
    ds = open_sweep(store)
    mid = {d: float(ds[d].values[len(ds[d]) // 2]) for d in ds["lyapunov"].dims}
    return {**ds.attrs, **mid}
