"""Event times of the engine against the mpmath reference, event by event.

The motion is chaotic, so a whole trajectory cannot be compared for long.  Instead the
reference starts from the engine's event i (time, x, v, mode after it) and computes the next
event at 40 digits; that is compared with the engine's event i + 1.  Times are compared as
the engine holds them internally, tau = k T + r (T = 2 pi/omega exact in the reference), and as
the doubles that simulate() reports.

Tolerances: |dt| <= 1e-12 absolute for the internal times at any tau (the phase reduction
keeps the error at the level of r < T, ~1e-15), and for the reported doubles
|dt| <= 1e-12 + ulp(tau) (a double cannot do better than its rounding: ulp(1e7) = 1.9e-9).
"""

import numpy as np
import pytest
from reference import Reference  # tests/ is on sys.path (pytest prepend import mode)

import stickslip as ss
from stickslip.core import _runner as R
from stickslip._kernels.engine import EVENT, NO_FWD, abs_time, next_event, resolve_start
from stickslip._kernels.layout import PER_HI

KINDS = {1: "slip-stick", 2: "stick-slip", 3: "reversal"}
ABS_TOL = 1e-12


def engine_events(osc, t_end, x0=0.0, v0=None, t0=0.0, cap=200):
    """The engine's events up to t_end (at most cap) with their internal times (k, r),
    stepped with the same kernels as simulate()."""
    row = osc._row
    state = R.start_state(osc, x0, v0, t0)
    released = resolve_start(row, state)
    k, r, x, v = state[:4]
    mode = int(state[4])
    out = {f: [] for f in ("t", "x", "v", "kind", "mode", "k", "r")}

    def record(kind):
        for f, val in zip(out, (abs_time(k, r, row), x, v, kind, mode, k, r)):
            out[f].append(val)
    if released:
        record("stick-slip")
    k_end, r_end = R.split_time(row, t_end)
    fwd = NO_FWD
    while len(out["t"]) < cap:
        s_end = (k_end - k) * row[PER_HI] + (r_end - r)
        st, kind, k, r, x, v, mode, *_, fwd = next_event(row, k, r, x, v, mode, s_end, 0.0,
                                                         0.0, 0.0, R.MAX_STEPS, R.s_cap(osc),
                                                         fwd)
        if st != EVENT:
            break
        record(KINDS[int(kind)])
    return {f: np.array(val) if f != "kind" else val for f, val in out.items()}


def compare(osc, t_end, t0=0.0, x0=0.0, v0=None, max_events=40):
    """Max |dt| (internal, reported) and |dx| of engine events vs the reference, and the
    largest error in ulps of tau."""
    ref = Reference(osc)
    c = ref.ctx
    period = 2 * c.pi / ref.omega
    ev = engine_events(osc, t_end, x0, v0, t0, cap=max_events + 1)
    n = len(ev["t"])
    assert n >= min(max_events, 10), f"too few events ({n}) to compare"
    # the public API reports exactly these events
    api = ss.simulate(osc, t_end, x0=x0, v0=v0, t0=t0).events
    np.testing.assert_array_equal(api.time[:n], ev["t"])
    np.testing.assert_array_equal(api.x[:n], ev["x"])
    assert list(api.kind[:n]) == ev["kind"]
    tau = [c.mpf(float(k)) * period + c.mpf(float(r)) for k, r in zip(ev["k"], ev["r"])]
    xv = osc.xv
    # start state of each comparison: the start itself, then each engine event
    starts = [(c.mpf(t0), x0, xv if v0 is None else v0,
               0 if v0 is None or v0 == xv else int(np.sign(v0 - xv)))]
    starts += [(tau[i], ev["x"][i], ev["v"][i], int(ev["mode"][i])) for i in range(n - 1)]
    err_int = err_rep = err_x = err_ulp = 0.0
    for i, (ts, xs, vs, ms) in enumerate(starts):
        r = ref.next_event(ts, xs, vs, ms)
        assert r is not None, f"reference finds no event after event {i - 1}"
        assert r.kind == ev["kind"][i], f"event {i}: engine {ev['kind'][i]}, reference {r.kind}"
        assert r.mode == ev["mode"][i]
        d_int = abs(float(tau[i] - r.t))
        d_rep = abs(float(c.mpf(ev["t"][i]) - r.t))
        err_int = max(err_int, d_int)
        err_rep = max(err_rep, d_rep - float(np.spacing(ev["t"][i])))
        err_x = max(err_x, abs(float(r.x - ev["x"][i])) / (1 + abs(ev["x"][i])))
        err_ulp = max(err_ulp, d_int / float(np.spacing(ev["t"][i])))
    return err_int, err_rep, err_x, err_ulp


