"""`stickslip simulate`, `map`, `lyapunov`, `poincare`: one orbit of one oscillator."""

from __future__ import annotations

import numpy as np

from ... import plots
from ...core.metadata import describe, start_attrs
from .options import (add_length_options, add_oscillator_options, add_output_options,
                      dataset_attrs, finish, nothing_written_yet, oscillator_from,
                      start_kwargs, subcommand)

__all__ = ["register"]

EXAMPLES = {
    "simulate": "stickslip simulate --eta 2.304 --M 3 --N 5 --t-end 200 --dt 0.02",
    "map": "stickslip map --eta 2.304 --M 3 --N 5 --n 2000 -o map.csv",
    "lyapunov": "stickslip lyapunov --eta 2.304 --M 3 --N 5 --n 100000   # Fig. 4(b)",
    "poincare": "stickslip poincare --eta 2.304 --M 3 --N 5 --n 4000      # Fig. 4(a)",
}


def cmd_simulate(args):
    import xarray as xr
    from ...core.simulate import simulate
    osc = oscillator_from(args)
    with nothing_written_yet():
        traj = simulate(osc, args.t_end, dt=args.dt, transient=args.transient_time,
                        **start_kwargs(args))
    ev = traj.events
    ds = xr.Dataset({"x": ("tau", traj.x), "v": ("tau", traj.v),
                     "event_time": ("event", ev.time), "event_x": ("event", ev.x),
                     "event_kind": ("event", ev.kind.astype(str)),
                     "event_mode": ("event", ev.mode.astype(np.int32))},
                    coords={"tau": traj.t},
                    attrs=dataset_attrs(osc, stop_reason=traj.stop_reason, t_end=args.t_end,
                                        dt=args.dt, transient=args.transient_time,
                                        transient_unit="time tau",
                                        **start_attrs(**start_kwargs(args))))
    describe(ds, "stickslip simulate: the motion in time, exact between switching events")
    print(f"{len(ev)} switching events in [{traj.start[0]:g}, {args.t_end:g}]"
          + (f"; stopped: {traj.stop_reason}" if traj.stop_reason else ""))
    title = plots.parameter_title(osc.params())
    draw = (lambda: plots.plot_phase_portrait(traj, title=title)) if args.phase_portrait else \
        (lambda: plots.plot_time_series(traj, title=title))
    finish(args, ds, draw)


def cmd_map(args):
    import xarray as xr
    from ...core.maps import stick_slip_map
    osc = oscillator_from(args)
    with nothing_written_yet():
        orbit = stick_slip_map(osc, args.n, args.transient, **start_kwargs(args))
    ds = xr.Dataset({"t": ("iterate", orbit.t), "phi": ("iterate", orbit.phi),
                     "x": ("iterate", orbit.x),
                     "direction": ("iterate", orbit.direction.astype(np.int32)),
                     "derivative": ("iterate", orbit.derivative)},
                    attrs=dataset_attrs(osc, stop_reason=orbit.stop_reason, n=args.n,
                                        transient=args.transient, transient_unit="breakaways",
                                        period=orbit.period, **start_attrs(**start_kwargs(args))))
    describe(ds, "stickslip map: breakaways of the stick-to-slip map H (eq. 20)")
    print(f"{len(orbit)} breakaways" + (f"; stopped: {orbit.stop_reason}"
                                        if orbit.stop_reason else ""))

    def draw():
        ax = plots.new_axes()
        ax.plot(orbit.phi[:-1], orbit.phi[1:], ".", ms=1.5, color=plots.STYLE["colors"][0])
        ax.set_xlabel(r"$\varphi_n$")
        ax.set_ylabel(r"$\varphi_{n+1}$")
        ax.set_title(plots.parameter_title(osc.params()), fontsize=plots.STYLE["font"] + 1,
                     wrap=True)
        return ax
    finish(args, ds, draw)


