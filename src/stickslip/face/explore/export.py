"""A view of the explorer as files: its picture (PNG, drawn with :mod:`stickslip.plots`),
its data (an xarray Dataset, written as NetCDF) and the Python snippet that recomputes it
with the public API (exec'd, it leaves the same numbers in ``ds``)."""

from __future__ import annotations

import io

import numpy as np

from ... import plots
from ...analysis.parameters import dimension
from ..cli.options import dataset_attrs
from .compute import BifurcationView, OrbitView, PlaneView

__all__ = ["dataset", "png", "netcdf", "snippet", "file_stem"]


def file_stem(view) -> str:
    return {BifurcationView: "bifurcation", OrbitView: "orbit",
            PlaneView: "plane"}[type(view)]


# -- data ----------------------------------------------------------------------------------
def dataset(view):
    """The view's numbers as one Dataset (NetCDF-safe attributes)."""
    if isinstance(view, BifurcationView):
        w = view.window
        return view.ds.assign_attrs(window_ylo=w.ylo, window_yhi=w.yhi, note=view.note)
    if isinstance(view, PlaneView):
        return view.ds.assign_attrs(source=view.source, note=view.note)
    return _orbit_dataset(view)


def _orbit_dataset(view: OrbitView):
    import xarray as xr
    traj, sec, ex = view.trajectory, view.section, view.exponent
    s = view.summary
    attrs = dataset_attrs(
        view.point.osc, n=view.point.n, transient=view.point.transient, phase=sec.phase,
        exponent=ex.exponent, exponent_error=ex.error, flow_exponent=ex.flow_exponent,
        period=view.period, forcing_periods=int(s["forcing_periods"].values[0]),
        motion=view.motion, map_exponent=float(s["lyapunov"].values[0]),
        stop_reason=ex.stop_reason, note=view.note, **view.point.start)
    return xr.Dataset(
        {"x": ("tau", traj.x, {"long_name": "position x"}),
         "v": ("tau", traj.v, {"long_name": "velocity x'"}),
         "stuck": ("tau", view.stuck.astype(np.int8), {"long_name": "1 while stuck on the belt"}),
         "section_x": ("point", sec.x, {"long_name": "Poincare section x (eq. 18)"}),
         "section_v": ("point", sec.v, {"long_name": "Poincare section x'"}),
         "running": ("iterate", ex.running, {"long_name": "running mean of ln|H'| (eq. 21)"})},
        coords={"tau": traj.t}, attrs=attrs)


def netcdf(view) -> bytes:
    """The view's Dataset as NetCDF (version 3, through scipy: no extra library)."""
    return dataset(view).to_netcdf(None, engine="scipy")


# -- picture -------------------------------------------------------------------------------
def png(view) -> bytes:
    """The view drawn in the package's figure style, as PNG bytes."""
    from matplotlib.figure import Figure
    if isinstance(view, BifurcationView):
        fig = Figure(figsize=(6.4, 5.6), layout="constrained")
        top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1))
        plots.plot_bifurcation(view.ds, ax=top)
        top.set_ylim(view.window.ylo, view.window.yhi)
        plots.plot_exponents(view.ds, ax=bottom)
    elif isinstance(view, OrbitView):
        fig = Figure(figsize=(9.0, 6.4), layout="constrained")
        axes = fig.subplots(2, 2)
        plots.plot_poincare(view.section, ax=axes[0, 0])
        plots.plot_lyapunov(view.exponent, ax=axes[0, 1])
        plots.plot_time_series(view.trajectory, ax=axes[1, 0])
        plots.plot_phase_portrait(view.trajectory, ax=axes[1, 1])
    else:
        fig = Figure(figsize=(6.4 * 3, 4.8), layout="constrained")
        for ax, var in zip(fig.subplots(1, 3), ("lyapunov", "period", "motion")):
            plots.plot_map(view.ds, var, ax=ax)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()


# -- the Python snippet --------------------------------------------------------------------
def _osc(view) -> str:
    return _oscillator_line(view.point.osc.params())


def _oscillator_line(p: dict) -> str:
    """``osc = stickslip.Oscillator(...)`` from parameters as Oscillator.params() gives
    them (a law as friction=<name> and friction.<field> entries: written as the law)."""
    p = dict(p)
    if "friction" in p:
        name = p.pop("friction")
        fields = {k.split(".", 1)[1]: p.pop(k) for k in list(p) if k.startswith("friction.")}
        law = f"stickslip.friction.{name.capitalize()}(" + ", ".join(
            f"{k}={v!r}" for k, v in fields.items()) + ")"
        p["friction"] = law
        return "import stickslip.friction\nosc = stickslip.Oscillator(" + ", ".join(
            f"{k}={v}" if k == "friction" else f"{k}={v!r}" for k, v in p.items()) + ")"
    return "osc = stickslip.Oscillator(" + ", ".join(f"{k}={v!r}" for k, v in p.items()) + ")"


