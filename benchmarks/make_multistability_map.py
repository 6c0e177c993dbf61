"""The README's multistability panel (issue 13): how many attractors coexist over (eta, u0).

    python benchmarks/make_multistability_map.py            # the README's map (about 5 min)
    python benchmarks/make_multistability_map.py --eta 2.3:2.6:30 --u0 0.05:0.5:20   # a look

At M = 1, N = 3 (Fig. 3(b)'s case), every point of the (eta, u0) grid runs --starts seeded
random starts (``stickslip.sweep(..., starts=k)``); the store's n_attractors and
largest_basin are drawn with ``plot-map``'s panels into docs/figures/multistability_M1_N3.png.
Prints (and writes to --record) the grid, the settings, the wall time, the load average
before and after, and where two or more attractors coexist, e.g. the eta interval at
u0 = 0.25 (Fig. 3(b): two period-1 orbits for eta in about [2.426, 2.493]).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time

import numpy as np

import stickslip as ss
from stickslip.face.cli.sweeps import parse_axis
from stickslip.plots.maps import save_map
from stickslip.sweeps import sweep


def coexistence_along(ds, u0: float) -> list[float]:
    """The eta values of the grid row nearest u0 where two or more attractors coexist."""
    row = ds.n_attractors.sel(u0=u0, method="nearest")
    return [float(e) for e, k in zip(row.eta.values, row.values) if k >= 2]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--eta", default="2.3:2.6:121", help="START:STOP:NUM (2.3:2.6:121)")
    p.add_argument("--u0", default="0.05:0.5:91", help="START:STOP:NUM (0.05:0.5:91)")
    p.add_argument("--starts", type=int, default=8, help="random starts per point (8)")
    p.add_argument("--n", type=int, default=2000, help="breakaways classified (2000)")
    p.add_argument("--transient", type=int, default=500, help="breakaways first (500)")
    p.add_argument("--store", default="/tmp/multistability_M1_N3.zarr",
                   help="Zarr store (removed first)")
    p.add_argument("--out", default="docs/figures/multistability_M1_N3.png")
    p.add_argument("--record", default="/tmp/multistability_M1_N3.json")
    args = p.parse_args(argv)

    grid = dict([parse_axis(f"eta={args.eta}"), parse_axis(f"u0={args.u0}")])
    shutil.rmtree(args.store, ignore_errors=True)
    rec = {"grid": {"eta": args.eta, "u0": args.u0}, "starts": args.starts, "n": args.n,
           "transient": args.transient, "loadavg_before": os.getloadavg()}
    t = time.perf_counter()
    ds = sweep(ss.Oscillator(M=1, N=3), grid, n=args.n, transient=args.transient,
               store=args.store, starts=args.starts, progress=sys.stderr.isatty())
    rec["wall_s"] = time.perf_counter() - t
    rec["loadavg_after"] = os.getloadavg()
    k = ds.n_attractors.values
    rec["share_of_points"] = {str(int(v)): float(np.mean(k == v)) for v in np.unique(k)}
    along = coexistence_along(ds, 0.25)
    rec["u0_row"] = float(ds.u0.sel(u0=0.25, method="nearest"))
    rec["eta_coexisting_at_u0_row"] = [min(along), max(along)] if along else None
    save_map(ds, args.out, ("n_attractors", "largest_basin"))
    rec["figure"] = args.out
    print(json.dumps(rec, indent=1))
    with open(args.record, "w") as f:
        json.dump(rec, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
