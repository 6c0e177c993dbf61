"""The n-DOF engine's event loop, compiled: whole event sequences without Python.

The loop is the one of ``core/simulate_system.py`` (its module text states the rules of
the mode resolution); this is its compiled form.  Everything is arrays:

* the mode table: one row of ``ftab`` (float) and ``ctab`` (complex) per built stuck set
  (its ``slot``), the mode's constant arrays laid out by ``mode_views`` (the one layout,
  used by the Python side to fill a row and by the kernel to read it);  ``slot_stuck``
  (slots, contacts) marks its stuck contacts, ``slot_used`` the step it was last used at
  (so that the Python side may drop the least recently used one when the table is full);
* the state: the current segment's start (t, q, v, sigma, stuck), the search's restart
  point u_start, the grazing count, the contacts just released (``fresh``);
* the records: events (time, kind, contact, q, v) and segments (start, stuck set, sigma,
  and the saltation data of the event that began it).

The kernel returns to Python with ``NEED_MODE`` (the stuck set ``need`` has no slot: the
caller builds it with ``core/_modes.py`` and calls again) or ``GROW`` (the record arrays
are full).  Both are met before anything of the current event is committed, and the
state always describes the start of a segment search, so a resumed run repeats the same
arithmetic as an uninterrupted one: its results are bit-identical.  Every loop is bounded:
``max_steps`` safe steps per search (``first_event``), 60 grazing restarts, a mode
resolution of at most ``MAX_RESOLVE`` candidate modes.
"""

import math

import numpy as np
from numba import njit

from .ndof import FOUND, NO_EVENT, evaluate, expm_times, first_event

DONE = 0          # the run ended (its stop code is in ist[I_STOP])
NEED_MODE = 1     # the stuck set ``need`` has no slot in the table
GROW = 2          # the event or segment records are full

STOP_NONE = 0     # ran to t_end
STOP_STEPS = 1    # "step limit"
STOP_EVENTS = 2   # "max_events reached"

KIND_STICK = 0    # "slip-stick"
KIND_RELEASE = 1  # "stick-slip"
KIND_REVERSAL = 2  # "reversal"

# the integer state ist
I_PHASE, I_GRAZES, I_NEV, I_NSEG, I_STOP, I_CLOCK, I_KEEP0 = range(7)
# the float state fst
F_T, F_USTART = range(2)

MAX_RESOLVE = 256        # candidate modes one event's resolution may try
REL_TOL = 1e-11          # as core/simulate_system.py: forces/speeds within it are at a limit
ZERO_TOL = 64 * 2.0 ** -52


@njit(cache=True)
def _take(row, at, size):
    return row[at:at + size], at + size


