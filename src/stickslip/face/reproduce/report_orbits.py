"""The report's section on periodic orbits as objects (issue 12): Fig. 3(b)'s loop, Fig. 6's
cascade and the curves over the map, every number from this run (:mod:`.orbits`)."""

from __future__ import annotations

import re

import numpy as np

from ...analysis.orbits import End
from ...analysis.orbits.paper import FEIGENBAUM
from .figures import ORBITS
from .orbits import CASCADE_GRID, CASCADE_WINDOW, CASCADE_ZOOM, cascade_end, doubling_of
from .report import jumps, step

__all__ = ["orbit_sections", "CONVERGED"]

CONVERGED = 0.05       # delta_k within 5 % of Feigenbaum's constant: "approaches it"


def orbit_sections(rep) -> list:
    """Markdown lines of the section (none when no study ran)."""
    done = [o for o in ORBITS if o.key in rep.orbits and o.key != "proofs"]  # (own section)
    if not done:
        return []
    lines = ["## Periodic orbits and continuation", "",
             "Orbits of H as roots of R(phi) = wrap(H^p(phi) - phi), continued by "
             "pseudo-arclength (`stickslip.continuation`); special points solved from their "
             "defining systems (fold: R = 0, m = +1; period doubling: R = 0, m = -1). "
             "Times: " + ", ".join(f"{o.key} {rep.seconds.get(o.key, np.nan):.1f} s"
                                   for o in done) + ".", ""]
    for key, part in (("3b_loop", _loop), ("6_cascade", _cascade), ("curves", _curves)):
        if key in rep.orbits:
            lines += part(rep, rep.orbits[key])
    return lines


def _sig(orb) -> str:
    return " ".join(orb.signature)


def _loop(rep, loop) -> list:
    b = loop.branch
    out = ["### Fig. 3(b): the hysteresis loop explained", "",
           f"The period-1 orbit of M = 1, N = 3 continued in eta over "
           f"[{b.eta.values.min():g}, {b.eta.values.max():g}]: {b.sizes['s']} points, "
           f"largest |R| {b.residual.values.max():.1e}. Its special points bounding the "
           "loop:", "",
           "| special point | eta | error bound | kind | multiplier m | signature |",
           "|---|---|---|---|---|---|"]
    for i, sp in enumerate(loop.ends, 1):       # "lower end" / "upper end" (in eta)
        out.append(f"| {('lower', 'upper')[i - 1] if len(loop.ends) == 2 else i} end | "
                   f"{sp.value:.10f} | {sp.error:.1e} | {sp.kind} | "
                   f"{sp.orbit.multiplier:.12f} | {_sig(sp.orbit)} |")
    out += ["", f"The period-1 orbits at eta = {loop.eta_mid:g}, inside the loop:", "",
            "| orbit | phi_0 (rad) | x | multiplier m | |", "|---|---|---|---|---|"]
    for i, o in enumerate(loop.between, 1):
        out.append(f"| orbit {i} | {o.phi[0]:.10f} | {o.x[0]:.10f} | {o.multiplier:.10f} | "
                   f"{'stable' if o.stable else 'unstable'} |")
    kinds = {sp.kind for sp in loop.ends}
    stable = [o for o in loop.between if o.stable]
    lo, hi = loop.ends[0].value, loop.ends[-1].value
    text = (f"For eta in ({lo:.10f}, {hi:.10f}) {len(stable)} stable period-1 orbits "
            f"coexist with {len(loop.between) - len(stable)} unstable one(s) between them: "
            "the jump of Fig. 3(b) is a hysteresis loop. ")
    if kinds == {"fold"}:
        same = {_sig(sp.orbit) for sp in loop.ends} == {_sig(o) for o in loop.between}
        text += ("Both ends are smooth folds (saddle-nodes, m = +1), not grazings"
                 + (f": the signature '{_sig(loop.ends[0].orbit)}' is the same on the "
                    "whole loop, so H is smooth there." if same else "."))
    else:
        text += "Its ends are: " + ", ".join(sorted(kinds)) + "."
    out += ["", text + _brute_force(rep, lo, hi), ""]
    return out


