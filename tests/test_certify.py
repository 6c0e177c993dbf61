"""certify: computer-assisted proofs of periodic orbits of H in ball arithmetic (issue 24).

Independent checks:
* an mpmath implementation of H at 80 digits (``MpMap``: the slip written with the
  characteristic roots r = -lam/2 +- sqrt(lam^2/4 - 1), not the kernels' / the ball model's
  c(s), S(s) form; the events solved by mpmath's findroot; H' by the complex step
  Im H(tau + i h)/h, not by the variational formulas of the proof): its orbit (findroot on
  R) and multiplier must lie inside the proven enclosures, on the orbits of Fig. 3(b) and on
  orbits at random parameters;
* the known count of Fig. 3(b) at eta = 2.46: four period-1 orbits, two of them stable;
* negative cases: a point that is not an orbit, and a box that contains the grazing-stick
  point of test_orbits_continuation (the float H jumps inside the box: H is discontinuous
  there) must fail with a reason.
"""

import dataclasses
import random

import mpmath as mp
import pytest
from flint import arb, ctx
from test_orbits import HYST

import stickslip as ss
from stickslip import certify, continuation, find_orbit, periodic_orbits
from stickslip.analysis.orbits.residual import iterate

FIG3 = ss.Oscillator(eta=2.46, M=1, N=3)


def real_if(value, t):
    """value as a real number where the time t is real (the complex step makes it complex)."""
    return mp.re(value) if mp.im(t) == 0 else value