@njit(cache=True)
def mode_views(ftab, ctab, slot, n, nc, nh, k):
    """The arrays of the mode in ``slot`` (k stuck contacts, m = n - k free coordinates),
    views into its table rows:

    float: Z (n, m), Y (n, k), LZ (m, n), Yb = Y b_S (n), Fl = -K Y b_S (n), CYb = C Y b_S
    (n), KY (n, k), Ds (k, n), A, Ainv (2m, 2m), B (2m, n), p1 (2m), Lt, Jt (n + k, 2m / n:
    the rows q'', phi_S of Lz, J), and per contact c (its unsigned switching row: phi_j if
    stuck, d_c . q' if slipping) fL = row Lz, fLA = fL A (nc, 2m), fLA2n = |fL A^2| (nc),
    fJ = row J (nc, n), fp1 = row poly1, fext = row (extra0 without Y s0) (nc);
    complex: lam (2m), V, Vinv (2m, 2m), Rc (nh, 2m: R_h's column of the harmonic's dof),
    fLV = fL V (nc, 2m), fH = row (Lz Rc_h + J e_dof_h) (nc, nh).
    """
    m = n - k
    m2 = 2 * m
    fr = ftab[slot]
    cr = ctab[slot]
    a = 0
    Z, a = _take(fr, a, n * m)
    Y, a = _take(fr, a, n * k)
    LZ, a = _take(fr, a, m * n)
    Yb, a = _take(fr, a, n)
    Fl, a = _take(fr, a, n)
    CYb, a = _take(fr, a, n)
    KY, a = _take(fr, a, n * k)
    Ds, a = _take(fr, a, k * n)
    A, a = _take(fr, a, m2 * m2)
    Ainv, a = _take(fr, a, m2 * m2)
    B, a = _take(fr, a, m2 * n)
    p1, a = _take(fr, a, m2)
    Lt, a = _take(fr, a, (n + k) * m2)
    Jt, a = _take(fr, a, (n + k) * n)
    fL, a = _take(fr, a, nc * m2)
    fLA, a = _take(fr, a, nc * m2)
    fLA2n, a = _take(fr, a, nc)
    fJ, a = _take(fr, a, nc * n)
    fp1, a = _take(fr, a, nc)
    fext, a = _take(fr, a, nc)
    b = 0
    lam, b = _take(cr, b, m2)
    V, b = _take(cr, b, m2 * m2)
    Vinv, b = _take(cr, b, m2 * m2)
    Rc, b = _take(cr, b, nh * m2)
    fLV, b = _take(cr, b, nc * m2)
    fH, b = _take(cr, b, nc * nh)
    return (Z.reshape((n, m)), Y.reshape((n, k)), LZ.reshape((m, n)), Yb, Fl, CYb,
            KY.reshape((n, k)), Ds.reshape((k, n)), A.reshape((m2, m2)),
            Ainv.reshape((m2, m2)), B.reshape((m2, n)), p1, Lt.reshape((n + k, m2)),
            Jt.reshape((n + k, n)), fL.reshape((nc, m2)), fLA.reshape((nc, m2)), fLA2n,
            fJ.reshape((nc, n)), fp1, fext, lam, V.reshape((m2, m2)),
            Vinv.reshape((m2, m2)), Rc.reshape((nh, m2)), fLV.reshape((nc, m2)),
            fH.reshape((nc, nh)), a, b)


@njit(cache=True)
def mode_sizes(n, nc, nh):
    """The float and complex row lengths the largest mode needs (over k = 0 .. nc)."""
    fmax = 0
    cmax = 0
    for k in range(nc + 1):
        m, m2 = n - k, 2 * (n - k)
        f = (n * m + n * k + m * n + 3 * n + n * k + k * n + 2 * m2 * m2 + m2 * n + m2
             + (n + k) * m2 + (n + k) * n + 2 * nc * m2 + nc + nc * n + 2 * nc)
        c = m2 + 2 * m2 * m2 + nh * m2 + nc * m2 + nc * nh
        fmax = max(fmax, f)
        cmax = max(cmax, c)
    return fmax, cmax


@njit(cache=True)
def find_slot(stuck, slot_stuck, nslots):
    """The slot of the stuck set ``stuck`` (0/1 per contact), or -1."""
    nc = stuck.size
    for s in range(nslots):
        same = True
        for c in range(nc):
            if slot_stuck[s, c] != stuck[c]:
                same = False
                break
        if same:
            return s
    return -1


