"""What every ``stickslip`` subcommand shares: one-line errors, the oscillator's options,
the output options, and writing a Dataset and its figure."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from ... import plots
from ...core.model import Oscillator

__all__ = ["add_oscillator_options", "add_output_options", "oscillator_from", "write_data",
           "subcommand", "fail", "Parser", "start_kwargs", "dataset_attrs", "finish"]


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) and examples kept as written."""

    def __init__(self, *a, **kw):
        kw.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*a, **kw)

    def error(self, message):
        fail(message)


def fail(message, code=2):
    print(f"stickslip: error: {message}", file=sys.stderr)
    raise SystemExit(code)


# -- shared options ----------------------------------------------------------------------
def add_oscillator_options(p):
    """The oscillator's parameters (defaults: eq. 22 with M = N = 1)."""
    d = Oscillator()
    g = p.add_argument_group("oscillator (paper eq. 6; defaults eq. 22)")
    g.add_argument("--eta", type=float, default=d.eta, help="omega_1/omega_0 (default 2/3)")
    g.add_argument("--M", type=int, default=d.M, help="nu = M/N (default 1)")
    g.add_argument("--N", type=int, default=d.N, help="nu = M/N (default 1)")
    for name, what in (("u0", "excitation amplitude"), ("lam", "damping ratio lambda"),
                       ("xfk", "kinetic friction x_fk"), ("xfs", "static friction x_fs"),
                       ("xv", "belt speed x_v")):
        g.add_argument(f"--{name}", type=float, default=getattr(d, name),
                       help=f"{what} (default {getattr(d, name):g})")
    g.add_argument("--harmonic", action="append", metavar="A,n[,psi]",
                   help="general forcing: a harmonic A cos(n omega tau + psi) with omega = "
                        "eta/N (repeat for several; replaces u0, M)")
    s = p.add_argument_group("start (default: stuck on the belt at x = 0, tau = 0)")
    s.add_argument("--x0", type=float, default=0.0)
    s.add_argument("--v0", type=float, default=None, help="default: belt speed x_v (stuck)")
    s.add_argument("--t0", type=float, default=0.0)


def add_output_options(p, default_stem):
    g = p.add_argument_group("output")
    g.add_argument("-o", "--out", default=f"{default_stem}.nc", metavar="FILE",
                   help=f"data file, .nc (NetCDF) or .csv (default {default_stem}.nc)")
    g.add_argument("--figure", metavar="FILE",
                   help="figure file, .png or .pdf (default: the data file's name, .png)")
    g.add_argument("--no-figure", action="store_true", help="do not draw a figure")


def oscillator_from(args) -> Oscillator:
    """The Oscillator the options describe (ValueError on a bad value)."""
    friction = {k: getattr(args, k) for k in ("lam", "xfk", "xfs", "xv")}
    if not args.harmonic:
        return Oscillator(eta=args.eta, M=args.M, N=args.N, u0=args.u0, **friction)
    amps, mults, phases = [], [], []
    for h in args.harmonic:
        parts = h.split(",")
        try:
            if len(parts) not in (2, 3):
                raise ValueError
            amps.append(float(parts[0]))
            mults.append(int(parts[1]))
            phases.append(float(parts[2]) if len(parts) == 3 else 0.0)
        except ValueError:
            raise ValueError(f"--harmonic must be A,n or A,n,psi (amplitude, integer "
                             f"multiple, phase); got {h!r}") from None
    return Oscillator.general(args.eta / args.N, amps, mults, phases, **friction)


def start_kwargs(args):
    return dict(x0=args.x0, v0=args.v0, t0=args.t0)


# -- data and figures ------------------------------------------------------------------
def write_data(ds, path) -> list[Path]:
    """Write a Dataset: NetCDF for .nc; for .csv one table per set of dimensions (the
    first at ``path``, others at path_<dims>.csv).  Returns the paths written."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".csv":
        groups = {}
        for name, var in ds.data_vars.items():
            groups.setdefault(var.dims, []).append(name)
        out = []
        for i, (dims, names) in enumerate(groups.items()):
            p = path if i == 0 else path.with_name(f"{path.stem}_{'_'.join(dims)}.csv")
            ds[names].to_dataframe().to_csv(p)
            out.append(p)
        return out
    if path.suffix != ".nc":
        raise ValueError(f"--out must end in .nc or .csv; got {path.name!r}")
    ds.to_netcdf(path, engine="scipy")
    return [path]


def dataset_attrs(osc: Oscillator, **more) -> dict:
    a = {k: (np.asarray(v, float) if isinstance(v, tuple) else v)
         for k, v in osc.params().items()}
    a.update({k: ("" if v is None else v) for k, v in more.items()})
    return a


def finish(args, ds, draw):
    """Write the data and the figure; print where they are."""
    fig = Path(args.figure) if args.figure else Path(args.out).with_suffix(".png")
    if not args.no_figure and fig.suffix not in (".png", ".pdf"):
        raise ValueError(f"--figure must end in .png or .pdf; got {fig.name!r}")
    written = write_data(ds, args.out)
    if not args.no_figure:
        written += plots.save(draw(), fig)
    for p in written:
        print(f"wrote {p}")


def subcommand(subparsers, name, help, func, example):
    p = subparsers.add_parser(name, help=help, description=f"{help}\n\nexample:\n  "
                              f"{example}")
    p.set_defaults(func=func)
    return p


