"""The closed form of an n-DOF friction system in one stick/slip mode.

A mode is the set S of stuck contacts (and the slip direction sigma_c of the others).  The
constraints D_S q' = b_S are linear; with D_S Y = I, D_S Z = 0 (Z an orthonormal basis of
the null space, Y = M^-1 D_S^T (D_S M^-1 D_S^T)^-1) every motion of the mode is

    q = Y s + Z r,   s(u) = s0 + b_S u   (each stuck coordinate moves with its belt),

and, multiplying the equation of motion by Z^T (which removes the contact forces of S),

    Mr r'' + Cr r' + Kr r = Z^T F(u),   F = f(t) + e - K Y s,   e = -sum_slip d_c mu_c sigma_c
                                                                     - C Y b_S,

Mr = Z^T M Z etc.  In first-order form z = (r, r'), z' = A z + B F(u); F is harmonic plus
linear in u, so z(u) = e^{A u} (z0 - z_p(0)) + z_p(u) with z_p = p0 + p1 u +
Re sum_h R_h e^{i w_h u}.  The contact forces of S are the multipliers
phi_S = Y^T (M q'' + C q' + K q - f + sum_slip d_c mu_c sigma_c) (Y^T D_S^T = I), linear in
z and F: every output (q, q', q'', phi_S) is an exponential polynomial in u.

e^{A u} is taken from the eigen-decomposition A = V diag(lam) V^-1 when V is well
conditioned (cond <= COND_MAX), else from the matrix exponential itself (the safe path, for
repeated or nearly repeated eigenvalues: critical damping, identical uncoupled masses).
A mode's decomposition does not depend on sigma or on the segment: it is built once per
stuck set (``Mode``, cached by ``ModeCache``), at most 2^k of them, lazily.
"""

from __future__ import annotations

import threading
import weakref
from collections import OrderedDict

import numpy as np
import scipy.linalg as sla

COND_MAX = 1e4          # eigenvector condition above which the safe path is used


