"""The n-DOF entry points run with one BLAS thread and give the user's limit back
(``core/blas.py``): inside a System simulate, final_states, find_orbit, continuation and
lyapunov_spectrum every BLAS reports one thread, the limit the caller set is back after the
call (also after an exception or Ctrl-C), and the results are bit for bit those of a run
without the limit.

tests/conftest.py holds the whole test process to one BLAS thread, so each test first
raises the limit to 2 (``threadpool_limits(2)``): without the decorator the code inside
the call would see 2.
"""

import numpy as np
import pytest
from test_ndof import TWO
from test_ndof_continuation import HYST
from threadpoolctl import threadpool_info, threadpool_limits

import stickslip.analysis.orbits.system_continuation as sc
import stickslip.analysis.orbits.system_orbit as so
import stickslip.core.blas as blas
import stickslip.core.simulate_system as ssm
from stickslip import System, continuation, find_orbit, lyapunov_spectrum, simulate
from stickslip.analysis.system_map import stroboscopic_map
from stickslip.core.blas import one_blas_thread


def _threads() -> list:
    """Every loaded BLAS's thread limit, as threadpoolctl reports it."""
    return sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})


@pytest.fixture(scope="module")
def two():
    return System(**TWO)


@pytest.fixture(scope="module")
def hyst_orbit():
    near = stroboscopic_map(HYST.system, [0.0], [0.5], periods=40)
    return find_orbit(HYST.system, q0=near.q, v0=near.v)


def _simulate(two, _):
    return simulate(two, 20.0, q0=[0.1, -0.2], v0=[0.3, 0.5])


def _final_states(two, _):
    return ssm.final_states(two, 20.0, [[0.1, -0.2], [0.0, 0.1]])


def _find_orbit(_, orb):
    return find_orbit(HYST.system, q0=orb.q, v0=orb.v)


def _continuation(_, orb):
    return continuation(orb, "contacts[0].belt", (0.98, 1.0), ds_max=0.1, max_points=3)


def _spectrum(two, _):
    return lyapunov_spectrum(two, n=5, transient=2)


# (entry point, the module or class and the name of what it calls inside, outside simulate
# where there is such a step: the decorator of simulate alone would not cover it)
ENTRIES = [(_simulate, ssm, "_run"), (_final_states, ssm, "_all_modes"),
           (_find_orbit, so, "newton_fixed_point"), (_continuation, sc.SystemBranch, "tangent"),
           (_spectrum, ssm.SystemTrajectory, "tangent_pieces")]
IDS = ["simulate", "final_states", "find_orbit", "continuation", "lyapunov_spectrum"]


def _recording(monkeypatch, owner, name, seen, error=None):
    """Wrap owner.name: it records the BLAS thread limits each time it is called (then
    raises ``error``, if given)."""
    real = getattr(owner, name)

    def recorded(*args, **kwargs):
        seen.append(_threads())
        if error is not None:
            raise error
        return real(*args, **kwargs)
    monkeypatch.setattr(owner, name, recorded)


@pytest.mark.parametrize("entry, owner, name", ENTRIES, ids=IDS)
def test_entry_point_runs_with_one_blas_thread(monkeypatch, two, hyst_orbit, entry, owner,
                                               name):
    seen = []
    _recording(monkeypatch, owner, name, seen)
    with threadpool_limits(2, user_api="blas"):
        assert _threads() == [2]
        entry(two, hyst_orbit)
        assert _threads() == [2]              # the caller's limit is back
    assert seen and all(s == [1] for s in seen), seen


@pytest.mark.parametrize("error", [RuntimeError("boom"), KeyboardInterrupt()],
                         ids=["exception", "ctrl-c"])
def test_limit_restored_after_an_exception(monkeypatch, two, error):
    seen = []
    _recording(monkeypatch, ssm, "_run", seen, error)
    with threadpool_limits(2, user_api="blas"):
        with pytest.raises(type(error)):
            _simulate(two, None)
        assert _threads() == [2]
    assert seen == [[1]]


def test_nested_calls_keep_one_thread_until_the_outermost_returns():
    seen = []

    @one_blas_thread
    def inner():
        seen.append(_threads())

    @one_blas_thread
    def outer():
        inner()
        seen.append(_threads())       # after the inner call: still one thread
    with threadpool_limits(2, user_api="blas"):
        outer()
        assert _threads() == [2]
    assert seen == [[1], [1]]


def test_one_thread_already_changes_nothing(monkeypatch):
    """Where every BLAS already has one thread the decorator sets nothing."""
    calls = []
    for lib in blas._libraries():
        monkeypatch.setattr(lib, "set_num_threads", lambda n, _s=lib.set_num_threads:
                            (calls.append(n), _s(n)))
    with threadpool_limits(1, user_api="blas"):
        one_blas_thread(lambda: None)()
    assert calls == []


def _unlimited(monkeypatch):
    """The library with the decorator switched off: BLAS keeps the caller's 2 threads."""
    monkeypatch.setattr(blas, "_limit", lambda: [])


def test_results_bit_identical_with_and_without_the_limit(monkeypatch, two, hyst_orbit):
    """Event times and states of a System simulate, and a continuation's values, with one
    BLAS thread (the decorator) and with two (the decorator off) are equal bit for bit."""
    with threadpool_limits(2, user_api="blas"):
        tr1 = simulate(two, 300.0, q0=[0.1, -0.2], v0=[0.3, 0.5])
        br1 = _continuation(None, hyst_orbit)
        with monkeypatch.context() as mp:
            _unlimited(mp)
            seen = []
            _recording(mp, ssm, "_run", seen)
            tr2 = simulate(two, 300.0, q0=[0.1, -0.2], v0=[0.3, 0.5])
            br2 = _continuation(None, hyst_orbit)
    assert seen and all(s == [2] for s in seen)      # the second runs really had two
    assert len(tr1.events.time) > 50
    np.testing.assert_array_equal(tr1.events.time, tr2.events.time)
    np.testing.assert_array_equal(tr1.events.q, tr2.events.q)
    assert sorted(br1.data_vars) == sorted(br2.data_vars)
    for k in br1.data_vars:
        np.testing.assert_array_equal(br1[k].values, br2[k].values)
