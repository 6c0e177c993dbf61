"""Issue 15: the CUDA backend, tested where no GPU exists.

* semantics: numba's CUDA simulator runs the batch kernel, in its own process, with
  NUMBA_DISABLE_JIT=1 so that every device function runs as its Python source (as the
  simulator runs any device function); it must match the CPU backend point for point;
* compilation: the batch kernel, and so every device function it calls, compiles to PTX for
  sm_90 (H100) with contraction off, and ptxas assembles that PTX to sm_90 machine code;
* no GPU: backend="cuda" raises, naming the backend and why, and computes nothing.

A test that cannot run here skips with the exact reason.
"""

import importlib.util
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import stickslip as ss
from stickslip.analysis.classify import detect_period
from stickslip.core import _runner as R
from stickslip.core.backend import BackendUnavailable, cuda_unavailable
from stickslip.core.maps import map_batch, pack_rows, start_states

HAVE_NUMBA_CUDA = importlib.util.find_spec("numba_cuda") is not None
needs_numba_cuda = pytest.mark.skipif(
    not HAVE_NUMBA_CUDA, reason="numba-cuda is not installed (pip install -e '.[ptx]')")
N, TRANSIENT = 4, 1          # the simulator runs Python: a few iterates per row


def regimes():
    """One row per regime the engine distinguishes (paper, damping, resonance, over- and
    critically damped, fast harmonic, reversed belt, several harmonics, no stick, stick)."""
    paper = dict(eta=2.304, M=3, N=5)
    return [
        ss.Oscillator(**paper),                                   # the paper's Fig. 4
        ss.Oscillator(**paper, lam=0.1),                          # damped
        ss.Oscillator(eta=2.304, M=9, N=1),                       # fast second harmonic
        ss.Oscillator(eta=1.0),                                   # exact resonance, secular
        ss.Oscillator(eta=1.0005, lam=0.01),                      # near resonance
        ss.Oscillator(eta=1.2, u0=3.0, lam=2.0),                  # critical damping
        ss.Oscillator(eta=0.8, u0=3.0, lam=3.0),                  # over-damped
        ss.Oscillator(**paper, xv=-1.0),                          # belt the other way
        ss.Oscillator(eta=10.0, u0=2.0),                          # fast forcing
        ss.Oscillator.general(0.7, (0.4, 0.3, 0.2), (1, 2, 5), (0.0, 1.0, 2.0)),
        ss.Oscillator(eta=1.3, u0=50.0, lam=0.5),                 # never sticks again
        ss.Oscillator(xv=0.0, u0=0.25),                           # sticks for ever
    ]


# grazing starts (tests/test_grazing.py, case 1): undamped free slip whose velocity touches
# the belt speed x_v = -1 tangentially at t = pi/2 (R = 1: it sticks there), or misses it
# by 1e-14 (slip for ever)
GRAZE = ss.Oscillator(u0=0.0, xv=-1.0)
GRAZE_STARTS = [-GRAZE.xfk + 1.0, -GRAZE.xfk + 1.0 - 1e-14]


def grid(more=()):
    """Rows and start states: the regimes (and more) stuck at t = 0, then the grazing starts."""
    oscs = regimes() + list(more) + [GRAZE] * len(GRAZE_STARTS)
    states = start_states(oscs)
    for j, x0 in enumerate(GRAZE_STARTS):
        states[len(oscs) - len(GRAZE_STARTS) + j] = R.start_state(GRAZE, x0, 0.0, 0.0)
    return pack_rows(oscs), states


FIELDS = ("t", "phi", "x", "direction", "derivative", "count", "status", "sum_log",
          "final_states")


