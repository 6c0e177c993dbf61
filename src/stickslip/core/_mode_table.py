"""The modes of an n-DOF system as arrays, for the compiled event loop.

Each stuck set met is built once with ``core/_modes.py`` (``Mode``, through the run's
``ModeCache``) and its constant arrays are written into one row of the kernel's table
(``_kernels/ndof_loop.mode_offsets`` lays the row out: the same code reads it in the kernel).
The table holds at most ``capacity`` modes (all 2^k where that is small); when it is full,
the least recently used slot is overwritten (a mode met again is rebuilt with the same
arithmetic, so a run's results do not depend on the capacity).  One table serves every run
of a system (``table_of``): a map iterated period by period builds its modes once.
"""

from __future__ import annotations

import threading
import weakref

import numpy as np

from .._kernels.ndof_loop import mode_offsets, mode_sizes

MIN_CAPACITY = 256      # slots kept at most (more when one event may visit more modes)


def contact_rows(system, stuck: tuple) -> np.ndarray:
    """Per contact, its unsigned switching row over the mode's outputs (q, q', q'', phi_S):
    phi_j for a stuck contact (j its place in ``stuck``), d_c . q' for a slipping one."""
    n, k = system.n, len(stuck)
    rows = np.zeros((len(system.contacts), 3 * n + k))
    for c in range(len(system.contacts)):
        if c in stuck:
            rows[c, 3 * n + stuck.index(c)] = 1.0
        else:
            rows[c, n:2 * n] = system.D[c]
    return rows


def mode_views(frow, crow, n: int, nc: int, nh: int, k: int) -> list:
    """The arrays of ``mode_offsets``' list as views into a mode's table rows."""
    m2 = 2 * (n - k)
    fo, co = np.empty(21, np.int64), np.empty(7, np.int64)
    mode_offsets(n, nc, nh, k, fo, co)
    fshapes = [(n, n - k), (n, k), (n - k, n), (n,), (n,), (n,), (n, k), (k, n), (m2, m2),
               (m2, m2), (m2, n), (m2,), (n + k, m2), (n + k, n), (nc, m2), (nc, m2), (nc,),
               (nc, n), (nc,), (nc,)]
    cshapes = [(m2,), (m2, m2), (m2, m2), (nh, m2), (nc, m2), (nc, nh)]
    return ([frow[fo[i]:fo[i + 1]].reshape(sh) for i, sh in enumerate(fshapes)]
            + [crow[co[i]:co[i + 1]].reshape(sh) for i, sh in enumerate(cshapes)])


_TABLES = weakref.WeakKeyDictionary()      # system -> its ModeTable, while it lives
_LOCK = threading.Lock()


def table_of(system) -> "ModeTable":
    """The mode table of ``system``, shared by all its runs."""
    with _LOCK:
        table = _TABLES.get(system)
        if table is None:        # a proxy: a table holding its key would never be freed
            table = _TABLES[system] = ModeTable(weakref.proxy(system))
        return table


class ModeTable:
    """The kernel's mode table of a system (arrays grown on demand up to ``capacity``)."""

    def __init__(self, system):
        self.system = system
        n, nc, nh = system.n, len(system.contacts), len(system.forcing)
        self.fsize, self.csize = mode_sizes(n, nc, nh)
        self.capacity = int(min(2 ** min(nc, 30), max(MIN_CAPACITY, 4 * nc + 4)))
        size = min(self.capacity, 8)
        self.ftab = np.zeros((size, self.fsize))
        self.ctab = np.zeros((size, self.csize), complex)
        self.stuck = np.full((size, nc), -1, np.int8)       # -1: an empty slot
        self.k = np.zeros(size, np.int64)
        self.modal = np.zeros(size, np.int64)
        self.mu = np.zeros(size)
        self.window = np.zeros(size)
        self.used = np.zeros(size, np.int64)
        self.nslots = 0
        self.built = 0                  # modes written in (more than capacity: some dropped)

    def arrays(self, clock: int) -> tuple:
        return (self.ftab, self.ctab, self.stuck, self.k, self.modal, self.mu, self.window,
                self.used, self.nslots, clock)

    def add(self, need: np.ndarray, modes) -> None:
        """Builds the stuck set ``need`` (0/1 per contact) with ``modes`` (a ``ModeCache``)
        into a free or the least recently used slot."""
        with _LOCK:
            self._add(tuple(int(c) for c in np.flatnonzero(need)), need, modes)

    def _add(self, stuck, need, modes):
        if self.nslots < len(self.k):
            slot = self.nslots
            self.nslots += 1
        elif self.nslots < self.capacity:
            self._grow()
            slot = self.nslots
            self.nslots += 1
        else:
            slot = int(np.argmin(self.used))
        self._pack(slot, stuck, modes(stuck))
        self.built += 1
        self.stuck[slot] = need
        self.used[slot] = self.used.max() + 1        # not the next one dropped

    def _grow(self):
        size = min(2 * len(self.k), self.capacity)
        for name in ("ftab", "ctab", "stuck", "k", "modal", "mu", "window", "used"):
            old = getattr(self, name)
            new = np.full((size,) + old.shape[1:], -1 if name == "stuck" else 0, old.dtype)
            new[:len(old)] = old
            setattr(self, name, new)

    def _pack(self, slot: int, stuck: tuple, mode) -> None:
        """Writes the arrays (``mode_offsets``' list) of ``mode`` (the stuck set ``stuck``)
        into ``slot``."""
        s = self.system
        n, nc, nh, k = s.n, len(s.contacts), len(s.forcing), len(stuck)
        (Z, Y, LZ, Yb, Fl, CYb, KY, Ds, A, Ainv, B, p1, Lt, Jt, fL, fLA, fLA2n, fJ, fp1, fext,
         lam, V, Vinv, Rc, fLV, fH) = mode_views(self.ftab[slot], self.ctab[slot], n, nc, nh, k)
        yb = mode.Y @ mode.bS
        Z[:], Y[:], LZ[:], Yb[:], Ds[:] = mode.Z, mode.Y, mode.LZ, yb, mode.Ds
        Fl[:] = -s.K @ yb
        CYb[:] = s.C @ yb
        KY[:] = s.K @ mode.Y
        A[:], Ainv[:], B[:] = mode.A, mode.Ainv, mode.B
        p1[:] = -mode.Ainv @ (mode.B @ Fl)
        Lt[:], Jt[:] = mode.Lz[2 * n:], mode.J[2 * n:]
        rows = contact_rows(s, stuck)
        fL[:] = rows @ mode.Lz
        fLA[:] = fL @ mode.A if mode.m else 0.0
        fLA2n[:] = np.linalg.norm(fLA @ mode.A, axis=1) if mode.m else 0.0
        fJ[:] = rows @ mode.J
        extra1 = np.concatenate([yb, np.zeros(2 * n + k)])
        fp1[:] = rows @ (mode.Lz @ p1 + mode.J @ Fl + extra1)
        fext[:] = rows[:, n:2 * n] @ yb
        if mode.modal and mode.m:
            lam[:], V[:], Vinv[:] = mode.lam, mode.V, mode.Vinv
            fLV[:] = fL @ mode.V
        for h, hm in enumerate(s.forcing):
            Rc[h] = mode.R[h][:, hm.dof]
            fH[:, h] = rows @ (mode.Lz @ Rc[h] + mode.J[:, hm.dof])
        self.k[slot] = k
        self.modal[slot] = int(mode.modal)
        self.mu[slot] = float(getattr(mode, "mu", 0.0))
        self.window[slot] = float(getattr(mode, "window", np.inf))
