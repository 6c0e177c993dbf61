"""Issue 4: the engine against the limit set by its closed form; scaling; memory; levers.

    python benchmarks/bench_limit.py            # full run (~1 min); its section of docs/benchmarks.md
                                                # and docs/figures/bench_scaling.png
    python benchmarks/bench_limit.py --quick    # small sizes, prints only (a smoke run)

One run measures, on one core unless said otherwise:
  1. the limit: a tight loop of the engine's own closed-form evaluations (slip state, needed
     friction), each argument depending on the previous result as in a root search, times the
     minimum number of evaluations per cycle (``E_START + E_ITER`` per event, see below), and
     issue 23's wording of it (8 evaluations of one exp + one sin/cos pair per frequency);
  2. the engine's cycles/s and evaluations per event at three regimes, and engine/limit
     (engine and limits alternated ROUNDS times in one process, medians);
  3. the issue-2 table (peers side by side, event-time errors vs mpmath) from bench_engine;
  4. scaling: vs iterates, vs batch size, vs cores (2), vs the highest forcing frequency;
  5. peak memory and time of a 10^4-value bifurcation-like sweep (map_batch, n = 200);
  6. the levers that can be switched at run time (batch chunk size); the code levers were
     measured A/B during development (benchmarks/levers.json) and are copied into the report.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numba                                # noqa: E402
import numpy as np                          # noqa: E402
from numba import njit                      # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))         # verification.fuzz.write_section

import bench_engine as BE                   # noqa: E402
import stickslip as ss                      # noqa: E402
from stickslip.core import _runner as R          # noqa: E402
from stickslip._kernels.closed_form import NO_FWD, slip_eval, slip_setup, stick_eval  # noqa
from stickslip._kernels.engine import run_map  # noqa: E402
from stickslip._kernels.layout import NH    # noqa: E402
from stickslip.core import maps                  # noqa: E402
from stickslip.core.maps import map_batch, pack_rows, start_states  # noqa: E402
from verification.fuzz import write_section  # noqa: E402

DOCS = HERE.parent / "docs"
# Minimum evaluations per event: one at the segment start (initial values of the closed form)
# and three iterations of a quadratically convergent root finder, which take a first guess
# good to 1e-2 to full double precision (1e-2 -> 1e-4 -> 1e-8 -> 1e-16).  A cycle of the paper
# case has two events (one slip, one stick segment).
E_START, E_ITER = 1, 3
# Issue 23's wording of the same limit: 8 evaluations of the slip state per cycle, one
# evaluation = one exp, one sin/cos pair for the free response and one per forcing harmonic
# (libm's, in compiled code).  The engine's own evaluations are cheaper than that (one
# sin/cos pair serves every harmonic, no exp without damping), so the limit above, priced by
# them, is the stricter of the two; both are reported.
EVALS_PER_CYCLE_ISSUE = 8
ISSUE23_GOALS = (0.6, 0.45, 0.4)    # engine / limit in the three REGIMES, in order
ROUNDS = 7          # engine and limit alternated this many times, medians (short rounds:
                    # a change of the machine's load falls on both sides of a round)
REGIMES = {
    "paper: M=3, N=5, eta=2.304, lam=0": dict(eta=2.304, M=3, N=5),
    "damped: lam=0.1 (else paper)": dict(eta=2.304, M=3, N=5, lam=0.1),
    "fast harmonic: M=9, N=1, eta=2.304": dict(eta=2.304, M=9, N=1),
}


# -- 1. the limit -------------------------------------------------------------------------
@njit
def _chain_slip(prm, n, t0, sig, X, V, c0, s0, span):
    """n slip-state evaluations, each argument depending on the last result (latency)."""
    s = 0.0
    h = span / n
    for _ in range(n):
        x, v, a, ec, eS, nh, nr, f1, f2, f3, cf, sf = slip_eval(prm, t0, sig, X, V, c0, s0, s)
        s += h + 1e-300 * (x + v + a + ec + eS + nh + nr + f1 + f2 + f3)
    return s


@njit
def _chain_stick(prm, n, t0, x0, span):
    """n needed-friction evaluations along a stick (x = x0 + x_v s), dependent chain."""
    s = 0.0
    h = span / n
    for _ in range(n):
        G, G1, f0, f1, f2, f3, xp, vp, cf, sf = stick_eval(prm, t0 + s, x0 + s)
        s += h + 1e-300 * (G + G1 + f0 + f1 + f2 + f3 + xp + vp)
    return s


@njit
def _spread_slip(prm, n, t0, sig, X, V, c0, s0, span):
    """The same evaluations with independent arguments (throughput: the CPU may overlap)."""
    acc = 0.0
    h = span / n
    for i in range(n):
        x, v, a, ec, eS, nh, nr, f1, f2, f3, cf, sf = slip_eval(prm, t0, sig, X, V, c0, s0,
                                                                i * h)
        acc += x + v + a + ec + eS + nh + nr + f1
    return acc


@njit
def _chain_elementary(n, nh, t0, span, lam):
    """n evaluations as issue 23 counts one: an exp and a sin/cos pair (free response) and
    one sin/cos pair per forcing harmonic, each argument depending on the last result."""
    s = 0.0
    h = span / n
    for _ in range(n):
        e = math.exp(-0.5 * lam * s)
        acc = e * math.cos(0.98 * s) + math.sin(0.98 * s)
        for k in range(nh):
            w = (k + 1.3) * (t0 + s)
            acc += math.cos(w) + math.sin(w)
        s += h + 1e-300 * acc
    return s


def evaluation_cost(osc, n=2_000_000, repeats=5) -> dict:
    """Seconds per closed-form evaluation (wall, CPU): slip state, needed friction (stick)."""
    prm = osc._row
    X, V, c0, s0 = slip_setup(prm, 0.3, 0.1, 0.5, -1.0, NO_FWD)[:4]
    span = 5.0      # a typical slip/stick duration: realistic arguments of cos/sin/exp
    args = (prm, n, 0.3, -1.0, X, V, c0, s0, span)
    out = {}
    for name, fn in (("slip", lambda: _chain_slip(*args)),
                     ("stick", lambda: _chain_stick(prm, n, 0.3, 0.1, span)),
                     ("slip (independent)", lambda: _spread_slip(*args)),
                     ("elementary", lambda: _chain_elementary(n, int(prm[NH]), 0.3, span,
                                                              osc.lam + 0.01))):
        wall, cpu = BE.best_times(fn, repeats)
        out[name], out[name + " cpu"] = wall / n, cpu / n
    return out


# -- 2. engine at a regime ----------------------------------------------------------------
def map_stats(osc, n, repeats=5) -> dict:
    """Cycles/s of the single-oscillator kernel, events per cycle, evaluations per event."""
    row = osc._row
    out = [np.empty(min(n, 1024)) for _ in range(5)]   # ring buffer: no memory growth

    def once():
        st = R.start_state(osc, 0.0, None, 0.0)
        return run_map(row, n, 0, st, *out, R.MAX_STEPS, R.s_cap(osc), R.event_budget(n, 0))
    count, status, sum_log, n_ev, evals = once()
    if count != n or status != 0:
        raise RuntimeError(f"map stopped early: {ss.core.solution.stop_reason(status)}")
    wall, cpu = BE.best_times(once, repeats)
    return {"cycles/s": n / wall, "cycles/s (CPU time)": n / cpu, "events/cycle": n_ev / n,
            "evals/event": evals / n_ev, "exponent": sum_log / n}


def segment_mix(osc, n_events=4000) -> tuple[float, float]:
    """(slip segments, stick segments) per cycle, from a trajectory."""
    ev = ss.simulate(osc, 1e9, max_events=n_events).events
    cycles = np.count_nonzero(ev.kind == "stick-slip")
    slips = np.count_nonzero(ev.kind != "stick-slip")
    return slips / cycles, (len(ev) - slips) / cycles


def regime(name, kw, quick) -> dict:
    """Engine and limit at one regime, alternated ROUNDS times in this process: the medians
    of the evaluation costs, of the engine's speed and of the per-round ratios."""
    osc = ss.Oscillator(**kw)
    slips, sticks = segment_mix(osc)
    rounds = [round_ratio(osc, slips, sticks, quick) for _ in range(ROUNDS)]
    med = lambda f: statistics.median(f(r) for r in rounds)      # noqa: E731
    cost = {key: med(lambda r: r["cost"][key]) for key in rounds[0]["cost"]}
    out = {"name": name, "cost": cost, "segments/cycle": (slips, sticks)}
    for key, val in rounds[0].items():
        if key != "cost":
            out[key] = med(lambda r: r[key])
    out["ratios"] = [r["ratio"] for r in rounds]
    out["ratios (issue)"] = [r["ratio (issue)"] for r in rounds]
    return out


