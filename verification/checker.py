"""An event checker independent of the engine's event logic and of its closed form.

Given the events that :func:`stickslip.simulate` reports, the checker re-derives every segment
between two consecutive events from the engine's state at its start and proves, or refutes:

1. no switching event was skipped inside the segment: the switching function stays positive
   on the open segment (slip: g = sigma (x' - x_v); stick: g = x_fs -+ G);
2. the event at the segment's end really is one: g vanishes there (residual -> time error
   |g| / |g'|), and the state the engine reports agrees with the checker's;
3. the event has the right kind: at x' = x_v a stick if |G| <= x_fs, else a reversal into
   slip in direction sgn G; a breakaway in direction sgn G.

Slip motion is computed without the engine's formulas: the slip equation in direction sigma,
x'' + lam x' + x = -sigma x_fk + sum_k a_k cos(Omega_k t + psi_k), is the autonomous *linear*
system z' = B z in the augmented state

    z = (x, x', sigma x_fk, a_1 cos(Omega_1 t + psi_1), a_1 sin(...), ..., a_H sin(...)),

so z(t + h) = exp(B h) z(t), evaluated by its Taylor series with ||B h||_inf <= 1/2 (30 terms,
truncation < 1e-20).  This one formula covers under-, critically and over-damped motion and
exact resonance alike (no particular solution, no special cases).  Derivatives are
x^(m) = r_m . z with r_m = e_1^T B^m.

The proof that g keeps its sign on [a, a + h] is a Taylor bound: with |g''| <= C on the
interval, g(a + u) >= g(a) + g'(a) u - C u^2/2 and g(b - w) >= g(b) - g'(b) w - C w^2/2; the
interval is cleared when the two regions where these lower bounds are positive cover it.
Otherwise it is bisected (bounded depth).  C is rigorous:
  slip:  |x'''(a + u)| <= |r_3 . z(a)| + h ||r_4||_1 ||z(a)||_inf e^{||B||_inf h};
  stick: |G''(a + u)| <= |F''(a)| + h sum_k |a_k| Omega_k^3.
Only a window of width <= ``EDGE`` next to each event (where g = 0 by construction) is exempt.

A point with g < -tol is a proven sign change (a missed event); an interval that cannot be
cleared down to the smallest width although g >= -tol on it is an unresolved near-tangency,
counted separately and never silently passed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

# verdicts of one segment (bit flags: several can hold)
OK = 0
MISSED = 1          # proven sign change of g inside the segment: an event was skipped
SPURIOUS = 2        # the reported event is not a root of g (time error above TIME_TOL)
WRONG_KIND = 4      # stick vs reversal, or direction, contradicts the friction law
BAD_STATE = 8       # the engine's state at the event disagrees with the checker's
UNRESOLVED = 16     # a near-tangency the checker cannot decide in double precision
NONFINITE = 32      # NaN or inf in the engine's output
VERDICTS = {MISSED: "missed", SPURIOUS: "spurious", WRONG_KIND: "wrong kind",
            BAD_STATE: "bad state", UNRESOLVED: "unresolved", NONFINITE: "non-finite"}

TIME_TOL = 1e-9      # an event time off by more than this (absolute) is not that root,
RESID_TOL = 1e-12    # unless its residual |g| is within this (relative): a tangential root
TANGENT = 1e-6       # |g'| below this at an event: a near-tangential root
STATE_TOL = 1e-9     # |x_engine - x_checker| at an event, relative to the motion's size
G_TOL = 1e-12        # g < -G_TOL * scale at a point is a proven sign change
EDGE = 1e-11         # width exempt next to an event (where g vanishes by construction)
MIN_WIDTH = 1e-13    # bisection stops here
KIND_TOL = 1e-10     # ||G| - x_fs| below this (relative) at a slip end: either kind is right
MAX_STACK = 256
MAX_EVALS = 2_000_000  # per segment: beyond this the segment is reported unresolved


# --------------------------------------------------------------------------- slip motion
@njit(cache=True)
def aug_matrix(lam, oms):
    """B of z' = B z (see module docstring); z[2] = sigma x_fk is constant."""
    H = oms.shape[0]
    d = 3 + 2 * H
    B = np.zeros((d, d))
    B[0, 1] = 1.0
    B[1, 0] = -1.0
    B[1, 1] = -lam
    B[1, 2] = -1.0
    for k in range(H):
        c = 3 + 2 * k
        B[1, c] = 1.0
        B[c, c + 1] = -oms[k]
        B[c + 1, c] = oms[k]
    return B