def cmd_lyapunov(args):
    import xarray as xr
    from ...analysis.exponents import lyapunov
    osc = oscillator_from(args)
    with nothing_written_yet():
        res = lyapunov(osc, args.n, args.transient, **start_kwargs(args))
    ds = xr.Dataset({"running": ("iterate", res.running)},
                    attrs=dataset_attrs(osc, exponent=res.exponent, error=res.error,
                                        flow_exponent=res.flow_exponent, iterates=res.n,
                                        n=args.n, transient=args.transient,
                                        transient_unit="breakaways",
                                        stop_reason=res.stop_reason,
                                        **start_attrs(**start_kwargs(args))))
    describe(ds, "stickslip lyapunov: Lyapunov exponent of the map H (eq. 21)")
    print(f"Lyapunov exponent {res.exponent:.6g} +- {res.error:.2g} per iterate of H "
          f"({res.n} iterates); flow exponent {res.flow_exponent:.6g} per unit time"
          + (f"; stopped: {res.stop_reason}" if res.stop_reason else ""))
    finish(args, ds, lambda: plots.plot_lyapunov(res, title=plots.parameter_title(osc.params())))


def cmd_poincare(args):
    import xarray as xr
    from ...analysis.sections import poincare_section
    osc = oscillator_from(args)
    with nothing_written_yet():
        sec = poincare_section(osc, args.n, args.phase, args.transient_periods,
                               **start_kwargs(args))
    ds = xr.Dataset({"x": ("point", sec.x), "v": ("point", sec.v), "t": ("point", sec.t),
                     "mode": ("point", sec.mode.astype(np.int32))},
                    attrs=dataset_attrs(osc, phase=sec.phase, stop_reason=sec.stop_reason,
                                        n=args.n, transient=args.transient_periods,
                                        transient_unit="forcing periods",
                                        **start_attrs(**start_kwargs(args))))
    describe(ds, "stickslip poincare: Poincare section at phase phi (eq. 18)")
    print(f"{len(sec.x)} section points at phi = {sec.phase:g}"
          + (f"; stopped: {sec.stop_reason}" if sec.stop_reason else ""))
    finish(args, ds, lambda: plots.plot_poincare(
        sec, title=plots.parameter_title(osc.params()) + rf", $\varphi_0$={sec.phase:g}"))


def register(sub) -> None:
    p = subcommand(sub, "simulate", "integrate the motion exactly, with dense samples",
                   cmd_simulate, EXAMPLES["simulate"])
    add_oscillator_options(p)
    p.add_argument("--t-end", type=float, default=100.0, help="final time tau (default 100)")
    p.add_argument("--dt", type=float, default=0.05, help="sample spacing (default 0.05)")
    p.add_argument("--transient-time", type=float, default=0.0, metavar="TAU",
                   help="time tau integrated first and not kept (default 0)")
    p.add_argument("--phase-portrait", action="store_true",
                   help="draw (x, x') instead of the time series")
    add_output_options(p, "simulate")

    p = subcommand(sub, "map", "iterate the stick-to-slip map H (eq. 20)",
                   cmd_map, EXAMPLES["map"])
    add_oscillator_options(p)
    add_length_options(p, 1000, "breakaways kept")
    add_output_options(p, "map")

    p = subcommand(sub, "lyapunov", "Lyapunov exponent of H (eq. 21) and its convergence",
                   cmd_lyapunov, EXAMPLES["lyapunov"])
    add_oscillator_options(p)
    add_length_options(p, 10_000, "iterates")
    add_output_options(p, "lyapunov")

    p = subcommand(sub, "poincare", "Poincare section at phase phi (eq. 18)",
                   cmd_poincare, EXAMPLES["poincare"])
    add_oscillator_options(p)
    p.add_argument("--n", type=int, default=2000, help="section points (default 2000)")
    p.add_argument("--phase", type=float, default=0.0, help="phi_0 in [0, 2 pi) (default 0)")
    p.add_argument("--transient-periods", type=int, default=200, metavar="PERIODS",
                   help="forcing periods T = 2 pi N / eta discarded first (default 200; "
                   "map, lyapunov, bifurcation and sweep count --transient in breakaways)")
    add_output_options(p, "poincare")
