"""The oscillator: the paper's parameters, validated at the boundary.

Non-dimensional equation of motion (Cheng & Zu, eq. 6), time tau = omega_0 t:

    x'' + lam x' + x = -x_f sgn(x' - x_v) + F(tau),

with kinetic friction x_fk while slipping and up to static friction x_fs while stuck.  The
forcing is a sum of harmonics of one base frequency omega,

    F(tau) = sum_k a_k cos(n_k omega tau + psi_k),

which for the paper is u0 cos(eta tau) + u0 cos(nu eta tau), nu = M/N, i.e. a = (u0, u0),
n = (N, M), psi = 0, omega = eta/N; the phase of eq. (16) is phi = omega tau mod 2 pi.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cached_property
from numbers import Integral, Real

import numpy as np

from .._kernels.layout import new_row
from .friction import Coulomb, FrictionLaw
from .system import System, from_oscillator

__all__ = ["Oscillator", "law_with", "LAW_PARAMETERS"]


def _real(name: str, value, lo=-math.inf, hi=math.inf, lo_open=False, rng: str = "") -> float:
    """A finite real in [lo, hi] (or (lo, hi] with lo_open), else ValueError naming it."""
    what = rng or _describe(lo, hi, lo_open)
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ValueError(f"{name} must be a real number {what}; got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite {what}; got {v!r}")
    if v < lo or v > hi or (lo_open and v == lo):
        raise ValueError(f"{name} must be {what}; got {v!r}")
    return v


def _describe(lo, hi, lo_open) -> str:
    if math.isinf(lo) and math.isinf(hi):
        return "(any finite value)"
    if math.isinf(hi):
        return f"{'>' if lo_open else '>='} {lo:g}"
    return f"in {'(' if lo_open else '['}{lo:g}, {hi:g}]"


def _positive_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (Integral, np.integer)):
        if (not isinstance(value, bool) and isinstance(value, Real)
                and float(value).is_integer() and math.isfinite(value)):
            value = int(value)
        else:
            raise ValueError(f"{name} must be a positive integer (1, 2, 3, ...); got {value!r}")
    if value < 1:
        raise ValueError(f"{name} must be a positive integer (1, 2, 3, ...); got {value!r}")
    return int(value)


# Fields that __post_init__ checks against each other (all others are checked one by one):
# a sweep that checked every axis value alone still needs the full checks at each grid
# point where its axes hold both fields of such a pair.
CHECKED_TOGETHER = (frozenset({"M", "N"}), frozenset({"xfk", "xfs"}))
DEFAULT_XFK, DEFAULT_XFS = 2.5, 4.0
def law_with(law: FrictionLaw, paths: dict) -> FrictionLaw:
    """The law with parameters changed, given as paths {"friction.vs": 0.6} (checked)."""
    names = LAW_PARAMETERS.get(law.name, ())
    new = {}
    for path, v in paths.items():
        f = path.split(".", 1)[1]
        if f not in names:
            raise ValueError(f"parameter {path!r}: the {law.name} law has "
                             f"{', '.join('friction.' + n for n in names) or 'no parameters'}")
        new[f] = v
    return dataclasses.replace(law, **new)


# the continuable and sweepable parameters of each law (paths "friction.<name>")
LAW_PARAMETERS = {"coulomb": ("static", "kinetic"),
                  "stribeck": ("static", "kinetic", "vs", "shape", "viscous"),
                  "rational": ("static", "delta")}


@dataclass(frozen=True)
class Oscillator:
    """A dry-friction oscillator on a moving belt under two-frequency forcing.

    Parameters (non-dimensional, paper eqs. 5-6; defaults are eq. 22 with M = N = 1)
    ----------
    eta : float > 0
        omega_1 / omega_0, frequency of the first harmonic u0 cos(eta tau).
    M, N : coprime positive integers
        Frequency ratio nu = omega_2/omega_1 = M/N of the second harmonic (eq. 1).
    u0 : float >= 0
        Amplitude P/(m omega_0^2) of each harmonic (length).
    lam : float >= 0
        Viscous damping c/(m omega_0) (eq. 5), twice the damping ratio zeta = c/(2 m omega_0):
        critical damping is lam = 2.  Any value: under-damped (< 2), critical (= 2) and
        over-damped (> 2) motion are all handled.
    xfk : float >= 0
        Kinetic friction displacement mu_k F_N / k (length); default 2.5.
    xfs : float >= xfk
        Static friction displacement mu_s F_N / k (length); default 4.0.
    friction : FrictionLaw, optional
        The friction law (``stickslip.friction``: Coulomb, Stribeck, Rational); default
        Coulomb(static=xfs, kinetic=xfk).  Give either friction= or xfk=/xfs=, not both.
        A Coulomb law is kept as xfk, xfs (friction is then None: one representation, the
        seed's).  With another law xfs and xfk are derived: xfs = mu(0), the static limit,
        and xfk = mu(0+), the law's level in a slip at belt speed (the formulas of
        ``core/physics.py`` read them so).
    xv : float
        Belt speed v_0/omega_0 (length per unit time); any sign.
    amplitudes, multiples, phases : optional tuples
        A general forcing F = sum a_k cos(n_k omega tau + psi_k) with omega = eta/N; when
        given they replace the paper's two harmonics (u0 and M are then unused).  Build it
        with :meth:`Oscillator.general`.
    """

    eta: float = 2.0 / 3.0
    M: int = 1
    N: int = 1
    u0: float = 0.25
    lam: float = 0.0
    xfk: float | None = None
    xfs: float | None = None
    xv: float = 1.0
    amplitudes: tuple | None = None
    multiples: tuple | None = None
    phases: tuple | None = None
    friction: FrictionLaw | None = None
    _row: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        s = object.__setattr__
        s(self, "eta", _real("eta", self.eta, 0.0, lo_open=True))
        s(self, "M", _positive_int("M", self.M))
        s(self, "N", _positive_int("N", self.N))
        if math.gcd(self.M, self.N) != 1:
            g = math.gcd(self.M, self.N)
            raise ValueError(
                f"M and N must be coprime (the paper's incommensurable integers); got M={self.M},"
                f" N={self.N}: use M={self.M // g}, N={self.N // g}, which gives the same forcing"
                " with the shortest period")
        s(self, "u0", _real("u0", self.u0, 0.0))
        s(self, "lam", _real("lam", self.lam, 0.0))
        self._resolve_friction()
        s(self, "xfk", _real("xfk", self.xfk, 0.0))
        s(self, "xfs", _real("xfs", self.xfs, 0.0))
        if self.xfs < self.xfk:
            raise ValueError(f"xfs must be >= xfk (static friction is at least kinetic); "
                             f"got xfs={self.xfs!r} < xfk={self.xfk!r}")
        s(self, "xv", _real("xv", self.xv))
        self._check_general()
        s(self, "_row", self._pack())

    def __setstate__(self, state):
        """Unpickled: a Custom law's row is packed again (its callbacks' addresses are this
        process's; the law itself compiled again on unpickling, Custom.__reduce__)."""
        self.__dict__.update(state)
        if getattr(self.friction, "name", "") == "custom":
            object.__setattr__(self, "_row", self._pack())

    def _resolve_friction(self):
        """Settle (xfk, xfs, friction): a Coulomb law as xfk, xfs; another law kept, with
        xfs = mu(0) and xfk = mu(0+) derived from it."""
        s = object.__setattr__
        law = self.friction
        if law is None:
            s(self, "xfk", DEFAULT_XFK if self.xfk is None else self.xfk)
            s(self, "xfs", DEFAULT_XFS if self.xfs is None else self.xfs)
            return
        if self.xfk is not None or self.xfs is not None:
            raise ValueError("give either friction= or xfk=/xfs= (Coulomb's levels), not both;"
                             " for Coulomb friction use friction=Coulomb(static=..., "
                             "kinetic=...)")
        if not isinstance(law, FrictionLaw):
            raise ValueError(f"friction must be a law of stickslip.friction (Coulomb, "
                             f"Stribeck, Rational); got {law!r}")
        law.row_params()          # a law the engine cannot run is refused here, by name
        if isinstance(law, Coulomb):
            s(self, "xfk", law.kinetic)
            s(self, "xfs", law.static)
            s(self, "friction", None)
        else:
            s(self, "xfk", law.slip_limit)
            s(self, "xfs", law.static_limit)

    @property
    def law(self) -> FrictionLaw:
        """The friction law (Coulomb(xfs, xfk) when friction is None)."""
        return Coulomb(static=self.xfs, kinetic=self.xfk) if self.friction is None else self.friction

    def _check_general(self):
        given = [f for f in ("amplitudes", "multiples", "phases") if getattr(self, f) is not None]
        if not given:
            return
        if "amplitudes" not in given or "multiples" not in given:
            raise ValueError("a general forcing needs both amplitudes and multiples "
                             "(phases are optional, default 0)")
        amps = tuple(_real(f"amplitudes[{i}]", a, 0.0) for i, a in enumerate(self.amplitudes))
        mults = tuple(_positive_int(f"multiples[{i}]", n) for i, n in enumerate(self.multiples))
        phases = self.phases if self.phases is not None else (0.0,) * len(amps)
        phases = tuple(_real(f"phases[{i}]", p) for i, p in enumerate(phases))
        if not (len(amps) == len(mults) == len(phases)):
            raise ValueError(f"amplitudes, multiples and phases must have the same length; got "
                             f"{len(amps)}, {len(mults)}, {len(phases)}")
        if len(amps) == 0:
            raise ValueError("amplitudes must have at least one harmonic (use u0=0 for none)")
        object.__setattr__(self, "amplitudes", amps)
        object.__setattr__(self, "multiples", mults)
        object.__setattr__(self, "phases", phases)

    # -- construction ------------------------------------------------------------------
    @classmethod
    def general(cls, omega: float, amplitudes, multiples, phases=None, **friction) -> Oscillator:
        """A general forcing F(tau) = sum_k a_k cos(n_k omega tau + psi_k).

        omega > 0 is the base frequency (the map phase is phi = omega tau mod 2 pi);
        ``friction`` takes lam, xfk, xfs, xv and friction (a law).
        """
        bad = set(friction) - {"lam", "xfk", "xfs", "xv", "friction"}
        if bad:
            raise ValueError(f"unknown parameter(s) {sorted(bad)}; allowed: lam, xfk, xfs, xv,"
                             " friction")
        omega = _real("omega", omega, 0.0, lo_open=True)  # name the caller's parameter
        return cls(eta=omega, M=1, N=1, u0=0.0, amplitudes=tuple(amplitudes),
                   multiples=tuple(multiples),
                   phases=None if phases is None else tuple(phases), **friction)

    def replace(self, **changes) -> Oscillator:
        """A new oscillator with some parameters changed (validated again).

        A law's parameter is a path ``"friction.vs"`` (``replace(**{"friction.vs": 0.6})``);
        xfk/xfs change a Coulomb law, friction= replaces the law.
        """
        changes = self._law_changes(changes)
        names = {f.name for f in dataclasses.fields(self) if f.init}
        bad = set(changes) - names
        if bad:
            raise ValueError(f"unknown parameter(s) {sorted(bad)}; allowed: {sorted(names)}"
                             " or friction.<parameter>")
        return dataclasses.replace(self, **changes)

    def _law_changes(self, changes: dict) -> dict:
        """changes with law paths folded into friction=, and xfk/xfs dropped where the law
        gives them (dataclasses.replace passes every field again)."""
        paths = {k: v for k, v in changes.items() if k.startswith("friction.")}
        changes = {k: v for k, v in changes.items() if k not in paths}
        coulomb_levels = {"xfk", "xfs"} & set(changes)
        if paths:
            if "friction" in changes or coulomb_levels:
                raise ValueError("give friction=, xfk=/xfs= or friction.<parameter>, not two")
            changes["friction"] = law_with(self.law, paths)
        if changes.get("friction") is not None:
            if coulomb_levels:
                raise ValueError("give either friction= or xfk=/xfs= (Coulomb's levels), not "
                                 "both")
            changes.update(xfk=None, xfs=None)
        elif self.friction is not None and "friction" not in changes:
            if coulomb_levels:
                raise ValueError(f"xfk/xfs are Coulomb's levels; this oscillator's law is "
                                 f"{self.friction!r}: change 'friction.static' etc. or give "
                                 "friction=")
            changes.update(xfk=None, xfs=None)
        return changes

    def _prechecked(self, **changes) -> Oscillator:
        """replace() with values that passed its checks already, as Python floats and ints
        (a sweep checks each axis value once, not at every grid point): the same oscillator,
        row included, several times faster.  Law paths (``friction.vs``) and a law's own
        xfk/xfs go through replace() (the law's checks are cheap)."""
        if self.friction is not None or any(k.startswith("friction") for k in changes):
            return self.replace(**changes)
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__, **changes)
        object.__setattr__(new, "_row", new._pack())
        return new

    # -- derived quantities ------------------------------------------------------------
    @property
    def is_general(self) -> bool:
        return self.amplitudes is not None

    @property
    def omega(self) -> float:
        """Base circular frequency eta/N of the forcing (eq. 15)."""
        return self.eta / self.N

    @property
    def period(self) -> float:
        """Forcing period T = 2 pi N / eta."""
        return 2.0 * math.pi / self.omega

    def harmonics(self) -> tuple[tuple[float, ...], tuple[int, ...], tuple[float, ...]]:
        """(amplitudes, multiples of omega, phases), harmonics of equal multiple merged."""
        if self.is_general:
            amps, mults, phases = self.amplitudes, self.multiples, self.phases
        else:
            amps, mults, phases = (self.u0, self.u0), (self.N, self.M), (0.0, 0.0)
        merged: dict[int, complex] = {}
        for a, n, p in zip(amps, mults, phases):
            merged[n] = merged.get(n, 0j) + a * complex(math.cos(p), math.sin(p))
        out = [(abs(c), n, math.atan2(c.imag, c.real)) for n, c in sorted(merged.items())
               if c != 0]
        return (tuple(o[0] for o in out), tuple(o[1] for o in out), tuple(o[2] for o in out))

    def forcing(self, tau):
        """F(tau) (vectorised)."""
        tau = np.asarray(tau, dtype=float)
        amps, mults, phases = self.harmonics()
        out = np.zeros_like(tau)
        for a, n, p in zip(amps, mults, phases):
            out += a * np.cos(n * self.omega * tau + p)
        return out

    def _pack(self) -> np.ndarray:
        amps, mults, phases = self.harmonics()
        if self.friction is None:
            return new_row(self.lam, self.xfk, self.xfs, self.xv, self.omega, amps, mults,
                           phases)
        return new_row(self.lam, self.xfk, self.xfs, self.xv, self.omega, amps, mults, phases,
                       law=self.friction.row_params())

    @cached_property
    def system(self) -> System:
        """This oscillator as a one-mass :class:`System` (mass 1, stiffness 1, damping lam,
        one Coulomb contact on a belt at xv, its harmonics), for the n-DOF engine.  Made
        once per oscillator (both are immutable): its runs share the modes the first one
        builds (about 1.8 ms for the two), as the runs of one System do."""
        return from_oscillator(self)

    @property
    def row(self) -> np.ndarray:
        """The flat parameter row the compiled kernels read (a copy)."""
        return self._row.copy()

    def params(self) -> dict:
        """Every parameter as a plain dict (for file attributes)."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}
        d = {k: v for k, v in d.items() if v is not None}
        if self.friction is not None:     # a law as plain values: "friction.vs" etc.
            law = d.pop("friction")
            d.pop("xfk"), d.pop("xfs")
            d["friction"] = law.name
            d.update({f"friction.{k}": v for k, v in law.plain_fields().items()})
        return d