@njit(cache=True)
def inf_norm(B):
    m = 0.0
    for i in range(B.shape[0]):
        s = 0.0
        for j in range(B.shape[1]):
            s += abs(B[i, j])
        m = max(m, s)
    return m


@njit(cache=True)
def expm_apply(B, z, h, out, tmp, tmp2):
    """out = exp(B h) z by Taylor series (caller keeps ||B h||_inf <= 1/2)."""
    d = z.shape[0]
    for i in range(d):
        out[i] = z[i]
        tmp[i] = z[i]
    for m in range(1, 40):
        f = h / m
        big = 0.0
        for i in range(d):
            s = 0.0
            for j in range(d):
                s += B[i, j] * tmp[j]
            tmp2[i] = s * f
        for i in range(d):
            tmp[i] = tmp2[i]
            out[i] += tmp[i]
            big = max(big, abs(tmp[i]))
        if big == 0.0 or (m > 3 and big < 1e-20 * (1.0 + np.max(np.abs(out)))):
            break


@njit(cache=True)
def rows(B):
    """r_m = e_1^T B^m for m = 0..4 (x^(m) = r_m . z)."""
    d = B.shape[0]
    R = np.zeros((5, d))
    R[0, 0] = 1.0
    for m in range(1, 5):
        for j in range(d):
            s = 0.0
            for i in range(d):
                s += R[m - 1, i] * B[i, j]
            R[m, j] = s
    return R


@njit(cache=True)
def initial_z(t, x, v, sig, xfk, amps, oms, psis):
    H = amps.shape[0]
    z = np.zeros(3 + 2 * H)
    z[0] = x
    z[1] = v
    z[2] = sig * xfk
    for k in range(H):
        a = oms[k] * t + psis[k]
        z[3 + 2 * k] = amps[k] * math.cos(a)
        z[4 + 2 * k] = amps[k] * math.sin(a)
    return z


@njit(cache=True)
def positive_span(c, b, C):
    """(u0, u1): where c + b u - C u^2/2 > 0 for u >= 0 (u1 < u0 if nowhere)."""
    if C <= 0.0:
        if c > 0.0:
            return 0.0, math.inf if b >= 0.0 else c / -b
        if b > 0.0:
            return -c / b, math.inf
        return 1.0, 0.0
    disc = b * b + 2.0 * C * c
    if disc < 0.0:
        return 1.0, 0.0
    sq = math.sqrt(disc)
    u1 = (b + sq) / C
    if c > 0.0:
        return 0.0, u1
    if b + sq <= 0.0:
        return 1.0, 0.0
    return -2.0 * c / (b + sq), u1


@njit(cache=True)
def covered(ga, gpa, gb, gpb, C, h, e0, e1):
    """Do the two Taylor lower bounds prove g > 0 on (e0, h - e1)?"""
    l0, l1 = positive_span(ga, gpa, C)
    r0, r1 = positive_span(gb, -gpb, C)
    # left covers (l0, l1), right covers (h - r1, h - r0) in u
    if l0 <= e0 and l1 >= h - e1:
        return True
    if r0 <= e1 and h - r1 <= e0:
        return True
    return l0 <= e0 and r0 <= e1 and l1 >= h - r1


@njit(cache=True)
def edge_window(gp, C, gtol):
    """Width next to an event inside which g is within rounding (gtol) of 0 and cannot be
    resolved: gtol/|g'| at a transversal zero, sqrt(2 gtol/C) at a tangential one."""
    if gp * gp > 2.0 * C * gtol:
        return EDGE + gtol / abs(gp)
    return EDGE + math.sqrt(2.0 * gtol / max(C, 1e-300))


@njit(cache=True)
def _track(ga, gb, at0, at1, gtol, gmin, flags):
    """Record g at the ends of an interval (not at an event): smallest value, and MISSED
    if one is a proven sign change."""
    for g, at in ((ga, at0), (gb, at1)):
        if not at:
            gmin = min(gmin, g)
            if g < -gtol:
                flags |= MISSED
    return gmin, flags


