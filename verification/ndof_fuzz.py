"""The n-DOF fuzz campaign (issue 22): random systems, every event checked independently.

    python -m verification.ndof_fuzz --n 10000 --seed 1     # writes docs/verification.md

Each case draws a random valid System (n <= 4 masses: SPD mass and stiffness matrices,
diagonal or full, damping zero, diagonal or full; 1 .. n contacts on coordinates or on the
relative motion of two masses, static >= kinetic (sometimes equal), belts of any sign or
zero; 0 .. 2 harmonics) and a start (stuck on the belts, or a random state, at a random
time), runs ``simulate`` for its first ``--events`` events up to ``--horizon`` and checks
the run with an independent checker (``check_system_run``):

* the exact motion of each segment is recomputed from the engine's start of that segment
  in the engine's claimed mode, without the engine's closed form: the projected equations
  q'' = P (f - C q' - K q - sum_slip d mu sigma) (P = M^-1 - M^-1 D_S^T (D_S M^-1 D_S^T)^-1
  D_S M^-1), written as one linear system with the forcing's cos/sin as extra states and
  advanced by SciPy's matrix exponential (Pade, not the engine's eigenvectors or Taylor
  series);
* missed event: on a fine sampling of every segment (at most 0.02 time units apart, at
  least 200 points) a slipping contact's sigma (d . q' - b) or a stuck contact's
  mu_s - |phi| (the multiplier, from the projected equations) goes below -1e-8 of its
  scale;
* spurious event: at an event, no switching function of the mode before it is at zero
  (|g| / |g'| above 1e-7, time) at the recomputed state;
* state: the engine's event state differs from the recomputed one by more than 1e-8
  (relative);
* inconsistent mode: after each event (and at the start), a stuck contact needs more than
  its static limit, or moves off its belt, or a slipping contact moves against its
  direction.
Case i depends only on (seed, i): ``ndof_case(seed, i)`` rebuilds it.
"""

from __future__ import annotations

import argparse
import math
import time
from collections import Counter
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

import stickslip as ss
from stickslip.friction import Coulomb

from .fuzz import campaign, report, write_section

MISSED, SPURIOUS, STATE, INCONSISTENT, GAVE_UP = 1, 2, 4, 8, 1 << 10
VERDICTS = {MISSED: "missed event (a switching function crossed zero inside a segment)",
            SPURIOUS: "spurious event (no switching function at zero)",
            STATE: "event state differs from the independent solution",
            INCONSISTENT: "mode after an event violates Coulomb's law",
            GAVE_UP: "engine gave up (step limit)"}
EVENTS = 30
HORIZON = 40.0
SAMPLE_DT = 0.02        # the checker's sampling: at most this far apart, ...
SAMPLES_MIN = 200       # ... at least this many per segment
NEG_TOL = 1e-8          # a sampled switching function below -NEG_TOL * scale: missed
TIME_TOL = 1e-7         # |g| / |g'| above this at an event: not at a zero
STATE_TOL = 1e-8
BEGIN, END = "<!-- ndof-fuzz:begin -->", "<!-- ndof-fuzz:end -->"


@dataclass(frozen=True)
class SystemCase:
    """One n-DOF fuzz case: a system and a start."""
    index: int
    system: ss.System
    q0: np.ndarray
    v0: np.ndarray | None
    t0: float


def _spd(rng, n):
    if rng.random() < 0.4:
        return np.diag(rng.uniform(0.3, 3.0, n))
    A = rng.normal(size=(n, n))
    return A @ A.T / n + rng.uniform(0.2, 1.0) * np.eye(n)


def _damping(rng, n):
    u = rng.random()
    if u < 0.2:
        return None                                       # undamped
    if u < 0.7:
        return np.diag(rng.uniform(0, 0.5, n))
    A = rng.normal(size=(n, n)) * rng.uniform(0, 0.3)
    return A @ A.T


