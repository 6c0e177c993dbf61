"""The heavy checks of issue 6 (``python -m verification.fuzz --heavy``): long runs and a
random symmetry campaign.  CI runs fast versions (tests/test_long_runs.py,
tests/test_symmetries.py).

* a continuous simulation of Fig. 4's parameters to tau = 1e7, the events at its end checked
  by the independent checker (phase reduction at work);
* a stable period-5 orbit followed continuously to tau ~ 1e7: its late breakaway phases equal
  its early ones;
* Lyapunov exponents of Fig. 4b from 1e6 iterates, three starts: their spread and drift;
* mirror, scaling and whole-period shift on random fuzz cases: the first events agree.
"""

from __future__ import annotations

import math
import time

import numpy as np

import stickslip as ss

from .checker import check_run
from .cases import case
from .symmetries import mirror, scaled

PAPER = ss.Oscillator(eta=2.304, M=3, N=5)


def long_simulation(t_end: float = 1e7, tail: int = 40) -> dict:
    t = time.perf_counter()
    tr = ss.simulate(PAPER, t_end)
    wall = time.perf_counter() - t
    ev = tr.events
    # restart the check at a slip-stick event near the end: a stuck start (x, v = x_v)
    i = int(np.nonzero(ev.kind[:-tail] == "slip-stick")[0][-1])
    keep = slice(i + 1, None)
    sub = ss.Trajectory(events=ss.Events(time=ev.time[keep], x=ev.x[keep], v=ev.v[keep],
                                         kind=ev.kind[keep], mode=ev.mode[keep]),
                        t=tr.t, x=tr.x, v=tr.v, final=tr.final, stop_reason=tr.stop_reason)
    res = check_run(PAPER, sub, x0=float(ev.x[i]), t0=float(ev.time[i]))
    return dict(events=len(ev), wall=wall, last=float(ev.time[-1]), checked=len(sub.events),
                flags=res.verdicts(), time_error=res.max_time_error, stop=tr.stop_reason)


def long_periodic(iterates: int = 1_400_000) -> dict:
    osc = ss.Oscillator(eta=1.955)
    early = ss.stick_slip_map(osc, 10, transient=2000)
    late = ss.stick_slip_map(osc, 10, transient=iterates)
    d = np.abs((late.phi[:, None] - early.phi[None, :] + math.pi) % (2 * math.pi) - math.pi)
    return dict(tau=float(late.t[0]), phase_error=float(d.min(axis=1).max()))


def long_exponents(n: int = 1_000_000) -> dict:
    starts = [dict(), dict(x0=0.3, t0=1.1), dict(x0=-1.0, t0=7.7)]
    res = [ss.lyapunov(PAPER, n=n, transient=500, **s) for s in starts]
    A = [r.exponent for r in res]
    drift = [abs(r.exponent - r.running[n // 2]) for r in res]
    return dict(n=n, exponents=A, spread=max(A) - min(A), drift=max(drift),
                errors=[r.error for r in res])


def _same(a, b, n, sign=1, scale=1.0, dt=0.0, tol=1e-9):
    n = min(n, len(a), len(b))
    if len(a) != len(b) and min(len(a), len(b)) < n:
        return False
    return bool((a.kind[:n] == b.kind[:n]).all() and (a.mode[:n] == sign * b.mode[:n]).all()
                and np.allclose(a.time[:n] + dt, b.time[:n], rtol=0, atol=tol * (1 + abs(dt)))
                and np.allclose(sign * scale * a.x[:n], b.x[:n], rtol=0,
                                atol=tol * scale * (1 + np.abs(a.x[:n]).max(initial=0))))


def symmetry_campaign(n_cases: int = 2000, seed: int = 2, events: int = 10) -> dict:
    rng = np.random.default_rng(seed)
    fails = {"mirror": [], "scale": [], "shift": []}
    for i in range(n_cases):
        c = case(seed, i)
        osc, t1 = c.osc, c.t0 + 40.0
        v0 = c.v0
        a = ss.simulate(osc, t1, x0=c.x0, v0=v0, t0=c.t0, max_events=events).events
        m = ss.simulate(mirror(osc), t1, x0=-c.x0, v0=None if v0 is None else -v0, t0=c.t0,
                        max_events=events).events
        if not _same(a, m, events, sign=-1):
            fails["mirror"].append(i)
        k = float(rng.uniform(0.1, 100))
        s = ss.simulate(scaled(osc, k), t1, x0=k * c.x0, v0=None if v0 is None else k * v0,
                        t0=c.t0, max_events=events).events
        if not _same(a, s, events, scale=k):
            fails["scale"].append(i)
        K = int(rng.integers(1, 1000))
        dt = K * osc.period
        sh = ss.simulate(osc, t1 + dt, x0=c.x0, v0=v0, t0=c.t0 + dt, max_events=events).events
        if not _same(a, sh, events, dt=dt, tol=1e-9):
            fails["shift"].append(i)
    return dict(n=n_cases, fails=fails)


def run_heavy() -> str:
    t = time.perf_counter()
    ls, lp, le, sy = long_simulation(), long_periodic(), long_exponents(), symmetry_campaign()
    wall = time.perf_counter() - t
    fails = ", ".join(f"{k}: {len(v)} {v[:5] if v else ''}" for k, v in sy["fails"].items())
    return "\n".join([
        f"Heavy checks (`python -m verification.fuzz --heavy`), wall time {wall:.0f} s.",
        "",
        f"- continuous simulation of Fig. 4 (M=3, N=5, eta=2.304) to tau = 1e7: "
        f"{ls['events']} events in {ls['wall']:.1f} s (last at tau = {ls['last']:.6g}); the "
        f"last {ls['checked']} events re-checked by the independent checker: flags "
        f"{ls['flags'] or 'none'}, max time error {ls['time_error']:.2e} "
        f"(ulp(1e7) = {np.spacing(1e7):.1e}).",
        f"- stable period-5 orbit (M=N=1, eta=1.955) followed continuously to tau = "
        f"{lp['tau']:.3g}: late breakaway phases equal the early ones to "
        f"{lp['phase_error']:.1e} rad.",
        f"- Lyapunov exponent of Fig. 4b from {le['n']:.0e} iterates, three starts: "
        f"{', '.join(f'{a:.5f}' for a in le['exponents'])} (spread {le['spread']:.1e}, "
        f"largest drift between n/2 and n {le['drift']:.1e}; paper: 0.051).",
        f"- symmetries on {sy['n']} random fuzz cases (first 10 events, times to 1e-9): "
        f"failures {fails}.",
    ])
