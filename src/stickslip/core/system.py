"""n-degree-of-freedom friction systems: masses, springs, dampers, belts, forcing.

    M q'' + C q' + K q = f(t) + sum_c d_c phi_c,      q in R^n,

``f(t) = sum_h e_{dof_h} a_h cos(omega_h t + psi_h)`` (the ``Harmonic`` terms) and, at each
contact c, a friction force phi_c acting along the unit-free direction d_c (a coordinate
``dof`` or a ``direction`` vector) on the relative velocity w_c = d_c . q' - b_c (b_c the
belt speed).  Slip (w_c != 0): phi_c = -mu_c sgn(w_c) with mu_c the law's kinetic level.
Stick (w_c = 0): phi_c is whatever keeps w_c = 0, while |phi_c| <= the law's static limit.

These are the validated records of the public parameters (the model's layer, ``core``, beside
``Oscillator``); the closed form of each stick/slip mode is in ``core/_modes.py`` and the
event loop in ``core/simulate_system.py``.  Every check raises one ValueError naming the
parameter and what is allowed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from numbers import Integral, Real

import numpy as np

from .friction import Coulomb, FrictionLaw

__all__ = ["System", "Contact", "Harmonic"]

# relative tolerance of the symmetry test of M, K, C (rounding of a matrix written by hand
# in decimals is far below it; a typo is far above it)
SYM_TOL = 1e-12


def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)) \
            or not math.isfinite(float(value)):
        raise ValueError(f"{name} must be a finite real number; got {value!r}")
    return float(value)


def _index(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (Integral, np.integer)) or value < 0:
        raise ValueError(f"{name} must be an integer >= 0 (a coordinate index); got {value!r}")
    return int(value)


def _vector(name: str, value) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a vector of finite reals; got {value!r}") from None
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D vector of finite reals; got "
                         f"shape {a.shape}")
    if not np.all(np.isfinite(a)):      # the shape is right: name the entries
        raise ValueError(f"{name} must be a non-empty 1-D vector of finite reals; got "
                         f"{a.tolist()}")
    return a


@dataclass(frozen=True)
class Harmonic:
    """A forcing term amplitude * cos(frequency * t + phase) on coordinate ``dof``."""

    dof: int
    amplitude: float
    frequency: float
    phase: float = 0.0

    def __post_init__(self):
        s = object.__setattr__
        s(self, "dof", _index("dof", self.dof))
        s(self, "amplitude", _finite("amplitude", self.amplitude))
        s(self, "frequency", _finite("frequency", self.frequency))
        if self.frequency < 0:
            raise ValueError(f"frequency must be >= 0; got {self.frequency!r}")
        s(self, "phase", _finite("phase", self.phase))


@dataclass(frozen=True, eq=False)
class Contact:
    """A friction contact on coordinate ``dof`` or along a ``direction`` vector.

    The contact acts on w = d . q' - belt (d = e_dof or ``direction``) and exerts the force
    d * phi on the structure (phi from the friction law ``friction``).
    """

    dof: int | None = None
    direction: tuple | None = None
    belt: float = 0.0
    friction: FrictionLaw | None = None

    def __post_init__(self):
        s = object.__setattr__
        if (self.dof is None) == (self.direction is None):
            raise ValueError("a Contact needs exactly one of dof= (a coordinate) or "
                             "direction= (a vector)")
        if self.dof is not None:
            s(self, "dof", _index("dof", self.dof))
        else:
            d = _vector("direction", self.direction)
            if not np.any(d):
                raise ValueError("direction must not be the zero vector")
            s(self, "direction", tuple(float(x) for x in d))
        s(self, "belt", _finite("belt", self.belt))
        if not isinstance(self.friction, FrictionLaw):
            raise ValueError(f"friction must be a friction law (e.g. stickslip.friction."
                             f"Coulomb(static=..., kinetic=...)); got {self.friction!r}")
        if type(self.friction) is not Coulomb:
            # the closed form of a mode needs a constant slip force; other laws (issue 21)
            # need their own slip segment first, so they are refused rather than misread
            raise ValueError(f"friction must be Coulomb(static, kinetic) for the n-DOF "
                             f"engine (other laws are not supported yet); got "
                             f"{type(self.friction).__name__}")

    def vector(self, n: int, name: str = "contact") -> np.ndarray:
        """d, the contact's direction in R^n."""
        if self.dof is not None:
            if self.dof >= n:
                raise ValueError(f"{name}.dof must be in [0, {n - 1}] (the system has {n} "
                                 f"coordinates); got {self.dof}")
            d = np.zeros(n)
            d[self.dof] = 1.0
            return d
        if len(self.direction) != n:
            raise ValueError(f"{name}.direction must have {n} entries (one per coordinate);"
                             f" got {len(self.direction)}")
        return np.array(self.direction)