@njit(cache=True)
def segment_core(mv, n, nc, nh, k, stk, modal, t0, q0, v0, sigma, D, kinetic, amp, freq,
                 phase, hdof, c0, av, p0, Fc, Fhs, s0):
    """The segment starting at (t0, q0, v0) with slip directions sigma in the mode ``mv``:
    s0 = D_S q0, the constant force Fc, the harmonics' complex amplitudes Fhs at t0, the
    particular solution's p0, c0 = z0 - z_p(0) and (modal path) av = V^-1 c0.
    (The closed form of ``core/_modes.py``'s ``Segment``.)"""
    (Z, Y, LZ, Yb, Fl, CYb, KY, Ds, A, Ainv, B, p1, Lt, Jt, fL, fLA, fLA2n, fJ, fp1, fext,
     lam, V, Vinv, Rc, fLV, fH, _, _) = mv
    m = n - k
    m2 = 2 * m
    for j in range(k):
        s = 0.0
        for i in range(n):
            s += Ds[j, i] * q0[i]
        s0[j] = s
    for i in range(n):
        f = -CYb[i]
        for c in range(nc):
            f -= D[c, i] * (kinetic[c] * sigma[c])
        for j in range(k):
            f -= KY[i, j] * s0[j]
        Fc[i] = f
    for h in range(nh):
        Fhs[h] = amp[h] * np.exp(1j * (phase[h] + freq[h] * t0))
    for r in range(m2):
        s = p1[r]
        for j in range(n):
            s -= B[r, j] * Fc[j]
        c0[r] = s                           # p1 - B Fc, then p0 = Ainv (p1 - B Fc)
    for r in range(m2):
        s = 0.0
        for j in range(m2):
            s += Ainv[r, j] * c0[j]
        p0[r] = s
    for r in range(m):
        s = 0.0
        sv = 0.0
        for i in range(n):
            s += LZ[r, i] * q0[i]
            sv += LZ[r, i] * v0[i]
        c0[r] = s
        c0[m + r] = sv
    for r in range(m2):
        zp = p0[r]
        for h in range(nh):
            zp += (Rc[h, r] * Fhs[h]).real
        c0[r] -= zp
    if modal:
        for r in range(m2):
            s = 0j
            for j in range(m2):
                s += Vinv[r, j] * c0[j]
            av[r] = s


@njit(cache=True)
def _z_at(mv, n, k, modal, u, freq, nh, c0, av, p0, Fhs, z):
    """z(u) = e^{A u} c0 + p0 + p1 u + Re sum_h Rc_h Fhs_h e^{i w_h u} (2m)."""
    (Z, Y, LZ, Yb, Fl, CYb, KY, Ds, A, Ainv, B, p1, Lt, Jt, fL, fLA, fLA2n, fJ, fp1, fext,
     lam, V, Vinv, Rc, fLV, fH, _, _) = mv
    m2 = 2 * (n - k)
    if m2 == 0:
        return
    if modal:
        for r in range(m2):
            s = 0.0
            for j in range(m2):
                s += (V[r, j] * (av[j] * np.exp(lam[j] * u))).real
            z[r] = s
    else:
        expm_times(A, u, c0, z)
    for r in range(m2):
        s = p0[r] + p1[r] * u
        for h in range(nh):
            s += (Rc[h, r] * (Fhs[h] * np.exp(1j * freq[h] * u))).real
        z[r] += s


@njit(cache=True)
def state_at(mv, n, k, modal, u, freq, nh, c0, av, p0, s0, Fhs, z, q, v):
    """q, v at u after the segment's start: q = Z r + Y (s0 + b_S u), v = Z r' + Y b_S."""
    (Z, Y, LZ, Yb, Fl, CYb, KY, Ds, A, Ainv, B, p1, Lt, Jt, fL, fLA, fLA2n, fJ, fp1, fext,
     lam, V, Vinv, Rc, fLV, fH, _, _) = mv
    m = n - k
    _z_at(mv, n, k, modal, u, freq, nh, c0, av, p0, Fhs, z)
    for i in range(n):
        sq = Yb[i] * u
        for j in range(k):
            sq += Y[i, j] * s0[j]
        sv = Yb[i]
        for r in range(m):
            sq += Z[i, r] * z[r]
            sv += Z[i, r] * z[m + r]
        q[i] = sq
        v[i] = sv


@njit(cache=True)
def accel_forces_at0(mv, n, k, modal, freq, amp_re, hdof, nh, c0, av, p0, Fc, Fhs, z, out):
    """The outputs q'' (n) and phi_S (k) at the segment's start: Lt z(0) + Jt F(0), with
    F(0) = Fc + Re Fhs_h at each harmonic's coordinate (amp_re: scratch, n)."""
    (Z, Y, LZ, Yb, Fl, CYb, KY, Ds, A, Ainv, B, p1, Lt, Jt, fL, fLA, fLA2n, fJ, fp1, fext,
     lam, V, Vinv, Rc, fLV, fH, _, _) = mv
    m2 = 2 * (n - k)
    _z_at(mv, n, k, modal, 0.0, freq, nh, c0, av, p0, Fhs, z)
    for j in range(n):
        amp_re[j] = Fc[j]
    for h in range(nh):
        amp_re[hdof[h]] += Fhs[h].real
    for r in range(n + k):
        s = 0.0
        for j in range(m2):
            s += Lt[r, j] * z[j]
        for j in range(n):
            s += Jt[r, j] * amp_re[j]
        out[r] = s


