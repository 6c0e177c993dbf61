"""The ``stickslip`` command: simulate, map, lyapunov, poincare, bifurcation, reproduce.

Each subcommand takes the oscillator's parameters as options (``--eta 2.304 --M 3 --N 5``),
writes its data (NetCDF through xarray, or CSV when the output name ends in .csv) and a
figure.  A bad option is one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from . import plots
from .model import Oscillator

__all__ = ["main", "build_parser", "oscillator_from", "write_data"]


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) and examples kept as written."""

    def __init__(self, *a, **kw):
        kw.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*a, **kw)

    def error(self, message):
        _fail(message)


def _fail(message, code=2):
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


def _start(args):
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


def _attrs(osc: Oscillator, **more) -> dict:
    a = {k: (np.asarray(v, float) if isinstance(v, tuple) else v)
         for k, v in osc.params().items()}
    a.update({k: ("" if v is None else v) for k, v in more.items()})
    return a


def _finish(args, ds, draw):
    """Write the data and the figure; print where they are."""
    fig = Path(args.figure) if args.figure else Path(args.out).with_suffix(".png")
    if not args.no_figure and fig.suffix not in (".png", ".pdf"):
        raise ValueError(f"--figure must end in .png or .pdf; got {fig.name!r}")
    written = write_data(ds, args.out)
    if not args.no_figure:
        written += plots.save(draw(), fig)
    for p in written:
        print(f"wrote {p}")


# -- subcommands -----------------------------------------------------------------------
def cmd_simulate(args):
    import xarray as xr
    from .simulate import simulate
    osc = oscillator_from(args)
    traj = simulate(osc, args.t_end, dt=args.dt, **_start(args))
    ev = traj.events
    ds = xr.Dataset({"x": ("tau", traj.x), "v": ("tau", traj.v),
                     "event_time": ("event", ev.time), "event_x": ("event", ev.x),
                     "event_kind": ("event", ev.kind.astype(str)),
                     "event_mode": ("event", ev.mode.astype(np.int32))},
                    coords={"tau": traj.t},
                    attrs=_attrs(osc, stop_reason=traj.stop_reason, **_start(args)))
    print(f"{len(ev)} switching events in [{args.t0:g}, {args.t_end:g}]"
          + (f"; stopped: {traj.stop_reason}" if traj.stop_reason else ""))
    draw = (lambda: plots.plot_phase_portrait(traj)) if args.phase_portrait else \
        (lambda: plots.plot_time_series(traj))
    _finish(args, ds, draw)


def cmd_map(args):
    import xarray as xr
    from .maps import stick_slip_map
    osc = oscillator_from(args)
    orbit = stick_slip_map(osc, args.n, args.transient, **_start(args))
    ds = xr.Dataset({"t": ("iterate", orbit.t), "phi": ("iterate", orbit.phi),
                     "x": ("iterate", orbit.x),
                     "direction": ("iterate", orbit.direction.astype(np.int32)),
                     "derivative": ("iterate", orbit.derivative)},
                    attrs=_attrs(osc, stop_reason=orbit.stop_reason, transient=args.transient,
                                 **_start(args)))
    print(f"{len(orbit)} breakaways" + (f"; stopped: {orbit.stop_reason}"
                                        if orbit.stop_reason else ""))

    def draw():
        ax = plots.new_axes()
        ax.plot(orbit.phi[:-1], orbit.phi[1:], ".", ms=1.5, color=plots.STYLE["colors"][0])
        ax.set_xlabel(r"$\varphi_n$")
        ax.set_ylabel(r"$\varphi_{n+1}$")
        return ax
    _finish(args, ds, draw)


def cmd_lyapunov(args):
    import xarray as xr
    from .analysis import lyapunov
    osc = oscillator_from(args)
    res = lyapunov(osc, args.n, args.transient, **_start(args))
    ds = xr.Dataset({"running": ("iterate", res.running)},
                    attrs=_attrs(osc, exponent=res.exponent, error=res.error,
                                 flow_exponent=res.flow_exponent, iterates=res.n,
                                 stop_reason=res.stop_reason, **_start(args)))
    print(f"Lyapunov exponent {res.exponent:.6g} +- {res.error:.2g} per iterate of H "
          f"({res.n} iterates); flow exponent {res.flow_exponent:.6g} per unit time"
          + (f"; stopped: {res.stop_reason}" if res.stop_reason else ""))
    _finish(args, ds, lambda: plots.plot_lyapunov(res))


def cmd_poincare(args):
    import xarray as xr
    from .analysis import poincare_section
    osc = oscillator_from(args)
    sec = poincare_section(osc, args.n, args.phase, args.transient, **_start(args))
    ds = xr.Dataset({"x": ("point", sec.x), "v": ("point", sec.v), "t": ("point", sec.t),
                     "mode": ("point", sec.mode.astype(np.int32))},
                    attrs=_attrs(osc, phase=sec.phase, stop_reason=sec.stop_reason,
                                 **_start(args)))
    print(f"{len(sec.x)} section points at phi = {sec.phase:g}"
          + (f"; stopped: {sec.stop_reason}" if sec.stop_reason else ""))
    _finish(args, ds, lambda: plots.plot_poincare(sec))


