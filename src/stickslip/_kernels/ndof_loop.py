"""The n-DOF engine's event loop, compiled: whole event sequences without Python.

The loop is the one of ``core/simulate_system.py`` (its module text states the rules of
the mode resolution); this is its compiled form.  Everything is arrays:

* the mode table: one row of ``ftab`` (float) and ``ctab`` (complex) per built stuck set
  (its ``slot``), the mode's constant arrays laid out by ``mode_offsets`` (the one layout,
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
``max_steps`` safe steps per search (``ndof.search``), 60 grazing restarts, a mode
resolution of at most ``MAX_RESOLVE`` candidate modes.

Batches.  ``run_batch`` runs ``run_row`` for each start (``prange``); the GPU runs the same
``run_row`` in one thread per start (``_kernels/cuda.py``): one source.  ``run_row`` never
returns to Python, so a row that meets a stuck set without a slot stops (``ROW_NEEDS_MODE``)
and a batch's caller builds every mode first.  It allocates nothing: its scratch is cut by
``carve`` from flat and matrix buffers (``row_sizes``, ``row_widths``), as CUDA can neither
allocate nor reshape (so a mode's matrix A is read flat, and a complex exponential is
cmath.exp: numba compiles np.exp of a complex to the same code on the CPU).
"""

import cmath

import numpy as np
from numba import njit, prange

from .codegen import compile_scalar
from .ndof import (FOUND, NO_EVENT, curvature_constants, evaluate, expm_times, exponentials,
                   search, search_work)

DONE = 0          # the run ended (its stop code is in ist[I_STOP])
NEED_MODE = 1     # the stuck set ``need`` has no slot in the table
GROW = 2          # the event or segment records are full

STOP_NONE = 0     # ran to t_end
STOP_STEPS = 1    # "step limit"
STOP_EVENTS = 2   # "max_events reached"
ROW_NEEDS_MODE = -1   # a batch row that met a mode without a slot: not done
ROW_SHORT = -2        # a batch row given less scratch than ``row_sizes``: not run

KIND_STICK = 0    # "slip-stick"
KIND_RELEASE = 1  # "stick-slip"
KIND_REVERSAL = 2  # "reversal"

# the integer state ist
I_PHASE, I_GRAZES, I_NEV, I_NSEG, I_STOP, I_CLOCK = range(6)
# the float state fst
F_T, F_USTART = range(2)

MAX_RESOLVE = 256        # candidate modes one event's resolution may try
REL_TOL = 1e-11          # as core/simulate_system.py: forces/speeds within it are at a limit
ZERO_TOL = 64 * 2.0 ** -52


# a mode's float arrays, in the order of its table row (``mode_offsets``)
(O_Z, O_Y, O_LZ, O_YB, O_FL, O_CYB, O_KY, O_DS, O_A, O_AINV, O_B, O_P1, O_LT, O_JT, O_FL_L,
 O_FL_A, O_FL_A2N, O_FJ, O_FP1, O_FEXT) = range(20)
# and its complex ones
C_LAM, C_V, C_VINV, C_RC, C_FLV, C_FH = range(6)