@njit(cache=True)
def _slip_g(R, z, sig, xv):
    v = 0.0
    a = 0.0
    for j in range(z.shape[0]):
        v += R[1, j] * z[j]
        a += R[2, j] * z[j]
    return sig * (v - xv), sig * a


@njit(cache=True)
def _slip_C(R, z, h, n4, nB):
    x3 = 0.0
    for j in range(z.shape[0]):
        x3 += R[3, j] * z[j]
    return abs(x3) + h * n4 * np.max(np.abs(z)) * math.exp(nB * h)


@njit(cache=True)
def check_slip(lam, xfk, xv, amps, oms, psis, sig, t0, x0, v0, t1, edge0, edge1, tres=0.0):
    """Check a slip segment [t0, t1] in direction sig from (x0, v0).

    edge0/edge1: the start/end is an event (g = 0 there, a window of EDGE is exempt).
    Returns (flags, x(t1), v(t1), g(t1), g'(t1), min g seen inside, evaluations).
    """
    B = aug_matrix(lam, oms)
    R = rows(B)
    n4 = 0.0
    for j in range(B.shape[0]):
        n4 += abs(R[4, j])
    nB = inf_norm(B)
    hmax = 0.5 / nB
    d = B.shape[0]
    z = initial_z(t0, x0, v0, sig, xfk, amps, oms, psis)
    scale = 1.0 + abs(xv) + np.max(np.abs(z))
    # rounding level of g, plus what an event time rounded to tres (ulps of tau) moves it
    gtol = G_TOL * scale + tres * (abs(_slip_g(R, z, sig, xv)[1]) + scale)
    edge = EDGE + tres
    tmp = np.empty(d)
    tmp2 = np.empty(d)
    zn = np.empty(d)
    # bisection stack: interval starts/ends and their states
    sa = np.empty(MAX_STACK)
    sb = np.empty(MAX_STACK)
    za = np.empty((MAX_STACK, d))
    zb = np.empty((MAX_STACK, d))
    flags = 0
    gmin = math.inf
    evals = 0
    L = t1 - t0
    n = max(1, int(math.ceil(L / hmax)))
    h0 = L / n
    g0, gp0 = _slip_g(R, z, sig, xv)
    w0 = edge_window(gp0, _slip_C(R, z, h0, n4, nB), gtol) if edge0 else 0.0
    w1 = 0.0
    if edge1:
        zend = np.empty(d)
        zc = z.copy()
        for i in range(n):
            expm_apply(B, zc, h0, zend, tmp, tmp2)
            zc[:] = zend
        g1e, gp1e = _slip_g(R, zc, sig, xv)
        w1 = edge_window(gp1e, _slip_C(R, zc, h0, n4, nB), gtol)
    for i in range(n):
        expm_apply(B, z, h0, zn, tmp, tmp2)
        evals += 1
        top = 0
        sa[0] = i * h0
        sb[0] = (i + 1) * h0 if i < n - 1 else L
        za[0, :] = z
        zb[0, :] = zn
        top = 1
        while top > 0:
            top -= 1
            a = sa[top]
            b = sb[top]
            h = b - a
            ga, gpa = _slip_g(R, za[top], sig, xv)
            gb, gpb = _slip_g(R, zb[top], sig, xv)
            at0 = edge0 and a == 0.0
            at1 = edge1 and b == L
            gmin, flags = _track(ga, gb, at0, at1, gtol, gmin, flags)
            if flags & MISSED or evals > MAX_EVALS:
                break                      # proven (or given up): no need to look further
            e0 = edge if at0 else 0.0
            e1 = edge if at1 else 0.0
            C = _slip_C(R, za[top], h, n4, nB)
            if covered(ga, gpa, gb, gpb, C, h, e0, e1):
                continue
            if (edge0 and b <= w0) or (edge1 and a >= L - w1):
                continue
            if h <= MIN_WIDTH * (1.0 + abs(t0) + abs(b)) or top + 2 > MAX_STACK:
                if (flags & MISSED) == 0:
                    flags |= UNRESOLVED
                continue
            m = 0.5 * h
            zmid = np.empty(d)
            expm_apply(B, za[top], m, zmid, tmp, tmp2)
            evals += 1
            za[top + 1, :] = zmid
            zb[top + 1, :] = zb[top]
            sa[top + 1] = a + m
            sb[top + 1] = b
            zb[top, :] = zmid
            sb[top] = a + m
            top += 2
        z = zn.copy()
    if evals > MAX_EVALS and (flags & MISSED) == 0:
        flags |= UNRESOLVED
    x1 = 0.0
    v1 = 0.0
    for j in range(d):
        x1 += R[0, j] * z[j]
        v1 += R[1, j] * z[j]
    g1, gp1 = _slip_g(R, z, sig, xv)
    return flags, x1, v1, g1, gp1, gmin, evals


