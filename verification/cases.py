"""The random cases of the fuzz campaign: case(seed, i) is deterministic, so any failing
case can be rebuilt from its seed and index (used by :mod:`.fuzz` and :mod:`.heavy`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import stickslip as ss


@dataclass(frozen=True)
class Case:
    """One fuzz case: an oscillator and a start."""
    index: int
    osc: ss.Oscillator
    x0: float
    v0: float | None
    t0: float


def _pick(rng, special, p, draw):
    """A special value with probability p, else a draw."""
    return special if rng.random() < p else draw()


def case(seed: int, i: int) -> Case:
    """Case i of the campaign with this seed (deterministic)."""
    rng = np.random.default_rng([seed, i])
    # lam: exact 0 (the paper) and 2 (critical) often; small damping (where stick-slip
    # lives) as often as the whole range [0, 5]
    u = rng.random()
    lam = 0.0 if u < 0.25 else 2.0 if u < 0.3 else rng.uniform(0, 5) if u < 0.65 else \
        math.exp(rng.uniform(math.log(1e-3), math.log(0.5)))
    xfk = rng.uniform(0, 4)
    xfs = _pick(rng, xfk, 0.1, lambda: xfk + rng.uniform(0, 3))
    xv = _pick(rng, 0.0, 0.05, lambda: rng.uniform(-3, 3))
    friction = dict(lam=lam, xfk=xfk, xfs=xfs, xv=xv)
    # eta: half uniform, half log-uniform over [0.05, 20] (slow forcing gets its share)
    eta = rng.uniform(0.05, 20) if rng.random() < 0.5 else math.exp(rng.uniform(
        math.log(0.05), math.log(20)))
    if rng.random() < 0.25:
        M, N = (int(m) for m in rng.integers(1, 10, size=2))
        g = math.gcd(M, N)
        osc = ss.Oscillator(eta=eta, M=M // g, N=N // g, u0=rng.uniform(0, 2), **friction)
    else:
        H = int(rng.integers(1, 7))
        amps = rng.uniform(0, 2, H) * rng.choice([0.1, 0.3, 1.0, 3.0], H, p=[.3, .3, .3, .1])
        osc = ss.Oscillator.general(eta, amps.tolist(), rng.integers(1, 7, H).tolist(),
                                    rng.uniform(0, 2 * np.pi, H).tolist(), **friction)
    u = rng.random()
    if u < 0.5:            # the default start: stuck on the belt at x = 0, tau = 0
        return Case(i, osc, 0.0, None, 0.0)
    x0 = rng.uniform(-6, 6)
    t0 = rng.uniform(0, 100)
    if u < 0.75:           # stuck somewhere, at a random time
        return Case(i, osc, x0, None, t0)
    return Case(i, osc, x0, float(rng.uniform(-6, 6)), t0)    # slipping
