"""Multiple shooting: a long orbit closed one breakaway at a time.

Single shooting solves R(phi_0) = wrap(H^p(phi_0) - phi_0) = 0.  Each breakaway phase the
engine finds carries a rounding error e_i of a few 1e-15 (the root of a switching function
in time, to the last bits of tau), and R carries them amplified by the derivative of the
rest of the orbit:

    R = exact R + sum_i e_i prod_{j > i} H'(phi_j) + ...,

so on a long unstable orbit |R| has a floor of about 1e-15 max_i |prod_{j>i} H'(phi_j)|,
which passes the 1e-12 of a converged point once that partial product exceeds ~1e3 (the
period-40 branch of Fig. 6, past its doubling: |m| = 72, partial products 790, R jumps by
2.7e-12 between phi and its neighbouring floats).

Multiple shooting takes all p breakaways (phi_0, ..., phi_{p-1}) as unknowns, each with its
slip direction d_i, and solves the p one-step equations together,

    r_i = wrap(H(phi_i) - phi_{i+1}) = 0,   i = 0 .. p-1,  phi_p = phi_0,

where each r_i carries only its own e_i.  Newton's matrix is cyclic bidiagonal: dr_i/dphi_i
= H'(phi_i), dr_i/dphi_{i+1} = -1, plus a column dr_i/dmu = dH/dmu(phi_i) (central
differences, step FD_STEP max(1, |mu|), taken once: chord Newton) when the parameter is
an unknown too, closed by one scalar condition row . (phi_0, mu) = target (the arclength
condition of a branch point; mu fixed otherwise).  Converged: max_i |r_i| <= tol.

The closed walk it returns is the engine's walk of p breakaways from phi_0 (its events give
the signature and positions) with the shooting's phases, derivatives H'(phi_i) and
multiplier prod H'(phi_i), and as residual the largest one-step residual r_i.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .residual import Walk, iterate, wrap

__all__ = ["STALL", "shoot", "images"]

STALL = 1e-9              # single shooting stalled below this |R|: worth closing by shooting
MAX_SHOTS = 12            # Newton iterations
MAX_HALVINGS = 30         # step halvings of one iteration (the merit must decrease)
FD_STEP = 1e-6            # relative step of dH/dmu
MIN_PERIOD = 2            # a period-1 orbit is its own one-step equation


def shoot(walk: Walk, oscillator, mu: float, tol: float, row=None, target: float = 0.0):
    """(closed Walk, mu) of the orbit near the walk's breakaways, by multiple shooting, or
    None if Newton does not bring max_i |r_i| below tol (module docstring).

    walk : a walk of p >= 2 breakaways (phi[:p] and direction[:p] are the first guess, and
        its directions are kept);  oscillator : mu -> Oscillator (may raise ValueError);
    row, target : with row = (a, b), mu is an unknown and a phi_0 + b mu = target closes
        the system; None: mu fixed.
    """
    p = len(walk.derivative)
    if p < MIN_PERIOD or not walk.ok:
        return None
    phis = walk.phi[:p].astype(float).copy()
    dirs = walk.direction[:p].astype(int).copy()
    h_mu = None
    state = _state(oscillator, phis, dirs, mu, row, target)
    for _ in range(MAX_SHOTS):
        if state is None:
            return None
        segs, F = state
        if np.max(np.abs(F[:p])) <= tol and (row is None or abs(F[p]) <= tol):
            return _closed(oscillator(mu), phis, dirs, segs, F[:p]), mu
        if row is not None and h_mu is None:
            h_mu = _h_mu(oscillator, phis, dirs, mu)
            if h_mu is None:
                return None
        step = _newton_step(segs, F, row, h_mu)
        if step is None:
            return None
        state = None
        merit = np.linalg.norm(F)
        for _ in range(MAX_HALVINGS):
            trial_phis = phis + step[:p]
            trial_mu = mu + step[p] if row is not None else mu
            trial = _state(oscillator, trial_phis, dirs, trial_mu, row, target)
            if trial is not None and np.linalg.norm(trial[1]) < merit:
                phis, mu, state = trial_phis, trial_mu, trial
                break
            step *= 0.5
    return None


def _state(oscillator, phis, dirs, mu, row, target):
    """(the p one-step walks, F = (r_0 .. r_{p-1}[, row.(phi_0, mu) - target])) or None
    where a step does not reach its next breakaway in the next point's direction."""
    p = len(phis)
    segs = _steps(oscillator, phis, dirs, mu)
    if segs is None or any(s.direction[1] != dirs[(i + 1) % p] for i, s in enumerate(segs)):
        return None
    r = wrap(np.array([s.phi[1] for s in segs]) - np.roll(phis, -1))
    if row is None:
        return segs, r
    return segs, np.append(r, row[0] * phis[0] + row[1] * mu - target)


def _h_mu(oscillator, phis, dirs, mu):
    """dH/dmu at each phi_i (central differences), or None."""
    h = FD_STEP * max(1.0, abs(mu))
    up, down = (images(oscillator, phis, dirs, m) for m in (mu + h, mu - h))
    return None if up is None or down is None else wrap(up - down) / (2.0 * h)


def images(oscillator, phis, dirs, mu):
    """H(phi_i) at mu for every i (one breakaway from each (phi_i, d_i)), or None where a
    step stops early or mu is not a valid parameter value."""
    segs = _steps(oscillator, phis, dirs, mu)
    return None if segs is None else np.array([s.phi[1] for s in segs])


def _steps(oscillator, phis, dirs, mu):
    """The walks of one breakaway from each (phi_i, d_i) at mu, or None where mu is not a
    valid parameter value or a step stops early."""
    try:
        osc = oscillator(mu)
    except ValueError:
        return None
    segs = [iterate(osc, phis[i], int(dirs[i]), 1) for i in range(len(phis))]
    return None if any(not s.ok for s in segs) else segs


def _newton_step(segs, F, row, h_mu):
    """Newton's step for (phi_0 .. phi_{p-1}[, mu]), at most 0.5 rad long (R is an angle)."""
    p = len(segs)
    n = p + (row is not None)
    J = np.zeros((n, n))
    i = np.arange(p)
    J[i, i] = [s.derivative[0] for s in segs]
    J[i, (i + 1) % p] -= 1.0
    if row is not None:
        J[:p, p] = h_mu
        J[p, 0], J[p, p] = row
    try:
        step = np.linalg.solve(J, -F)
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(step)):
        return None
    return step * min(1.0, 0.5 / max(np.max(np.abs(step)), 1e-300))


def _closed(osc, phis, dirs, segs, r) -> Walk | None:
    """The walk of the shooting solution (module docstring)."""
    p = len(phis)
    whole = iterate(osc, phis[0], int(dirs[0]), p)
    der = np.array([s.derivative[0] for s in segs])
    worst = int(np.argmax(np.abs(r)))
    return dataclasses.replace(
        whole, phi=np.append(np.mod(phis, 2 * math.pi), segs[-1].phi[1]),
        direction=np.append(dirs, segs[-1].direction[1]).astype(np.int8), derivative=der,
        residual=float(r[worst]), multiplier=math.prod(der.tolist()))
