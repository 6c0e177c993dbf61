"""One BLAS thread in the n-DOF calls (core/blas.py): the probe with the decorator off and
on (and, for reference, off with OPENBLAS_NUM_THREADS=1), alternated, each run a fresh interpreter with OpenBLAS's default thread count, the load
printed before each; the probe's result hash (the branch's values, the run's event times and
states) must agree.  Then the decorator's own cost per call.

The probe: a System stroboscopic orbit continued along contacts[0].belt
(tests/test_ndof_continuation.py), and a 300-time-unit simulate of the two-mass system
of tests/test_ndof.py.

    python benchmarks/bench_blas.py [rounds]
"""

import os
import subprocess
import sys
import time
from pathlib import Path

TESTS = Path(__file__).resolve().parent.parent / "tests"

PROBE = f"""
import sys, time, hashlib, os
import numpy as np
sys.path.insert(0, {str(TESTS)!r})
if os.environ.get("BENCH_BLAS_OFF"):
    import stickslip.core.blas as blas
    blas._limit = lambda: []                 # the decorator switched off
from test_ndof_continuation import HYST
from test_ndof import TWO
from stickslip import find_orbit, continuation, simulate, System
from stickslip.analysis.system_map import stroboscopic_map
t = time.perf_counter()
near = stroboscopic_map(HYST.system, [0.0], [0.5], periods=40)
orb = find_orbit(HYST.system, q0=near.q, v0=near.v)
br = continuation(orb, "contacts[0].belt", (0.94, 1.04), ds_max=0.1, max_points=150)
t1 = time.perf_counter()
tr = simulate(System(**TWO), 300.0, q0=[0.1, -0.2], v0=[0.3, 0.5])
t2 = time.perf_counter()
h = hashlib.sha256()
for k in sorted(br.data_vars):
    h.update(np.ascontiguousarray(br[k].values).tobytes())
h.update(np.ascontiguousarray(tr.events.time).tobytes())
h.update(np.ascontiguousarray(tr.q).tobytes())
print(f"{{t1 - t:.2f}} {{t2 - t1:.3f}} {{h.hexdigest()[:16]}} {{len(tr.events.time)}}")
"""


def probe(how: str) -> list:
    """The probe's numbers in a fresh interpreter: decorator "off", "on", or off with
    OPENBLAS_NUM_THREADS=1 for the whole process ("env 1", the reference)."""
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    if how != "on":
        env["BENCH_BLAS_OFF"] = "1"
    if how == "env 1":
        env["OPENBLAS_NUM_THREADS"] = "1"
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
                         text=True, check=True).stdout.split()
    return out


def overhead(calls: int = 20000) -> dict:
    """Microseconds per decorated call of an empty function, over an undecorated one: the
    outermost call with BLAS at its default threads, with BLAS at one already, nested."""
    from threadpoolctl import threadpool_limits

    from stickslip.core.blas import one_blas_thread

    def f():
        return None
    g = one_blas_thread(f)

    @one_blas_thread
    def outer():
        for _ in range(calls):
            g()
    g()                                      # finds the libraries

    def best(fn):
        times = []
        for _ in range(5):
            t = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t)
        return min(times) / calls * 1e6
    base = best(lambda: [f() for _ in range(calls)])
    res = {"outermost": best(lambda: [g() for _ in range(calls)]) - base,
           "nested": best(outer) - base}
    with threadpool_limits(1, user_api="blas"):
        res["already one"] = best(lambda: [g() for _ in range(calls)]) - base
    return res


def main(rounds: int = 3) -> None:
    hashes = set()
    for i in range(rounds):
        for how in ("off", "on", "env 1"):
            load = os.getloadavg()[0]
            cont, sim, digest, events = probe(how)
            hashes.add(digest)
            print(f"round {i}  decorator {how:5}  load {load:4.1f}  "
                  f"continuation {cont} s  simulate {sim} s  ({events} events)  {digest}",
                  flush=True)
    print("hashes agree:", len(hashes) == 1)
    os.environ.pop("OPENBLAS_NUM_THREADS", None)
    print("per call, us:", {k: round(v, 2) for k, v in overhead().items()},
          f"(load {os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
