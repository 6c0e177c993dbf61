"""Two masses on belts (the example of issue 22): positions, relative velocities and the
stick phases of each contact (docs/figures/two_masses.png).

Run:  python examples/two_masses.py
"""

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from stickslip import Contact, Harmonic, System, simulate  # noqa: E402
from stickslip.friction import Coulomb  # noqa: E402


def main():
    s = System(mass=[1.0, 1.2], stiffness=[[1.5, -0.5], [-0.5, 0.8]],
               damping=[[0.05, 0.0], [0.0, 0.05]],
               contacts=[Contact(dof=0, belt=1.0, friction=Coulomb(static=1.2, kinetic=0.8)),
                         Contact(dof=1, belt=1.0, friction=Coulomb(static=1.6, kinetic=0.7))],
               forcing=[Harmonic(dof=0, amplitude=0.6, frequency=1.3)])
    tr = simulate(s, t_end=100.0, q0=[0.0, 0.0], dt=0.01)
    print(tr.events)
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    a.plot(tr.t, tr.q)
    a.set(ylabel="q", title="two masses on belts: positions")
    b.plot(tr.t, tr.v - s.belts)
    for c, mark in ((0, "v"), (1, "^")):
        sel = (tr.events.contact == c) & (tr.events.kind == "slip-stick")
        b.plot(tr.events.time[sel], np.zeros(sel.sum()), mark, label=f"contact {c} sticks")
    b.set(xlabel="time", ylabel="q' - belt")
    b.legend(loc="upper right")
    fig.tight_layout()
    out = Path(__file__).resolve().parent.parent / "docs" / "figures" / "two_masses.png"
    fig.savefig(out, dpi=90)
    print("wrote", out)


if __name__ == "__main__":
    main()
