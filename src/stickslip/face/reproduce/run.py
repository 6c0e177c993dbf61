"""``reproduce``: compute every figure of :mod:`.figures`, save its data (NetCDF) and
picture, and write the report (:mod:`.report`).  Progress is shown figure by figure on
stderr: a bar in a terminal, one plain line per figure ("[3/16] fig3b ... 4.2 s") when
stderr is redirected."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ... import plots
from ...analysis.exponents import lyapunov
from ...analysis.sections import poincare_section
from ...core.metadata import describe, start_attrs
from ...core.model import Oscillator
from ...core.solution import LyapunovResult, PoincareSection
from .figures import DIAGRAMS, LYAPUNOV_STARTS, ORBITS, POINTS, Diagram
from .orbits import run_orbits
from .report import write_report
from .report_orbits import orbit_sections
from .report_proofs import proof_section
from .stages import diagram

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
    orbits: dict = field(default_factory=dict)        # issue 12 studies, by key (ORBITS)
    seconds: dict = field(default_factory=dict)
    interrupted: bool = False
    files: list = field(default_factory=list)
    format: str = "png"
    dpi: float | None = None

    def save(self, ax, stem: str) -> list:
        """Write a figure as out/stem.<format>; the paths written."""
        return plots.save(ax, self.out / f"{stem}.{self.format}", dpi=self.dpi)


class _FigureProgress:
    """Figure by figure on stderr: a tqdm bar in a terminal (progress None or True), one
    plain line per figure when stderr is redirected (progress None), nothing when False."""

    def __init__(self, total: int, progress: bool | None):
        terminal = sys.stderr.isatty()
        self.total, self.done = total, 0
        self.lines = progress is None and not terminal
        self.bar = None
        if progress or (progress is None and terminal):
            from tqdm.auto import tqdm
            self.bar = tqdm(total=total, unit="figure", desc="reproduce", file=sys.stderr)

    def step(self, name: str, seconds: float) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.set_postfix_str(f"{name} {seconds:.1f} s", refresh=False)
            self.bar.update(1)
        elif self.lines:
            print(f"[{self.done}/{self.total}] {name} ... {seconds:.1f} s", file=sys.stderr,
                  flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _check_format(format: str, dpi) -> tuple[str, float | None]:
    if format not in plots.FORMATS:
        raise ValueError(f"format must be one of {', '.join(plots.FORMATS)}; got {format!r}")
    if dpi is not None and (isinstance(dpi, bool) or not isinstance(dpi, (int, float))
                            or not 10 <= dpi <= 2400):
        raise ValueError(f"dpi must be a number in [10, 2400]; got {dpi!r}")
    return format, dpi


def reproduce(out="stickslip-figures", quick: bool = False, progress: bool | None = None,
              only=None, format: str = "png", dpi: float | None = None) -> Reproduction:
    """Compute every figure of the paper, save data (NetCDF) and pictures into ``out``, and
    write ``out/report.md`` (see :mod:`.report`).  ``only``: figure keys to do
    (default all; the diagrams', "4", "8", the orbit studies "3b_loop", "6_cascade",
    "curves", and "proofs": the paper's claims proven in ball arithmetic).  Ctrl-C stops
    the run: the figures finished before are saved and reported
    (``rep.interrupted``), the one being computed is left out.

    format : "png" (default), "pdf" or "svg".  dpi : pixels per inch of a PNG (default
    plots.STYLE["dpi"], 110) or of the rasterized point clouds of a PDF / SVG (default
    plots.PUBLICATION_DPI, 300: print quality; the axes and text are vector).
    progress : None (default): a bar in a terminal, plain lines when stderr is redirected;
    True: a bar; False: silent.
    """
    format, dpi = _check_format(format, dpi)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rep = Reproduction(out=out, quick=quick, format=format, dpi=dpi)
    points = [p for p in POINTS if only is None or p[0] in only]
    diagrams = [d for d in DIAGRAMS if only is None or d.key in only]
    studies = [o for o in ORBITS if only is None or o.key in only]
    bar = _FigureProgress(len(points) + len(diagrams) + len(studies), progress)
    t_all = time.perf_counter()
    try:
        for p in points:
            _points(rep, p)
            bar.step(f"fig{p[0]}", rep.seconds[p[0]])
        for d in diagrams:
            _diagram(rep, d, None if progress is not False else False)
            bar.step(f"fig{d.key}", rep.seconds[d.key])
        # after the diagrams: the Fig. 3(b) loop is drawn over the followed diagram
        for o in studies:
            run_orbits(rep, o)
            bar.step(f"fig{o.key}", rep.seconds[o.key])
    except KeyboardInterrupt:       # the one place: every stage passes Ctrl-C on (.stages)
        rep.interrupted = True
    finally:
        bar.close()
    rep.seconds["total"] = time.perf_counter() - t_all
    rep.files.append(write_report(rep, orbit_sections(rep) + proof_section(rep)))
    return rep


def _diagram(rep: Reproduction, d: Diagram, progress):
    g = d.quick if rep.quick else d.full
    t0 = time.perf_counter()
    values = np.linspace(d.lo, d.hi, g.values)
    ds = diagram(d.oscillator(), d.parameter, values, n=g.n, transient=g.transient,
                 follow=d.follow, lyapunov=g.lyapunov, progress=progress)
    describe(ds, ds.attrs["title"], figure=d.title)
    rep.diagrams[d.key] = ds
    data = rep.out / f"fig{d.key}.nc"
    ds.to_netcdf(data, engine="scipy")
    ax = plots.plot_bifurcation(ds, title=d.title)
    rep.files += [data, *rep.save(ax, f"fig{d.key}")]
    if d.key == "6a":
        ax = plots.plot_exponents(ds, title="Fig. 6(b): Lyapunov exponents of Fig. 6(a)")
        rep.files += rep.save(ax, "fig6b")
    rep.seconds[d.key] = time.perf_counter() - t0


SECTION_TRANSIENT = 200        # forcing periods before the first section point (Figs. 4a, 8a)
EXPONENT_TRANSIENT = 1000      # breakaways before the exponent's iterates (Figs. 4b, 8b)


def _points(rep: Reproduction, point):
    """Fig. 4 or 8: Poincare section (a) and Lyapunov convergence (b)."""
    key, params, n_sec, n_lyap = point
    t0 = time.perf_counter()
    osc = Oscillator(**params)
    i = 1 if rep.quick else 0
    sec = poincare_section(osc, n_sec[i], transient=SECTION_TRANSIENT)
    lyap = lyapunov(osc, n=n_lyap[i], transient=EXPONENT_TRANSIENT)
    rep.sections[key], rep.exponents[key] = sec, lyap
    name = ", ".join(f"{plots.label(k)} = {v:g}" for k, v in params.items())
    ax = plots.plot_poincare(sec, title=f"Fig. {key}(a): {name}, $\\varphi_0$ = 0")
    rep.files += rep.save(ax, f"fig{key}a")
    ax = plots.plot_lyapunov(lyap, title=f"Fig. {key}(b): {name}")
    rep.files += rep.save(ax, f"fig{key}b")
    _save_points(rep.out / f"fig{key}.nc", key, osc, sec, lyap, n_lyap[i])
    rep.files.append(rep.out / f"fig{key}.nc")
    if key == "4":
        rep.start_exponents = [
            (x0, v0, lyapunov(osc, n=n_lyap[i], transient=EXPONENT_TRANSIENT, x0=x0, v0=v0))
            for x0, v0 in LYAPUNOV_STARTS[1:]]
    rep.seconds[key] = time.perf_counter() - t0


def _save_points(path, key, osc: Oscillator, sec: PoincareSection, lyap: LyapunovResult,
                 n_lyap: int):
    import xarray as xr
    ds = xr.Dataset(
        {"section_x": ("section", sec.x), "section_v": ("section", sec.v),
         "section_mode": ("section", sec.mode.astype(np.int32)),
         "running_exponent": ("iterate", lyap.running)},
        attrs={**{k: v for k, v in osc.params().items() if not isinstance(v, tuple)},
               "section_phase": sec.phase, "section_n": len(sec.x),
               "section_transient": SECTION_TRANSIENT,
               "section_transient_unit": "forcing periods", "exponent": lyap.exponent,
               "exponent_error": lyap.error, "flow_exponent": lyap.flow_exponent,
               "exponent_n": n_lyap, "exponent_transient": EXPONENT_TRANSIENT,
               "exponent_transient_unit": "breakaways", **start_attrs(0.0, None, 0.0)})
    describe(ds, f"stickslip reproduce: Fig. {key}, Poincare section (a) and Lyapunov "
                 "exponent (b)")
    ds.to_netcdf(path, engine="scipy")
