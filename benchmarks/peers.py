"""Two peer implementations of the oscillator, written from the paper, for the speed benchmark.

Both follow Cheng & Zu eqs. (6)-(14) directly and never import ``stickslip._kernels``; they read
an :class:`stickslip.Oscillator` only through its public fields.  They share one event logic
(:class:`Peer`): slip in direction sig = sgn(x' - x_v) ends where x' = x_v; there the mass sticks
if the needed friction G = -lam x_v - x + F(t) satisfies |G| <= x_fs, else it reverses (slip in
direction sgn G); a stick ends where |G| = x_fs (eq. 14), entering slip in direction sgn G.

(a) :class:`IvpPeer`: what a careful user writes with scipy: ``solve_ivp`` on the slip ODE
    x'' + lam x' + x = -sig x_fk + F(t) and on the stick ODE (x' = x_v, v' = 0), with terminal
    events, restarted at every event.  Events are only detected by sign changes at step ends;
    ``max_step`` keeps the steps shorter than the forcing's features.
(b) :class:`ClosedFormPeer`: the closed forms (eqs. 8-12) in pure Python, switching functions
    sampled on a fixed grid of step ``h`` and each sign change refined with ``brentq`` (the
    paper's approach, section 3.4; like (a) it can step over two close roots or a tangency).

Only under-damped slip (0 <= lam < 2) is implemented: the benchmark runs the paper's case.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

SLIP_STICK, STICK_SLIP, REVERSAL = "slip-stick", "stick-slip", "reversal"


class Peer:
    """Event-to-event motion; subclasses say where a slip or a stick segment ends."""

    def __init__(self, osc):
        if not 0.0 <= osc.lam < 2.0:
            raise ValueError(f"peers need 0 <= lam < 2; got lam={osc.lam!r}")
        self.lam, self.xfk, self.xfs, self.xv = osc.lam, osc.xfk, osc.xfs, osc.xv
        amps, mults, phases = osc.harmonics()
        self.harm = [(a, n * osc.omega, p) for a, n, p in zip(amps, mults, phases)]
        self.t_max = 200.0 * osc.period + 1e3    # longest segment searched

    def forcing(self, t):
        """(F, F') at t."""
        f0 = f1 = 0.0
        for a, om, psi in self.harm:
            f0 += a * math.cos(om * t + psi)
            f1 -= a * om * math.sin(om * t + psi)
        return f0, f1

    def needed(self, t, x):
        """G = -lam x_v - x + F(t): friction needed to hold the mass on the belt (eq. 14)."""
        return -self.lam * self.xv - x + self.forcing(t)[0]

    def slip_end(self, t0, x0, v0, sig):
        """(t, x) at the first t > t0 with x' = x_v, or None."""
        raise NotImplementedError

    def stick_end(self, t0, x0):
        """(t, direction) at the first t > t0 with |G| = x_fs, or None."""
        raise NotImplementedError

    def next_event(self, t, x, v, mode):
        """The next switching event from (t, x, v) in ``mode`` (0 stick, +-1 slip):
        (time, x, kind, mode after), or None if none is found."""
        if mode == 0:
            end = self.stick_end(t, x)
            if end is None:
                return None
            t2, d = end
            return t2, x + self.xv * (t2 - t), STICK_SLIP, d
        while True:
            end = self.slip_end(t, x, v, mode)
            if end is None:
                return None
            t, x = end
            v = self.xv
            G = self.needed(t, x)
            if abs(G) <= self.xfs:
                return t, x, SLIP_STICK, 0
            if (1 if G > 0 else -1) != mode:
                return t, x, REVERSAL, -mode
            # touched belt speed and pushed back: slip goes on

    def events(self, n_events, t0=0.0, x0=0.0):
        """The first n_events events from a stuck start at (t0, x0) (the engine's default
        start is t0 = x0 = 0): a list of (time, x, kind, mode after)."""
        t, x, v = float(t0), float(x0), self.xv
        G = self.needed(t, x)
        mode = 0 if abs(G) <= self.xfs else (1 if G > 0 else -1)
        out = []
        while len(out) < n_events:
            ev = self.next_event(t, x, v, mode)
            if ev is None:
                break
            out.append(ev)
            t, x, _, mode = ev
            v = self.xv
        return out

    def breakaways(self, n, t0=0.0, x0=0.0):
        """Times of the first n stick-to-slip events after a stuck start (map iterates)."""
        times, t, x, mode = [], float(t0), float(x0), 0
        for _ in range(1000 * n):
            if len(times) == n:
                break
            ev = self.next_event(t, x, self.xv, mode)
            if ev is None:
                break
            t, x, kind, mode = ev
            if kind == STICK_SLIP:
                times.append(t)
        return np.array(times)


class IvpPeer(Peer):
    """Peer (a): scipy ``solve_ivp`` with terminal events, restarted at each event."""

    def __init__(self, osc, method="DOP853", rtol=1e-10, atol=1e-12, stick_step=0.25):
        super().__init__(osc)
        self.opts = dict(method=method, rtol=rtol, atol=atol)
        # the stick ODE is trivial, so the error control would take steps longer than the
        # forcing period and step over breakaways: bound them (slip steps need no bound,
        # the tolerance keeps them short)
        self.stick_step = stick_step

    def slip_end(self, t0, x0, v0, sig):
        lam, xfk, xv = self.lam, self.xfk, self.xv

        def rhs(t, y):
            return (y[1], -lam * y[1] - y[0] - sig * xfk + self.forcing(t)[0])

        def belt(t, y):
            return y[1] - xv
        belt.terminal = True
        belt.direction = -sig   # sig (x' - x_v) falls to zero
        sol = solve_ivp(rhs, (t0, t0 + self.t_max), (x0, v0), events=belt, **self.opts)
        if not sol.t_events[0].size:
            return None
        return float(sol.t_events[0][0]), float(sol.y_events[0][0][0])

    def stick_end(self, t0, x0):
        xv, xfs = self.xv, self.xfs

        def rhs(t, y):
            return (xv, 0.0)

        def upper(t, y):
            return self.needed(t, y[0]) - xfs

        def lower(t, y):
            return self.needed(t, y[0]) + xfs
        upper.terminal = lower.terminal = True
        upper.direction, lower.direction = 1, -1
        sol = solve_ivp(rhs, (t0, t0 + self.t_max), (x0, xv), events=(upper, lower),
                        max_step=self.stick_step, **self.opts)
        hits = [(float(te[0]), d) for te, d in zip(sol.t_events, (1, -1)) if te.size]
        return min(hits) if hits else None


class ClosedFormPeer(Peer):
    """Peer (b): closed forms (eqs. 8-12) in pure Python, fixed-step scan + ``brentq``."""

    def __init__(self, osc, h=0.05, xtol=1e-14):
        super().__init__(osc)
        self.h, self.xtol = h, xtol
        lam = self.lam
        self.p = math.sqrt(1.0 - lam * lam / 4.0)
        # steady response of each harmonic (eq. 11): a beta cos(Omega t + psi - theta)
        self.resp = [(a * (1.0 / math.hypot(1.0 - om * om, lam * om)), om, psi,
                      math.atan2(lam * om, 1.0 - om * om)) for a, om, psi in self.harm]

    def particular(self, t):
        xp = vp = 0.0
        for ab, om, psi, th in self.resp:
            xp += ab * math.cos(om * t + psi - th)
            vp -= ab * om * math.sin(om * t + psi - th)
        return xp, vp

    def slip_velocity(self, t0, x0, v0, sig):
        """t -> x'(t) - x_v and t -> x(t) during slip (eqs. 8-10)."""
        lam, p = self.lam, self.p
        xp0, vp0 = self.particular(t0)
        C1 = x0 + sig * self.xfk - xp0
        C2 = (v0 - vp0 + lam / 2 * C1) / p

        def x_of(t):
            u = t - t0
            e = math.exp(-lam * u / 2)
            return -sig * self.xfk + e * (C1 * math.cos(p * u) + C2 * math.sin(p * u)) \
                + self.particular(t)[0]

        def g(t):
            u = t - t0
            e = math.exp(-lam * u / 2)
            c, s = math.cos(p * u), math.sin(p * u)
            vh = e * (p * (-C1 * s + C2 * c) - lam / 2 * (C1 * c + C2 * s))
            return vh + self.particular(t)[1] - self.xv
        return g, x_of

    def _scan(self, funcs, t0):
        """First sign change of any f in funcs (all > 0 just after t0): (t, index)."""
        h = self.h
        ta = t0
        for _ in range(int(self.t_max / h) + 1):
            tb = ta + h
            hits = [(brentq(f, ta, tb, xtol=self.xtol), i) for i, f in enumerate(funcs)
                    if f(tb) <= 0.0]
            if hits:
                return min(hits)
            ta = tb
        return None

    def slip_end(self, t0, x0, v0, sig):
        g, x_of = self.slip_velocity(t0, x0, v0, sig)
        hit = self._scan([lambda t: sig * g(t)], t0)
        if hit is None:
            return None
        return hit[0], x_of(hit[0])

    def stick_end(self, t0, x0):
        xv, xfs = self.xv, self.xfs

        def G(t):
            return self.needed(t, x0 + xv * (t - t0))
        hit = self._scan([lambda t: xfs - G(t), lambda t: xfs + G(t)], t0)
        if hit is None:
            return None
        return hit[0], (1, -1)[hit[1]]
