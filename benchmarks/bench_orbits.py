"""Speed of the periodic-orbit tools (issue 12), side by side with a brute-force peer.

    python benchmarks/bench_orbits.py

Targets: a 1000-point period-1 branch in < 1 s; periodic_orbits for p <= 3 in < 1 s.

Peer: what one does without the analytic H' -- the same answers by bisection alone.  For
the branch, at each of the branch's 1000 parameter values every period-1 orbit is found by
a scan of R on a 512-point phase grid (both directions) and bisection of each sign change
to 1e-12 (natural-parameter "continuation" by re-solving, which sees the unstable orbit too
but cannot follow it round a fold).  For periodic_orbits, R^p on a 40 000-point grid with
bisection.  Both peers evaluate H^p with the core engine (map_batch, all cores) from
breakaway starts, so the comparison is of the methods, not of the engines.
"""

import math
import time

import numpy as np

from stickslip import Oscillator, continuation, find_orbit, periodic_orbits
from stickslip.core.maps import map_batch

TWO_PI = 2 * math.pi


def wrap(a):
    return np.pi - np.mod(np.pi - np.asarray(a), TWO_PI)


def residual(osc, phi, d, p):
    tau = phi / osc.omega
    x = -osc.lam * osc.xv - d * osc.xfs + osc.forcing(tau)
    st = np.stack([np.zeros_like(phi), tau, x, np.full_like(phi, osc.xv),
                   np.full_like(phi, float(d))], axis=1)
    orb = map_batch(np.repeat(osc.row[None], len(phi), axis=0), p, 0, st)
    ok = (orb.count == p) & (orb.direction[:, p - 1] == d)
    return np.where(ok, wrap(orb.phi[:, p - 1] - phi), np.nan)


def bisection_roots(osc, p, n_grid, tol=1e-12):
    """The peer: every root of R^p (both directions) by grid scan and bisection."""
    roots = []
    grid = np.linspace(0, TWO_PI, n_grid + 1)
    for d in (1, -1):
        r = residual(osc, grid, d, p)
        ch = np.isfinite(r[:-1]) & np.isfinite(r[1:]) & (np.sign(r[:-1]) != np.sign(r[1:])) \
            & (np.abs(r[:-1] - r[1:]) < np.pi)
        a, b, ra = grid[:-1][ch], grid[1:][ch], r[:-1][ch]
        while len(a) and np.max(b - a) > tol:
            m = 0.5 * (a + b)
            rm = residual(osc, m, d, p)
            left = np.sign(rm) == np.sign(ra)
            a, ra, b = np.where(left, m, a), np.where(left, rm, ra), np.where(left, b, m)
        m = 0.5 * (a + b)
        roots += [(phi, d) for phi in m[np.abs(residual(osc, m, d, p)) < 1e-9]]
    return roots


def timed(fn, repeat=3):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_branch():
    osc = Oscillator(eta=2.45, M=1, N=3)
    orb = find_orbit(osc, period=1)

    def mine():
        return continuation(orb, "eta", (2.3, 2.6), ds=3e-4, ds_max=3e-4, max_points=1000)
    continuation(orb, "eta", (2.3, 2.6), max_points=20)          # compile
    t, branch = timed(mine)
    n = branch.sizes["s"]
    etas = branch.eta.values

    every = 20              # the peer is slow: every 20th point, timed and scaled

    def peer():
        return [bisection_roots(osc.replace(eta=float(e)), 1, 512) for e in etas[::every]]
    tp, roots = timed(peer, repeat=1)
    tp *= n / len(roots)
    # the peer's orbits at each eta include the branch's point there
    miss = max(min(abs(wrap(phi - p)) for phi, d in r) if r else math.inf
               for p, r in zip(branch.phi.values[::every], roots))
    print(f"branch, {n} points (M=1, N=3, eta in [{etas.min():.3f}, {etas.max():.3f}]): "
          f"continuation {t:.3f} s ({n / t:,.0f} points/s); peer (re-solve by bisection at "
          f"each eta, timed on {len(roots)} of them) {tp:.1f} s for {n}; speed-up "
          f"{tp / t:.0f}x; largest |phi_branch - phi_peer| {miss:.1e}")


def bench_all_orbits():
    for osc in (Oscillator(eta=1.5, M=1, N=1), Oscillator(eta=2.45, M=1, N=3)):
        periodic_orbits(osc, period=1)                            # compile

        def mine(osc=osc):
            return [periodic_orbits(osc, period=p) for p in (1, 2, 3)]
        t, found = timed(mine)

        def peer(osc=osc):
            return [bisection_roots(osc, p, 40_000) for p in (1, 2, 3)]
        tp, roots = timed(peer, repeat=1)
        counts = [len(f) for f in found]
        # the peer finds each point of each orbit, and the orbits of divisors of p too
        points = [sum(o.period for q in range(1, p + 1) if p % q == 0
                      for o in found[q - 1]) for p in (1, 2, 3)]
        agree = points == [len(r) for r in roots]
        print(f"periodic_orbits p <= 3 (eta={osc.eta}, M={osc.M}, N={osc.N}): orbits "
              f"{counts}; {t:.3f} s; peer (40 000-point scan + bisection) {tp:.2f} s; "
              f"speed-up {tp / t:.0f}x; same points as the peer: {agree}")


if __name__ == "__main__":
    bench_branch()
    bench_all_orbits()
