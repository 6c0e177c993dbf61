"""CUDA target (issue 15): the CPU kernels compiled as device functions, one GPU thread per row.

One source.  numba-cuda compiles every ``numba.njit`` dispatcher that a CUDA kernel calls as
a device function, from that dispatcher's own Python source and options, and so on down the
call tree.  ``engine.run_map_row`` and everything below it (``events``, ``closed_form``,
``layout``) is therefore the same code on both targets, and a change to an event bound
reaches both.  This module adds only the batch entry point (``batch``: a thread where the
CPU's ``run_map_batch`` has a ``prange`` iteration), its compile options and the host side.

Contraction.  NVVM by default fuses a*b + c into one fma, rounded once; the CPU build
rounds the product and the sum separately.  That changes last bits throughout the event
search, and a last bit can decide a graze.  The kernel is compiled with contraction off
(NVVM's ``-fma=0``), so every +, -, *, / and sqrt of the source rounds as on the CPU.  What
still differs: libdevice's sin, cos, exp, expm1, log, atan2 and hypot are not glibc's (both
within an ulp or two, not always the same ulp, and libdevice keeps its own fma inside),
so event times agree to rounding, not bit for bit.

Imported only for ``backend="cuda"`` (``core.backend``): the CPU package never needs
numba-cuda.
"""

import contextlib
import threading

import numpy as np
from numba import cuda
from numba.core import config

from .engine import MAX_BETWEEN, run_map_row
from .layout import FSUM, LAM, OMEGA, XFS

THREADS = 128          # threads per block
# resident blocks per multiprocessor for the queue: 214-216 registers a thread (ptxas,
# sm_90) leave room for two blocks of 128 threads in an SM's 64 Ki registers
QUEUE_BLOCKS_PER_SM = 2
_lock = threading.Lock()
_compiled = {}

_ARGS = ("float64[:, ::1], int64, int64, float64[:, ::1], float64[:, ::1], float64[:, ::1], "
         "float64[:, ::1], float64[:, ::1], float64[:, ::1], int64[::1], int64[::1], "
         "float64[::1], int64[::1]")
SIGNATURE = f"void({_ARGS}, int64, float64, int64, int64)"
QUEUE_SIGNATURE = f"void({_ARGS}, int64[::1], int64, float64, int64, int64)"


def batch(prms, n, transient, states, out_t, out_phi, out_x, out_dir, out_der, out_count,
          out_status, out_sumlog, order, max_steps, s_cap, max_events, max_between):
    """engine.run_map for row order[j] in thread j (arguments as ``engine.run_map_batch``)."""
    j = cuda.grid(1)
    if j < order.shape[0]:
        run_map_row(order[j], prms, n, transient, states, out_t, out_phi, out_x, out_dir,
                    out_der, out_count, out_status, out_sumlog, max_steps, s_cap, max_events,
                    max_between)


def batch_queue(prms, n, transient, states, out_t, out_phi, out_x, out_dir, out_der,
                out_count, out_status, out_sumlog, order, taken, max_steps, s_cap,
                max_events, max_between):
    """Divergence lever (unmeasured): persistent threads, as many as stay resident, each
    taking the next row order[j] from the shared counter taken[0] until none is left, so
    that a thread whose rows end early takes more instead of idling its warp's slot.  The
    loop ends: every turn takes a new j, and j only grows."""
    j = cuda.atomic.add(taken, 0, 1)
    while j < order.shape[0]:
        run_map_row(order[j], prms, n, transient, states, out_t, out_phi, out_x, out_dir,
                    out_der, out_count, out_status, out_sumlog, max_steps, s_cap, max_events,
                    max_between)
        j = cuda.atomic.add(taken, 0, 1)


KERNELS = {"batch": (batch, SIGNATURE), "queue": (batch_queue, QUEUE_SIGNATURE)}


@contextlib.contextmanager
def no_contraction():
    """Compile with NVVM's -fma=0 (see the module docstring).  numba-cuda passes no NVVM
    option but fastmath and opt through its API, so its call into NVVM is wrapped while a
    kernel of this module is compiled, under numba's (re-entrant) compiler lock: no other
    compilation runs meanwhile."""
    from numba.core.compiler_lock import global_compiler_lock
    from numba.cuda.cudadrv import nvvm
    plain = nvvm.compile_ir

    def compile_ir(llvmir, **options):
        if options.get("fastmath"):
            raise ValueError("fastmath=True would turn contraction back on")
        return plain(llvmir, **{**options, "fma": False})

    with global_compiler_lock:
        nvvm.compile_ir = compile_ir
        try:
            yield
        finally:
            nvvm.compile_ir = plain


