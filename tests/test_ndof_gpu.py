"""Issue 22: the n-DOF batch (``final_states``) on the CUDA backend, tested where no GPU exists.

* semantics: numba's CUDA simulator runs the n-DOF batch kernel (``_kernels/cuda.ndof_batch``
  around ``ndof_loop.run_row``, the CPU batch's own row), in its own process with
  NUMBA_DISABLE_JIT=1 so that every device function runs as its Python source; event
  counts, stops and final states must match the CPU backend start by start;
* the modes: a GPU row cannot return to Python to build a mode, so every stuck set's mode
  is built first; a row that meets one that could not be built is not answered by the
  kernel (it stops with ROW_NEEDS_MODE, and ``simulate`` names the mode's error);
* no GPU: backend="cuda" raises, naming why, and computes nothing;
* on a GPU (skipped here): the GPU against the CPU over many starts;
* PTX: the kernel compiles for sm_90 (here, not beside the 1-DOF kernels in tests/test_gpu.py:
  the two compilations then run in different pytest workers).
"""

import importlib.util
import os
import re
import subprocess
import sys

import numpy as np
import pytest
from test_gpu import compile_ptx, no_gpu_reason
from test_ndof import TWO

from stickslip import System
from stickslip.core.backend import BackendUnavailable, cuda_unavailable
from stickslip.core.simulate_system import final_states
from stickslip.models import spring_block_chain

HAVE_NUMBA_CUDA = importlib.util.find_spec("numba_cuda") is not None
T_END = 12.0            # the simulator runs Python: a few events per start


def starts(system, rows, seed):
    """rows start states (q0, v0) of a system whose contacts act on one coordinate each:
    moving ones, and the first with every contact at its belt speed (a stuck start)."""
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(-1.0, 1.0, (rows, system.n))
    v0 = rng.uniform(-1.0, 1.5, (rows, system.n))
    v0[0] = system.belts
    return q0, v0


def cases():
    """A 2-DOF two-contact system (the issue's, forced) and a 3-block spring-block chain."""
    two, chain = System(**TWO), spring_block_chain(3, leaf=0.5, driver_speed=0.3)
    return {"two": (two, *starts(two, 3, 1)), "chain": (chain, *starts(chain, 3, 2))}


FIELDS = ("t", "q", "v", "events")


def _simulate(output: str) -> None:
    """Subprocess side: final_states(backend="cuda") on the simulator, every kernel as
    Python (so the same source as the CPU's, run by the simulator's threads)."""
    from numba import cuda
    from numba.core import config

    from stickslip._kernels import ndof_loop
    assert config.ENABLE_CUDASIM and config.DISABLE_JIT and cuda.is_available()
    assert not hasattr(ndof_loop.run_row, "py_func"), "run_row is compiled: not the source"
    out = {}
    for name, (s, q0, v0) in cases().items():
        fs = final_states(s, T_END, q0, v0, backend="cuda")
        out.update({f"{name}_{f}": getattr(fs, f) for f in FIELDS})
        out[f"{name}_stop"] = np.array([str(r) for r in fs.stop_reason])
    np.savez(output, **out)


@pytest.mark.skipif(not HAVE_NUMBA_CUDA, reason="numba-cuda is not installed "
                    "(pip install -e '.[ptx]')")
