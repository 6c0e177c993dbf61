"""The compiled closed forms (slip eqs. 8-11, stick eq. 12, needed friction eq. 14) against
the 40-digit mpmath reference, in every damping regime and through resonance.

Error scale: relative to the sizes actually present (start state, friction, forcing and the
secular growth a*s of a resonant harmonic), never to the response amplitude beta: near
resonance beta is huge while the motion is not, and a split into particular + free part
that cancels two beta-sized terms would fail this test.
"""

import numpy as np
import pytest
from reference import Reference  # tests/ is on sys.path (pytest prepend import mode)

import stickslip as ss
from stickslip._kernels.closed_form import free_transition, needed_friction
from stickslip._kernels.engine import segment_state

REL = 2e-13

REGIMES = {
    "undamped paper": ss.Oscillator(eta=2.304, M=3, N=5),
    "light lam=0.1": ss.Oscillator(eta=2.304, M=3, N=5, lam=0.1),
    "lam=1.5": ss.Oscillator(eta=0.9, M=2, N=3, lam=1.5, u0=1.0),
    "critical lam=2": ss.Oscillator(eta=1.2, lam=2.0, u0=3.0),
    "just below 2": ss.Oscillator(eta=1.2, lam=2.0 - 1e-9, u0=3.0),
    "just above 2": ss.Oscillator(eta=1.2, lam=2.0 + 1e-9, u0=3.0),
    "over-damped lam=3": ss.Oscillator(eta=0.7, M=2, lam=3.0, u0=6.0),
    "strongly over-damped lam=40": ss.Oscillator(eta=0.7, M=2, lam=40.0, u0=6.0),
    "M=9 N=1": ss.Oscillator(eta=0.8, M=9, N=1),
    "exact resonance eta=1": ss.Oscillator(eta=1.0, u0=0.25),
    "resonance eta=1+1e-9": ss.Oscillator(eta=1.0 + 1e-9, u0=0.25),
    "resonance eta=1-1e-12": ss.Oscillator(eta=1.0 - 1e-12, u0=0.25),
    "near resonance eta=1+1e-3": ss.Oscillator(eta=1.0 + 1e-3, u0=0.25),
    "second harmonic resonant": ss.Oscillator(eta=0.5, M=2, N=1, u0=0.5),
    "tiny damping at resonance": ss.Oscillator(eta=1.0, lam=1e-7, u0=0.25),
    "general with phases": ss.Oscillator.general(0.7, amplitudes=(1.0, 0.5, 0.3),
                                                 multiples=(1, 2, 5), phases=(0.3, -1.0, 2.0),
                                                 lam=0.05, xfk=1.0, xfs=1.6, xv=0.8),
}


