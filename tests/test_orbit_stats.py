"""The compiled orbit statistics (period, exponent error, the fused batch run) against the
numpy expressions they replaced, written here only."""

import numpy as np
import pytest

import stickslip as ss
from stickslip.analysis.attractors import engine_states
from stickslip.core import _runner as R
from stickslip.core.maps import BatchRun, TailStats, map_batch, pack_rows
from stickslip.core.periods import PERIOD_TOL, detect_period


def numpy_period(phi, max_period, tol=PERIOD_TOL):
    phi = np.atleast_2d(phi)
    m, L = phi.shape
    max_period = min(max_period, (L - 1) // 2)
    period = np.zeros(m, np.int64)
    undecided = np.all(np.isfinite(phi), axis=1)
    for p in range(1, max_period + 1):
        d = np.abs((phi[:, p:] - phi[:, :-p] + np.pi) % (2 * np.pi) - np.pi)
        ok = undecided & np.all(d <= tol, axis=1)
        period[ok] = p
        undecided &= ~ok
    return period


def numpy_spread(der, sum_log, n):
    logs = np.log(np.abs(der))[:, ::-1]
    w = max(0, min(logs.shape[1], n - n // 2 - 1))
    suffix = np.cumsum(logs[:, :w], axis=1)
    j = n - 1 - np.arange(w)
    running = np.concatenate([(sum_log / n)[:, None], (sum_log[:, None] - suffix) / j], axis=1)
    return 0.5 * (running.max(axis=1) - running.min(axis=1))


def test_period_matches_numpy_on_cycles_noise_and_gaps():
    rng = np.random.default_rng(3)
    rows = []
    for p in (1, 2, 3, 5, 7):
        cyc = rng.uniform(0, 2 * np.pi, p)
        rows.append(np.tile(cyc, 101)[:101] + rng.uniform(-4e-7, 4e-7, 101))   # within tol
        rows.append(np.tile(cyc, 101)[:101] + rng.uniform(-4e-6, 4e-6, 101))   # beyond it
    wrap = np.full(101, 2 * np.pi - 1e-8)
    wrap[::2] = 1e-8                      # period 1 across 0 = 2 pi
    rows += [wrap, rng.uniform(0, 2 * np.pi, 101)]
    gap = rows[0].copy()
    gap[50] = np.nan
    rows.append(gap)
    phi = np.array(rows)
    got = detect_period(phi, 10)
    assert np.array_equal(got, numpy_period(phi, 10))
    assert got[0] == 1 and got[2] == 2 and got[1] == 0 and got[-3] == 1 and got[-1] == 0
    assert detect_period(phi[0], 10)[0] == 1                    # one row (1-D)
    assert np.array_equal(detect_period(phi[:, ::2], 10), numpy_period(phi[:, ::2], 10))


def test_exponent_error_matches_numpy_and_propagates_nan():
    rng = np.random.default_rng(4)
    osc = ss.Oscillator(eta=1.8, M=1, N=3)
    rows = np.repeat(osc._row[None], 6, axis=0)
    orb = map_batch(rows, 400, 100, engine_states(osc, rng.uniform(-1, 1, 6), np.full(6, osc.xv),
                                                  np.zeros(6)))
    A, err = orb.exponents_with_error(400)
    assert np.all(np.isfinite(err))
    assert np.allclose(err, numpy_spread(orb.derivative, orb.sum_log, 400), rtol=1e-12,
                       atol=1e-15)
    der = orb.derivative.copy()
    der[2, -3] = np.nan
    bad = ss.core.maps.BatchOrbits(**{**orb.__dict__, "derivative": der})
    assert np.isnan(bad.exponents_with_error(400)[1][2])


@pytest.mark.parametrize("eta", [1.8, 2.46])
def test_fused_tail_statistics_match_the_separate_ones(eta):
    """run_map_batch_tails gives the orbits of run_map_batch, bit for bit, and the
    statistics numpy gets from them: period, tail sum of ln|H'|, spread."""
    osc = ss.Oscillator(eta=eta, M=1, N=3)
    rng = np.random.default_rng(5)
    m, n, tail = 40, 300, 200
    states = engine_states(osc, rng.uniform(-6, 6, m), osc.xv + rng.uniform(-4, 4, m),
                           np.zeros(m))
    rows = np.repeat(osc._row[None], m, axis=0)
    plain = BatchRun(rows, n, 0, states.copy()).compute().orbits()
    run = BatchRun(rows, n, 0, states.copy()).compute(TailStats(tail, max_period=16))
    fused = run.orbits()
    for f in ("t", "phi", "x", "direction", "derivative", "count", "status"):
        assert np.array_equal(getattr(plain, f), getattr(fused, f), equal_nan=True), f
    period, tail_sum, spread = run.tail_stats
    assert np.array_equal(period, numpy_period(plain.phi[:, -33:], 16))
    ok = (plain.count == n) & (plain.status == 0)
    with np.errstate(divide="ignore"):
        ref_sum = np.log(np.abs(plain.derivative[:, -tail:])).sum(axis=1)
    assert np.allclose(tail_sum[ok], ref_sum[ok], rtol=1e-12)
    assert np.all(np.isnan(tail_sum[~ok]))
    ref = numpy_spread(plain.derivative[:, -tail:], tail_sum, tail)
    assert np.allclose(spread[ok], ref[ok], rtol=1e-12, atol=1e-15)
    assert (period > 0).any() == (eta == 2.46)      # 2.46: period-1 attractors; 1.8: chaos


def test_tail_statistics_need_every_point_kept():
    osc = ss.Oscillator(eta=1.8, M=1, N=3)
    rows = osc._row[None]
    run = BatchRun(rows, 50, 0, R.start_states(rows, 0.0, None, 0.0), keep=10)
    with pytest.raises(ValueError, match="every point kept"):
        run.compute(TailStats(20, max_period=4))


def test_rows_that_stop_early_are_blanked_after_the_run():
    """Output arrays are reused between batches: what a stopped row did not write must read
    nan, not the last batch's numbers."""
    stuck = ss.Oscillator(eta=1.8, M=1, N=3, xv=0.0)         # the mass stays stuck
    move = ss.Oscillator(eta=1.8, M=1, N=3)
    out = [np.full((2, 30), 7.0) for _ in range(5)]
    rows = pack_rows([move, stuck])
    orb = BatchRun(rows, 30, 0, R.start_states(rows, 0.0, None, 0.0), out=out).compute().orbits()
    assert orb.count[0] == 30 and orb.count[1] < 30
    assert np.all(np.isfinite(orb.phi[0]))
    assert np.all(np.isnan(orb.phi[1, orb.count[1]:]))
    assert not np.any(orb.phi == 7.0)


def test_a_tail_still_converging_onto_a_fixed_point_is_not_period_two():
    """phi_j = phi* + c m^j, m = -0.98 (a stable fixed point approached slowly, alternating):
    the 2-step gaps c m^j (m^2 - 1) are within the tolerance, the 1-step ones are not yet,
    so the gap test alone read period 2; the tail converges onto a period-1 cycle, its
    minimal period.  A settled period-2 cycle of the same small width keeps period 2, and so
    does a period-2 cycle still approached from a wider alternation (its 1-step gaps shrink
    towards its own width, the rate slowing)."""
    j = np.arange(129)
    converging = 2.2 + 9e-7 * (-0.98) ** j
    settled = 2.2 + 9e-7 * (-1.0) ** j
    approached = 2.2 + (-1.0) ** j * (4e-7 + 6e-7 * 0.9 ** j)
    got = detect_period(np.array([converging, settled, approached]), 64)
    assert got.tolist() == [1, 2, 2]
    assert numpy_period(converging, 64)[0] == 2          # what the gap test alone says


def test_map_period_is_minimal_where_a_cycle_is_approached_slowly():
    """Oscillator(eta=1, M=N=1, u0=1): one stable period-1 orbit, multiplier -0.981 (find_orbit,
    independent of the period test); after 500 breakaways its tail still alternates by ~1e-6
    around it.  MapOrbit.period and the diagram's period said 2 (find_orbit(period=2) refuses:
    minimal period 1).  Fig. 6(a)'s diagram at eta = 1.959048, just below the first doubling,
    said period 10 where the tail approaches the period-5 orbit (multiplier -0.981); so does
    a map of 200 breakaways after 3000 here."""
    osc = ss.Oscillator(eta=1.0, M=1, N=1, u0=1.0)
    orb = ss.find_orbit(osc, period=1)
    assert -1 < orb.multiplier < -0.97
    with pytest.raises(ValueError, match="minimal period 1"):
        ss.find_orbit(osc, period=2)
    assert ss.stick_slip_map(osc, 200, transient=500).period == 1
    ds = ss.bifurcation(osc, "eta", [1.0], n=200, transient=500)
    assert int(ds.period[0]) == 1 and str(ds.motion.values[0]) == "periodic"
    six = ss.Oscillator(eta=1.9590484140233724, M=1, N=1)
    five = ss.find_orbit(six, period=5, transient=20000)
    assert -1 < five.multiplier < -0.97
    assert ss.stick_slip_map(six, 200, transient=3000).period == 5
    ds = ss.bifurcation(six, "eta", [six.eta], n=200, transient=3000)
    assert int(ds.period[0]) == 5 and str(ds.motion.values[0]) == "periodic"
