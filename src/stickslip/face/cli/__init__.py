"""The ``stickslip`` command: one module per command group, each with ``register(sub)``.

Each subcommand takes the oscillator's parameters as options (``--eta 2.304 --M 3 --N 5``),
writes its data (NetCDF through xarray, or CSV when the output name ends in .csv) and a
figure.  A bad option is one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys

from ..._version import __version__
from . import (attractors, certify, diagrams, explore, export, orbit, orbits, reproduce,
               sweeps, system)
from .options import Parser, oscillator_from, run, write_data

__all__ = ["main", "build_parser", "oscillator_from", "write_data"]

#: the command groups, in the order of ``stickslip --help``
GROUPS = (orbit, system, diagrams, orbits, certify, attractors, reproduce, sweeps, export,
          explore)


def build_parser() -> argparse.ArgumentParser:
    examples = [e for g in GROUPS for e in getattr(g, "EXAMPLES", {}).values()]
    parser = Parser(prog="stickslip", description=(
        "Dry-friction (stick-slip) oscillator of Cheng & Zu: exact simulation, the "
        "stick-to-slip map, Lyapunov exponents, Poincare sections, bifurcation diagrams.\n\n"
        "examples:\n  " + "\n  ".join(examples)))
    parser.add_argument("--version", action="version", version=f"stickslip {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for g in GROUPS:
        g.register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    return run(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
