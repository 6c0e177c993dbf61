"""The report of ``stickslip reproduce``: each statement of the paper's sections 4 and 5
against what was measured in this run.  Every number is computed from the run's data."""

from __future__ import annotations

import numpy as np

from ..._version import __version__
from ...analysis.classify import EXPONENT_TOL, PERIOD_TOL
from .figures import DIAGRAMS

NON_PERIODIC = ("chaotic", "quasi-periodic", "unresolved")


# -- measurements on a bifurcation dataset ---------------------------------------------
def _dim(ds):
    return next(d for d in ds["x"].dims if d not in ("sweep", "iterate"))


def shares(ds, lo=-np.inf, hi=np.inf, among=None) -> dict:
    """Fraction of parameter values of each motion in [lo, hi] (among those motions only)."""
    p = ds[_dim(ds)].values
    sel = (p >= lo) & (p <= hi)
    if among is not None:
        sel &= np.isin(ds["motion"].values, among)
    m = ds["motion"].values[sel]
    return {k: float(np.mean(m == k)) if m.size else np.nan
            for k in ("periodic", "chaotic", "quasi-periodic", "unresolved")}


def windows(ds, min_values=2):
    """Runs of consecutive values with the same period p > 0: (p, first, last, count)."""
    p = ds[_dim(ds)].values
    per = ds["period"].values
    out, i = [], 0
    while i < len(per):
        j = i
        while j + 1 < len(per) and per[j + 1] == per[i]:
            j += 1
        if per[i] > 0 and j - i + 1 >= min_values:
            out.append((int(per[i]), float(p[i]), float(p[j]), j - i + 1))
        i = j + 1
    return out


def step(ds) -> float:
    p = ds[_dim(ds)].values
    return float(p[1] - p[0]) if len(p) > 1 else np.nan


def _pct(x):
    return "n/a" if not np.isfinite(x) else f"{100 * x:.0f} %"


def _share_text(s):
    return (f"periodic {_pct(s['periodic'])}, chaotic {_pct(s['chaotic'])}, quasi-periodic "
            f"{_pct(s['quasi-periodic'])}, unresolved {_pct(s['unresolved'])}")


def _median_abs_exponent(ds, lo=-np.inf, hi=np.inf):
    p = ds[_dim(ds)].values
    A = ds["lyapunov"].values[(p >= lo) & (p <= hi)]
    A = A[np.isfinite(A)]
    return (float(np.median(np.abs(A))), float(A.max())) if A.size else (np.nan, np.nan)


def period_counts(ds, lo=-np.inf, hi=np.inf):
    """{period: number of values} over periodic values in [lo, hi], most common first."""
    p = ds[_dim(ds)].values
    per = ds["period"].values[(p >= lo) & (p <= hi)]
    per = per[per > 0]
    u, c = np.unique(per, return_counts=True)
    order = np.argsort(-c)
    return {int(u[k]): int(c[k]) for k in order}


def last_non_periodic(ds):
    """Largest parameter value that is not periodic (nan if every value is periodic)."""
    p = ds[_dim(ds)].values
    bad = np.isin(ds["motion"].values, NON_PERIODIC)
    return float(p[bad].max()) if bad.any() else np.nan


def envelope_fit(ds, hi):
    """Linear fits of max x and min x against the parameter over non-periodic values <= hi:
    ((slope, intercept, R^2) upper, (...) lower, number of values)."""
    p = ds[_dim(ds)].values
    sel = (p <= hi) & np.isin(ds["motion"].values, NON_PERIODIC) & (p > 0)
    if sel.sum() < 3:
        return None
    x = ds["x"].values[sel]
    fits = []
    for y in (np.nanmax(x, axis=1), np.nanmin(x, axis=1)):
        c = np.polyfit(p[sel], y, 1)
        res = np.polyval(c, p[sel]) - y
        r2 = 1.0 - float(np.sum(res ** 2) / np.sum((y - y.mean()) ** 2))
        fits.append((float(c[0]), float(c[1]), r2))
    return fits[0], fits[1], int(sel.sum())


