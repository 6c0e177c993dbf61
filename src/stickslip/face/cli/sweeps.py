"""`stickslip sweep` and `stickslip plot-map`: parameter-plane maps from the command line.

``register(subparsers)`` adds both subcommands to the `stickslip` entry point
(:mod:`stickslip.face.cli`, which turns a ValueError into one line and exit code 2).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ...core._runner import check_size
from ...plots.maps import MAP_VARIABLES, MULTISTART_VARIABLES
from .options import (CREATES_FOLDERS, FIGURE_SUFFIXES, Interrupted, add_backend_option,
                      add_oscillator_options, check_output, oscillator_from)

__all__ = ["register", "parse_axis", "parse_grid"]

_INTEGER = ("M", "N")
CONNECT_TIMEOUT = 5            # seconds to reach a --scheduler before giving up

SWEEP_EXAMPLE = """example:
  stickslip sweep --grid eta=0.5:3:500 --grid u0=0.05:1.5:300 --M 3 --N 5 --out map.zarr
  (run the same command again after an interruption: finished chunks are kept)"""
PLOT_EXAMPLE = """example:
  stickslip plot-map map.zarr --var lyapunov --var period --out map.png
  stickslip plot-map map.zarr --var period --curves folds.nc
  (folds.nc: from stickslip continue --curve fold ... -o folds.nc)"""
#: shown by ``stickslip --help``
EXAMPLES = {
    "sweep": "stickslip sweep --grid eta=0.5:3:500 --grid u0=0.05:1.5:300 --M 3 --N 5 "
             "--out map.zarr",
    "plot-map": "stickslip plot-map map.zarr --var lyapunov --var motion --out map.png",
}


def parse_axis(text: str) -> tuple[str, np.ndarray]:
    """NAME=START:STOP:NUM (NUM points, both ends included) or NAME=V1,V2,... .

    The grid is never changed silently: an integer parameter (M, N) whose values are not
    all whole numbers is refused (ValueError naming it and the values), not rounded; values
    that are not finite, or a span STOP - START that overflows (> 1.8e308), are refused."""
    name, sep, spec = text.partition("=")
    if not sep or not name or not spec:
        raise ValueError(f"--grid must be NAME=START:STOP:NUM or NAME=V1,V2,...; got {text!r}")
    try:
        if ":" in spec:
            start, stop, num = spec.split(":")
            start, stop, num = float(start), float(stop), int(num)
            if num < 1:
                raise ValueError
        else:
            vals = np.array([float(v) for v in spec.split(",")])
    except ValueError:
        raise ValueError(f"--grid {name}: values must be START:STOP:NUM (NUM a positive "
                         f"integer) or a comma list of numbers; got {spec!r}") from None
    span = 0.0
    if ":" in spec:
        check_size(f"--grid {name}", 8 * num)          # before linspace allocates
        span = stop - start
        with np.errstate(over="ignore", invalid="ignore"):   # refused just below
            vals = np.linspace(start, stop, num)
    if not (np.isfinite(span) and np.isfinite(vals).all()):
        raise ValueError(f"--grid {name}: values must be finite numbers (START:STOP: at most "
                         f"1.8e308 apart); got {spec!r}")
    if name in _INTEGER:
        whole = np.round(vals)
        if not np.all(np.abs(vals - whole) <= 1e-9 * np.maximum(1.0, np.abs(vals))):
            shown = ", ".join(f"{v:g}" for v in vals[:8]) + (", ..." if len(vals) > 8 else "")
            raise ValueError(f"--grid {name}: {name} is an integer, but {spec!r} gives "
                             f"{shown}: choose START:STOP:NUM with a whole step "
                             "(STOP - START)/(NUM - 1), or list the values")
        vals = whole.astype(int)
    return name, vals


def parse_grid(texts) -> dict:
    """The --grid options as {name: values}, in the order given; an axis given twice is
    refused (ValueError), not silently replaced by its last value."""
    grid = {}
    for text in texts:
        name, vals = parse_axis(text)
        if name in grid:
            raise ValueError(f"--grid {name} is given twice: give each axis once")
        grid[name] = vals
    return grid


def _chunks(text: str | None):
    if text is None:
        return None
    try:
        parts = tuple(int(c) for c in text.split(","))
    except ValueError:
        raise ValueError(f"--chunks must be an integer or a comma list of integers; "
                         f"got {text!r}") from None
    return parts[0] if len(parts) == 1 else parts


def _is_local(store: str) -> bool:
    return "://" not in store


def _check_sweep(args) -> None:
    """Before any work: the grid, and a local store's place (a folder, writable)."""
    parse_grid(args.grid)
    if _is_local(args.out):
        check_output(args.out, "--out", folder=True)


def _connect(address: str):
    """A Dask client of the scheduler at `address`, or at once a ValueError saying so (the
    default connect timeout of distributed is 30 s).

    Not the default client: distributed sets dask's global ``scheduler`` option in
    ``Client.__init__`` before it connects and undoes it only in ``close()``, so a failed
    connection would leave every later ``.compute()`` of the process (an in-process ``main``,
    a notebook) waiting on a cluster that is not there.  The sweep submits to the client
    explicitly and needs no default."""
    from distributed import Client
    try:
        return Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except Exception as e:        # OSError "Timed out ...", ValueError for a bad address
        raise ValueError(f"--scheduler {address}: cannot connect to a Dask scheduler "
                         f"({e}): start one (dask scheduler) and give its address, "
                         "tcp://HOST:PORT") from None


def _kept(store: str) -> str:
    """What an interrupted sweep kept, and how to go on."""
    from ...sweeps import open_sweep
    try:
        ds = open_sweep(store)
    except (ValueError, OSError):
        return "the store was not made yet; run the same command again"
    return (f"{ds.attrs['chunks_done']}/{ds.attrs['chunks_total']} chunks are kept in "
            f"{store}; run the same command again to resume (it computes only the rest)")


