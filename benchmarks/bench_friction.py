"""Issue 21 speed benchmark: a Stribeck stick-slip cycle, engine vs solve_ivp, and vs Coulomb.

    python benchmarks/bench_friction.py        # prints the table (about 1 min)

The self-excited block on a belt (u0 = 0, lam = 0.05, x_v = 0.3, Stribeck(1, 0.5, 0.5)):
  * the engine (``stick_slip_map``: series slip, closed-form stick) per cycle, one core;
  * solve_ivp (DOP853, rtol 1e-12, atol 1e-13) per cycle, slip and stick both by
    solve_ivp with terminal events (w = 0 in slip, |G| = mu(0) in stick: ``ivp_cycles``),
    and its cycle period's difference from the engine's (same accuracy, side by side);
  * the Coulomb engine per cycle on Coulomb(static=1, kinetic=0.5), same oscillator;
  * the same law as a Custom law (DOP853 slip) and a Stribeck law of shape 1.5.
Best of repeats (the machine is shared).
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE.parent / "tests")]

import stickslip as ss                          # noqa: E402
import numpy as np                              # noqa: E402
from scipy.integrate import solve_ivp           # noqa: E402

from stickslip.friction import Coulomb, Custom, Stribeck  # noqa: E402

BASE = dict(u0=0.0, lam=0.05, xv=0.3)
CYCLES = 2000


def per_cycle(osc, repeats=5) -> tuple[float, float]:
    """(seconds per breakaway-to-breakaway cycle, the cycle's period)."""
    ss.stick_slip_map(osc, 5, transient=2)                  # compile / warm
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        orbit = ss.stick_slip_map(osc, CYCLES, transient=0)
        best = min(best, time.perf_counter() - t)
    return best / CYCLES, float(orbit.t[-1] - orbit.t[-2])


def ivp_cycles(osc, n_cycles):
    """Breakaway times of n_cycles cycles of the unforced oscillator, every phase by
    solve_ivp DOP853 with terminal events, from stuck at x = 0."""
    lam, xv, mu0, mu = osc.lam, osc.xv, osc.xfs, osc.law.mu
    opts = dict(method="DOP853", rtol=1e-12, atol=1e-13)
    t, x, brk = 0.0, 0.0, []
    while len(brk) < n_cycles + 1:
        hi = lambda s, y: -lam * xv - y[0] - mu0            # G - mu(0)
        lo = lambda s, y: -lam * xv - y[0] + mu0            # G + mu(0)
        hi.terminal = lo.terminal = True
        st = solve_ivp(lambda s, y: [xv], (t, t + 1e3), [x], events=(hi, lo), **opts)
        sig = 1 if len(st.t_events[0]) else -1
        t, x = float(st.t[-1]), float(st.y[0, -1])
        brk.append(t)

        def rhs(s, y):
            return [y[1], -lam * y[1] - y[0] - sig * mu(sig * (y[1] - xv))]
        ev = lambda s, y: y[1] - xv
        ev.terminal, ev.direction = True, -sig
        sl = solve_ivp(rhs, (t, t + 1e3), [x, xv], events=ev, first_step=1e-6, **opts)
        t, x = float(sl.t[-1]), float(sl.y[0, -1])
    return np.array(brk)


def ivp_per_cycle(osc, n_cycles=20, repeats=2) -> tuple[float, float]:
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        brk = ivp_cycles(osc, n_cycles)
        best = min(best, time.perf_counter() - t)
    return best / n_cycles, brk[-1] - brk[-2]


def main():
    strib = ss.Oscillator(friction=Stribeck(1.0, 0.5, 0.5), **BASE)
    coul = ss.Oscillator(friction=Coulomb(1.0, 0.5), **BASE)
    e, period = per_cycle(strib)
    i, period_ivp = ivp_per_cycle(strib)
    c, _ = per_cycle(coul)
    print(f"Stribeck cycle (period {period:.12f}):")
    print(f"  engine     {e * 1e6:10.1f} us/cycle")
    print(f"  solve_ivp  {i * 1e6:10.1f} us/cycle   (DOP853 rtol 1e-12; period differs by "
          f"{abs(period - period_ivp):.1e})")
    print(f"  ratio      engine / solve_ivp = 1/{i / e:.0f}")
    print(f"Coulomb engine, same oscillator: {c * 1e6:.1f} us/cycle; "
          f"Stribeck / Coulomb = {e / c:.1f}")
    # the same law as a Custom law (DOP853 slips) and a real shape (power recurrence)
    custom = ss.Oscillator(friction=Custom(lambda s: 0.5 + 0.5 * math.exp(-s / 0.5),
                                           lambda s: -math.exp(-s / 0.5)), **BASE)
    u, period_c = per_cycle(custom)
    r, _ = per_cycle(ss.Oscillator(friction=Stribeck(1.0, 0.5, 0.5, shape=1.5), **BASE))
    print(f"Custom law (the same Stribeck law, DOP853 slip): {u * 1e6:.1f} us/cycle "
          f"(period differs by {abs(period_c - period):.1e}); Stribeck shape 1.5 "
          f"(power recurrence): {r * 1e6:.1f} us/cycle")


if __name__ == "__main__":
    main()
