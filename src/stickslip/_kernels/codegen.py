"""How a kernel module is compiled: LLVM's loop vectorizer off for the n-DOF engine.

The n-DOF loops run over a mode's functions, free coordinates and harmonics: one to a few
iterations each (a one-mass System: one function, two eigenvalues, two harmonics).  Numba
compiles with LLVM's loop vectorizer on, which gives every such loop a vector copy, its
run-time checks and a remainder loop.  In ``ndof_loop._loop``, where the search, the root
location and the mode resolution are inlined, those copies are 12% of the instructions
(25 955 against 22 765, ``benchmarks/ndof_code_shape.py``) and they crowd the registers:
without them a one-mass System's event costs 0.89x, the paper's case 0.91x, a 5-block chain
0.94x (the same process, the two compilations alternated; ``docs/benchmarks.md``).  Results
are bit for bit the same: without fast-math LLVM vectorizes no floating-point reduction, so
no sum changes its order.

Numba has no per-function switch: the setting is read from ``numba.core.config`` when a
function is optimised, so ``compile_scalar`` wraps each dispatcher's ``compile`` (the one
entry for a new signature, a cache load included) to turn it off for that compilation and
for the callees compiled within it, under Numba's compiler lock so that no other thread's
compilation sees the change.
"""

from numba.core import config
from numba.core.compiler_lock import global_compiler_lock
from numba.core.registry import CPUDispatcher


def compile_scalar(namespace: dict) -> None:
    """Every CPU dispatcher in ``namespace`` (a kernel module's globals) compiles with the
    loop vectorizer off (the module text)."""
    for obj in list(namespace.values()):
        if isinstance(obj, CPUDispatcher) and not getattr(obj, "_scalar_loops", False):
            obj.compile = _without_vectorizer(obj.compile)
            obj._scalar_loops = True


def _without_vectorizer(compile_):
    def compile(sig):
        with global_compiler_lock:
            saved = config.LOOP_VECTORIZE
            config.LOOP_VECTORIZE = False
            try:
                return compile_(sig)
            finally:
                config.LOOP_VECTORIZE = saved
    return compile