def jumps(ds, sweep, period=1):
    """Parameter intervals where the period-`period` branch x jumps by more than 10 steps'
    worth of its local slope: [(p_before, p_after, x_before, x_after)] in sweep order."""
    d = ds.sel(sweep=sweep)
    p = d[_dim(ds)].values
    x = d["x"].values[:, -1]
    per = d["period"].values
    order = np.arange(len(p)) if sweep == "forward" else np.arange(len(p))[::-1]
    dx = np.abs(np.diff(x[order]))
    ok = (per[order][1:] == period) & (per[order][:-1] == period)
    typical = np.median(dx[ok]) if ok.any() else np.nan
    out = []
    for k in np.nonzero(ok & (dx > 20 * typical))[0]:
        a, b = order[k], order[k + 1]
        out.append((float(p[a]), float(p[b]), float(x[a]), float(x[b])))
    return out


def doubling_routes(ds):
    """Period-doubling cascades: windows of period p next to a window of period 2p (within
    two grid steps), then chaos beyond: [(p, 2p, edge of 2p window, direction)]."""
    w = windows(ds)
    h = step(ds)
    out = []
    for (p1, a1, b1, _), (p2, a2, b2, _) in zip(w, w[1:]):
        if p2 == 2 * p1 and a2 - b1 <= 3 * h:
            out.append((p1, p2, b2, "increasing"))
        elif p1 == 2 * p2 and a2 - b1 <= 3 * h:
            out.append((p2, p1, a1, "decreasing"))
    return out


def chaos_after(ds, edge, direction, width=5):
    """Share of chaotic values just beyond a parameter value (width grid steps)."""
    p = ds[_dim(ds)].values
    h = step(ds)
    sel = (p > edge) & (p <= edge + width * h) if direction == "increasing" else \
        (p < edge) & (p >= edge - width * h)
    m = ds["motion"].values[sel]
    return float(np.mean(m == "chaotic")) if m.size else np.nan


# -- the report ------------------------------------------------------------------------
class _Table:
    def __init__(self):
        self.rows = []

    def add(self, claim, measured, verdict):
        self.rows.append((claim, measured, verdict))

    def markdown(self):
        lines = ["| # | Paper | stickslip measured | Verdict |", "|---|---|---|---|"]
        for i, (c, m, v) in enumerate(self.rows, 1):
            lines.append(f"| {i} | {c} | {m} | **{v}** |")
        return "\n".join(lines)


def _verdict(ok):
    return "n/a" if ok is None else ("agrees" if ok else "disagrees")


def _missing(t, claim):
    t.add(claim, "not computed in this run", "n/a")


def write_report(rep, extra=()):
    """Write rep.out/report.md and return its path; extra: more markdown lines, a section
    after the paper's (the orbit studies, :mod:`.report_orbits`)."""
    t41, t42, t5 = _Table(), _Table(), _Table()
    _section_41(rep, t41)
    _section_42(rep, t42)
    _conclusions(rep, t5, t41, t42)
    lines = [
        "# Reproduction of Cheng & Zu, *Dynamics of a dry friction oscillator under "
        "two-frequency excitations*",
        "",
        f"Generated by `stickslip reproduce{' --quick' if rep.quick else ''}` "
        f"(stickslip {__version__}) in {rep.seconds.get('total', np.nan):.1f} s."
        + (" **Interrupted: only the finished parts are reported.**" if rep.interrupted
           else ""),
        "Every number below was measured in that run; nothing is copied from the paper.",
        "",
        "## Settings",
        "",
        "Parameters of eq. (22) unless varied: lam = 0, xfk = 2.5, xfs = 4, xv = 1, "
        "u0 = 0.25, eta = 2/3. Start: stuck on the belt at x = 0, tau = 0.",
        f"Motion labels (`stickslip.analysis.classify`): period = smallest p with "
        f"|phi_(i+p) - phi_i| <= {PERIOD_TOL:g} rad over the kept iterates; "
        f"chaotic = exponent > {EXPONENT_TOL:g} and > 3x its error; quasi-periodic = "
        f"|exponent| <= {EXPONENT_TOL:g} with no period; the exponent is eq. (21) with the "
        "analytic H'.",
        "",
        _ranges(rep),
        "",
        "## Section 4.1: eta as parameter",
        "",
        t41.markdown(),
        "",
        "## Section 4.2: u0 as parameter",
        "",
        t42.markdown(),
        "",
        "## Section 5: conclusions",
        "",
        t5.markdown(),
        "",
        *extra,
        "## Figures",
        "",
        *[f"![{p.stem}]({p.name})" if p.suffix != ".pdf" else f"[{p.stem}]({p.name}) (PDF)"
          for p in rep.files if p.suffix in (".png", ".svg", ".pdf")],
        "",
        "## Files",
        "",
        "Data (NetCDF, with every parameter as attributes): "
        + ", ".join(f"`{p.name}`" for p in rep.files if p.suffix == ".nc"),
        "",
    ]
    path = rep.out / "report.md"
    path.write_text("\n".join(lines))
    return path