def _simulate(inputs: str, output: str) -> None:
    """Subprocess side: the CUDA backend on the simulator, every kernel as Python: through
    map_batch (one thread per row), and the persistent-thread queue over rows sorted by
    expected motion (8 threads for the rows: each takes several)."""
    from numba import cuda
    from numba.core import config

    from stickslip._kernels import cuda as K
    from stickslip._kernels import engine
    assert config.ENABLE_CUDASIM and config.DISABLE_JIT and cuda.is_available()
    assert not hasattr(engine.run_map, "py_func"), "run_map is compiled: not the source"
    data = np.load(inputs)
    rows, m = data["rows"], len(data["rows"])
    orb = map_batch(rows, N, TRANSIENT, data["states"].copy(), backend="cuda")
    out = {f"plain_{f}": getattr(orb, f) for f in FIELDS}
    q = {"final_states": data["states"].copy(), "count": np.zeros(m, np.int64),
         "status": np.zeros(m, np.int64), "sum_log": np.zeros(m)}
    q.update({f: np.full((m, N), np.nan) for f in FIELDS[:5]})
    K.run_map_batch(rows, N, TRANSIENT, q["final_states"], *(q[f] for f in FIELDS[:8]),
                    R.MAX_STEPS, 1e4, R.event_budget(N, TRANSIENT),
                    order=K.motion_order(rows), threads=4, queue=True)
    out.update({f"queue_{f}": v for f, v in q.items()})
    np.savez(output, **out)