CASES = {
    "paper M=3 N=5 eta=2.304": (ss.Oscillator(eta=2.304, M=3, N=5), 150.0),
    "damped lam=0.1": (ss.Oscillator(eta=2.304, M=3, N=5, lam=0.1), 150.0),
    "M=9 N=1": (ss.Oscillator(eta=0.8, M=9, N=1), 150.0),
    "fast harmonic M=9 N=1 eta=2.304": (ss.Oscillator(eta=2.304, M=9, N=1), 150.0),
    "critical lam=2": (ss.Oscillator(eta=1.2, u0=3.0, lam=2.0), 120.0),
    "over-damped lam=2.5": (ss.Oscillator(eta=1.0, u0=3.0, lam=2.5), 120.0),
    "over-damped lam=3, M=2": (ss.Oscillator(eta=0.7, M=2, N=1, u0=6.0, lam=3.0), 120.0),
    "reversals u0=5": (ss.Oscillator(eta=2.5, M=3, N=5, u0=5.0), 80.0),
    "reversals only u0=4": (ss.Oscillator(eta=2.0, u0=4.0), 40.0),
    "general forcing with phases": (ss.Oscillator.general(
        0.7, amplitudes=(1.0, 0.5, 0.3), multiples=(1, 2, 5), phases=(0.3, -1.0, 2.0),
        lam=0.05, xfk=1.0, xfs=1.6, xv=0.8), 150.0),
}


@pytest.mark.parametrize("name", list(CASES))
def test_event_times_vs_reference(name):
    osc, t_end = CASES[name]
    err_int, err_rep, err_x, err_ulp = compare(osc, t_end)
    print(f"{name}: max |dt| {err_int:.2e} ({err_ulp:.1f} ulp(tau)), |dx| {err_x:.2e}")
    assert err_int <= ABS_TOL
    assert err_rep <= ABS_TOL
    assert err_x <= ABS_TOL


def test_reversal_cases_contain_every_kind():
    """The reversal case really exercises all three event kinds."""
    ev = engine_events(CASES["reversals u0=5"][0], 80.0)
    assert {"slip-stick", "stick-slip", "reversal"} <= set(ev["kind"])


@pytest.mark.parametrize("t0", [1e4, 1e4 + 0.37, 1e7, 1e7 + 2.5])
@pytest.mark.parametrize("name", ["paper M=3 N=5 eta=2.304", "general forcing with phases"])
def test_event_times_at_large_tau(name, t0):
    """Phase reduction: at tau ~ 1e7 the internal times are still good to 1e-12, and the
    reported doubles are within one ulp(tau) (+1e-12) of the exact event time."""
    osc = CASES[name][0]
    err_int, err_rep, err_x, err_ulp = compare(osc, t0 + 80.0, t0=t0, max_events=20)
    print(f"{name} t0={t0:g}: max |dt| {err_int:.2e} ({err_ulp:.3f} ulp(tau)), "
          f"|dx| {err_x:.2e}")
    assert err_int <= ABS_TOL
    assert err_rep <= ABS_TOL
    assert err_x <= ABS_TOL