def ndof_case(seed: int, i: int) -> SystemCase:
    """Case i of the campaign with this seed (deterministic)."""
    rng = np.random.default_rng([seed, 22, i])
    while True:
        n = int(rng.integers(1, 5))
        contacts = []
        for d in rng.permutation(n)[:int(rng.integers(1, n + 1))]:
            static = rng.uniform(0.2, 2.0)
            kinetic = static if rng.random() < 0.1 else static * rng.uniform(0.3, 1.0)
            belt = 0.0 if rng.random() < 0.1 else rng.uniform(-2, 2)
            law = Coulomb(static=static, kinetic=kinetic)
            if n > 1 and rng.random() < 0.25:
                vec = np.zeros(n)
                vec[d], vec[(d + 1) % n] = 1.0, -1.0
                contacts.append(ss.Contact(direction=tuple(vec), belt=belt, friction=law))
            else:
                contacts.append(ss.Contact(dof=int(d), belt=belt, friction=law))
        forcing = [ss.Harmonic(int(rng.integers(0, n)), rng.uniform(0, 2),
                               rng.uniform(0.2, 3.0), rng.uniform(0, 2 * math.pi))
                   for _ in range(int(rng.integers(0, 3)))]
        try:
            s = ss.System(mass=_spd(rng, n), stiffness=_spd(rng, n), damping=_damping(rng, n),
                          contacts=contacts, forcing=forcing)
        except ValueError:               # dependent directions, a resonance: drawn again
            continue
        u = rng.random()
        q0 = rng.uniform(-2, 2, n)
        t0 = 0.0 if u < 0.3 else float(rng.uniform(0, 50))
        v0 = None if u < 0.5 else rng.uniform(-2, 2, n)
        return SystemCase(i, s, q0, v0, t0)


# ---------------------------------------------------------------- the independent checker
class _ModeFlow:
    """The motion in the mode (stuck, sigma) as one linear system Y' = G Y, Y = (q, v, 1,
    cos_h, sin_h ...) (the harmonics' phases as states), and its multipliers."""

    def __init__(self, s, stuck, sigma):
        n, nh = s.n, len(s.forcing)
        Minv = np.linalg.inv(s.M)
        if stuck:
            Ds = s.D[list(stuck)]
            W = np.linalg.inv(Ds @ Minv @ Ds.T)
            self.Lm = -W @ Ds @ Minv                   # phi = Lm F
            P = Minv + Minv @ Ds.T @ self.Lm
        else:
            self.Lm, P = np.zeros((0, n)), Minv
        e = -s.D.T @ (s.kinetic * np.asarray(sigma, float))      # slip forces
        dim = 2 * n + 1 + 2 * nh
        # F = Fy Y: the net force without the contacts of S
        Fy = np.zeros((n, dim))
        Fy[:, :n], Fy[:, n:2 * n], Fy[:, 2 * n] = -s.K, -s.C, e
        for h, hm in enumerate(s.forcing):
            Fy[hm.dof, 2 * n + 1 + 2 * h] += hm.amplitude
        G = np.zeros((dim, dim))
        G[:n, n:2 * n] = np.eye(n)
        G[n:2 * n] = P @ Fy
        for h, hm in enumerate(s.forcing):
            c, si = 2 * n + 1 + 2 * h, 2 * n + 2 + 2 * h
            G[c, si], G[si, c] = -hm.frequency, hm.frequency
        self.s, self.n, self.G, self.Fy, self.stuck = s, n, G, Fy, tuple(stuck)

    def state(self, t, q, v):
        Y = [q, v, [1.0]]
        for hm in self.s.forcing:
            ph = hm.frequency * t + hm.phase
            Y.append([math.cos(ph), math.sin(ph)])
        return np.concatenate(Y)

    def advance(self, Y, h):
        return sla.expm(self.G * h) @ Y

    def outputs(self, Y):
        """(q, v, a, phi) of states Y (columns)."""
        n = self.n
        return Y[:n], Y[n:2 * n], self.G[n:2 * n] @ Y, self.Lm @ (self.Fy @ Y)