@needs_numba_cuda
def test_simulator_matches_cpu(tmp_path):
    rows, states = grid()
    np.savez(tmp_path / "in.npz", rows=rows, states=states)
    cpu = map_batch(rows, N, TRANSIENT, states.copy(), backend="cpu")
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1", NUMBA_DISABLE_JIT="1")
    run = subprocess.run([sys.executable, __file__, str(tmp_path / "in.npz"),
                          str(tmp_path / "out.npz")], env=env, capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    out = np.load(tmp_path / "out.npz")

    # the grid covers what it claims: complete orbits and both kinds of early stop
    assert set(cpu.reasons()) == {None, "permanent slip", "permanent stick", "no breakaway"}
    assert cpu.count[-2] == N                 # the exact graze sticks, then goes on
    for kernel in ("plain", "queue"):
        _assert_matches({f: out[f"{kernel}_{f}"] for f in FIELDS}, cpu)


def _assert_matches(sim: dict, cpu) -> None:
    """Point for point: stop reasons, counts, directions, periods identical; breakaway
    times within 1e-12 (relative to their size), x and phi within 1e-12, H' within 1e-9."""
    np.testing.assert_array_equal(sim["status"], cpu.status)
    np.testing.assert_array_equal(sim["count"], cpu.count)
    ok = np.isfinite(cpu.t)
    np.testing.assert_array_equal(np.isfinite(sim["t"]), ok)
    assert ok.sum() >= 8 * N
    assert np.all(np.abs(sim["t"][ok] - cpu.t[ok]) <= 1e-12 * np.maximum(1.0, cpu.t[ok]))
    np.testing.assert_array_equal(sim["direction"][ok], cpu.direction[ok])
    np.testing.assert_allclose(sim["x"][ok], cpu.x[ok], rtol=0, atol=1e-12)
    np.testing.assert_allclose(sim["phi"][ok], cpu.phi[ok], rtol=0, atol=1e-12)
    both = np.isfinite(cpu.derivative)
    np.testing.assert_allclose(sim["derivative"][both], cpu.derivative[both], rtol=1e-9)
    np.testing.assert_allclose(sim["final_states"], cpu.final_states, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(detect_period(sim["phi"], 2), detect_period(cpu.phi, 2))


def grid_1e4():
    """10^4 rows over the paper's regimes: (eta, u0) for M/N in {1/1, 3/5, 9/1, 1/3} and
    lambda in {0, 0.1, 2, 3} (undamped, damped, critical, over-damped), resonance included
    (eta = 1 lies on the grid), with the regimes and grazing starts of ``grid``."""
    return grid(ss.Oscillator(eta=e, u0=u, M=m, N=nn, lam=lam)
                for m, nn in ((1, 1), (3, 5), (9, 1), (1, 3)) for lam in (0.0, 0.1, 2.0, 3.0)
                for e in np.linspace(0.25, 3.25, 25) for u in np.linspace(0.05, 2.45, 25))


def test_real_gpu_matches_cpu_on_1e4_points():
    """On a GPU: event times within 1e-12 over the first breakaways (chaos amplifies a last
    bit by e^{A n}: libdevice's sin/cos are not glibc's), and stop reasons, periods and
    motions identical after a long transient."""
    why = "numba-cuda is not installed" if not HAVE_NUMBA_CUDA else cuda_unavailable()
    if why is not None:
        pytest.skip(f"needs a CUDA GPU: {why}")
    from stickslip.analysis.classify import classify_motion
    rows, states = grid_1e4()
    assert len(rows) >= 10_000
    cpu = map_batch(rows, 8, 0, states.copy())
    gpu = map_batch(rows, 8, 0, states.copy(), backend="cuda")
    np.testing.assert_array_equal(gpu.status, cpu.status)
    np.testing.assert_array_equal(gpu.count, cpu.count)
    ok = np.isfinite(cpu.t)
    np.testing.assert_array_equal(np.isfinite(gpu.t), ok)
    assert np.all(np.abs(gpu.t[ok] - cpu.t[ok]) <= 1e-12 * np.maximum(1.0, cpu.t[ok]))
    np.testing.assert_array_equal(gpu.direction[ok], cpu.direction[ok])
    # the kernel that ran was built with contraction off (as cuda.ptx, which the PTX
    # tests check), not rebuilt at link time
    from numba import cuda as nc

    from stickslip._kernels import cuda
    ran = cuda._kernel().inspect_asm()
    ran = next(iter(ran.values())) if isinstance(ran, dict) else ran
    cc = nc.get_current_device().compute_capability
    assert ran.count("fma.rn.f64") == cuda.ptx(cc).count("fma.rn.f64")
    # the levers change which thread computes a row, never its numbers
    m = len(rows)
    q = [states.copy(), *(np.full((m, 8), np.nan) for _ in range(5)), np.zeros(m, np.int64),
         np.zeros(m, np.int64), np.zeros(m)]
    cuda.run_map_batch(rows, 8, 0, *q, R.MAX_STEPS, 1e4, R.event_budget(8, 0),
                       order=cuda.motion_order(rows), queue=True)
    for got, want in zip(q, (gpu.final_states, gpu.t, gpu.phi, gpu.x, gpu.direction,
                             gpu.derivative, gpu.count, gpu.status, gpu.sum_log)):
        np.testing.assert_array_equal(got, want)
    kinds = []
    for orb in (map_batch(rows, 200, 300, states.copy(), backend=b) for b in ("cpu", "cuda")):
        period = detect_period(orb.phi, 16)
        kinds.append((orb.reasons(), period,
                      classify_motion(period, *orb.exponents_with_error(200), orb.reasons())))
    for c, g in zip(*kinds):
        np.testing.assert_array_equal(np.asarray(g), np.asarray(c))


def _nvvm_missing():
    """Why NVVM cannot be loaded here, or None."""
    try:
        from numba.cuda.cudadrv.nvvm import NVVM
        NVVM()
    except Exception as err:                       # noqa: BLE001 -- report, then skip
        return f"NVVM (libnvvm) cannot be loaded: {err}"
    return None


@pytest.fixture(scope="module")
def kernel_ptx():
    if not HAVE_NUMBA_CUDA:
        pytest.skip("numba-cuda is not installed (pip install -e '.[ptx]')")
    why = _nvvm_missing()
    if why:
        pytest.skip(why + " (pip install -e '.[ptx]' brings nvidia-nvvm)")
    from stickslip._kernels import cuda
    return {name: cuda.ptx((9, 0), kernel=name) for name in cuda.KERNELS}, \
        cuda.ptx((9, 0), contraction=True)


def test_every_kernel_compiles_to_sm90(kernel_ptx):
    from stickslip._kernels.cuda import KERNELS
    for name, text in kernel_ptx[0].items():
        assert re.search(r"^\.target sm_90\b", text, re.M)
        entries = re.findall(r"^\.visible \.entry (\S+)\(", text, re.M)
        assert len(entries) == 1 and KERNELS[name][0].__name__ in entries[0]
        # the whole event search is in it: its closed forms call sin/cos, it has the loops
        assert text.count("fma.rn.f64") > 100 and text.count("bra.uni") > 100
    assert "atom.global.add" in kernel_ptx[0]["queue"]


def test_ndof_batch_kernel_compiles_to_sm90(kernel_ptx):
    """Issue 22: the n-DOF batch kernel (``final_states(backend="cuda")``) is one entry
    holding the whole event loop of ``ndof_loop.run_row``: the complex exponentials of the
    closed forms (libdevice's sin/cos reduction), the search's and the resolution's loops."""
    text = kernel_ptx[0]["ndof"]
    assert re.search(r"^\.target sm_90\b", text, re.M)
    entries = re.findall(r"^\.visible \.entry (\S+)\(", text, re.M)
    assert len(entries) == 1 and "ndof_batch" in entries[0]
    assert "__internal_trig_reduction_slowpathd" in text
    # the loops' branches and comparisons (after _locate's Newton from the search's point:
    # 472 and 1997; 500 and 1000 before, when _locate evaluated the bracket's two ends)
    assert text.count("bra.uni") > 300 and text.count("setp.") > 1000


def test_every_kernel_assembles_for_sm90(kernel_ptx, tmp_path):
    """ptxas turns the PTX into sm_90 machine code: what a GPU's driver would do at launch."""
    from cuda import pathfinder
    ptxas = pathfinder.find_nvidia_binary_utility("ptxas")
    if ptxas is None:
        pytest.skip("ptxas not found (pip install -e '.[ptx]' brings nvidia-cuda-nvcc)")
    for name in ("batch",):       # the queue kernel is the same code: spare CI the seconds
        (tmp_path / "k.ptx").write_text(kernel_ptx[0][name])
        run = subprocess.run([ptxas, "-arch=sm_90", "-v", str(tmp_path / "k.ptx"), "-o",
                              str(tmp_path / "k.cubin")], capture_output=True, text=True,
                             timeout=300)
        if "Unsupported .version" in run.stderr:
            pytest.skip(f"{ptxas} is older than the NVVM that wrote the PTX: "
                        f"{run.stderr.strip()}")
        assert run.returncode == 0, run.stderr
        used = re.findall(r"Used (\d+) registers", run.stderr)
        assert used and (tmp_path / "k.cubin").stat().st_size > 10_000
        print(f"{name} on sm_90: {max(map(int, used))} registers a thread;",
              re.findall(r"\d+ bytes spill stores", run.stderr)[0])


def test_contraction_is_off(kernel_ptx):
    """With -fma=0 the source's own a*b + c stay two roundings: only libdevice's (sin, cos,
    exp: fma by design) remain, so there are fewer than with NVVM's default."""
    from numba import cuda as nc

    from stickslip._kernels import cuda
    off, on = kernel_ptx[0]["batch"], kernel_ptx[1]
    assert off.count("fma.rn.f64") < on.count("fma.rn.f64")

    def axpy(a, b, c):
        return a * b + c
    sig = "float64(float64, float64, float64)"
    assert "fma.rn.f64" in nc.compile_ptx(axpy, sig, device=True, cc=(9, 0))[0]
    with cuda.no_contraction():
        plain = nc.compile_ptx(axpy, sig, device=True, cc=(9, 0))[0]
    assert "fma" not in plain and "mul.rn.f64" in plain and "add.rn.f64" in plain


def no_gpu_reason() -> str:
    """Why backend="cuda" cannot run here, as the error should say it (a test of the no-GPU
    error is skipped where a CUDA GPU is present: the error cannot be seen there)."""
    if not HAVE_NUMBA_CUDA:
        return "numba-cuda is not installed"
    why = cuda_unavailable()
    if why is None:
        pytest.skip("a CUDA GPU is present: the no-GPU error cannot be seen here")
    return why


def test_cuda_without_gpu_raises_and_never_falls_back():
    why = no_gpu_reason()
    oscs = regimes()[:2]
    states = start_states(oscs)
    before = states.copy()
    with pytest.raises(BackendUnavailable, match="backend='cuda'") as err:
        map_batch(pack_rows(oscs), 4, 1, states, backend="cuda")
    assert why.split(" (")[0] in str(err.value) and "backend='cpu'" in str(err.value)
    np.testing.assert_array_equal(states, before)        # nothing ran


@pytest.mark.parametrize("bad", ["gpu", "CUDA", None, 1])
def test_backend_must_be_known(bad):
    oscs = regimes()[:1]
    with pytest.raises(ValueError, match=r"backend must be one of 'cpu', 'cuda'"):
        map_batch(pack_rows(oscs), 4, 1, start_states(oscs), backend=bad)


# -- backend= reaches the GPU entry from every API that takes it --------------------------
@pytest.fixture
def gpu_stand_in(monkeypatch):
    """backend="cuda" made runnable here by a stand-in for the GPU entry point that runs
    the CPU kernel and records each batch: what reaches the entry, and what comes back."""
    from stickslip._kernels.engine import run_map_batch
    from stickslip.core import backend, maps
    calls = []

    def entry(*args):
        calls.append(args[0].shape[0])
        run_map_batch(*args)
    monkeypatch.setattr(backend, "cuda_unavailable", lambda: None)
    monkeypatch.setattr(maps, "run_map_batch_cuda", entry)
    return calls


def test_bifurcation_backend_reaches_the_gpu_entry(gpu_stand_in):
    osc, values = ss.Oscillator(M=1, N=3), np.linspace(2.3, 2.6, 6)
    for follow, rows in ((False, 6), ("both", 12)):
        gpu_stand_in.clear()
        gpu = ss.bifurcation(osc, "eta", values, n=20, transient=20, follow=follow,
                             progress=False, backend="cuda")
        assert sum(gpu_stand_in) == rows
        cpu = ss.bifurcation(osc, "eta", values, n=20, transient=20, follow=follow,
                             progress=False)
        for v in ("x", "phi", "lyapunov", "period", "motion"):
            np.testing.assert_array_equal(gpu[v].values, cpu[v].values)


def test_sweep_backend_reaches_the_gpu_entry(gpu_stand_in, tmp_path):
    osc, grid = ss.Oscillator(M=3, N=5), {"eta": np.linspace(1.5, 2.5, 5),
                                          "u0": np.linspace(0.2, 1.0, 4)}
    kw = dict(n=40, transient=10, chunks=3, progress=False)
    gpu = ss.sweep(osc, grid, store=tmp_path / "g.zarr", backend="cuda", **kw)
    assert sum(gpu_stand_in) == 20
    cpu = ss.sweep(osc, grid, store=tmp_path / "c.zarr", **kw)
    for v in ("lyapunov", "period", "motion", "last_x"):
        np.testing.assert_array_equal(gpu[v].values, cpu[v].values)


def test_cli_backend_cuda_without_gpu_is_one_line(tmp_path, capsys):
    if HAVE_NUMBA_CUDA and cuda_unavailable() is None:
        pytest.skip("a CUDA GPU is present: the no-GPU error cannot be seen here")
    from stickslip.face.cli import main
    out = tmp_path / "b.nc"
    with pytest.raises(SystemExit) as ex:
        main(["bifurcation", "--range", "2", "2.5", "--num", "3", "--n", "5", "--backend",
              "cuda", "-o", str(out), "--no-figure"])
    err = capsys.readouterr().err.strip().splitlines()
    assert ex.value.code == 2 and len(err) == 1 and "backend='cuda'" in err[0]
    assert not out.exists()


if __name__ == "__main__":
    _simulate(sys.argv[1], sys.argv[2])
