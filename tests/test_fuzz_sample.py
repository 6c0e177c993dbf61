"""A fixed-seed sample of the fuzz campaign (issue 6), and tests of the checker itself.

The full campaign is ``python -m verification.fuzz --n 100000 --seed 1`` (docs/verification.md).
"""

import dataclasses
import math

import mpmath
import numpy as np
import pytest

import stickslip as ss
from reference import Reference
from verification import checker as C
from verification.cases import case
from verification.fuzz import campaign, run_case


def test_fixed_seed_sample_has_no_missed_spurious_or_hung_case():
    s = campaign(300, seed=20261213, case_timeout=60.0, progress=False)
    assert s["checked"] == 300
    assert s["hangs"] == [] and s["errors"] == []
    assert s["n_failing"] == 0, s["failing"][:3]
    assert s["events"] > 1000                      # the sample exercises real switching
    assert {"slip-stick", "stick-slip", "reversal"} <= set(s["kinds"])
    assert s["max_time_error"] < 1e-11


def test_cases_are_reproducible():
    a, b = case(5, 17), case(5, 17)
    assert a.osc == b.osc and (a.x0, a.v0, a.t0) == (b.x0, b.v0, b.t0)
    assert case(5, 18).osc != a.osc


# ---------------------------------------------------------------- the checker can fail
def _events(traj, keep):
    ev = traj.events
    return dataclasses.replace(traj, events=ss.Events(
        time=ev.time[keep], x=ev.x[keep], v=ev.v[keep], kind=ev.kind[keep],
        mode=ev.mode[keep]))


@pytest.fixture(scope="module")
def paper_run():
    osc = ss.Oscillator(eta=2.304, M=3, N=5)
    traj = ss.simulate(osc, 60.0)
    assert len(traj.events) > 10
    return osc, traj


def test_checker_passes_the_true_events(paper_run):
    osc, traj = paper_run
    assert C.check_run(osc, traj).ok


def test_checker_finds_a_removed_event(paper_run):
    osc, traj = paper_run
    n = len(traj.events)
    for drop in (3, 4, 5):                    # drop one event and the two after it
        keep = np.array([i for i in range(n) if i not in (drop, drop + 1, drop + 2)])
        # the next segment then runs through the switch the engine found
        res = C.check_run(osc, _events(traj, keep))
        assert res.flags & (C.MISSED | C.SPURIOUS | C.BAD_STATE | C.WRONG_KIND), drop


def test_checker_finds_a_shifted_event_time(paper_run):
    osc, traj = paper_run
    ev = traj.events
    t = ev.time.copy()
    t[4] += 1e-7
    bad = dataclasses.replace(traj, events=dataclasses.replace(ev, time=t))
    assert C.check_run(osc, bad).flags & (C.SPURIOUS | C.BAD_STATE)


def test_checker_finds_a_wrong_kind(paper_run):
    osc, traj = paper_run
    ev = traj.events
    i = int(np.nonzero(ev.kind == "slip-stick")[0][1])
    kind = ev.kind.copy()
    kind[i] = "reversal"
    bad = dataclasses.replace(traj, events=dataclasses.replace(ev, kind=kind))
    assert C.check_run(osc, bad).flags & C.WRONG_KIND


def test_checker_proves_a_hidden_double_crossing():
    """Two roots 1e-3 apart inside one coarse step: a sign check at step ends misses them,
    the checker's bound does not."""
    osc = ss.Oscillator(u0=0.0, xv=-1.0)           # lam = 0, free: v = -R sin t
    amps, oms, psis = C.forcing_arrays(osc)
    R = 1.0 + 1e-7                                   # v dips 1e-7 below x_v for ~1e-3.5
    fl, *_ = C.check_slip(0.0, osc.xfk, osc.xv, amps, oms, psis, 1.0, 0.0, -osc.xfk + R,
                          0.0, 3.0, False, False)
    assert fl & C.MISSED
    fl, *_ = C.check_slip(0.0, osc.xfk, osc.xv, amps, oms, psis, 1.0, 0.0,
                          -osc.xfk + 1.0 - 1e-7, 0.0, 3.0, False, False)
    assert fl == C.OK


# ------------------------------------------- the checker's own closed form vs mpmath
@pytest.mark.parametrize("lam, eta, amps, mults", [
    (0.0, 2.304, (0.25, 0.25), (5, 3)),             # the paper, undamped
    (0.0, 1.0, (0.5,), (1,)),                       # exact resonance: secular growth
    (2.0, 0.7, (1.0, 0.3), (1, 4)),                 # critical damping
    (4.5, 3.0, (2.0, 0.1, 0.7), (1, 2, 6)),         # over-damped
    (0.3, 1.0 + 1e-9, (0.8,), (1,)),                # near resonance
])
def test_checker_slip_state_matches_mpmath(lam, eta, amps, mults):
    osc = ss.Oscillator.general(eta, amps, mults, (0.3,) * len(amps), lam=lam, xfk=1.1,
                                xfs=2.0, xv=0.4)
    a, o, p = C.forcing_arrays(osc)
    ref = Reference(osc)
    t0, x0, v0, sig = 1.7, 0.3, -1.2, -1.0
    state = ref.slip(mpmath.mpf(t0), mpmath.mpf(x0), mpmath.mpf(v0), -1)
    for t1 in (1.7 + 0.01, 3.0, 9.5, 25.0):
        fl, x1, v1, *_ = C.check_slip(lam, osc.xfk, osc.xv, a, o, p, sig, t0, x0, v0, t1,
                                      False, False)
        xr, vr, _ = state(mpmath.mpf(t1))
        scale = 1 + abs(float(xr)) + abs(float(vr))
        assert abs(x1 - float(xr)) < 1e-12 * scale and abs(v1 - float(vr)) < 1e-12 * scale


def test_run_case_reports_time_and_state_errors():
    r = run_case(case(1, 0))
    assert r["flags"] == 0 and math.isfinite(r["time_error"]) and r["time_error"] < 1e-11


def _hangs_on_case_2(c, events, horizon):
    if c.index == 2:
        import time
        time.sleep(3600)                              # a hang (killed by the watchdog)
    return run_case(c, events, horizon)


def test_watchdog_records_a_hang_and_goes_on():
    s = campaign(5, seed=3, case_timeout=3.0, progress=False, runner=_hangs_on_case_2)
    assert s["hangs"] == [2]
    assert sorted(r["index"] for r in s["failing"]) == [] and s["checked"] == 4
