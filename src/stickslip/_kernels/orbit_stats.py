"""Statistics of map orbits, compiled: a row's period, its sum of ln|H'| and the exponent's
convergence error; batch forms of each, a batch run of the map that takes them from each
row as soon as it is computed, and how long each orbit takes to settle on a cycle.

They look at every kept breakaway of every row; as numpy expressions their temporaries, the
size of the whole batch, cost as much as a tenth of the kernel's own time (a basin grid's
batches), so each row is walked once here instead.  The batch forms are serial (``nogil``):
they run beside a kernel call that already holds every core.
"""

import math

import numpy as np
from numba import njit, prange

from .engine import MAX_BETWEEN, run_map_row

_TWO_PI = 2.0 * math.pi
# a row's q-step gaps shrinking below this share across it: still converging onto period q
# (converging_to_divisor; m = -0.981 per 5 steps over a 129-point window shrinks them to 0.62)
SHRINK = 0.8


@njit(cache=True, _nrt=False)
def _circle_gap(phi, j, q):
    """|phi[j+q] - phi[j]| on the circle."""
    d = phi[j + q] - phi[j]
    return abs((d + math.pi) % _TWO_PI - math.pi)


@njit(cache=True, _nrt=False)
def _block_gap(phi, q, lo, p):
    """The largest q-step gap |phi[j+q] - phi[j]| over the p values of j from lo."""
    g = 0.0
    for j in range(lo, lo + p):
        g = max(g, _circle_gap(phi, j, q))
    return g


