"""`stickslip bifurcation`: a bifurcation diagram against one parameter."""

from __future__ import annotations

import numpy as np

from ... import plots
from ...core._runner import check_size
from ...core.metadata import describe
from .options import (Interrupted, add_backend_option, add_length_options,
                      add_oscillator_options, add_output_options, finish, interrupt_said_once,
                      oscillator_from, start_kwargs, subcommand)

__all__ = ["register"]

EXAMPLES = {
    "bifurcation": "stickslip bifurcation --M 1 --N 3 --parameter eta --range 2.3 2.6 "
                   "--num 300 --follow both   # the jump of Fig. 3(b)",
}


def cmd_bifurcation(args):
    from ...analysis.bifurcation import NOT_COMPUTED, bifurcation
    osc = oscillator_from(args)
    lo, hi = args.range
    if args.num < 1:
        raise ValueError(f"--num must be an integer >= 1; got {args.num}")
    check_size("--num", 8 * args.num)                  # before linspace allocates
    values = np.linspace(lo, hi, args.num)
    follow = {"no": False}.get(args.follow, args.follow)
    lyap = False if args.no_lyapunov else (args.lyapunov_iterates or True)
    with interrupt_said_once():
        ds = bifurcation(osc, args.parameter, values, n=args.n, transient=args.transient,
                         follow=follow, lyapunov=lyap, backend=args.backend,
                         **start_kwargs(args))
    describe(ds, ds.attrs["title"])
    print(motion_counts(ds["motion"]) + (" (interrupted)" if ds.attrs["interrupted"] else ""))
    finish(args, ds, lambda: plots.plot_bifurcation(
        ds, title=plots.parameter_title(ds.attrs, skip=(args.parameter,))))
    if ds.attrs["interrupted"]:
        done = int((ds["motion"] != NOT_COMPUTED).sum())
        raise Interrupted(f"kept the {done} of {ds['motion'].size} diagram points finished, "
                          f"in {args.out} (the others: motion {NOT_COMPUTED!r}); run the same "
                          "command again to compute them all")


def motion_counts(motion) -> str:
    """The motions of a diagram counted per parameter value: "periodic: 250, chaotic: 50",
    one such list per sweep when followed both ways (each sweep visits every value)."""
    def counted(values):
        kinds, counts = np.unique(values, return_counts=True)
        return ", ".join(f"{m}: {c}" for m, c in zip(kinds, counts))
    if "sweep" not in motion.dims:
        return counted(motion.values)
    return "; ".join(f"{s}: {counted(motion.sel(sweep=s).values)}"
                     for s in motion["sweep"].values)


def register(sub) -> None:
    p = subcommand(sub, "bifurcation", "bifurcation diagram of x against one parameter",
                   cmd_bifurcation, EXAMPLES["bifurcation"])
    add_oscillator_options(p)
    p.add_argument("--parameter", default="eta",
                   help="eta, u0, lam, xfk, xfs, xv, or amplitudes[k] (default eta)")
    p.add_argument("--range", nargs=2, type=float, metavar=("LO", "HI"), required=True,
                   help="parameter values from LO to HI")
    p.add_argument("--num", type=int, default=500, help="number of values (default 500)")
    add_length_options(p, 200, "breakaways kept per value",
                       dropped="breakaways discarded per value")
    p.add_argument("--follow", choices=("no", "forward", "backward", "both"), default="no",
                   help="carry each value's final state to the next (default no)")
    p.add_argument("--lyapunov-iterates", type=int, default=None,
                   help="iterates for the exponent (default: --n)")
    p.add_argument("--no-lyapunov", action="store_true", help="skip the exponents")
    add_backend_option(p)
    add_output_options(p, "bifurcation")
