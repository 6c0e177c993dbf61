"""The torus born at a System's Neimark-Sacker point: two masses on belts (the test systems'
TWO, without forcing or damping), whose self-excited stick-slip cycle loses stability as
belt 0 slows below 0.27062106 (a complex pair of the breakaway map's multipliers leaves
the unit circle, docs/guide.md).  Left: the pair's modulus along the continued branch.
Right: the breakaway states of mass 0 at three belt speeds below the point, each on a
closed curve around the now unstable cycle (docs/figures/neimark_sacker.png).

Run:  python examples/neimark_sacker.py
"""

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from stickslip import Contact, System, continuation, find_orbit, simulate  # noqa: E402
from stickslip.friction import Coulomb  # noqa: E402


def two_masses(b0):
    """Masses 1.0 and 1.2, coupled stiffness [[1.5, -0.5], [-0.5, 0.8]], each on a belt
    (belt 0 at speed b0, belt 1 at 1.0), Coulomb friction, no damping, no forcing."""
    return System(mass=[1.0, 1.2], stiffness=[[1.5, -0.5], [-0.5, 0.8]],
                  contacts=[Contact(dof=0, belt=b0, friction=Coulomb(static=1.2, kinetic=0.8)),
                            Contact(dof=1, belt=1.0, friction=Coulomb(static=1.6, kinetic=0.7))])


def breakaways(b0, start, t_end=60_000.0):
    """(q1, v1) at mass 0's breakaways in the second half of a run from a start near the
    cycle (the first half: the spiral out from the unstable cycle to the curve)."""
    tr = simulate(two_masses(b0), t_end, q0=start[0], v0=start[1])
    ev = tr.events
    on = (ev.kind == "stick-slip") & (ev.contact == 0)
    keep = on & (ev.time > t_end / 2)
    return ev.q[keep, 1], ev.v[keep, 1]


def main():
    orb = find_orbit(two_masses(0.28), q0=[0.5, 0.3], section="breakaway", contact=0)
    br = continuation(orb, "contacts[0].belt", (0.24, 0.28), ds_max=0.005, max_points=80)
    m = br.multiplier_re.values + 1j * br.multiplier_im.values
    ns = next(sp for sp in br.special if sp.kind == "neimark-sacker")
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.plot(br["contacts_0_belt"].values, np.abs(m).max(axis=1), "-", lw=1.5)
    a.axhline(1.0, color="0.6", lw=0.8)
    a.axvline(ns.value, color="C3", lw=0.8, ls="--")
    a.set(xlabel="belt speed of mass 0", ylabel="|m| of the complex pair",
          title=f"Neimark-Sacker at {ns.value:.8f}")
    for i, b0 in enumerate((ns.value - 0.003, ns.value - 0.008, ns.value - 0.02)):
        o = find_orbit(two_masses(b0), q0=ns.orbit.q, v0=ns.orbit.v, section="breakaway",
                       contact=0)
        q1, v1 = breakaways(b0, (o.q + [0.0, 1e-3], o.v))
        b.plot(q1, v1, ".", ms=1.5, color=f"C{i}", label=f"belt {b0:.4f}")
        b.plot(o.q[1], o.v[1], "x", color=f"C{i}", ms=7)
    b.set(xlabel="$q_1$ at mass 0's breakaway", ylabel="$v_1$",
          title="invariant curves (x: the unstable cycle)")
    b.legend(markerscale=6, fontsize=8)
    fig.tight_layout()
    out = Path(__file__).resolve().parent.parent / "docs" / "figures" / "neimark_sacker.png"
    fig.savefig(out, dpi=90)
    print(f"Neimark-Sacker at belt {ns.value:.11f}; wrote {out}")


if __name__ == "__main__":
    main()
