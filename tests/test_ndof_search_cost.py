"""The n-DOF event search's cost in evaluations of the switching functions (issue 22's
speed target: a one-mass System within 2x of the 1-DOF engine per event).

The count is taken in a subprocess with the kernels run as Python (NUMBA_DISABLE_JIT), the
search's ``evaluate`` wrapped by a counter: a count, not a timing.  Before the root location
started from the search's point and stopped on the curvature bound's proof, an event took
14.9 evaluations (one mass, these runs; 10.9 after) and 16.2 (the 2-DOF system of
test_ndof; 12.8 after); the look-ahead (``ndof._reach``) took them to 9.0 and 10.4.
"""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

COUNT = textwrap.dedent("""
    import json, sys
    sys.path.insert(0, sys.argv[1])
    import stickslip._kernels.ndof as nd
    import stickslip._kernels.ndof_loop as nl
    from stickslip import Oscillator, System, simulate
    from test_ndof import TWO
    calls = [0]
    inner = nd.evaluate
    def counted(*args):
        calls[0] += 1
        return inner(*args)
    nd.evaluate = nl.evaluate = counted
    out = {}
    for name, model, t_end in [("one mass", Oscillator(lam=0.1).system, 300.0),
                               ("two masses", System(**TWO), 150.0)]:
        calls[0] = 0
        tr = simulate(model, t_end)
        out[name] = [calls[0], len(tr.events)]
    print(json.dumps(out))
""")


@pytest.fixture(scope="module")
def counts():
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    here = Path(__file__).resolve().parent
    run = subprocess.run([sys.executable, "-c", COUNT, str(here)], env=env,
                         capture_output=True, text=True, timeout=600, check=True)
    return json.loads(run.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("name, most", [("one mass", 9.5), ("two masses", 11.0)])
def test_evaluations_per_event(counts, name, most):
    calls, events = counts[name]
    assert events >= 20
    assert calls / events <= most, f"{calls / events:.2f} evaluations per event"