def _ranges(rep):
    rows = ["| Figure | M/N | parameter range | values | kept iterates | transient | "
            "exponent iterates | time (s) |", "|---|---|---|---|---|---|---|---|"]
    for d in DIAGRAMS:
        if d.key not in rep.diagrams:
            continue
        g = d.quick if rep.quick else d.full
        rows.append(f"| {d.title} | {d.M}/{d.N} | {d.parameter} in [{d.lo:g}, {d.hi:g}]"
                    f"{' (followed both ways)' if d.follow else ''} | {g.values} | {g.n} | "
                    f"{g.transient} | {g.lyapunov} | {rep.seconds.get(d.key, np.nan):.1f} |")
    return "\n".join(rows)


def _section_41(rep, t):
    D = rep.diagrams
    a = D.get("3a")
    if a is not None:
        s = shares(a, hi=0.75)
        med, mx = _median_abs_exponent(a, hi=0.75)
        t.add("Fig. 3(a), M/N = 3/5: for eta < 0.75 the motion is basically chaotic",
              f"eta in [0.2, 0.75]: {_share_text(s)}; median abs(exponent) {med:.2g}, "
              f"largest exponent {mx:.3g}."
              + (" Points fill the band x = xfs + F(phi) because the breakaway phases are "
                 "dense, but the exponent is ~0: quasi-periodic (circle-map) motion, not "
                 "chaos" if s["quasi-periodic"] > s["chaotic"] else ""),
              _verdict(s["chaotic"] >= 0.5))
        pc = period_counts(a, lo=0.75)
        top = list(pc)[:4]
        t.add("Fig. 3(a): for larger eta multiple periodic solutions; the 3- and 5-period "
              "ones are distinct",
              "periods by number of eta values above 0.75: "
              + ", ".join(f"{p}: {pc[p]}" for p in top)
              + "; widest windows: " + _widest(a, 4),
              _verdict({3, 5} <= set(top[:2])))
    else:
        _missing(t, "Fig. 3(a)")
    _fig4(rep, t)
    b = D.get("3b")
    if b is not None:
        s_lo, s_hi = shares(b, hi=1.0), shares(b, lo=1.0)
        t.add("Fig. 3(b), M/N = 1/3: chaos at small eta, periodic windows as eta grows",
              f"eta <= 1: {_share_text(s_lo)}; eta > 1: {_share_text(s_hi)}",
              _verdict(s_lo["chaotic"] > s_hi["chaotic"] and s_hi["periodic"] > 0.5))
        pc = period_counts(b)
        top = list(pc)[:3]
        t.add("Fig. 3(b): the obvious periodic solutions are of period 1 and 3",
              "periods by number of eta values: " + ", ".join(f"{p}: {pc[p]}" for p in top),
              _verdict({1, 3} <= set(top[:2])))
    j = D.get("3b_jump")
    if j is not None:
        f, bk = jumps(j, "forward"), jumps(j, "backward")
        txt = (f"following the period-1 orbit over eta in [2.30, 2.60] (step {step(j):.2g}): "
               "forward sweep jumps " + _jump_text(f) + "; backward sweep jumps "
               + _jump_text(bk))
        ok = None
        if f and bk:
            lo, hi = min(bk[0][:2]), max(f[0][:2])
            txt += f". Two period-1 orbits coexist for eta in about [{lo:.3f}, {hi:.3f}] " \
                   "(hysteresis)"
            ok = min(abs(p - 2.43) for p in (*f[0][:2], *bk[0][:2])) < 0.02
        t.add("Fig. 3(b): a jump in the 1-period solution at eta = 2.43", txt, _verdict(ok))
    _fig5(rep, t)
    _structure(rep, t)
    _fig6(rep, t)


