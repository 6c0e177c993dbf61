"""n-DOF friction systems (issue 22): System, Contact, Harmonic and simulate(System).

Each test checks the engine against an independent method: the seed's 1-DOF engine, an
independent solve_ivp reference with its own mode switching (tests/ndof_reference.py),
mpmath's 30-digit matrix exponential of a formulation without null-space coordinates, and
the energy balance by Gauss-Legendre quadrature.
"""

import mpmath
import numpy as np
import pytest
from ndof_reference import forces, random_system, reference_events

from stickslip import (Contact, Harmonic, Oscillator, System, lyapunov, lyapunov_spectrum,
                       simulate)
from stickslip.analysis.system_map import stroboscopic_map
from stickslip.core._modes import Mode, ModeCache
from stickslip.friction import Coulomb, FrictionLaw
from stickslip.models import spring_block_chain

TWO = dict(mass=[1.0, 1.2], stiffness=[[1.5, -0.5], [-0.5, 0.8]],
           damping=[[0.05, 0.0], [0.0, 0.05]],
           contacts=[Contact(dof=0, belt=1.0, friction=Coulomb(static=1.2, kinetic=0.8)),
                     Contact(dof=1, belt=1.0, friction=Coulomb(static=1.6, kinetic=0.7))],
           forcing=[Harmonic(dof=0, amplitude=0.6, frequency=1.3, phase=0.0)])  # the issue's
# example with a smaller forcing: 12 and 5 sticks at the two contacts in 60 time units
# three masses, one contact between masses 1 and 2 (a direction), two on belts
THREE = dict(mass=[1.0, 0.8, 1.3],
             stiffness=[[2.0, -0.6, 0.0], [-0.6, 1.6, -0.4], [0.0, -0.4, 1.1]],
             damping=[0.02, 0.03, 0.04],
             contacts=[Contact(dof=0, belt=0.8, friction=Coulomb(static=1.0, kinetic=0.6)),
                       Contact(direction=(0.0, 1.0, -1.0), belt=0.0,
                               friction=Coulomb(static=0.5, kinetic=0.3)),
                       Contact(dof=2, belt=0.8, friction=Coulomb(static=1.1, kinetic=0.7))],
             forcing=[Harmonic(dof=0, amplitude=0.8, frequency=0.9),
                      Harmonic(dof=2, amplitude=0.6, frequency=1.7, phase=0.4)])


def _events(tr):
    return list(zip(tr.events.time, tr.events.kind, tr.events.contact))


