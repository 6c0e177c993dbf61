"""`stickslip system`: the exact motion of an n-DOF System read from a JSON file
(``System.from_dict``'s keys; ``examples/two_masses.json``)."""

from __future__ import annotations

import json
import sys
import warnings

import numpy as np

from ... import plots
from ...analysis.system_parameters import describe_system
from ...core.system import System
from .options import add_output_options, finish, nothing_written_yet, subcommand

__all__ = ["register"]

EXAMPLES = {"system": "stickslip system examples/two_masses.json --t-end 100 --dt 0.02"}


def system_from_file(path: str) -> System:
    """The System of a JSON file; ValueError naming the file and what is wrong in it."""
    try:
        with open(path) as f:
            data = json.load(f)
    except OSError as e:
        raise ValueError(f"SPEC: cannot read {path!r}: {e.strerror}") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"SPEC: {path!r} is not JSON: {e.msg} at line {e.lineno}") from None
    try:
        return System.from_dict(data)
    except ValueError as e:
        raise ValueError(f"SPEC {path!r}: {e}") from None


def _floats(option: str, text, n: int):
    """A comma-separated vector of n reals (None stays None)."""
    if text is None:
        return None
    try:
        out = [float(x) for x in text.split(",")]
    except ValueError:
        raise ValueError(f"{option} must be {n} comma-separated numbers; got {text!r}") from None
    if len(out) != n:
        raise ValueError(f"{option} must have {n} entries (one per coordinate); got {len(out)}")
    return out


def cmd_system(args):
    import xarray as xr
    from ...core.simulate import simulate
    s = system_from_file(args.spec)
    q0 = _floats("--q0", args.q0, s.n) or [0.0] * s.n
    v0 = _floats("--v0", args.v0, s.n)
    with nothing_written_yet(), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        tr = simulate(s, args.t_end, q0=q0, v0=v0, dt=args.dt)
    for w in caught:                  # (a run cut short: one line, not a Python warning)
        print(f"stickslip: warning: {w.message}", file=sys.stderr)
    ev = tr.events
    ds = xr.Dataset({"q": (("t", "dof"), tr.q), "v": (("t", "dof"), tr.v),
                     "event_time": ("event", ev.time),
                     "event_kind": ("event", ev.kind.astype(str)),
                     "event_contact": ("event", ev.contact.astype(np.int32))},
                    coords={"t": tr.t, "dof": np.arange(s.n)},
                    attrs={"title": "stickslip system: the exact motion of an n-DOF System",
                           "system": describe_system(s), "t_end": args.t_end,
                           "dt": args.dt, "q0": np.asarray(q0, float),
                           "v0": "stuck on the belts" if v0 is None else np.asarray(v0, float),
                           "stop_reason": tr.stop_reason or ""})
    print(f"{len(ev)} switching events at {len(s.contacts)} contacts in [0, "
          f"{float(tr.final[0]):g}]"
          + (f"; stopped: {tr.stop_reason}" if tr.stop_reason else ""))
    finish(args, ds, lambda: _draw(tr, s))


def _draw(tr, s):
    """q_i(t) of every coordinate."""
    ax = plots.new_axes()
    colours = plots.STYLE["colors"]
    for i in range(s.n):
        ax.plot(tr.t, tr.q[:, i], lw=0.8, color=colours[i % len(colours)], label=f"$q_{i}$")
    ax.set_xlabel("t")
    ax.legend(fontsize=plots.STYLE["font"] - 1)
    return ax


def register(sub) -> None:
    p = subcommand(sub, "system", "the exact motion of an n-DOF System from a JSON file",
                   cmd_system, EXAMPLES["system"])
    p.add_argument("spec", metavar="SPEC", help="JSON file of the System (keys mass, "
                   "stiffness, damping, contacts, forcing; see examples/two_masses.json)")
    p.add_argument("--t-end", type=float, default=100.0, help="final time (default 100)")
    p.add_argument("--dt", type=float, default=0.05, help="sample spacing (default 0.05)")
    p.add_argument("--q0", metavar="Q,...", help="start positions (default 0)")
    p.add_argument("--v0", metavar="V,...", help="start velocities (default: every contact "
                   "stuck on its belt)")
    add_output_options(p, "system")