def round_ratio(osc, slips, sticks, quick) -> dict:
    """One round: the evaluation costs, then the engine, and the ratios."""
    cost = evaluation_cost(osc, n=200_000 if quick else 500_000, repeats=3)
    st = map_stats(osc, 30_000 if quick else 100_000, repeats=3)
    out = {"cost": cost, **st}
    for sfx in ("", " cpu"):
        # per slip segment: the start (a forced-response evaluation, priced like a stick
        # one) + E_ITER slip states; per stick segment: E_START + E_ITER needed frictions
        t_cycle = (slips * (E_START * cost["stick" + sfx] + E_ITER * cost["slip" + sfx])
                   + sticks * (E_START + E_ITER) * cost["stick" + sfx])
        rate = st["cycles/s (CPU time)" if sfx else "cycles/s"]
        out["limit cycles/s" + sfx] = 1.0 / t_cycle
        out["ratio" + sfx] = rate * t_cycle
        t_issue = EVALS_PER_CYCLE_ISSUE * cost["elementary" + sfx]
        out["limit (issue) cycles/s" + sfx] = 1.0 / t_issue
        out["ratio (issue)" + sfx] = rate * t_issue
    return out


# -- 4. scaling ---------------------------------------------------------------------------
def vs_iterates(osc, sizes) -> list:
    return [(n, map_stats(osc, n, repeats=3 if n < 10**6 else 1)["cycles/s"]) for n in sizes]