def test_simulator_matches_cpu_start_by_start(tmp_path):
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1", NUMBA_DISABLE_JIT="1")
    run = subprocess.run([sys.executable, __file__, str(tmp_path / "out.npz")], env=env,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    sim = np.load(tmp_path / "out.npz")
    for name, (s, q0, v0) in cases().items():
        cpu = final_states(s, T_END, q0, v0)
        assert cpu.events.sum() >= 2 * len(q0), name      # the starts do switch
        np.testing.assert_array_equal(sim[f"{name}_events"], cpu.events)
        np.testing.assert_array_equal(sim[f"{name}_stop"], [str(r) for r in cpu.stop_reason])
        np.testing.assert_array_equal(sim[f"{name}_t"], cpu.t)
        for f in ("q", "v"):
            np.testing.assert_allclose(sim[f"{name}_{f}"], getattr(cpu, f), rtol=0,
                                       atol=1e-12)


def test_real_gpu_matches_cpu():
    """On a GPU: 2000 starts of each case to t = 100 (tens of events each): the same event
    counts and stops, final states to 1e-8 (libdevice's exp, sin and cos are not glibc's,
    and the last bits grow along a run)."""
    why = "numba-cuda is not installed" if not HAVE_NUMBA_CUDA else cuda_unavailable()
    if why is not None:
        pytest.skip(f"needs a CUDA GPU: {why}")
    for name, (s, _, _) in cases().items():
        q0, v0 = starts(s, 2000, 3)
        cpu = final_states(s, 100.0, q0, v0)
        gpu = final_states(s, 100.0, q0, v0, backend="cuda")
        assert cpu.events.min() >= 5, name
        np.testing.assert_array_equal(gpu.events, cpu.events)
        assert gpu.stop_reason == cpu.stop_reason
        np.testing.assert_allclose(gpu.t, cpu.t, rtol=1e-12, atol=0)
        np.testing.assert_allclose(gpu.q, cpu.q, rtol=0, atol=1e-8)
        np.testing.assert_allclose(gpu.v, cpu.v, rtol=0, atol=1e-8)


def test_cuda_without_gpu_raises_and_computes_nothing(monkeypatch):
    why = no_gpu_reason()
    from stickslip.core import simulate_system as S
    built = []
    monkeypatch.setattr(S, "_all_modes", lambda s: built.append(s))
    s, q0, v0 = cases()["two"]
    with pytest.raises(BackendUnavailable, match="backend='cuda'") as err:
        final_states(s, 10.0, q0, v0, backend="cuda")
    assert why.split(" (")[0] in str(err.value) and "backend='cpu'" in str(err.value)
    assert built == []                        # refused before a mode was built


@pytest.mark.parametrize("bad", ["gpu", None])
def test_backend_must_be_known(bad):
    s, q0, v0 = cases()["two"]
    with pytest.raises(ValueError, match=r"backend must be one of 'cpu', 'cuda'"):
        final_states(s, 10.0, q0, v0, backend=bad)


def test_a_row_that_meets_an_unbuilt_mode_is_not_answered_by_the_kernel():
    """The batch kernel (the GPU's row, run here on the CPU) meets a stuck set whose mode
    is not in the table: the row stops with ROW_NEEDS_MODE, its outputs untouched, never a
    state computed without its mode."""
    from stickslip._kernels.ndof_loop import ROW_NEEDS_MODE, run_batch
    from stickslip.core._mode_table import ModeTable
    from stickslip.core._modes import ModeCache
    from stickslip.core.simulate_system import MAX_STEPS, _start_mode, _system_arrays
    s = System(**TWO)
    q0, v0 = starts(s, 3, 1)
    mode0 = [_start_mode(s, v) for v in v0]
    table = ModeTable(s)
    table.add(np.array([0, 0], np.int8), ModeCache(s))    # only the all-slip mode
    rows = len(q0)
    tf, qf, vf = np.full(rows, -7.0), np.full((rows, 2), -7.0), np.full((rows, 2), -7.0)
    nev, stop = np.zeros(rows, np.int64), np.zeros(rows, np.int64)
    run_batch(np.zeros(rows), q0, v0, np.array([m[1] for m in mode0]),
              np.array([m[0] for m in mode0], np.int8), 60.0, 10**6, MAX_STEPS,
              _system_arrays(s), table.arrays(0), tf, qf, vf, nev, stop)
    assert np.all(stop == ROW_NEEDS_MODE)            # each of them sticks somewhere
    assert np.all(tf == -7.0) and np.all(qf == -7.0) and np.all(vf == -7.0)


def test_ndof_batch_kernel_compiles_to_sm90():
    """The n-DOF batch kernel (``final_states(backend="cuda")``) is one entry holding the
    whole event loop of ``ndof_loop.run_row``: the complex exponentials of the closed forms
    (libdevice's sin/cos reduction), the search's and the resolution's loops."""
    text = compile_ptx("ndof")
    assert re.search(r"^\.target sm_90\b", text, re.M)
    entries = re.findall(r"^\.visible \.entry (\S+)\(", text, re.M)
    assert len(entries) == 1 and "ndof_batch" in entries[0]
    assert "__internal_trig_reduction_slowpathd" in text
    # the loops' branches and comparisons (after _locate's Newton from the search's point:
    # 472 and 1997; 500 and 1000 before, when _locate evaluated the bracket's two ends)
    assert text.count("bra.uni") > 300 and text.count("setp.") > 1000


if __name__ == "__main__":
    _simulate(sys.argv[1])