def test_start_with_velocity_and_release():
    """A slipping start (v0 != xv) and a stuck start beyond the friction limit (released
    at t0, recorded as a stick-slip event at t0)."""
    osc = CASES["paper M=3 N=5 eta=2.304"][0]
    err_int, *_ = compare(osc, 60.0, x0=1.0, v0=-0.5, max_events=10)
    assert err_int <= ABS_TOL
    tr = ss.simulate(osc, 30.0, x0=-5.0)        # G = 5.5 > xfs: released at once
    assert tr.events.kind[0] == "stick-slip" and tr.events.time[0] == 0.0
    assert tr.events.mode[0] == 1
    err_int, *_ = compare(osc, 60.0, x0=-5.0, max_events=10)
    assert err_int <= ABS_TOL


# -- grazing: the switching function only just reaches (or just misses) zero ------------
def graze_tolerance(acc):
    """A near-tangent root is ill-conditioned: a rounding of a few ulps in the switching
    function (~4e-16 at unit scale) moves it by that over its slope."""
    return ABS_TOL + 2e-15 / abs(acc)


def test_slip_graze_vs_reference():
    """u0 = 0: after a breakaway the damped free oscillation brings x' back up to belt speed
    only for lam < lam*, where the velocity maximum touches x_v (a tangency).  lam* is located
    with the engine; on either side, down to 3e-15 from it, the reference (40 digits) must
    agree on whether the motion sticks again, and on when."""
    def sticks(lam):
        return ss.stick_slip_map(ss.Oscillator(u0=0.0, lam=lam), 2, transient=0) \
            .stop_reason is None
    lo, hi = 0.1, 0.3
    assert sticks(lo) and not sticks(hi)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if sticks(mid) else (lo, mid)
    for delta in (1e-6, 1e-9, 1e-11, 1e-13, 3e-15):
        for lam in (lo - delta, hi + delta):
            osc = ss.Oscillator(u0=0.0, lam=lam)
            ref = Reference(osc)
            t0 = ss.stick_slip_map(osc, 1, transient=0).t[0]
            x, v = ref.breakaway_state(t0, -1)
            r = ref.next_event(t0, x, v, -1, t_max=t0 + 30)
            tr = ss.simulate(osc, t0 + 30)
            if lam > hi:
                assert r is None and tr.stop_reason == "permanent slip", lam
                continue
            assert r is not None and r.kind == tr.events.kind[1] == "slip-stick", lam
            acc = ref.slip(t0, x, v, -1)(r.t)[2]
            assert abs(float(r.t) - tr.events.time[1]) <= graze_tolerance(float(acc)), lam


@pytest.mark.parametrize("delta", [1e-6, 1e-10, 1e-13, -1e-6, -1e-10, -1e-13])
def test_stick_graze_analytic(delta):
    """xv = 0, F = 2 u0 cos(tau): stuck at x0, G = -x0 + 2 u0 cos(tau) peaks at tau = 2 pi.
    With x0 = 2 u0 - xfs + delta the peak misses xfs by delta: delta > 0 is permanent stick
    (proved within one period); delta < 0 breaks away at cos(tau) = 1 - |delta|/(2 u0)."""
    u0, xfs = 0.25, 4.0
    osc = ss.Oscillator(u0=u0, xv=0.0, eta=1.0)
    x0 = 2 * u0 - xfs + delta
    ref = Reference(osc)
    c = ref.ctx
    tr = ss.simulate(osc, 10.0, x0=x0, t0=0.5)
    gap = c.mpf(x0) - (2 * u0 - xfs)          # the delta actually represented by x0
    if delta > 0:
        assert tr.stop_reason == "permanent stick" and len(tr.events) == 0
        return
    t_exact = 2 * c.pi - c.acos(1 + gap / (2 * u0))
    slope = 2 * u0 * c.sin(t_exact)
    assert list(tr.events.kind[:1]) == ["stick-slip"] and tr.events.mode[0] == 1
    assert abs(float(t_exact) - tr.events.time[0]) <= graze_tolerance(float(slope))