def _widest(ds, k):
    w = sorted(windows(ds), key=lambda r: r[2] - r[1], reverse=True)[:k]
    return ", ".join(f"period {p} on [{a:.3f}, {b:.3f}]" for p, a, b, _ in w)


def _jump_text(js):
    if not js:
        return "nowhere"
    return "; ".join(f"between eta = {a:.4f} and {b:.4f} (x {xa:.3f} -> {xb:.3f})"
                     for a, b, xa, xb in js)


def _fig4(rep, t):
    L = rep.exponents.get("4")
    if L is None:
        return _missing(t, "Fig. 4")
    starts = [L.exponent] + [r.exponent for _, _, r in rep.start_exponents]
    t.add("Fig. 4(b), M/N = 3/5, eta = 2.304: the Lyapunov exponent converges to 0.051",
          f"{L.exponent:.4f} +- {L.error:.4f} over {L.n} iterates from the default start; "
          f"{len(starts)} starts give {min(starts):.4f} to {max(starts):.4f} "
          f"(flow exponent per unit time {L.flow_exponent:.4f})",
          _verdict(abs(L.exponent - 0.051) <= max(3 * L.error, 0.003)))
    sec = rep.sections["4"]
    stuck = float(np.mean(sec.mode == 0))
    distinct = len(np.unique(np.round(sec.x, 6)))
    t.add("Fig. 4(a): the Poincare section (phi = 0) consists of line segments at "
          "irregular intervals, unlike the finite point sets of periodic and closed curves "
          "of quasi-periodic motion: chaos",
          f"{len(sec.x)} section points, {distinct} distinct to 1e-6 (not a finite set); "
          f"{_pct(stuck)} of them in stick, i.e. on the line segment x' = x_v, spread over "
          f"x in [{sec.x.min():.3f}, {sec.x.max():.3f}]; with the exponent above > 0: chaos",
          _verdict(distinct > 0.9 * len(sec.x) and L.exponent > 3 * L.error))


def _fig5(rep, t):
    d = rep.diagrams.get("5")
    if d is None:
        return _missing(t, "Fig. 5")
    w = [r for r in windows(d) if r[0] > 1]
    seq = _window_sequence(w)
    if len(seq) >= 3:
        widths = [b - a + step(d) for _, a, b, _ in seq]
        # grid-resolved widths: never wider to the left, and narrower overall
        narrow = all(x <= y + 1e-12 for x, y in zip(widths, widths[1:])) and \
            widths[0] < widths[-1]
        txt = (f"{len(seq)} windows resolved (grid step {step(d):.1e}), left to right: "
               + ", ".join(f"period {p} width {wd:.2e}"
                           for (p, _, _, _), wd in zip(seq, widths)))
        ok = narrow
    else:
        txt, ok = "fewer than 3 windows with periods differing by 3 were resolved", False
    t.add("Fig. 5, eta in [1.7975, 1.810]: periodic windows become narrower from right to "
          "left, with the period increased by 3 consecutively", txt, _verdict(ok))


def _window_sequence(w):
    """Longest chain of windows, left to right, whose periods fall by 3 each."""
    best = []
    for i in range(len(w)):
        chain = [w[i]]
        for r in w[i + 1:]:
            if r[0] == chain[-1][0] - 3:
                chain.append(r)
        best = max(best, chain, key=len)
    return best


