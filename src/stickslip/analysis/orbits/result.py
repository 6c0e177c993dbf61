"""Result types: a periodic orbit of H, a special point of a branch, the branch."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from ..._version import __version__
from ...core.model import Oscillator
from .kinds import End, Kind


@dataclass(frozen=True)
class PeriodicOrbit:
    """A period-p orbit of the stick-to-slip map H (eq. 20), stable or unstable.

    osc : the oscillator;  period : p, breakaways per cycle;
    phi, x, direction : (p,) phases (eq. 16), positions (eq. 19) and slip directions of the
        breakaways, phi[0] the point the orbit was solved at;
    derivative : (p,) H'(phi_i) (analytic);  multiplier : m = prod H'(phi_i);
    stable : |m| < 1;  signature : the segments over one cycle ("slip+", "slip-", "stick",
        "reversal"), starting with the slip after phi[0];
    forcing_periods : forcing periods T = 2 pi N/eta per cycle;
    residual : |R(phi[0])| = |wrap(H^p(phi_0) - phi_0)| at the solution (<= 1e-12).
    """
    osc: Oscillator = field(repr=False)
    period: int
    phi: np.ndarray
    x: np.ndarray
    direction: np.ndarray
    derivative: np.ndarray = field(repr=False)
    multiplier: float
    stable: bool
    signature: tuple
    forcing_periods: int
    residual: float

    def __repr__(self) -> str:
        phis = ", ".join(f"{v:.6f}" for v in self.phi[:4]) + (", ..." if self.period > 4 else "")
        return (f"PeriodicOrbit(period={self.period}, phi=[{phis}], "
                f"direction={self.direction[0]:+d}, multiplier={self.multiplier:.6g}, "
                f"{'stable' if self.stable else 'unstable'}, forcing_periods="
                f"{self.forcing_periods}, signature='{' '.join(self.signature)}', "
                f"residual={self.residual:.1e})")


@dataclass(frozen=True)
class SpecialPoint:
    """A special point of a branch.

    kind : a ``Kind`` (a string Enum: ``sp.kind == "fold"`` holds, and it prints as the
        string): "fold" (m = +1), "period-doubling" (m = -1), a grazing kind (see
        ``special.GRAZINGS``) or "end"; a plain string is converted;
    parameter, value : the continuation parameter and its value there (located to <= 1e-10);
    orbit : the periodic orbit at the point (a PeriodicOrbit, or a StroboscopicOrbit on a
        branch of the stroboscopic map; for an end: the last one on the branch);
    error : bound on |value - true value| from the final bracket (0 for an end at a bound);
    detail : the reason of an end, or what happens at a grazing (text for people);
    code : for an end, why it is there (an ``End``: decide on this, not on detail).
    """
    kind: Kind
    parameter: str
    value: float
    orbit: object = field(repr=False)
    error: float = 0.0
    detail: str = ""
    code: End | None = None

    def __post_init__(self):
        object.__setattr__(self, "kind", Kind(self.kind))
        if self.code is not None:
            object.__setattr__(self, "code", End(self.code))

    def __repr__(self) -> str:
        extra = f", {self.detail}" if self.detail else ""
        return f"SpecialPoint({self.kind!r}, {self.parameter}={self.value:.12g}{extra})"


def end_point(parameter: str, value: float, orbit, ending) -> SpecialPoint:
    """The "end" SpecialPoint of a trace that ended with `ending` (an ``Ending``): at
    `value` (the last point's), or where the ending places the end."""
    return SpecialPoint(Kind.END, parameter, value if ending.value is None else ending.value,
                        orbit, error=ending.error, detail=ending.message, code=ending.code)


class Branch(xr.Dataset):
    """An xarray.Dataset of a branch with ``special``, the list of its SpecialPoints
    (also stored as variables along the ``special`` dimension, for files)."""
    __slots__ = ("special",)


def special_variables(special) -> dict:
    """The special points as Dataset variables along ``special``."""
    return {
        "special_kind": ("special", np.array([sp.kind for sp in special], dtype=str)),
        "special_value": ("special", np.array([sp.value for sp in special])),
        "special_error": ("special", np.array([sp.error for sp in special])),
        "special_detail": ("special", np.array([sp.detail for sp in special], dtype=str)),
    }


def make_branch(data, coords, attrs, special) -> Branch:
    branch = Branch({**data, **special_variables(special)}, coords=coords, attrs=attrs)
    object.__setattr__(branch, "special", special)
    return branch


def branch_attrs(osc: Oscillator, parameter: str, bounds, **more) -> dict:
    """File attributes of a branch: every fixed parameter and the settings."""
    return {**{k: (str(v) if isinstance(v, tuple) else v) for k, v in osc.params().items()},
            "parameter": parameter, "bounds": list(bounds), **more,
            "stickslip_version": __version__}
