"""An independent, slow reference for n-DOF friction systems (tests only).

Full state (q, v), no null-space coordinates: in a mode (stuck set S, slip directions
sigma) the contact forces of S are Lagrange multipliers lam solving
D_S M^-1 D_S^T lam = -D_S M^-1 (f - C v - K q + f_slip), so that D_S v' = 0;
solve_ivp (DOP853, rtol 1e-12) integrates segment by segment with terminal events
(w_c = 0 for slipping contacts, mu_c -+ lam_c = 0 for stuck ones) and a mode switch of its
own at each event.
"""

import numpy as np
from scipy.integrate import solve_ivp

from stickslip import Contact, Harmonic, System
from stickslip.friction import Coulomb


def random_system(rng):
    """A random system of n <= 4 masses (SPD M, K; diagonal damping), 1..n contacts on
    coordinates or on relative motions, 0..2 harmonics; None when the draw is refused."""
    n = int(rng.integers(1, 5))
    A, B = rng.normal(size=(n, n)), rng.normal(size=(n, n))
    M, K = A @ A.T / n + 0.5 * np.eye(n), B @ B.T / n + 0.5 * np.eye(n)
    C = np.diag(rng.uniform(0, 0.1, n))
    contacts = []
    for d in rng.permutation(n)[:int(rng.integers(1, n + 1))]:
        static = rng.uniform(0.3, 1.5)
        law = Coulomb(static, static * rng.uniform(0.4, 0.95))
        if rng.random() < 0.25 and n > 1:
            vec = np.zeros(n)
            vec[d], vec[(d + 1) % n] = 1.0, -1.0
            contacts.append(Contact(direction=tuple(vec), belt=rng.uniform(-0.5, 0.5),
                                    friction=law))
        else:
            contacts.append(Contact(dof=int(d), belt=rng.uniform(-1.5, 1.5), friction=law))
    forcing = [Harmonic(int(rng.integers(0, n)), rng.uniform(0, 1.5), rng.uniform(0.3, 2.0),
                        rng.uniform(0, 6)) for _ in range(int(rng.integers(0, 3)))]
    try:
        return System(mass=M, stiffness=K, damping=C, contacts=contacts, forcing=forcing)
    except ValueError:                     # dependent directions
        return None


def forces(s, t, q, v, stuck, sigma):
    """(acceleration, multipliers of the stuck contacts) in the mode (stuck, sigma)."""
    Minv = np.linalg.inv(s.M)
    F = s.force(t) - s.C @ v - s.K @ q
    for c in range(len(s.contacts)):
        if c not in stuck:
            F = F - s.D[c] * s.kinetic[c] * sigma[c]
    if stuck:
        Ds = s.D[list(stuck)]
        lam = np.linalg.solve(Ds @ Minv @ Ds.T, -Ds @ Minv @ F)
        F = F + Ds.T @ lam
    else:
        lam = np.zeros(0)
    return Minv @ F, lam


def _mode_after(s, t, q, v, stuck, sigma):
    """Consistent mode: release stuck contacts above their limit (largest first), try every
    slipping contact at belt speed that accelerates back through zero as stuck."""
    stuck, sigma = list(stuck), list(sigma)
    for _ in range(20):
        a, lam = forces(s, t, q, v, stuck, sigma)
        over = [abs(lam[j]) - s.static[c] for j, c in enumerate(stuck)]
        if over and max(over) > 1e-9:
            j = int(np.argmax(over))
            sigma[stuck[j]] = -np.sign(lam[j])
            stuck.pop(j)
            continue
        w = s.D @ v - s.belts
        back = [c for c in range(len(s.contacts)) if c not in stuck and abs(w[c]) < 1e-7
                and sigma[c] * (s.D[c] @ a) < 0]
        if not back:
            return sorted(stuck), sigma
        for c in back:
            stuck.append(c)
            sigma[c] = 0.0
    raise RuntimeError("no consistent mode")


