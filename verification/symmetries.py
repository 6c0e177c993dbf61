"""The transformed oscillators of the symmetry checks (tests/test_symmetries.py, --heavy)."""

from __future__ import annotations

import math

import stickslip as ss


def mirror(osc: ss.Oscillator) -> ss.Oscillator:
    """x -> -x: x_v -> -x_v and F -> -F (every harmonic's phase + pi)."""
    amps, mults, phases = osc.harmonics()
    return ss.Oscillator.general(osc.omega, amps, mults, [p + math.pi for p in phases],
                                 lam=osc.lam, xfk=osc.xfk, xfs=osc.xfs, xv=-osc.xv)


def scaled(osc: ss.Oscillator, c: float) -> ss.Oscillator:
    """x, x_v, x_fk, x_fs and every amplitude times c > 0 (times unchanged)."""
    amps, mults, phases = osc.harmonics()
    return ss.Oscillator.general(osc.omega, [c * a for a in amps], mults, phases,
                                 lam=osc.lam, xfk=c * osc.xfk, xfs=c * osc.xfs,
                                 xv=c * osc.xv)
