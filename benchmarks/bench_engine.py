"""Issue 2 speed benchmark: engine vs two peers at the paper's chaotic case, on one core.

    python benchmarks/bench_engine.py          # prints the table (about 20 s)

Measures, in one run (M=3, N=5, eta=2.304, other parameters eq. 22):
  * stick-slip cycles per second (one cycle = one breakaway-to-breakaway iterate of the map H)
    of the engine (``stick_slip_map``: the single-oscillator kernel, one core) and of the peers
    (a) solve_ivp event-based and (b) pure-Python closed form + brentq (benchmarks/peers.py);
  * each one's event-time error over the first events from the default start, against the
    mpmath reference of the test suite (tests/reference.py, 40 digits; independent of the
    engine);
  * a warm import + first call (numba cache present) in a fresh subprocess.
Speeds are best-of-repeats (the machine is shared: the best run is the least disturbed one).
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # idle BLAS threads only add noise

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parent / "tests")]

import stickslip as ss                     # noqa: E402
from peers import ClosedFormPeer, IvpPeer  # noqa: E402

PAPER = dict(eta=2.304, M=3, N=5)
N_REF_EVENTS = 20          # events compared with the mpmath reference


def machine() -> dict:
    """What the numbers were measured on."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba
    import scipy
    return {"cpu": cpu, "logical cores": os.cpu_count(), "os": platform.platform(),
            "python": platform.python_version(), "numpy": np.__version__,
            "numba": numba.__version__, "scipy": scipy.__version__,
            "load average at start": " ".join(f"{x:.2f}" for x in os.getloadavg())}


def best_times(fn, repeats: int) -> tuple[float, float]:
    """Smallest (wall, CPU of this thread) time of fn() over repeats, after a warm-up call.

    On a shared machine the CPU time is the steadier of the two (it does not count time the
    thread waited for a core); single-thread speeds are reported with both.
    """
    fn()
    wall = cpu = np.inf
    for _ in range(repeats):
        t, c = time.perf_counter(), time.thread_time()
        fn()
        wall = min(wall, time.perf_counter() - t)
        cpu = min(cpu, time.thread_time() - c)
    return wall, cpu


def best_time(fn, repeats: int) -> float:
    """Smallest wall time of fn() over repeats."""
    return best_times(fn, repeats)[0]


def engine_rate(osc, n: int = 200_000, repeats: int = 5) -> float:
    """Cycles/s (wall clock) of the single-oscillator map kernel (one core)."""
    return n / best_time(lambda: ss.stick_slip_map(osc, n, transient=0), repeats)


def peer_rate(peer, n: int, repeats: int = 2) -> float:
    return n / best_time(lambda: peer.breakaways(n), repeats)


def reference_events(osc, n_events: int = N_REF_EVENTS):
    """(times, kinds) of the first events from the default start, mpmath 40 digits."""
    from reference import Reference
    ref = Reference(osc)
    t, x, v, mode = 0.0, 0.0, osc.xv, 0
    times, kinds = [], []
    for _ in range(n_events):
        ev = ref.next_event(t, x, v, mode)
        times.append(ev.t)
        kinds.append(ev.kind)
        t, x, v, mode = ev.t, ev.x, ev.v, ev.mode
    return times, kinds


def event_errors(osc, ref_times, ref_kinds) -> dict:
    """Max |t - t_ref| over the reference events for the engine and both peers (same start).

    A method whose event sequence differs from the reference's (a missed or extra event)
    is reported with error inf.
    """
    n = len(ref_times)
    t_end = float(ref_times[-1]) + 1e-3
    ev = ss.simulate(osc, t_end).events
    runs = {"engine": (ev.time, list(ev.kind))}
    for name, peer in (("peer a: solve_ivp", IvpPeer(osc)), ("peer b: closed form + brentq",
                                                             ClosedFormPeer(osc))):
        e = peer.events(n)
        runs[name] = (np.array([x[0] for x in e]), [x[2] for x in e])
    out = {}
    for name, (times, kinds) in runs.items():
        if len(times) < n or list(kinds[:n]) != list(ref_kinds):
            out[name] = np.inf
            continue
        out[name] = max(abs(float(times[i] - ref_times[i])) for i in range(n))
    return out


def warm_start_seconds() -> tuple[float, float]:
    """(first, second) wall time of a fresh process: import stickslip + one lyapunov call.

    The first run may compile (if the numba cache is cold); the second finds the cache.
    """
    code = ("import time; t = time.perf_counter(); import stickslip as ss; "
            "ss.lyapunov(ss.Oscillator(eta=2.304, M=3, N=5), n=1000, transient=100); "
            "print(time.perf_counter() - t)")
    runs = []
    for _ in range(2):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True, env=dict(os.environ))
        runs.append(float(out.stdout.strip().splitlines()[-1]))
    return runs[0], runs[1]


def run(quick: bool = False) -> dict:
    """All issue-2 numbers as a dict (bench_limit.py reuses it)."""
    osc = ss.Oscillator(**PAPER)
    res = {"machine": machine()}
    res["warm start s"] = warm_start_seconds()
    res["engine cycles/s"] = engine_rate(osc, n=50_000 if quick else 200_000)
    res["peer a cycles/s"] = peer_rate(IvpPeer(osc), 20 if quick else 100)
    res["peer b cycles/s"] = peer_rate(ClosedFormPeer(osc), 200 if quick else 1000)
    ref_t, ref_k = reference_events(osc, 8 if quick else N_REF_EVENTS)
    res["reference events"] = len(ref_t)
    res["event error"] = event_errors(osc, ref_t, ref_k)
    res["engine cycles/s after"] = engine_rate(osc, n=50_000 if quick else 200_000)
    return res


def table(res: dict) -> str:
    eng = res["engine cycles/s"]
    err = res["event error"]
    rows = [("engine (stickslip, one core)", eng, err["engine"]),
            ("peer a: solve_ivp DOP853 rtol 1e-10, events", res["peer a cycles/s"],
             err["peer a: solve_ivp"]),
            ("peer b: pure-Python closed form + brentq", res["peer b cycles/s"],
             err["peer b: closed form + brentq"])]
    lines = ["| implementation | cycles/s | engine / this | max event-time error |",
             "|---|---:|---:|---:|"]
    for name, rate, e in rows:
        lines.append(f"| {name} | {rate:,.0f} | {eng / rate:,.0f}x | {e:.1e} |")
    return "\n".join(lines)


def main():
    res = run(quick="--quick" in sys.argv)
    print(table(res))
    print(f"\nevent-time errors over the first {res['reference events']} events from the "
          "default start, against mpmath (40 digits)")
    a, b = res["warm start s"]
    print(f"fresh process, import + first lyapunov call: {a:.2f} s, again {b:.2f} s")
    print(f"engine cycles/s at start {res['engine cycles/s']:,.0f}, at end "
          f"{res['engine cycles/s after']:,.0f} (difference = machine noise)")
    for k, v in res["machine"].items():
        print(f"{k}: {v}")


if __name__ == "__main__":
    main()
