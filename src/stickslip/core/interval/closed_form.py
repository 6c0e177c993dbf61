"""Ball enclosures (python-flint ``arb``) of the seed oscillator's closed-form motion.

The same formulas as ``_kernels/closed_form.py`` (paper eqs. 8-14, 19), written for balls: every
function returns a ball that contains the exact value for every point of its ball arguments.
The arithmetic is arb's (rigorous exp, sin, cos); nothing here rounds by hand.

The system is the one the parameters define exactly: each float parameter is taken as the
exact double it is, and the base frequency is omega = eta / N computed in ball arithmetic (the
kernels round it to a double; the difference, ~1e-16 relative, is far inside every box a proof
uses).  Time is absolute time tau (a proof spans a few forcing periods, so no reduction modulo
the period is needed at 128 bits).

Slip in direction sig from (t0, x0, v0):

    x(t0 + s) = -sig x_fk + x_h(s) + x_p(t0 + s),
    x_p(t)    = Re sum_k a_k e^{i(Omega_k t + psi_k)} / (1 - Omega_k^2 + i lam Omega_k),
    x_h(s)    = e^{-lam s/2} [X c(s) + (V + lam X/2) S(s)],   X = x0 + sig x_fk - x_p(t0),
    v_h(s)    = e^{-lam s/2} [V c(s) - (X + lam V/2) S(s)],   V = v0 - x_p'(t0),

with c = cos ps | 1 | cosh ps and S = sin(ps)/p | s | sinh(ps)/p for lam < 2 | = 2 | > 2,
p = sqrt|1 - lam^2/4|.  Stick: x = x1 + x_v (t - t1), needed friction
G(t) = -lam x_v - x + F(t) (eq. 14), G'(t) = F'(t) - x_v.
"""

from __future__ import annotations

from dataclasses import dataclass

from flint import acb, arb

__all__ = ["BallModel", "BALL_PARAMETERS", "SlipStart", "hull"]

PREC = 128           # working precision of the proofs, bits


def hull(lo, hi) -> arb:
    """The smallest ball arb gives that contains both lo and hi (numbers or balls)."""
    return arb(lo).union(arb(hi))


@dataclass(frozen=True)
class SlipStart:
    """A slip segment's start: time t0, direction sig and the free part's initial values."""
    t0: arb
    sig: int
    X: arb
    V: arb


#: the parameters a BallModel can take as balls (a proof over a parameter interval)
BALL_PARAMETERS = ("eta", "u0", "lam", "xfk", "xfs", "xv")


def check_balls(osc, balls) -> dict:
    """The parameter balls {name: arb}, names checked (ValueError naming the allowed)."""
    balls = dict(balls or {})
    bad = [n for n in balls if n not in BALL_PARAMETERS or (n == "u0" and osc.is_general)]
    if bad:
        raise ValueError(f"parameter {bad[0]!r} cannot be a ball; allowed: "
                         f"{', '.join(BALL_PARAMETERS)} (u0 only for the paper's forcing)")
    return {n: arb(v) for n, v in balls.items()}


