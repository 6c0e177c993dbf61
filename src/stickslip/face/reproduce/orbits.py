"""``reproduce``, periodic orbits as objects (issue 12): compute each study of
:data:`.figures.ORBITS`, save its data (NetCDF, CF attributes) and figure.

3b_loop    the period-1 branch of Fig. 3(b) over the followed diagram "3b_jump": the two
           attractors, the unstable orbit between them and the folds bounding the loop
           (``analysis.orbits.paper.fig3b_loop``)                  -> fig3b_loop.nc / .png
6_cascade  the period doublings 5 -> 10 -> ... of Fig. 6 located by continuation and
           branch switching, with the ratios delta_k (``paper.fig6_cascade``), drawn over
           a brute-force diagram of M = N = 1 beside the gaps between doublings
           (``plots.orbits.draw_cascade``)                     -> fig6_cascade.nc / .png
curves     the fold and period-doubling curves of the period-1 to 3 orbits of M/N = 3/5 in
           (eta, u0) (``analysis.orbits.plane``) over a coarse period map of the same plane
           (``sweep``)                               -> figcurves.nc, figcurves_map.nc / .png
proofs     the claims of the two first studies proven in ball arithmetic
           (``analysis.certify.paper_proofs``: Fig. 3(b)'s folds and orbits, Fig. 6's first
           doublings) and chaos at Fig. 4's point (``analysis.chaos.certify_chaos``), from
           the studies this run computed (computed here only when ``only`` left them out)
                                                                           -> proofs.json
"""

from __future__ import annotations

import json
import tempfile
import time

import numpy as np
import xarray as xr

from ...analysis.certify import paper_proofs
from ...analysis.chaos import certify_chaos
from ...analysis.orbits.paper import FEIGENBAUM, Cascade, fig3b_loop, fig6_cascade
from ...analysis.orbits.plane import join_curves, plane_curves
from ...core.metadata import describe
from ...core.model import Oscillator
from ...plots import new_axes, plot_map
from ...plots.orbits import cascade_zoom, draw_branch, draw_cascade, draw_curves
from ...sweeps import sweep
from ..cli.certify import any_proof_json
from .figures import CHAOS_POINT, CURVES_PLANE, DIAGRAMS, ORBITS
from .stages import diagram

__all__ = ["run_orbits"]

CURVE_POINTS = 400        # bound on the points of each branch and curve of the plane
CURVE_DS_MIN = 1e-6       # a curve ends where Newton fails down to this step (arclength)
# the diagrams under fig6_cascade: Fig. 6(a) zoomed to the cascade, and the inset's window
# on eta_2 ... eta_K (plots.orbits.cascade_zoom, ~2e-4 wide; slow near the doublings: a
# longer transient); (values, kept iterates, transient); together ~1 s
CASCADE_WINDOW = (1.955, 1.9615)
CASCADE_GRID = (400, 100, 1500)
CASCADE_ZOOM = (240, 100, 3000)


def run_orbits(rep, study) -> None:
    """Compute one study into rep.orbits[study.key]; its files into rep.files."""
    t0 = time.perf_counter()
    settings = study.quick if rep.quick else study.full
    {"3b_loop": _loop, "6_cascade": _cascade, "curves": _curves,
     "proofs": _proofs}[study.key](rep, study, settings)
    rep.seconds[study.key] = time.perf_counter() - t0


def _plain(branch) -> xr.Dataset:
    """A Branch as a plain Dataset (new variables can be added to it)."""
    return xr.Dataset(dict(branch.data_vars), coords=branch.coords, attrs=dict(branch.attrs))