@njit(cache=True)
def functions(mv, n, nc, nh, k, stk_of, sigma, static, belts, modal, c0, av, p0, Fc, Fhs,
              acoef, p, l, P, L, LA, LA2n, scale, lab_c, lab_s):
    """The segment's switching functions g >= 0, in the order of ``_Run._functions_of``:
    per contact, stuck (position j in the stuck list): g = mu_s -+ phi_j (two functions,
    sign -1 then +1); slipping: g = sigma_c (d_c . q' - b_c).  Fills the kernel arrays
    of ``first_event`` (rows of the functions) and each one's scale; returns their number."""
    (Z, Y, LZ, Yb, Fl, CYb, KY, Ds, A, Ainv, B, p1, Lt, Jt, fL, fLA, fLA2n, fJ, fp1, fext,
     lam, V, Vinv, Rc, fLV, fH, _, _) = mv
    m2 = 2 * (n - k)
    nl = m2 if modal else 0
    i = 0
    for c in range(nc):
        base = fext[c]
        for r in range(m2):
            base += fL[c, r] * p0[r]
        for j in range(n):
            base += fJ[c, j] * Fc[j]
        if stk_of[c] >= 0:
            nsig = 2
        else:
            nsig = 1
        for t in range(nsig):
            if stk_of[c] >= 0:
                sg = -1.0 if t == 0 else 1.0
                const = static[c]
                lab_s[i] = sg
            else:
                sg = sigma[c]
                const = -sigma[c] * belts[c]
                lab_s[i] = 0.0
            lab_c[i] = c
            p[i] = sg * base + const
            l[i] = sg * fp1[c]
            sc = abs(p[i])
            for h in range(nh):
                P[i, h] = sg * (fH[c, h] * Fhs[h])
                sc += abs(P[i, h])
            for r in range(nl):
                acoef[i, r] = sg * (fLV[c, r] * av[r])
                sc += abs(acoef[i, r])
            for r in range(m2):
                L[i, r] = sg * fL[c, r]
                LA[i, r] = sg * fLA[c, r]
                sc += abs(L[i, r]) * abs(c0[r])
            LA2n[i] = fLA2n[c]
            scale[i] = sc
            i += 1
    return i


@njit(cache=True)
def _stuck_list(stuck, stk, stk_of):
    """The stuck contacts in increasing order (stk) and each contact's place there
    (stk_of, -1 if slipping); returns their number k."""
    k = 0
    for c in range(stuck.size):
        if stuck[c]:
            stk[k] = c
            stk_of[c] = k
            k += 1
        else:
            stk_of[c] = -1
    return k


@njit(cache=True)
def _record(t, q, v, stuck, sigma, ns, nsig, only_release, ev_t, ev_kind, ev_c, ev_q,
            ev_v, at):
    """The events of the change (stuck, sigma) -> (ns, nsig), one per contact that changed,
    written from record ``at`` on; returns how many."""
    cnt = 0
    for c in range(stuck.size):
        if stuck[c] and not ns[c]:
            kind = KIND_RELEASE
        elif ns[c] and not stuck[c]:
            kind = KIND_STICK
        elif not ns[c] and sigma[c] != nsig[c]:
            kind = KIND_REVERSAL
        else:
            continue
        if only_release and kind != KIND_RELEASE:
            continue
        ev_t[at + cnt] = t
        ev_kind[at + cnt] = kind
        ev_c[at + cnt] = c
        ev_q[at + cnt, :] = q
        ev_v[at + cnt, :] = v
        cnt += 1
    return cnt