class BallModel:
    """The one-mass Coulomb oscillator (``stickslip.Oscillator``) in ball arithmetic.

    balls: {parameter: arb ball} replaces those parameters by balls (every enclosure then
    holds for every parameter value in its ball), e.g. {"eta": arb(2.46, 1e-9)}.

    Call under ``flint.ctx.workprec(PREC)`` (the proofs do): the constants are made at the
    precision in force when the model is built.
    """

    def __init__(self, osc, balls=None):
        balls = check_balls(osc, balls)

        def par(name):
            return balls[name] if name in balls else arb(getattr(osc, name))
        self.lam, self.xfk, self.xfs, self.xv = (par(n) for n in ("lam", "xfk", "xfs", "xv"))
        self.omega = par("eta") / osc.N
        self.period = 2 * arb.pi() / self.omega
        if osc.is_general:
            amps, mults, phases = osc.harmonics()
            harm = zip(map(arb, amps), mults, map(arb, phases))
        else:                                  # the paper's u0 cos(eta t) + u0 cos(M/N eta t)
            harm = ((par("u0"), n, arb(0)) for n in (osc.N, osc.M))
        self.harm = [(a, self.omega * n, ps) for a, n, ps in harm]
        # steady response per unit forcing, 1/(1 - Om^2 + i lam Om)
        dens = [acb(1 - om * om, self.lam * om) for _, om, _ in self.harm]
        resonant = any(d.real.contains(0) and d.imag.contains(0) for d in dens)
        self.resp = [] if resonant else [1 / d for d in dens]
        self.hl = self.lam / 2
        kappa = 1 - self.hl * self.hl          # exact for a double lam: 128 bits hold lam^2
        self.kind = 1 if kappa > 0 else (-1 if kappa < 0 else 0)
        self.p = abs(kappa).sqrt()
        #: why the closed form cannot be enclosed here ("" where it can)
        law = osc.friction               # None: Coulomb, from xfs and xfk
        self.unsupported = (
            f"the friction law {type(law).__name__} is not Coulomb: the ball arithmetic "
            f"encloses the closed form of a Coulomb slip only (a constant kinetic force), "
            f"so no orbit of this law can be proven here" if law is not None else
            "a harmonic is at resonance (lam = 0, n omega = 1): the closed form's steady "
            "response does not exist" if resonant else
            "the damping ball contains both sides of critical damping (lam = 2)"
            if self.kind == 0 and not kappa.is_exact() else "")

    # -- the forcing and its steady response -------------------------------------------
    def _phasors(self, t):
        return [acb(0, om * t + ps).exp() for _, om, ps in self.harm]

    def forcing(self, t, k: int = 0) -> arb:
        """F^(k)(t), F = sum a cos(Omega t + psi): Re sum a (i Omega)^k e^{i(Omega t + psi)}."""
        total = arb(0)
        for (a, om, _), z in zip(self.harm, self._phasors(t)):
            total += a * (acb(0, om) ** k * z).real
        return total

    def steady(self, t) -> tuple[arb, arb]:
        """(x_p, x_p') at t: the steady response to every harmonic."""
        xp = vp = arb(0)
        for (a, om, _), z, r in zip(self.harm, self._phasors(t), self.resp):
            w = a * r * z
            xp += w.real
            vp += (acb(0, om) * w).real
        return xp, vp

    def free(self, s) -> tuple[arb, arb]:
        """(e^{-lam s/2} c(s), e^{-lam s/2} S(s)): the free motion's two functions."""
        e = (-self.hl * s).exp()
        if self.kind > 0:
            return e * (self.p * s).cos(), e * (self.p * s).sin() / self.p
        if self.kind == 0:
            return e, e * s
        return e * (self.p * s).cosh(), e * (self.p * s).sinh() / self.p

    # -- slip ----------------------------------------------------------------------------
    def slip_start(self, t0, x0, v0, sig: int) -> SlipStart:
        """The free part's initial values (X, V) of a slip in direction sig from (t0, x0, v0)."""
        xp, vp = self.steady(t0)
        return SlipStart(t0, sig, x0 + sig * self.xfk - xp, v0 - vp)

    def slip(self, st: SlipStart, s) -> tuple[arb, arb, arb]:
        """(x, x', x'') at t0 + s of the slip st (x'' from the equation of motion)."""
        ec, es = self.free(s)
        xp, vp = self.steady(st.t0 + s)
        x = -st.sig * self.xfk + ec * st.X + (st.V + self.hl * st.X) * es + xp
        v = ec * st.V - (st.X + self.hl * st.V) * es + vp
        return x, v, self.acceleration(st.t0 + s, x, v, st.sig)

    def acceleration(self, t, x, v, sig: int) -> arb:
        """x'' = -lam x' - x - sig x_fk + F(t) in slip direction sig."""
        return -self.lam * v - x - sig * self.xfk + self.forcing(t)

    def relative_velocity(self, v, sig: int) -> arb:
        """The slip's switching function sig (x' - x_v): > 0 while the slip lasts."""
        return sig * (v - self.xv)

    def transition(self, s, ux, uv) -> tuple[arb, arb]:
        """Psi(s) (ux, uv), Psi the free motion's transition matrix (the variations)."""
        ec, es = self.free(s)
        return ((ec + self.hl * es) * ux + es * uv, -es * ux + (ec - self.hl * es) * uv)

    # -- stick ---------------------------------------------------------------------------
    def needed_friction(self, t, x) -> arb:
        """G = -lam x_v - x + F(t): the friction that keeps the mass at x stuck (eq. 14)."""
        return -self.lam * self.xv - x + self.forcing(t)

    def stick_friction(self, t1, x1, u) -> tuple[arb, arb]:
        """(G, G') at t1 + u along a stick that began at (t1, x1): x = x1 + x_v u."""
        t = t1 + u
        return self.needed_friction(t, x1 + self.xv * u), self.forcing(t, 1) - self.xv

    def inside_stick(self, G) -> bool:
        """|G| < x_fs proven for every point of the ball G: the stick holds."""
        return bool(G < self.xfs) and bool(G > -self.xfs)

    def reverses(self, G, sig: int) -> bool:
        """sig G < -x_fs proven: at belt speed the slip sig cannot stick and turns round."""
        return bool(sig * G < -self.xfs)

    def breakaway_excess(self, G, d: int) -> arb:
        """d G - x_fs: the switching function of a stick towards d (0 at the breakaway)."""
        return d * G - self.xfs

    def breakaway_x(self, t, d: int) -> arb:
        """The breakaway position into slip direction d at time t (eq. 19)."""
        return -self.lam * self.xv - d * self.xfs + self.forcing(t)

    # -- phase -----------------------------------------------------------------------------
    def time(self, phi) -> arb:
        """tau = phi / omega (eq. 16)."""
        return arb(phi) / self.omega

    def phase(self, tau) -> arb:
        """omega tau, not reduced (the lift of eq. 16 to the line)."""
        return self.omega * tau
