"""How the n-DOF kernels are compiled (``_kernels/codegen.py``): without LLVM's loop
vectorizer and unroller, every one of them, and only for its own compilation."""

import numpy as np
from numba import njit
from numba.core import config
from numba.core.registry import CPUDispatcher

from stickslip._kernels import codegen, ndof, ndof_loop

PACKED = ("pd\t", "pd ")      # packed double instructions: mulpd, vmulpd, addpd ...
SCALAR_MUL = ("mulsd\t", "mulsd ")


def _scale(a, b):
    for i in range(a.size):
        b[i] = 3.0 * a[i] + b[i]


def _count(dispatcher, kinds):
    """The instructions of those kinds in the dispatcher's one compiled signature."""
    (cres,) = dispatcher.overloads.values()
    asm = cres.library.get_asm_str()
    return sum(any(p in ln for p in kinds) for ln in asm.splitlines() if ln.startswith("\t"))


def _run(dispatcher):
    a, b = np.arange(64.0), np.ones(64)
    dispatcher(a, b)
    return b


def test_a_module_compiled_scalar_has_one_rolled_scalar_loop_and_the_same_results():
    """The same loop compiled as Numba does by default is vectorized (packed instructions),
    and through ``compile_scalar`` it is not, nor unrolled (one multiply: the loop body
    once); both give the same numbers, and the settings are restored after compiling."""
    plain = njit(_scale)
    scalar = njit(_scale)
    codegen.compile_scalar({"scalar": scalar})
    before = config.LOOP_VECTORIZE
    builder = codegen._codegen.create_pass_builder
    assert np.array_equal(_run(plain), _run(scalar))
    assert config.LOOP_VECTORIZE == before
    assert codegen._codegen.create_pass_builder is builder
    if before:      # numba's default; a user who turned it off globally has no vector loops
        assert _count(plain, PACKED) > 0
    assert _count(scalar, PACKED) == 0
    assert _count(scalar, SCALAR_MUL) == 1


def test_every_n_dof_kernel_compiles_scalar():
    """Every compiled function of the two n-DOF kernel modules is wrapped (a kernel added
    without it would compile with vector and unrolled loops), and the 1-DOF engine's are
    not (they were measured no faster without them)."""
    from stickslip._kernels import engine

    for mod in (ndof, ndof_loop):
        kernels = [k for k, v in vars(mod).items() if isinstance(v, CPUDispatcher)]
        assert kernels
        unwrapped = [k for k in kernels if not getattr(vars(mod)[k], "_scalar_loops", False)]
        assert not unwrapped, (mod.__name__, unwrapped)
    own = [v for v in vars(engine).values()
           if isinstance(v, CPUDispatcher) and v.__module__ == engine.__name__]
    assert own and not any(getattr(v, "_scalar_loops", False) for v in own)