@njit(cache=True, _nrt=False, inline="always")
def mode_offsets(n, nc, nh, k, fo, co):
    """Where each of the arrays of a mode with k stuck contacts (m = n - k free coordinates)
    starts in its float (fo, 21 entries, fo[20] the length) and complex (co, 7) table rows;
    each array is stored row-major:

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
    fo[0] = 0
    fo[1] = fo[0] + n * m
    fo[2] = fo[1] + n * k
    fo[3] = fo[2] + m * n
    fo[4] = fo[3] + n
    fo[5] = fo[4] + n
    fo[6] = fo[5] + n
    fo[7] = fo[6] + n * k
    fo[8] = fo[7] + k * n
    fo[9] = fo[8] + m2 * m2
    fo[10] = fo[9] + m2 * m2
    fo[11] = fo[10] + m2 * n
    fo[12] = fo[11] + m2
    fo[13] = fo[12] + (n + k) * m2
    fo[14] = fo[13] + (n + k) * n
    fo[15] = fo[14] + nc * m2
    fo[16] = fo[15] + nc * m2
    fo[17] = fo[16] + nc
    fo[18] = fo[17] + nc * n
    fo[19] = fo[18] + nc
    fo[20] = fo[19] + nc
    co[0] = 0
    co[1] = co[0] + m2
    co[2] = co[1] + m2 * m2
    co[3] = co[2] + m2 * m2
    co[4] = co[3] + nh * m2
    co[5] = co[4] + nc * m2
    co[6] = co[5] + nc * nh


@njit(cache=True)
def mode_sizes(n, nc, nh):
    """The float and complex row lengths the largest mode needs (over k = 0 .. nc)."""
    fo = np.empty(21, np.int64)
    co = np.empty(7, np.int64)
    fmax = 0
    cmax = 0
    for k in range(nc + 1):
        mode_offsets(n, nc, nh, k, fo, co)
        fmax = max(fmax, fo[20])
        cmax = max(cmax, co[6])
    return fmax, cmax


@njit(cache=True, _nrt=False, inline="always")
def _copy(dst, src):
    """dst[:] = src, element by element (a slice assignment may allocate a temporary)."""
    for i in range(src.size):
        dst[i] = src[i]


@njit(cache=True, _nrt=False, inline="always")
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


@njit(cache=True, _nrt=False, inline="always")
def segment_core(fr, cr, fo, co, n, nc, nh, k, modal, t0, q0, v0, sigma, D, kinetic, amp,
                 freq, phase, c0, av, p0, Fc, Fhs, s0):
    """The segment starting at (t0, q0, v0) with slip directions sigma in the mode (fr, cr)
    (its table rows, laid out by fo, co): s0 = D_S q0, the constant force Fc, the
    harmonics' complex amplitudes Fhs at t0, the particular solution's p0, c0 = z0 - z_p(0)
    and (modal path) av = V^-1 c0.  (The closed form of ``core/_modes.py``'s ``Segment``.)"""
    m = n - k
    m2 = 2 * m
    for j in range(k):
        s = 0.0
        for i in range(n):
            s += fr[fo[O_DS] + j * n + i] * q0[i]
        s0[j] = s
    for i in range(n):
        f = -fr[fo[O_CYB] + i]
        for c in range(nc):
            f -= D[c, i] * (kinetic[c] * sigma[c])
        for j in range(k):
            f -= fr[fo[O_KY] + i * k + j] * s0[j]
        Fc[i] = f
    for h in range(nh):
        Fhs[h] = amp[h] * cmath.exp(1j * (phase[h] + freq[h] * t0))
    for r in range(m2):
        s = fr[fo[O_P1] + r]
        for j in range(n):
            s -= fr[fo[O_B] + r * n + j] * Fc[j]
        c0[r] = s                           # p1 - B Fc, then p0 = Ainv (p1 - B Fc)
    for r in range(m2):
        s = 0.0
        for j in range(m2):
            s += fr[fo[O_AINV] + r * m2 + j] * c0[j]
        p0[r] = s
    for r in range(m):
        s = 0.0
        sv = 0.0
        for i in range(n):
            s += fr[fo[O_LZ] + r * n + i] * q0[i]
            sv += fr[fo[O_LZ] + r * n + i] * v0[i]
        c0[r] = s
        c0[m + r] = sv
    for r in range(m2):
        zp = p0[r]
        for h in range(nh):
            zp += (cr[co[C_RC] + h * m2 + r] * Fhs[h]).real
        c0[r] -= zp
    if modal:
        for r in range(m2):
            s = 0j
            for j in range(m2):
                s += cr[co[C_VINV] + r * m2 + j] * c0[j]
            av[r] = s


@njit(cache=True, _nrt=False, inline="always")
def _z_at(fr, cr, fo, co, n, k, modal, u, freq, nh, c0, av, p0, Fhs, z, e, eh, wk):
    """z(u) = e^{A u} c0 + p0 + p1 u + Re sum_h Rc_h Fhs_h e^{i w_h u} (2m); e, eh: scratch
    for the ``exponentials`` at u."""
    m2 = 2 * (n - k)
    if m2 == 0:
        return
    exponentials(u, cr[co[C_LAM]:co[C_LAM] + (m2 if modal else 0)], freq, e, eh)
    if not modal:
        expm_times(fr[fo[O_A]:fo[O_A] + m2 * m2], u, c0[:m2], z[:m2], wk)
    _z_of(fr, cr, fo, co, n, k, modal, u, nh, av, p0, Fhs, e, eh, z)


@njit(cache=True, _nrt=False, inline="always")
def _z_of(fr, cr, fo, co, n, k, modal, u, nh, av, p0, Fhs, e, eh, z):
    """``_z_at`` from the ``exponentials`` e, eh at u, z holding e^{A u} c0 on the safe
    path (as ``evaluate`` leaves them: the state at an event reuses its last evaluation)."""
    m2 = 2 * (n - k)
    if modal:
        for r in range(m2):
            s = 0.0
            for j in range(m2):
                s += (cr[co[C_V] + r * m2 + j] * (av[j] * e[j])).real
            z[r] = s
    for r in range(m2):
        s = p0[r] + fr[fo[O_P1] + r] * u
        for h in range(nh):
            s += (cr[co[C_RC] + h * m2 + r] * (Fhs[h] * eh[h])).real
        z[r] += s


@njit(cache=True, _nrt=False, inline="always")
def state_at(fr, cr, fo, co, n, k, modal, u, freq, nh, c0, av, p0, s0, Fhs, z, q, v, e, eh,
             wk):
    """q, v at u after the segment's start (``state_of`` of ``_z_at``)."""
    _z_at(fr, cr, fo, co, n, k, modal, u, freq, nh, c0, av, p0, Fhs, z, e, eh, wk)
    state_of(fr, fo, n, k, u, s0, z, q, v)


@njit(cache=True, _nrt=False, inline="always")
def state_of(fr, fo, n, k, u, s0, z, q, v):
    """q, v from z(u): q = Z r + Y (s0 + b_S u), v = Z r' + Y b_S."""
    m = n - k
    for i in range(n):
        sq = fr[fo[O_YB] + i] * u
        for j in range(k):
            sq += fr[fo[O_Y] + i * k + j] * s0[j]
        sv = fr[fo[O_YB] + i]
        for r in range(m):
            sq += fr[fo[O_Z] + i * m + r] * z[r]
            sv += fr[fo[O_Z] + i * m + r] * z[m + r]
        q[i] = sq
        v[i] = sv


@njit(cache=True, _nrt=False, inline="always")
def accel_forces_at0(fr, cr, fo, co, n, k, modal, freq, F0, hdof, nh, c0, av, p0, Fc, Fhs,
                     z, out, e, eh, wk):
    """The outputs q'' (n) and phi_S (k) at the segment's start: Lt z(0) + Jt F(0), with
    F(0) = Fc + Re Fhs_h at each harmonic's coordinate (F0: scratch, n)."""
    m2 = 2 * (n - k)
    _z_at(fr, cr, fo, co, n, k, modal, 0.0, freq, nh, c0, av, p0, Fhs, z, e, eh, wk)
    for j in range(n):
        F0[j] = Fc[j]
    for h in range(nh):
        F0[hdof[h]] += Fhs[h].real
    for r in range(n + k):
        s = 0.0
        for j in range(m2):
            s += fr[fo[O_LT] + r * m2 + j] * z[j]
        for j in range(n):
            s += fr[fo[O_JT] + r * n + j] * F0[j]
        out[r] = s


@njit(cache=True, _nrt=False, inline="always")
def functions(fr, cr, fo, co, n, nc, nh, k, stk_of, sigma, static, belts, modal, c0, av,
              p0, Fc, Fhs, acoef, p, l, P, L, LA, LA2n, scale, lab_c, lab_s, freq, curv):
    """The segment's switching functions g >= 0, in the order of ``switching_rows`` of
    ``core/simulate_system.py``: per contact, stuck (place j in the stuck list): g = mu_s
    -+ phi_j (two functions, sign -1 then +1); slipping: g = sigma_c (d_c . q' - b_c).
    Fills the arrays of ``search`` (rows of the functions; curv = (lam2, absA, bP), the
    constants of its curvature bounds) and each one's scale.  (At most 30 arguments here
    and at every inlined call: CPython passes more as *args, which numba cannot inline.)"""
    lam2, absA, bP = curv
    m2 = 2 * (n - k)
    nl = m2 if modal else 0
    for r in range(nl):
        lam2[r] = abs(cr[co[C_LAM] + r]) ** 2
    i = 0
    for c in range(nc):
        base = fr[fo[O_FEXT] + c]
        for r in range(m2):
            base += fr[fo[O_FL_L] + c * m2 + r] * p0[r]
        for j in range(n):
            base += fr[fo[O_FJ] + c * n + j] * Fc[j]
        nsig = 2 if stk_of[c] >= 0 else 1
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
            l[i] = sg * fr[fo[O_FP1] + c]
            for h in range(nh):
                P[i, h] = sg * (cr[co[C_FH] + c * nh + h] * Fhs[h])
            for r in range(nl):
                acoef[i, r] = sg * (cr[co[C_FLV] + c * m2 + r] * av[r])
            sc = curvature_constants(i, acoef, P, freq, nl, absA, bP, abs(p[i]))
            for r in range(m2):
                L[i, r] = sg * fr[fo[O_FL_L] + c * m2 + r]
                LA[i, r] = sg * fr[fo[O_FL_A] + c * m2 + r]
                sc += abs(L[i, r]) * abs(c0[r])
            LA2n[i] = fr[fo[O_FL_A2N] + c]
            scale[i] = sc
            i += 1
    return i


@njit(cache=True, _nrt=False, inline="always")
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


@njit(cache=True, _nrt=False, inline="always")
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
        _copy(ev_q[at + cnt], q)
        _copy(ev_v[at + cnt], v)
        cnt += 1
    return cnt


@njit(cache=True, _nrt=False, inline="always")
def _resolve(t, q, v, stuck, sigma, stick, release, rdir, sysa, tab, work, ns, nsig, need,
             wk):
    """The consistent mode (ns, nsig) at (t, q, v) after the contacts ``stick`` reached belt
    speed and ``release`` (slip direction rdir) their static limits: the rules of
    ``core/simulate_system.py``'s module text.  Returns (NEED_MODE, False) (``need`` the
    stuck set without a slot; nothing changed) or (DONE, ready): ready, the closed form of
    the segment that starts here in the mode (ns, nsig) is in ``work`` (``segment_core``'s
    arrays c0, av, p0, Fc, Fhs, s0), as the next segment's set-up would compute it."""
    D, belts, static, kinetic, amp, freq, phase, hdof = sysa
    ftab, ctab, slot_stuck, slot_k, slot_modal, slot_mu, slot_window, slot_used, nslots, \
        clock = tab
    (stk, stk_of, c0, av, p0, Fc, Fhs, s0, z, out, scratch, seen_st, seen_sg, fo, co, e,
     eh) = work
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
            _copy(need, ns)
            return NEED_MODE, False
        slot_used[slot] = clock
        k = _stuck_list(ns, stk, stk_of)
        modal = slot_modal[slot] != 0
        mode_offsets(n, nc, nh, k, fo, co)
        fr, cr = ftab[slot], ctab[slot]
        segment_core(fr, cr, fo, co, n, nc, nh, k, modal, t, q, v, nsig, D, kinetic, amp,
                     freq, phase, c0, av, p0, Fc, Fhs, s0)
        accel_forces_at0(fr, cr, fo, co, n, k, modal, freq, scratch, hdof, nh, c0, av, p0,
                         Fc, Fhs, z, out, e, eh, wk)
        again = False
        for r in range(nseen):
            same = True
            for c in range(nc):
                if seen_st[r, c] != ns[c] or seen_sg[r, c] != nsig[c]:
                    same = False
                    break
            if same:
                again = True
                break
        if again:
            return DONE, True
        _copy(seen_st[nseen], ns)
        _copy(seen_sg[nseen], nsig)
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
            return DONE, True
        for c in range(nc):
            if ns[c]:
                nsig[c] = 0.0
    return DONE, False


@njit(cache=True)
def run_loop(fst, ist, qs, vs, sig, stuck, fresh, t_end, max_events, max_steps, sysa, tab,
             need, evs, segs):
    """Runs the event loop from the state (fst, ist, qs, vs, sig, stuck, fresh) to t_end, a
    stop, or a return to the caller (NEED_MODE, GROW); the state is updated at every
    committed segment.  ist[I_PHASE] = 0: the start's mode is not resolved yet (a release
    at the start is its only event).  (Allocates the scratch arrays; ``_loop`` runs.)"""
    n, nc, nh = qs.size, stuck.size, sysa[5].size
    return _loop(fst, ist, qs, vs, sig, stuck, fresh, t_end, max_events, max_steps, sysa,
                 tab, need, evs, segs, _segment_work(n, nc, nh), _segment_work(n, nc, nh),
                 _function_work(n, nc, nh), search_work(2 * nc, 2 * n, 2 * n, nh))


@njit(cache=True)
def _segment_work(n, nc, nh):
    """Scratch of one segment's closed form and of the mode resolution."""
    m2max = 2 * n
    return (np.empty(nc, np.int64), np.empty(nc, np.int64), np.empty(m2max),
            np.empty(m2max, np.complex128), np.empty(m2max), np.empty(n),
            np.empty(nh, np.complex128), np.empty(nc), np.empty(m2max), np.empty(n + nc),
            np.empty(n), np.empty((MAX_RESOLVE, nc), np.int8), np.empty((MAX_RESOLVE, nc)),
            np.empty(21, np.int64), np.empty(7, np.int64), np.empty(m2max, np.complex128),
            np.empty(nh, np.complex128))


@njit(cache=True)
def _function_work(n, nc, nh):
    """Scratch of the switching functions and of one event's bookkeeping."""
    nfmax, m2max = 2 * nc, 2 * n
    return (np.empty((nfmax, m2max), np.complex128),
            np.empty((nfmax, max(nh, 1)), np.complex128),
            np.empty((nfmax, m2max)), np.empty((nfmax, m2max)), np.empty(nfmax),
            np.empty(nfmax), np.empty(nfmax), np.empty(nfmax), np.empty(nfmax, np.int64),
            np.empty(nfmax), np.empty(nfmax), np.empty(nfmax), np.zeros(nc, np.int8),
            np.zeros(nc, np.int8), np.zeros(nc), np.empty(nc, np.int8), np.empty(nc),
            np.empty(n), np.empty(n), np.empty(m2max), np.empty((nfmax, m2max)),
            np.empty(nfmax))


@njit(cache=True, _nrt=False)
def _loop(fst, ist, qs, vs, sig, stuck, fresh, t_end, max_events, max_steps, sysa, tab,
          need, evs, segs, cur, work, fwork, swork):
    """``run_loop``'s body: allocates nothing (compiled without reference counting)."""
    D, belts, static, kinetic, amp, freq, phase, hdof = sysa
    ftab, ctab, slot_stuck, slot_k, slot_modal, slot_mu, slot_window, slot_used, nslots, \
        clock = tab
    ev_t, ev_kind, ev_c, ev_q, ev_v = evs
    sg_t = segs[0]
    n, nc, nh = qs.size, stuck.size, freq.size
    (stk, stk_of, c0, av, p0, Fc, Fhs, s0, z, out, scratch, seen_st, seen_sg, fo, co, e,
     eh) = cur
    (acoef_b, P_b, L_b, LA_b, p, l, LA2n, scale, lab_c, lab_s, g, g1, stick, release, rdir,
     ns, nsig, q, v, lam2, absA_b, bP) = fwork
    wk = swork[9]
    cap_ev, cap_sg = ev_t.size, sg_t.size
    ready = False       # the current segment's set-up is in cur (carried from _resolve)
    if ist[I_PHASE] == 0:
        if ist[I_NEV] + nc > cap_ev or ist[I_NSEG] + 1 > cap_sg:
            return GROW
        st, ready = _resolve(fst[F_T], qs, vs, stuck, sig, stick, release, rdir, sysa, tab,
                             work, ns, nsig, need, wk)
        if st == NEED_MODE:
            return NEED_MODE
        if ready:
            _carry(work, cur)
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
            _copy(need, stuck)
            return NEED_MODE
        ist[I_CLOCK] += 1
        slot_used[slot] = ist[I_CLOCK]
        k = _stuck_list(stuck, stk, stk_of)
        modal = slot_modal[slot] != 0
        m2 = 2 * (n - k)
        nl = m2 if modal else 0
        mode_offsets(n, nc, nh, k, fo, co)
        fr, cr = ftab[slot], ctab[slot]
        if not ready:
            segment_core(fr, cr, fo, co, n, nc, nh, k, modal, t, qs, vs, sig, D, kinetic,
                         amp, freq, phase, c0, av, p0, Fc, Fhs, s0)
        ready = False
        nf = nc + k
        acoef = acoef_b[:nf, :nl]        # the mode's blocks of the scratch (no reshape:
        absA = absA_b[:nf, :nl]          # CUDA has none)
        P = P_b[:nf, :nh]
        L = L_b[:nf, :m2]
        LA = LA_b[:nf, :m2]
        curv = (lam2, absA, bP[:nf])
        functions(fr, cr, fo, co, n, nc, nh, k, stk_of, sig, static, belts, modal, c0, av,
                  p0, Fc, Fhs, acoef, p, l, P, L, LA, LA2n, scale, lab_c, lab_s, freq, curv)
        lam = cr[co[C_LAM]:co[C_LAM] + nl]
        A = fr[fo[O_A]:fo[O_A] + m2 * m2]          # flat: ndof.expm_times
        c0m = c0[:m2]
        status, u, i, _ = search(t, fst[F_USTART], t_end - t, lam, acoef, p[:nf], l[:nf], P,
                                 freq, modal, A, L, LA, LA2n[:nf], slot_mu[slot],
                                 slot_window[slot], c0m, curv, max_steps, swork)
        if status == NO_EVENT:          # to t_end: the state stays the last segment's start
            break
        if status != FOUND:     # the segment's start stays in (fst[F_T], qs, vs): the
            ist[I_STOP] = STOP_STEPS    # reached time is fst[F_T] + fst[F_USTART]
            fst[F_USTART] = u
            return DONE
        t_ev = t + u
        gg = g[:nf]
        gg1 = g1[:nf]
        evaluate(u, lam, acoef, p[:nf], l[:nf], P, freq, modal, A, L, LA, c0m, z[:m2], gg,
                 gg1, swork[7], swork[8], wk, 0, nf)
        # the state at the event from that evaluation's exponentials (and e^{A u} c0)
        _z_of(fr, cr, fo, co, n, k, modal, u, nh, av, p0, Fhs, swork[7], swork[8], z)
        state_of(fr, fo, n, k, u, s0, z, q, v)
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
        st, ready = _resolve(t_ev, q, v, stuck, sig, stick, release, rdir, sysa, tab_now,
                             work, ns, nsig, need, wk)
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
                fst[F_USTART] = u
                return DONE
            fst[F_USTART] = u + 2.0 ** ist[I_GRAZES] * 4e-16 * (1.0 + abs(t_ev))
            ready = False       # work holds a segment from t_ev; this one starts at t
            continue
        ist[I_GRAZES] = 0
        if ready:       # the next segment starts at (t_ev, q, v) in (ns, nsig): set up
            _carry(work, cur)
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
        _copy(qs, q)
        _copy(vs, v)
        fst[F_T] = t_ev
        fst[F_USTART] = 0.0
        if ist[I_NEV] >= max_events and ist[I_NEV] > n_before:
            ist[I_STOP] = STOP_EVENTS
            return DONE
    return DONE


@njit(cache=True, _nrt=False, inline="always")
def _carry(work, cur):
    """The segment set-up of ``_resolve`` (in work) becomes the current one (cur)."""
    _copy(cur[2], work[2])      # c0
    _copy(cur[3], work[3])      # av
    _copy(cur[4], work[4])      # p0
    _copy(cur[5], work[5])      # Fc
    _copy(cur[6], work[6])      # Fhs
    _copy(cur[7], work[7])      # s0


@njit(cache=True, _nrt=False, inline="always")
def _append_segment(segs, at, t, ns, q, v, nsig, k_old, u, i, g1):
    """Segment record ``at``: its start and the saltation data (k_old: the segment the
    event ended, -1 for the first; u: its time there; i: the triggering function; g1: its
    rate)."""
    sg_t, sg_stuck, sg_q, sg_v, sg_sig, sl_k, sl_u, sl_i, sl_g1 = segs
    sg_t[at] = t
    _copy(sg_stuck[at], ns)
    _copy(sg_q[at], q)
    _copy(sg_v[at], v)
    _copy(sg_sig[at], nsig)
    sl_k[at] = k_old
    sl_u[at] = u
    sl_i[at] = i
    sl_g1[at] = g1


@njit(cache=True, parallel=True)
def run_batch(t0s, q0s, v0s, sig0, stuck0, t_end, max_events, max_steps, sysa, tab, tf, qf,
              vf, nev, stop):
    """Many runs of one system at once (``prange`` over the rows of starts), each to t_end
    or a stop, with every mode it meets already in the table: the state reached (tf, qf,
    vf), the events passed (nev) and the stop code (stop; ROW_NEEDS_MODE: a mode without a
    slot was met, the row is not done).  Each row runs ``run_row`` on scratch of its own."""
    rows, n = q0s.shape
    nc = stuck0.shape[1]
    nh = sysa[5].size
    cap = batch_records(nc)
    sizes = row_sizes(n, nc, nh, cap)
    w = row_widths(n, nc, nh)
    for r in prange(rows):
        run_row(r, t0s, q0s, v0s, sig0, stuck0, t_end, max_events, max_steps, sysa, tab, tf,
                qf, vf, nev, stop, np.empty(sizes[0]), np.empty(sizes[1], np.complex128),
                np.empty(sizes[2], np.int64), np.empty(sizes[3], np.int8),
                np.empty((sizes[4], w[0])), np.empty((sizes[5], w[1])),
                np.empty((sizes[6], w[2]), np.int8), np.empty((sizes[7], w[3])),
                np.empty((sizes[8], w[4]), np.complex128),
                np.empty((sizes[9], w[5]), np.complex128), cap)


@njit(cache=True, _nrt=False, inline="always")
def batch_records(nc):
    """Event and segment records a batch row keeps (scratch: reset when full); at least one
    event's worth (nc events and a segment)."""
    return max(64, 2 * nc + 2)


@njit(cache=True, _nrt=False)
def run_row(r, t0s, q0s, v0s, sig0, stuck0, t_end, max_events, max_steps, sysa, tab, tf,
            qf, vf, nev, stop, fb, cb, ib, bb, fn, fc, bc, fm, cm, ch, cap):
    """Row r of a batch (``run_batch``'s outputs for that row): the event loop from the
    start r, with its records of ``cap`` entries reset each time they are full.  fb ... ch:
    the row's scratch (``carve``: at least ``row_sizes`` long, ``row_widths`` wide).
    Allocates nothing, and never returns to Python: the CPU batch (a row per prange
    iteration) and the GPU batch (a row per thread, ``_kernels/cuda.ndof_batch``) run it."""
    n, nc = q0s.shape[1], stuck0.shape[1]
    nh = sysa[5].size
    (fst, ist, qs, vs, sig, stuck, fresh, need, evs, segs, cur, work, fwork, swork,
     used) = carve(fb, cb, ib, bb, fn, fc, bc, fm, cm, ch, n, nc, nh, cap)
    if not _fits(used, fb, cb, ib, bb, fn, fc, bc, fm, cm, ch, n, nc, nh):
        stop[r] = ROW_SHORT         # a caller's error (scratch below row_sizes): not run
        return
    fst[F_T] = t0s[r]
    fst[F_USTART] = 0.0
    for i in range(ist.size):
        ist[i] = 0
    _copy(qs, q0s[r])
    _copy(vs, v0s[r])
    _copy(sig, sig0[r])
    _copy(stuck, stuck0[r])
    stick, release, rdir = fwork[12], fwork[13], fwork[14]
    for c in range(nc):
        fresh[c] = 0
        need[c] = 0
        stick[c] = 0          # read for every contact at each event: start all clear
        release[c] = 0
        rdir[c] = 0.0
    total = 0
    while True:
        status = _loop(fst, ist, qs, vs, sig, stuck, fresh, t_end, max_events - total,
                       max_steps, sysa, tab, need, evs, segs, cur, work, fwork, swork)
        if status != GROW:
            break
        total += ist[I_NEV]
        ist[I_NEV] = 0
        ist[I_NSEG] = 0
    nev[r] = total + ist[I_NEV]
    if status == NEED_MODE:
        stop[r] = ROW_NEEDS_MODE
        return
    stop[r] = ist[I_STOP]
    tf[r] = t_end if ist[I_STOP] == STOP_NONE else fst[F_T] + fst[F_USTART]
    _state_in_segment(fst[F_T], qs, vs, sig, stuck, tf[r], sysa, tab, cur, swork[9], qf[r],
                      vf[r])


@njit(cache=True, _nrt=False, inline="always")
def row_widths(n, nc, nh):
    """The widths of a batch row's six matrix buffers (``carve``): fn, fc, bc, fm, cm, ch."""
    return n, max(nc, 1), max(nc, 1), 2 * n, 2 * n, max(nh, 1)


@njit(cache=True)
def row_sizes(n, nc, nh, cap):
    """A batch row's scratch (``carve``): the lengths of fb, cb, ib, bb and the rows of fn,
    fc, bc, fm, cm, ch, counted by cutting buffers of one entry (one layout, stated once)."""
    w = row_widths(n, nc, nh)
    return _count(np.zeros(1), np.zeros(1, np.complex128), np.zeros(1, np.int64),
                  np.zeros(1, np.int8), np.zeros((1, w[0])), np.zeros((1, w[1])),
                  np.zeros((1, w[2]), np.int8), np.zeros((1, w[3])),
                  np.zeros((1, w[4]), np.complex128), np.zeros((1, w[5]), np.complex128),
                  n, nc, nh, cap)


@njit(cache=True, _nrt=False)
def _count(fb, cb, ib, bb, fn, fc, bc, fm, cm, ch, n, nc, nh, cap):
    """``carve``'s places used (only numbers leave this function: views made without
    reference counting must not reach code that counts references)."""
    return carve(fb, cb, ib, bb, fn, fc, bc, fm, cm, ch, n, nc, nh, cap)[-1]


@njit(cache=True, _nrt=False, inline="always")
def _fits(used, fb, cb, ib, bb, fn, fc, bc, fm, cm, ch, n, nc, nh):
    """Whether the places ``carve`` used lie within the buffers, of ``row_widths``."""
    w = row_widths(n, nc, nh)
    return (used[0] <= fb.size and used[1] <= cb.size and used[2] <= ib.size
            and used[3] <= bb.size and used[4] <= fn.shape[0] and used[5] <= fc.shape[0]
            and used[6] <= bc.shape[0] and used[7] <= fm.shape[0] and used[8] <= cm.shape[0]
            and used[9] <= ch.shape[0] and fn.shape[1] == w[0] and fc.shape[1] == w[1]
            and bc.shape[1] == w[2] and fm.shape[1] == w[3] and cm.shape[1] == w[4]
            and ch.shape[1] == w[5])


@njit(cache=True, _nrt=False, inline="always")
def _cut(buf, at, size):
    """buf[at:at + size] (rows of a matrix buffer) and the next free place (a short buffer
    gives a short view: ``carve`` is then only counting, ``_count``)."""
    return buf[at:at + size], at + size


@njit(cache=True, _nrt=False, inline="always")
def _carve_segment_work(fb, cb, ib, bb, fc, bc, f, c, i, b, rc, rb, n, nc, nh):
    """``_segment_work``'s arrays cut from the places f, c, i, b, rc, rb on (``carve``)."""
    m2 = 2 * n
    stk, i = _cut(ib, i, nc)
    stk_of, i = _cut(ib, i, nc)
    c0, f = _cut(fb, f, m2)
    av, c = _cut(cb, c, m2)
    p0, f = _cut(fb, f, m2)
    Fc, f = _cut(fb, f, n)
    Fhs, c = _cut(cb, c, nh)
    s0, f = _cut(fb, f, nc)
    z, f = _cut(fb, f, m2)
    out, f = _cut(fb, f, n + nc)
    scratch, f = _cut(fb, f, n)
    seen_st, rb = _cut(bc, rb, MAX_RESOLVE)
    seen_sg, rc = _cut(fc, rc, MAX_RESOLVE)
    fo, i = _cut(ib, i, 21)
    co, i = _cut(ib, i, 7)
    e, c = _cut(cb, c, m2)
    eh, c = _cut(cb, c, nh)
    return ((stk, stk_of, c0, av, p0, Fc, Fhs, s0, z, out, scratch, seen_st, seen_sg, fo,
             co, e, eh), f, c, i, b, rc, rb)


@njit(cache=True, _nrt=False)
def carve(fb, cb, ib, bb, fn, fc, bc, fm, cm, ch, n, nc, nh, cap):
    """One batch row's arrays cut from its scratch: flat fb (float), cb (complex), ib
    (int64), bb (int8), and matrices (rows of ``row_widths``' widths) fn (n), fc (nc), bc
    (int8, nc), fm (2n), cm (complex, 2n), ch (complex, nh): the loop state (fst, ist, qs,
    vs, sig, stuck, fresh, need), records of cap entries (evs, segs) and the work tuples
    (cur, work: ``_segment_work``; fwork: ``_function_work``; swork: ``ndof.search_work``),
    each as those allocate it; last, the places used in each buffer.  Matrices are whole
    rows of a matrix buffer, never reshaped (CUDA has no reshape)."""
    m2, nf = 2 * n, 2 * nc
    f = c = i = b = 0
    rn = rc = rb = rm = rcm = rch = 0
    fst, f = _cut(fb, f, 2)
    ist, i = _cut(ib, i, 7)
    qs, f = _cut(fb, f, n)
    vs, f = _cut(fb, f, n)
    sig, f = _cut(fb, f, nc)
    stuck, b = _cut(bb, b, nc)
    fresh, b = _cut(bb, b, nc)
    need, b = _cut(bb, b, nc)
    ev_t, f = _cut(fb, f, cap)
    ev_kind, b = _cut(bb, b, cap)
    ev_c, i = _cut(ib, i, cap)
    ev_q, rn = _cut(fn, rn, cap)
    ev_v, rn = _cut(fn, rn, cap)
    sg_t, f = _cut(fb, f, cap)
    sg_stuck, rb = _cut(bc, rb, cap)
    sg_q, rn = _cut(fn, rn, cap)
    sg_v, rn = _cut(fn, rn, cap)
    sg_sig, rc = _cut(fc, rc, cap)
    sl_k, i = _cut(ib, i, cap)
    sl_u, f = _cut(fb, f, cap)
    sl_i, i = _cut(ib, i, cap)
    sl_g1, f = _cut(fb, f, cap)
    cur, f, c, i, b, rc, rb = _carve_segment_work(fb, cb, ib, bb, fc, bc, f, c, i, b, rc,
                                                  rb, n, nc, nh)
    work, f, c, i, b, rc, rb = _carve_segment_work(fb, cb, ib, bb, fc, bc, f, c, i, b, rc,
                                                   rb, n, nc, nh)
    acoef_b, rcm = _cut(cm, rcm, nf)             # fwork: ``_function_work``
    P_b, rch = _cut(ch, rch, nf)
    L_b, rm = _cut(fm, rm, nf)
    LA_b, rm = _cut(fm, rm, nf)
    p, f = _cut(fb, f, nf)
    l, f = _cut(fb, f, nf)
    LA2n, f = _cut(fb, f, nf)
    scale, f = _cut(fb, f, nf)
    lab_c, i = _cut(ib, i, nf)
    lab_s, f = _cut(fb, f, nf)
    g, f = _cut(fb, f, nf)
    g1, f = _cut(fb, f, nf)
    stick, b = _cut(bb, b, nc)
    release, b = _cut(bb, b, nc)
    rdir, f = _cut(fb, f, nc)
    ns, b = _cut(bb, b, nc)
    nsig, f = _cut(fb, f, nc)
    q, f = _cut(fb, f, n)
    v, f = _cut(fb, f, n)
    lam2, f = _cut(fb, f, m2)
    absA_b, rm = _cut(fm, rm, nf)
    bP, f = _cut(fb, f, nf)
    zw, f = _cut(fb, f, m2)                     # swork: ``search_work(nf, m2, m2, nh)``
    gw, f = _cut(fb, f, nf)
    g1w, f = _cut(fb, f, nf)
    bw, f = _cut(fb, f, nf)
    hsw, f = _cut(fb, f, nf)
    glw, f = _cut(fb, f, nf)
    gl1w, f = _cut(fb, f, nf)
    e, c = _cut(cb, c, m2)
    eh, c = _cut(cb, c, nh)
    wk, f = _cut(fb, f, 3 * m2 * m2)
    return (fst, ist, qs, vs, sig, stuck, fresh, need,
            (ev_t, ev_kind, ev_c, ev_q, ev_v),
            (sg_t, sg_stuck, sg_q, sg_v, sg_sig, sl_k, sl_u, sl_i, sl_g1),
            cur, work,
            (acoef_b, P_b, L_b, LA_b, p, l, LA2n, scale, lab_c, lab_s, g, g1, stick,
             release, rdir, ns, nsig, q, v, lam2, absA_b, bP),
            (zw, gw, g1w, bw, hsw, glw, gl1w, e, eh, wk), (f, c, i, b, rn, rc, rb, rm, rcm, rch))


@njit(cache=True, _nrt=False)
def _state_in_segment(t, qs, vs, sig, stuck, t_at, sysa, tab, cur, wk, q, v):
    """q, v at t_at of the segment that starts at (t, qs, vs) in the mode (stuck, sig)."""
    D, belts, static, kinetic, amp, freq, phase, hdof = sysa
    ftab, ctab, slot_stuck = tab[0], tab[1], tab[2]
    (stk, stk_of, c0, av, p0, Fc, Fhs, s0, z, out, scratch, seen_st, seen_sg, fo, co, e,
     eh) = cur
    n, nc, nh = qs.size, stuck.size, freq.size
    slot = find_slot(stuck, slot_stuck, tab[8])
    k = _stuck_list(stuck, stk, stk_of)
    modal = tab[4][slot] != 0
    mode_offsets(n, nc, nh, k, fo, co)
    fr, cr = ftab[slot], ctab[slot]
    segment_core(fr, cr, fo, co, n, nc, nh, k, modal, t, qs, vs, sig, D, kinetic, amp, freq,
                 phase, c0, av, p0, Fc, Fhs, s0)
    state_at(fr, cr, fo, co, n, k, modal, t_at - t, freq, nh, c0, av, p0, s0, Fhs, z, q, v,
             e, eh, wk)


@njit(cache=True)
def final_state(t, qs, vs, sig, stuck, t_at, sysa, tab):
    """(q, v) at t_at of the segment that starts at (t, qs, vs): ``simulate``'s final state,
    by the arithmetic of the batch rows' (``run_row``), so the two agree bit for bit."""
    n, nc, nh = qs.size, stuck.size, sysa[5].size
    q, v = np.empty(n), np.empty(n)
    wk = search_work(2 * nc, 2 * n, 2 * n, nh)[9]      # the scratch run_loop gives it
    _state_in_segment(t, qs, vs, sig, stuck, t_at, sysa, tab, _segment_work(n, nc, nh), wk,
                      q, v)
    return q, v


compile_scalar(globals())       # every kernel above with scalar, rolled loops (``codegen``)
