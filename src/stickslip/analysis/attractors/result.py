"""The results: :class:`Attractor` (one attractor of the map at a parameter point) and
:class:`Catalogue` (the attractors found from a set of starts), with their CF metadata."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ...core.metadata import describe
from ..classify import EXPONENT_TOL, PERIOD_TOL
from .matching import GRID_CELLS, MATCH_TOL, OVERLAP

#: long_name, units of the variables the catalogue and the basins write (CF)
VARIABLES = {
    "x0": ("start position x(tau_0)", "1"),
    "v0": ("start velocity x'(tau_0) (= x_v: stuck on the belt)", "1"),
    "t0": ("start time tau_0", "1"),
    "attractor": ("attractor label (index into the catalogue attribute)", "1"),
    "convergence": ("breakaways before the start is on its attractor (-1 unresolved)", "1"),
}

@dataclass(frozen=True, repr=False)
class Attractor:
    """One attractor of the map at a parameter point.

    kind : one of KINDS;  period : map period p (breakaways per cycle; 0 if not periodic);
    signature : the motions in order over one cycle from its first breakaway, named as a
        periodic orbit of H names them (the same walk of the engine: .signature), e.g.
        ("slip-", "stick") or ("slip-", "reversal", "slip+", "stick") ("slip+" / "slip-":
        x' > x_v / x' < x_v; "reversal": the slip turns at belt speed without a stick);
        non-periodic: the slip directions its breakaways take;
        permanent slip: ("slip+",) or ("slip-",); permanent stick: ("stick",); a
        slip-only orbit with reversals: its stroboscopic orbit's segments from its first
        reversal, e.g. ("slip-", "reversal", "slip+", "reversal", "slip-");
    orbit : breakaway phases phi (eq. 16): the cycle in time order from its smallest phase
        (periodic), the representative tail (non-periodic), empty (slip, stick); for a
        slip-only orbit with reversals, the phases of its reversals (sorted);
    x, direction : breakaway (reversal) positions (eq. 19) and slip directions after them;
    share : fraction of all starts that end on it;
    exponent : Lyapunov exponent of H per iterate (eq. 21): (1/p) sum ln|H'| over the cycle
        (periodic), over the tail (non-periodic), nan (slip, stick); for a slip-only orbit
        with reversals, which has no H, that of the stroboscopic map per forcing period:
        ln max |Floquet multiplier| / forcing_periods (negative: it attracts);
    forcing_periods : the cycle's length in forcing periods T = 2 pi N / eta (0 if none);
    start : (x0, v0, t0) of the first start (canonical order) that found it;
    label : its index in the catalogue.
    """
    kind: str
    period: int
    signature: tuple
    orbit: np.ndarray
    x: np.ndarray
    direction: np.ndarray
    share: float
    exponent: float
    forcing_periods: int
    start: tuple
    label: int = -1

    @property
    def name(self) -> str:
        """Short name: kind, slip directions (+ x' > x_v, - x' < x_v) and smallest phase,
        e.g. 'period-1 (-) phi=0.905'."""
        dirs = "".join("+" if d > 0 else "-" for d in self.direction)
        if self.kind == "periodic":
            return f"period-{self.period} ({dirs}) phi={self.orbit.min():.3f}"
        if self.kind == "permanent slip" and "reversal" in self.signature:
            return (f"permanent slip (reversing, {self.forcing_periods} T) "
                    f"phi={self.orbit.min():.3f}")
        if self.kind == "permanent slip":
            return f"permanent slip ({self.signature[0][-1]})"
        if self.kind == "permanent stick":
            return self.kind
        signs = "".join("+" if s == "slip+" else "-" for s in self.signature)
        return f"{self.kind} ({signs}) phi>={self.orbit.min():.3f}"

    def __repr__(self) -> str:
        return (f"Attractor({self.label}: {self.name}, share={self.share:.3g}, "
                f"exponent={self.exponent:.4g})")

    def to_dict(self) -> dict:
        """Plain JSON-serialisable record."""
        return {"label": self.label, "name": self.name, "kind": self.kind,
                "period": self.period, "signature": list(self.signature),
                "orbit": self.orbit.tolist(), "x": self.x.tolist(),
                "direction": self.direction.astype(int).tolist(), "share": self.share,
                "exponent": None if not np.isfinite(self.exponent) else self.exponent,
                "forcing_periods": self.forcing_periods, "start": list(self.start)}


@dataclass(frozen=True, repr=False)
class Catalogue(Sequence):
    """The attractors found from a set of starts (a sequence of :class:`Attractor`).

    labels : (m,) attractor label of each start, in the order given (-1: unresolved);
    convergence : (m,) breakaways before each start is on its attractor (-1: unresolved);
    starts : (m, 3) the starts (x0, v0, t0) (v0 = x_v: stuck on the belt);
    (all three None for a basin's catalogue: its Dataset holds them on the grid)
    unresolved : fraction of starts that reached no identified attractor;
    settings : how it was computed (n, transient, tolerances, oscillator parameters).
    """
    attractors: tuple
    labels: np.ndarray | None
    convergence: np.ndarray | None
    starts: np.ndarray | None
    unresolved: float
    settings: dict = field(default_factory=dict)

    def __getitem__(self, i):
        return self.attractors[i]

    def __len__(self) -> int:
        return len(self.attractors)

    def __repr__(self) -> str:
        starts = "" if self.labels is None else f" from {len(self.labels)} starts"
        lines = [f"Catalogue({len(self)} attractors{starts}, unresolved {self.unresolved:.3g})"]
        lines += [f"  {a!r}" for a in self.attractors]
        return "\n".join(lines)

    def to_json(self) -> str:
        """The attractors (not the per-start arrays) as JSON (a NetCDF attribute)."""
        return json.dumps({"attractors": [a.to_dict() for a in self.attractors],
                           "unresolved": self.unresolved, "settings": self.settings})

    def netcdf_attrs(self) -> dict:
        """NetCDF-safe attributes: the catalogue (JSON), settings, oscillator parameters."""
        out = {"catalogue": self.to_json(), "n_attractors": len(self),
               "unresolved": self.unresolved}
        out.update({k: v for k, v in self.settings.items() if k != "oscillator"})
        out.update({k: np.asarray(v, dtype=float) if isinstance(v, list) else v
                    for k, v in self.settings["oscillator"].items()})
        return out

    def flag_attrs(self) -> dict:
        """CF attributes of a label variable: flag_values -1.. and the attractors' names."""
        return {"flag_values": np.arange(-1, len(self), dtype=np.int32),
                "flag_meanings": " ".join(["unresolved"] + [a.name.replace(" ", "_")
                                                            for a in self])}

    def to_dataset(self):
        """xarray.Dataset on a ``start`` dimension: x0, v0, t0, attractor, convergence."""
        import xarray as xr  # here: `import stickslip` stays light
        x0, v0, t0 = self.starts.T
        ds = xr.Dataset({"x0": ("start", x0), "v0": ("start", v0), "t0": ("start", t0),
                         "attractor": ("start", self.labels.astype(np.int32), self.flag_attrs()),
                         "convergence": ("start", self.convergence.astype(np.int32))})
        return described(ds, "stickslip attractors at one parameter point", self.netcdf_attrs())


def described(ds, title, attrs):
    """ds with CF attributes: VARIABLES' long_name and units, title, source, references."""
    for name, (long_name, units) in VARIABLES.items():
        if name in ds.variables:
            ds[name].attrs.update(long_name=long_name, units=units)
    return describe(ds, title, **attrs)


def settings(osc, n, transient, max_period) -> dict:
    """How a catalogue was made, JSON-serialisable."""
    params = {k: (list(v) if isinstance(v, tuple) else v) for k, v in osc.params().items()}
    return {"n": n, "transient": transient, "max_period": max_period,
            "period_tol": PERIOD_TOL, "exponent_tol": EXPONENT_TOL, "match_tol": MATCH_TOL,
            "grid_cells": GRID_CELLS, "overlap": OVERLAP, "oscillator": params}