# --------------------------------------------------------------------------- stick
@njit(cache=True)
def forcing3(amps, oms, psis, t):
    """F, F', F'' at t, and sum |a| Omega^3 (bound of |F'''|)."""
    f0 = f1 = f2 = f3 = 0.0
    for k in range(amps.shape[0]):
        a = oms[k] * t + psis[k]
        c = math.cos(a)
        s = math.sin(a)
        f0 += amps[k] * c
        f1 -= amps[k] * oms[k] * s
        f2 -= amps[k] * oms[k] ** 2 * c
        f3 += abs(amps[k]) * oms[k] ** 3
    return f0, f1, f2, f3


@njit(cache=True)
def _stick_G(lam, xv, amps, oms, psis, t0, x0, t):
    f0, f1, f2, f3 = forcing3(amps, oms, psis, t)
    x = x0 + xv * (t - t0)
    return -lam * xv - x + f0, f1 - xv, f2, f3


@njit(cache=True)
def check_stick(lam, xfs, xv, amps, oms, psis, t0, x0, t1, edge0, edge1, tres=0.0):
    """Check a stick segment [t0, t1] from x0: |G| < x_fs inside.

    Returns (flags, G(t1), G'(t1), min of x_fs - |G| seen inside, evaluations).
    """
    om_max = 1.0
    for k in range(oms.shape[0]):
        om_max = max(om_max, oms[k])
    hmax = 0.5 / om_max
    L = t1 - t0
    n = max(1, int(math.ceil(L / hmax)))
    h0 = L / n
    scale = xfs + abs(lam * xv) + abs(x0) + abs(xv * L) + np.sum(np.abs(amps))
    gtol = G_TOL * scale + tres * (abs(xv) + np.sum(np.abs(amps) * oms))
    edge = EDGE + tres
    sa = np.empty(MAX_STACK)
    sb = np.empty(MAX_STACK)
    flags = 0
    gmin = math.inf
    evals = 0
    w0 = w1 = 0.0
    for s in (1.0, -1.0):
        if edge0:
            G, G1, G2, f3 = _stick_G(lam, xv, amps, oms, psis, t0, x0, t0)
            if abs(xfs - s * G) <= gtol:
                w0 = max(w0, edge_window(G1, abs(G2) + h0 * f3, gtol))
        if edge1:
            G, G1, G2, f3 = _stick_G(lam, xv, amps, oms, psis, t0, x0, t1)
            if abs(xfs - s * G) <= 1e3 * gtol:
                w1 = max(w1, edge_window(G1, abs(G2) + h0 * f3, gtol))
    for i in range(n):
        top = 1
        sa[0] = i * h0
        sb[0] = (i + 1) * h0 if i < n - 1 else L
        while top > 0:
            top -= 1
            a = sa[top]
            b = sb[top]
            h = b - a
            Ga, G1a, G2a, f3 = _stick_G(lam, xv, amps, oms, psis, t0, x0, t0 + a)
            Gb, G1b, G2b, f3 = _stick_G(lam, xv, amps, oms, psis, t0, x0, t0 + b)
            evals += 2
            C = abs(G2a) + h * f3
            at0 = edge0 and a == 0.0
            at1 = edge1 and b == L
            e0 = edge if at0 else 0.0
            e1 = edge if at1 else 0.0
            ok = True
            for s in (1.0, -1.0):       # g = x_fs - s G
                ga = xfs - s * Ga
                gb = xfs - s * Gb
                gmin, flags = _track(ga, gb, at0, at1, gtol, gmin, flags)
                if not covered(ga, -s * G1a, gb, -s * G1b, C, h, e0, e1):
                    ok = False
            if flags & MISSED or evals > MAX_EVALS:
                break
            if ok or (edge0 and b <= w0) or (edge1 and a >= L - w1):
                continue
            if h <= MIN_WIDTH * (1.0 + abs(t0) + abs(b)) or top + 2 > MAX_STACK:
                if (flags & MISSED) == 0:
                    flags |= UNRESOLVED
                continue
            m = a + 0.5 * h
            sa[top + 1] = m
            sb[top + 1] = b
            sb[top] = m
            top += 2
    if evals > MAX_EVALS and (flags & MISSED) == 0:
        flags |= UNRESOLVED
    G, G1, G2, f3 = _stick_G(lam, xv, amps, oms, psis, t0, x0, t1)
    return flags, G, G1, gmin, evals


