"""An independent 20-digit reference for the slip of a friction law (issue 21 tests).

mpmath.odefun (a Taylor series method at the working precision) integrates the slip
x'' = -lam x' - x - sig mu(sig (x' - x_v)) + F(t) from a given start, with the law written
here again with mpmath functions (not the package's); the first root of w = x' - x_v is
bracketed by sampling its sign on a fine grid and polished by mpmath.findroot.  The stick
that follows is the package-independent closed form x = x0 + x_v s with the breakaway where
|G| = mu(0), G = -lam x_v - x + F(t).

``reference_run``: a whole run in double precision by scipy's solve_ivp (DOP853).
"""

import mpmath as mp
import numpy as np
from scipy.integrate import solve_ivp
from reference import float_forcing
from scipy.optimize import brentq

DPS = 20


def law_mu(law):
    """mu(s) of a law object of stickslip.friction, in mpmath."""
    name = type(law).__name__
    if name == "Stribeck":
        # a whole shape with the signed s: analytic through s = 0, as the series engine
        # continues it (mpmath's Taylor series need that at a tangential start); a real
        # shape of |s| (it has no continuation; its slips keep s >= 0)
        st, kin, vs, b = (mp.mpf(law.static), mp.mpf(law.kinetic), mp.mpf(law.vs),
                          mp.mpf(law.viscous))
        n, p = int(law.shape), mp.mpf(law.shape)
        if n == law.shape:
            return lambda s: kin + (st - kin) * mp.exp(-(s / vs) ** n) + b * s
        return lambda s: kin + (st - kin) * mp.exp(-(abs(s) / vs) ** p) + b * s
    if name == "Rational":
        st, de = mp.mpf(law.static), mp.mpf(law.delta)
        return lambda s: st / (1 + de * s)
    if name == "Coulomb":
        return lambda s: mp.mpf(law.kinetic)
    raise ValueError(name)


class LawReference:
    def __init__(self, osc, mu=None):
        """mu: the law in mpmath (a Custom law's), else written here from the law's fields."""
        mp.mp.dps = DPS
        self.osc = osc
        self.lam, self.xv = mp.mpf(osc.lam), mp.mpf(osc.xv)
        self.mu = law_mu(osc.law) if mu is None else mu
        self.mu0 = mp.mpf(osc.xfs)
        amps, mults, phases = osc.harmonics()
        self.harm = [(mp.mpf(a), mp.mpf(n) * mp.mpf(osc.omega), mp.mpf(p))
                     for a, n, p in zip(amps, mults, phases)]

    def F(self, t):
        return sum((a * mp.cos(om * t + p) for a, om, p in self.harm), mp.mpf(0))

    def slip_root(self, t0, x0, v0, sig, t_guess, grid=400):
        """First root t > t0 of w in slip direction sig, searched up to 1.5 (t_guess - t0)
        past t0: (t_root, x there, sampled w values before it all of sign sig)."""
        t0, x0, v0 = mp.mpf(t0), mp.mpf(x0), mp.mpf(v0)
        lam, xv, mu, F = self.lam, self.xv, self.mu, self.F

        def rhs(t, y):
            return [y[1], -lam * y[1] - y[0] - sig * mu(sig * (y[1] - xv)) + F(t)]
        sol = mp.odefun(rhs, t0, [x0, v0])
        span = 1.5 * (mp.mpf(t_guess) - t0)
        prev = t0
        for i in range(1, grid + 1):
            t = t0 + span * i / grid
            w = sol(t)[1] - xv
            if sig * w <= 0:
                root = mp.findroot(lambda tt: sol(tt)[1] - xv, (prev, t), solver="anderson")
                return root, sol(root)[0]
            prev = t
        return None, None

    def breakaway(self, t0, x0, t_guess, grid=400):
        """First time after t0 at which |G| = mu(0) on a stick from (t0, x0)."""
        t0, x0 = mp.mpf(t0), mp.mpf(x0)
        G = lambda t: -self.lam * self.xv - (x0 + self.xv * (t - t0)) + self.F(t)
        span = 1.5 * (mp.mpf(t_guess) - t0)
        prev = t0
        for i in range(1, grid + 1):
            t = t0 + span * i / grid
            if abs(G(t)) >= self.mu0:
                d = 1 if G(t) > 0 else -1
                return mp.findroot(lambda tt: d * G(tt) - self.mu0, (prev, t),
                                   solver="anderson")
            prev = t
        return None

    def event_time(self, ev, i, h=None):
        """The 20-digit time of the event that ends segment i of the events ev, from the
        engine's own start of that segment: the slip's first root of w (by ``slip_root``,
        mpmath's Taylor series, or by ``rk4_slip_root`` with step h where h is given) or
        the stick's breakaway; None where none was found."""
        if ev.mode[i] == 0:
            return self.breakaway(ev.time[i], ev.x[i], ev.time[i + 1])
        args = (ev.time[i], ev.x[i], ev.v[i], int(ev.mode[i]), ev.time[i + 1])
        return self.slip_root(*args)[0] if h is None else rk4_slip_root(self, *args, h=h)[0]

    def check_event_times(self, ev, segments, tol=1e-10, h=None):
        """Assert that the first ``segments`` segments of ev end within tol of their
        20-digit event times (``event_time``); the set of the segments' kinds."""
        kinds = set()
        for i in range(segments):
            t_ref = self.event_time(ev, i, h)
            assert t_ref is not None, (i, ev.kind[i])
            assert abs(float(t_ref) - ev.time[i + 1]) <= tol, (i, ev.kind[i], float(t_ref))
            kinds.add(str(ev.kind[i]))
        return kinds


