"""An independent high-precision reference for the dry-friction oscillator (mpmath).

Written from the paper (Cheng & Zu, eqs. 6-14), not from the engine: it never imports
``stickslip._kernels``.  It is slow and simple on purpose.

Model (paper eq. 6, forcing generalised to harmonics of one base frequency omega):

    x'' + lam x' + x = -x_f sgn(x' - x_v) + F(t),   F(t) = sum_k a_k cos(Omega_k t + psi_k),

Omega_k = n_k omega.  The base frequency is the double ``osc.omega`` taken exactly (the engine
works with that double too); everything else is computed in ``DPS``-digit arithmetic.

Slip in direction sig = sgn(x' - x_v) (eqs. 8-11, general harmonics):

    x(t) = -sig x_fk + x_h(t - t0) + sum_k a_k beta_k cos(Omega_k t + psi_k - theta_k),
    beta_k = 1/sqrt((1 - Omega_k^2)^2 + lam^2 Omega_k^2),  theta_k = atan2(lam Omega_k, 1 - Omega_k^2),

and at exact resonance (lam = 0, Omega_k = 1) that harmonic's particular solution is the
secular one (a_k/2)(t - t0) sin(t + psi_k).  The free part x_h has the initial values that make
x(t0) = x0, x'(t0) = v0 (eqs. 9-10), in the form of the damping regime:

    lam < 2: e^{-lam u/2} (C1 cos pu + C2 sin pu),  p = sqrt(1 - lam^2/4)
    lam = 2: e^{-u} (C1 + C2 u)
    lam > 2: C1 e^{r1 u} + C2 e^{r2 u},  r12 = -lam/2 +- sqrt(lam^2/4 - 1).

Stick (eq. 12): x = x0 + x_v (t - t0); the needed friction is G(t) = -lam x_v - x + F(t), and
the mass breaks away when |G| = x_fs (eq. 14), in direction sgn G.

Events are found by a dense bracketing scan (step ``h``) of the switching function, with a
check of every local minimum between scan points (so a pair of close roots or a tangency is
not stepped over), and bisection to DPS digits.
"""

from __future__ import annotations

from dataclasses import dataclass

import mpmath
import numpy as np

DPS = 40
SLIP_STICK, STICK_SLIP, REVERSAL = "slip-stick", "stick-slip", "reversal"


@dataclass(frozen=True)
class RefEvent:
    """A switching event: time t, state (x, v) there, its kind and the mode entered."""
    t: object
    x: object
    v: object
    kind: str
    mode: int