def _structure(rep, t):
    rows = []
    ok = True
    for key, name in (("3c", "1/9"), ("3d", "5/1"), ("3e", "9/1")):
        d = rep.diagrams.get(key)
        if d is None:
            continue
        mid = float(np.median(d["eta"].values))
        s_lo, s_hi = shares(d, hi=mid), shares(d, lo=mid)
        irregular_lo = 1 - s_lo["periodic"]
        rows.append(f"{name}: non-periodic share eta < {mid:.2f}: {_pct(irregular_lo)}, "
                    f"above: {_pct(1 - s_hi['periodic'])} (chaotic {_pct(s_lo['chaotic'])} / "
                    f"{_pct(s_hi['chaotic'])})")
        ok &= irregular_lo > 1 - s_hi["periodic"]
    if rows:
        t.add("Figs. 3(c-e), M/N = 1/9, 5/1, 9/1 comply with the structure: irregular motion "
              "at small eta, periodic windows at larger eta", "; ".join(rows), _verdict(ok))
    ratio = _ratio_trend(rep, ["3c", "3b", "3a", "3f", "3d", "3e"], "eta")
    if ratio:
        t.add("Figs. 3: as M/N increases from 1/9 to 9/1, less chaotic and more periodic "
              "motion (with respect to eta)", *ratio)
    f = rep.diagrams.get("3f")
    if f is not None and all(k in rep.diagrams for k in ("3a", "3b", "3c", "3d", "3e")):
        non = {k: 1 - shares(rep.diagrams[k])["periodic"] for k in
               ("3a", "3b", "3c", "3d", "3e", "3f")}
        below = [non[k] for k in ("3a", "3b", "3c")]
        above = [non[k] for k in ("3d", "3e")]
        t.add("Fig. 3(f), M = N = 1: the proportion of chaotic solutions lies between those "
              "for M/N > 1 and M/N < 1",
              f"non-periodic share 1/1: {_pct(non['3f'])}; M/N < 1: "
              f"{', '.join(_pct(x) for x in below)}; M/N > 1: "
              f"{', '.join(_pct(x) for x in above)}",
              _verdict(max(above) <= non["3f"] <= min(below)))


def _ratio_trend(rep, keys, par):
    """Shares per figure, ordered by M/N, and whether the non-periodic share falls."""
    ds = [(rep.diagrams[k].attrs["M"] / rep.diagrams[k].attrs["N"], k) for k in keys
          if k in rep.diagrams]
    if len(ds) < 3:
        return None
    ds.sort()
    txt, non, chaos = [], [], []
    for r, k in ds:
        s = shares(rep.diagrams[k])
        a = rep.diagrams[k].attrs
        txt.append(f"{a['M']}/{a['N']}: periodic {_pct(s['periodic'])}, chaotic "
                   f"{_pct(s['chaotic'])}, quasi-periodic {_pct(s['quasi-periodic'])}")
        non.append(1 - s["periodic"])
        chaos.append(s["chaotic"])
    rho = _spearman([r for r, _ in ds], non)
    rho_c = _spearman([r for r, _ in ds], chaos)
    msg = ("; ".join(txt) + f". Rank correlation of M/N with the non-periodic share "
           f"{rho:+.2f}, with the chaotic share {rho_c:+.2f}")
    return msg, _verdict(rho < -0.5)


def _spearman(a, b):
    ra = np.argsort(np.argsort(a)).astype(float)
    rb = np.argsort(np.argsort(b)).astype(float)
    if ra.std() == 0 or rb.std() == 0:
        return np.nan
    return float(np.corrcoef(ra, rb)[0, 1])


def _fig6(rep, t):
    d = rep.diagrams.get("6a")
    if d is None:
        return _missing(t, "Fig. 6")
    routes = doubling_routes(d)
    parts = [f"period {p} -> {q} ending at eta = {e:.4f} (eta {dr}), chaotic just beyond: "
             f"{_pct(chaos_after(d, e, dr))}" for p, q, e, dr in routes]
    ok = any(chaos_after(d, e, dr) > 0.5 for _, _, e, dr in routes)
    t.add("Fig. 6(a), M = N = 1, eta in [1.955, 1.980]: a period-doubling route to chaos",
          "; ".join(parts) if parts else "no period-doubling pair of windows resolved",
          _verdict(ok))
    A = d["lyapunov"].values
    chaotic = d["motion"].values == "chaotic"
    Ac = A[chaotic] if chaotic.any() else np.array([np.nan])
    t.add("Fig. 6(b): the Lyapunov exponents of Fig. 6(a) (positive in the chaotic bands)",
          f"exponent in [{np.nanmin(A):.3f}, {np.nanmax(A):.3f}]; {_pct(np.mean(chaotic))} of "
          f"the values chaotic, their exponents {np.min(Ac):.3f} to {np.max(Ac):.3f}. "
          "Agreement with "
          "Ref. [5] (single excitation) is not checked: its data are not available here",
          _verdict(bool(chaotic.any())))