class Mode:
    """The constant data of the stuck set ``stuck`` (a tuple of contact indices)."""

    def __init__(self, system, stuck: tuple):
        M, C, K = system.M, system.C, system.K
        n = system.n
        self.stuck = stuck
        Ds = system.D[list(stuck)] if stuck else np.zeros((0, n))
        k = len(stuck)
        Minv = np.linalg.inv(M)
        if k:
            Y = Minv @ Ds.T @ np.linalg.inv(Ds @ Minv @ Ds.T)
            Z = sla.null_space(Ds)
        else:
            Y, Z = np.zeros((n, 0)), np.eye(n)
        m = Z.shape[1]
        self.Ds, self.Y, self.Z, self.m = Ds, Y, Z, m
        self.bS = system.belts[list(stuck)] if stuck else np.zeros(0)
        Mr, Cr, Kr = Z.T @ M @ Z, Z.T @ C @ Z, Z.T @ K @ Z
        Mri = np.linalg.inv(Mr) if m else np.zeros((0, 0))
        self.LZ = Mri @ Z.T @ M                    # r = LZ q (LZ Y = 0, LZ Z = I)
        N = Mri @ Z.T                              # r'' = N F - Mri Kr r - Mri Cr r'
        A = np.block([[np.zeros((m, m)), np.eye(m)], [-Mri @ Kr, -Mri @ Cr]])
        B = np.vstack([np.zeros((m, n)), N])
        self.A, self.B = A, B
        self.Ainv = np.linalg.inv(A) if m else np.zeros((0, 0))
        # outputs y = Lz z + J F + (Y s for q, Y b for v):  rows q (n), v (n), a (n), phi (k)
        Zo = np.zeros((n, m))
        La = Z @ np.hstack([-Mri @ Kr, -Mri @ Cr])
        Lphi = Y.T @ (M @ La + np.hstack([K @ Z, C @ Z]))
        self.Lz = np.vstack([np.hstack([Z, Zo]), np.hstack([Zo, Z]), La, Lphi])
        self.J = np.vstack([np.zeros((2 * n, n)), Z @ N, Y.T @ (M @ Z @ N - np.eye(n))])
        self._eig(system)
        self._tangent(system)
        freqs = np.array([h.frequency for h in system.forcing])
        self.R = []                                # (i w I - A)^-1 B per harmonic
        for i, w in enumerate(freqs):
            Mw = 1j * w * np.eye(2 * m) - A
            if m and np.linalg.cond(Mw) > 1e13:
                raise ValueError(f"forcing[{i}].frequency={float(w)!r} is at a resonance of an "
                                 f"undamped mode (stuck contacts {list(stuck)}): no bounded "
                                 f"steady response")
            self.R.append(np.linalg.solve(Mw, B) if m else np.zeros((0, n)))

    def _eig(self, system):
        A, m = self.A, self.m
        self.modal = True
        self.lam, self.V, self.Vinv = np.zeros(0, complex), None, None
        if not m:
            return
        lam, V = np.linalg.eig(A)
        if np.linalg.cond(V) <= COND_MAX:
            self.lam, self.V, self.Vinv = lam, V, np.linalg.inv(V)
        else:
            self.modal = False
        norm = np.linalg.norm(A, 2)
        self.mu = max(0.0, float(np.linalg.eigvalsh(0.5 * (A + A.T)).max()))
        # modal path: a rounding-positive Re lam is bounded on a window; safe path: 1/||A||
        pos = self.modal and np.any(lam.real > 0)
        self.window = (1.0 / max(np.abs(lam).max(), 1e-300) if pos else np.inf) \
            if self.modal else 1.0 / max(norm, 1e-300)

    def _tangent(self, system):
        """The linear maps of perturbations: state (q, v) -> outputs, and the flow.

        Gy = d(q, q', q'', phi_S)/d(q, v) at any time of the mode (the outputs are affine
        in the state; the stuck velocities are the belts', so their perturbations vanish).
        Perturbations move as ds = D_S dq (constant) and dz(u) = e^{A u}(dz0 - Gs ds) + Gs ds,
        Gs = A^-1 B K Y (the shift of the steady response with the stuck positions).
        """
        n, m, k = system.n, self.m, len(self.stuck)
        Y, Z, K = self.Y, self.Z, system.K
        O = np.zeros((m, n))
        self.Pz = np.block([[self.LZ, O], [O, self.LZ]])          # (2m, 2n)
        self.Ps = np.hstack([self.Ds, np.zeros((k, n))])           # (k, 2n)
        self.Gs = self.Ainv @ self.B @ K @ Y if m else np.zeros((0, k))
        extra = np.zeros((3 * n + k, 2 * n))
        extra[:n, :n] = Y @ self.Ds
        self.Gy = self.Lz @ self.Pz + self.J @ np.hstack([-K @ Y @ self.Ds, np.zeros((n, n))]) \
            + extra

    def flow_jacobian(self, u: float) -> np.ndarray:
        """d(q, v)(t0 + u) / d(q, v)(t0) in this mode (2n x 2n; a projection at u = 0)."""
        n, m = self.Z.shape[0], self.m
        Yq = np.vstack([self.Y, np.zeros((n, len(self.stuck)))])
        out = Yq @ self.Ps
        if m:
            E = sla.expm(self.A * u)
            Zb = np.block([[self.Z, np.zeros((n, m))], [np.zeros((n, m)), self.Z]])
            dz = E @ (self.Pz - self.Gs @ self.Ps) + self.Gs @ self.Ps
            out = out + Zb @ dz
        return out

    # -- one segment -------------------------------------------------------------------
    def segment(self, system, t0, q0, v0, sigma):
        """The closed form of the segment starting at (t0, q0, v0): a ``Segment``."""
        return Segment(self, system, t0, q0, v0, sigma)