@njit(cache=True)
def _resolve(t, q, v, stuck, sigma, stick, release, rdir, sysa, tab, work, ns, nsig, need):
    """The consistent mode (ns, nsig) at (t, q, v) after the contacts ``stick`` reached belt
    speed and ``release`` (slip direction rdir) their static limits: the rules of
    ``core/simulate_system.py``'s module text.  Returns NEED_MODE (``need`` the stuck set
    without a slot; nothing changed) or DONE."""
    D, belts, static, kinetic, amp, freq, phase, hdof = sysa
    ftab, ctab, slot_stuck, slot_k, slot_modal, slot_mu, slot_window, slot_used, nslots, \
        clock = tab
    (stk, stk_of, c0, av, p0, Fc, Fhs, s0, z, out, scratch, seen_st, seen_sg) = work
    n, nc, nh = q.size, stuck.size, freq.size
    for c in range(nc):
        ns[c] = 1 if (stuck[c] or stick[c]) and not release[c] else 0
        nsig[c] = 0.0 if stick[c] else (rdir[c] if release[c] else sigma[c])
    vmax = 0.0
    for i in range(n):
        vmax = max(vmax, abs(v[i]))
    nseen = 0
    for _ in range(MAX_RESOLVE):
        slot = find_slot(ns, slot_stuck, nslots)
        if slot < 0:
            need[:] = ns
            return NEED_MODE
        slot_used[slot] = clock
        k = _stuck_list(ns, stk, stk_of)
        modal = slot_modal[slot] != 0
        mv = mode_views(ftab, ctab, slot, n, nc, nh, k)
        segment_core(mv, n, nc, nh, k, stk, modal, t, q, v, nsig, D, kinetic, amp, freq,
                     phase, hdof, c0, av, p0, Fc, Fhs, s0)
        accel_forces_at0(mv, n, k, modal, freq, scratch, hdof, nh, c0, av, p0, Fc, Fhs, z,
                         out)
        again = False
        for e in range(nseen):
            same = True
            for c in range(nc):
                if seen_st[e, c] != ns[c] or seen_sg[e, c] != nsig[c]:
                    same = False
                    break
            if same:
                again = True
                break
        if again:
            break
        seen_st[nseen, :] = ns
        seen_sg[nseen, :] = nsig
        nseen += 1
        # the worst excess of a needed force above its static limit is released first
        worst = -1
        wx = 0.0
        for j in range(k):
            c = stk[j]
            x = (abs(out[n + j]) - static[c]) - REL_TOL * (1.0 + static[c])
            if worst < 0 or x > wx:
                worst, wx = j, x
        if worst >= 0 and wx > 0.0:
            c = stk[worst]
            ns[c] = 0
            f = out[n + worst]
            nsig[c] = -1.0 if f > 0.0 else (1.0 if f < 0.0 else 0.0)
            continue
        # slipping contacts at belt speed whose relative acceleration points back: stuck
        back = False
        for c in range(nc):
            if ns[c]:
                continue
            w = -belts[c]
            da = 0.0
            for i in range(n):
                w += D[c, i] * v[i]
                da += D[c, i] * out[i]
            if abs(w) <= REL_TOL * (1.0 + abs(belts[c]) + vmax) and nsig[c] * da < 0.0:
                ns[c] = 1
                back = True
        if not back:
            break
        for c in range(nc):
            if ns[c]:
                nsig[c] = 0.0
    return DONE


