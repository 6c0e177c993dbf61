"""`stickslip continue`: a branch of periodic orbits of H, with its folds, period doublings
and grazings (issue 12)."""

from __future__ import annotations

import numpy as np

from ... import plots
from ...core._runner import check_size
from ...core.metadata import describe
from ...plots.orbits import draw_branch, draw_curves
from .options import (
    add_oscillator_options,
    add_output_options,
    check_outputs,
    finish,
    oscillator_from,
    subcommand,
)

__all__ = ["register"]

_DIAGRAM = {"n": 50, "transient": 500}   # the --diagram's bifurcation, per value
_DIAGRAM_BYTES = 4500     # memory a --diagram value holds, followed both ways (measured)

EXAMPLES = {
    "continue": "stickslip continue --M 1 --N 3 --eta 2.45 --parameter eta --range 2.3 2.6 "
                "--diagram 200   # the hysteresis loop of Fig. 3(b): two folds",
    "continue --curve": "stickslip continue --M 1 --N 3 --eta 2.45 --parameter eta --range "
                        "2.3 2.6 --curve fold --parameter2 u0 --range2 0.2 0.3 -o folds.nc"
                        "   # the folds' curves in (eta, u0); plot-map --curves folds.nc",
    "continue --curve grazing": "stickslip continue --M 1 --N 3 --eta 2.45 --parameter xv "
                                "--range 0.65 1.4 --curve grazing --parameter2 eta --range2 "
                                "2.42 2.48 -o grazings.nc   # where the stick's needed "
                                "friction touches x_fs, in (xv, eta)",
}


def _check_plane(args, osc) -> None:
    """--parameter (and --parameter2) continuable and their ranges holding the start: the
    same checks as ``continuation``'s, made first."""
    from ...analysis.orbits.problem import check_bounds, check_continuable, value_of
    pairs = [(args.parameter, args.range)]
    if args.curve:                      # _check has set both
        pairs.append((args.parameter2, args.range2))
    for name, rng in pairs:
        check_bounds(tuple(rng), value_of(osc, check_continuable(osc, name)), name)


def cmd_continue(args):
    from ...analysis.bifurcation import bifurcation
    from ...analysis.orbits import continuation, find_orbit
    osc = oscillator_from(args)
    _check_plane(args, osc)             # before the start orbit is sought (which takes time)
    orb = find_orbit(osc, phi=args.phi, period=args.period, direction=args.direction,
                     transient=args.transient)
    print(f"start: {orb}")
    branch = continuation(orb, args.parameter, tuple(args.range), ds_max=args.ds_max,
                          max_points=args.max_points)
    print(f"{branch.sizes['s']} points; special points:")
    for sp in branch.special:
        print(f"  {sp.kind:17s} {sp.parameter} = {sp.value:.12f} (+- {sp.error:.0e})"
              f"  {sp.detail}")
    if args.curve:
        return _curves(args, osc, branch)
    diagram = None
    if args.diagram:
        values = np.linspace(*args.range, args.diagram)
        diagram = bifurcation(osc, args.parameter, values, **_DIAGRAM, follow="both",
                              lyapunov=False)
    title = plots.parameter_title(branch.attrs, skip=(args.parameter,))
    finish(args, branch, lambda: draw_branch(branch, diagram, title))


def _curves(args, osc, branch):
    """--curve KIND: the curve of each KIND point of the branch in the plane (--parameter,
    --parameter2), one file (``join_curves``), drawn in the plane's box."""
    from ...analysis.orbits.curves import GRAZING_CURVES
    from ...analysis.orbits.plane import curves_through, join_curves
    names = (args.parameter, args.parameter2)
    bounds = (tuple(args.range), tuple(args.range2))
    kinds = GRAZING_CURVES if args.curve == "grazing" else (args.curve,)
    points = [sp for sp in branch.special if sp.kind in kinds]
    if not points:
        raise ValueError(f"--curve {args.curve}: the branch has no {args.curve} point in "
                         f"{args.parameter} in {list(args.range)}; its special points: "
                         + (", ".join(sp.kind for sp in branch.special) or "none"))
    curves, starts = curves_through(points, names, bounds, max_points=args.max_points,
                                    kinds=kinds)
    for c, sp in zip(curves, starts):
        print(f"{sp.kind} curve from {sp.parameter} = {sp.value:.12f}: {c.sizes['s']} "
              f"points; ends: {'; '.join(e.detail for e in c.special if e.kind == 'end')}")
    ds = describe(join_curves(curves, starts, osc, names, bounds),
                  f"stickslip continue --curve {args.curve}: {args.curve} curves of the "
                  f"period-{args.period} orbit in ({names[0]}, {names[1]})")

    def draw():
        ax = plots.new_axes()
        ax.set_xlim(*bounds[0])
        ax.set_ylim(*bounds[1])
        ax.set_xlabel(plots.label(args.parameter))
        ax.set_ylabel(plots.label(args.parameter2))
        ax.set_title(plots.parameter_title(ds.attrs, skip=names), fontsize=9, wrap=True)
        return draw_curves(ds, ax, *(n.replace("[", "_").replace("]", "") for n in names))
    finish(args, ds, draw)