@njit(cache=True, _nrt=False)
def converging_to_divisor(phi, p):
    """The smallest proper divisor q of p onto whose cycle the row, p-periodic to the test's
    tolerance, is in truth still converging; 0 if none.

    A stable period-q cycle with multiplier m near -1 is approached as phi_j = phi* + c m^j:
    the 2q-step gaps, c m^j (m^2 - 1), fall below the tolerance long before the q-step ones,
    c m^j (m - 1), so the tail passes for period 2q.  Its q-step gaps shrink geometrically
    towards 0: the largest over the last p values of j is below SHRINK times that over the
    first p, at a steady rate (last / middle at most 1.2 times middle / first).  On a settled
    period-p cycle they repeat with period p and do not shrink; on one still being
    approached they shrink towards its nonzero gaps, the rate slowing (last / middle nearer
    1): p is kept."""
    L = phi.shape[0]
    for q in range(1, p):
        if p % q != 0 or L - q < 2 * p:
            continue
        a = _block_gap(phi, q, 0, p)
        m = _block_gap(phi, q, (L - q - p) // 2, p)
        b = _block_gap(phi, q, L - q - p, p)
        if b < SHRINK * a and b * a <= 1.2 * m * m:
            return q
    return 0


@njit(cache=True, _nrt=False)
def period_of(phi, max_p, tol):
    """The smallest p <= max_p with |phi[j+p] - phi[j]| (on the circle) <= tol for every j of
    the row phi, 0 if none or if the row holds a non-finite phase; where the row is still
    converging geometrically onto a cycle of a proper divisor q of that p
    (``converging_to_divisor``), q: the minimal period of the cycle it approaches (p is
    then an artefact of the tolerance, not the orbit's period)."""
    L = phi.shape[0]
    for j in range(L):
        if not math.isfinite(phi[j]):
            return 0
    for p in range(1, max_p + 1):
        ok = True
        for j in range(L - p):
            if not _circle_gap(phi, j, p) <= tol:
                ok = False
                break
        if ok:
            q = converging_to_divisor(phi, p)
            return q if q > 0 else p
    return 0


@njit(cache=True, _nrt=False)
def log_sum(der, lo):
    """sum of ln|der[j]| over j >= lo, in time order (as the kernel sums it)."""
    s = 0.0
    for j in range(lo, der.shape[0]):
        s += math.log(abs(der[j]))
    return s


@njit(cache=True, _nrt=False)
def spread(der, S, n_lyap):
    """Half the spread of the running mean R_j = (1/j) sum_{q<j} ln|H'(phi_q)| over j = n_lyap
    and the last w = min(L, n_lyap - n_lyap // 2 - 1) values below it, from the row's last L
    derivatives der and the full sum S: R_{n-1-q} = (S - (the last q + 1 terms)) / (n-1-q).
    nan propagates (an incomplete row has no spread)."""
    L = der.shape[0]
    w = max(0, min(L, n_lyap - n_lyap // 2 - 1))
    lo = hi = S / n_lyap
    bad = math.isnan(lo)
    suffix = 0.0
    for q in range(w):
        suffix += math.log(abs(der[L - 1 - q]))
        r = (S - suffix) / (n_lyap - 1 - q)
        bad |= math.isnan(r)
        lo = min(lo, r)
        hi = max(hi, r)
    return math.nan if bad else 0.5 * (hi - lo)


@njit(cache=True, nogil=True)
def row_periods(phi, max_p, tol, out):
    """out[i] = period_of(phi[i], max_p, tol) for every row."""
    for i in range(phi.shape[0]):
        out[i] = period_of(phi[i], max_p, tol)


@njit(cache=True, nogil=True)
def row_spreads(der, sum_log, n_lyap, out):
    """out[i] = spread(der[i], sum_log[i], n_lyap) for every row."""
    for i in range(der.shape[0]):
        out[i] = spread(der[i], sum_log[i], n_lyap)


@njit(cache=True, parallel=True, nogil=True)
def run_map_batch_tails(prms, n, transient, states, out_t, out_phi, out_x, out_dir, out_der,
                        out_count, out_status, out_sumlog, max_steps, s_cap, max_events,
                        tail, window, max_p, tol, out_period, out_tail_sum, out_spread,
                        max_between=MAX_BETWEEN):
    """run_map_batch (all cores, dynamic chunks), and for each row, while its orbit is still
    in cache, the statistics of its last ``tail`` points: the period over the last ``window``
    of them (0 unless all n points were found), the sum of ln|H'| over the tail and the
    exponent's spread (nan unless, besides, the run ended normally: status 0).
    max_between: as engine.run_map."""
    for i in prange(prms.shape[0]):
        run_map_row(i, prms, n, transient, states, out_t, out_phi, out_x, out_dir, out_der,
                    out_count, out_status, out_sumlog, max_steps, s_cap, max_events,
                    max_between)
        out_period[i], out_tail_sum[i], out_spread[i] = 0, np.nan, np.nan
        if out_count[i] == n:
            out_period[i] = period_of(out_phi[i, n - window:], max_p, tol)
            if out_status[i] == 0:
                S = log_sum(out_der[i], n - tail)
                out_tail_sum[i] = S
                out_spread[i] = spread(out_der[i, n - tail:], S, tail)


@njit(cache=True, _nrt=False)
def settled_on_cycle(phi, direction, rows, cyc, cyc_dir, before, tol, out):
    """out[i] = 1 + the last j at which breakaway j of row rows[i] is farther than tol from
    the cycle points of its slip direction next to it (cyc sorted, phases in [0, 2 pi)), 0
    if none.  Walking back from the end, the point before one near cycle point k is first
    tried against k's predecessor on the cycle, before[k] (an orbit on the cycle is there:
    one comparison instead of a search).  Compiled: it looks at every breakaway of every
    start (numpy temporaries of that size cost ~10 % of the kernel's time).  The attractor
    catalogue's convergence times (stickslip.analysis.attractors)."""
    p = cyc.shape[0]
    for i in range(rows.shape[0]):
        r = rows[i]
        out[i] = 0
        k = -1                                          # cycle point the last one was near
        for j in range(phi.shape[1] - 1, -1, -1):      # back from the end: stops at the answer
            f = phi[r, j]
            if k >= 0 and near_cycle_point(f, direction[r, j], cyc, cyc_dir, before[k], tol):
                k = before[k]
                continue
            hi = np.searchsorted(cyc, f)
            k = -1
            for q in (hi - 1, hi):
                if near_cycle_point(f, direction[r, j], cyc, cyc_dir, q % p, tol):
                    k = q % p
            if k < 0:
                out[i] = j + 1
                break


@njit(cache=True, _nrt=False, inline="always")
def near_cycle_point(f, d, cyc, cyc_dir, q, tol) -> bool:
    """The breakaway (phase f, slip direction d) lies within tol of cycle point q (on the
    circle) and has its direction."""
    e = abs(f - cyc[q])
    return min(e, 2.0 * math.pi - e) <= tol and d == cyc_dir[q]
