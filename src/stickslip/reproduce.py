"""``stickslip reproduce``: every figure of Cheng & Zu, its data, and a report on each claim.

The paper does not state the parameter ranges of its figures; the ranges below contain every
feature its text names (section 4) and are written into each data file and the report:

    Fig. 3(a-f)  eta in [0.2, 3.0]    (eta < 0.75 of 3a, eta = 2.304 of Fig. 4, the jump at
                                       2.43 of 3b, the windows of Figs. 5 and 6)
    Fig. 5       eta in [1.7975, 1.810], M/N = 1/3    (stated in the paper)
    Fig. 6       eta in [1.955, 1.980],  M = N = 1    (stated in the paper)
    Fig. 7(a-e)  u0 in [0, 2.0]        (u0 = 0.6 of Fig. 8, the window of Fig. 9, the onset
                                        of purely periodic motion)
    Fig. 9       u0 in [0.145, 0.152], M = N = 1       (stated in the paper)
    extra        Fig. 3(b) followed forward and backward over eta in [2.30, 2.60] (the jump);
                 M/N = 9/7 against u0 in [0, 2.0] (the claim "only periodic" of section 4.2)

Other parameters are eq. (22): lam = 0, xfk = 2.5, xfs = 4, xv = 1, u0 = 0.25, eta = 2/3.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import plots
from .analysis import lyapunov, poincare_section
from .bifurcation import bifurcation
from .model import Oscillator
from .solution import LyapunovResult, PoincareSection

__all__ = ["reproduce", "DIAGRAMS", "Grid", "Diagram"]


@dataclass(frozen=True)
class Grid:
    """Sweep settings: number of values, kept iterates, transient, exponent iterates."""
    values: int
    n: int
    transient: int
    lyapunov: int


@dataclass(frozen=True)
class Diagram:
    """One bifurcation diagram of the paper (or an extra one for a claim)."""
    key: str
    title: str
    M: int
    N: int
    parameter: str
    lo: float
    hi: float
    full: Grid
    quick: Grid
    follow: object = False
    extra: bool = False

    def oscillator(self) -> Oscillator:
        return Oscillator(M=self.M, N=self.N)


_WIDE = (Grid(1000, 120, 500, 800), Grid(160, 80, 300, 300))
_ZOOM = (Grid(600, 200, 2000, 1000), Grid(100, 100, 1000, 400))


def _diagrams():
    d = []
    for key, (M, N) in zip("abcdef", [(3, 5), (1, 3), (1, 9), (5, 1), (9, 1), (1, 1)]):
        d.append(Diagram(f"3{key}", f"Fig. 3({key}): M = {M}, N = {N}", M, N, "eta", 0.2, 3.0,
                         *_WIDE))
    d.append(Diagram("5", "Fig. 5: M = 1, N = 3 (enlargement of 3b)", 1, 3, "eta", 1.7975,
                     1.810, *_ZOOM))
    d.append(Diagram("6a", "Fig. 6(a): M = N = 1 (enlargement of 3f)", 1, 1, "eta", 1.955,
                     1.980, *_ZOOM))
    for key, (M, N) in zip("abcde", [(4, 17), (1, 9), (3, 1), (9, 1), (1, 1)]):
        d.append(Diagram(f"7{key}", f"Fig. 7({key}): M = {M}, N = {N}", M, N, "u0", 0.0, 2.0,
                         *_WIDE))
    # the window of Fig. 9 attracts slowly (exponent ~ -0.004): long transient
    d.append(Diagram("9", "Fig. 9: M = N = 1 (enlargement of 7e)", 1, 1, "u0", 0.145, 0.152,
                     Grid(300, 200, 20000, 1000), Grid(60, 100, 15000, 400)))
    d.append(Diagram("3b_jump", "Fig. 3(b), followed forward and backward", 1, 3, "eta", 2.30,
                     2.60, Grid(300, 60, 400, 400), Grid(100, 40, 300, 300), follow="both",
                     extra=True))
    d.append(Diagram("7_9over7", "M = 9, N = 7 against u0", 9, 7, "u0", 0.0, 2.0, *_WIDE,
                     extra=True))
    return tuple(d)


DIAGRAMS = _diagrams()
# Figs. 4 and 8: (key, oscillator, section points, exponent iterates full / quick)
POINTS = (("4", dict(M=3, N=5, eta=2.304), (4000, 1000), (100_000, 20_000)),
          ("8", dict(M=4, N=17, u0=0.6), (4000, 1000), (100_000, 20_000)))
LYAPUNOV_STARTS = ((0.0, None), (0.5, None), (4.0, 1.5), (-1.0, 0.0))   # (x0, v0) for Fig. 4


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
    write ``out/report.md`` (see :mod:`stickslip._report`).  ``only``: figure keys to do
    (default all).  Ctrl-C stops after the current sweep; what finished is saved and
    reported."""
    from ._report import write_report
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