class Reference:
    """The oscillator ``osc`` (a stickslip.Oscillator, read through its public fields)."""

    def __init__(self, osc, dps: int = DPS):
        ctx = mpmath.MPContext()
        ctx.dps = dps
        self.ctx = ctx
        m = ctx.mpf
        self.lam, self.xfk, self.xfs, self.xv = (m(osc.lam), m(osc.xfk), m(osc.xfs),
                                                 m(osc.xv))
        self.omega = m(osc.omega)
        if osc.amplitudes is not None:
            amps, mults, phases = osc.amplitudes, osc.multiples, osc.phases
        else:
            amps, mults, phases = (osc.u0, osc.u0), (osc.N, osc.M), (0.0, 0.0)
        self.harm = [(m(a), n * self.omega, m(p)) for a, n, p in zip(amps, mults, phases)
                     if a != 0.0]
        self.tol = ctx.mpf(10) ** (-(dps - 8))
        # scan step: resolves the fastest forcing harmonic and the free oscillation
        fastest = max([1.0] + [float(om) for _, om, _ in self.harm])
        self.h = 0.1 / fastest

    # -- forcing and the two closed forms ----------------------------------------------
    def forcing(self, t):
        """(F, F') at t."""
        c = self.ctx
        f0 = f1 = c.zero
        for a, om, psi in self.harm:
            f0 += a * c.cos(om * t + psi)
            f1 -= a * om * c.sin(om * t + psi)
        return f0, f1

    def _resonant(self, om) -> bool:
        return self.lam == 0 and om == 1

    def particular(self, t, t0):
        """(x_p, v_p): steady response of every harmonic (secular at exact resonance)."""
        c = self.ctx
        xp = vp = c.zero
        for a, om, psi in self.harm:
            if self._resonant(om):
                u = t - t0
                xp += a / 2 * u * c.sin(t + psi)
                vp += a / 2 * (c.sin(t + psi) + u * c.cos(t + psi))
                continue
            beta = 1 / c.sqrt((1 - om ** 2) ** 2 + (self.lam * om) ** 2)
            theta = c.atan2(self.lam * om, 1 - om ** 2)
            xp += a * beta * c.cos(om * t + psi - theta)
            vp -= a * beta * om * c.sin(om * t + psi - theta)
        return xp, vp

    def free(self, X, V, u):
        """(x_h, v_h) at time u of the free motion x'' + lam x' + x = 0 from (X, V)."""
        c = self.ctx
        lam = self.lam
        if lam < 2:
            p = c.sqrt(1 - lam ** 2 / 4)
            C1 = X
            C2 = (V + lam / 2 * C1) / p
            e = c.exp(-lam * u / 2)
            cs, sn = c.cos(p * u), c.sin(p * u)
            x = e * (C1 * cs + C2 * sn)
            v = e * (p * (-C1 * sn + C2 * cs) - lam / 2 * (C1 * cs + C2 * sn))
            return x, v
        if lam == 2:
            C1, C2 = X, V + X
            e = c.exp(-u)
            return e * (C1 + C2 * u), e * (C2 - C1 - C2 * u)
        q = c.sqrt(lam ** 2 / 4 - 1)
        r1, r2 = -lam / 2 + q, -lam / 2 - q
        C1 = (V - r2 * X) / (r1 - r2)
        C2 = (r1 * X - V) / (r1 - r2)
        e1, e2 = c.exp(r1 * u), c.exp(r2 * u)
        return C1 * e1 + C2 * e2, r1 * C1 * e1 + r2 * C2 * e2

    def slip(self, t0, x0, v0, sig):
        """The slip motion from (t0, x0, v0) in direction sig: a function t -> (x, v, x'')."""
        c = self.ctx
        t0, x0, v0 = c.mpf(t0), c.mpf(x0), c.mpf(v0)
        xp0, vp0 = self.particular(t0, t0)
        X = x0 + sig * self.xfk - xp0
        V = v0 - vp0

        def state(t):
            xh, vh = self.free(X, V, t - t0)
            xp, vp = self.particular(t, t0)
            x = -sig * self.xfk + xh + xp
            v = vh + vp
            acc = -self.lam * v - x - sig * self.xfk + self.forcing(t)[0]
            return x, v, acc
        return state

    def needed_friction(self, t, x):
        """(G, G') = (-lam x_v - x + F(t), F'(t) - x_v) while stuck (eq. 14)."""
        f0, f1 = self.forcing(t)
        return -self.lam * self.xv - x + f0, f1 - self.xv

    # -- root finding ------------------------------------------------------------------
    def _bisect(self, f, a, b, fa=None, fb=None):
        """Root of f in [a, b] with f(a) > 0 >= f(b): Illinois (regula falsi with halving
        of the retained end), which keeps the bracket and converges superlinearly."""
        fa = f(a) if fa is None else fa
        fb = f(b) if fb is None else fb
        side = 0
        for _ in range(400):
            if b - a <= self.tol * (1 + abs(b)) or fb == 0:
                return b
            m = (a * fb - b * fa) / (fb - fa)
            if not a < m < b:
                m = (a + b) / 2
            fm = f(m)
            if fm > 0:
                a, fa = m, fm
                if side == 1:
                    fb /= 2
                side = 1
            else:
                b, fb = m, fm
                if side == -1:
                    fa /= 2
                side = -1
        raise ValueError("reference: root search did not converge")

    def first_root(self, fs, fps, t0, t_max):
        """First t in (t0, t_max] where one of the functions fs reaches 0, all >= 0 at t0.

        Returns (t, index of that function) or None.  Scan step h; at every interior local
        minimum of a scanned function its minimiser (root of f') is located and, if f <= 0
        there, the first root lies before it.
        """
        t0 = self.ctx.mpf(t0)
        found = []
        for i, (f, fp) in enumerate(zip(fs, fps)):
            if f(t0) <= 0 and fp(t0) <= 0:
                raise ValueError("reference: start is not on the allowed side of the switch")
        ta, tb = t0, t0 + self.h
        fa = [f(ta) for f in fs]
        fb = [f(tb) for f in fs]
        for i, f in enumerate(fs):
            if fb[i] <= 0:
                found.append((self._bisect(f, self._leave(f, t0, tb), tb), i))
        while not found and tb < t_max:
            tc = tb + self.h
            fc = [f(tc) for f in fs]
            for i, (f, fp) in enumerate(zip(fs, fps)):
                if fc[i] <= 0:
                    found.append((self._bisect(f, tb, tc, fb[i], fc[i]), i))
                elif fb[i] < fa[i] and fb[i] < fc[i]:
                    # an interior minimum near b: locate it where f' changes sign
                    if not fp(ta) < 0 <= fp(tc):
                        raise ValueError("reference: scan step too coarse for this motion")
                    tm = self._bisect(lambda t, fp=fp: -fp(t), ta, tc)
                    if f(tm) <= 0:
                        found.append((self._bisect(f, ta, tm), i))
            ta, fa, tb, fb = tb, fb, tc, fc
        return min(found) if found else None

    def _leave(self, f, t0, tb):
        """A point in (t0, tb) with f > 0 (f(t0) = 0, f leaves upwards, comes back by tb)."""
        d = (tb - t0) / 2
        while d > self.tol:
            if f(t0 + d) > 0:
                return t0 + d
            d /= 2
        raise ValueError("reference: switching function does not leave zero")

    # -- the next event ----------------------------------------------------------------
    def next_event(self, t0, x0, v0, mode, t_max=None) -> RefEvent | None:
        """The next switching event after (t0, x0, v0) in ``mode`` (0 stick, +-1 slip).

        None if none happens before t_max (default t0 + 200).
        """
        c = self.ctx
        t0, x0 = c.mpf(t0), c.mpf(x0)
        t_max = t0 + 200 if t_max is None else c.mpf(t_max)
        if mode == 0:
            return self._stick_event(t0, x0, t_max)
        sig = int(mode)
        state = self.slip(t0, x0, v0, sig)
        ts = t0
        while True:
            root = self.first_root([lambda t: sig * (state(t)[1] - self.xv)],
                                   [lambda t: sig * state(t)[2]], ts, t_max)
            if root is None:
                return None
            t1 = root[0]
            x1 = state(t1)[0]
            G = self.needed_friction(t1, x1)[0]
            if abs(G) <= self.xfs:
                return RefEvent(t1, x1, self.xv, SLIP_STICK, 0)
            new = 1 if G > 0 else -1
            if new != sig:
                return RefEvent(t1, x1, self.xv, REVERSAL, new)
            ts = t1   # touched belt speed and pushed back: slip goes on

    def _stick_event(self, t0, x0, t_max):
        xv, xfs = self.xv, self.xfs

        def G(t):
            return self.needed_friction(t, x0 + xv * (t - t0))

        g0, g1 = G(t0)
        for d in (1, -1):   # released at once: on or beyond a threshold, pushed outwards
            if d * g0 > xfs or (d * g0 == xfs and d * g1 > 0):
                return RefEvent(t0, x0, xv, STICK_SLIP, d)
        root = self.first_root([lambda t: xfs - G(t)[0], lambda t: xfs + G(t)[0]],
                               [lambda t: -G(t)[1], lambda t: G(t)[1]], t0, t_max)
        if root is None:
            return None
        t2, d = root[0], (1, -1)[root[1]]
        return RefEvent(t2, x0 + xv * (t2 - t0), xv, STICK_SLIP, d)

    def breakaway_state(self, t, direction):
        """(x, v) at a breakaway at t in direction d (eq. 19): x = -lam x_v - d x_fs + F(t)."""
        t = self.ctx.mpf(t)
        return -self.lam * self.xv - direction * self.xfs + self.forcing(t)[0], self.xv

    def next_breakaway(self, t, direction, max_events=100):
        """H in time: the next breakaway after a breakaway at t in ``direction``.

        Returns (time, direction, kinds of the events passed on the way).
        """
        x, v = self.breakaway_state(t, direction)
        mode = direction
        kinds = []
        for _ in range(max_events):
            ev = self.next_event(t, x, v, mode)
            if ev is None:
                raise ValueError("reference: no further event")
            kinds.append(ev.kind)
            if ev.kind == STICK_SLIP:
                return ev.t, ev.mode, tuple(kinds)
            t, x, v, mode = ev.t, ev.x, ev.v, ev.mode
        raise ValueError("reference: no breakaway within max_events events")


def float_forcing(osc):
    """F(t) of the oscillator as a float, for the double-precision references' right-hand
    sides: the sum of ``osc.forcing``, term for term and so bit for bit, with the harmonics
    read once (``osc.forcing`` merges them again at every call: half of a solve_ivp run)."""
    amps, mults, phases = osc.harmonics()
    terms = [(a, n * osc.omega, p) for a, n, p in zip(amps, mults, phases)]

    def F(t):
        f = 0.0
        for a, om, p in terms:
            f += a * np.cos(om * t + p)
        return float(f)
    return F