@njit(cache=True)
def run_loop(fst, ist, qs, vs, sig, stuck, fresh, t_end, max_events, max_steps, sysa, tab,
             need, evs, segs):
    """Runs the event loop from the state (fst, ist, qs, vs, sig, stuck, fresh) to t_end, a
    stop, or a return to the caller (NEED_MODE, GROW); the state is updated at every
    committed segment.  ist[I_PHASE] = 0: the start's mode is not resolved yet (a release
    at the start is its only event)."""
    D, belts, static, kinetic, amp, freq, phase, hdof = sysa
    ftab, ctab, slot_stuck, slot_k, slot_modal, slot_mu, slot_window, slot_used, nslots, \
        clock = tab
    ev_t, ev_kind, ev_c, ev_q, ev_v = evs
    sg_t, sg_stuck, sg_q, sg_v, sg_sig, sl_k, sl_u, sl_i, sl_g1 = segs
    n, nc, nh = qs.size, stuck.size, freq.size
    nfmax = 2 * nc
    m2max = 2 * n
    stk = np.empty(nc, np.int64)
    stk_of = np.empty(nc, np.int64)
    c0 = np.empty(m2max)
    av = np.empty(m2max, np.complex128)
    p0 = np.empty(m2max)
    Fc = np.empty(n)
    Fhs = np.empty(nh, np.complex128)
    s0 = np.empty(nc)
    z = np.empty(m2max)
    out = np.empty(n + nc)
    scratch = np.empty(n)
    seen_st = np.empty((MAX_RESOLVE, nc), np.int8)
    seen_sg = np.empty((MAX_RESOLVE, nc))
    work = (np.empty(nc, np.int64), np.empty(nc, np.int64), np.empty(m2max),
            np.empty(m2max, np.complex128), np.empty(m2max), np.empty(n),
            np.empty(nh, np.complex128), np.empty(nc), np.empty(m2max), np.empty(n + nc),
            scratch, seen_st, seen_sg)
    acoef_b = np.empty(nfmax * m2max, np.complex128)
    P_b = np.empty(nfmax * nh, np.complex128)
    L_b = np.empty(nfmax * m2max)
    LA_b = np.empty(nfmax * m2max)
    p = np.empty(nfmax)
    l = np.empty(nfmax)
    LA2n = np.empty(nfmax)
    scale = np.empty(nfmax)
    lab_c = np.empty(nfmax, np.int64)
    lab_s = np.empty(nfmax)
    g = np.empty(nfmax)
    g1 = np.empty(nfmax)
    stick = np.zeros(nc, np.int8)
    release = np.zeros(nc, np.int8)
    rdir = np.zeros(nc)
    ns = np.empty(nc, np.int8)
    nsig = np.empty(nc)
    q = np.empty(n)
    v = np.empty(n)
    cap_ev, cap_sg = ev_t.size, sg_t.size
    if ist[I_PHASE] == 0:
        if ist[I_NEV] + nc > cap_ev or ist[I_NSEG] + 1 > cap_sg:
            return GROW
        st = _resolve(fst[F_T], qs, vs, stuck, sig, stick, release, rdir, sysa, tab, work,
                      ns, nsig, need)
        if st == NEED_MODE:
            return NEED_MODE
        ist[I_NEV] += _record(fst[F_T], qs, vs, stuck, sig, ns, nsig, True, ev_t, ev_kind,
                              ev_c, ev_q, ev_v, ist[I_NEV])
        _append_segment(segs, ist[I_NSEG], fst[F_T], ns, qs, vs, nsig, -1, 0.0, -1, 0.0)
        ist[I_NSEG] += 1
        for c in range(nc):
            fresh[c] = 1 if stuck[c] and not ns[c] else 0
            stuck[c] = ns[c]
            sig[c] = nsig[c]
        ist[I_PHASE] = 1
    while fst[F_T] < t_end:
        t = fst[F_T]
        if ist[I_NEV] + nc > cap_ev or ist[I_NSEG] + 1 > cap_sg:
            return GROW
        slot = find_slot(stuck, tab[2], nslots)
        if slot < 0:
            need[:] = stuck
            return NEED_MODE
        ist[I_CLOCK] += 1
        slot_used[slot] = ist[I_CLOCK]
        k = _stuck_list(stuck, stk, stk_of)
        modal = slot_modal[slot] != 0
        m2 = 2 * (n - k)
        nl = m2 if modal else 0
        mv = mode_views(ftab, ctab, slot, n, nc, nh, k)
        segment_core(mv, n, nc, nh, k, stk, modal, t, qs, vs, sig, D, kinetic, amp, freq,
                     phase, hdof, c0, av, p0, Fc, Fhs, s0)
        nf = nc + k
        acoef = acoef_b[:nf * nl].reshape((nf, nl))
        P = P_b[:nf * nh].reshape((nf, nh))
        L = L_b[:nf * m2].reshape((nf, m2))
        LA = LA_b[:nf * m2].reshape((nf, m2))
        functions(mv, n, nc, nh, k, stk_of, sig, static, belts, modal, c0, av, p0, Fc, Fhs,
                  acoef, p, l, P, L, LA, LA2n, scale, lab_c, lab_s)
        lam = mv[20][:nl]
        A = mv[8]
        c0m = c0[:m2]
        status, u, i, _ = first_event(t, fst[F_USTART], t_end - t, lam, acoef, p[:nf],
                                      l[:nf], P, freq, modal, A, L, LA, LA2n[:nf],
                                      slot_mu[slot], slot_window[slot], c0m, max_steps)
        if status == NO_EVENT:
            fst[F_T] = t_end
            break
        if status != FOUND:
            ist[I_STOP] = STOP_STEPS
            fst[F_T] = t + u
            return DONE
        t_ev = t + u
        state_at(mv, n, k, modal, u, freq, nh, c0, av, p0, s0, Fhs, z, q, v)
        gg = g[:nf]
        gg1 = g1[:nf]
        evaluate(u, lam, acoef, p[:nf], l[:nf], P, freq, modal, A, L, LA, c0m, z[:m2], gg,
                 gg1)
        # functions at zero and not moving away switch together with i; a slip just
        # released that leaves its belt tangentially is not a stick (_tangential_starts)
        for c in range(nc):
            stick[c] = 0
            release[c] = 0
        for j in range(nf):
            az = j == i or (g[j] <= ZERO_TOL * scale[j] and g1[j] <= 0.0)
            if az and lab_s[j] == 0.0 and fresh[lab_c[j]] and g1[j] >= -ZERO_TOL * scale[j]:
                az = False
            if not az:
                continue
            if lab_s[j] == 0.0:
                stick[lab_c[j]] = 1
            else:
                release[lab_c[j]] = 1
                rdir[lab_c[j]] = lab_s[j]
        tab_now = (ftab, ctab, slot_stuck, slot_k, slot_modal, slot_mu, slot_window,
                   slot_used, nslots, ist[I_CLOCK])
        st = _resolve(t_ev, q, v, stuck, sig, stick, release, rdir, sysa, tab_now, work,
                      ns, nsig, need)
        if st == NEED_MODE:
            return NEED_MODE
        same = True
        for c in range(nc):
            if ns[c] != stuck[c] or nsig[c] != sig[c]:
                same = False
        if same:
            # a touch without a switch (grazing): searched again from just past the touch
            ist[I_GRAZES] += 1
            if ist[I_GRAZES] > 60:
                ist[I_STOP] = STOP_STEPS
                fst[F_T] = t_ev
                return DONE
            fst[F_USTART] = u + 2.0 ** ist[I_GRAZES] * 4e-16 * (1.0 + abs(t_ev))
            continue
        ist[I_GRAZES] = 0
        n_before = ist[I_NEV]
        ist[I_NEV] += _record(t_ev, q, v, stuck, sig, ns, nsig, False, ev_t, ev_kind, ev_c,
                              ev_q, ev_v, n_before)
        _append_segment(segs, ist[I_NSEG], t_ev, ns, q, v, nsig, ist[I_NSEG] - 1, u, i,
                        g1[i])
        ist[I_NSEG] += 1
        for c in range(nc):
            fresh[c] = 1 if stuck[c] and not ns[c] else 0
            stuck[c] = ns[c]
            sig[c] = nsig[c]
        qs[:] = q
        vs[:] = v
        fst[F_T] = t_ev
        fst[F_USTART] = 0.0
        if ist[I_NEV] >= max_events and ist[I_NEV] > n_before:
            ist[I_STOP] = STOP_EVENTS
            return DONE
    return DONE


@njit(cache=True)
def _append_segment(segs, at, t, ns, q, v, nsig, k_old, u, i, g1):
    """Segment record ``at``: its start and the saltation data (k_old: the segment the
    event ended, -1 for the first; u: its time there; i: the triggering function; g1: its
    rate)."""
    sg_t, sg_stuck, sg_q, sg_v, sg_sig, sl_k, sl_u, sl_i, sl_g1 = segs
    sg_t[at] = t
    sg_stuck[at, :] = ns
    sg_q[at, :] = q
    sg_v[at, :] = v
    sg_sig[at, :] = nsig
    sl_k[at] = k_old
    sl_u[at] = u
    sl_i[at] = i
    sl_g1[at] = g1
