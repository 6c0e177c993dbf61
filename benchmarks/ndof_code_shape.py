"""The compiled shape of the n-DOF event loop (issue 22): a measure that does not depend on
the machine's load.

    python benchmarks/ndof_code_shape.py        # about 1-2 min: compiles the loop afresh

Removing work from ``_kernels/ndof_loop._loop`` (fewer evaluations, fewer libm calls) did not
remove time at stop 30: the loop is one function with the search, the root location and the
mode resolution inlined, about 60 scratch arrays live across it, and its registers spill.  Any
change moves the spills, and the timing noise of a shared machine (10-15% between processes)
hides what a lever does to them.  This script counts them instead: it compiles the loop in a
fresh Numba cache (inspection is disabled for cached code), then reports its machine
instructions, how many of them have a stack operand (spills and reloads, and arguments), the
stack frames, and the calls.  Run it before and after a structural change.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import json, re
from stickslip import Oscillator, simulate
from stickslip._kernels import ndof_loop
simulate(Oscillator(lam=0.1).system, 10.0)            # compiles _loop for the one mass
out = {}
for sig, cres in ndof_loop._loop.overloads.items():
    asm = cres.library.get_asm_str()
    body = [ln for ln in asm.splitlines()
            if ln.startswith("\t") and not ln.strip().startswith(".")]
    out = {"instructions": len(body),
           "stack operands": sum("(%rsp)" in ln for ln in body),
           "calls": sum(ln.strip().startswith("call") for ln in body),
           "frames (bytes)": [int(m) for m in re.findall(r"subq\s+\$(\d+), %rsp", asm)]}
print(json.dumps(out))
"""


def shape() -> dict:
    """The counts of a fresh compilation of ``_loop`` (in a subprocess, a temporary cache)."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        run = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True,
                             text=True, check=True, timeout=900)
    return json.loads(run.stdout.strip().splitlines()[-1])


if __name__ == "__main__":
    s = shape()
    share = s["stack operands"] / s["instructions"]
    frames = ", ".join(f"{b}" for b in sorted(s["frames (bytes)"], reverse=True)[:4])
    print(f"_loop (one mass, compiled afresh): {s['instructions']} instructions, "
          f"{s['stack operands']} with a stack operand ({100 * share:.0f}%), "
          f"{s['calls']} calls; largest stack frames {frames} bytes")
