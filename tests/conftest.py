import os
import signal

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

import stickslip as ss

# One BLAS thread, here and in every command a test starts.  The library's matrices are tiny
# (n <= 20), so a second thread only adds OpenBLAS's spin-waiting, which on a loaded 2-core
# machine competes with the work: the n-DOF continuation tests took 86 s with the default
# 2 threads at load 4, 31 s with one.  (numpy is already imported by pytest's plugins when
# this file runs, hence threadpoolctl here and the variable for the subprocesses.)
os.environ["OPENBLAS_NUM_THREADS"] = "1"
threadpool_limits(1, user_api="blas")

# A suite started with SIGINT ignored (nohup, a background job of a non-interactive shell)
# passes the ignoring on to every command it starts, and Python then keeps it: the Ctrl-C
# tests' commands would never see their signal.  A handler, unlike SIG_IGN, is not inherited.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session")
def paper_osc():
    """Fig. 4: M=3, N=5, eta=2.304, other parameters eq. (22)."""
    return ss.Oscillator(eta=2.304, M=3, N=5)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(autouse=True)
def _no_leaked_dask_scheduler():
    """A test must leave dask's global scheduler as it found it: a leaked
    ``scheduler="dask.distributed"`` (a failed ``distributed.Client``) sends every later
    ``.compute()`` of the session to a cluster that is not there, and the test that then
    hangs is far from the one that leaked it."""
    import sys
    before = _dask_scheduler(sys)
    yield
    after = _dask_scheduler(sys)
    assert after == before, f"this test changed dask's scheduler option: {before!r} -> {after!r}"


def _dask_scheduler(sys):
    if "dask" not in sys.modules:
        return None
    import dask
    return dask.config.get("scheduler", None)


@pytest.fixture(scope="session")
def quick_reproduction(tmp_path_factory):
    """``stickslip reproduce --quick`` run once for the session (test_reproduce's figures
    and report, test_reproduce_orbits' studies and proofs: the same run, computed once):
    (the output folder, the Reproduction that the command's reproduce() returned)."""
    import stickslip.face.reproduce as package
    from stickslip.face.cli import main
    out = tmp_path_factory.mktemp("repro")
    real, returned = package.reproduce, []

    def recording(*args, **kwargs):
        returned.append(real(*args, **kwargs))
        return returned[-1]
    with pytest.MonkeyPatch.context() as mp:     # the command imports reproduce when run
        mp.setattr(package, "reproduce", recording)
        assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    (rep,) = returned
    return out, rep