def cmd_bifurcation(args):
    from .bifurcation import bifurcation
    osc = oscillator_from(args)
    lo, hi = args.range
    if args.num < 1:
        raise ValueError(f"--num must be an integer >= 1; got {args.num}")
    values = np.linspace(lo, hi, args.num)
    follow = {"no": False}.get(args.follow, args.follow)
    lyap = False if args.no_lyapunov else (args.lyapunov_iterates or True)
    ds = bifurcation(osc, args.parameter, values, n=args.n, transient=args.transient,
                     follow=follow, lyapunov=lyap, **_start(args))
    motions, counts = np.unique(ds["motion"].values, return_counts=True)
    print(", ".join(f"{m}: {c}" for m, c in zip(motions, counts))
          + (" (interrupted)" if ds.attrs["interrupted"] else ""))
    _finish(args, ds, lambda: plots.plot_bifurcation(ds))


def cmd_reproduce(args):
    from .reproduce import reproduce
    rep = reproduce(args.out, quick=args.quick)
    print(f"{len(rep.files)} files in {rep.out} ({rep.seconds['total']:.1f} s); report: "
          f"{rep.out / 'report.md'}" + (" (interrupted)" if rep.interrupted else ""))


# -- the parser ------------------------------------------------------------------------
_EXAMPLES = {
    "simulate": "stickslip simulate --eta 2.304 --M 3 --N 5 --t-end 200 --dt 0.02",
    "map": "stickslip map --eta 2.304 --M 3 --N 5 --n 2000 -o map.csv",
    "lyapunov": "stickslip lyapunov --eta 2.304 --M 3 --N 5 --n 100000   # Fig. 4(b)",
    "poincare": "stickslip poincare --eta 2.304 --M 3 --N 5 --n 4000      # Fig. 4(a)",
    "bifurcation": "stickslip bifurcation --M 1 --N 3 --parameter eta --range 2.3 2.6 "
                   "--num 300 --follow both   # the jump of Fig. 3(b)",
    "reproduce": "stickslip reproduce --out figures           # every figure + report.md",
}


def _sub(subparsers, name, help, func):
    p = subparsers.add_parser(name, help=help, description=f"{help}\n\nexample:\n  "
                              f"{_EXAMPLES[name]}")
    p.set_defaults(func=func)
    return p


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="stickslip", description=(
        "Dry-friction (stick-slip) oscillator of Cheng & Zu: exact simulation, the "
        "stick-to-slip map, Lyapunov exponents, Poincare sections, bifurcation diagrams.\n\n"
        "examples:\n  " + "\n  ".join(_EXAMPLES.values())))
    from . import __version__
    parser.add_argument("--version", action="version", version=f"stickslip {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = _sub(sub, "simulate", "integrate the motion exactly, with dense samples", cmd_simulate)
    add_oscillator_options(p)
    p.add_argument("--t-end", type=float, default=100.0, help="final time tau (default 100)")
    p.add_argument("--dt", type=float, default=0.05, help="sample spacing (default 0.05)")
    p.add_argument("--phase-portrait", action="store_true",
                   help="draw (x, x') instead of the time series")
    add_output_options(p, "simulate")

    p = _sub(sub, "map", "iterate the stick-to-slip map H (eq. 20)", cmd_map)
    add_oscillator_options(p)
    p.add_argument("--n", type=int, default=1000, help="breakaways kept (default 1000)")
    p.add_argument("--transient", type=int, default=500, help="discarded first (default 500)")
    add_output_options(p, "map")

    p = _sub(sub, "lyapunov", "Lyapunov exponent of H (eq. 21) and its convergence",
             cmd_lyapunov)
    add_oscillator_options(p)
    p.add_argument("--n", type=int, default=10_000, help="iterates (default 10000)")
    p.add_argument("--transient", type=int, default=500, help="discarded first (default 500)")
    add_output_options(p, "lyapunov")

    p = _sub(sub, "poincare", "Poincare section at phase phi (eq. 18)", cmd_poincare)
    add_oscillator_options(p)
    p.add_argument("--n", type=int, default=2000, help="section points (default 2000)")
    p.add_argument("--phase", type=float, default=0.0, help="phi_0 in [0, 2 pi) (default 0)")
    p.add_argument("--transient", type=int, default=200,
                   help="forcing periods discarded first (default 200)")
    add_output_options(p, "poincare")

    p = _sub(sub, "bifurcation", "bifurcation diagram of x against one parameter",
             cmd_bifurcation)
    add_oscillator_options(p)
    p.add_argument("--parameter", default="eta",
                   help="eta, u0, lam, xfk, xfs, xv, or amplitudes[k] (default eta)")
    p.add_argument("--range", nargs=2, type=float, metavar=("LO", "HI"), required=True,
                   help="parameter values from LO to HI")
    p.add_argument("--num", type=int, default=500, help="number of values (default 500)")
    p.add_argument("--n", type=int, default=200, help="breakaways kept per value (200)")
    p.add_argument("--transient", type=int, default=500, help="discarded per value (500)")
    p.add_argument("--follow", choices=("no", "forward", "backward", "both"), default="no",
                   help="carry each value's final state to the next (default no)")
    p.add_argument("--lyapunov-iterates", type=int, default=None,
                   help="iterates for the exponent (default: --n)")
    p.add_argument("--no-lyapunov", action="store_true", help="skip the exponents")
    add_output_options(p, "bifurcation")

    p = _sub(sub, "reproduce", "every figure of the paper, its data and report.md",
             cmd_reproduce)
    p.add_argument("--out", default="stickslip-figures", metavar="DIR",
                   help="output folder (default stickslip-figures)")
    p.add_argument("--quick", action="store_true", help="coarser grids, same figures (<30 s)")

    try:
        from . import sweeps_cli
    except ImportError:
        sweeps_cli = None
    if sweeps_cli is not None:
        sweeps_cli.register(sub)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    try:
        args.func(args)
    except ValueError as e:
        _fail(str(e))
    except KeyboardInterrupt:
        _fail("interrupted", code=130)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
