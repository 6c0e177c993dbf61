"""A fixed-seed sample of the n-DOF fuzz campaign (issue 22), and tests of its checker.

The full campaign is ``python -m verification.ndof_fuzz --n 10000 --seed 1``
(docs/verification.md).
"""

from types import SimpleNamespace

import numpy as np

import stickslip as ss
from verification.ndof_fuzz import (MISSED, SPURIOUS, STATE, TIME_TOL, check_system_run,
                                    ndof_campaign, ndof_case)


def test_fixed_seed_sample_has_no_missed_spurious_or_hung_case():
    s = ndof_campaign(150, seed=20261220, progress=False)
    assert s["checked"] == 150
    assert s["hangs"] == [] and s["errors"] == []
    assert s["n_failing"] == 0, s["failing"][:3]
    assert s["events"] > 1000                      # the sample exercises real switching
    assert {"slip-stick", "stick-slip", "reversal"} <= set(s["kinds"])
    assert s["max_time_error"] < TIME_TOL and s["max_state_error"] < 1e-10
    assert s["p99_time_error"] < 1e-11             # (the worst: near-tangential crossings)


def test_cases_are_reproducible_and_varied():
    a, b = ndof_case(5, 17), ndof_case(5, 17)
    np.testing.assert_array_equal(a.system.M, b.system.M)
    assert a.t0 == b.t0
    sizes = {(ndof_case(5, i).system.n, len(ndof_case(5, i).system.contacts))
             for i in range(60)}
    assert {n for n, _ in sizes} == {1, 2, 3, 4} and max(k for _, k in sizes) >= 3


def _run(i=3):
    c = ndof_case(1, i)
    tr = ss.simulate(c.system, c.t0 + 40.0, q0=c.q0, v0=c.v0, t0=c.t0, max_events=30)
    assert len(tr.events) >= 6
    return c.system, tr


def _doctored(tr, recs, keep):
    ev = tr.events
    events = SimpleNamespace(time=ev.time[keep], contact=ev.contact[keep])
    return SimpleNamespace(_segments=SimpleNamespace(rec=recs), final=tr.final,
                           events=events)


def test_the_checker_finds_a_missed_event():
    """The run with one event (and the segment it began) taken out: the segment before it
    goes on past its zero, which the checker sees."""
    s, tr = _run()
    assert check_system_run(s, tr).flags == 0
    recs = tr._segments.rec
    gone = recs[3][0]
    keep = tr.events.time != gone
    out = check_system_run(s, _doctored(tr, recs[:3] + recs[4:], keep))
    assert out.flags & MISSED and out.flags & STATE


def test_the_checker_finds_a_spurious_event():
    """An event moved off its zero (the segment after it starts from the state there)."""
    s, tr = _run()
    recs = list(tr._segments.rec)
    t_a, t_b = recs[2][0], recs[3][0]
    t_new = 0.5 * (t_a + t_b)
    q, v = tr(t_new)
    recs[3] = (t_new, *recs[3][1:2], q, v, recs[3][4])
    times = np.where(tr.events.time == t_b, t_new, tr.events.time)
    fake = _doctored(tr, recs, np.ones(len(times), bool))
    fake.events.time = times
    assert check_system_run(s, fake).flags & SPURIOUS
