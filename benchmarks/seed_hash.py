"""A hash of the seed's Coulomb results, to check a change keeps them bit-identical.

    python benchmarks/seed_hash.py        # prints one sha256 (about 20 s)

simulate (event times, positions, modes, dense x), stick_slip_map (phases, H'), lyapunov and
poincare_section for five Coulomb oscillators (paper, damped, M/N = 2/3, over-damped,
general forcing).  Run it before and after a change on the same machine (libm decides last
bits): 872ef2ca...cd37 on main 1acfd0e and on feat/friction (issue 21), this machine.
"""
import hashlib, sys
import numpy as np
import stickslip as ss
print(ss.__file__, file=sys.stderr)
oscs = [ss.Oscillator(), ss.Oscillator(eta=0.8, u0=0.4, lam=0.1), ss.Oscillator(eta=1.3, M=2, N=3, u0=0.9, lam=0.3, xfk=1.0, xfs=2.0, xv=0.5),
        ss.Oscillator(eta=0.5, u0=1.5, lam=2.5, xfk=0.5, xfs=0.6, xv=-0.3), ss.Oscillator.general(0.7, (1.0, 0.3), (1, 3), (0.0, 0.5), lam=0.05, xfk=1.0, xfs=1.5, xv=0.4)]
h = hashlib.sha256()
for o in oscs:
    sol = ss.simulate(o, t_end=300.0, dt=0.37)
    for a in (sol.events.time, sol.events.x, sol.events.mode):
        h.update(np.ascontiguousarray(a).tobytes())
    m = ss.stick_slip_map(o, 200, transient=50)
    h.update(sol.x.tobytes()); h.update(m.phi.tobytes()); h.update(m.derivative.tobytes())
    l = ss.lyapunov(o, n=400, transient=50)
    h.update(np.float64(l.exponent).tobytes())
    p = ss.poincare_section(o, 50, transient=10)
    h.update(np.asarray(p.x).tobytes())
print(h.hexdigest())
