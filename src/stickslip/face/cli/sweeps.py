"""`stickslip sweep` and `stickslip plot-map`: parameter-plane maps from the command line.

``register(subparsers)`` adds both subcommands to the `stickslip` entry point
(:mod:`stickslip.face.cli`, which turns a ValueError into one line and exit code 2).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ...plots.maps import MAP_VARIABLES
from .options import add_oscillator_options, oscillator_from

__all__ = ["register", "parse_axis"]

_INTEGER = ("M", "N")

SWEEP_EXAMPLE = """example:
  stickslip sweep --grid eta=0.5:3:500 --grid u0=0.05:1.5:300 --M 3 --N 5 --out map.zarr
  (run the same command again after an interruption: finished chunks are kept)"""
PLOT_EXAMPLE = """example:
  stickslip plot-map map.zarr --var lyapunov --var period --out map.png"""


def parse_axis(text: str) -> tuple[str, np.ndarray]:
    """NAME=START:STOP:NUM (NUM points, both ends included) or NAME=V1,V2,... ."""
    name, sep, spec = text.partition("=")
    if not sep or not name or not spec:
        raise ValueError(f"--grid must be NAME=START:STOP:NUM or NAME=V1,V2,...; got {text!r}")
    kind = int if name in _INTEGER else float
    try:
        if ":" in spec:
            start, stop, num = spec.split(":")
            num = int(num)
            if num < 1:
                raise ValueError
            vals = np.linspace(float(start), float(stop), num)
            if kind is int:
                vals = np.unique(np.round(vals).astype(int))
        else:
            vals = np.array([kind(v) for v in spec.split(",")])
    except ValueError:
        raise ValueError(f"--grid {name}: values must be START:STOP:NUM (NUM a positive "
                         f"integer) or a comma list of numbers; got {spec!r}") from None
    return name, vals


def _chunks(text: str | None):
    if text is None:
        return None
    try:
        parts = tuple(int(c) for c in text.split(","))
    except ValueError:
        raise ValueError(f"--chunks must be an integer or a comma list of integers; "
                         f"got {text!r}") from None
    return parts[0] if len(parts) == 1 else parts


def cmd_sweep(args) -> int:
    from ...sweeps import sweep

    grid = dict(parse_axis(g) for g in args.grid)
    client = None
    if args.scheduler:
        from distributed import Client
        client = Client(args.scheduler)
    try:
        ds = sweep(oscillator_from(args), grid, n=args.n, transient=args.transient,
                   store=args.out, chunks=_chunks(args.chunks), client=client, x0=args.x0,
                   v0=args.v0, t0=args.t0, progress=not args.no_progress)
    finally:
        if client is not None:
            client.close()
    print(f"{args.out}: {ds.attrs['chunks_done']}/{ds.attrs['chunks_total']} chunks, "
          f"grid {dict(ds.sizes)}")
    return 0


def cmd_plot_map(args) -> int:
    from ...plots.maps import save_map
    from ...sweeps import open_sweep

    variables = tuple(args.var or ("lyapunov", "period"))
    store = Path(args.store)
    out = args.out or store.with_name(f"{store.stem}_{'_'.join(variables)}.png")
    print(*save_map(open_sweep(args.store), out, variables))
    return 0


def register(subparsers) -> None:
    """Add the `sweep` and `plot-map` subcommands to an argparse subparsers object."""
    p = subparsers.add_parser(
        "sweep", help="Lyapunov exponent, period and motion over a parameter grid (Zarr)",
        description="Run the stick-to-slip map at every point of a grid and stream "
        "lyapunov, lyapunov_error, period, motion and last_x to a chunked Zarr store. "
        "Re-running the same command resumes an interrupted sweep.\n\n" + SWEEP_EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--grid", action="append", required=True, metavar="NAME=START:STOP:NUM",
                   help="a grid axis, repeat for more (it replaces the fixed value): eta, M, "
                   "N, u0, lam, xfk, xfs, xv, amplitudes[k]; START:STOP:NUM or V1,V2,...")
    add_oscillator_options(p)
    g = p.add_argument_group("sweep")
    g.add_argument("--n", type=int, default=2000, metavar="ITERATES",
                   help="map iterates per point (default 2000)")
    g.add_argument("--transient", type=int, default=500,
                   help="breakaways discarded first (default 500)")
    g.add_argument("--out", default="map.zarr", metavar="STORE",
                   help="Zarr store: a path or fsspec URL (default map.zarr)")
    g.add_argument("--chunks", default=None,
                   help="points per axis in a chunk, N or N1,N2 (default 64; a store keeps "
                   "its own)")
    g.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="send chunks to this Dask scheduler (default: all local cores)")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)

    q = subparsers.add_parser(
        "plot-map", help="picture of a sweep store",
        description="Heat map of the Lyapunov exponent (diverging colours centred on 0) "
        "and categorical maps of the period or motion of a 2-D sweep store.\n\n"
        + PLOT_EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter)
    q.add_argument("store", help="the sweep store (path or fsspec URL)")
    q.add_argument("--var", action="append", default=None,
                   choices=MAP_VARIABLES,
                   help="variable to draw, one panel each (repeatable; default lyapunov "
                   "and period)")
    q.add_argument("--out", default=None, help="picture file (.png, .pdf; default "
                   "STORE_VARS.png)")
    q.set_defaults(func=cmd_plot_map)
