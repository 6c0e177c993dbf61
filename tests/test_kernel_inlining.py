"""Issue 23: the kernels called once per evaluation (or once per event) are inlined into
their callers at Numba's IR level.

Numba compiles every ``@njit`` function into a library of its own and calls it through its
calling convention: a tuple result (8 to 14 floats here) is written to memory by the callee
and read back by the caller, on every evaluation.  Inlined, the values stay in registers:
the paper case ran 1.17x (lam = 0.1: 1.19x, M = 9, N = 1: 1.12x) faster with bit-identical
results (benchmarks/levers.json).  No timing here: the test guards the property that gave
the gain, so that a refactor which drops it is noticed.
"""

import pytest

from stickslip._kernels import closed_form, events

# (module, kernel): called at every evaluation of a search
HOT = [
    (closed_form, "forced_terms"),
    (closed_form, "slip_eval"),
    (closed_form, "stick_eval"),
    (events, "slip_look"),
]


@pytest.mark.parametrize("module, name", HOT, ids=[n for _, n in HOT])
def test_hot_kernel_is_inlined(module, name):
    opts = getattr(module, name).targetoptions
    assert opts.get("inline") == "always", f"{name} is called, not inlined: {opts}"
    # inlining must not bring Numba's runtime back (atomic refcounts of the row, issue 4)
    assert opts.get("_nrt") is False