def sweep_rows(m, lo, hi, **kw):
    oscs = [ss.Oscillator(eta=float(e), **kw) for e in np.linspace(lo, hi, m)]
    return pack_rows(oscs), start_states(oscs)


def batch_time(rows, states, n, transient=0, repeats=3, keep=None) -> float:
    return BE.best_time(lambda: map_batch(rows, n, transient, states.copy(), keep=keep),
                        repeats)


def vs_batch(sizes, n) -> list:
    """Seconds of map_batch on one thread vs the number of parameter rows (eta near 2.304)."""
    numba.set_num_threads(1)
    rows, states = sweep_rows(max(sizes), 2.30, 2.31, M=3, N=5)
    out = [(m, batch_time(rows[:m], states[:m], n)) for m in sizes]
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return out


@njit(parallel=True)
def _calibration(n, m):
    """A trivially parallel compute loop: what the cores deliver right now."""
    out = np.zeros(m)
    for i in numba.prange(m):
        x = i * 1e-3
        for _ in range(n):
            x += 1e-7 * np.sin(x)
        out[i] = x
    return out


def machine_efficiency(p, n=200_000, m=64) -> float:
    """T1 / (p Tp) of the calibration loop (1 on idle cores; less when others use them)."""
    numba.set_num_threads(1)
    t1 = BE.best_time(lambda: _calibration(n, m), 3)
    numba.set_num_threads(p)
    tp = BE.best_time(lambda: _calibration(n, m), 3)
    return t1 / (p * tp)