@contextlib.contextmanager
def _target_cc(cc):
    """Let numba-cuda compile device functions for cc with no GPU present: it asks the
    driver for the current device only to learn its compute capability."""
    from numba.cuda import dispatcher

    class Target:
        compute_capability = cc

    found = dispatcher.get_current_device
    dispatcher.get_current_device = Target
    try:
        yield
    finally:
        dispatcher.get_current_device = found


def ptx(cc=(9, 0), contraction=False, kernel="batch") -> str:
    """PTX of a kernel of KERNELS for compute capability cc ((9, 0): sm_90, H100), compiled
    without a GPU.  Needs NVVM (PyPI's nvidia-nvvm and nvidia-cuda-nvrtc, or a CUDA toolkit)."""
    with contextlib.ExitStack() as stack:
        if not contraction:
            stack.enter_context(no_contraction())
        if not cuda.is_available():
            stack.enter_context(_target_cc(cc))
        text, _ = cuda.compile_ptx(*KERNELS[kernel], cc=cc)
    return text


def _kernel(name="batch"):
    """A kernel of KERNELS for the current device, compiled once per process."""
    func, signature = KERNELS[name]
    with _lock:
        if name not in _compiled:
            if config.ENABLE_CUDASIM:
                # the simulator runs device functions as their Python source, in threads;
                # the compiled CPU kernels cannot take its arrays
                if not config.DISABLE_JIT:
                    raise RuntimeError("numba's CUDA simulator needs NUMBA_DISABLE_JIT=1 as "
                                       "well for backend='cuda' (the kernels then run as "
                                       "Python, as the simulator runs device functions)")
                _compiled[name] = cuda.jit(signature)(func)
            else:
                # eager compilation builds the PTX here, which later launches reuse; with
                # LTO (numba-cuda's default where nvJitLink is installed) the launch would
                # compile the IR again, outside no_contraction: so no LTO
                with no_contraction():
                    _compiled[name] = cuda.jit(signature, lto=False)(func)
        return _compiled[name]


def motion_order(prms: np.ndarray) -> np.ndarray:
    """Divergence lever (issue 15, unmeasured): rows sorted by a cheap guess of their motion,
    so that a warp's 32 threads take similar branches (stick or slip, short or long events).
    The guess is the forcing's strength against the stick threshold, sum|a_k| / x_fs (weak
    forcing sticks long), then the damping and the base frequency.  The order never changes
    a row's numbers, only which thread computes it."""
    strength = prms[:, FSUM] / np.maximum(prms[:, XFS], np.finfo(float).tiny)
    return np.lexsort((prms[:, OMEGA], prms[:, LAM], strength)).astype(np.int64)


def run_map_batch(prms, n, transient, states, out_t, out_phi, out_x, out_dir, out_der,
                  out_count, out_status, out_sumlog, max_steps, s_cap, max_events,
                  max_between=MAX_BETWEEN, order=None, threads=THREADS, queue=False):
    """``engine.run_map_batch`` on the GPU: the same arguments, the same outputs filled in
    place (states, the orbit arrays, count, status, sum_log).  order: the rows in the order
    the threads take them (None: as given; see ``motion_order``); queue: persistent threads
    (``batch_queue``) instead of one thread per row; max_between: as engine.run_map."""
    m = prms.shape[0]
    if m == 0:
        return
    order = np.arange(m, dtype=np.int64) if order is None else np.ascontiguousarray(
        order, dtype=np.int64)
    host = [states, out_t, out_phi, out_x, out_dir, out_der, out_count, out_status, out_sumlog]
    dev = [cuda.to_device(a) for a in host]
    threads = max(1, min(threads, m))
    blocks = (m + threads - 1) // threads
    rows = [cuda.to_device(order)]
    if queue:
        sms = getattr(cuda.get_current_device(), "MULTIPROCESSOR_COUNT", 1)  # simulator: 1
        blocks = min(blocks, QUEUE_BLOCKS_PER_SM * sms)
        rows.append(cuda.to_device(np.zeros(1, np.int64)))
    _kernel("queue" if queue else "batch")[blocks, threads](
        cuda.to_device(prms), n, transient, *dev, *rows, max_steps, s_cap, max_events,
        max_between)
    for d, h in zip(dev, host):
        d.copy_to_host(h)