def _brute_force(rep, lo, hi) -> str:
    """The followed diagram's jumps beside the folds (when it ran)."""
    j = rep.diagrams.get("3b_jump")
    if j is None:
        return ""
    h = step(j)
    fw, bw = jumps(j, "forward"), jumps(j, "backward")
    if not (fw and bw):
        return f" The followed diagram (grid step {h:.2g}) shows no jump both ways."
    up, down = fw[0][:2], bw[0][:2]
    # the forward sweep leaves the lower attractor at the upper fold, the backward one the
    # upper attractor at the lower fold; a slow transient near a fold may add a step
    gap_hi = min(abs(v - hi) for v in up)
    gap_lo = min(abs(v - lo) for v in down)
    return (f" Brute force (diagram 3b_jump, grid step {h:.2g}): the forward sweep jumps "
            f"between eta = {up[0]:.4f} and {up[1]:.4f}, {gap_hi / h:.1f} steps from the "
            f"upper fold; the backward sweep between {down[0]:.4f} and {down[1]:.4f}, "
            f"{gap_lo / h:.1f} steps from the lower fold.")


def _cascade(rep, c) -> list:
    eta = [e for _, e, _ in c.doublings]
    out = ["### Fig. 6: the period-doubling cascade located", "",
           "The period-5 orbit of M = N = 1 from eta = 1.956, continued in eta over "
           "[1.95, 1.962]; at each period doubling the period-2p branch born there is "
           "switched to (`continuation(branch, at=pd)`) and continued in turn. Drawn in "
           f"fig6_cascade: the branches over a brute-force diagram of eta in "
           f"[{CASCADE_WINDOW[0]:g}, {CASCADE_WINDOW[1]:g}] ({_grid(CASCADE_GRID)})"
           + (f", with an inset on eta_2 ... eta_{len(eta)} ({_grid(CASCADE_ZOOM)})"
              if len(eta) >= 3 else "")
           + ", and log10(eta_(k+1) - eta_k) against k beside the slope -log10 of "
             "Feigenbaum's delta.", "",
           "| doubling | period p -> 2p | eta_k | error bound | m at the point | delta_k | "
           "the period-p branch ends |",
           "|---|---|---|---|---|---|---|"]
    for k, ((p, e, err), b) in enumerate(zip(c.doublings, c.branches), 1):
        d = c.deltas[k - 2] if 2 <= k <= len(c.deltas) + 1 else None
        end = cascade_end(b) or _plain_end(b)
        out.append(f"| k = {k} | {p} -> {2 * p} | {e:.11f} | {err:.1e} | "
                   f"{doubling_of(b).orbit.multiplier:.12f} | "
                   f"{'' if d is None else f'{d:.3f}'} | {end} |")
    out += ["", _feigenbaum_text(c, eta), ""]
    return out


def _grid(grid) -> str:
    values, n, transient = grid
    return f"{values} values, n = {n}, transient {transient}"


def _plain_end(branch) -> str:
    """How a branch ends that does not end at a switching point: its bounds, or where the
    corrector stopped (with the parameter value)."""
    stopped = [sp for sp in branch.special if sp.code is End.UNCONFIRMED]
    if stopped:          # either end of the branch (special points run along it)
        return f"the corrector stopped at eta = {stopped[-1].value:.10f} (no switch there)"
    return "at its bounds"


def _feigenbaum_text(c, eta) -> str:
    """What the ratios show, from the numbers."""
    deltas = np.asarray(c.deltas, float)
    if deltas.size == 0:
        return f"Fewer than three doublings were located ({len(eta)}): no ratio."
    text = ("delta_k = (eta_k - eta_(k-1)) / (eta_(k+1) - eta_k) = "
            + ", ".join(f"{d:.3f}" for d in deltas)
            + f", beside Feigenbaum's delta = {FEIGENBAUM:.4f}. Along a cascade where H is "
              "smooth (a unimodal map with a quadratic extremum) the ratios approach it as k "
              "grows. ")
    errors = np.abs(deltas - FEIGENBAUM) / FEIGENBAUM
    approach = errors[-1] < CONVERGED and (deltas.size < 2 or errors[-1] <= errors[-2])
    if approach:
        close = [f"{100 * e:.1f} %" for e in errors[-2:]]
        return text + (f"Here they approach it: the last {'two are' if len(close) == 2 else 'is'} "
                       f"{' and '.join(close)} off (" + " -> ".join(f"{d:.2f}" for d in deltas)
                       + "). The early ratios are far from it, as they may be: the limit is "
                       "asymptotic, reached as the doublings accumulate.")
    text += (f"Here they do not: the last is {100 * errors[-1]:.0f} % off and they do not "
             "settle (" + " -> ".join(f"{d:.2f}" for d in deltas) + "; the limit is "
             "asymptotic, so early ratios may differ even for a smooth map, but the later "
             "ones should then draw closer). ")
    ends = [(b.attrs["period"], end, e) for b, e in zip(c.branches, eta)
            if (end := cascade_end(b))]
    if ends:
        last_gap = eta[-1] - eta[-2]
        text += ("Why: H is not smooth along this cascade: "
                 + "; ".join(f"the period-{p} branch ends at a {end.split(' at ')[0]} "
                             f"{float(end.split('= ')[1]) - e:.1e} beyond its doubling"
                             for p, end, e in ends)
                 + f" (the last interval eta_{len(eta)} - eta_{len(eta) - 1} is "
                   f"{last_gap:.1e}). There H^p is discontinuous: a breakaway becomes "
                   "tangent (G' = 0) and H' is unbounded, so the later doublings lie next "
                   "to a nonsmooth point of H, where the universality of smooth maps does "
                   "not hold.")
    else:
        text += ("This run does not explain it: no branch of the cascade ends at a "
                 "switching point (a grazing or a tangent breakaway) between the doublings.")
    return text