def _fields(name: str, data, required: set, optional: set) -> dict:
    """``data`` as a dict with every required key and no key outside required | optional,
    else a ValueError naming ``name`` and the key."""
    if not isinstance(data, dict):
        raise ValueError(f"{name} must be a mapping (keys {', '.join(sorted(required | optional))});"
                         f" got {type(data).__name__}")
    missing = sorted(required - set(data))
    unknown = sorted(set(data) - required - optional)
    if missing or unknown:
        raise ValueError(f"{name}: " + "; ".join(
            [f"missing key {k!r}" for k in missing] + [f"unknown key {k!r} (keys: "
                                                       f"{', '.join(sorted(required | optional))})"
                                                       for k in unknown]))
    return data


def _items(name: str, value, kind: type) -> tuple:
    """``value`` (a list or tuple of ``kind``; None: none) as a tuple, else a ValueError
    naming ``name`` or the item."""
    items = _listed(name, value, f"stickslip.{kind.__name__} (e.g. {name}=[{kind.__name__}"
                                 f"(...)])")
    for i, item in enumerate(items):
        if not isinstance(item, kind):
            raise ValueError(f"{name}[{i}] must be a stickslip.{kind.__name__}; got {item!r}")
    return tuple(items)


def _built(name: str, kind: type, fields: dict):
    """``kind(**fields)`` for the item ``name`` of a System's data (e.g. "contacts[1]"),
    its ValueError led by that name (the item alone cannot know where it stands)."""
    try:
        return kind(**fields)
    except ValueError as e:
        text = str(e)
        lead = text.split(" ", 1)[0].split("=", 1)[0]     # "friction", "dof", ...
        sep = "." if lead in kind.__dataclass_fields__ else ": "
        raise ValueError(f"{name}{sep}{text}") from None


def _listed(name: str, value, of: str = "mappings (a JSON array)") -> list:
    """``value`` as a list (a list or tuple; None: empty), else a ValueError naming
    ``name`` and what its items are ``of``: a lone item, a mapping (read as the list of its
    keys) or text is not taken for a sequence of items."""
    if value is None:
        return []
    if not isinstance(value, (list, tuple)):
        raise ValueError(f"{name} must be a list of {of}; got {type(value).__name__}")
    return list(value)


def _matrix(name: str, value, n: int | None, definite: bool) -> np.ndarray:
    """A symmetric n x n matrix (a vector means its diagonal), positive definite or
    semi-definite as asked, else a ValueError naming it."""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a vector or a square matrix of reals") from None
    if a.ndim == 1:
        a = np.diag(a)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0:
        raise ValueError(f"{name} must be a vector (diagonal) or a square matrix; got shape "
                         f"{a.shape}")
    if n is not None and a.shape[0] != n:
        raise ValueError(f"{name} must be {n} x {n} (mass is {n} x {n}); got {a.shape[0]} x "
                         f"{a.shape[1]}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must have finite entries")
    scale = max(np.abs(a).max(), 1e-300)
    if np.abs(a - a.T).max() > SYM_TOL * scale:
        i, j = np.unravel_index(np.argmax(np.abs(a - a.T)), a.shape)
        raise ValueError(f"{name} must be symmetric; got {name}[{i},{j}]={float(a[i, j])!r} != "
                         f"{name}[{j},{i}]={float(a[j, i])!r}")
    a = 0.5 * (a + a.T)
    low = float(np.linalg.eigvalsh(a).min())
    if definite and low <= 1e-14 * scale:
        raise ValueError(f"{name} must be positive definite; its smallest eigenvalue is "
                         f"{low:.3g}")
    if not definite and low < -1e-14 * scale:
        raise ValueError(f"{name} must be positive semi-definite (>= 0); its smallest "
                         f"eigenvalue is {low:.3g}")
    return a


