"""Issue 15: breakaways/s of map_batch(backend="cuda") against the CPU backend, same run.

    python benchmarks/bench_gpu.py                   # 10^6 points x 2000 iterates per case
    python benchmarks/bench_gpu.py --points 20000 --iterates 200     # a quick look
    python benchmarks/bench_gpu.py --write docs/gpu_run.md           # also save the table
    python benchmarks/bench_gpu.py --ndof-only --ndof-points 20000   # the n-DOF table only

Cases (M, N, eta, lam as named, other parameters eq. 22): the paper case (M=3, N=5,
eta=2.304); lambda = 0.1; M=9, N=1; and a 1000 x 1000 (eta, u0) sweep of M=3, N=5 (the
map of a sweep, without its per-point classification).  Each case runs `points` rows on the
GPU and `cpu-points` rows on all CPU cores, `iterates` breakaways each after none discarded
(keep=1: the engine alone), starts spread over one forcing period so that no two threads
follow the same orbit.  A rate is the breakaways actually found (points whose map stops
early, e.g. permanent slip, count what they found) over the wall time of the map_batch call
(host-device copies included), after a warm-up call that compiles.

Divergence levers, each measured on its own on the sweep's rows, against the plain kernel
in grid order: rows sorted by expected motion (``_kernels.cuda.motion_order``); persistent
threads taking rows from a queue (``_kernels.cuda.batch_queue``); both together.

n-DOF (issue 22): events/s of the n-DOF batch ``final_states(backend="cuda")`` against the
CPU backend, same run: a 2-DOF two-contact system (the issue's, forcing 0.6) and a 3-block
spring-block chain, ``--ndof-points`` starts on the GPU and ``--ndof-cpu-points`` on the CPU,
each run to ``--ndof-t-end`` (the events passed over the wall time of the call, modes built
before it; after a warm-up call that compiles), and the largest difference of the final
states between the backends over the starts both ran.

Not computed: the fraction of FP64 peak (it needs a profiler's instruction counts; the
script prints the ncu metrics to read).  With no GPU the script says so and measures nothing.  Under numba's CUDA simulator
(NUMBA_ENABLE_CUDASIM=1 NUMBA_DISABLE_JIT=1, tiny sizes) it runs, to check the script
itself, and labels its figures so.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from numba import njit

import stickslip as ss
from stickslip._kernels.layout import AMP, HEAD, NH, PER_HI, STRIDE, XV, derive
from stickslip.core import _runner as R
from stickslip.core.backend import cuda_unavailable
from stickslip.core.maps import map_batch, pack_rows
from stickslip.core.simulate_system import final_states
from stickslip.friction import Coulomb
from stickslip.models import spring_block_chain

PAPER = dict(eta=2.304, M=3, N=5)
CASES = {"paper: M=3, N=5, eta=2.304": PAPER,
         "lambda=0.1 (else paper)": dict(PAPER, lam=0.1),
         "M=9, N=1, eta=2.304": dict(eta=2.304, M=9, N=1)}
SWEEP = dict(eta=(0.5, 3.0), u0=(0.1, 1.5))     # ranges of the (eta, u0) map, M=3, N=5


@njit(cache=True)
def _derive_all(rows):
    for i in range(rows.shape[0]):
        derive(rows[i])


def sweep_rows(points: int) -> np.ndarray:
    """Rows of a side x side (eta, u0) grid, side = sqrt(points): the rows of each eta
    with their amplitudes set to u0 and derived again (as Oscillator does, checked on a few)."""
    side = max(1, int(round(points ** 0.5)))
    etas = np.linspace(*SWEEP["eta"], side)
    u0s = np.linspace(*SWEEP["u0"], side)
    base = pack_rows([ss.Oscillator(eta=e, M=3, N=5) for e in etas])
    rows = np.repeat(base, side, axis=0)
    for k in range(int(base[0, NH])):
        rows[:, HEAD + STRIDE * k + AMP] = np.tile(u0s, side)
    _derive_all(rows)
    for i in (0, len(rows) // 3, len(rows) - 1):
        e, u = etas[i // side], u0s[i % side]
        assert np.array_equal(rows[i], ss.Oscillator(eta=e, u0=u, M=3, N=5).row), (e, u)
    return rows


def spread_starts(rows: np.ndarray, seed: int = 1) -> np.ndarray:
    """Start states stuck on the belt at x = 0, at times spread over one period of each row."""
    r = np.random.default_rng(seed).uniform(0.0, 1.0, len(rows)) * rows[:, PER_HI]   # < T
    zero = np.zeros(len(rows))
    return np.stack([zero, r, zero, rows[:, XV], zero], axis=1)


def rate(rows, iterates: int, backend: str, order=None, queue=False) -> tuple[float, float]:
    """(breakaways/s, seconds) of one map_batch call, or of the GPU kernel with a lever."""
    states = spread_starts(rows)
    t = time.perf_counter()
    if order is None:
        orb = map_batch(rows, iterates, 0, states, keep=1, backend=backend)
        count = orb.count
    else:                       # a lever: the kernel's row order, set directly
        from stickslip._kernels import cuda
        out = [np.full((len(rows), 1), np.nan) for _ in range(5)]
        count = np.zeros(len(rows), np.int64)
        cuda.run_map_batch(rows, iterates, 0, states, *out, count, np.zeros_like(count),
                           np.zeros(len(rows)), R.MAX_STEPS, 1e4,
                           R.event_budget(iterates, 0), order=order, queue=queue)
    dt = time.perf_counter() - t
    return count.sum() / dt, dt


def ndof_cases() -> dict:
    """The n-DOF benchmark's systems (as tests/test_ndof_gpu.py's)."""
    two = ss.System(mass=[1.0, 1.2], stiffness=[[1.5, -0.5], [-0.5, 0.8]],
                    damping=[[0.05, 0.0], [0.0, 0.05]],
                    contacts=[ss.Contact(dof=0, belt=1.0, friction=Coulomb(static=1.2, kinetic=0.8)),
                              ss.Contact(dof=1, belt=1.0, friction=Coulomb(static=1.6, kinetic=0.7))],
                    forcing=[ss.Harmonic(dof=0, amplitude=0.6, frequency=1.3)])
    return {"2-DOF, 2 contacts, forced": two,
            "3-block chain (leaf 0.5, driver 0.3)": spring_block_chain(3, leaf=0.5,
                                                                       driver_speed=0.3)}


def ndof_rate(system, points: int, t_end: float, backend: str):
    """(events/s, seconds, result) of one final_states call over ``points`` random starts."""
    # one generator each: the first m starts are the same for any points >= m
    q0 = np.random.default_rng(5).uniform(-1.0, 1.0, (points, system.n))
    v0 = np.random.default_rng(6).uniform(-1.0, 1.5, (points, system.n))
    t = time.perf_counter()
    fs = final_states(system, t_end, q0, v0, backend=backend)
    dt = time.perf_counter() - t
    return fs.events.sum() / dt, dt, fs


def ndof_lines(points: int, cpu_points: int, t_end: float) -> list:
    """The n-DOF table (see the module text), printed as it goes."""
    lines = ["", f"n-DOF final_states to t = {t_end:g} from random starts (events/s):", "",
             "| system | GPU starts | GPU events/s | GPU s | CPU starts | CPU events/s "
             "| GPU/CPU | max abs diff of final q, v |", "|---|---|---|---|---|---|---|---|"]
    print(*lines, sep="\n")
    for name, system in ndof_cases().items():
        for b in ("cuda", "cpu"):
            ndof_rate(system, 64, 1.0, b)                 # compiles, builds the modes
        g, gs, gfs = ndof_rate(system, points, t_end, "cuda")
        c, _, cfs = ndof_rate(system, cpu_points, t_end, "cpu")
        m = min(points, cpu_points)       # the same seed: the first m starts are shared
        diff = max(np.abs(gfs.q[:m] - cfs.q[:m]).max(), np.abs(gfs.v[:m] - cfs.v[:m]).max())
        same = np.array_equal(gfs.events[:m], cfs.events[:m])
        lines.append(f"| {name} | {points} | {g:.3g} | {gs:.2f} | {cpu_points} | {c:.3g} | "
                     f"{g / c:.1f} | {diff:.1e}{'' if same else ' (event counts differ)'} |")
        print(lines[-1], flush=True)
    return lines


def device_name() -> str:
    from numba import cuda
    from numba.core import config
    if config.ENABLE_CUDASIM:
        return "CUDA SIMULATOR, NOT A GPU (a check of this script: no figure is a GPU's)"
    dev = cuda.get_current_device()
    name = dev.name.decode() if isinstance(dev.name, bytes) else dev.name
    return f"{name} (compute capability {dev.compute_capability[0]}.{dev.compute_capability[1]})"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--points", type=int, default=1_000_000, help="GPU rows per case")
    ap.add_argument("--cpu-points", type=int, default=2_000, help="CPU rows per case")
    ap.add_argument("--iterates", type=int, default=2000, help="breakaways per row")
    ap.add_argument("--ndof-points", type=int, default=100_000, help="n-DOF GPU starts")
    ap.add_argument("--ndof-cpu-points", type=int, default=2_000, help="n-DOF CPU starts")
    ap.add_argument("--ndof-t-end", type=float, default=200.0, help="n-DOF run length")
    ap.add_argument("--ndof-only", action="store_true", help="only the n-DOF table")
    ap.add_argument("--write", help="also write the markdown table to this file")
    args = ap.parse_args(argv)
    why = cuda_unavailable()
    if why is not None:
        print(f"No GPU here: {why}.\nNothing was measured: GPU figures need a machine with a "
              "CUDA GPU and numba-cuda (pip install -e '.[gpu]').")
        return 0
    import numba
    card = device_name()
    print(f"device: {card}; CPU: {numba.config.NUMBA_NUM_THREADS} threads")
    if args.ndof_only:
        lines = [f"GPU: {card}; CPU: {numba.config.NUMBA_NUM_THREADS} threads, same run"]
        lines += ndof_lines(args.ndof_points, args.ndof_cpu_points, args.ndof_t_end)
        return _write(args.write, lines)
    rate(pack_rows([ss.Oscillator(**PAPER)] * 64), 10, "cuda")      # compiles the kernel
    lines = [f"GPU: {card}; CPU: {numba.config.NUMBA_NUM_THREADS} threads, same run; "
             f"{args.iterates} iterates per row, keep=1", "",
             "| case | GPU rows | GPU breakaways/s | GPU s | CPU rows | CPU breakaways/s "
             "| GPU/CPU |", "|---|---|---|---|---|---|---|"]
    todo = {name: pack_rows([ss.Oscillator(**p)]) for name, p in CASES.items()}
    todo[f"(eta, u0) sweep {SWEEP}, M=3, N=5"] = None
    for name, one in todo.items():
        if one is None:
            rows = sweep_rows(args.points)
            cpu_rows = rows[np.random.default_rng(2).choice(len(rows), args.cpu_points)]
        else:
            rows, cpu_rows = np.repeat(one, args.points, 0), np.repeat(one, args.cpu_points, 0)
        g, gs = rate(rows, args.iterates, "cuda")
        c, _ = rate(cpu_rows, args.iterates, "cpu")
        lines.append(f"| {name} | {len(rows)} | {g:.3g} | {gs:.2f} | {len(cpu_rows)} | "
                     f"{c:.3g} | {g / c:.1f} |")
        print(lines[-1], flush=True)
    from stickslip._kernels.cuda import motion_order
    plain, sort = np.arange(len(rows)), motion_order(rows)
    grid = rate(rows, args.iterates, "cuda", order=plain)[0]
    lines += ["", f"levers on the sweep's {len(rows)} rows (plain kernel, grid order: "
              f"{grid:.3g} breakaways/s):"]
    for name, order, queue in (("sorted by expected motion", sort, False),
                               ("persistent threads, queue", plain, True),
                               ("both", sort, True)):
        r = rate(rows, args.iterates, "cuda", order=order, queue=queue)[0]
        lines.append(f"- {name}: {r:.3g} breakaways/s ({r / grid:.2f}x)")
    lines += ["", "fraction of FP64 peak: not computed here (it needs the FP64 instructions "
              "executed, e.g. ncu --metrics smsp__sass_thread_inst_executed_op_dfma_pred_on."
              "sum,smsp__sass_thread_inst_executed_op_dadd_pred_on.sum,"
              "smsp__sass_thread_inst_executed_op_dmul_pred_on.sum)"]
    print(*lines[-6:], sep="\n")
    lines += ndof_lines(args.ndof_points, args.ndof_cpu_points, args.ndof_t_end)
    return _write(args.write, lines)


def _write(path, lines) -> int:
    """The markdown table to ``path`` (None: not written)."""
    if path:
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