def _functions(s, flow, sigma, Y):
    """Every switching function of the mode at the states Y (rows: contacts, stuck ones
    mu_s - |phi|, slipping ones sigma (d . v - b)) and their scales."""
    q, v, a, phi = flow.outputs(Y)
    g = np.empty((len(s.contacts), Y.shape[1]))
    scale = np.empty(len(s.contacts))
    for c in range(len(s.contacts)):
        if c in flow.stuck:
            f = phi[flow.stuck.index(c)]
            g[c] = s.static[c] - np.abs(f)
            scale[c] = 1.0 + s.static[c] + np.abs(f).max()
        else:
            w = s.D[c] @ v - s.belts[c]
            g[c] = sigma[c] * w
            scale[c] = 1.0 + abs(s.belts[c]) + np.abs(v).max()
    return g, scale


@dataclass
class SystemCheck:
    flags: int = 0
    events: int = 0
    max_time_error: float = 0.0
    max_state_error: float = 0.0
    min_margin: float = np.inf
    tangential: int = 0
    notes: list = None


def check_system_run(system, tr) -> SystemCheck:
    """Checks the run ``tr`` of ``system`` (see the module text): returns the flags."""
    out = SystemCheck(notes=[])
    recs = tr._segments.rec                     # the engine's claims: each segment's mode
    ends = [r[0] for r in recs[1:]] + [float(tr.final[0])]
    ev_t = tr.events.time
    out.events = len(ev_t)
    for k, (t_a, stuck, q_a, v_a, sigma) in enumerate(recs):
        flow = _ModeFlow(system, stuck, sigma)
        Y0 = flow.state(t_a, q_a, v_a)
        _check_mode(system, flow, sigma, Y0, t_a, out)
        t_b = ends[k]
        L = t_b - t_a
        if L <= 0:
            continue
        m = max(SAMPLES_MIN, int(math.ceil(L / SAMPLE_DT)))
        h = L / m
        E = flow.advance(np.eye(len(Y0)), h)
        Ys = np.empty((len(Y0), m + 1))
        Ys[:, 0] = Y0
        for j in range(m):
            Ys[:, j + 1] = E @ Ys[:, j]
        g, scale = _functions(system, flow, sigma, Ys[:, 1:-1])
        if g.size:
            rel = g / scale[:, None]
            out.min_margin = min(out.min_margin, float(rel.min()))
            if rel.min() < -NEG_TOL:
                c, j = np.unravel_index(np.argmin(rel), rel.shape)
                out.flags |= MISSED
                out.notes.append(f"segment {k}: contact {c} at t={t_a + (j + 1) * h:.6g} "
                                 f"has g={g[c, j]:.3g}")
        if k + 1 < len(recs):
            _check_event(system, flow, sigma, Y0, t_a, t_b, recs[k + 1], ev_t, out)
    return out


def _check_mode(s, flow, sigma, Y, t, out):
    """Coulomb's law at the start of a segment in its mode."""
    q, v, a, phi = flow.outputs(Y[:, None])
    for c in range(len(s.contacts)):
        w = float(s.D[c] @ v[:, 0] - s.belts[c])
        sc = 1.0 + abs(s.belts[c]) + np.abs(v).max()
        if c in flow.stuck:
            f = abs(float(phi[flow.stuck.index(c), 0]))
            bad = f > s.static[c] + 1e-9 * (1.0 + s.static[c]) or abs(w) > 1e-9 * sc
        else:
            da = float(s.D[c] @ a[:, 0])
            bad = sigma[c] == 0 or (abs(w) > 1e-9 * sc and np.sign(w) != sigma[c]) or \
                (abs(w) <= 1e-9 * sc and sigma[c] * da < -1e-7 * (1.0 + np.abs(a).max()))
        if bad:
            out.flags |= INCONSISTENT
            out.notes.append(f"t={t:.6g}: contact {c} inconsistent in mode {flow.stuck}")