class MpMap:
    """H of the seed oscillator in mpmath (dps digits), real or complex time."""

    def __init__(self, osc, dps=80):
        self.dps = dps
        with mp.workdps(dps):
            self.lam, self.xfk, self.xfs, self.xv = (mp.mpf(osc.lam), mp.mpf(osc.xfk),
                                                     mp.mpf(osc.xfs), mp.mpf(osc.xv))
            self.omega = mp.mpf(osc.eta) / osc.N
            amps, mults, phases = osc.harmonics()
            self.h = [(mp.mpf(a), self.omega * n, mp.mpf(p)) for a, n, p in
                      zip(amps, mults, phases)]
            disc = mp.sqrt(mp.mpc(self.lam ** 2 / 4 - 1))
            self.r = (-self.lam / 2 + disc, -self.lam / 2 - disc)

    def F(self, t, k=0):
        return sum(a * mp.re((1j * om) ** k * mp.exp(1j * (om * t + p))) if mp.im(t) == 0
                   else a * ((1j * om) ** k * mp.exp(1j * (om * t + p))
                             + (-1j * om) ** k * mp.exp(-1j * (om * t + p))) / 2
                   for a, om, p in self.h)

    def particular(self, t, k):
        """k-th derivative of the steady response to F (analytic in complex t)."""
        tot = 0
        for a, om, p in self.h:
            for s in (1, -1):
                z = s * 1j * om
                tot += a / 2 * z ** k * mp.exp(s * 1j * (om * t + p)) / (z * z + self.lam * z + 1)
        return real_if(tot, t)

    def slip(self, t0, x0, v0, sig):
        """(x(t), v(t)) functions of the slip from (t0, x0, v0) in direction sig."""
        r1, r2 = self.r
        X = x0 + sig * self.xfk - self.particular(t0, 0)
        V = v0 - self.particular(t0, 1)
        A = (V - r2 * X) / (r1 - r2)
        B = X - A

        def x(t):
            s = t - t0
            return real_if(A * mp.exp(r1 * s) + B * mp.exp(r2 * s) - sig * self.xfk
                           + self.particular(t, 0), t)

        def v(t):
            s = t - t0
            return real_if(A * r1 * mp.exp(r1 * s) + B * r2 * mp.exp(r2 * s)
                           + self.particular(t, 1), t)
        return x, v

    def step(self, t0, d, guide):
        """The next breakaway time after a breakaway at t0 into d (guide: float events)."""
        with mp.workdps(self.dps):
            t, x0, sig = t0, -self.lam * self.xv - d * self.xfs + self.F(t0), d
            for kind, tau, mode in guide:
                if sig != 0:
                    xf, vf = self.slip(t, x0, self.xv, sig)
                    t = mp.findroot(lambda s: vf(s) - self.xv, t + (tau - mp.re(t)))
                    x0 = xf(t)
                    sig = mode
                else:
                    def G(s, t1=t, x1=x0):
                        return -self.lam * self.xv - x1 - self.xv * (s - t1) + self.F(s)
                    t = mp.findroot(lambda s: G(s) - mode * self.xfs, t + (tau - mp.re(t)))
            return t

    def orbit(self, phi, d, guides, k):
        """(phi_0, m) of the orbit near phi: findroot on R, m by complex steps."""
        with mp.workdps(self.dps):
            def tp(tau):
                dd = d
                for g in guides:
                    tau = self.step(tau, dd, g)
                    dd = g[-1][2]
                return tau
            t0 = mp.findroot(lambda t: tp(t) - t - 2 * mp.pi * k / self.omega,
                             mp.mpf(phi) / self.omega)
            h = mp.mpf(10) ** (-self.dps // 2 + 5)
            m, tau, dd = mp.mpf(1), t0, d
            for g in guides:
                m *= mp.im(self.step(tau + 1j * h, dd, g)) / h
                tau = self.step(tau, dd, g)
                dd = g[-1][2]
            return self.omega * t0, m


def exact(v):
    """The mpf v as an exact arb."""
    man, exp = v.man_exp                    # |v| = man 2^exp
    with ctx.workprec(400):
        return (-1 if v < 0 else 1) * arb(int(man)) * arb(2) ** int(exp)


def mp_check(orbit, proof):
    """The 80-digit orbit and multiplier lie inside the proof's enclosures."""
    w = iterate(orbit.osc, float(orbit.phi[0]), int(orbit.direction[0]), orbit.period)
    from stickslip.analysis.certify import _guides
    guides = _guides(orbit.osc, w)
    phi, m = MpMap(orbit.osc).orbit(orbit.phi[0], int(orbit.direction[0]), guides,
                                    w.forcing_periods)
    assert proof.phi[0].contains(exact(phi)), (proof.phi[0], phi)
    assert proof.multiplier.contains(exact(m)), (proof.multiplier, m)


@pytest.fixture(scope="module")
def fig3_orbits():
    return periodic_orbits(FIG3, period=1)


def test_fig3b_four_period_1_orbits_proven_two_stable(fig3_orbits):
    """Fig. 3(b) at eta = 2.46: the four period-1 orbits are proven, two proven stable, the
    others proven unstable (|m| > 1); widths <= 1e-12, mpmath's orbit inside."""
    assert len(fig3_orbits) == 4
    proofs = [certify(o) for o in fig3_orbits]
    assert all(p.ok for p in proofs), [p.reason for p in proofs]
    assert sum(p.stable for p in proofs) == 2
    for o, p in zip(fig3_orbits, proofs):
        assert p.stable == o.stable
        assert p.stable or bool(abs(p.multiplier) > 1)
        assert 2 * float(p.phi[0].rad()) <= 1e-12
        assert p.unique_in.contains(p.phi[0]) and float(p.unique_in.rad()) >= 1e-7
        assert [e.kind for e in p.events] == ["stick", "breakaway"]
        assert abs(float(p.phi[0].mid()) - o.phi[0]) < 1e-12
        mp_check(o, p)
    # the boxes are disjoint: four distinct orbits, each unique in its box
    boxes = sorted((float(p.unique_in.lower()), float(p.unique_in.upper())) for p in proofs)
    assert all(a[1] < b[0] for a, b in zip(boxes, boxes[1:]))


def test_events_are_ordered_and_have_proven_crossings(fig3_orbits):
    """Each event time enclosure is narrow, later than the one before, and its slope has
    the crossing sign: a slip reaches belt speed from above (g' < 0), a breakaway leaves
    the static limit outwards (d G' > 0)."""
    p = certify(fig3_orbits[0])
    t_prev = p.phi[0] / p.orbit.osc.omega
    for e in p.events:
        assert bool(e.time > t_prev) and 2 * float(e.time.rad()) < 1e-12
        assert bool(e.slope < 0) if e.kind == "stick" else bool(e.slope > 0)
        t_prev = e.time


def test_not_an_orbit_fails_with_a_reason(fig3_orbits):
    o = fig3_orbits[0]
    moved = dataclasses.replace(o, phi=o.phi + 1e-3)
    p = certify(moved)
    assert not p.ok and "Newton" in p.reason and p.phi == ()
    assert p.multiplier is None and not p.stable


def test_a_box_with_a_grazing_fails_with_a_reason():
    """Next to the grazing-stick point of test_orbits_continuation (H jumps there) the orbit
    is proven in a small box; a box wide enough to hold the grazing phase (the float H
    jumps inside it) is refused, naming the stick margin."""
    branch = continuation(find_orbit(HYST, period=1), "xv", (0.65, 1.4), ds_max=0.05)
    g = next(sp for sp in branch.special if sp.kind == "grazing-stick")
    osc = HYST.replace(xv=g.value + 1e-6)
    o = find_orbit(osc, phi=g.orbit.phi[0], period=1, direction=-1)
    assert certify(o, radius=1e-10).ok
    wide = 1e-5
    # the float H jumps inside the box: H(phi - wide) is far from H(phi) + H' (-wide)
    h = [iterate(osc, o.phi[0] + s * wide, -1, 1).phi[-1] for s in (-1, 0)]
    assert abs(h[0] - h[1]) > 1e3 * abs(o.multiplier) * wide
    p = certify(o, radius=wide)
    assert not p.ok and ("stick margin" in p.reason or "not proven" in p.reason), p.reason


def random_orbit(rnd, damped):
    """The attractor's orbit (period 1 or 2) at the first random parameters that have one."""
    for _ in range(50):
        osc = ss.Oscillator(eta=rnd.uniform(1.5, 2.7), M=rnd.choice([1, 2]), N=3,
                            u0=rnd.uniform(0.2, 0.4), lam=rnd.uniform(0.02, 0.2) * damped)
        for period in (1, 2):
            try:
                return find_orbit(osc, period=period)
            except ValueError:
                continue
    raise AssertionError("no orbit found")


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_random_orbits_contain_the_mpmath_values(seed):
    """Orbits at random parameters (damped and undamped, periods 1 and 2): proven, narrow,
    and the 80-digit orbit and multiplier inside."""
    o = random_orbit(random.Random(seed), damped=seed % 2 == 0)
    p = certify(o)
    assert p.ok, p.reason
    assert max(2 * float(v.rad()) for v in p.phi) <= 1e-12
    mp_check(o, p)


def test_period_5_orbit_width():
    """The period-5 orbit of Fig. 6 (M = N = 1) before its doubling (test_orbits_continuation):
    proven, every phase enclosure <= 1e-12 wide, the 80-digit orbit inside."""
    osc = ss.Oscillator(eta=1.956, M=1, N=1)
    o = find_orbit(osc, period=5, transient=3000)
    p = certify(o)
    assert p.ok, p.reason
    assert len(p.phi) == 5 and max(2 * float(v.rad()) for v in p.phi) <= 1e-12
    assert all(abs(float(a.mid()) - b) < 1e-10 for a, b in zip(p.phi, o.phi))
    mp_check(o, p)


def test_bad_input():
    with pytest.raises(ValueError, match="PeriodicOrbit"):
        certify(0.9)
    o = find_orbit(FIG3, phi=0.905, period=1, direction=-1)
    for bad in (0.0, -1e-3, 1.0, float("nan")):
        with pytest.raises(ValueError, match="radius"):
            certify(o, radius=bad)


@pytest.mark.parametrize("u0, eta, period", [(1.0, 0.8, 1), (1.5, 0.5, 2)])
def test_orbits_with_a_reversal(u0, eta, period):
    """Orbits whose slip turns round at belt speed (sig G < -x_fs proven there): the
    reversal is a proven event, and the 80-digit orbit and multiplier lie inside."""
    o = find_orbit(ss.Oscillator(eta=eta, M=1, N=1, u0=u0, xfk=1.0), period=period)
    assert "reversal" in o.signature
    p = certify(o)
    assert p.ok, p.reason
    assert [e.kind for e in p.events].count("reversal") == o.signature.count("reversal")
    mp_check(o, p)


@pytest.mark.parametrize("r", [0.8, 1.5])
def test_den_hartog_non_stop_orbit(r):
    """Den Hartog's non-stop motion (test_orbits_strobe's case: x_v = 0, lam = 0,
    x_fs = x_fk = F, force P cos(r tau)) as a fixed point of P, proven by Krawczyk in
    (x, v): its amplitude enclosure (|x| at the proven reversals) contains Den Hartog's
    closed form x0 = P sqrt(V^2 - (F/P)^2 U^2), evaluated in mpmath at 60 digits."""
    from stickslip.analysis.orbits import find_strobe_orbit
    from test_orbits_strobe import F, P, oscillator
    o = find_strobe_orbit(oscillator(r), 1.0, 0.5)
    p = certify(o)
    assert p.ok, p.reason
    assert [e.kind for e in p.events] == ["reversal", "reversal"]
    with mp.workdps(60):
        rr = mp.mpf(r)
        V = 1 / (1 - rr * rr)
        U = mp.sin(mp.pi / rr) / (rr * (1 + mp.cos(mp.pi / rr)))
        x0 = P * mp.sqrt(V * V - (mp.mpf(F) / P) ** 2 * U * U)
        assert p.amplitude.contains(exact(x0)), (p.amplitude, x0)
    assert 2 * float(p.amplitude.rad()) <= 1e-12
    assert p.unique_in[0].contains(p.x) and p.unique_in[1].contains(p.v)
    assert p.stable == o.stable
    # each reversal at |x| = x0 with the slip turning round (|G| > x_fs proven)
    assert all(abs(abs(float(e.x.mid())) - float(x0)) < 1e-12 for e in p.events)


def test_a_strobe_box_off_the_orbit_fails():
    from stickslip.analysis.orbits import find_strobe_orbit
    from test_orbits_strobe import oscillator
    o = find_strobe_orbit(oscillator(0.8), 1.0, 0.5)
    p = certify(dataclasses.replace(o, x=o.x + 1e-3))
    assert not p.ok and "Krawczyk" in p.reason and p.x is None


@pytest.fixture(scope="module")
def fig3_loop():
    """test_orbits_continuation's branch of Fig. 3(b)'s hysteresis loop."""
    return continuation(find_orbit(HYST, period=1), "eta", (2.3, 2.6))


def test_fig3b_folds_proven(fig3_loop):
    """The two folds bounding Fig. 3(b)'s hysteresis loop: proven parameter intervals
    (<= 1e-11 wide) holding the float-located folds; independently (float R on a phase
    grid, test_orbits_continuation.sign_changes), just outside the interval there are two
    period-1 orbits near the fold on one side and none on the other."""
    from test_orbits_continuation import sign_changes
    folds = [sp for sp in fig3_loop.special if sp.kind == "fold"]
    assert len(folds) == 2
    for sp in folds:
        p = certify(sp)
        assert p.ok, p.reason
        assert p.kind == "fold" and p.parameter == "eta"
        assert p.value.contains(arb(sp.value)) and 2 * float(p.value.rad()) <= 1e-11
        d, phi = int(sp.orbit.direction[0]), sp.orbit.phi[0]
        counts = sorted(sign_changes(sp.orbit.osc.replace(eta=float(mu)), phi, 2e-3, d, 1)
                        for mu in (p.value.lower() - 1e-8, p.value.upper() + 1e-8))
        assert counts == [0, 2]


def test_fig6_period_doubling_proven():
    """The period-5 orbit of Fig. 6 doubles in a proven eta interval that holds the float
    located point; independently, the float orbits just outside it have |m| < 1 on one
    side and > 1 on the other."""
    osc = ss.Oscillator(eta=1.956, M=1, N=1)
    branch = continuation(find_orbit(osc, period=5, transient=3000), "eta", (1.95, 1.962),
                          ds_max=0.05)
    sp = next(s for s in branch.special if s.kind == "period-doubling")
    p = certify(sp)
    assert p.ok, p.reason
    assert p.value.contains(arb(sp.value)) and 2 * float(p.value.rad()) <= 1e-9
    d, phi = int(sp.orbit.direction[0]), sp.orbit.phi[0]
    ms = [abs(find_orbit(osc.replace(eta=float(mu)), phi=phi, period=5, direction=d).multiplier)
          for mu in (p.value.lower() - 1e-8, p.value.upper() + 1e-8)]
    assert min(ms) < 1 < max(ms)


def test_special_points_that_are_not_folds_or_doublings_are_refused(fig3_loop):
    end = next(sp for sp in fig3_loop.special if sp.kind == "end")
    with pytest.raises(ValueError, match="fold or a period doubling"):
        certify(end)


def test_cli_certify_writes_exact_balls(tmp_path, capsys):
    """`stickslip certify` proves Fig. 3(b)'s four orbits and writes each enclosure as
    exact decimals: mid and rad read back as Fractions are the arb's own dyadic numbers,
    and the ball [mid - rad, mid + rad] holds the float orbit's phase to 1e-12."""
    import json
    from fractions import Fraction

    from stickslip.face.cli import main
    out = tmp_path / "p.json"
    assert main(["certify", "--M", "1", "--N", "3", "--eta", "2.46", "-o", str(out)]) in (0, None)
    doc = json.loads(out.read_text())
    orbits = doc["orbits"]
    assert len(orbits) == 4 and all(o["ok"] for o in orbits)
    assert sum(o["stable"] for o in orbits) == 2
    proof = certify(find_orbit(FIG3, phi=orbits[0]["float_orbit"]["phi"][0], period=1,
                               direction=orbits[0]["direction"][0]))
    man, exp = (int(v) for v in proof.phi[0].mid().man_exp())
    assert Fraction(orbits[0]["phi"][0]["mid"]) == Fraction(man) * Fraction(2) ** exp
    for o in orbits:
        mid, rad = (Fraction(o["phi"][0][k]) for k in ("mid", "rad"))
        assert 0 < rad < Fraction(1, 10 ** 30)
        assert abs(Fraction(o["float_orbit"]["phi"][0]) - mid) < Fraction(1, 10 ** 12)
    assert "proven" in capsys.readouterr().out


@pytest.mark.parametrize("argv, what", [(["--radius", "0"], "radius"),
                                        (["-o", "p.txt"], "--out")])
def test_cli_certify_bad_input(tmp_path, capsys, argv, what):
    from stickslip.face.cli import main
    with pytest.raises(SystemExit) as e:
        main(["certify", "--M", "1", "--N", "3", "--eta", "2.46", "-o",
              str(tmp_path / "p.json")] + argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("stickslip: error:") and what in err and "Traceback" not in err


def test_special_point_over_a_parameter_that_cannot_be_a_ball(fig3_loop):
    """A fold continued in a general forcing's amplitude is not a ball parameter here: not
    proven, with the reason (no exception)."""
    from stickslip.analysis.orbits.result import SpecialPoint
    fold = next(sp for sp in fig3_loop.special if sp.kind == "fold")
    p = certify(SpecialPoint(kind="fold", parameter="amplitudes[0]", value=0.25,
                             orbit=fold.orbit))
    assert not p.ok and "cannot be taken as a ball" in p.reason and p.value is None


def test_paper_proofs():
    """The claims reproduce reports: Fig. 3(b)'s two folds and its three orbits at eta =
    2.46 (two stable), and Fig. 6's first two doublings, all proven; each doubling's
    interval holds the cascade's float value and lies above the one before."""
    from stickslip.analysis.certify import paper_proofs
    from stickslip.analysis.orbits.paper import fig3b_loop, fig6_cascade
    cascade = fig6_cascade(levels=2)
    claims = paper_proofs(fig3b_loop(), cascade)
    assert all(p.ok for _, p in claims), [(c, p.reason) for c, p in claims if not p.ok]
    kinds = [type(p).__name__ for _, p in claims]
    assert kinds == ["SpecialProof"] * 2 + ["OrbitProof"] * 3 + ["SpecialProof"] * 2
    assert sum(p.stable for _, p in claims[2:5]) == 2
    pds = [p for _, p in claims[5:]]
    for p, (_, eta, _) in zip(pds, cascade.doublings):
        assert p.kind == "period-doubling" and p.value.contains(arb(eta))
    assert bool(pds[0].value < pds[1].value)


def test_a_law_other_than_coulomb_is_not_proven_and_says_why():
    """The ball model is the Coulomb closed form (slip force x_fk); for a Stribeck law it took
    x_fk = mu(0+) and failed later with a grazing it made up ('slip relative velocity not
    proven nonzero ... (a grazing, or the box is too wide)'), on an orbit that has none (its
    slip under the law itself reaches belt speed once).  The reason must name the law."""
    from stickslip.analysis.orbits import find_strobe_orbit
    from stickslip.friction import Stribeck
    law = Stribeck(static=1.0, kinetic=0.5, vs=0.5)
    osc = ss.Oscillator(eta=2.0, M=3, N=5, lam=0.1, u0=1.0, friction=law)
    orb = periodic_orbits(osc, period=2)[0]
    slip = ss.Oscillator(eta=2.0, M=1, N=1, u0=3.0, lam=0.1, friction=law)
    strobe = find_strobe_orbit(slip, x=0.0, v=0.0)
    chaos = ss.certify_chaos(osc, max_k=4, cells=64)
    for proof in (certify(orb), certify(strobe), chaos):
        assert not proof.ok
        assert "not Coulomb" in proof.reason and "Stribeck" in proof.reason


def test_the_guides_fold_proof_example_runs_as_written():
    """The guide's block that proves the folds of Fig. 3(b), pasted after the block above it
    (which imports Oscillator, periodic_orbits, certify): it used continuation and find_orbit
    without importing them, a NameError."""
    from pathlib import Path
    guide = (Path(__file__).resolve().parent.parent / "docs" / "guide.md").read_text()
    after = guide.split("A fold or a period doubling of a branch", 1)[1]
    block = after.split("```python\n", 1)[1].split("```", 1)[0]
    space = {}
    exec("from stickslip import Oscillator, periodic_orbits, certify", space)
    exec(compile(block, "guide: fold proofs", "exec"), space)
    assert sum(sp.kind == "fold" for sp in space["loop"].special) == 2


def test_equal_static_and_kinetic_friction_says_the_breakaway_is_tangential():
    """x_fs = x_fk: every breakaway leaves belt speed with zero relative acceleration
    (G = +-x_fs = +-x_fk), which the slip's first piece [0, b] cannot separate from belt
    speed; the reason was 'slip relative velocity not proven nonzero near u = 0 ... (a
    grazing, or the box is too wide)', naming neither.  Every other orbit proven before
    is still proven (the same test failed on that first piece for every b)."""
    osc = ss.Oscillator(eta=2.0, M=1, N=1, u0=1.0, lam=0.1, xfs=2.5, xfk=2.5)
    proof = certify(find_orbit(osc, period=1, transient=2000))
    assert not proof.ok and "tangentially" in proof.reason
    assert all(certify(o).ok for o in periodic_orbits(FIG3, period=1))