# -- a one-mass System is the seed's Oscillator -------------------------------------------
@pytest.mark.parametrize("osc", [
    Oscillator(lam=0.1),                                  # paper forcing, damped
    Oscillator(lam=0.0, eta=0.9, u0=0.6),                 # undamped
    Oscillator(lam=2.0, eta=0.5, u0=1.5),                 # critical: the safe (expm) path
    Oscillator.general(0.7, (0.8, 0.5), (1, 3), (0.0, 1.1), lam=0.3, xv=-0.8),
], ids=["damped", "undamped", "critical", "general"])
def test_one_mass_system_matches_the_oscillator(osc):
    t_end = 1500.0
    one = simulate(osc, t_end)
    gen = simulate(osc.system, t_end)
    assert len(one.events) >= 20
    assert list(gen.events.kind) == list(one.events.kind)
    np.testing.assert_allclose(gen.events.time, one.events.time, rtol=0, atol=1e-11)
    np.testing.assert_allclose(gen.events.q[:, 0], one.events.x, rtol=0, atol=1e-10)
    t = np.linspace(0.0, t_end, 777)
    np.testing.assert_allclose(gen(t)[0, 0], one(t)[0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(gen(t)[1, 0], one(t)[1], rtol=0, atol=1e-10)


def test_an_oscillators_system_is_made_once():
    """``osc.system`` is one System per oscillator (both immutable), so its runs share the
    modes the first one built; another oscillator gets its own, and equality, hashing and
    pickling of the oscillator are unchanged by the cached System."""
    import dataclasses
    import pickle

    osc = Oscillator(lam=0.1)
    s = osc.system
    assert osc.system is s
    assert dataclasses.replace(osc, lam=0.2).system is not s
    assert Oscillator(lam=0.1).system is not s
    assert osc == Oscillator(lam=0.1) and hash(osc) == hash(Oscillator(lam=0.1))
    back = pickle.loads(pickle.dumps(osc))
    assert back == osc
    np.testing.assert_array_equal(simulate(back.system, 30.0).events.time,
                                  simulate(s, 30.0).events.time)


def test_the_critical_mode_takes_the_safe_path():
    """A repeated eigenvalue (critical damping) is not diagonalised."""
    s = Oscillator(lam=2.0).system
    assert not Mode(s, ()).modal
    assert Mode(Oscillator(lam=0.1).system, ()).modal


# -- uncoupled copies ---------------------------------------------------------------------
@pytest.mark.parametrize("x0", [(0.0, 0.0), (0.0, 0.7)], ids=["simultaneous", "apart"])
def test_uncoupled_identical_masses_give_the_one_dof_events(x0):
    osc = Oscillator(lam=0.1, eta=0.8, u0=0.5)
    law = Coulomb(static=osc.xfs, kinetic=osc.xfk)
    s = System(mass=[1.0, 1.0], stiffness=[1.0, 1.0], damping=[osc.lam, osc.lam],
               contacts=[Contact(dof=i, belt=osc.xv, friction=law) for i in (0, 1)],
               forcing=[Harmonic(i, 2 * osc.u0, osc.eta) for i in (0, 1)])  # u0 cos + u0 cos, M = N
    tr = simulate(s, 600.0, q0=list(x0))
    for c in (0, 1):
        one = simulate(osc, 600.0, x0=x0[c])
        mine = tr.events.contact == c
        assert list(tr.events.kind[mine]) == list(one.events.kind)
        np.testing.assert_allclose(tr.events.time[mine], one.events.time, rtol=0, atol=1e-11)
    if x0[0] == x0[1]:        # both contacts switch together, recorded as two events
        assert len(tr.events) == 2 * len(one.events)
        np.testing.assert_array_equal(tr.events.time[0::2], tr.events.time[1::2])


# -- against an independent solve_ivp reference ---------------------------------------------
@pytest.mark.parametrize("params", [TWO, THREE], ids=["2dof", "3dof"])
def test_against_solve_ivp(params):
    s = System(**params)
    tr = simulate(s, 60.0, q0=np.zeros(s.n))
    ref = reference_events(s, 60.0, np.zeros(s.n), tr(0.0)[1])
    mine = _events(tr)
    assert [e[1:] for e in mine] == [e[1:] for e in ref]
    np.testing.assert_allclose([e[0] for e in mine], [e[0] for e in ref], rtol=0, atol=1e-8)
    for c in range(len(s.contacts)):                      # several sticks at every contact
        assert np.sum((tr.events.contact == c) & (tr.events.kind == "slip-stick")) >= 2


def test_dense_solution_keeps_stuck_contacts_on_their_belts():
    s = System(**THREE)
    tr = simulate(s, 60.0)
    ev = tr.events
    for i in range(len(ev) - 1):
        c = ev.contact[i]
        later = ev.time[i + 1:][ev.contact[i + 1:] == c]
        if ev.kind[i] != "slip-stick" or not later.size or later[0] - ev.time[i] < 1e-6:
            continue
        t = np.linspace(ev.time[i], later[0], 9)
        np.testing.assert_allclose(s.D[c] @ tr(t)[1], s.belts[c], rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr(ev.time)[0].T, ev.q, rtol=0, atol=1e-12)


# -- the modal closed form against mpmath ---------------------------------------------------
def _mp_state(s, stuck, sigma, t0, q0, v0, t1, dps=30):
    """(q, v) at t1 from an augmented homogeneous system X = (q, v, 1, cos w t, sin w t)
    in full coordinates with the constraint forces as multipliers, by mpmath.expm."""
    mpmath.mp.dps = dps
    n, H = s.n, len(s.forcing)
    Minv = mpmath.inverse(mpmath.matrix(s.M.tolist()))
    P = Minv
    if stuck:
        Ds = mpmath.matrix(s.D[list(stuck)].tolist())
        P = Minv - Minv * Ds.T * mpmath.inverse(Ds * Minv * Ds.T) * Ds * Minv
    dim = 2 * n + 1 + 2 * H
    A = mpmath.zeros(dim, dim)
    K, C = mpmath.matrix(s.K.tolist()), mpmath.matrix(s.C.tolist())
    fs = mpmath.matrix([-sum(s.D[c][i] * s.kinetic[c] * sigma[c]
                             for c in range(len(s.contacts)) if c not in stuck)
                        for i in range(n)])
    PK, PC, Pf = P * K, P * C, P * fs
    for i in range(n):
        A[i, n + i] = 1
        for j in range(n):
            A[n + i, j] = -PK[i, j]
            A[n + i, n + j] = -PC[i, j]
        A[n + i, 2 * n] = Pf[i]
    for h, hm in enumerate(s.forcing):
        ic, is_ = 2 * n + 1 + 2 * h, 2 * n + 2 + 2 * h
        w = mpmath.mpf(hm.frequency)
        A[ic, is_], A[is_, ic] = -w, w
        ca, sa = hm.amplitude * mpmath.cos(hm.phase), hm.amplitude * mpmath.sin(hm.phase)
        for i in range(n):      # a cos(w t + p) = ca cos(w t) - sa sin(w t)
            A[n + i, ic] += P[i, hm.dof] * ca
            A[n + i, is_] -= P[i, hm.dof] * sa
    X = [mpmath.mpf(x) for x in q0] + [mpmath.mpf(x) for x in v0] + [1]
    for hm in s.forcing:
        X += [mpmath.cos(hm.frequency * mpmath.mpf(t0)), mpmath.sin(hm.frequency * mpmath.mpf(t0))]
    Y = mpmath.expm(A * (mpmath.mpf(t1) - t0)) * mpmath.matrix(X)
    return np.array([float(Y[i]) for i in range(2 * n)])


CRITICAL = dict(mass=[1.0, 1.0], stiffness=[1.0, 1.0], damping=[2.0, 2.0],   # defective A
                contacts=[Contact(dof=0, belt=0.5, friction=Coulomb(1.0, 0.6)),
                          Contact(direction=(1.0, -1.0), belt=0.0, friction=Coulomb(0.5, 0.3))],
                forcing=[Harmonic(dof=1, amplitude=0.7, frequency=1.1, phase=0.3)])


@pytest.mark.parametrize("params, stuck", [(THREE, ()), (THREE, (0,)), (THREE, (1,)),
                                           (THREE, (0, 1)), (THREE, (2,)), (CRITICAL, ()),
                                           (CRITICAL, (1,))],
                         ids=["3dof-free", "3dof-0", "3dof-1", "3dof-01", "3dof-2",
                              "critical-free", "critical-1"])
def test_mode_closed_form_against_mpmath(params, stuck):
    """Null-space closed form (modal, or the safe path for the critical system's repeated
    eigenvalue -1) vs a 30-digit matrix exponential of the multiplier formulation."""
    s = System(**params)
    if params is CRITICAL:
        assert not Mode(s, ()).modal
    rng = np.random.default_rng(5)
    q0 = rng.normal(size=s.n)
    v0 = rng.normal(size=s.n)
    for c in stuck:                         # start on the belts of the stuck contacts
        v0 += s.D[c] * (s.belts[c] - s.D[c] @ v0) / (s.D[c] @ s.D[c])
    sigma = np.array([0.0 if c in stuck else (-1.0) ** c for c in range(len(s.contacts))])
    t0, mode = 2.5, Mode(s, stuck)
    seg = mode.segment(s, t0, q0, v0, sigma)
    for u in (0.3, 2.0, 7.5):
        exact = _mp_state(s, stuck, sigma, t0, q0, v0, t0 + u)
        mine = seg.outputs(u)[:2 * s.n, 0]
        np.testing.assert_allclose(mine, exact, rtol=0, atol=1e-12 * (1 + np.abs(exact).max()))


# -- energy balance -------------------------------------------------------------------------
def _chain():
    return spring_block_chain(4, coupling=0.3, leaf=0.5, driver_speed=0.1, damping=0.05)


@pytest.mark.parametrize("make, t_end", [(lambda: System(**THREE), 40.0), (_chain, 80.0)],
                         ids=["3dof", "chain"])
def test_energy_balance(make, t_end):
    """E(t) - E(0) = work of forcing + friction - dissipated by damping, the friction force
    of a stuck contact from the reference's multipliers, by Gauss-Legendre quadrature."""
    s = make()
    nc = len(s.contacts)
    q0 = np.linalg.solve(s.K, np.random.default_rng(3).uniform(-0.9, 0.9, s.n)) \
        if make is _chain else np.zeros(s.n)
    tr = simulate(s, t_end, q0=q0)
    ev = tr.events
    cuts = np.unique(np.concatenate([[0.0], ev.time, [t_end]]))
    x, wq = np.polynomial.legendre.leggauss(30)
    # replay the modes from the events (a release at 0 is an event at t = 0)
    stuck, sigma = set(range(nc)), np.zeros(nc)
    work, i = 0.0, 0
    for a, b in zip(cuts[:-1], cuts[1:]):
        while i < len(ev) and ev.time[i] <= a:
            c = ev.contact[i]
            if ev.kind[i] == "slip-stick":
                stuck.add(c)
                sigma[c] = 0.0
            else:
                stuck.discard(c)
                w = s.D[c] @ tr(min(ev.time[i] + 1e-9, b))[1] - s.belts[c]
                sigma[c] = np.sign(w)
            i += 1
        for piece in np.linspace(a, b, int(np.ceil(b - a)) + 1)[:-1]:
            hi = min(piece + (b - a) / max(int(np.ceil(b - a)), 1), b)
            tt = 0.5 * (hi - piece) * x + 0.5 * (hi + piece)
            st = tr(tt)
            for k, t in enumerate(tt):
                q, v = st[0][:, k], st[1][:, k]
                _, lam = forces(s, t, q, v, sorted(stuck), sigma)
                phi = np.array([-s.kinetic[c] * sigma[c] for c in range(nc)])
                for j, c in enumerate(sorted(stuck)):
                    phi[c] = lam[j]
                power = v @ s.force(t) - v @ s.C @ v + phi @ (s.D @ v)
                work += 0.5 * (hi - piece) * wq[k] * power
    end = tr(t_end)
    dE = s.energy(end[0], end[1]) - s.energy(q0, tr(0.0)[1])
    assert len(ev) >= 10
    assert abs(dE - work) <= 1e-10 * max(1.0, abs(dE))


# -- start and bad input --------------------------------------------------------------------
def test_a_stuck_start_above_static_is_released_at_once():
    s = System(**TWO)
    tr = simulate(s, 5.0, q0=[3.0, 0.0])            # spring force 4.5 > static 1.2
    assert tr.events.time[0] == 0.0 and tr.events.kind[0] == "stick-slip"
    assert tr.events.contact[0] == 0


class _OtherLaw(FrictionLaw):
    """A law with a kinetic attribute that is not Coulomb's (as issue 21's laws are)."""
    kinetic, static_limit = 0.5, 1.0


def _two(**changes):
    return System(**{**TWO, **changes})


@pytest.mark.parametrize("make, words", [
    (lambda: _two(stiffness=[[1.5, -0.5], [-0.4, 0.8]]), "stiffness must be symmetric"),
    (lambda: _two(mass=[[1.0, 2.0], [2.0, 1.0]]), "mass must be positive definite"),
    (lambda: _two(damping=[[0.0, 0.1], [0.1, 0.0]]), "damping must be positive semi"),
    (lambda: _two(stiffness=[1.0, 2.0, 3.0]), "stiffness must be 2 x 2"),
    (lambda: _two(contacts=[Contact(dof=2, belt=1.0, friction=Coulomb())]),
     r"contacts\[0\].dof must be in \[0, 1\]"),
    (lambda: _two(contacts=[Contact(direction=(1.0, 0.0, 0.0), friction=Coulomb())]),
     r"contacts\[0\].direction must have 2 entries"),
    (lambda: _two(contacts=[Contact(dof=0, friction=Coulomb())] * 2), "independent"),
    (lambda: _two(contacts=[]), "contacts must hold at least one"),
    (lambda: _two(contacts=Contact(dof=0, friction=Coulomb())),
     r"contacts must be a list of stickslip.Contact .*got Contact"),
    (lambda: _two(forcing=Harmonic(dof=0, amplitude=1.0, frequency=1.0)),
     r"forcing must be a list of stickslip.Harmonic .*got Harmonic"),
    (lambda: _two(forcing=[Harmonic(dof=3, amplitude=1.0, frequency=1.0)]),
     r"forcing\[0\].dof must be in \[0, 1\]"),
    (lambda: Contact(dof=0, direction=(1.0,), friction=Coulomb()), "exactly one of dof"),
    (lambda: Contact(direction=(np.nan, 1.0), friction=Coulomb()),
     r"direction must be a non-empty 1-D vector of finite reals; got \[nan, 1.0\]"),
    (lambda: Contact(dof=0, friction=None), "friction must be a friction law"),
    (lambda: Contact(dof=0, friction=_OtherLaw()), "friction must be Coulomb"),
    (lambda: Harmonic(dof=0, amplitude=1.0, frequency=-1.0), "frequency must be >= 0"),
    (lambda: simulate(_two(), 1.0, q0=[0.0, 0.0, 0.0]), "q0 must be a finite vector of 2"),
    (lambda: simulate(_two(), 1.0, v0=[0.0]), "v0 must be a finite vector of 2"),
    # the right shape with a NaN: the entries are named, not the (right) shape
    (lambda: simulate(_two(), 1.0, q0=[np.nan, 0.0]),
     r"q0 must be a finite vector of 2 entries \(one per coordinate\); got \[nan, 0.0\]"),
    (lambda: simulate(_two(), 1.0, q0="ab"), r"q0 must be a finite vector of 2 .*got 'ab'"),
    (lambda: simulate(_two(), -1.0), "t_end must be >= t0"),
    (lambda: lyapunov_spectrum(_two(), n=0), r"n must be an integer in \[1,"),
    (lambda: lyapunov_spectrum("two masses"), "system must be a stickslip.System"),
    (lambda: stroboscopic_map(_two(), [0.0, 0.0], periods=0), "periods must be an integer"),
    (lambda: simulate(System(mass=[1.0], stiffness=[1.0],
                             contacts=[Contact(dof=0, belt=5.0, friction=Coulomb(1.0, 0.5))],
                             forcing=[Harmonic(0, 1.0, 1.0)]), 10.0, v0=[0.0]),
     r"^forcing\[0\].frequency=1.0 is at a resonance"),      # a plain number, no np.float64
    (lambda: simulate(_two(), 10.0)([5.0, 12.0]),
     r"\(the simulated span\); got 12.0$"),
])
def test_bad_input_names_the_parameter(make, words):
    with pytest.raises(ValueError, match=words):
        make()


# -- the exact tangent flow and the Lyapunov spectrum --------------------------------------
@pytest.mark.parametrize("params", [TWO, THREE], ids=["2dof", "3dof"])
def test_flow_jacobian_against_finite_differences(params):
    """Flow Jacobians of the modes and saltation matrices of the events, multiplied, are the
    derivative of the final state (central differences, same event sequence)."""
    s = System(**params)
    n = s.n
    q0, v0 = np.full(n, 0.1), np.array([-0.3, 0.2, -0.5][:n])      # a start in slip
    tr = simulate(s, 25.0, q0=q0, v0=v0)
    assert {"slip-stick", "stick-slip"} <= set(tr.events.kind)
    J, fd, eps = tr.jacobian(), np.empty((2 * n, 2 * n)), 1e-6
    for j in range(2 * n):
        d = np.zeros(2 * n)
        d[j] = eps
        a = simulate(s, 25.0, q0=q0 + d[:n], v0=v0 + d[n:])
        b = simulate(s, 25.0, q0=q0 - d[:n], v0=v0 - d[n:])
        assert list(a.events.kind) == list(b.events.kind) == list(tr.events.kind)
        fd[:, j] = (np.concatenate(a.final[1:3]) - np.concatenate(b.final[1:3])) / (2 * eps)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-7 * max(1.0, np.abs(fd).max()))


def test_slip_only_spectrum_sums_to_minus_the_damping_trace():
    """Belts far faster than the masses: no event, the spectrum is the real parts of the
    eigenvalues of the free mode, summing to -trace(M^-1 C)."""
    params = dict(THREE, contacts=[Contact(dof=0, belt=50.0, friction=Coulomb(1.0, 0.6)),
                                   Contact(dof=2, belt=-50.0, friction=Coulomb(1.1, 0.7))])
    s = System(**params)
    r = lyapunov_spectrum(s, n=50, transient=2)
    assert r.exponents.sum() == pytest.approx(-np.trace(np.linalg.solve(s.M, s.C)),
                                              rel=0, abs=1e-10)
    lam = np.sort(np.linalg.eigvals(Mode(s, ()).A).real)[::-1]
    np.testing.assert_allclose(r.exponents, lam, rtol=0, atol=2e-3)


def test_one_mass_spectrum_is_the_map_exponent():
    """A one-mass System's largest exponent is the seed's flow exponent A / <dtau> (from
    H', a different derivation); the other is -inf (a stick forgets the velocity)."""
    osc = Oscillator(eta=0.55, u0=1.0, lam=0.05)
    r = lyapunov_spectrum(osc, n=100, transient=50)
    ref = lyapunov(osc, n=1000, transient=200)
    assert r.exponents[0] == pytest.approx(ref.flow_exponent, rel=1e-8)
    assert r.exponents[1] == -np.inf


def test_stroboscopic_map_jacobian_against_finite_differences():
    """P^3 of the 2-DOF system from a state in slip: the exact Jacobian (flow Jacobians and
    saltation matrices over three periods) against central differences."""
    s = System(**TWO)
    q0, v0, t0 = np.array([0.1, 0.1]), np.array([-0.3, 0.2]), 1.0
    step = stroboscopic_map(s, q0, v0, t0=t0, periods=3)
    assert step.events >= 4
    eps, n = 1e-6, s.n
    fd = np.empty((2 * n, 2 * n))
    for j in range(2 * n):
        d = np.zeros(2 * n)
        d[j] = eps
        a = stroboscopic_map(s, q0 + d[:n], v0 + d[n:], t0=t0, periods=3)
        b = stroboscopic_map(s, q0 - d[:n], v0 - d[n:], t0=t0, periods=3)
        fd[:, j] = (np.concatenate([a.q, a.v]) - np.concatenate([b.q, b.v])) / (2 * eps)
    np.testing.assert_allclose(step.jacobian, fd, rtol=0, atol=1e-7 * max(1, np.abs(fd).max()))


# -- the Burridge-Knopoff chain ------------------------------------------------------------
def test_spring_block_chain_against_solve_ivp():
    """Four blocks, every contact sticking several times, many stuck at once: the event
    sequence and times of the independent reference."""
    s = spring_block_chain(4, coupling=0.3, leaf=0.5, driver_speed=0.1, static=1.0,
                           kinetic=0.7, damping=0.05)
    q0 = np.linalg.solve(s.K, np.random.default_rng(3).uniform(-0.9, 0.9, 4))  # all stuck
    tr = simulate(s, 80.0, q0=q0)
    ref = reference_events(s, 80.0, q0, tr(0.0)[1])
    assert [e[1:] for e in _events(tr)] == [e[1:] for e in ref]
    np.testing.assert_allclose(tr.events.time, [e[0] for e in ref], rtol=0, atol=1e-8)
    for c in range(4):
        assert np.sum((tr.events.contact == c) & (tr.events.kind == "slip-stick")) >= 4
    np.testing.assert_allclose(tr(0.0)[1], -0.1)          # stuck on the floor: x' = 0


@pytest.mark.parametrize("kw, words", [(dict(n_blocks=0), "n_blocks must be an integer"),
                                        (dict(n_blocks=3, leaf=0.0), "leaf must be > 0"),
                                        (dict(n_blocks=3, static=0.5, kinetic=0.8),
                                         "static must be >= kinetic")])
def test_spring_block_chain_bad_input(kw, words):
    with pytest.raises(ValueError, match=words):
        spring_block_chain(**kw)


# -- random systems -----------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(12))
def test_random_systems_against_solve_ivp(seed):
    """A sample of the fuzz campaign: random n <= 4 systems with up to n contacts (some on
    relative motions), 0-2 harmonics, a random start: the same events as the reference."""
    rng = np.random.default_rng(seed)
    s = random_system(rng)
    if s is None:                                  # a draw with dependent contacts
        s = random_system(np.random.default_rng(seed + 1000))
    q0 = rng.normal(size=s.n) * 0.5
    tr = simulate(s, 30.0, q0=q0)
    ref = reference_events(s, 30.0, q0, tr(0.0)[1])
    assert [e[1:] for e in _events(tr)] == [e[1:] for e in ref]
    np.testing.assert_allclose(tr.events.time, [e[0] for e in ref], rtol=0, atol=1e-8)


def test_a_stick_at_one_contact_releases_another_at_the_same_instant():
    """The mode change at a stick moves the needed force of every stuck contact: in this
    random 2-contact system contact 0 sticks at t ~ 9.27 and contact 1, stuck, is pushed
    past its static limit at that instant -- two events at one time, as in the reference
    (whose own resolution re-checks every stuck contact)."""
    rng = np.random.default_rng(8)
    s = random_system(rng)
    q0 = rng.normal(size=s.n) * 0.5
    tr = simulate(s, 30.0, q0=q0)
    ev = _events(tr)
    pairs = [(a, b) for a, b in zip(ev, ev[1:]) if a[0] == b[0] > 0 and a[2] != b[2]]
    assert ((0, "slip-stick"), (1, "stick-slip")) in [((a[2], a[1]), (b[2], b[1]))
                                                      for a, b in pairs]
    ref = reference_events(s, 30.0, q0, tr(0.0)[1])
    t = next(a[0] for a, b in pairs if a[1] == "slip-stick")
    at = [e[1:] for e in ref if abs(e[0] - t) < 1e-8]
    assert sorted(at) == [("slip-stick", 0), ("stick-slip", 1)]


def test_samples_transient_and_either_model():
    """dt samples are the dense solution; a transient drops the early events of the same
    run; an Oscillator is taken where a System is (its .system)."""
    s = System(**TWO)
    full = simulate(s, 50.0, dt=0.25)
    np.testing.assert_array_equal(full.q, full(full.t)[0].T)
    tail = simulate(s, 50.0, dt=0.25, transient=20.0)
    later = full.events.time >= 20.0
    np.testing.assert_array_equal(tail.events.time, full.events.time[later])
    assert tail.t[0] == 20.0 and tail.start == 20.0
    with pytest.raises(ValueError, match=r"t must be finite and in \[20.0"):
        tail(10.0)
    osc = Oscillator(eta=0.55, u0=1.0, lam=0.05)
    a = stroboscopic_map(osc, [0.3], [0.2], periods=2)
    b = stroboscopic_map(osc.system, [0.3], [0.2], periods=2)
    np.testing.assert_array_equal(a.jacobian, b.jacobian)


def test_floquet_multipliers_against_the_growth_of_a_perturbation():
    """On the 2-DOF system's period-2 stroboscopic orbit, a small perturbation iterated by
    the full map shrinks like the powers of the exact Jacobian of P^2, at the rate of its
    largest multiplier (a complex pair here; one multiplier is 0: a stick)."""
    s = System(**TWO)
    on = stroboscopic_map(s, [0.0, 0.0], [0.3, -0.2], periods=200)
    q, v = on.q, on.v
    back = stroboscopic_map(s, q, v, periods=2)
    assert np.abs(np.concatenate([back.q - q, back.v - v])).max() < 1e-12   # on the orbit
    J = back.jacobian
    mu = np.abs(np.linalg.eigvals(J)).max()
    d0 = 1e-6 * np.random.default_rng(1).normal(size=4)
    k = 4
    yq, yv = q + d0[:2], v + d0[2:]
    base = stroboscopic_map(s, q, v, periods=2 * k)       # the orbit itself, iterated
    for _ in range(k):
        step = stroboscopic_map(s, yq, yv, periods=2)
        yq, yv = step.q, step.v
    actual = np.concatenate([yq - base.q, yv - base.v])
    linear = np.linalg.matrix_power(J, k) @ d0
    np.testing.assert_allclose(actual, linear, rtol=0, atol=1e-4 * np.abs(linear).max())
    # power iteration with the full map: the mean growth per iterate is the largest |mu|
    d, logs = d0, []
    for _ in range(40):
        step = stroboscopic_map(s, q + d[:2], v + d[2:], periods=2)
        grown = np.concatenate([step.q - back.q, step.v - back.v])
        logs.append(np.log(np.linalg.norm(grown) / np.linalg.norm(d)))
        d = grown * (1e-6 / np.linalg.norm(grown))
    assert abs(np.mean(logs[10:]) - np.log(mu)) < 0.02
    assert np.abs(np.linalg.eigvals(J)).min() < 1e-12


def test_a_rebuilt_mode_gives_the_same_run(monkeypatch):
    """Modes dropped from the bounded cache and rebuilt give the same events, bit for bit."""
    s = spring_block_chain(5, coupling=0.3, leaf=0.5, driver_speed=0.1, damping=0.05)
    q0 = np.linalg.solve(s.K, np.random.default_rng(3).uniform(-0.9, 0.9, 5))
    wide = simulate(s, 200.0, q0=q0)
    monkeypatch.setattr(ModeCache.__init__, "__defaults__", (2,))
    narrow = simulate(s, 200.0, q0=q0)
    assert len(narrow._segments.modes._modes) <= 2 < len(wide._segments.modes._modes)
    np.testing.assert_array_equal(narrow.events.time, wide.events.time)
    np.testing.assert_array_equal(narrow.events.q, wide.events.q)
    t = np.linspace(0.0, 200.0, 301)
    np.testing.assert_array_equal(narrow(t), wide(t))


@pytest.mark.parametrize("osc, start", [
    (Oscillator.general(0.8, (1.0,), (1,), lam=0.0, xfk=0.6, xfs=0.6, xv=0.0),
     dict(x0=1.0, v0=0.5)),                               # Den Hartog's case
    (Oscillator(lam=0.1, xfk=3.0, xfs=3.0, eta=0.6, u0=2.0), {}),
], ids=["den-hartog", "sticking"])
def test_a_release_at_equal_static_and_kinetic_slips_tangentially(osc, start):
    """static = kinetic: a released contact leaves its belt with w = w' = 0.  It was stuck
    again at once and released again, forever at the same instant (max_events reached at
    t = 1.1968 in Den Hartog's case, where the 1-DOF engine has 3 events to t = 14)."""
    t_end = 300.0
    one = simulate(osc, t_end, **start)
    gen = simulate(osc.system, t_end, **({"q0": [start["x0"]], "v0": [start["v0"]]}
                                         if start else {}), max_events=10_000)
    assert gen.stop_reason is None
    assert "stick-slip" in list(one.events.kind) and len(one.events) >= 5
    assert list(gen.events.kind) == list(one.events.kind)
    np.testing.assert_allclose(gen.events.time, one.events.time, rtol=0, atol=1e-10)


def test_a_run_the_search_gives_up_on_warns_and_keeps_what_it_has():
    """A stiff mode (stiffness 1e10 beside 0.8: natural frequency 1e5) that the event
    search gives up on stops the run early with stop_reason 'step limit': simulate says so
    with a RuntimeWarning naming where it stopped (before: a trajectory of 2e-5 time units
    instead of 100, in silence); what it ran is kept and agrees with a shorter run."""
    s = _two(stiffness=[[1e10, -0.5], [-0.5, 0.8]])
    with pytest.warns(RuntimeWarning, match=r"simulate stopped at t = 2\.00001e-05 of "
                                             r"t_end = 100 \(stop_reason 'step limit'.*"
                                             r"fastest natural frequency is 1e\+05"):
        tr = simulate(s, 100.0)
    assert tr.stop_reason == "step limit" and 0 < tr.final[0] < 100.0
    short = simulate(s, 1e-5)                      # a run that ends before the stop
    assert short.stop_reason is None
    np.testing.assert_array_equal(short.events.time, tr.events.time)
    np.testing.assert_allclose(tr(1e-5)[0], short.final[1], rtol=0, atol=1e-15)


def test_a_spectrum_of_a_run_stopped_before_one_period_is_refused():
    """The same stiff System: its run stops after 2e-5 time units, before one period
    (4.8) is averaged.  Before, lyapunov_spectrum returned [5.7e5, 0, -inf, -inf] (one
    event's saltation over that sliver of time: a 'chaotic' answer); now a ValueError
    saying where and why the run stopped."""
    s = _two(stiffness=[[1e10, -0.5], [-0.5, 0.8]])
    with pytest.raises(ValueError, match=r"lyapunov_spectrum: the run stopped at t = "
                                         r"2\.00001e-05 \(step limit\), before one of the "
                                         r"n = 20 periods"):
        lyapunov_spectrum(s, n=20, transient=0)


@pytest.mark.parametrize("heading", ["## Several masses and contacts: System",
                                     "### The spring-block chain (Burridge-Knopoff)"])
def test_the_guides_system_examples_run_as_written(heading):
    """The guide's first code block under the heading, run alone as a user pastes it
    (the chain's used np and simulate without importing them: a NameError)."""
    from pathlib import Path
    guide = (Path(__file__).resolve().parent.parent / "docs" / "guide.md").read_text()
    block = guide.split(heading, 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    space = {}
    exec(compile(block, heading, "exec"), space)
    assert len(space["tr"].events) > 10


def test_too_many_samples_are_refused_before_the_run():
    """dt = 1 over 1e9 time units: the run went on for minutes (to max_events) before the
    sample count was checked; now refused at once, naming dt and its bound."""
    import time
    t = time.perf_counter()
    with pytest.raises(ValueError, match=r"dt gives 1000000001 samples; dt must be >= 100"):
        simulate(System(**TWO), 1e9, q0=[0.0, 0.0], dt=1.0)
    assert time.perf_counter() - t < 5.0


def test_a_full_mode_table_drops_modes_and_gives_the_same_run(monkeypatch):
    """The compiled loop returns to Python for each mode it has no slot for and resumes
    from the same state; with a table too small for the modes met (the least recently used
    overwritten, then built again), the run is the same bit for bit."""
    import stickslip.core._mode_table as T

    def chain():
        return spring_block_chain(5, coupling=0.3, leaf=0.5, driver_speed=0.1, damping=0.05)

    q0 = np.linalg.solve(chain().K, np.random.default_rng(3).uniform(-0.9, 0.9, 5))
    s_wide = chain()
    wide = simulate(s_wide, 400.0, q0=q0)
    monkeypatch.setattr(T, "MIN_CAPACITY", 0)
    s_narrow = chain()
    narrow = simulate(s_narrow, 400.0, q0=q0)
    small, big = T.table_of(s_narrow), T.table_of(s_wide)
    assert small.capacity < big.capacity
    assert small.built > small.capacity          # modes were dropped and built again
    assert big.built == big.nslots <= big.capacity
    assert len(wide.events) > 100
    np.testing.assert_array_equal(narrow.events.time, wide.events.time)
    np.testing.assert_array_equal(narrow.events.contact, wide.events.contact)
    np.testing.assert_array_equal(narrow.events.q, wide.events.q)
    np.testing.assert_array_equal(narrow.final[2], wide.final[2])


def test_records_grown_on_the_way_are_the_records_of_one_call(monkeypatch):
    """The kernel returns to Python whenever its event and segment records are full; they
    grow and it goes on from the same state.  Records of 2 rows (a growth at almost every
    event, up to the limit of max_events) give the same run, bit for bit, as the default
    records that hold it all, and the same stop at max_events."""
    import stickslip.core.simulate_system as S

    s = System(**TWO)
    wide = simulate(s, 400.0, q0=[0.3, -0.2])
    capped_wide = simulate(s, 400.0, q0=[0.3, -0.2], max_events=37)
    monkeypatch.setattr(S, "FIRST_RECORDS", 2)
    narrow = simulate(s, 400.0, q0=[0.3, -0.2])
    capped = simulate(s, 400.0, q0=[0.3, -0.2], max_events=37)
    assert 50 < len(wide.events) < S.FIRST_RECORDS * S._Records.GROWTH ** 3
    for a, b in ((narrow, wide), (capped, capped_wide)):
        for x, y in ((a.events.time, b.events.time), (a.events.contact, b.events.contact),
                     (a.events.q, b.events.q), (a.events.v, b.events.v),
                     (a._segments.t0, b._segments.t0), (a.final[1], b.final[1])):
            np.testing.assert_array_equal(x, y)
        assert a.stop_reason == b.stop_reason
    assert len(capped.events) == 37 and capped.stop_reason == "max_events reached"


def test_a_constant_needed_force_stays_stuck():
    """Undamped, unforced, on a belt at rest: the needed force of the stuck contact is
    constant (g' = g'' = 0), and the search's safe step divided by zero (ZeroDivisionError
    from the kernel; found by the n-DOF fuzz campaign).  It stays stuck to t_end."""
    law = Coulomb(static=1.0, kinetic=0.5)
    s = System(mass=[1.0, 2.0], stiffness=[[1.0, -0.2], [-0.2, 0.7]],
               contacts=[Contact(dof=0, belt=0.0, friction=law),
                         Contact(dof=1, belt=0.0, friction=law)])
    q0 = [0.5, -0.3]
    tr = simulate(s, 50.0, q0=q0)
    assert tr.stop_reason is None and len(tr.events) == 0
    np.testing.assert_array_equal(tr.final[1], q0)
    _, phi = forces(s, 0.0, np.array(q0), np.zeros(2), [0, 1], [0.0, 0.0])
    assert np.all(np.abs(phi) < law.static_limit)     # the independent needed forces


@pytest.mark.parametrize("v0, max_events", [(True, 1_000_000), (False, 1_000_000),
                                            (True, 7)], ids=["moving", "stuck", "capped"])
def test_final_states_is_simulate_for_many_starts(v0, max_events):
    """The batch entry (runs in parallel, all modes built first) reaches the states, event
    counts and stops of simulate, start by start, and the same final states bit for bit
    (both taken by the kernel's ``_state_in_segment``)."""
    from stickslip.core.simulate_system import final_states
    s = System(**THREE)
    rng = np.random.default_rng(4)
    q0 = rng.uniform(-1, 1, (12, 3))
    v = rng.uniform(-1, 1, (12, 3)) if v0 else None
    fs = final_states(s, 80.0, q0, v, t0=1.5, max_events=max_events)
    for r in range(12):
        tr = simulate(s, 80.0, q0=q0[r], v0=None if v is None else v[r], t0=1.5,
                      max_events=max_events)
        assert fs.events[r] == len(tr.events) and fs.stop_reason[r] == tr.stop_reason
        assert fs.t[r] == tr.final[0]
        np.testing.assert_array_equal(fs.q[r], tr.final[1])
        np.testing.assert_array_equal(fs.v[r], tr.final[2])
        np.testing.assert_allclose(tr(tr.final[0]), tr.final[1:3], rtol=0, atol=1e-12)
    assert fs.events.sum() > 12 * (5 if max_events > 7 else 6)


def test_a_step_limit_stop_ends_at_the_state_it_reached(monkeypatch):
    """Stopped by the search's step limit inside a segment, simulate and the batch both
    end at the state of the time reached, not at the segment's start relabelled with that
    time (the batch did so: its states were off by 0.5-1.4 in these runs)."""
    import stickslip.core.simulate_system as S
    monkeypatch.setattr(S, "MAX_STEPS", 3)
    s = System(**THREE)
    q0 = np.random.default_rng(4).uniform(-1, 1, (6, 3))
    fs = S.final_states(s, 80.0, q0)
    for r in range(6):
        with pytest.warns(RuntimeWarning, match="simulate stopped at t ="):
            tr = simulate(s, 80.0, q0=q0[r])
        assert tr.stop_reason == fs.stop_reason[r] == "step limit"
        assert fs.t[r] == tr.final[0] > tr._segments.t0[-1]
        np.testing.assert_array_equal(fs.q[r], tr.final[1])
        np.testing.assert_array_equal(fs.v[r], tr.final[2])
        np.testing.assert_allclose(tr(tr.final[0]), tr.final[1:3], rtol=0, atol=1e-12)


def test_final_states_refuses_bad_starts():
    from stickslip.core.simulate_system import final_states
    s = System(**TWO)
    with pytest.raises(ValueError, match=r"q0 must be an array of shape \(rows, 2\)"):
        final_states(s, 10.0, [0.0, 0.0])
    with pytest.raises(ValueError, match=r"v0 must be None or of the shape of q0"):
        final_states(s, 10.0, np.zeros((3, 2)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"system must have at most 8 contacts"):
        final_states(spring_block_chain(9), 10.0, np.zeros((1, 9)))


def test_a_systems_shared_modes_are_freed_with_it():
    """Each system keeps one mode table and one store of built modes for all its runs;
    they must not keep the system alive (a sweep makes thousands of systems)."""
    import gc
    import weakref

    from stickslip.core import _mode_table, _modes
    s = System(**TWO)
    simulate(s, 50.0, q0=[0.0, 0.0])
    assert s in _mode_table._TABLES and s in _modes._SHARED
    ref = weakref.ref(s)
    del s
    gc.collect()
    assert ref() is None