def _start(point) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in point.start.items())


def snippet(view) -> str:
    """Python that recomputes the view with the API; it ends with the view's Dataset in
    ``ds`` (the same numbers as :func:`dataset`)."""
    if isinstance(view, PlaneView):
        return _plane_snippet(view)
    head = ["import numpy as np", "import stickslip", "", _osc(view)]
    pt = view.point
    if isinstance(view, BifurcationView):
        w = view.window
        return "\n".join(head + [
            f"values = np.linspace({w.lo!r}, {w.hi!r}, {view.values})",
            f"ds = stickslip.bifurcation(osc, {w.parameter!r}, values, n={pt.n}, "
            f"transient={pt.transient}, {_start(pt)})", ""])
    t_a, t_b, dt = view.window
    return "\n".join(head + [
        f"summary = stickslip.bifurcation(osc, 'eta', [osc.eta], n={pt.n}, "
        f"transient={pt.transient}, {_start(pt)})",
        f"exponent = stickslip.lyapunov(osc, {pt.n}, {pt.transient}, {_start(pt)})",
        f"section = stickslip.poincare_section(osc, {pt.n}, {pt.phase!r}, {pt.transient}, "
        f"{_start(pt)})",
        "# the time series: to just before the first kept breakaway, then sampled",
        f"head = stickslip.simulate(osc, {t_a!r}, {_start(pt)})",
        "tau, x, v, _ = head.final",
        f"traj = stickslip.simulate(osc, {t_b!r}, x0=x, v0=v, t0=tau, dt={dt!r})",
        "ds = {'x': traj.x, 'v': traj.v, 'tau': traj.t, 'section_x': section.x,",
        "      'section_v': section.v, 'running': exponent.running,",
        "      'exponent': exponent.exponent, 'period': int(summary['period'][0]),",
        "      'motion': str(summary['motion'].values[0])}", ""])


def _plane_snippet(view: PlaneView) -> str:
    xdim, ydim = view.dims
    if view.source != "live":
        return "\n".join([
            "import stickslip.sweeps", "",
            f"ds = stickslip.sweeps.open_sweep({view.source!r})",
            *_stride(view), ""])
    xs, ys = view.ds[xdim].values, view.ds[ydim].values
    a = view.ds.attrs
    start = ", ".join(f"{k}={(None if isinstance(a[k], str) else a[k])!r}"
                      for k in ("x0", "v0", "t0"))
    fixed = {k: a[k] for k in ("eta", "M", "N", "u0", "lam", "xfk", "xfs", "xv", "friction")
             if k in a and k != ydim}
    fixed.update({k: a[k] for k in a if k.startswith("friction.")})
    fixed[xdim] = float(xs[0])          # any value: the x axis replaces it
    fixed[ydim] = float(ys[0])
    osc = _oscillator_line(fixed)
    return "\n".join([
        "import numpy as np", "import xarray as xr", "import stickslip", "", osc,
        f"xs = np.linspace({xs[0]!r}, {xs[-1]!r}, {len(xs)})",
        f"ys = np.linspace({ys[0]!r}, {ys[-1]!r}, {len(ys)})",
        f"# one bifurcation along {xdim} per value of {ydim}",
        f"cols = [stickslip.bifurcation({_replaced(ydim, 'float(y)')}, {xdim!r}, xs, "
        f"n={a['n']}, transient={a['transient']}, {start}) for y in ys]",
        f"ds = xr.concat(cols, dim=xr.DataArray(ys, dims={ydim!r}, name={ydim!r}))"
        f".transpose({dimension(xdim)!r}, {ydim!r}, ...)", ""])


def _replaced(name: str, value: str) -> str:
    """``osc.replace(name=value)``, or ``osc.replace(**{"friction.vs": value})`` for a law
    path (no identifier)."""
    if name.isidentifier():
        return f"osc.replace({name}={value})"
    return f"osc.replace(**{{{name!r}: {value}}})"


def _stride(view) -> list[str]:
    """The store's subsampling, if the view shows every s-th point."""
    full = view.ds.attrs.get("stride", 1)
    if full == 1:
        return []
    dims = ", ".join(f"{d!r}: slice(None, None, {full})" for d in view.dims)
    return [f"ds = ds.isel({{{dims}}})"]