def _check_event(s, flow, sigma, Y0, t_a, t_b, nxt, ev_t, out):
    """The event group at t_b that ends the segment: its state and its zero."""
    Yb = flow.advance(Y0, t_b - t_a)
    q, v = Yb[:s.n], Yb[s.n:2 * s.n]
    _, _, q_n, v_n, _ = nxt
    err = max(np.abs(q - q_n).max(), np.abs(v - v_n).max()) / (1.0 + np.abs(Yb[:2 * s.n]).max())
    out.max_state_error = max(out.max_state_error, float(err))
    if err > STATE_TOL:
        out.flags |= STATE
        out.notes.append(f"t={t_b:.6g}: state differs by {err:.2e}")
    if not np.any(ev_t == t_b):
        return                                   # the event lies in the transient
    # some function of the old mode is at zero (the trigger: it need not be the contact
    # recorded, e.g. a stick tried that releases another contact instead)
    delta = 1e-6 * (1.0 + abs(t_b - t_a))
    Yd = flow.advance(Y0, max(t_b - t_a - delta, 0.0))
    g, scale = _functions(s, flow, sigma, np.column_stack([Yb, Yd]))
    best = np.inf
    for c in range(len(s.contacts)):
        g1 = (g[c, 0] - g[c, 1]) / delta
        terr = abs(g[c, 0]) / max(abs(g1), 1e-300)
        if abs(g1) < 1e-6 * scale[c] and abs(g[c, 0]) <= 1e-9 * scale[c]:
            out.tangential += 1
            terr = 0.0
        best = min(best, terr)
    out.max_time_error = max(out.max_time_error, float(best))
    if best > TIME_TOL:
        out.flags |= SPURIOUS
        out.notes.append(f"t={t_b:.6g}: no function at zero (time error {best:.2e})")


def run_ndof_case(c: SystemCase, events: int = EVENTS, horizon: float = HORIZON) -> dict:
    """Simulate and check one case; a plain dict for the parent process."""
    t = time.perf_counter()
    tr = ss.simulate(c.system, c.t0 + horizon, q0=c.q0, v0=c.v0, t0=c.t0, max_events=events)
    t_sim = time.perf_counter() - t
    chk = check_system_run(c.system, tr)
    gave_up = tr.stop_reason == "step limit"
    return dict(index=c.index, flags=chk.flags | (GAVE_UP if gave_up else 0),
                events=chk.events, kinds=Counter(tr.events.kind.tolist()),
                stop=tr.stop_reason, time_error=chk.max_time_error,
                state_error=chk.max_state_error,
                margin=chk.min_margin if np.isfinite(chk.min_margin) else 0.0,
                tangential=chk.tangential, evaluations=0, sim_s=t_sim,
                total_s=time.perf_counter() - t, notes=chk.notes[:3], n=c.system.n,
                contacts=len(c.system.contacts))


def ndof_campaign(n: int, seed: int, events: int = EVENTS, horizon: float = HORIZON,
                  case_timeout: float = 60.0, progress: bool = True) -> dict:
    s = campaign(n, seed, events, horizon, case_timeout, progress, runner=run_ndof_case,
                 make_case=ndof_case, verdicts=VERDICTS)
    s["margin_label"] = "smallest sampled switching function inside a segment (relative)"
    return s


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m verification.ndof_fuzz", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=10_000, help="number of cases")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--events", type=int, default=EVENTS, help="events checked per case")
    ap.add_argument("--horizon", type=float, default=HORIZON, help="time simulated per case")
    ap.add_argument("--case-timeout", type=float, default=60.0)
    ap.add_argument("--no-write", action="store_true", help="print only, leave the docs")
    a = ap.parse_args(argv)
    if a.n < 1:
        ap.error(f"--n must be >= 1; got {a.n}")
    s = ndof_campaign(a.n, a.seed, a.events, a.horizon, a.case_timeout)
    text = report(s, "python -m verification.ndof_fuzz")
    print(text)
    if not a.no_write:
        write_section(text, BEGIN, END)
    return 1 if s["n_failing"] + len(s["errors"]) + len(s["hangs"]) else 0


if __name__ == "__main__":
    raise SystemExit(main())
