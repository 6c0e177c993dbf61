"""Time `stickslip reproduce` (full and --quick) on this machine.

    python benchmarks/bench_reproduce.py [--quick-only]

Targets (issue 3): full set < 2 min and --quick < 30 s on 2 cores.  The first run in a
fresh environment also compiles the kernels (cached on disk afterwards): it is run once
untimed first.
"""

import sys
import tempfile
import time

import numba

from stickslip.face.reproduce import reproduce


def timed(quick):
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        rep = reproduce(out, quick=quick)
        return time.perf_counter() - t0, rep.seconds


def main():
    print(f"numba threads: {numba.config.NUMBA_NUM_THREADS}")
    with tempfile.TemporaryDirectory() as out:
        reproduce(out, quick=True, only=("3f", "4"))          # warm the compile cache
    for quick in (True,) if "--quick-only" in sys.argv else (True, False):
        total, parts = timed(quick)
        slow = sorted(((v, k) for k, v in parts.items() if k != "total"), reverse=True)[:5]
        print(f"{'quick' if quick else 'full '}: {total:6.1f} s   slowest: "
              + ", ".join(f"{k} {v:.1f} s" for v, k in slow))


if __name__ == "__main__":
    main()