def _section_42(rep, t):
    D = rep.diagrams
    a = D.get("7a")
    if a is not None:
        s_lo = shares(a, hi=0.3)
        edge = last_non_periodic(a)
        hi_per = period_counts(a, lo=edge)
        fp = a["forcing_periods"].values[a["u0"].values > edge]
        t.add("Fig. 7(a), M/N = 4/17: for small u0 only chaotic solutions",
              f"u0 <= 0.3: {_share_text(s_lo)}", _verdict(s_lo["chaotic"] >= 0.5))
        t.add("Fig. 7(a): for large enough u0 only periodic motion, of period 17 = N",
              f"every u0 > {edge:.3f} is periodic; their periods (breakaways per orbit): "
              + ", ".join(f"{p}: {c} values" for p, c in hi_per.items())
              + f"; orbit length {_list(np.unique(fp))} forcing period(s) T = 2 pi N/eta",
              _verdict(edge < 2.0 and list(hi_per)[:1] == [17]))
        _linear(t, a, "7(a)")
    else:
        _missing(t, "Fig. 7(a)")
    L = rep.exponents.get("8")
    if L is not None:
        t.add("Fig. 8, M/N = 4/17, u0 = 0.6: Poincare section and exponent imply chaos",
              f"exponent {L.exponent:.4f} +- {L.error:.4f} over {L.n} iterates "
              f"(flow exponent {L.flow_exponent:.5f} per unit time); section: "
              f"{len(rep.sections['8'].x)} points, "
              f"{len(np.unique(np.round(rep.sections['8'].x, 6)))} distinct",
              _verdict(L.exponent > 3 * L.error and L.exponent > 0))
    for key, (M, N) in (("7b", (1, 9)), ("7c", (3, 1)), ("7d", (9, 1))):
        d = D.get(key)
        if d is None:
            continue
        edge = last_non_periodic(d)
        pc = period_counts(d, lo=edge)
        s_lo = shares(d, hi=0.3)
        fp = d["forcing_periods"].values[d["u0"].values > edge]
        t.add(f"Fig. 7({key[1]}), M/N = {M}/{N}: chaos first, then alternating windows and "
              f"chaos{' (9/1: periodic over the full range)' if M == 9 else ''}; for large "
              f"u0 only periodic motion of period N = {N}",
              f"u0 <= 0.3: {_share_text(s_lo)}; all values periodic above u0 = {edge:.3f}; "
              "periods there: " + ", ".join(f"{p}: {c}" for p, c in list(pc.items())[:4])
              + f" (orbit length {_list(np.unique(fp))} forcing period(s))",
              _verdict(edge < 2.0 and list(pc)[:1] == [N]
                       and (M != 9 or shares(d, lo=0.01)["periodic"] > 0.95)))
        _linear(t, d, f"7({key[1]})")
    _ratio_u0(rep, t)
    e = D.get("7e")
    if e is not None:
        edge = last_non_periodic(e)
        t.add("Fig. 7(e), M = N = 1 obeys the same rules",
              f"u0 <= 0.3: {_share_text(shares(e, hi=0.3))}; all periodic above u0 = "
              f"{edge:.3f}, periods there: {_list(list(period_counts(e, lo=edge))[:3])}",
              _verdict(edge < 2.0 and list(period_counts(e, lo=edge))[:1] == [1]))
    _fig9(rep, t)


def _list(v):
    return ", ".join(str(int(x)) for x in v) if len(v) else "none"


def _linear(t, d, name):
    fit = envelope_fit(d, hi=0.5)
    if fit is None:
        return
    (su, iu, ru), (sl, il, rl), k = fit
    good = [r >= 0.99 for r in (ru, rl)]
    t.add(f"Fig. {name}: where chaos occurs at small u0, the upper and lower limits of x "
          "grow linearly with u0",
          f"over {k} non-periodic values u0 <= 0.5: max x = {iu:.3f} + {su:.3f} u0 "
          f"(R^2 = {ru:.4f}), min x = {il:.3f} {sl:+.3f} u0 (R^2 = {rl:.4f}). By eq. (19) "
          "with lam = 0, x = +-xfs + F(phi) and F is proportional to u0: a limit is linear "
          "while the set of breakaway phases near the extremum of F stays the same. "
          f"Motion of those values: {_share_text(shares(d, 1e-12, 0.5, among=NON_PERIODIC))}",
          "agrees" if all(good) else ("partly (upper limit only)" if good[0] else
                                      "partly (lower limit only)" if good[1] else "disagrees"))