class Segment:
    """Outputs y(u) = Lz e^{A u} c0 + poly0 + poly1 u + Re sum_h H_h e^{i w_h u}."""

    def __init__(self, mode: Mode, system, t0, q0, v0, sigma):
        n = system.n
        self.mode, self.t0 = mode, float(t0)
        self.q0, self.v0 = np.array(q0, float), np.array(v0, float)   # its start, to rebuild
        self.sigma = np.array(sigma, dtype=float)     # per contact (0 where stuck)
        m, Y, Z = mode.m, mode.Y, mode.Z
        s0 = mode.Ds @ q0
        self.s0 = s0
        e = -system.D.T @ (system.kinetic * self.sigma) - system.C @ (Y @ mode.bS)
        Fc = e - system.K @ (Y @ s0)
        Fl = -system.K @ (Y @ mode.bS)
        self.w = np.array([h.frequency for h in system.forcing])
        Fh = np.zeros((len(self.w), n), complex)
        for i, h in enumerate(system.forcing):
            Fh[i, h.dof] = h.amplitude * np.exp(1j * (h.phase + h.frequency * self.t0))
        B, Ainv = mode.B, mode.Ainv
        p1 = -Ainv @ (B @ Fl)
        p0 = Ainv @ (p1 - B @ Fc)
        Rh = [mode.R[i] @ Fh[i] for i in range(len(self.w))]
        z0 = np.concatenate([mode.LZ @ q0, mode.LZ @ v0])
        zp0 = p0 + sum((r.real for r in Rh), np.zeros(2 * m))
        self.c0 = z0 - zp0
        Lz, J = mode.Lz, mode.J
        extra0 = np.concatenate([Y @ s0, Y @ mode.bS, np.zeros(n + len(mode.stuck))])
        extra1 = np.concatenate([Y @ mode.bS, np.zeros(2 * n + len(mode.stuck))])
        self.poly0 = Lz @ p0 + J @ Fc + extra0
        self.poly1 = Lz @ p1 + J @ Fl + extra1
        self.H = np.array([Lz @ Rh[i] + J @ Fh[i] for i in range(len(self.w))]).T \
            if len(self.w) else np.zeros((Lz.shape[0], 0), complex)
        if mode.modal and m:
            self.acoef = (Lz @ mode.V) * (mode.Vinv @ self.c0)[None, :]
        else:
            self.acoef = np.zeros((Lz.shape[0], len(mode.lam)), complex)

    def homogeneous(self, u) -> np.ndarray:
        """z_h(u) = e^{A u} c0 for an array u, shape (2m, len(u))."""
        mode = self.mode
        u = np.atleast_1d(np.asarray(u, float))
        if not mode.m:
            return np.zeros((0, u.size))
        if mode.modal:
            return ((mode.V * 1.0) @ ((mode.Vinv @ self.c0)[:, None]
                                      * np.exp(np.outer(mode.lam, u)))).real
        return np.array([sla.expm(mode.A * x) @ self.c0 for x in u]).T

    def outputs(self, u) -> np.ndarray:
        """Rows q (n), q' (n), q'' (n), phi_S (k) at the times u after t0; (rows, len(u))."""
        u = np.atleast_1d(np.asarray(u, float))
        out = self.mode.Lz @ self.homogeneous(u) + self.poly0[:, None] \
            + self.poly1[:, None] * u[None, :]
        if self.w.size:
            out += (self.H @ np.exp(1j * np.outer(self.w, u))).real
        return out

class ModeCache:
    """Each stuck set's ``Mode``, built on first use; the ``size`` most recently used are
    kept (a chain of many blocks visits thousands of the 2^k stuck sets, each mode holding
    O(n^2) numbers; one dropped and met again is rebuilt with the same arithmetic).
    ``source``: another cache to take a missing mode from (the system's shared one,
    ``shared_modes``) instead of building it."""

    def __init__(self, system, size: int = 256, *, source=None):
        self.system, self.size, self._modes, self.source = system, size, OrderedDict(), source

    def __call__(self, stuck: tuple) -> Mode:
        if stuck in self._modes:
            self._modes.move_to_end(stuck)
        else:
            if len(self._modes) >= self.size:
                self._modes.popitem(last=False)
            self._modes[stuck] = (self.source(stuck) if self.source is not None
                                  else Mode(self.system, stuck))
        return self._modes[stuck]


_SHARED = weakref.WeakKeyDictionary()      # system -> its shared ModeCache, while it lives
_LOCK = threading.Lock()


def shared_modes(system) -> ModeCache:
    """The modes of ``system`` built so far by any of its runs (a map iterated period by
    period, or a sweep over starts, builds each mode once)."""
    with _LOCK:
        cache = _SHARED.get(system)
        if cache is None:        # a proxy: a cache holding its key would never be freed
            cache = _SHARED[system] = ModeCache(weakref.proxy(system), 256)
        return cache
