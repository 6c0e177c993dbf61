"""Issue 22 speed benchmark: the n-DOF engine, side by side in one run, on one core.

    python benchmarks/bench_ndof.py          # prints the four tables (about 2 min)

1. a one-mass System through the general path vs the seed's 1-DOF engine (simulate(osc)) at
   three oscillators (lam = 0.1, the paper's case, M = 1, N = 3), alternated rounds,
   time per event (each model built once, before the timing), their largest event-time
   difference, and the cost of a new System (its modes built) apart;
2. cost per event against n: spring-block chains of n = 1 ... 20 blocks (n contacts), the
   first run of a system (it builds every mode it meets) and a later one (the modes kept);
3. cost per event against the number of contacts k at a fixed n = 8;
4. the 2-DOF system of tests/test_ndof.py vs the independent solve_ivp reference (DOP853,
   rtol 1e-12, terminal events per contact; tests/ndof_reference.py), events per second
   and the largest event-time difference between the two;
5. the batch entry final_states (prange over starts) vs simulate start by start, 2-DOF,
   wall time (the batch uses every core numba is given).
Times are CPU seconds of this process (time.process_time: the machine is shared, and the
wall clock counts the other sessions' work), best of three unless said.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path[:0] = [str(Path(__file__).resolve().parent.parent / "tests")]

from ndof_reference import reference_events  # noqa: E402
from test_ndof import TWO  # noqa: E402

from stickslip import Oscillator, System, simulate  # noqa: E402
from stickslip.models import spring_block_chain  # noqa: E402


def best(f, repeats=3):
    out, t = None, np.inf
    for _ in range(repeats):
        t0 = time.process_time()
        out = f()
        t = min(t, time.process_time() - t0)
    return out, t


ONE_MASS = {"lam = 0.1": dict(lam=0.1), "the paper's case": dict(eta=2.304, M=3, N=5),
            "M = 1, N = 3": dict(eta=2.45, M=1, N=3)}
ROUNDS = 7          # 1-DOF and System alternated this many times; medians
FIRST = 500         # events compared: on a chaotic attractor (the paper's case, exponent
                    # 0.05 per breakaway) rounding differences grow until the runs part


def one_mass(t_end=20000.0):
    """Part 1: per round, the best of two runs of each engine, one after the other; the
    table gives medians over the rounds (a change of the machine's load falls on both).
    Each model is built once, before the rounds: the Oscillator, and the System with its
    two modes (a new System's first run builds them: a cost per System, reported apart,
    not per event)."""
    print(f"1. one mass to t = {t_end:g}, System / 1-DOF engine per event ({ROUNDS} "
          "alternated rounds, medians):")
    for name, kw in ONE_MASS.items():
        osc = Oscillator(**kw)
        system = osc.system
        a, b = simulate(osc, 10.0), simulate(system, 10.0)          # compile / warm
        ta, tb, tf, ratios = [], [], [], []
        for _ in range(ROUNDS):
            a, t1 = best(lambda: simulate(osc, t_end), 2)
            b, t2 = best(lambda: simulate(system, t_end), 2)
            _, t3 = best(lambda: simulate(dataclasses.replace(osc).system, 10.0), 2)
            ta.append(t1 / len(a.events))
            tb.append(t2 / len(b.events))
            tf.append(t3)
            ratios.append(tb[-1] / ta[-1])
        m = min(len(a.events), len(b.events), FIRST)    # a chaotic case's two runs part later
        dt = np.abs(a.events.time[:m] - b.events.time[:m]).max()
        print(f"   {name}: {len(a.events)} / {len(b.events)} events; 1-DOF "
              f"{1e6 * np.median(ta):.2f} us/event, System {1e6 * np.median(tb):.2f} "
              f"us/event: ratio {np.median(ratios):.2f}x (rounds {min(ratios):.2f}-"
              f"{max(ratios):.2f}); max |dt| over the first {m} events {dt:.1e}; a new "
              f"System (its modes built) and a run to t = 10: {1e3 * np.median(tf):.2f} ms")


def _chain(n, contacts=None):
    s = spring_block_chain(n, coupling=1.0, leaf=0.2, driver_speed=0.01, damping=0.05)
    if contacts is not None:
        s = System(mass=s.M, stiffness=s.K, damping=s.C, contacts=s.contacts[:contacts])
    q0 = np.linalg.solve(s.K, np.random.default_rng(7).uniform(-0.95, 0.95, n))
    return s, q0


def _first_and_later(make, t_end):
    s, q0 = make()
    t0 = time.process_time()
    first = simulate(s, t_end, q0=q0)               # builds the modes it meets
    t_first = time.process_time() - t0
    later, t_later = best(lambda: simulate(s, t_end, q0=q0))
    ev = len(later.events)
    assert np.array_equal(first.events.time, later.events.time)
    return ev, len(first._segments.modes.source._modes), 1e6 * t_first / ev, \
        1e6 * t_later / ev


def scaling():
    print("2. spring-block chain (n blocks, n contacts): us/event, first run (building the "
          "modes) / later run (modes kept, at most 256):")
    for n in (1, 2, 5, 10, 20):
        ev, modes, a, b = _first_and_later(lambda: _chain(n), 30000.0 / n)
        print(f"   n = {n:2d}: {ev:5d} events, {modes:4d} modes: {a:7.1f} / {b:7.1f}")


def contacts():
    print("3. chain of n = 8 blocks, the first k with a contact: us/event, first / later run:")
    for k in (1, 2, 4, 8):
        ev, modes, a, b = _first_and_later(lambda: _chain(8, k), 4000.0)
        print(f"   k = {k}: {ev:5d} events, {modes:4d} modes: {a:7.1f} / {b:7.1f}")


def peer():
    s = System(**TWO)
    t_end = 300.0
    simulate(s, 10.0, q0=[0.0, 0.0])
    tr, t = best(lambda: simulate(s, t_end, q0=[0.0, 0.0]))
    v0 = tr(0.0)[1]
    ref, tref = best(lambda: reference_events(s, t_end, np.zeros(2), v0), repeats=1)
    same = [e[1:] for e in ref] == list(zip(tr.events.kind, tr.events.contact))
    dt = max(abs(a - e[0]) for a, e in zip(tr.events.time, ref))
    print(f"4. 2-DOF, {len(tr.events)} events: engine {len(tr.events) / t:.0f} events/s, "
          f"solve_ivp reference {len(ref) / tref:.0f} events/s: {tref / t:.0f}x faster; "
          f"same sequence: {same}; max |dt| {dt:.1e}")


def batch():
    from stickslip.core.simulate_system import final_states
    s = System(**TWO)
    rng = np.random.default_rng(2)
    q0, v0 = rng.uniform(-1, 1, (400, 2)), rng.uniform(-1, 1, (400, 2))
    final_states(s, 1.0, q0[:2], v0[:2])
    t = time.perf_counter()
    fs = final_states(s, 100.0, q0, v0)
    t_batch = time.perf_counter() - t
    t = time.perf_counter()
    one = [simulate(s, 100.0, q0=q, v0=v).final[1] for q, v in zip(q0, v0)]
    t_one = time.perf_counter() - t
    print(f"5. 400 starts of the 2-DOF system to t = 100 ({fs.events.sum()} events): "
          f"final_states {t_batch:.3f} s, simulate one by one {t_one:.3f} s (wall); max "
          f"|dq| {np.abs(fs.q - np.array(one)).max():.1e}")


if __name__ == "__main__":
    one_mass()
    scaling()
    contacts()
    peer()
    batch()
