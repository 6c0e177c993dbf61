"""``reproduce``: compute every figure of :mod:`.figures`, save its data (NetCDF) and
picture, and write the report (:mod:`.report`)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ... import plots
from ...analysis.bifurcation import bifurcation
from ...analysis.exponents import lyapunov
from ...analysis.sections import poincare_section
from ...core.model import Oscillator
from ...core.solution import LyapunovResult, PoincareSection
from .figures import DIAGRAMS, LYAPUNOV_STARTS, POINTS, Diagram
from .report import write_report

__all__ = ["reproduce", "Reproduction"]


@dataclass
class Reproduction:
    """What ``reproduce`` computed: datasets by figure key, point studies, timings."""
    out: Path
    quick: bool
    diagrams: dict = field(default_factory=dict)
    sections: dict = field(default_factory=dict)
    exponents: dict = field(default_factory=dict)
    start_exponents: list = field(default_factory=list)
    seconds: dict = field(default_factory=dict)
    interrupted: bool = False
    files: list = field(default_factory=list)


def reproduce(out="stickslip-figures", quick: bool = False, progress: bool | None = None,
              only=None) -> Reproduction:
    """Compute every figure of the paper, save data (NetCDF) and PNG into ``out``, and
    write ``out/report.md`` (see :mod:`.report`).  ``only``: figure keys to do
    (default all).  Ctrl-C stops after the current sweep; what finished is saved and
    reported."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rep = Reproduction(out=out, quick=quick)
    t_all = time.perf_counter()
    try:
        _points(rep, only)
        for d in DIAGRAMS:
            if only is None or d.key in only:
                _diagram(rep, d, progress)
                if rep.interrupted:
                    break
    except KeyboardInterrupt:
        rep.interrupted = True
    rep.seconds["total"] = time.perf_counter() - t_all
    rep.files.append(write_report(rep))
    return rep


def _diagram(rep: Reproduction, d: Diagram, progress):
    g = d.quick if rep.quick else d.full
    t0 = time.perf_counter()
    values = np.linspace(d.lo, d.hi, g.values)
    ds = bifurcation(d.oscillator(), d.parameter, values, n=g.n, transient=g.transient,
                     follow=d.follow, lyapunov=g.lyapunov, progress=progress)
    ds.attrs["figure"] = d.title
    rep.diagrams[d.key] = ds
    rep.interrupted = bool(ds.attrs["interrupted"])
    stem = rep.out / f"fig{d.key}"
    ds.to_netcdf(stem.with_suffix(".nc"), engine="scipy")
    ax = plots.plot_bifurcation(ds, title=d.title)
    rep.files += [stem.with_suffix(".nc"), *plots.save(ax, stem.with_suffix(".png"))]
    if d.key == "6a":
        ax = plots.plot_exponents(ds, title="Fig. 6(b): Lyapunov exponents of Fig. 6(a)")
        rep.files += plots.save(ax, rep.out / "fig6b.png")
    rep.seconds[d.key] = time.perf_counter() - t0


def _points(rep: Reproduction, only):
    """Figs. 4 and 8: Poincare section (a) and Lyapunov convergence (b)."""
    for key, params, n_sec, n_lyap in POINTS:
        if only is not None and key not in only:
            continue
        t0 = time.perf_counter()
        osc = Oscillator(**params)
        i = 1 if rep.quick else 0
        sec = poincare_section(osc, n_sec[i], transient=200)
        lyap = lyapunov(osc, n=n_lyap[i], transient=1000)
        rep.sections[key], rep.exponents[key] = sec, lyap
        name = ", ".join(f"{plots.label(k)} = {v:g}" for k, v in params.items())
        ax = plots.plot_poincare(sec, title=f"Fig. {key}(a): {name}, $\\varphi_0$ = 0")
        rep.files += plots.save(ax, rep.out / f"fig{key}a.png")
        ax = plots.plot_lyapunov(lyap, title=f"Fig. {key}(b): {name}")
        rep.files += plots.save(ax, rep.out / f"fig{key}b.png")
        _save_points(rep.out / f"fig{key}.nc", osc, sec, lyap)
        rep.files.append(rep.out / f"fig{key}.nc")
        if key == "4":
            rep.start_exponents = [
                (x0, v0, lyapunov(osc, n=n_lyap[i], transient=1000, x0=x0, v0=v0))
                for x0, v0 in LYAPUNOV_STARTS[1:]]
        rep.seconds[key] = time.perf_counter() - t0


def _save_points(path, osc: Oscillator, sec: PoincareSection, lyap: LyapunovResult):
    import xarray as xr
    ds = xr.Dataset(
        {"section_x": ("section", sec.x), "section_v": ("section", sec.v),
         "section_mode": ("section", sec.mode.astype(np.int32)),
         "running_exponent": ("iterate", lyap.running)},
        attrs={**{k: v for k, v in osc.params().items() if not isinstance(v, tuple)},
               "section_phase": sec.phase, "exponent": lyap.exponent,
               "exponent_error": lyap.error, "flow_exponent": lyap.flow_exponent})
    ds.to_netcdf(path, engine="scipy")
