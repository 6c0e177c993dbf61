"""The physics the analysis reads: every formula of the model that the layers above core use.

The analysis (periodic orbits, grazings, tangent breakaways, attractor starts) asks these
functions for the needed friction, the stick limit, the breakaway state, the forcing's
derivatives, the slip at belt speed and the state dimension; it writes none of them itself
(tests/test_architecture.py checks it).  A model family other than the seed's one-mass
Coulomb oscillator provides the same functions for its model (docs/architecture.md, "What a
new model provides").  The compiled engine keeps its own copies, written for Numba
(``_kernels/closed_form.py: needed_friction``, ``forced_response``); these are the Python
side, for floats or NumPy arrays, and agree with it to rounding (tests/test_physics.py).

The seed model (Cheng & Zu, eqs. 6, 14, 19) stuck on the belt, x' = x_v:

    G(tau) = -lam x_v - x + F(tau)           the needed friction: the force the belt must
                                             supply to keep x'' = 0 (eq. 14)
    |G| <= x_fs                              the stick holds (x_fs = mu(0), the most the
                                             friction law gives at zero relative speed)
    x_n = -lam x_v - d x_fs + F(phi_n/omega) the breakaway into slip direction d (eq. 19)

Each expression is evaluated in the order written here and in the code: the results of the
analysis are bit-identical to the formulas it used to write out (a - b + c is not a + c - b
in floating point).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["state_dimension", "forcing_derivative", "needed_friction",
           "needed_friction_derivative", "needed_friction_along", "stick_margin",
           "breakaway_excess", "breakaway_x", "slip_at_belt_speed", "stuck_bound",
           "is_unforced", "slip_acceleration", "steady_sliding", "sliding_damping"]


def state_dimension(osc) -> int:
    """Dimension of the state space: (x, x'), 2 for the one-mass oscillator."""
    return 2


def forcing_derivative(osc, tau: float, k: int) -> float:
    """d^k F / d tau^k at tau (k = 1, 2, 3) of F = sum a_j cos(n_j omega tau + psi_j)."""
    amps, mults, phases = osc.harmonics()
    total = 0.0
    for a, n, p in zip(amps, mults, phases):
        om = n * osc.omega
        arg = om * tau + p
        total += a * om ** k * (-math.sin(arg) if k == 1 else -math.cos(arg) if k == 2
                                else math.sin(arg))
    return total


def needed_friction(osc, tau, x):
    """G = -lam x_v - x + F(tau): the friction force that keeps the mass at x stuck on the
    belt at time tau (eq. 14); tau and x floats or arrays of one shape."""
    f = osc.forcing(tau)
    return -osc.lam * osc.xv - x + (float(f) if f.ndim == 0 else f)


def needed_friction_derivative(osc, tau: float, k: int) -> float:
    """d^k G / d tau^k at tau along a stick (x' = x_v), k = 1, 2, 3: G' = F' - x_v,
    G'' = F'', G''' = F'''."""
    if k == 1:
        return forcing_derivative(osc, tau, 1) - osc.xv
    return forcing_derivative(osc, tau, k)


def needed_friction_along(osc, r0: float, x0: float):
    """G(s) along a stick that began at time r0 at x0 (the mass moves with the belt,
    x = x0 + x_v s), as a function of the time s since: G(s) = c - x_v s + F(r0 + s) with
    c = -lam x_v - x0 (scalar, for many evaluations on one stick)."""
    harmonics = [(a, n * osc.omega, p) for a, n, p in zip(*osc.harmonics())]
    c = -osc.lam * osc.xv - x0
    xv = osc.xv

    def G(s):
        t = r0 + s
        return c - xv * s + sum(a * math.cos(om * t + p) for a, om, p in harmonics)
    return G


def stick_margin(osc, G):
    """x_fs - |G|: how far the needed friction G lies inside what the stick can hold (> 0 the
    mass stays stuck, < 0 it cannot: a reversal or a breakaway); float or array."""
    return osc.xfs - abs(G)


def breakaway_excess(osc, G, d: int):
    """d G - x_fs: how far G exceeds the static limit in slip direction d (0 at the
    breakaway into d)."""
    return d * G - osc.xfs


def breakaway_x(osc, phi, direction):
    """Position at a breakaway (eq. 19): x = -lam x_v - d x_fs + F(phi/omega)."""
    phi = np.asarray(phi, dtype=float)
    return -osc.lam * osc.xv - np.asarray(direction) * osc.xfs + osc.forcing(phi / osc.omega)


def slip_at_belt_speed(osc, tau: float, G: float, sig: int) -> tuple[float, float]:
    """(x'', x''') of a slip in direction sig at the instant it runs at belt speed (x' = x_v)
    at time tau, G the needed friction there: the friction is -sig mu(0+) = -sig x_fk, so
    x'' = G - sig x_fk and x''' = -(lam + mu'(0+)) x'' - x_v + F'(tau) (d|w|/dt = sig x'':
    a law's slope acts as damping; Coulomb's slope is 0)."""
    acc = G - sig * osc.xfk
    lam = osc.lam if osc.friction is None else osc.lam + osc.friction.dmu(0.0)
    return acc, -lam * acc - osc.xv + forcing_derivative(osc, tau, 1)


def stuck_bound(osc) -> float:
    """X = x_fs + sum |a_k| + |lam x_v|: every position where the mass can stay stuck has
    |x| <= X (from |G| = |-lam x_v - x + F| <= x_fs and |F| <= sum |a_k|)."""
    amps = osc.harmonics()[0]
    return osc.xfs + float(sum(amps)) + abs(osc.lam * osc.xv)


def is_unforced(osc) -> bool:
    """True when F = 0 (u0 = 0, or every amplitude of a general forcing 0): the system is
    autonomous, the self-excited case (steady sliding, a stick-slip limit cycle)."""
    return not any(a != 0.0 for a in osc.harmonics()[0])


def slip_acceleration(osc, tau: float, x: float, v: float, sig: int) -> float:
    """x'' in a slip in direction sig at (tau, x, v): -lam v - x - sig mu(sig (v - x_v)) + F."""
    return (-osc.lam * v - x - sig * osc.law.mu(sig * (v - osc.xv))
            + float(osc.forcing(tau)))


def steady_sliding(osc) -> tuple[float, int]:
    """(x*, sig) of steady sliding, unforced: the mass at rest (x' = 0) so w = -x_v,
    sig = sgn(-x_v), and x'' = 0 = -x* - sig mu(|x_v|): x* = -sig mu(|x_v|)
    (models-and-proofs.md, section 1)."""
    sig = -1 if osc.xv > 0 else 1
    return -sig * osc.law.mu(abs(osc.xv)), sig


def sliding_damping(osc) -> float:
    """lam + mu'(|x_v|): the effective damping of small motions about steady sliding
    (x'' + (lam + mu') x' + x = 0); negative on the falling part of a law: unstable."""
    return osc.lam + osc.law.dmu(abs(osc.xv))
