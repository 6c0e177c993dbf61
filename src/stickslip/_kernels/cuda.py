"""CUDA target (issue 15): the CPU kernels compiled as device functions, one GPU thread per row.

One source.  numba-cuda compiles every ``numba.njit`` dispatcher that a CUDA kernel calls as
a device function, from that dispatcher's own Python source and options, and so on down the
call tree.  ``engine.run_map_row`` and everything below it (``events``, ``closed_form``,
``layout``) is therefore the same code on both targets, and a change to an event bound
reaches both.  This module adds only the batch entry points (``batch``: a thread where the
CPU's ``run_map_batch`` has a ``prange`` iteration; ``ndof_batch``, below), their compile
options and the host side.

The n-DOF batch (issue 22).  ``ndof_batch`` runs ``ndof_loop.run_row``, the function that
runs one start in the CPU's ``ndof_loop.run_batch``, in one thread per start.  Everything
below it is the CPU's source, written so that CUDA can compile it: no allocation (each
row's scratch is cut by ``ndof_loop.carve`` from buffers the host allocates, one entry per
thread), no reshape (a mode's matrix is read flat, scratch matrices are rows of matrix
buffers), no np.dot and no np.exp of a complex (an index-order sum, and cmath.exp, which is
what numba compiles np.exp of a complex to on the CPU).  A thread cannot return to Python
to build a mode: the host builds every stuck set's mode first, and a row that meets one
not built stops with ``ndof_loop.ROW_NEEDS_MODE``.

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
from .ndof_loop import batch_records, row_sizes, row_widths, run_row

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


NDOF_SIGNATURE = (
    "void(float64[::1], float64[:, ::1], float64[:, ::1], float64[:, ::1], int8[:, ::1], "
    "float64, int64, int64, "                                   # t_end, max_events, steps
    "float64[:, ::1], float64[::1], float64[::1], float64[::1], float64[::1], float64[::1], "
    "float64[::1], int64[::1], "                                # the system (sysa)
    "float64[:, ::1], complex128[:, ::1], int8[:, ::1], int64[::1], int64[::1], "
    "float64[::1], float64[::1], int64[::1], int64, "           # the mode table (tab)
    "float64[::1], float64[:, ::1], float64[:, ::1], int64[::1], int64[::1], "  # outputs
    "float64[:, ::1], complex128[:, ::1], int64[:, ::1], int8[:, ::1], "   # flat scratch
    "float64[:, :, ::1], float64[:, :, ::1], int8[:, :, ::1], float64[:, :, ::1], "
    "complex128[:, :, ::1], complex128[:, :, ::1], int64, int64)")   # matrix scratch
NDOF_SCRATCH = (np.float64, np.complex128, np.int64, np.int8, np.float64, np.float64, np.int8,
                np.float64, np.complex128, np.complex128)   # ndof_loop.carve's buffers
NDOF_SCRATCH_BYTES = 1 << 30     # the n-DOF rows' scratch of one launch, at most


def ndof_batch(t0s, q0s, v0s, sig0, stuck0, t_end, max_events, max_steps, D, belts, static,
               kinetic, amp, freq, phase, hdof, ftab, ctab, slot_stuck, slot_k, slot_modal,
               slot_mu, slot_window, slot_used, nslots, tf, qf, vf, nev, stop, fb, cb, ib,
               bb, fn, fc, bc, fm, cm, ch, cap, first):
    """ndof_loop.run_row for row first + j in thread j, its scratch entry j of fb ... ch
    (the arguments of ``ndof_loop.run_batch``, its tuples sysa and tab spelt out: a kernel
    takes arrays and numbers)."""
    j = cuda.grid(1)
    r = first + j
    if j < fb.shape[0] and r < q0s.shape[0]:
        run_row(r, t0s, q0s, v0s, sig0, stuck0, t_end, max_events, max_steps,
                (D, belts, static, kinetic, amp, freq, phase, hdof),
                (ftab, ctab, slot_stuck, slot_k, slot_modal, slot_mu, slot_window,
                 slot_used, nslots, 0), tf, qf, vf, nev, stop, fb[j], cb[j], ib[j], bb[j],
                fn[j], fc[j], bc[j], fm[j], cm[j], ch[j], cap)


KERNELS = {"batch": (batch, SIGNATURE), "queue": (batch_queue, QUEUE_SIGNATURE),
           "ndof": (ndof_batch, NDOF_SIGNATURE)}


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


def run_ndof_batch(t0s, q0s, v0s, sig0, stuck0, t_end, max_events, max_steps, sysa, tab,
                   tf, qf, vf, nev, stop, threads=THREADS):
    """``ndof_loop.run_batch`` on the GPU: the same arguments, the same outputs (tf, qf, vf,
    nev, stop) filled in place; one thread per row, launched in chunks whose scratch
    (``ndof_loop.row_sizes`` a row) stays within NDOF_SCRATCH_BYTES.  The table's
    last-use marks are not copied back (only the CPU's table drops modes)."""
    rows, n = q0s.shape
    if rows == 0:
        return
    nc, nh = stuck0.shape[1], sysa[5].size
    cap = batch_records(nc)
    sizes, widths = row_sizes(n, nc, nh, cap), row_widths(n, nc, nh)
    shapes = [(max(size, 1),) for size in sizes[:4]]
    shapes += [(max(size, 1), w) for size, w in zip(sizes[4:], widths)]
    per_row = sum(np.dtype(t).itemsize * int(np.prod(sh)) for t, sh in zip(NDOF_SCRATCH,
                                                                             shapes))
    chunk = max(1, min(rows, NDOF_SCRATCH_BYTES // per_row))
    scratch = [cuda.device_array((chunk,) + sh, t) for t, sh in zip(NDOF_SCRATCH, shapes)]
    c = np.ascontiguousarray
    inputs = [cuda.to_device(c(a)) for a in (t0s, q0s, v0s, sig0, stuck0)]
    system = [cuda.to_device(c(a)) for a in sysa]
    table = [cuda.to_device(c(a)) for a in tab[:8]]
    host = [tf, qf, vf, nev, stop]
    dev = [cuda.to_device(a) for a in host]
    threads = max(1, min(threads, chunk))
    kernel = _kernel("ndof")
    for first in range(0, rows, chunk):
        kernel[(chunk + threads - 1) // threads, threads](
            *inputs, float(t_end), int(max_events), int(max_steps), *system, *table,
            int(tab[8]), *dev, *scratch, cap, first)
    for d, h in zip(dev, host):
        d.copy_to_host(h)