def cmd_sweep(args) -> int:
    from ...sweeps import sweep

    grid = parse_grid(args.grid)
    osc = oscillator_from(args)
    client = _connect(args.scheduler) if args.scheduler else None
    try:
        ds = sweep(osc, grid, n=args.n, transient=args.transient,
                   store=args.out, chunks=_chunks(args.chunks), client=client, x0=args.x0,
                   v0=args.v0, t0=args.t0, progress=not args.no_progress,
                   backend=args.backend, starts=args.starts, seed=args.seed)
    except KeyboardInterrupt:
        raise Interrupted(_kept(args.out)) from None
    finally:
        if client is not None:
            client.close()
    print(f"{args.out}: {ds.attrs['chunks_done']}/{ds.attrs['chunks_total']} chunks, "
          f"grid {dict(ds.sizes)}")
    return 0


def _map_variables(args) -> tuple:
    return tuple(args.var or ("lyapunov", "period"))


def _map_picture(args) -> Path:
    store = Path(args.store)
    return Path(args.out or store.with_name(f"{store.stem}_{'_'.join(_map_variables(args))}"
                                            ".png"))


def cmd_plot_map(args) -> int:
    from ...plots.maps import save_map
    from ...sweeps import open_sweep

    out = _map_picture(args)
    ds = open_sweep(args.store)
    curves = _curves(args.curves) if args.curves else None
    out.parent.mkdir(parents=True, exist_ok=True)
    print(*save_map(ds, out, _map_variables(args), curves=curves))
    return 0


def _curves(path: str):
    """The --curves file: bifurcation curves (NetCDF) of `stickslip continue --curve` or of
    `stickslip reproduce` (figcurves.nc)."""
    import xarray as xr
    try:
        return xr.load_dataset(path, engine="scipy")
    except (OSError, ValueError, TypeError) as e:
        raise ValueError(f"--curves {path}: not a NetCDF file of curves ({e}); write one "
                         "with stickslip continue --curve ... -o FILE.nc") from None


def _check_plot_map(args) -> None:
    check_output(_map_picture(args), "--out", FIGURE_SUFFIXES)
    if args.curves and not Path(args.curves).is_file():
        raise ValueError(f"--curves {args.curves}: no such file")


def register(subparsers) -> None:
    """Add the `sweep` and `plot-map` subcommands to an argparse subparsers object."""
    p = subparsers.add_parser(
        "sweep", help="Lyapunov exponent, period and motion over a parameter grid (Zarr)",
        description="Run the stick-to-slip map at every point of a grid and stream "
        "lyapunov, lyapunov_error, period, motion and last_x to a chunked Zarr store. "
        "Re-running the same command resumes an interrupted sweep.\n\n" + SWEEP_EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--grid", action="append", required=True, metavar="NAME=START:STOP:NUM",
                   help="a grid axis, repeat for more, each axis once (it replaces the fixed "
                   "value): eta, M, N, u0, lam, xfk, xfs, xv, amplitudes[k]; START:STOP:NUM "
                   "or V1,V2,...; M and N take whole numbers only, and a point whose M, N "
                   "share a factor g is computed as M/g, N/g (the same forcing), which the "
                   "store records")
    add_oscillator_options(p)
    g = p.add_argument_group("sweep")
    g.add_argument("--n", type=int, default=2000, metavar="ITERATES",
                   help="map iterates per point (default 2000)")
    g.add_argument("--transient", type=int, default=500,
                   help="breakaways discarded first (default 500)")
    g.add_argument("--out", default="map.zarr", metavar="STORE",
                   help="Zarr store: a path or fsspec URL (default map.zarr; a path is "
                   f"checked before any work and sent to workers as an absolute path; "
                   f"{CREATES_FOLDERS})")
    g.add_argument("--chunks", default=None,
                   help="points per axis in a chunk, N or N1,N2 (default 64; a store keeps "
                   "its own)")
    g.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="send chunks to this Dask scheduler (default: all local cores); "
                   f"refused if it does not answer within {CONNECT_TIMEOUT} s or its "
                   "workers cannot reach the store")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    g.add_argument("--starts", type=int, default=None, metavar="K",
                   help="multistability: K seeded random starts at every point; the store "
                   "gains n_attractors and largest_basin (plot-map --var n_attractors)")
    g.add_argument("--seed", type=int, default=0, help="seed of the --starts (default 0)")
    add_backend_option(g)
    p.set_defaults(func=cmd_sweep, check=_check_sweep)

    q = subparsers.add_parser(
        "plot-map", help="picture of a sweep store",
        description="Heat map of the Lyapunov exponent (diverging colours centred on 0) "
        "and categorical maps of the period or motion of a 2-D sweep store.\n\n"
        + PLOT_EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter)
    q.add_argument("store", help="the sweep store (path or fsspec URL)")
    q.add_argument("--var", action="append", default=None,
                   choices=MAP_VARIABLES + MULTISTART_VARIABLES,
                   help="variable to draw, one panel each (repeatable; default lyapunov "
                   "and period)")
    q.add_argument("--out", default=None, help="picture file, .png, .pdf or .svg (default "
                   f"STORE_VARS.png; checked before any work; {CREATES_FOLDERS})")
    q.add_argument("--curves", default=None, metavar="FILE",
                   help="draw the fold and period-doubling curves of this NetCDF file over "
                   "each panel (from stickslip continue --curve, or reproduce's "
                   "figcurves.nc); its curves must lie in the map's plane")
    q.set_defaults(func=cmd_plot_map, check=_check_plot_map)
