"""How a kernel module is compiled: the n-DOF engine's loops kept scalar and rolled.

The n-DOF loops run over a mode's switching functions, free coordinates and harmonics: one
to a few iterations each (a one-mass System: one function, two eigenvalues, two harmonics).
Numba has LLVM vectorize, interleave and unroll every loop: each gets a vector copy, run-time
checks, unrolled copies and remainder loops, code that such short loops never run but that
crowds the registers of ``ndof_loop._loop`` (the search, the root location and the mode
resolution are inlined into it).  Compiled afresh (``benchmarks/ndof_code_shape.py``) the loop
is 25 955 instructions as Numba compiles it, 22 765 without the vectorizer and 11 256 without
the unroller and interleaver too; a one-mass System's event then costs 0.71-0.72x, a 5-block
chain 0.85x, a 10-block one the same within the noise (the same process, the compilations
alternated: ``docs/benchmarks.md``).  The results
are bit for bit the same: without fast-math LLVM reorders no floating-point operation, so no
sum changes its order.  The 1-DOF engine's kernels, straight-line code, were measured no
faster this way and are compiled as Numba does.

Numba has no per-function switch.  The vectorizer is read from ``numba.core.config`` each
time a function is optimised, and the pipeline's options are made by
``numba.core.codegen.create_pass_builder``; ``compile_scalar`` wraps each dispatcher's
``compile`` (the one entry for a new signature, a cache load included) to set both for that
compilation and the callees compiled within it, under Numba's compiler lock so that no other
thread's compilation sees the change.  A Numba without that function (before its new pass
manager) keeps its unroller: the results are the same either way.
"""

from numba.core import codegen as _codegen
from numba.core import config
from numba.core.compiler_lock import global_compiler_lock
from numba.core.registry import CPUDispatcher


def compile_scalar(namespace: dict) -> None:
    """Every CPU dispatcher in ``namespace`` (a kernel module's globals) compiles without the
    loop vectorizer, interleaver and unroller (the module text)."""
    for obj in list(namespace.values()):
        if isinstance(obj, CPUDispatcher) and not getattr(obj, "_scalar_loops", False):
            obj.compile = _scalar(obj.compile)
            obj._scalar_loops = True


def _rolled_pass_builder(tm, opt=2, loop_vectorize=False, slp_vectorize=False):
    """``numba.core.llvm_bindings.create_pass_builder`` with loop unrolling and interleaving
    off."""
    from llvmlite import binding as llvm

    pto = llvm.create_pipeline_tuning_options()
    pto.speed_level = opt
    pto.slp_vectorization = slp_vectorize
    pto.loop_vectorization = loop_vectorize
    pto.loop_unrolling = False
    pto.loop_interleaving = False
    return llvm.create_pass_builder(tm, pto)


def _scalar(compile_):
    """``compile_`` (a dispatcher's) run with the settings of ``compile_scalar``."""
    patch = hasattr(_codegen, "create_pass_builder")

    def compile(sig):
        with global_compiler_lock:
            vectorize = config.LOOP_VECTORIZE
            builder = _codegen.create_pass_builder if patch else None
            config.LOOP_VECTORIZE = False
            if patch:
                _codegen.create_pass_builder = _rolled_pass_builder
            try:
                return compile_(sig)
            finally:
                config.LOOP_VECTORIZE = vectorize
                if patch:
                    _codegen.create_pass_builder = builder
    return compile