def random_points(osc, rng, n):
    """n (r0, x0, v0, sig, s): start phase within a period, start state, slip time."""
    r0 = rng.uniform(0.0, osc.period, n)
    x0 = rng.uniform(-6.0, 6.0, n)
    v0 = rng.uniform(-3.0, 3.0, n)
    sig = rng.choice([-1, 1], n)
    s = np.concatenate([rng.uniform(0.0, 1e-3, n // 4), rng.uniform(0.0, 60.0, n - n // 4)])
    return zip(r0, x0, v0, sig, s)


@pytest.mark.parametrize("name", list(REGIMES))
def test_slip_closed_form(name, rng):
    osc = REGIMES[name]
    ref = Reference(osc)
    amp = sum(osc.harmonics()[0])
    worst = 0.0
    for r0, x0, v0, sig, s in random_points(osc, rng, 24):
        x, v = segment_state(osc._row, int(sig), r0, x0, v0, s)
        xr, vr, _ = ref.slip(r0, x0, v0, int(sig))(ref.ctx.mpf(r0) + s)
        xr, vr = float(xr), float(vr)
        scale = 1 + abs(x0) + abs(v0) + osc.xfk + amp * (1 + s) + abs(xr) + abs(vr)
        err = max(abs(x - xr), abs(v - vr)) / scale
        worst = max(worst, err)
    print(f"{name}: worst relative error {worst:.1e}")
    assert worst <= REL


@pytest.mark.parametrize("lam", [0.0, 0.3, 1.999999, 2.0, 2.000001, 2.5, 10.0, 1e3])
def test_free_transition(lam):
    """(e^{-lam s/2} c(s), e^{-lam s/2} S(s)) in all regimes, long times included
    (the over-damped form must neither overflow nor cancel)."""
    osc = ss.Oscillator(lam=lam)
    ref = Reference(osc)
    # oscillatory regimes only up to s = 150: the double p = sqrt(1 - lam^2/4) carries a
    # relative rounding of 1e-16, i.e. 1e-16 p s in the phase (the engine restarts long
    # segments every 64 periods for this reason)
    long = [4000.0] if lam >= 2.0 or lam == 0.0 else []
    for s in [0.0, 1e-8, 0.3, 2.0, 17.0, 150.0] + long:
        ec, eS = free_transition(osc._row, s)
        eS_ref = ref.free(0, 1, ref.ctx.mpf(s))[0]
        ec_ref = ref.free(1, 0, ref.ctx.mpf(s))[0] - ref.lam / 2 * eS_ref
        scale = float(abs(ec_ref) + abs(eS_ref)) + 1e-300
        assert abs(ec - float(ec_ref)) <= REL * scale, (s, ec, float(ec_ref))
        assert abs(eS - float(eS_ref)) <= REL * scale, (s, eS, float(eS_ref))


@pytest.mark.parametrize("name", ["undamped paper", "M=9 N=1", "general with phases",
                                  "over-damped lam=3"])
def test_stick_closed_form_and_needed_friction(name, rng):
    """Stick: x = x0 + xv s (eq. 12); G = -lam xv - x + F(t) and G' = F' - xv (eq. 14)."""
    osc = REGIMES[name]
    ref = Reference(osc)
    for r0, x0, v0, sig, s in random_points(osc, rng, 16):
        x, v = segment_state(osc._row, 0, r0, x0, v0, s)
        assert v == osc.xv
        assert abs(x - (x0 + osc.xv * s)) <= 1e-15 * (abs(x0) + abs(osc.xv * s))
        t = r0 + s
        G, G1 = needed_friction(osc._row, t, x)[:2]
        Gr, G1r = ref.needed_friction(ref.ctx.mpf(t), x)
        assert abs(G - float(Gr)) <= REL * (1 + abs(x) + osc.lam + sum(osc.harmonics()[0]))
        assert abs(G1 - float(G1r)) <= REL * (1 + osc.eta * 10 * sum(osc.harmonics()[0]))


def test_reference_slip_satisfies_the_equation():
    """Check of the reference itself: its slip closed form solves eq. (6) (by numerical
    differentiation at 40 digits) and meets its initial values."""
    for osc in (REGIMES["light lam=0.1"], REGIMES["exact resonance eta=1"],
                REGIMES["critical lam=2"], REGIMES["over-damped lam=3"]):
        ref = Reference(osc)
        c = ref.ctx
        sig = -1
        f = ref.slip(0.7, 1.3, -0.4, sig)
        x0, v0, _ = f(c.mpf(0.7))
        assert abs(x0 - c.mpf(1.3)) < 1e-35 and abs(v0 - c.mpf(-0.4)) < 1e-35
        for t in (c.mpf(1), c.mpf(9.5)):
            x, v, acc = f(t)
            assert abs(c.diff(lambda u, f=f: f(u)[0], t) - v) < 1e-25
            xpp = c.diff(lambda u, f=f: f(u)[0], t, 2)
            rhs = -ref.lam * v - x - sig * ref.xfk + ref.forcing(t)[0]
            assert abs(xpp - rhs) < 1e-20
            assert abs(acc - rhs) < 1e-30