def reference_events(s, t_end, q0, v0, rtol=1e-12, max_step=0.05):
    """[(time, kind, contact), ...] of the motion from (q0, v0) at t = 0."""
    return reference_run(s, t_end, q0, v0, rtol, max_step)[0]


def reference_run(s, t_end, q0, v0, rtol=1e-12, max_step=0.05):
    """(events as reference_events, the state (q, v) reached at t_end) from (q0, v0) at 0."""
    n = s.n
    t, y = 0.0, np.concatenate([q0, v0])
    w = s.D @ v0 - s.belts
    stuck = [c for c in range(len(w)) if abs(w[c]) < 1e-12]
    sigma = [0.0 if c in stuck else float(np.sign(w[c])) for c in range(len(w))]
    at_belt = list(stuck)
    stuck, sigma = _mode_after(s, t, y[:n], y[n:], stuck, sigma)
    out = [(0.0, "stick-slip", c) for c in at_belt if c not in stuck]   # released at once
    while t < t_end:
        def rhs(tt, yy, stuck=stuck, sigma=sigma):
            a, _ = forces(s, tt, yy[:n], yy[n:], stuck, sigma)
            return np.concatenate([yy[n:], a])
        evs = []
        lam0 = forces(s, t, y[:n], y[n:], stuck, sigma)[1]
        for c in range(len(s.contacts)):
            if c in stuck:
                j = stuck.index(c)
                for sg in (-1.0, 1.0):
                    # a start kept stuck a rounding above its limit (_mode_after's 1e-9)
                    # starts its function at 0, not below: else its crossing is never seen
                    off = max(0.0, -(s.static[c] + sg * lam0[j]))

                    def ev(tt, yy, j=j, c=c, sg=sg, stuck=stuck, sigma=sigma, off=off):
                        return s.static[c] + off + sg * forces(s, tt, yy[:n], yy[n:], stuck,
                                                               sigma)[1][j]
                    ev.terminal, ev.direction = True, -1
                    evs.append(ev)
            else:
                def ev(tt, yy, c=c, sigma=sigma):
                    return sigma[c] * (s.D[c] @ yy[n:] - s.belts[c])
                ev.terminal, ev.direction = True, -1
                evs.append(ev)
        # max_step: in a stick the state is trivially smooth and DOP853's steps grow
        # without bound, stepping over a needed force that crosses its limit twice
        sol = solve_ivp(rhs, (t, t_end), y, method="DOP853", rtol=rtol, atol=1e-13,
                        events=evs, max_step=max_step)
        if sol.status != 1:
            break
        t = float(sol.t[-1])
        y = sol.y[:, -1].copy()
        before = (list(stuck), list(sigma))
        w = s.D @ y[n:] - s.belts
        cand_stuck, cand_sigma = list(stuck), list(sigma)
        for c in range(len(s.contacts)):
            if c not in stuck and abs(w[c]) < 1e-7:
                cand_stuck.append(c)
                cand_sigma[c] = 0.0
        _, lam = forces(s, t, y[:n], y[n:], stuck, sigma)
        for j, c in enumerate(stuck):
            if abs(abs(lam[j]) - s.static[c]) < 1e-7 * (1 + s.static[c]):
                cand_stuck.remove(c)
                cand_sigma[c] = -np.sign(lam[j])
        stuck, sigma = _mode_after(s, t, y[:n], y[n:], sorted(cand_stuck), cand_sigma)
        for c in stuck:                     # on the belt exactly
            if c not in before[0]:
                y[n:] += s.D[c] * (s.belts[c] - s.D[c] @ y[n:]) / (s.D[c] @ s.D[c])
        for c in range(len(s.contacts)):
            was, now = c in before[0], c in stuck
            if was and not now:
                out.append((t, "stick-slip", c))
            elif now and not was:
                out.append((t, "slip-stick", c))
            elif not now and before[1][c] != sigma[c]:
                out.append((t, "reversal", c))
    if sol.status == 0:                     # reached t_end (the loop ends there)
        y = sol.y[:, -1]
    return out, (y[:n], y[n:])
