"""`stickslip reproduce`: every figure of the paper, its data and report."""

from __future__ import annotations

from .options import subcommand

__all__ = ["register"]

EXAMPLES = {
    "reproduce": "stickslip reproduce --out figures           # every figure + report.md",
}


def cmd_reproduce(args):
    from ..reproduce import reproduce
    rep = reproduce(args.out, quick=args.quick)
    print(f"{len(rep.files)} files in {rep.out} ({rep.seconds['total']:.1f} s); report: "
          f"{rep.out / 'report.md'}" + (" (interrupted)" if rep.interrupted else ""))


def register(sub) -> None:
    p = subcommand(sub, "reproduce", "every figure of the paper, its data and report.md",
                   cmd_reproduce, EXAMPLES["reproduce"])
    p.add_argument("--out", default="stickslip-figures", metavar="DIR",
                   help="output folder (default stickslip-figures)")
    p.add_argument("--quick", action="store_true", help="coarser grids, same figures (<30 s)")
