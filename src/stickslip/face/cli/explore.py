"""`stickslip explore`: the interactive explorer in the browser (the [explore] extra)."""

from __future__ import annotations

from .options import (Interrupted, add_length_options, add_oscillator_options, fail,
                      oscillator_from, subcommand)

__all__ = ["register"]

EXAMPLES = {
    "explore": "stickslip explore --M 3 --N 5 --eta 2.304   # opens http://127.0.0.1:5006/explore",
}


def cmd_explore(args):
    from ..explore import compute
    from ..explore.server import need_panel, serve
    try:
        need_panel()
    except ImportError as e:
        fail(str(e))
    osc = _oscillator(args)
    fields = compute.point_fields(osc)          # a law (--friction) as the friction field
    fields.update(n=str(args.n), transient=str(args.transient), x0=repr(args.x0),
                  v0="" if args.v0 is None else repr(args.v0), t0=repr(args.t0))
    if not 1 <= args.port <= 65535:
        raise ValueError(f"--port must be in [1, 65535]; got {args.port}")
    compute.parse_point(dict(compute.DEFAULTS, **fields))     # a bad --n fails here
    try:
        serve(fields, store=args.store, host=args.host, port=args.port,
              show=not args.no_browser)
    except KeyboardInterrupt:
        # at once: a page's computation may be running in a worker (seconds), and the
        # server wrote no files (exports go to the browser), so there is nothing to wait for
        raise Interrupted(STOPPED, at_once=True) from None


STOPPED = "the explorer stopped (its server writes no files); run the same command to " \
          "start it again"


def _oscillator(args):
    if args.harmonic:
        raise ValueError("--harmonic: the explorer shows the paper's two-frequency forcing "
                         "(u0, M, N) only")
    return oscillator_from(args)


def register(sub) -> None:
    p = subcommand(sub, "explore", "interactive explorer in the browser (parameter plane, "
                   "zoomable bifurcation diagram, orbit views)", cmd_explore,
                   EXAMPLES["explore"])
    add_oscillator_options(p)
    add_length_options(p, 200, "breakaways kept per value",
                       dropped="breakaways discarded per value")
    p.add_argument("--store", default=None, metavar="MAP.zarr",
                   help="a sweep store for the parameter plane (default: a live map)")
    p.add_argument("--port", type=int, default=5006, help="port (default 5006)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
