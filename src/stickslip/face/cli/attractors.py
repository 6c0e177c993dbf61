"""`stickslip attractors` and `stickslip basins`: coexisting attractors at one parameter
point and their basins over a plane of starts (NetCDF + figure)."""

from __future__ import annotations

import numpy as np

from ... import plots
from .interrupt import NOTHING_KEPT
from .options import (Interrupted, add_oscillator_options, add_output_options, check_output,
                      check_outputs, finish, oscillator_from, subcommand)
from .sweeps import parse_axis

__all__ = ["register"]

EXAMPLES = {
    "attractors": "stickslip attractors --M 1 --N 3 --eta 2.46 --starts 64   # the two "
                  "period-1 attractors of Fig. 3(b)",
    "basins": "stickslip basins --M 1 --N 3 --eta 2.46 --grid x0=-8:8:200 "
              "--grid v0=-7:9:200 --t0 0   # their basins in (x0, x'0) at tau_0 = 0",
}
_START = ("x0", "v0", "t0")


def cmd_attractors(args):
    from ...analysis.attractors import attractors, check_size, random_starts
    osc = oscillator_from(args)
    if args.starts < 1:
        raise ValueError(f"--starts must be an integer >= 1; got {args.starts}")
    check_size(args.starts + 1, args.n, args.transient, option="--starts")
    given = [[args.x0, osc.xv if args.v0 is None else args.v0, args.t0]]
    pts = np.concatenate([given, random_starts(osc, args.starts, args.seed)])
    cat = attractors(osc, starts=pts, n=args.n, transient=args.transient,
                     max_period=args.max_period)
    print(repr(cat))
    finish(args, cat.to_dataset(), lambda: plots.plot_attractors(cat))


def cmd_basins(args):
    from ...analysis.basins import basins
    osc = oscillator_from(args)
    axes = dict(parse_axis(g) for g in args.grid or [])
    bad = set(axes) - set(_START)
    if bad or len(args.grid or []) != 2 or len(axes) != 2:
        raise ValueError("--grid must be given twice, for two of x0, v0, t0 (the plane), e.g. "
                         "--grid x0=-8:8:200 --grid v0=-7:9:200; the third comes from --x0 / "
                         f"--v0 / --t0; got {args.grid}")
    start = _plane_start(args, axes)
    try:
        ds = basins(osc, **start, n=args.n, transient=args.transient,
                    max_period=args.max_period, box=args.box, store=args.store)
    except KeyboardInterrupt:
        raise Interrupted(_kept(args.store)) from None
    print(f"{ds.attrs['n_attractors']} attractors, unresolved {ds.attrs['unresolved']:.3g}; "
          f"S_b = {ds.attrs.get('basin_entropy', float('nan')):.4g}, S_bb = "
          f"{ds.attrs.get('boundary_basin_entropy', float('nan')):.4g} ({args.box}x{args.box} "
          f"boxes), alpha = {ds.attrs.get('uncertainty_exponent', float('nan')):.3g}")
    finish(args, ds, lambda: plots.plot_basins(ds))


def _plane_start(args, axes) -> dict:
    """x0, v0, t0 of basins(): the two --grid axes and the third from --x0 / --v0 / --t0
    (default x0 = t0 = 0, v0 the belt speed); one given both ways is refused, not ignored
    (the basins parser's defaults are None, so that a given one is seen)."""
    given = {k: getattr(args, k) for k in _START if getattr(args, k) is not None}
    for k in sorted(set(given) & set(axes)):
        raise ValueError(f"--{k} fixes the start coordinate {k}, but --grid {k}=... makes it "
                         "an axis of the plane: give one of them (the fixed coordinate is "
                         "the one not on the grid)")
    return {"x0": 0.0, "v0": None, "t0": 0.0, **given, **axes}


def _kept(store) -> str:
    """What an interrupted basins run kept, and how to go on."""
    from ...analysis.basins import batches_kept
    kept = None if store is None else batches_kept(store)
    if kept is None:
        return NOTHING_KEPT
    return (f"{kept} are kept in {store}; run the same command again to resume (it "
            "computes only the rest)")


def _check_basins(args) -> None:
    """Before any work: the data file and figure, and a --store that is writable (an
    existing one is resumed, or refused by basins() if made with other settings)."""
    check_outputs(args)
    if args.store is not None:
        check_output(args.store, "--store", folder=True)


def _common(p, n, transient):
    p.add_argument("--n", type=int, default=n, help=f"breakaways classified per start ({n})")
    p.add_argument("--transient", type=int, default=transient,
                   help=f"breakaways run first per start ({transient})")
    p.add_argument("--max-period", type=int, default=64,
                   help="longest map period looked for (64)")


def register(sub) -> None:
    p = subcommand(sub, "attractors", "the attractors reached from many starts at one "
                   "parameter point", cmd_attractors, EXAMPLES["attractors"])
    add_oscillator_options(p)
    p.add_argument("--starts", type=int, default=64,
                   help="seeded random starts, besides the one of --x0/--v0/--t0 (64)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random starts (0)")
    _common(p, 2000, 2000)
    add_output_options(p, "attractors")

    p = subcommand(sub, "basins", "basins of attraction over a plane of starts", cmd_basins,
                   EXAMPLES["basins"] + "\n  stickslip basins --M 1 --N 3 --eta 2.46 --grid "
                   "x0=-8:8:200 --grid t0=0:7.66:200   # stuck on the belt (no --v0)"
                   "\n  stickslip basins --M 1 --N 3 --eta 2.46 --grid x0=-8:8:1000 --grid "
                   "v0=-7:9:1000 --store b.zarr   # labels streamed to disk")
    add_oscillator_options(p)
    p.add_argument("--grid", action="append", metavar="NAME=START:STOP:NUM",
                   help="an axis of the plane, NAME one of x0, v0, t0 (give it twice); the "
                        "third start coordinate is --x0 / --v0 / --t0 (no --v0: stuck on the "
                        "belt)")
    p.add_argument("--box", type=int, default=5,
                   help="box side in cells for the basin entropy (5, Daza et al. 2016)")
    p.add_argument("--store", metavar="STORE.zarr", default=None,
                   help="a Zarr store: the labels stream there as the batches finish, so "
                   "memory stays flat in the number of starts (large grids); --out and the "
                   "figure are then made from it; the same command again resumes an "
                   "interrupted store (default: labels in memory)")
    _common(p, 200, 300)
    add_output_options(p, "basins")
    p.set_defaults(check=_check_basins, x0=None, t0=None)
