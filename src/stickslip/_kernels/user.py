"""A user's scalar function (a Custom friction law's mu, dmu) compiled with Numba.

Here because every compiled function of the package lives in ``_kernels`` (the cache guard
and tests/test_architecture.py); ``core/friction.py`` calls it and turns its failure into
a ValueError that names the parameter.
"""

import numba


def compile_scalar(fn):
    """fn as a Numba dispatcher compiled for one float64 (nopython mode), tried at 0.5.

    Raises whatever Numba raises when it cannot compile or run the function."""
    disp = fn if isinstance(fn, numba.core.registry.CPUDispatcher) else numba.njit(fn)
    disp.compile((numba.float64,))
    disp(0.5)
    return disp


def c_callback(disp):
    """A C callback double f(double) of a compiled scalar function (``compile_scalar``),
    for the engine's Custom law (``custom_law.call`` calls it by its address).  Built with
    error_model="numpy" (a division by zero gives inf or NaN, which the engine reports as
    a non-finite state, instead of an exception a C callback cannot raise)."""
    return numba.cfunc(numba.float64(numba.float64), error_model="numpy")(disp.py_func)