@dataclass(frozen=True, eq=False)
class System:
    """A linear structure with friction contacts and harmonic forcing.

    Parameters
    ----------
    mass : vector (diagonal) or symmetric positive-definite n x n matrix M
    stiffness : symmetric positive-definite n x n matrix K (or its diagonal).  Definite, so
        that every stick/slip mode has a bounded steady response (no free rigid-body mode).
    damping : symmetric positive semi-definite C (or its diagonal); default zero
    contacts : list (or tuple) of :class:`Contact` (at least one)
    forcing : list (or tuple) of :class:`Harmonic` (default none)
    """

    mass: object
    stiffness: object
    damping: object = None
    contacts: tuple = ()
    forcing: tuple = ()
    M: np.ndarray = field(init=False, repr=False)
    K: np.ndarray = field(init=False, repr=False)
    C: np.ndarray = field(init=False, repr=False)
    D: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        s = object.__setattr__
        M = _matrix("mass", self.mass, None, definite=True)
        n = M.shape[0]
        K = _matrix("stiffness", self.stiffness, n, definite=True)
        C = (np.zeros((n, n)) if self.damping is None
             else _matrix("damping", self.damping, n, definite=False))
        contacts = _items("contacts", self.contacts, Contact)
        if not contacts:
            raise ValueError("contacts must hold at least one Contact")
        D = np.array([c.vector(n, f"contacts[{i}]") for i, c in enumerate(contacts)])
        if np.linalg.matrix_rank(D) < len(contacts):
            # dependent contacts stuck together would share their forces in no unique way
            raise ValueError(f"contacts must act on independent directions (at most {n}, "
                             f"no two on the same dof); got {len(contacts)} contacts whose "
                             f"directions span {np.linalg.matrix_rank(D)} dimensions")
        forcing = _items("forcing", self.forcing, Harmonic)
        for i, h in enumerate(forcing):
            if h.dof >= n:
                raise ValueError(f"forcing[{i}].dof must be in [0, {n - 1}] (the system has "
                                 f"{n} coordinates); got {h.dof}")
        for name, v in (("M", M), ("K", K), ("C", C), ("D", D)):
            v.setflags(write=False)
            s(self, name, v)
        s(self, "contacts", contacts)
        s(self, "forcing", forcing)

    @property
    def n(self) -> int:
        """Number of coordinates (degrees of freedom)."""
        return self.M.shape[0]

    @property
    def belts(self) -> np.ndarray:
        return np.array([c.belt for c in self.contacts])

    @cached_property
    def on_belts(self) -> np.ndarray:
        """The least-norm velocity with every contact at its belt's speed (D v = belts):
        ``simulate``'s default v0 (taken once: a System does not change; read-only)."""
        v = np.linalg.lstsq(self.D, self.belts, rcond=None)[0]
        v.setflags(write=False)
        return v

    @property
    def static(self) -> np.ndarray:
        """Each contact's static limit mu_c(0)."""
        return np.array([c.friction.static_limit for c in self.contacts])

    @property
    def kinetic(self) -> np.ndarray:
        return np.array([c.friction.kinetic for c in self.contacts])

    def force(self, t) -> np.ndarray:
        """f(t), shape (n,) + shape(t)."""
        t = np.asarray(t, dtype=float)
        out = np.zeros((self.n,) + t.shape)
        for h in self.forcing:
            out[h.dof] += h.amplitude * np.cos(h.frequency * t + h.phase)
        return out

    def to_dict(self) -> dict:
        """The System as plain data (JSON-ready, what a result's ``attrs["system"]`` holds):
        M, K, C as nested lists, each contact's dof or direction, belt and friction law as
        it prints (``core.friction.parse_law`` reads it), each harmonic's fields.  Floats
        keep every bit (JSON writes the shortest exact repr), so ``System.from_dict`` of it
        makes the same numbers."""
        return {"mass": self.M.tolist(), "stiffness": self.K.tolist(),
                "damping": self.C.tolist(),
                "contacts": [{"dof": c.dof,
                              "direction": None if c.direction is None else list(c.direction),
                              "belt": c.belt, "friction": repr(c.friction)}
                             for c in self.contacts],
                "forcing": [{"dof": h.dof, "amplitude": h.amplitude, "frequency": h.frequency,
                             "phase": h.phase} for h in self.forcing]}

    @classmethod
    def from_dict(cls, data) -> "System":
        """The System of ``to_dict``'s data (or a JSON file's, written by hand): keys mass,
        stiffness, damping (optional), contacts, forcing (optional); a contact's friction
        is a law as it prints, e.g. "Coulomb(static=1.2, kinetic=0.8)".  A missing or
        unknown key is a ValueError naming it."""
        from .friction import parse_law
        top = _fields("system", data, {"mass", "stiffness"}, {"damping", "contacts", "forcing"})
        contacts = []
        for i, c in enumerate(_listed("contacts", top.get("contacts"))):
            c = _fields(f"contacts[{i}]", c, {"friction"}, {"dof", "direction", "belt"})
            law = c["friction"]
            try:
                law = parse_law(law) if isinstance(law, str) else law
            except ValueError as e:
                raise ValueError(f"contacts[{i}].{e}") from None
            contacts.append(_built(f"contacts[{i}]", Contact, dict(
                dof=c.get("dof"), direction=c.get("direction"), belt=c.get("belt", 0.0),
                friction=law)))
        forcing = [_built(f"forcing[{i}]", Harmonic, _fields(
                       f"forcing[{i}]", h, {"dof", "amplitude", "frequency"}, {"phase"}))
                   for i, h in enumerate(_listed("forcing", top.get("forcing")))]
        return cls(mass=top["mass"], stiffness=top["stiffness"], damping=top.get("damping"),
                   contacts=contacts, forcing=forcing)

    def energy(self, q, v) -> np.ndarray:
        """E = v.M v / 2 + q.K q / 2 (columns of q, v are states)."""
        q, v = np.asarray(q, float), np.asarray(v, float)
        return 0.5 * (np.einsum("i...,ij,j...->...", v, self.M, v)
                      + np.einsum("i...,ij,j...->...", q, self.K, q))


def from_oscillator(osc) -> System:
    """The seed's one-mass oscillator as a System: x'' + lam x' + x = friction + F(tau).
    An oscillator that carries its own law (``friction``) passes it on (Contact checks it)."""
    amps, mults, phases = osc.harmonics()
    law = osc.law
    return System(mass=[1.0], stiffness=[1.0], damping=[osc.lam],
                  contacts=[Contact(dof=0, belt=osc.xv, friction=law)],
                  forcing=[Harmonic(0, a, n * osc.omega, p)
                           for a, n, p in zip(amps, mults, phases)])