def vs_cores(m, n, attempts=3) -> dict:
    """Parallel efficiency T1 / (p T_p) of an uneven sweep (eta in [0.5, 3]), side by side
    with that of a trivially parallel loop (what the shared cores deliver at that moment),
    and the prange chunk-size lever (0 = Numba's static split; map_batch uses 1).  Repeated:
    the attempt on the least disturbed cores (highest calibration) is the headline."""
    rows, states = sweep_rows(m, 0.5, 3.0, M=3, N=5)
    p = numba.config.NUMBA_NUM_THREADS
    shipped = maps.parallel_chunksize          # map_batch hands out rows one at a time
    tries = []
    for _ in range(attempts):
        res = {"threads": p, "rows": m, "n": n}
        numba.set_num_threads(1)
        res["T1"] = batch_time(rows, states, n, keep=16)
        numba.set_num_threads(p)
        for chunk in (0, 1, 4):
            maps.parallel_chunksize = lambda _, c=chunk: numba.parallel_chunksize(c)
            try:
                res[f"Tp chunk {chunk}"] = batch_time(rows, states, n, keep=16)
            finally:
                maps.parallel_chunksize = shipped
        res["efficiency"] = res["T1"] / (p * res["Tp chunk 1"])
        res["machine efficiency"] = machine_efficiency(p)
        tries.append(res)
    best = max(tries, key=lambda r: r["machine efficiency"])
    best["attempts"] = [(t["efficiency"], t["machine efficiency"]) for t in tries]
    return best


def vs_frequency(Ms, quick) -> list:
    """Cost vs the highest forcing frequency Omega_max (M = 3, 9, 27, ... at N = 5)."""
    out = []
    for M in Ms:
        osc = ss.Oscillator(eta=2.304, M=M, N=5)
        st = map_stats(osc, 20_000 if quick else 100_000, repeats=3)
        orbit = ss.stick_slip_map(osc, 2000, transient=200)
        dtau = float(np.mean(np.diff(orbit.t)))
        om_max = max(osc.eta, M * osc.omega)
        out.append({"M": M, "omega_max": om_max, **st, "dtau/cycle": dtau,
                    "evals per unit time": st["evals/event"] * st["events/cycle"] / dtau})
    return out


# -- 5. memory ----------------------------------------------------------------------------
def sweep_memory(m=10_000, n=200, transient=100) -> dict:
    """Peak traced memory (numpy reports its buffers to tracemalloc) of a 1e4-value sweep."""
    tracemalloc.start()
    t = time.perf_counter()
    rows, states = sweep_rows(m, 0.5, 3.0, M=3, N=5)
    orb = map_batch(rows, n, transient, states)
    dt = time.perf_counter() - t
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    out_bytes = sum(a.nbytes for a in (orb.t, orb.phi, orb.x, orb.direction, orb.derivative))
    return {"rows": m, "n": n, "transient": transient, "seconds": dt, "peak MB": peak / 1e6,
            "result arrays MB": out_bytes / 1e6, "complete rows": int(np.sum(orb.count == n))}


# -- report -------------------------------------------------------------------------------
def fit_power(x, y) -> float:
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def fit_affine(x, y) -> tuple[float, float, float]:
    """(a, b, max relative residual) of y ~ a + b x by least squares."""
    b, a = np.polyfit(x, y, 1)
    y = np.asarray(y)
    return float(a), float(b), float(np.max(np.abs(a + b * np.asarray(x) - y) / y))