# --------------------------------------------------------------------------- a whole run
@dataclass
class RunCheck:
    """Verdict on one simulated run: per-segment flags and the worst errors seen."""
    flags: int = 0
    segments: int = 0
    events: int = 0
    max_time_error: float = 0.0       # |g|/|g'| at the reported transversal events
    tangential: int = 0               # events with |g'| < TANGENT (near-tangential roots)
    max_state_error: float = 0.0      # |x_engine - x_checker| / scale at events
    min_margin: float = math.inf      # smallest g seen strictly inside a segment
    evaluations: int = 0
    notes: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.flags == OK

    def verdicts(self) -> list[str]:
        return [name for bit, name in VERDICTS.items() if self.flags & bit]


def forcing_arrays(osc):
    amps, mults, phases = osc.harmonics()
    return (np.array(amps, float), np.array(mults, float) * osc.omega, np.array(phases, float))


def reduce_time(osc, t: float) -> float:
    """t minus a whole number of forcing periods, in [0, T), computed with mpmath (so that
    the checker's cos/sin arguments stay small at tau ~ 1e7 independently of the engine)."""
    if abs(t) < 1e3:
        return t
    import mpmath
    with mpmath.workdps(40):
        T = 2 * mpmath.pi / mpmath.mpf(osc.omega)
        m = mpmath.floor(mpmath.mpf(t) / T)
        return float(mpmath.mpf(t) - m * T)


def _time_error(g, gp):
    if g == 0.0:
        return 0.0
    return abs(g) / abs(gp) if gp != 0.0 else math.inf


def check_run(osc, traj, x0=0.0, v0=None, t0=0.0) -> RunCheck:
    """Check every event of ``traj = simulate(osc, t_end, x0, v0, t0)`` and the motion
    between them, up to ``traj.final`` (see module docstring)."""
    amps, oms, psis = forcing_arrays(osc)
    lam, xfk, xfs, xv = osc.lam, osc.xfk, osc.xfs, osc.xv
    ev = traj.events
    out = RunCheck(events=len(ev))
    arrays = (ev.time, ev.x, ev.v, np.asarray(traj.final[:3], float))
    if not all(np.all(np.isfinite(a)) for a in arrays):
        out.flags |= NONFINITE
        return out
    v0 = xv if v0 is None else float(v0)
    mode = 0 if v0 == xv else (1 if v0 > xv else -1)
    t, x, v = float(t0), float(x0), float(v0)
    start_is_event = False
    times = list(ev.time) + [float(traj.final[0])]
    for i, t_next in enumerate(times):
        last = i == len(ev)
        if last and len(ev) and t_next == t and traj.final[1] == x:
            break                         # stopped at an event (max_events): nothing after it
        if not last and ev.kind[i] == "stick-slip" and i == 0 and ev.time[0] == t0 \
                and mode == 0:
            # a release at t0: the start is already outside the stick band
            G = -lam * xv - x + float(osc.forcing(reduce_time(osc, t)))
            if abs(G) < xfs * (1 - KIND_TOL) or int(np.sign(G)) != int(ev.mode[0]):
                out.flags |= WRONG_KIND
                out.notes.append(f"release at t0 with G={G!r}, mode {ev.mode[0]}")
            mode, start_is_event = int(ev.mode[0]), True
            continue
        _segment(out, osc, (lam, xfk, xfs, xv, amps, oms, psis), mode, t, x, v, t_next,
                 start_is_event, None if last else (ev.x[i], ev.v[i], ev.kind[i],
                                                   int(ev.mode[i])),
                 traj.final if last else None)
        if last:
            break
        t, x, v, mode = float(ev.time[i]), float(ev.x[i]), float(ev.v[i]), int(ev.mode[i])
        start_is_event = True
    return out