_MEETS = re.compile(r"meets a (\S+) .*\) at (\S+ = [^,]+, \S+ = \S+ \(error [^)]+\))")
_SHORT_OF = re.compile(r"Newton failed \(step [^)]+\) at (\S+ = [^,]+, \S+ = [^:]+): "
                       r"nearest switch a (\S+) \(z = ([^,)]+)")


def _short(ends: str) -> str:
    """A curve's two ends (one line each, ``plane.join_curves``) for the table: where it
    meets a grazing (kind, place, error), or where Newton fails short of one, not located;
    other reasons as they are."""
    out = []
    for end in ends.split("\n"):
        if m := _MEETS.search(end):
            out.append(f"meets a {m[1]} at {m[2]}")
        elif m := _SHORT_OF.search(end):
            out.append(f"Newton failed at {m[1]}, short of a {m[2]} (z = {m[3]}): not located")
        else:
            out.append(end.replace(": a cusp, a grazing or the range edge", ""))
    return "; ".join(out)


def _curves(rep, data) -> list:
    ds, plane = data
    n = ds.sizes["curve"]
    kinds = ds.curve_kind.values
    periods = ds.curve_period.values
    out = ["### Curves over the (eta, u0) map, M = 3, N = 5", "",
           f"Every period-1 to 3 orbit on the lines u0 = {ds.attrs['lines']} (at "
           f"{ds.attrs['starts']} values of eta each) was continued in eta over [0.5, 3]; "
           f"each fold and period doubling found was continued in (eta, u0) over "
           f"[0.5, 3] x [0.05, 1.5]. {n} curves, drawn in figcurves over a "
           f"{plane.sizes['eta']} x {plane.sizes['u0']} period map "
           f"(n = {plane.attrs['n']}, transient {plane.attrs['transient']}).", "",
           "| curve | kind | period | started on u0 = | at eta = | points | eta range | "
           "u0 range | largest abs(m - c), abs(R) | ends |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    idx = ds.curve_index.values
    for k in range(n):
        sel = idx == k
        e, u = ds.eta.values[sel], ds.u0.values[sel]
        c = 1.0 if kinds[k] == "fold" else -1.0
        dm = np.abs(ds.multiplier.values[sel] - c).max()
        out.append(f"| curve {k + 1} | {kinds[k]} | {periods[k]} | "
                   f"{ds.curve_line.values[k]:g} | "
                   f"{ds.curve_start.values[k]:.10f} | {sel.sum()} | "
                   f"[{e.min():.4f}, {e.max():.4f}] | [{u.min():.4f}, {u.max():.4f}] | "
                   f"{dm:.1e}, {ds.residual.values[sel].max():.1e} | "
                   f"{_short(ds.curve_ends.values[k])} |")
    found = {p: int(np.sum(periods == p)) for p in (1, 2, 3)}
    text = ("Curves by period: " + ", ".join(f"period {p}: {m}" for p, m in found.items())
            + ". ")
    if found[1] == 0:
        ones = float(np.mean(plane.period.values == 1))
        text += ("No period-1 curve: no period-1 orbit was found on the lines searched; "
                 f"{100 * ones:.0f} % of the map's points are of period 1. ")
    text += ("A curve ends at the plane's edge, or where it meets a grazing: a "
             "codimension-two point (R = 0, m = c and the grazing function z = 0), located "
             "by bisection along the curve to 1e-10 and named by the grazing function that "
             "vanishes there. 'Not located' marks an end where Newton fails short of a "
             "switch; the nearest one and its z are given. These are mostly slips that "
             "reach belt speed almost tangentially, where H^p jumps within the difference "
             "step of the orbit. Grazing curves themselves are not continued here.")
    return out + ["", text, ""]