def _loop(rep, study, settings):
    loop = fig3b_loop(**settings)
    jump = rep.diagrams.get("3b_jump")
    if jump is None:             # only= without the diagram: the same one, not saved
        d = next(d for d in DIAGRAMS if d.key == "3b_jump")
        g = d.quick if rep.quick else d.full
        jump = diagram(d.oscillator(), d.parameter, np.linspace(d.lo, d.hi, g.values),
                       n=g.n, transient=g.transient, follow=d.follow, lyapunov=False,
                       progress=False)
    rep.orbits[study.key] = loop         # (only now: Ctrl-C above keeps nothing of it)
    ds = _plain(loop.branch)
    orbs = loop.between
    ds["orbit_phi"] = ("orbit", np.array([o.phi[0] for o in orbs]))
    ds["orbit_x"] = ("orbit", np.array([o.x[0] for o in orbs]))
    ds["orbit_multiplier"] = ("orbit", np.array([o.multiplier for o in orbs]))
    ds["orbit_stable"] = ("orbit", np.array([o.stable for o in orbs], dtype=np.int8))
    ds.attrs["bounds"] = str(ds.attrs["bounds"])
    describe(ds, "stickslip reproduce: the period-1 branch of Fig. 3(b) continued in eta "
                 "(pseudo-arclength), its special points, and the orbits at eta_mid",
             figure=study.title, eta_mid=loop.eta_mid)
    path = rep.out / "fig3b_loop.nc"
    ds.to_netcdf(path, engine="scipy")
    ax = draw_branch(loop.branch, jump, title=f"{study.title}: the period-1 branch over the "
                     "followed diagram")
    lo, hi = loop.ends[0].value, loop.ends[-1].value
    ax.set_xlim(lo - 0.6 * (hi - lo), hi + 0.6 * (hi - lo))
    rep.files += [path, *rep.save(ax, "fig3b_loop")]


def _cascade(rep, study, settings):
    c = fig6_cascade(**settings)
    window = cascade_zoom(c.doublings)
    under = (cascade_diagram(CASCADE_WINDOW),
             None if window is None else cascade_diagram(window, CASCADE_ZOOM))
    rep.orbits[study.key] = c            # (only now: Ctrl-C above keeps nothing of it)
    ends = [cascade_end(b) for b in c.branches]
    ds = xr.Dataset(
        {"doubling_period": ("doubling", np.array([p for p, _, _ in c.doublings], np.int32)),
         "doubling_eta": ("doubling", np.array([e for _, e, _ in c.doublings])),
         "doubling_error": ("doubling", np.array([float(r) for _, _, r in c.doublings])),
         "doubling_multiplier": ("doubling", np.array([doubling_of(b).orbit.multiplier
                                                       for b in c.branches])),
         "doubling_end": ("doubling", np.array([e or "" for e in ends], dtype=str)),
         "delta": ("ratio", np.asarray(c.deltas, float))},
        attrs={**{k: v for k, v in c.branches[0].attrs.items()
                  if k in ("M", "N", "u0", "lam", "xfk", "xfs", "xv")},
               "feigenbaum": FEIGENBAUM, "start_eta": 1.956, "bounds": "[1.95, 1.962]"})
    describe(ds, "stickslip reproduce: the period doublings of Fig. 6 located by "
                 "continuation and branch switching", figure=study.title)
    path = rep.out / "fig6_cascade.nc"
    ds.to_netcdf(path, engine="scipy")
    fig = draw_cascade(c, *under, title=f"{study.title}: the branches over brute force, "
                       "and the gaps between doublings")
    rep.files += [path, *rep.save(fig, "fig6_cascade")]


def cascade_diagram(window, grid=None):
    """The brute-force diagram of M = N = 1 under the cascade's figure, over eta in
    window: grid (values, kept iterates, transient), default CASCADE_GRID."""
    values, n, transient = grid or CASCADE_GRID
    return diagram(Oscillator(M=1, N=1), "eta", np.linspace(*window, values), n=n,
                   transient=transient, lyapunov=False, progress=False)


def doubling_of(branch):
    """The doubling of a cascade level: the branch's period doubling of smallest eta (the
    one ``fig6_cascade`` switches at)."""
    return min((sp for sp in branch.special if sp.kind == "period-doubling"),
               key=lambda sp: sp.value)


def cascade_end(branch):
    """(kind, eta) where the branch ends other than at its bounds (a grazing: H^p not
    smooth there), or None."""
    for sp in branch.special:
        if sp.kind not in ("end", "fold", "period-doubling"):
            return f"{sp.kind} at eta = {sp.value:.10f}"
    return None