def _segment(out, osc, p, mode, t, x, v, t_next, edge0, event, final):
    """Check one segment [t, t_next] in ``mode`` ending at ``event`` (or at the final state)."""
    lam, xfk, xfs, xv, amps, oms, psis = p
    out.segments += 1
    edge1 = event is not None
    if t_next < t:
        out.flags |= BAD_STATE
        out.notes.append(f"event times go backwards at t={t!r}")
        return
    # event times are doubles: at tau ~ 1e7 they are known to ulp(tau) ~ 2e-9 only
    tres = 4.0 * float(np.spacing(max(abs(t), abs(t_next))))
    tr = reduce_time(osc, t)
    tr_next = tr + (t_next - t)
    if mode == 0:
        # a start exactly on a threshold (not released: G moves inwards) is an edge too
        G0 = -lam * xv - x + float(osc.forcing(tr))
        edge0 = edge0 or abs(xfs - abs(G0)) <= G_TOL * (1.0 + xfs + abs(x))
        fl, G, G1, gmin, n = check_stick(lam, xfs, xv, amps, oms, psis, tr, x, tr_next, edge0,
                                         edge1, tres)
        x1, v1 = x + xv * (t_next - t), xv
        terr = resid = 0.0
        if edge1:
            s = event[3]
            terr = _time_error(xfs - abs(G), G1)
            resid = abs(xfs - abs(G))
            if s == 0 or event[2] != "stick-slip":
                fl |= WRONG_KIND
            elif np.sign(G) != s or s * G1 < -1e-9 * (1 + abs(G1)):
                fl |= WRONG_KIND
    else:
        sig = float(mode)
        fl, x1, v1, g1, gp1, gmin, n = check_slip(lam, xfk, xv, amps, oms, psis, sig, tr, x, v,
                                                  tr_next, edge0, edge1, tres)
        terr = resid = 0.0
        if edge1:
            terr = _time_error(g1, gp1)
            resid = abs(g1)
            G = -lam * xv - event[0] + float(osc.forcing(tr_next))
            band = KIND_TOL * (1.0 + xfs)
            if abs(abs(G) - xfs) > band:
                want = ("slip-stick", 0) if abs(G) <= xfs else ("reversal", int(np.sign(G)))
                if (event[2], event[3]) != want:
                    fl |= WRONG_KIND
            elif event[2] not in ("slip-stick", "reversal"):
                fl |= WRONG_KIND
            if event[2] == "reversal" and event[3] != -mode:
                fl |= WRONG_KIND
    out.evaluations += n
    out.min_margin = min(out.min_margin, gmin)
    # not a root: the time is off AND the residual is beyond rounding (at a tangency the
    # time is only defined to ~sqrt(eps) while the residual stays at rounding level)
    if terr > TIME_TOL + tres and resid > RESID_TOL * (1.0 + xfs + abs(x) + abs(v)):
        fl |= SPURIOUS
    slope = abs(G1) if mode == 0 else abs(gp1)
    if edge1 and slope < TANGENT:
        out.tangential += 1                # time defined to ~sqrt(eps) only: not counted
    else:
        out.max_time_error = max(out.max_time_error, terr)
    ref = event if edge1 else final[1:3]
    scale = 1.0 + abs(x) + abs(v) + abs(xv) + float(np.sum(amps))
    derr = max(abs(ref[0] - x1), abs(ref[1] - v1) if not edge1 else 0.0) / scale
    if edge1 and ref[1] != xv:
        fl |= BAD_STATE
    out.max_state_error = max(out.max_state_error, derr)
    if derr > STATE_TOL:
        fl |= BAD_STATE
    if fl:
        out.notes.append(f"segment mode {mode} [{t!r}, {t_next!r}]: flags {fl}, time err "
                         f"{terr:.3g}, state err {derr:.3g}, min g {gmin:.3g}")
    out.flags |= fl