def _ratio_u0(rep, t):
    ratio = _ratio_trend(rep, ["7b", "7a", "7e", "7c", "7d"], "u0")
    if ratio:
        t.add("Figs. 7(a-d): the bigger M/N, the larger the percentage of periodic motion "
              "over u0", *ratio)
    d = rep.diagrams.get("7_9over7")
    if d is not None:
        s = shares(d, lo=1e-9)
        t.add("Section 4.2: for M/N = 9/7 only periodic solutions exist with respect to u0",
              f"u0 in (0, 2]: {_share_text(s)} (u0 = 0, no forcing, is excluded)",
              _verdict(s["periodic"] > 0.95))


def _fig9(rep, t):
    d = rep.diagrams.get("9")
    if d is None:
        return _missing(t, "Fig. 9")
    w = windows(d)
    A = d["lyapunov"].values
    t.add("Fig. 9, M = N = 1, u0 in [0.145, 0.152]: one periodic window with a unique "
          "pattern",
          f"{_share_text(shares(d))}; windows: "
          + (", ".join(f"period {p} on [{a:.5f}, {b:.5f}]" for p, a, b, _ in w[:4])
             or "none") + f"; exponents {np.nanmin(A):.4f} to {np.nanmax(A):.4f} (weakly "
          "attracting: transient 15000-20000 breakaways needed)",
          _verdict(len(w) > 0))


def _pooled(rep, picks):
    """Motion shares pooled over the values <= hi of several diagrams."""
    m = [rep.diagrams[k]["motion"].values[rep.diagrams[k][_dim(rep.diagrams[k])].values <= hi]
         for k, hi in picks if k in rep.diagrams]
    if not m:
        return "n/a"
    m = np.concatenate(m)
    return _share_text({k: float(np.mean(m == k)) for k in
                        ("periodic", "chaotic", "quasi-periodic", "unresolved")}) + \
        f" of {m.size} values"


def _conclusions(rep, t, t41, t42):
    """Section 5 restates section 4: each conclusion cites the rows that measure it."""
    def cite(*picks):
        found = [(name, i, r) for name, tab, word in picks
                 for i, r in enumerate(tab.rows, 1) if word in r[0]]
        text = "; ".join(f"{name} row {i}: {r[2]}" for name, i, r in found) or "n/a"
        v = [r[2] for _, _, r in found]
        verdict = "n/a" if not v else "agrees" if all(x == "agrees" for x in v) else \
            "disagrees" if all(x == "disagrees" for x in v) else "partly"
        return text, verdict
    low = _pooled(rep, [("3" + k, 0.75) for k in "abcdef"] + [("7" + k, 0.3) for k in "abcde"])
    text, verdict = cite(("4.1", t41, "basically chaotic"), ("4.1", t41, "chaos at small eta"),
                ("4.1", t41, "comply with the structure"), ("4.2", t42, "only chaotic"),
                ("4.2", t42, "chaos first"))
    t.add("1. For small excitation frequency and amplitude only chaos; periodic windows "
          "among chaos bands at larger values",
          f"pooled over Figs. 3 (eta <= 0.75) and 7 (u0 <= 0.3): {low}. " + text, verdict)
    t.add("2. Limits of x linear in the amplitude where chaos occurs; only periodic motion "
          "for large enough excitation",
          *cite(("4.2", t42, "grow linearly"), ("4.2", t42, "only periodic motion")))
    t.add("3. The larger M/N, the more likely periodic motion; large excitation gives "
          "N-period solutions",
          *cite(("4.1", t41, "M/N increases"), ("4.2", t42, "bigger M/N"),
                ("4.2", t42, "9/7"), ("4.2", t42, "period 17 = N"),
                ("4.2", t42, "period N =")))
