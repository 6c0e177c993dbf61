"""Benchmark of stickslip.basins (issue 13): a basin grid's rate against the engine's.

    python benchmarks/bench_basins.py                          # the issue's 1000 x 1000 x 500
    python benchmarks/bench_basins.py --size 200 --sample 20000    # a quicker look

At M=1, N=3, eta=2.46 (two period-1 attractors and permanent slip) over the (x0, v0) plane
at t0 = 0, in one process:
  1. the engine: map_batch on all threads over the grid's own starts (all of them, or a
     random sample of --sample), the same parameter row repeated, n + transient breakaways,
     keep=1 (the kernel alone), in breakaways per second;
  2. basins() on the whole grid (kernel, classification, matching, convergence times,
     fractality), in breakaways per second = points x (n + transient) / wall time;
  3. the engine again (the machine is shared: contention shows as a change between 1 and 3);
  4. interleaved: the engine and basins() on the same strips of the grid, in turn, round
     after round (--rounds, --strip), so that a change of load falls on both.
Reports basins / engine (the issue asks >= 0.9) and peak memory (flat in the number of
starts: batches of at most attractors.BATCH_BYTES of orbits).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time

import numba
import numpy as np

import stickslip as ss
from stickslip.analysis.attractors import engine_states
from stickslip.core import _runner as R
from stickslip.core.maps import map_batch


def engine_rate(osc, x0, v0, n, transient, sample, seed=1) -> tuple[float, float]:
    """Breakaways per second of map_batch over (a sample of) the grid's starts: per second
    of wall time and per second of CPU time (all threads)."""
    a, b = np.meshgrid(x0, v0, indexing="ij")
    pts = np.stack([a.ravel(), b.ravel(), np.zeros(a.size)], axis=1)
    if sample and sample < len(pts):
        pts = pts[np.random.default_rng(seed).choice(len(pts), sample, replace=False)]
    states = engine_states(osc, *pts.T)
    rows = np.repeat(osc._row[None], len(pts), axis=0)
    t, c = time.perf_counter(), time.process_time()
    map_batch(rows, n + transient, 0, states, keep=1, s_cap=R.s_cap(osc))
    work = len(pts) * (n + transient)
    return work / (time.perf_counter() - t), work / (time.process_time() - c)


def interleaved(osc, x0, v0, n, transient, rounds, strip):
    """The engine and basins() side by side on the same strips of the grid (strip rows of
    x0, all of v0), in alternating order, round after round: a load change on the shared
    machine then falls on both.  (ratio of the summed rates, the per-round ratios)."""
    per = []
    step = max(1, (len(x0) - strip) // max(rounds - 1, 1))
    for k in range(rounds):
        xs = x0[k * step:k * step + strip]
        a, b = np.meshgrid(xs, v0, indexing="ij")
        pts = np.stack([a.ravel(), b.ravel(), np.zeros(a.size)], axis=1)
        rows = np.repeat(osc._row[None], len(pts), axis=0)

        def engine():
            map_batch(rows, n + transient, 0, engine_states(osc, *pts.T), keep=1,
                      s_cap=R.s_cap(osc))

        def basin():
            ss.basins(osc, x0=xs, v0=v0, t0=0.0, n=n, transient=transient)

        took = {}
        for name, f in (("engine", engine), ("basins", basin))[::1 if k % 2 == 0 else -1]:
            t = time.perf_counter()
            f()
            took[name] = time.perf_counter() - t
        per.append(took)
        print(f"  round {k}: engine {took['engine']:.2f} s, basins {took['basins']:.2f} s, "
              f"ratio {took['engine'] / took['basins']:.3f}", flush=True)
    total = sum(t["engine"] for t in per) / sum(t["basins"] for t in per)
    return total, [t["engine"] / t["basins"] for t in per]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--size", type=int, default=1000, help="grid points per axis (1000)")
    p.add_argument("--n", type=int, default=200)
    p.add_argument("--transient", type=int, default=300)
    p.add_argument("--sample", type=int, default=0,
                   help="starts for the engine rate (0: all the grid's starts)")
    p.add_argument("--rounds", type=int, default=6,
                   help="rounds of the interleaved comparison (0: none)")
    p.add_argument("--strip", type=int, default=20,
                   help="grid rows (x0 values) per strip of the interleaved comparison")
    p.add_argument("--out", default="/tmp/bench_basins.json")
    args = p.parse_args(argv)

    osc = ss.Oscillator(eta=2.46, M=1, N=3)
    x0 = np.linspace(-8, 8, args.size)
    v0 = np.linspace(-7, 9, args.size)
    per = args.n + args.transient
    cycles = args.size ** 2 * per
    rec = {"size": args.size, "n": args.n, "transient": args.transient, "cycles": cycles,
           "threads": numba.config.NUMBA_NUM_THREADS, "loadavg_before": os.getloadavg()}
    print(f"{args.size} x {args.size} starts x {per} breakaways = {cycles:.3g}, "
          f"{rec['threads']} threads, load {rec['loadavg_before']}", flush=True)
    ss.basins(osc, x0=x0[:8], v0=v0[:8], t0=0.0, n=20, transient=5)     # compile / load
    before, cpu_before = engine_rate(osc, x0, v0, args.n, args.transient, args.sample)
    print(f"engine (map_batch, keep=1): {before:.4g} breakaways/s ({cpu_before:.4g} per "
          "CPU-second)", flush=True)
    t, c = time.perf_counter(), time.process_time()
    ds = ss.basins(osc, x0=x0, v0=v0, t0=0.0, n=args.n, transient=args.transient,
                   progress=sys.stderr.isatty())
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    rate = cycles / wall
    after, cpu_after = engine_rate(osc, x0, v0, args.n, args.transient, args.sample)
    engine = max(before, after)
    rec.update(engine_rate_before=before, engine_rate_after=after, basins_wall_s=wall,
               basins_rate=rate, ratio_to_best_engine=rate / engine,
               ratio_to_mean_engine=rate / (0.5 * (before + after)),
               basins_cpu_s=cpu, cpu_ratio=(cycles / cpu) / max(cpu_before, cpu_after),
               peak_rss_mib=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
               n_attractors=int(ds.attrs["n_attractors"]), unresolved=ds.attrs["unresolved"],
               basin_entropy=ds.attrs.get("basin_entropy"),
               boundary_basin_entropy=ds.attrs.get("boundary_basin_entropy"),
               uncertainty_exponent=ds.attrs.get("uncertainty_exponent"),
               loadavg_after=os.getloadavg())
    print(f"basins: {wall:.1f} s, {rate:.4g} breakaways/s = {100 * rec['ratio_to_best_engine']:.1f}"
          f" % of the engine's best ({100 * rec['ratio_to_mean_engine']:.1f} % of its mean); "
          f"per CPU-second {100 * rec['cpu_ratio']:.1f} % of the engine's; engine after "
          f"{after:.4g}; peak RSS {rec['peak_rss_mib']:.0f} MiB", flush=True)
    print(f"{rec['n_attractors']} attractors, unresolved {rec['unresolved']:.3g}, S_b = "
          f"{rec['basin_entropy']}, S_bb = {rec['boundary_basin_entropy']}, alpha = "
          f"{rec['uncertainty_exponent']}; load after {rec['loadavg_after']}")
    if args.rounds:
        print(f"interleaved: {args.rounds} strips of {args.strip} x {args.size} starts, the "
              "engine and basins() in turn", flush=True)
        total, ratios = interleaved(osc, x0, v0, args.n, args.transient, args.rounds,
                                    args.strip)
        rec.update(interleaved_ratio=total, interleaved_ratios=ratios, strip=args.strip,
                   loadavg_end=os.getloadavg())
        print(f"interleaved: basins / engine = {100 * total:.1f} % (rounds "
              f"{', '.join(f'{100 * r:.1f}' for r in ratios)} %)")
    with open(args.out, "w") as f:
        json.dump(rec, f, indent=1)
    print(f"record: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