def reference_run(osc, t_end):
    """Events of a run from rest on the belt at t = 0, x = 0: slips by solve_ivp (DOP853,
    rtol 1e-12) with terminal events on w = 0, sticks in closed form with brentq."""
    lam, xv, mu0 = osc.lam, osc.xv, osc.xfs
    law = osc.law
    F, F1 = osc.forcing, float_forcing(osc)        # vectorised; float(F(t)) bit for bit
    # G(t) on a stick from (t0, x0), vectorised in t as F is (the bracketing grid at once)
    G = lambda t, t0, x0: -lam * xv - (x0 + xv * (t - t0)) + F(t)
    t, x, mode, events = 0.0, 0.0, 0, []
    while t < t_end and len(events) < 400:
        if mode == 0:
            grid = np.linspace(t, t + 60.0, 60001)
            g = np.abs(G(grid, t, x)) - mu0
            i = int(np.argmax(g[1:] >= 0)) + 1
            tb = brentq(lambda s: abs(float(G(s, t, x))) - mu0, grid[i - 1], grid[i],
                        xtol=1e-15)
            mode = 1 if G(tb, t, x) > 0 else -1
            x, t = x + xv * (tb - t), tb
            events.append(("stick-slip", t))
            continue
        sig = mode

        def rhs(s, y):
            return [y[1], -lam * y[1] - y[0] - sig * law.mu(sig * (y[1] - xv)) + F1(s)]
        ev = lambda s, y: y[1] - xv
        ev.terminal, ev.direction = True, -sig
        sol = solve_ivp(rhs, (t, t + 200.0), [x, xv], method="DOP853", rtol=1e-12,
                        atol=1e-13, events=ev, first_step=1e-6)
        t, x = float(sol.t_events[0][0]), float(sol.y_events[0][0][0])
        Gs = float(G(t, t, x))
        if abs(Gs) <= mu0:
            mode = 0
            events.append(("slip-stick", t))
        else:
            mode = 1 if Gs > 0 else -1
            events.append(("reversal", t))
    return events


def rk4_slip_root(ref, t0, x0, v0, sig, t_guess, h=2e-3):
    """First root of w = x' - x_v after t0 on a slip in direction sig, by classical RK4 at
    ``DPS`` digits with Richardson extrapolation (steps h and h/2: error O(h^5)), for laws
    whose slip from belt speed is not analytic in t (a Stribeck shape that is not whole:
    s^shape with s ~ t^2 has a branch point at the start, where mpmath.odefun's Taylor
    series crawl); the steps grow from h / 4096 by doubling, so the start's low smoothness
    costs no accuracy.  Returns (t_root, x there, the extrapolation's size at the root: a
    measure of the reference's own error)."""
    mp.mp.dps = DPS
    lam, xv, mu, F = ref.lam, ref.xv, ref.mu, ref.F

    def f(t, y):
        return (y[1], -lam * y[1] - y[0] - sig * mu(sig * (y[1] - xv)) + F(t))

    def rk4(t, y, dt):
        k1 = f(t, y)
        k2 = f(t + dt / 2, [y[i] + dt / 2 * k1[i] for i in (0, 1)])
        k3 = f(t + dt / 2, [y[i] + dt / 2 * k2[i] for i in (0, 1)])
        k4 = f(t + dt, [y[i] + dt * k3[i] for i in (0, 1)])
        return [y[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in (0, 1)]

    def step(t, y, dt):
        """(Richardson's value of one step dt, its correction's size)."""
        coarse = rk4(t, y, dt)
        fine = rk4(t + dt / 2, rk4(t, y, dt / 2), dt / 2)
        return [(16 * fine[i] - coarse[i]) / 15 for i in (0, 1)], abs(fine[1] - coarse[1])

    t, y = mp.mpf(t0), [mp.mpf(x0), mp.mpf(v0)]
    h, t_stop = mp.mpf(h), mp.mpf(t0) + 1.5 * (mp.mpf(t_guess) - mp.mpf(t0))
    dt = h / 2 ** 12          # graded from the start (where the law is least smooth) to h
    while t < t_stop:
        y1, _ = step(t, y, dt)
        if sig * (y1[1] - xv) <= 0 and t > t0:
            tau = mp.findroot(lambda d: step(t, y, d)[0][1] - xv, (mp.mpf(0), dt),
                              solver="anderson")
            yr, corr = step(t, y, tau)
            return t + tau, yr[0], corr
        t, y, dt = t + dt, y1, min(2 * dt, h)
    return None, None, None
