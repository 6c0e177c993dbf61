"""Benchmark of stickslip.sweep (issue 5): an (eta, u0) map for M=3, N=5.

    python benchmarks/bench_sweep.py                     # the full 500 x 300 map (heavy)
    python benchmarks/bench_sweep.py --eta 0.5:3:50 --u0 0.05:1.5:30    # a quick look

Measures, in one process:
  1. the engine's per-core rate: map_batch on one thread over a random sample of the grid's
     points (same n, transient), in breakaways (map cycles) per second;
  2. the sweep on all local cores (client=None);
  3. the sweep through a distributed.LocalCluster of 2 single-threaded worker processes,
     checked bit-identical to 2;
and reports wall times and cycles/s against (per-core rate x cores).  "Cycles" are the
nominal n + transient breakaways per point (points whose map stops early, e.g. permanent
slip, cost less: the sample has the same mix).  Writes the README picture and a JSON record.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np

import stickslip as ss
from stickslip import sweeps
from stickslip.sweeps import plan as sweep_plan
from stickslip.analysis.classify import MOTIONS
from stickslip.core.maps import map_batch, pack_rows, start_states
from stickslip.plots.maps import save_map
from stickslip.face.cli.sweeps import parse_axis

ROOT = Path(__file__).resolve().parents[1]


def engine_rate(plan, sample: int, seed: int = 1) -> dict:
    """Breakaways per second of map_batch on a random sample of grid points, 1 and all
    threads (keep=1: the engine alone)."""
    import numba
    rng = np.random.default_rng(seed)
    idx = [tuple(rng.integers(0, s) for s in plan.shape) for _ in range(sample)]
    oscs = [plan._at([v[i] for v, i in zip(plan.values, ix)]) for ix in idx]
    rows = pack_rows(oscs)
    out = {}
    for threads in (1, numba.config.NUMBA_NUM_THREADS):
        numba.set_num_threads(threads)
        states = start_states(oscs, plan.x0, plan.v0, plan.t0)
        t = time.perf_counter()
        map_batch(rows, plan.n, plan.transient, states, keep=1, s_cap=plan.s_cap)
        dt = time.perf_counter() - t
        out[threads] = sample * (plan.n + plan.transient) / dt
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return out


def timed_sweep(osc, grid, args, store, client=None):
    shutil.rmtree(store, ignore_errors=True)
    t = time.perf_counter()
    ds = ss.sweep(osc, grid, n=args.n, transient=args.transient, store=str(store),
                  chunks=args.chunks, client=client, progress=not args.no_progress)
    return ds, time.perf_counter() - t


def same_bits(a, b) -> bool:
    return all(np.array_equal(np.asarray(a[v].values).view(np.uint8),
                              np.asarray(b[v].values).view(np.uint8))
               for v in ("lyapunov", "lyapunov_error", "period", "last_x")) and \
        bool((a.motion.values == b.motion.values).all())


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--eta", default="0.5:3:500")
    p.add_argument("--u0", default="0.05:1.5:300")
    p.add_argument("--M", type=int, default=3)
    p.add_argument("--N", type=int, default=5)
    p.add_argument("--n", type=int, default=2000)
    p.add_argument("--transient", type=int, default=500)
    p.add_argument("--chunks", type=int, default=64)
    p.add_argument("--sample", type=int, default=1024, help="points for the engine rate")
    p.add_argument("--workdir", default="/tmp/bench_sweep")
    p.add_argument("--picture", default=str(ROOT / "docs/figures/map_M3_N5.png"))
    p.add_argument("--skip-dask", action="store_true")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)

    osc = ss.Oscillator(M=args.M, N=args.N)
    grid = dict([parse_axis(f"eta={args.eta}"), parse_axis(f"u0={args.u0}")])
    work = Path(args.workdir)
    work.mkdir(parents=True, exist_ok=True)
    cores = len(os.sched_getaffinity(0))
    points = int(np.prod([len(v) for v in grid.values()]))
    cycles = points * (args.n + args.transient)
    rec = {"grid": {k: [float(v[0]), float(v[-1]), len(v)] for k, v in grid.items()},
           "M": args.M, "N": args.N, "n": args.n, "transient": args.transient,
           "chunks": args.chunks, "cores": cores, "points": points, "cycles": cycles,
           "loadavg_before": os.getloadavg()}
    print(f"{points} points x {args.n + args.transient} breakaways = {cycles:.3g} cycles, "
          f"{cores} cores, load average {rec['loadavg_before']}", flush=True)

    ss.sweep(osc, {"eta": [2.304]}, n=10, transient=1, store=str(work / "warm.zarr"),
             progress=False)                        # compile / load the kernel cache
    shutil.rmtree(work / "warm.zarr")
    plan = sweep_plan._make_plan(osc, grid, args.n, args.transient, str(work / "x"), args.chunks,
                             0.0, None, 0.0, sweeps.MAX_PERIOD, None)
    rates = engine_rate(plan, args.sample)
    rec["engine_rate_1_core"] = rates[1]
    rec["engine_rate_all_threads"] = rates[max(rates)]
    ideal = rates[1] * cores
    print(f"engine: {rates[1]:.4g} cycles/s on 1 core ({args.sample} sampled points); "
          f"ideal on {cores} cores {ideal:.4g}; map_batch on all threads "
          f"{rec['engine_rate_all_threads']:.4g}", flush=True)

    local, t_local = timed_sweep(osc, grid, args, work / "map_local.zarr")
    rec.update(local_wall_s=t_local, local_rate=cycles / t_local,
               local_efficiency=cycles / t_local / ideal)
    print(f"local sweep: {t_local:.1f} s, {cycles / t_local:.4g} cycles/s = "
          f"{100 * rec['local_efficiency']:.1f} % of ideal", flush=True)
    if args.picture:
        Path(args.picture).parent.mkdir(parents=True, exist_ok=True)
        save_map(local, args.picture, ("lyapunov", "period"))
        rec["picture"] = args.picture
        print(f"picture: {args.picture}", flush=True)
        counts = {m: int((local.motion.values == m).sum()) for m in MOTIONS}
        rec["motion_counts"] = counts
        print("motion:", counts, flush=True)

    if not args.skip_dask:
        from distributed import Client, LocalCluster
        t = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            client.run(lambda: ss.sweep)               # workers import stickslip
            rec["cluster_start_s"] = time.perf_counter() - t
            dask_ds, t_dask = timed_sweep(osc, grid, args, work / "map_dask.zarr", client)
            rec.update(dask_wall_s=t_dask, dask_rate=cycles / t_dask,
                       dask_efficiency=cycles / t_dask / ideal,
                       dask_bit_identical=same_bits(local, dask_ds))
        print(f"LocalCluster (2 workers x 1 thread): {t_dask:.1f} s (+{rec['cluster_start_s']:.1f}"
              f" s start), {cycles / t_dask:.4g} cycles/s = {100 * rec['dask_efficiency']:.1f} %"
              f" of ideal; bit-identical to local: {rec['dask_bit_identical']}", flush=True)
    after = engine_rate(plan, args.sample)[1]          # contention may have changed
    rec["engine_rate_1_core_after"] = after
    print(f"engine again after the sweeps: {after:.4g} cycles/s on 1 core "
          f"(ideal on {cores} cores {after * cores:.4g})", flush=True)
    rec["loadavg_after"] = os.getloadavg()
    (work / "bench_sweep.json").write_text(json.dumps(rec, indent=1))
    print(f"load average after {rec['loadavg_after']}; record: {work / 'bench_sweep.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