def _curves(rep, study, settings):
    P = CURVES_PLANE
    osc = Oscillator(M=P["M"], N=P["N"])
    (e_lo, e_hi), (u_lo, u_hi) = P["bounds"]
    grid = {"eta": np.linspace(e_lo, e_hi, settings["grid"][0]),
            "u0": np.linspace(u_lo, u_hi, settings["grid"][1])}
    with tempfile.TemporaryDirectory() as tmp:
        plane = sweep(osc, grid, n=settings["n"], transient=settings["transient"],
                      store=f"{tmp}/map.zarr", progress=False).load()
    curves, points = plane_curves(osc, P["parameters"], P["bounds"], settings["lines"],
                                  periods=P["periods"], starts=settings["starts"],
                                  max_points=CURVE_POINTS, ds_min=CURVE_DS_MIN)
    ds = join_curves(curves, points, osc, P["parameters"], P["bounds"])
    describe(ds, "stickslip reproduce: fold and period-doubling curves of the period-1 to "
                 "3 orbits of H in (eta, u0), two-parameter continuation",
             figure=study.title, lines=list(settings["lines"]), starts=settings["starts"])
    plane.attrs.update({k: ", ".join(map(str, v)) for k, v in plane.attrs.items()
                        if isinstance(v, (list, tuple))})      # NetCDF 3: no string lists
    describe(plane, "stickslip reproduce: coarse period map under the curves (sweep)",
             figure=study.title)
    rep.orbits[study.key] = (ds, plane)
    paths = [rep.out / "figcurves.nc", rep.out / "figcurves_map.nc"]
    ds.to_netcdf(paths[0], engine="scipy")
    plane.to_netcdf(paths[1], engine="scipy")
    ax = new_axes(figsize=(7.6, 5.0))
    plot_map(plane, "period", ax=ax)
    draw_curves(ds, ax, "eta", "u0")
    ax.set_title(f"{study.title} ({len(curves)} curves; map {settings['grid'][0]} x "
                 f"{settings['grid'][1]}, n = {settings['n']})", fontsize=9)
    rep.files += [*paths, *rep.save(ax, "figcurves")]


def _proofs(rep, study, settings):
    """Prove the claims of the loop and the cascade (those of this run; computed with their
    own settings where ``only`` left them out) and chaos at CHAOS_POINT; proofs.json."""
    studies = {}
    for key, compute in (("3b_loop", fig3b_loop), ("6_cascade", fig6_cascade)):
        studies[key] = rep.orbits.get(key)
        if studies[key] is None:
            s = next(o for o in ORBITS if o.key == key)
            kw = dict(s.quick if rep.quick else s.full)
            if key == "6_cascade" and settings["doublings"] is not None:
                kw["levels"] = settings["doublings"]       # no more levels than proven
            studies[key] = compute(**kw)
    c, n = studies["6_cascade"], settings["doublings"]
    if n is not None:                    # the first n levels (their doublings only)
        c = Cascade(c.doublings[:n], c.deltas[:max(n - 2, 0)], c.branches[:n])
    t0 = time.perf_counter()
    claims = paper_proofs(studies["3b_loop"], c)
    t1 = time.perf_counter()
    chaos = certify_chaos(Oscillator(**CHAOS_POINT), **settings["chaos"])
    claims.append(("Fig. 4: chaos at " + ", ".join(f"{k} = {v:g}" for k, v in
                                                   CHAOS_POINT.items()), chaos))
    seconds = (t1 - t0, time.perf_counter() - t1)
    rep.orbits[study.key] = (claims, seconds)        # (only now: Ctrl-C keeps nothing)
    path = rep.out / "proofs.json"
    doc = {"seconds": {"periodic": seconds[0], "chaos": seconds[1]},
           "claims": [{"claim": claim, "proof": any_proof_json(p)} for claim, p in claims]}
    path.write_text(json.dumps(doc, indent=1) + "\n")
    rep.files.append(path)