def register(sub) -> None:
    p = subcommand(sub, "continue", "continue a periodic orbit of the map H in one parameter "
                   "(folds, period doublings, grazings), or its folds, period doublings or "
                   "grazings in two", cmd_continue, "\n  ".join(EXAMPLES.values()))
    add_oscillator_options(p)
    g = p.add_argument_group("the orbit to start from (default: the attractor)")
    g.add_argument("--period", type=int, default=1, help="breakaways per cycle (default 1)")
    g.add_argument("--phi", type=float, default=None,
                   help="guess of a breakaway phase (default: the attractor's)")
    g.add_argument("--direction", type=int, choices=(1, -1), default=None,
                   help="slip direction after that breakaway (default: both tried)")
    g.add_argument("--transient", type=int, default=500,
                   help="breakaways to the attractor when no --phi (default 500)")
    p.add_argument("--parameter", default="eta",
                   help="eta, u0, lam, xfk, xfs, xv, amplitudes[k] or phases[k] (default eta)")
    p.add_argument("--range", nargs=2, type=float, metavar=("LO", "HI"), required=True,
                   help="continue between these parameter values (must hold the start)")
    p.add_argument("--ds-max", type=float, default=None,
                   help="largest arclength step in (phi, parameter) (default range/20)")
    p.add_argument("--max-points", type=int, default=2000, help="bound on points (2000)")
    g = p.add_argument_group("two-parameter curves (instead of the branch)")
    g.add_argument("--curve", choices=("fold", "period-doubling", "grazing",
                                        "tangent-breakaway"), default=None,
                   help="continue every point of this kind on the branch in the plane "
                        "(--parameter, --parameter2; grazing: every grazing-stick, "
                        "grazing-slip and stick-reversal point; tangent-breakaway: the "
                        "curve where the branch's end at a tangent breakaway moves); writes "
                        "the curves (plot-map --curves)")
    g.add_argument("--parameter2", default=None,
                   help="the second parameter of the plane (default u0)")
    g.add_argument("--range2", nargs=2, type=float, metavar=("LO", "HI"), default=None,
                   help="the plane's range of --parameter2 (needed with --curve)")
    p.add_argument("--diagram", type=int, default=0, metavar="NUM",
                   help="draw the branch over a brute-force diagram of NUM values, followed "
                        "both ways (default 0: none)")
    add_output_options(p, "branch")
    p.set_defaults(check=_check)


def _check_diagram(num: int) -> None:
    """--diagram NUM: 0 (none) or a number of values within the size limits (two runs of
    transient + n breakaways a value, followed both ways)."""
    if num < 0:
        raise ValueError(f"--diagram must be an integer >= 0 (0: no diagram); got {num}")
    check_size("--diagram", num * _DIAGRAM_BYTES, num * 2 * sum(_DIAGRAM.values()))


def _check(args) -> None:
    """Before any work: --diagram, --parameter2 and --range2 only with --curve (without it
    they would be ignored), --range2 with --curve, a plane of two parameters, then the
    outputs."""
    _check_diagram(args.diagram)
    if not args.curve:
        given = [o for o, v in (("--parameter2", args.parameter2), ("--range2", args.range2))
                 if v is not None]
        if given:
            raise ValueError(f"{' and '.join(given)} only apply with --curve (a curve in the "
                             f"plane of --parameter and --parameter2); without --curve the "
                             f"branch is continued in --parameter alone")
        return check_outputs(args)
    args.parameter2 = args.parameter2 or "u0"
    if args.range2 is None:
        raise ValueError(f"--curve {args.curve} needs --range2 LO HI, the range of "
                         f"--parameter2 {args.parameter2}")
    from ...analysis.orbits.problem import check_plane
    check_plane((args.parameter, args.parameter2), ("--parameter", "--parameter2"))
    check_outputs(args)
