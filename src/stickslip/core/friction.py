"""Friction laws: the force a contact's belt exerts, as a function of the sliding speed.

A law gives mu(s) >= 0, the friction force's magnitude at sliding speed s = |w| >= 0,
w = x' - x_v the velocity of the mass relative to its belt (non-dimensional, the same
units as the paper's x_f: force / (m omega_0^2), a length).  In slip the force is
-mu(|w|) sgn(w); in stick the belt supplies whatever force keeps w = 0, as long as its
magnitude is at most the static limit mu(0).

``Coulomb`` is the seed's law (Cheng & Zu, eq. 6): mu(0) = x_fs, mu(s > 0) = x_fk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real

__all__ = ["FrictionLaw", "Coulomb"]


def check_real(name: str, value, lo: float = 0.0) -> float:
    """A finite real >= lo, else a ValueError naming the parameter and its range."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite real number >= {lo:g}; got {value!r}")
    if value < lo:
        raise ValueError(f"{name} must be >= {lo:g}; got {value!r}")
    return float(value)


class FrictionLaw:
    """The interface every law provides: its static limit and mu(s) for s > 0."""

    @property
    def static_limit(self) -> float:
        """mu(0): the largest force magnitude the belt can supply to a stuck contact."""
        raise NotImplementedError

    def mu(self, s: float) -> float:
        """The friction force magnitude at sliding speed s > 0."""
        raise NotImplementedError


@dataclass(frozen=True)
class Coulomb(FrictionLaw):
    """Coulomb friction with a static and a kinetic level.

    Parameters
    ----------
    static : float >= kinetic
        x_fs, the static limit mu(0) (the paper's 4.0 in eq. 22).
    kinetic : float >= 0
        x_fk, the force magnitude in slip at any speed (the paper's 2.5).
    """

    static: float = 4.0
    kinetic: float = 2.5

    def __post_init__(self):
        object.__setattr__(self, "kinetic", check_real("kinetic", self.kinetic))
        object.__setattr__(self, "static", check_real("static", self.static))
        if self.static < self.kinetic:
            raise ValueError(f"static must be >= kinetic (the static limit is at least the "
                             f"kinetic level); got static={self.static!r} < "
                             f"kinetic={self.kinetic!r}")

    @property
    def static_limit(self) -> float:
        return self.static

    def mu(self, s: float) -> float:
        return self.kinetic
