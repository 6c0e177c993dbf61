"""A 10-block Burridge-Knopoff chain: the space-time picture of its slip events and the
event-size statistics (docs/figures/spring_block_chain.png).

Run:  python examples/spring_block_chain.py [t_end]
"""

import sys
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from stickslip import simulate  # noqa: E402
from stickslip.models import spring_block_chain  # noqa: E402


def slip_events(tr, n_blocks):
    """Events of the chain: maximal spans in which some block slips (between two instants
    at which all are stuck); size = the number of distinct blocks that slipped."""
    stuck = np.ones(n_blocks, bool)
    out, current, begin = [], set(), None
    for t, kind, c in zip(tr.events.time, tr.events.kind, tr.events.contact):
        if kind == "stick-slip":
            stuck[c] = False
            current.add(int(c))
            begin = t if begin is None else begin
        elif kind == "slip-stick":
            stuck[c] = True
        if stuck.all() and current:
            out.append((begin, t, sorted(current)))
            current, begin = set(), None
    return out


def main(t_end=4000.0):
    n = 10
    s = spring_block_chain(n, coupling=1.0, leaf=0.2, driver_speed=0.01, static=1.0,
                           kinetic=0.8, damping=0.05)
    q0 = np.linalg.solve(s.K, np.random.default_rng(7).uniform(-0.95, 0.95, n))
    tr = simulate(s, t_end, q0=q0)
    events = slip_events(tr, n)
    sizes = np.array([len(b) for _, _, b in events])
    print(f"{len(tr.events)} switching events, {len(events)} slip events; sizes "
          f"{np.bincount(sizes, minlength=n + 1)[1:]} (1 .. {n} blocks)")
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw=dict(width_ratios=(3, 1)))
    for t0, t1, blocks in events:
        a.plot([t0] * len(blocks), blocks, "s", ms=3, color=plt.cm.viridis(len(blocks) / n))
    a.set(xlabel="time", ylabel="block", title="slip events (colour: size)")
    b.bar(range(1, n + 1), np.bincount(sizes, minlength=n + 1)[1:])
    b.set(xlabel="event size (blocks)", ylabel="count", yscale="log")
    fig.tight_layout()
    out = Path(__file__).resolve().parent.parent / "docs" / "figures" / "spring_block_chain.png"
    fig.savefig(out, dpi=90)
    print("wrote", out)


if __name__ == "__main__":
    main(*(float(x) for x in sys.argv[1:]))
