"""The paper's two continuation questions, answered (issue 12, for `reproduce` and the report).

fig3b_loop     Fig. 3(b), M = 1, N = 3: the jump near eta = 2.43 is a hysteresis loop.  The
               period-1 orbit continued in eta over [2.3, 2.6]: the two special points that
               bound the loop (kind and eta) and the unstable orbit between the attractors.
fig6_cascade   Fig. 6, M = N = 1: the period-doubling cascade 5 -> 10 -> 20 -> ..., each
               doubling located by continuation and branch switching, and the ratios
               delta_k = (eta_k - eta_{k-1}) / (eta_{k+1} - eta_k) beside Feigenbaum's
               4.6692...  (where H is smooth along the cascade they should approach it).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...core.model import Oscillator
from .continuation import continuation
from .find import find_orbit, periodic_orbits
from .kinds import Kind

__all__ = ["fig3b_loop", "fig6_cascade", "FEIGENBAUM", "Loop", "Cascade"]

FEIGENBAUM = 4.669201609102990


@dataclass(frozen=True)
class Loop:
    """branch: the continued period-1 orbit; ends: the special points bounding the loop
    (kind, eta, error, in eta order); between: the orbits at eta_mid (stable, unstable,
    stable by phase)."""
    branch: object
    ends: list
    eta_mid: float
    between: list


@dataclass(frozen=True)
class Cascade:
    """doublings: the located period doublings (period before, eta, error); deltas: the
    ratios of successive intervals; branches: the branch continued at each level (the
    period-5 one, then each born at a doubling), with their special points."""
    doublings: list
    deltas: np.ndarray
    branches: list = field(default_factory=list)


def fig3b_loop(eta_mid: float = 2.46) -> Loop:
    osc = Oscillator(eta=2.45, M=1, N=3)
    branch = continuation(find_orbit(osc, period=1), "eta", (2.3, 2.6))
    ends = sorted((sp for sp in branch.special if sp.kind != Kind.END), key=lambda sp: sp.value)
    between = [o for o in periodic_orbits(osc.replace(eta=eta_mid), period=1)
               if _on_branch(branch, o)]
    return Loop(branch=branch, ends=ends, eta_mid=eta_mid, between=between)


def _on_branch(branch, orb, tol=5e-3) -> bool:
    """The orbit lies on the branch: some branch point's phase is within tol of it where the
    branch passes its eta (linear interpolation between points)."""
    eta, phi = branch.eta.values, branch.phi.values
    e = orb.osc.eta
    cross = np.flatnonzero(np.sign(eta[1:] - e) != np.sign(eta[:-1] - e))
    w = (e - eta[cross]) / (eta[cross + 1] - eta[cross])
    d = np.angle(np.exp(1j * (phi[cross + 1] - phi[cross])))
    return bool(np.any(np.abs(np.angle(np.exp(1j * (phi[cross] + w * d - orb.phi[0])))) < tol))


def fig6_cascade(levels: int = 7) -> Cascade:
    """The first `levels` doublings of the period-5 orbit of M = N = 1 near eta = 1.956."""
    osc = Oscillator(eta=1.956, M=1, N=1)
    branch = continuation(find_orbit(osc, period=5, transient=3000), "eta", (1.95, 1.962),
                          ds_max=0.05)
    doublings, branches = [], []
    for _ in range(levels):
        branches.append(branch)
        pds = [sp for sp in branch.special if sp.kind == Kind.PERIOD_DOUBLING]
        if not pds:
            break
        pd = min(pds, key=lambda sp: sp.value)
        doublings.append((pd.orbit.period, pd.value, pd.error))
        if len(doublings) == levels:
            break
        branch = continuation(branch, at=pd, ds_max=0.05)
    eta = np.array([d[1] for d in doublings])
    gaps = np.diff(eta)
    return Cascade(doublings=doublings, deltas=gaps[:-1] / gaps[1:], branches=branches)
