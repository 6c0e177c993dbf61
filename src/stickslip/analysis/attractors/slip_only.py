"""Slip-only motion with reversals: a run the engine stopped after MAX_BETWEEN reversals
with no stick (SLIP_ONLY_REASON: H is undefined) ends at a reversal; its attractor is the
stable stroboscopic orbit through it (a fixed point of P^k, k <= SLIP_ONLY_PERIODS, that
never sticks: analysis.orbits.strobe)."""

from __future__ import annotations

import numpy as np

from ...core._engine import REVERSAL

SLIP_ONLY_REASON = "no breakaway"
SLIP_ONLY_PERIODS = 4
REVERSING = 2              # _Entry.key of a slip-only orbit with reversals (else +-1, 0)
_TWO_PI = 2.0 * np.pi


def slip_only_cycle(osc, phase, x, direction) -> dict | None:
    """The catalogue entry's fields (all but the start) of the stable slip-only orbit
    through the reversal (phase, x), from its reversal of smallest phase (so they do not
    depend on which start found it): its reversals sorted by phase, the exponent of the
    stroboscopic map per forcing period, its segments; None if there is no such orbit."""
    orb = slip_only_orbit(osc, phase, x, direction)
    if orb is None:
        return None
    orb = _off_the_events(osc, orb) or orb
    rev_phase, rev_x, rev_dir = _reversals(orb)
    order = np.argsort(rev_phase)
    return dict(kind="permanent slip", period=0, key=REVERSING, cycle=rev_phase[order],
                cycle_dir=rev_dir[order], cycle_x=rev_x[order], cells=None,
                exponent=float(np.log(np.max(np.abs(orb.multipliers))) / orb.periods),
                forcing_periods=orb.periods, signature=tuple(orb.signature))


def slip_only_orbit(osc, phase, x, direction, periods=None):
    """The stable periodic orbit that never sticks through the reversal at (phase, x) (x'
    = x_v there, slip direction after it +-1), as a fixed point of the stroboscopic map
    P^k (analysis.orbits.strobe: find_strobe_orbit) for the first k of ``periods``
    (default 1 .. SLIP_ONLY_PERIODS) where Newton converges to an orbit with a reversal and
    no stick, all of whose Floquet multipliers lie inside the unit circle; None if there
    is none."""
    from ..orbits.strobe import find_strobe_orbit     # here: no import cycle, light import
    # Newton starts just past the reversal, on its side of the belt speed: exactly at x_v
    # the start would be stuck, and released by the force there, which at a reversal may
    # point either way to rounding
    v = osc.xv + direction * 1e-9 * max(1.0, abs(osc.xv))
    for k in periods or range(1, SLIP_ONLY_PERIODS + 1):
        try:
            orb = find_strobe_orbit(osc, x, v, phase, periods=k)
        except ValueError:
            continue
        if orb.stable and "stick" not in orb.signature and len(orb.reversal_x):
            return orb
    return None


def _off_the_events(osc, orb):
    """The same orbit solved again on a section that no event touches: midway in time
    between its reversal of smallest phase and the event after it (canonical: it does not
    depend on which start found the orbit); None if Newton fails there.

    A section at a reversal (where ``slip_only_orbit`` solves) puts the fixed point on the
    switching surface, x' = x_v to rounding: the run from it may count that reversal twice
    (at its start and its end) or with its saltation on the wrong side, and the cycle read
    from it had a reversal too many and a wrong multiplier (a Stribeck orbit: exponent
    -0.278 where the map's own Jacobian at any other phase, and finite differences, give
    ln 0.774 = -0.256)."""
    from ..orbits.strobe import find_strobe_orbit     # as slip_only_orbit
    from ...core.simulate import simulate
    kinds, ks, rs, _x, _m = orb.motion[1]
    t0, span = orb.motion[0][0], orb.periods * osc.period
    s = np.mod(ks * osc.period + rs - t0, span)          # event times in the cycle
    s = np.where(s > span * (1 - 1e-9), 0.0, s)          # one at the end is at the start
    rev = kinds == REVERSAL
    j = int(np.argmin(np.mod(rs[rev] * osc.omega, _TWO_PI)))
    sj = s[rev][j]
    gaps = np.mod(s - sj, span)
    gaps = gaps[gaps > span * 1e-9]                      # the reversal itself, once or twice
    gap = gaps.min() if len(gaps) else span
    t_mid = t0 + sj + 0.5 * gap
    tr = simulate(osc, t_mid, x0=orb.x, v0=orb.v, t0=t0)
    try:
        again = find_strobe_orbit(osc, tr.final[1], tr.final[2],
                                  float(np.mod(t_mid * osc.omega, _TWO_PI)), orb.periods)
    except ValueError:
        return None
    ok = again.stable and "stick" not in again.signature and len(again.reversal_x)
    return again if ok else None


def _reversals(orb):
    """(phase, x, slip direction after) of each reversal of a stroboscopic orbit's cycle."""
    kinds, _k, r, x, modes = orb.motion[1]
    at = kinds == REVERSAL
    return (np.mod(r[at] * orb.osc.omega, _TWO_PI), x[at].astype(float),
            np.sign(modes[at]).astype(np.int8))

