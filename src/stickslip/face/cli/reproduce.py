"""`stickslip reproduce`: every figure of the paper, its data and report."""

from __future__ import annotations

from .options import CREATES_FOLDERS, Interrupted, check_output, interrupt_said_once, subcommand

__all__ = ["register"]

EXAMPLES = {
    "reproduce": "stickslip reproduce --out figures           # every figure + report.md",
}


def cmd_reproduce(args):
    from ..reproduce import reproduce
    with interrupt_said_once():
        rep = reproduce(args.out, quick=args.quick, format=args.format, dpi=args.dpi)
    print(f"{len(rep.files)} files in {rep.out} ({rep.seconds['total']:.1f} s); report: "
          f"{rep.out / 'report.md'}" + (" (interrupted)" if rep.interrupted else ""))
    if rep.interrupted:
        files = f"{len(rep.files)} file" + ("s" if len(rep.files) != 1 else "")
        raise Interrupted(f"kept the {files} finished in {rep.out} "
                          f"({rep.out / 'report.md'} reports what they hold); run the same "
                          "command again to compute every figure")


def register(sub) -> None:
    p = subcommand(sub, "reproduce", "every figure of the paper, its data and report.md",
                   cmd_reproduce, EXAMPLES["reproduce"])
    p.add_argument("--out", default="stickslip-figures", metavar="DIR",
                   help=f"output folder (default stickslip-figures; checked before any "
                   f"work; {CREATES_FOLDERS})")
    p.set_defaults(check=lambda args: check_output(args.out, "--out", folder=True))
    p.add_argument("--quick", action="store_true", help="coarser grids, same figures (<30 s)")
    p.add_argument("--format", choices=("png", "pdf", "svg"), default="png",
                   help="figure format (default png; pdf and svg are vector, their point "
                   "clouds rasterized at --dpi)")
    p.add_argument("--dpi", type=float, default=None,
                   help="resolution: of a PNG (default 110) or of a PDF/SVG's point clouds "
                   "(default 300, for print)")