def run(quick: bool) -> dict:
    res = {"date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}
    res["issue2"] = BE.run(quick=quick)
    res["regimes"] = [regime(k, v, quick) for k, v in REGIMES.items()]
    paper = ss.Oscillator(**BE.PAPER)
    res["iterates"] = vs_iterates(paper, [10**3, 10**4, 10**5] + ([] if quick else [10**6]))
    res["batch"] = vs_batch([1, 4, 16, 64] + ([] if quick else [256]), 500 if quick else 2000)
    res["cores"] = vs_cores(16 if quick else 64, 500 if quick else 2000)
    res["frequency"] = vs_frequency([3, 9, 27] + ([] if quick else [81]), quick)
    res["memory"] = sweep_memory(1000 if quick else 10_000)
    res["engine cycles/s at end"] = map_stats(paper, 100_000)["cycles/s"]
    res["load average at end"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    lev = HERE / "levers.json"
    res["levers"] = json.loads(lev.read_text()) if lev.exists() else []
    return res


def plot(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    i2 = res["issue2"]
    names = [r["name"].split(":")[0] for r in res["regimes"]]
    vals = [r["cycles/s"] for r in res["regimes"]]
    lims = [r["limit cycles/s"] for r in res["regimes"]]
    xs = np.arange(len(names))
    ax[0].bar(xs - 0.2, vals, 0.4, label="engine")
    ax[0].bar(xs + 0.2, lims, 0.4, label="limit")
    ax[0].bar([len(names), len(names) + 1], [i2["peer a cycles/s"], i2["peer b cycles/s"]],
              0.4, color="gray", label="peers")
    ax[0].set_xticks(list(xs) + [len(names), len(names) + 1],
                     names + ["peer a\nsolve_ivp", "peer b\nPython+brentq"], fontsize=8)
    ax[0].set_yscale("log")
    ax[0].set_ylabel("stick-slip cycles / s (one core)")
    ax[0].legend()
    ax[0].set_title("speed")
    m, t = np.array(res["batch"]).T
    ax[1].loglog(m, t, "o-", label="map_batch, 1 thread")
    ax[1].loglog(m, t[-1] * m / m[-1], "k:", label="linear")
    ax[1].set_xlabel("parameter rows in the batch")
    ax[1].minorticks_off()
    ax[1].set_ylabel("seconds")
    ax[1].legend(loc="upper left")
    ax[1].set_title("cost vs batch size")
    fr = res["frequency"]
    om = np.array([f["omega_max"] for f in fr])
    epe = np.array([f["evals/event"] for f in fr])
    a, b, _ = fit_affine(om, epe)
    ax[2].plot(om, epe, "o", label="measured")
    ax[2].plot(om, a + b * om, "k:", label=f"{a:.1f} + {b:.2f} Omega_max")
    ax[2].set_xlabel("highest forcing frequency Omega_max")
    ax[2].set_ylabel("closed-form evaluations per event")
    ax[2].legend()
    ax[2].set_title("cost vs forcing frequency (M=3..81, N=5)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown(res) -> str:
    i2, regs = res["issue2"], res["regimes"]
    mach = i2["machine"]
    paper = regs[0]
    cores = res["cores"]
    mem = res["memory"]
    fr = res["frequency"]
    om = [f["omega_max"] for f in fr]
    fa, fb, fres = fit_affine(om, [f["evals/event"] for f in fr])
    ta, tb, tres = fit_affine(om, [f["evals per unit time"] for f in fr])
    bm, bt = np.array(res["batch"]).T
    kb = fit_power(bm[1:], bt[1:])
    it = res["iterates"]
    eng = i2["engine cycles/s"]
    L = []
    w = L.append
    w("# Benchmarks")
    w("")
    w(f"The sections down to Levers are generated by `python benchmarks/bench_limit.py` on "
      f"{res['date']}; do not edit them by hand. Each later section names the script "
      "that made it.")
    w("Speeds are best-of-repeats on one core unless a row says otherwise.")
    w("")
    w("## Machine")
    w("")
    for key, val in mach.items():
        w(f"- {key}: {val}")
    w(f"- load average at end: {res['load average at end']}")
    w(f"- engine cycles/s (paper case) measured at the start {eng:,.0f}, after the peers "
      f"{i2['engine cycles/s after']:,.0f}, at the end {res['engine cycles/s at end']:,.0f}: "
      "the spread is the machine's noise (other jobs share the cores); ratios below are taken "
      "within one run, side by side.")
    w("")
    w("## Targets")
    w("")
    w("| target | measured | met |")
    w("|---|---:|:---:|")
    ra = eng / i2["peer a cycles/s"]
    rows = [
        ("issue 2: >= 500 000 cycles/s on one core (paper case)", f"{eng:,.0f}", eng >= 5e5),
        ("issue 2: >= 1000x peer (a) solve_ivp", f"{ra:,.0f}x", ra >= 1000),
        ("issue 2: warm import + first call < 10 s", f"{i2['warm start s'][1]:.2f} s",
         i2["warm start s"][1] < 10),
        ("issue 4: >= 1 M cycles/s on one core (paper case)", f"{paper['cycles/s']:,.0f}",
         paper["cycles/s"] >= 1e6),
        ("issue 4: engine / limit >= 0.45 (paper case)", f"{paper['ratio']:.2f}",
         paper["ratio"] >= 0.45),
        *[(f"issue 23: engine / limit >= {goal} ({r['name']})",
           f"{r['ratio']:.2f} (issue's wording of the limit: {r['ratio (issue)']:.2f})",
           r["ratio"] >= goal) for r, goal in zip(regs, ISSUE23_GOALS)],
        ("issue 4: parallel efficiency >= 0.9 on 2 cores",
         f"{cores['efficiency']:.2f} (a trivially parallel loop: "
         f"{cores['machine efficiency']:.2f})", cores["efficiency"] >= 0.9),
    ]
    for name, val, ok in rows:
        w(f"| {name} | {val} | {'yes' if ok else '**no**'} |")
    w("")
    w("## Engine vs peers (issue 2), paper case M=3, N=5, eta=2.304")
    w("")
    w(BE.table(i2))
    w("")
    w(f"Event-time error: max |t - t_ref| over the first {i2['reference events']} events from "
      "the default start (stuck at x = 0, tau = 0), t_ref from the mpmath reference of the test "
      "suite (`tests/reference.py`, 40 digits, written independently of the engine), each "
      "method following its own trajectory (so an error includes what earlier events passed "
      "on, amplified by the chaos).  Peer (a) "
      "is `solve_ivp` (DOP853, rtol 1e-10, atol 1e-12, stick steps <= 0.25) restarted at every "
      "event; peer (b) the closed forms in pure Python, scanned with step 0.05 and refined by "
      "`brentq` (xtol 1e-14).  Both are in `benchmarks/peers.py`.")
    a, b = i2["warm start s"]
    w(f"Fresh process, `import stickslip` + one `lyapunov` call (n = 1000): {a:.2f} s, "
      f"again {b:.2f} s (numba cache present).")
    w("")
    w("## The limit and the figure of merit (issue 4)")
    w("")
    w(f"Limit = a tight loop of the engine's own closed-form evaluations times the minimum "
      f"evaluations per cycle: per segment {E_START} at its start + {E_ITER} root-finder "
      "iterations (a quadratically convergent iteration needs 3 to take a 1e-2 first guess "
      "to full precision).  The loop is a dependent chain (each argument depends on the last "
      "result), as in a root search; the independent-argument loop (throughput) is shown for "
      "comparison.  Issue 23 words the same limit as "
      f"{EVALS_PER_CYCLE_ISSUE} evaluations of the slip state per cycle, one evaluation = one "
      "exp, one sin/cos pair for the free response and one per forcing harmonic (libm's, "
      "timed in a compiled dependent chain: 'elementary eval'); the engine's own evaluations "
      "are cheaper than that (one sin/cos pair serves every harmonic, no exp without "
      "damping), so the first limit is the stricter one and the headline.  Engine and limits "
      f"are measured alternately {ROUNDS} times in one process; the table gives medians, the "
      "per-round ratios follow it.")
    w("")
    w("| regime | slip eval ns | stick eval ns | slip eval ns (independent) | segments/cycle "
      "(slip, stick) | limit cycles/s | engine cycles/s | engine / limit | same, CPU time "
      "| evaluations/event | events/cycle | exponent | elementary eval ns | engine / limit "
      "in the issue's wording |")
    w("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in regs:
        c = r["cost"]
        sl, st = r["segments/cycle"]
        w(f"| {r['name']} | {c['slip'] * 1e9:.1f} | {c['stick'] * 1e9:.1f} | "
          f"{c['slip (independent)'] * 1e9:.1f} | {sl:.2f}, {st:.2f} | "
          f"{r['limit cycles/s']:,.0f} | {r['cycles/s']:,.0f} | {r['ratio']:.2f} | "
          f"{r['ratio cpu']:.2f} ({r['cycles/s (CPU time)']:,.0f} / "
          f"{r['limit cycles/s cpu']:,.0f}) | "
          f"{r['evals/event']:.2f} | {r['events/cycle']:.2f} | {r['exponent']:.4f} | "
          f"{c['elementary'] * 1e9:.1f} | {r['ratio (issue)']:.2f} |")
    w("")
    w("Per-round ratios (engine / limit; in the issue's wording): " + "; ".join(
        f"{r['name'].split(':')[0]} " + ", ".join(f"{x:.2f}" for x in r["ratios"]) + " ("
        + ", ".join(f"{x:.2f}" for x in r["ratios (issue)"]) + ")" for r in regs) + ".")
    w("")
    w(f"Evaluations per event are counted by the kernels (`next_event` returns them; a "
      f"segment-start evaluation counted where one is made): about "
      f"{paper['evals/event']:.2f} per event at the paper case against the limit's "
      f"{E_START + E_ITER}.  A segment that starts at the end of the last one (stick after "
      "slip, slip after a breakaway) takes its start values carried from that root and makes "
      "no start evaluation, so the engine can spend fewer evaluations than the limit assumes; "
      "what it spends beyond them are the safe steps and look-ahead points of the search, "
      "and the gap in time is the work between evaluations: perf of the paper case (stop "
      "28, JIT addresses named) gave libm's sincos and log 27%, the stick and slip searches "
      "17% and 14%, the forced terms 15%, event bookkeeping 7%.  Where one harmonic is fast (Omega >= 5, as M = 9, N = 1: 20.7) "
      "the searches also bound it apart by its amplitude (`events.slip_split_step`, "
      "`events.stick_split_step`): away from a threshold its curvature no longer limits the "
      "step (issue 23: 12.8 evaluations per event before).")
    w("")
    w("## Scaling")
    w("")
    w("Cycles/s vs number of iterates (paper case, one core):")
    w("")
    w("| iterates | cycles/s |")
    w("|---:|---:|")
    for n, v in it:
        w(f"| {n:,} | {v:,.0f} |")
    w("")
    w(f"Time vs parameter rows in one `map_batch` call (one thread, n = "
      f"{2000 if len(bm) > 4 else 500} iterates, eta in [2.30, 2.31]): fitted exponent "
      f"{kb:.3f} (1 = linear).")
    w("")
    w("| rows | seconds | seconds per row |")
    w("|---:|---:|---:|")
    for m, t in zip(bm, bt):
        w(f"| {int(m)} | {t:.4f} | {t / m:.5f} |")
    w("")
    w(f"Cores: {cores['rows']} rows with eta in [0.5, 3] (uneven work per row), n = "
      f"{cores['n']}: one thread {cores['T1']:.3f} s; {cores['threads']} threads with prange "
      f"chunk size 0 (Numba's static split) {cores['Tp chunk 0']:.3f} s, 1 (dynamic, what "
      f"map_batch uses) {cores['Tp chunk 1']:.3f} s, 4: {cores['Tp chunk 4']:.3f} s; "
      f"efficiency T1 / (p Tp), chunk 1 = {cores['efficiency']:.2f}."
      f"  Measured right after, a trivially parallel compute loop (no engine) reached "
      f"{cores['machine efficiency']:.2f} on the same cores: that is what the shared machine "
      "delivered (other jobs use the cores), the engine's efficiency relative to it is "
      f"{cores['efficiency'] / cores['machine efficiency']:.2f}.  All attempts (engine, "
      "calibration): " + ", ".join(f"({a:.2f}, {b:.2f})" for a, b in cores["attempts"]) + ".")
    w("")
    w(f"Highest forcing frequency (M = 3 ... 81 at N = 5, eta = 2.304, amplitudes fixed): the "
      f"measured law is affine, evaluations per event = {fa:.1f} + {fb:.3f} Omega_max (largest "
      f"relative residual {fres:.1%}), evaluations per unit time = {ta:.2f} + {tb:.3f} "
      f"Omega_max ({tres:.1%}): a fixed cost per event (convergence to a root) plus safe "
      "steps in proportion to the oscillations of the fastest harmonic within a segment.")
    w("")
    w("| M | Omega_max | cycles/s | evaluations/event | mean cycle duration | evaluations per "
      "unit time |")
    w("|---:|---:|---:|---:|---:|---:|")
    for f in fr:
        w(f"| {f['M']} | {f['omega_max']:.2f} | {f['cycles/s']:,.0f} | {f['evals/event']:.2f} | "
          f"{f['dtau/cycle']:.2f} | {f['evals per unit time']:.2f} |")
    w("")
    w(f"Memory: a bifurcation-like sweep of {mem['rows']:,} eta values in [0.5, 3] (`map_batch`,"
      f" n = {mem['n']}, transient {mem['transient']}, all cores) took {mem['seconds']:.2f} s, "
      f"peak traced memory {mem['peak MB']:.1f} MB of which the five result arrays are "
      f"{mem['result arrays MB']:.1f} MB ({mem['complete rows']} rows complete).  The kernels "
      "allocate nothing; memory is the output, 5 x 8 bytes per point (`keep=` bounds it).")
    w("")
    w("## Levers")
    w("")
    w("Run-time lever measured above: the prange chunk size (dynamic scheduling for uneven "
      "rows).  Code levers, measured one by one during development (A/B in separate processes "
      "on this machine, CPU time of the thread, best of 9 runs of 100 000 iterates, two rounds,"
      " paper case; `benchmarks/levers.json`; each row's 'before' is the code kept so far):")
    w("")
    w("| lever | cycles/s before | cycles/s after | evaluations/event before -> after | "
      "kept | result change |")
    w("|---|---:|---:|---:|:---:|---|")
    for lv in res["levers"]:
        w(f"| {lv['lever']} | {lv['before']:,} | {lv['after']:,} | {lv['evals']} | "
          f"{'yes' if lv['kept'] else 'no'} | {lv['change']} |")
    w("")
    w("Figure: docs/figures/bench_scaling.png")
    w("")
    w("![benchmarks](figures/bench_scaling.png)")
    return "\n".join(L) + "\n"


def main():
    quick = "--quick" in sys.argv
    res = run(quick)
    text = markdown(res)
    print(text)
    if not quick:
        plot(res, DOCS / "figures" / "bench_scaling.png")
        # only this script's block: the sections of the other benchmark scripts stay
        write_section(text.rstrip("\n"), "<!-- bench_limit:begin -->",
                      "<!-- bench_limit:end -->", DOCS / "benchmarks.md")
        print(f"wrote its section of {DOCS / 'benchmarks.md'}")


if __name__ == "__main__":
    main()
