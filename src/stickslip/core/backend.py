"""Where a batch of map rows runs: ``backend="cpu"`` (all cores, numba prange) or
``backend="cuda"`` (one GPU thread per row, numba-cuda).

Both run the same kernel source (``_kernels``; its CUDA build is ``_kernels/cuda.py``) and
fill the same arrays.  ``"cuda"`` needs numba-cuda (``pip install 'stickslip[gpu]'``) and a
CUDA GPU; without them it raises :class:`BackendUnavailable` before anything is computed.
It never falls back to the CPU.
"""

from __future__ import annotations

import importlib.util

BACKENDS = ("cpu", "cuda")


class BackendUnavailable(RuntimeError):
    """The backend asked for cannot run on this machine (the message says why)."""


def cuda_unavailable() -> str | None:
    """None where backend="cuda" can run here, else why not (also true under numba's CUDA
    simulator, NUMBA_ENABLE_CUDASIM=1, which runs the device code as Python)."""
    if importlib.util.find_spec("numba_cuda") is None:
        return "numba-cuda is not installed (pip install 'stickslip[gpu]')"
    from numba import cuda
    if not cuda.is_available():
        return ("no CUDA GPU is visible (numba.cuda.is_available() is False: no NVIDIA "
                "driver, or no device)")
    return None


def check_backend(backend, here: bool = True) -> str:
    """backend, checked: one of BACKENDS, and (here=True) able to run on this machine.
    here=False checks the name only: for work sent to other machines (a Dask cluster's GPU
    workers), each of which checks again before it computes."""
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise ValueError(f"backend must be one of {', '.join(map(repr, BACKENDS))}; "
                         f"got {backend!r}")
    if backend == "cuda" and here:
        why = cuda_unavailable()
        if why is not None:
            raise BackendUnavailable(f"backend='cuda' cannot run here: {why}. Nothing was "
                                     "computed; use backend='cpu' to run on the CPU.")
    return backend


def run_map_batch_cuda(*args) -> None:
    """``_kernels.engine.run_map_batch``'s arguments, run on the GPU (checked backend)."""
    from .._kernels import cuda          # imports numba-cuda: only when asked for
    cuda.run_map_batch(*args)


def run_ndof_batch_cuda(*args) -> None:
    """``_kernels.ndof_loop.run_batch``'s arguments (the n-DOF ``final_states`` batch), run
    on the GPU (checked backend)."""
    from .._kernels import cuda          # imports numba-cuda: only when asked for
    cuda.run_ndof_batch(*args)
