"""Fuzz campaign of issue 21: random Stribeck (whole and real shapes) / Rational / Custom
laws and oscillators, each run
checked by test_friction_law.check_run (the law between and at events: no slip sample
across belt speed, stick within mu(0), event conditions; G from NumPy, not the engine).

    PYTHONPATH=src python tests/fuzz_laws.py N SEED     # ~0.1 s a case

Run for issue 21: N = 1000 (seed 7), 5000 (seed 11), 4000 (seed 12): 10^4 cases, 0 failing
(whole shapes 1..4, no Custom laws).  With real shapes and Custom laws: N = 1000 (seed 21,
after its fixes) and 3000 (seed 22, after its fixes): 4000 cases, 0 failing.
"""
import sys, math, time, traceback
sys.path.insert(0, __import__("os").path.dirname(__file__))
import numpy as np
import stickslip as ss
from stickslip.friction import Custom, Rational, Stribeck
# Custom laws compile once each (DOP853 slips): a rational, an exponential and a wavy one
CUSTOM = [Custom(lambda s: 1.2 / (1.0 + 0.8 * s), lambda s: -0.96 / (1.0 + 0.8 * s) ** 2),
          Custom(lambda s: 0.5 + 0.5 * math.exp(-s / 0.4), lambda s: -1.25 * math.exp(-s / 0.4)),
          Custom(lambda s: 0.5 + 0.5 * math.exp(-3.0 * s) * math.cos(s) + 0.05 * s,
                 lambda s: 0.5 * math.exp(-3.0 * s) * (-3.0 * math.cos(s) - math.sin(s)) + 0.05)]
from test_friction_law import check_run
rng = np.random.default_rng(int(sys.argv[2]))
n = int(sys.argv[1]); fails = 0; t = time.time(); nev = 0
for i in range(n):
    static = rng.uniform(0.1, 3.0)
    pick = rng.random()
    shape = float(rng.integers(1, 5)) if rng.random() < 0.6 else rng.uniform(1.0, 6.0)
    law = (Rational(static, rng.uniform(0, 3)) if pick < 0.4 else
           CUSTOM[int(rng.integers(len(CUSTOM)))] if pick < 0.5 else
           Stribeck(static, static * rng.uniform(0, 1), rng.uniform(0.05, 2.0), shape=shape, viscous=rng.uniform(0, 0.5)))
    M, N = int(rng.integers(1, 8)), int(rng.integers(1, 8)); g = math.gcd(M, N)
    osc = ss.Oscillator(eta=rng.uniform(0.2, 3.0), M=M//g, N=N//g, u0=rng.uniform(0, 3) if rng.random() < 0.8 else 0.0,
                        lam=rng.uniform(0, 3.5), xv=rng.choice([-1, 1]) * rng.uniform(0.05, 2.0), friction=law)
    x0 = rng.uniform(-5, 5); dv = 0.0 if rng.random() < 0.5 else rng.uniform(-3, 3); t0 = rng.uniform(0, 50)
    try:
        check_run(osc, x0, dv, t0, 20.0)
    except Exception as e:
        fails += 1
        print("FAIL", i, osc, x0, dv, t0, repr(e)[:300])
print(f"{n} cases, {fails} failing, {time.time()-t:.0f} s")
