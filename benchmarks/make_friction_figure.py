"""docs/figures/friction_xv.png: the self-excited block on a belt over belt speed (issue 21).

    python benchmarks/make_friction_figure.py      # about 10 s

Stribeck(static=1, kinetic=0.5, vs=0.5), lam = 0.05, u0 = 0.  Top: steady sliding x* =
mu(x_v) (solid where stable, dashed where not) with its Hopf point, and the range of x on
the stick-slip cycle reached from rest on the belt, and the largest x of the unstable slip
orbit that the cycle becomes past its grazing (continue_slip_cycle, down to the Hopf
point).  Bottom: the growth rate max Re(lambda)
of steady sliding, and the fraction of the cycle spent stuck.
"""

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import stickslip as ss
from stickslip.friction import Stribeck

OUT = Path(__file__).resolve().parent.parent / "docs" / "figures" / "friction_xv.png"
LAW = Stribeck(1.0, 0.5, 0.5)
LAM = 0.05


def find_steady(osc):
    """x* of steady sliding at the oscillator's belt speed."""
    return float(ss.find_equilibrium(osc).x)


def main():
    osc = ss.Oscillator(friction=LAW, u0=0.0, lam=LAM, xv=1.0)
    branch = ss.continuation(ss.find_equilibrium(osc), "xv", (0.1, 3.0))
    xv = branch.xv.values
    hopf = [sp for sp in branch.special if sp.kind == "hopf"][0]
    cycles = [ss.stick_slip_cycle(osc.replace(xv=float(v))) for v in xv[::5]]
    fig = Figure(figsize=(7, 6), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    stable = branch.stable.values
    x = np.where(stable, branch.x.values, np.nan)
    xu = np.where(~stable, branch.x.values, np.nan)
    top.plot(xv, x, "k-", label="steady sliding (stable)")
    top.plot(xv, xu, "k--", label="steady sliding (unstable)")
    on = [c.attractor == "stick-slip" for c in cycles]
    xs = xv[::5][on]
    top.fill_between(xs, [c.x_min for c, o in zip(cycles, on) if o],
                     [c.x_max for c, o in zip(cycles, on) if o], color="tab:red", alpha=0.3,
                     label="stick-slip cycle: range of x")
    slip = ss.continue_slip_cycle(ss.cycle_grazing(osc, "xv", (2.5, 3.5)))
    x_eq = [find_steady(osc.replace(xv=float(v))) for v in slip.xv]
    top.plot(slip.xv, np.add(x_eq, slip.amplitude), ":", color="tab:red",
             label="unstable slip orbit: largest x")
    top.plot([hopf.value], [hopf.orbit.x], "o", color="tab:blue",
             label=f"Hopf, x_v = {hopf.value:.10f}")
    top.set_ylabel("x")
    top.legend(fontsize=8)
    bottom.plot(xv, branch.eigenvalue_real.values.max(axis=1), "k-",
                label="steady sliding: max Re(lambda)")
    bottom.plot(xs, [c.stick_time / c.period for c, o in zip(cycles, on) if o], "-",
                color="tab:red", label="cycle: stick fraction")
    bottom.axhline(0.0, color="0.6", lw=0.8)
    bottom.axvline(hopf.value, color="tab:blue", lw=0.8)
    bottom.set_xlabel("belt speed x_v")
    bottom.legend(fontsize=8)
    fig.suptitle(f"Stribeck(1, 0.5, vs=0.5), lam={LAM}, unforced: closed form x_vH = "
                 f"{0.5 * math.log(0.5 / (0.5 * LAM)):.10f}", fontsize=9)
    fig.savefig(OUT, dpi=110)
    print("wrote", OUT)


if __name__ == "__main__":
    main()
