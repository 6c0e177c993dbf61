"""Basins of attraction over a plane of starts (issue 13).

A plane through the start space (x0, v0, t0) is spanned by two of them, the third fixed:
(x0, v0) at a given t0, (x0, t0) stuck on the belt (v0 = None: v0 = x_v), or any other pair.
Every grid start runs transient + n breakaways through the batch kernel (one parameter row
repeated, all cores, in batches of bounded memory); an :class:`.attractors.AttractorMapper`
maps its tail to an attractor (the grid's C order is the canonical order), and the
catalogue is sorted canonically at the end.  The labels are held in memory (8 bytes a
start) or, with ``store=``, written to a Zarr store as the batches finish and renumbered
there strip by strip, so that memory stays flat in the number of starts; such a store
resumes after an interruption as a sweep does (:class:`_Store`, :mod:`stickslip.core.progress`).
A grid beyond the size limits is refused before any work (attractors.check_size).
Fractality of the labels (read by strips): :mod:`.fractality`.
"""

from __future__ import annotations

import json
import os
import warnings

import numpy as np

from ..core import _runner as R
from ..core.metadata import STUCK
from ..core.progress import PROGRESS, create_done, done_array, done_marks, spec_differences
from ..core.model import Oscillator, _real
from ..core.periods import MAX_PERIOD
from ..core.system import System
from .attractors import AttractorMapper, Labels, check_run, check_size, described
from .attractors.system import system_basins
from .fractality import DAZA_BOX, fractality
from .system_parameters import check_system_record, system_difference

__all__ = ["basins", "catalogue_of"]

_NAMES = ("x0", "v0", "t0")
# memory a grid start costs in memory: its label and convergence time (8 bytes), the
# renumbered labels (4) and the copies the file writer makes of both (8), rounded up
BYTES_PER_CELL = 24


def _axis(name, values) -> np.ndarray:
    arr = np.asarray(values)
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array of start values (or a number "
                         f"for the fixed coordinate); got shape {arr.shape}")
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{name} must hold real numbers; got dtype {arr.dtype}")
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite; entry {int(np.argmin(np.isfinite(arr)))} "
                         f"is {arr[np.argmin(np.isfinite(arr))]!r}")
    if arr.size > 1 and not np.all(np.diff(arr) > 0):
        raise ValueError(f"{name} must be strictly increasing")
    return arr


def plane(x0, v0, t0):
    """(axis names, axis values, fixed {name: value}) of a start plane; ValueError if it is
    not a plane: exactly two of x0, v0, t0 must be 1-D arrays, the third a number (v0 may
    be None: stuck on the belt, v0 = x_v)."""
    given = {"x0": x0, "v0": v0, "t0": t0}
    axes = [k for k, v in given.items() if v is not None and np.ndim(v) > 0]
    if len(axes) != 2:
        raise ValueError(
            "plane: exactly two of x0, v0, t0 must be 1-D arrays (the axes) and the third a "
            "number, e.g. x0=np.linspace(-6, 6, 200), v0=np.linspace(-5, 7, 200), t0=0.0, or "
            f"x0=..., t0=..., v0=None (stuck on the belt); got axes {axes or 'none'}")
    fixed = {}
    for k, v in given.items():
        if k in axes:
            continue
        if k == "v0" and v is None:
            fixed[k] = None
        else:
            fixed[k] = _real(k, v.item() if isinstance(v, np.generic) else v)
    values = [_axis(k, given[k]) for k in axes]
    return tuple(axes), tuple(values), fixed


def _grid_starts(osc, axes, values, fixed):
    """starts_of(lo, hi): the grid's starts lo..hi-1 (C order, first axis slowest) as
    (x0, v0, t0) rows."""
    shape = tuple(len(v) for v in values)

    def starts_of(lo, hi):
        i, j = np.unravel_index(np.arange(lo, hi), shape)
        cols = {axes[0]: values[0][i], axes[1]: values[1][j]}
        for k, v in fixed.items():
            cols[k] = np.full(hi - lo, osc.xv if v is None else v)
        return np.stack([cols[k] for k in _NAMES], axis=1)
    return starts_of


def basins(osc: Oscillator, x0, v0=None, t0=0.0, n: int = 200, transient: int = 300,
           max_period: int = MAX_PERIOD, box: int = DAZA_BOX, store=None,
           progress: bool | None = None, *, coordinates=None, base=None):
    """Basins of attraction of the map over a plane of starts.

    For a :class:`~stickslip.System`: the basins of its stroboscopic map over the plane
    of two start coordinates ``coordinates``, e.g. ("q0[0]", "v0[1]"), whose values are
    x0 and v0 (both axes), the other coordinates from base = (q0, v0) (default: q0 = 0, stuck
    on the belts), at t0; n, transient in forcing periods (:func:`.attractors.system.
    system_basins`); store= and progress= as below (batches of 16 starts; the labels
    are numbered in the order the attractors are found, and the Dataset is in memory).

    Parameters
    ----------
    osc : Oscillator
    x0, v0, t0 : two 1-D strictly increasing arrays (the plane's axes) and one number (the
        fixed coordinate); v0=None (the default) is the belt speed: starts stuck on the belt,
        so ``basins(osc, x0=..., t0=...)`` is the (x0, t0) plane on the belt.
    n : int >= 3
        Breakaways of each tail (classified and matched, :mod:`.attractors`).  Chaotic
        attractors need long tails (n >= 1000) to be told from unresolved motion
        (classify: A > 3 x its error).
    transient : int >= 0
        Breakaways before the tail (they give the convergence time).
    max_period : longest map period looked for.
    box : int >= 1
        Box side in grid cells for the basin entropy (Daza et al. 2016 use 5).
    store : path, optional
        A Zarr store: the labels are written to it as the batches finish (memory flat in
        the number of starts), and the Dataset returned reads it lazily.  The same call
        on a store left by an interrupted run resumes it (its finished batches are kept;
        the labels are those of an uninterrupted run); a store made with other settings
        is refused.  None: in memory (8 bytes a start).
    progress : progress bar (default: when stderr is a terminal and the grid is large).

    Returns
    -------
    xarray.Dataset on the two axes with
        attractor     label of each start's attractor (index into the catalogue; -1
                      unresolved), CF flag_values / flag_meanings naming each;
        convergence   breakaways before the start is on its attractor (-1 unresolved);
    attrs: ``catalogue`` (JSON: every attractor, see :func:`catalogue_of`), ``unresolved``,
    the basin entropy S_b, the boundary basin entropy S_bb, the box and the uncertainty
    exponent alpha (:mod:`.fractality`; when the grid holds at least one box), the fixed
    start coordinate, the settings and every oscillator parameter.  Besides the labels,
    memory holds the orbits of two kernel batches (attractors.tails.BATCH_BYTES, 64 MiB).
    """
    if isinstance(osc, System):
        if coordinates is None or v0 is None:
            raise ValueError("coordinates: a System's basins need coordinates=(two start "
                             "coordinates, e.g. ('q0[0]', 'v0[1]')) with x0 and v0 their "
                             "values")
        sink_of = None if store is None else (
            lambda dims, axes, spec: _Store(store, dims, axes, {"system_basins": 1, **spec}))
        return system_basins(osc, coordinates, x0, v0, base, n, transient, max_period, t0,
                             box, sink_of, progress)
    if coordinates is not None or base is not None:
        raise ValueError("coordinates and base are for a System; an Oscillator's plane is "
                         "(x0, v0) or (x0, t0)")
    osc = R.check_oscillator(osc)
    axes, values, fixed = plane(x0, v0, t0)
    n, transient, max_period = check_run(n, transient, max_period)
    box = R.check_count("box", box)
    shape = tuple(len(v) for v in values)
    m = int(np.prod(shape))
    _check_size(axes, shape, n, transient, store)
    mapper = AttractorMapper(osc, n, transient, max_period)
    spec = {**mapper.settings, **{k: STUCK if v is None else v for k, v in fixed.items()}}
    sink = _InMemory(axes, values) if store is None else _Store(store, axes, values, spec)
    mapper.map_batches(_grid_starts(osc, axes, values, fixed), m, sink, progress, "basins")
    cat, new = mapper.finish()
    sink.relabel(new)
    attrs = {k: STUCK if v is None else v for k, v in fixed.items()}
    attrs.update(cat.netcdf_attrs())
    if min(shape) >= box:
        fr = fractality(sink.grid, box=box)
        attrs.update(basin_entropy=fr.basin_entropy, boundary_basin_entropy=fr.boundary_entropy,
                     entropy_box=fr.box, uncertainty_exponent=fr.uncertainty_exponent)
    return sink.dataset(cat, f"stickslip basins of attraction over ({axes[0]}, {axes[1]})",
                        attrs)


def _check_size(axes, shape, n, transient, store) -> None:
    """Refuse up front a grid beyond the size limits (attractors.check_size): without a
    store BYTES_PER_CELL a start is held (then the hint to stream), with one none."""
    check_size(int(np.prod(shape)), n, transient,
               option=f"the grid of starts ({axes[0]} x {axes[1]}: {shape[0]} x {shape[1]}, "
                      "--grid)",
               per_start=0 if store is not None else BYTES_PER_CELL,
               hint="" if store is not None else
               "stream the labels to disk with store= (--store STORE.zarr): memory then "
               "stays flat in the number of starts")


class _InMemory(Labels):
    """The grid's labels in memory; the Dataset holds them."""

    def __init__(self, axes, values):
        self.axes, self.values = axes, values
        self.shape = tuple(len(v) for v in values)
        super().__init__(int(np.prod(self.shape)))

    @property
    def grid(self) -> np.ndarray:
        return self.labels.reshape(self.shape)

    def dataset(self, cat, title, attrs):
        import xarray as xr      # here: `import stickslip` stays light
        ds = xr.Dataset({"attractor": (self.axes, self.grid, cat.flag_attrs()),
                         "convergence": (self.axes, self.convergence.reshape(self.shape))},
                        coords=dict(zip(self.axes, self.values)))
        return described(ds, title, attrs)


class _Store:
    """The grid's labels in a Zarr store, written as batches finish and resumable: a
    batch's provisional labels (``_progress/provisional``) and convergence times are
    written first, then the attractors collected so far (``_progress`` attribute
    ``entries``), then the batch's mark in ``_progress/done`` (core.progress, as a sweep
    marks its chunks).  A batch covers a flat range of the C-order grid (whole rows where
    it can, parts of rows at its ends).  At the end the final labels are written into
    ``attractor`` strip by strip from the provisional ones (again harmless: a resume after
    a kill there writes the same).  The same call on an interrupted store computes only the
    unmarked batches, from the attractors collected before them, so its labels are those
    of an uninterrupted run; a store made with other settings is refused."""

    STRIP_CELLS = 2**22
    FORMAT = 1

    def __init__(self, path, axes, values, spec):
        import zarr
        if not isinstance(path, (str, os.PathLike)):
            raise ValueError(f"store must be a path (a Zarr store) or None; got {path!r}")
        self.path = os.fspath(path)
        self.axes, self.values = axes, values
        self.shape = tuple(len(v) for v in values)
        self.spec = json.loads(json.dumps({"stickslip_basins": self.FORMAT,
                                           "axes": list(axes), **spec}))
        try:
            self.group = zarr.open_group(self.path, mode="r+")
        except FileNotFoundError:
            self.group = None
        except (FileExistsError, NotADirectoryError):     # a file at the store's path
            raise self._refused("exists and is not a Zarr store") from None
        except OSError as e:           # e.g. /proc/b.zarr: no folder may be made there
            raise ValueError(f"store {self.path!r} cannot be opened ({e.strerror or e}): "
                             "choose a place you can write to") from None
        if self.group is None:
            self._create(zarr)
        else:
            self._check()
        self.arrays = {name: self.group[name] for name in ("attractor", "convergence")}
        self.provisional = self.group[f"{PROGRESS}/provisional"]

    def _refused(self, why) -> ValueError:
        return ValueError(f"store {self.path!r} {why}: choose another store, or remove it")

    def _create(self, zarr):
        try:
            self.group = zarr.open_group(self.path, mode="w-")
        except OSError as e:
            raise ValueError(f"store {self.path!r} cannot be created ({e.strerror or e}): "
                             "choose a place you can write to") from None
        for a, v in zip(self.axes, self.values):
            self.group.create_array(a, shape=v.shape, dtype=v.dtype, chunks=v.shape,
                                    dimension_names=[a])[:] = v
        rows = max(1, self.STRIP_CELLS // self.shape[1])
        chunks = (min(rows, self.shape[0]), self.shape[1])
        for name in ("attractor", "convergence"):
            self.group.create_array(name, shape=self.shape, dtype="i4", chunks=chunks,
                                    fill_value=-1, dimension_names=list(self.axes))
        # the bookkeeping last: a store without its spec is incomplete
        create_done(self.group, (0,), ["batch"], "bookkeeping of stickslip.basins: done = 1 "
                    "where a batch of starts is written whole (its labels first, the "
                    "attractors so far next, this mark last); not data")
        self.group[PROGRESS].create_array("provisional", shape=self.shape, dtype="i4",
                                          chunks=chunks, fill_value=-1,
                                          dimension_names=list(self.axes))
        self.group[PROGRESS].attrs.update(spec=self.spec)

    def _check(self):
        """A store to resume: complete, and made with this call's spec and axes."""
        if PROGRESS not in self.group or "spec" not in self.group[PROGRESS].attrs:
            raise self._refused("exists but is not a complete stickslip basins store "
                                "(another program's data, or interrupted while being made)")
        have = dict(self.group[PROGRESS].attrs["spec"])
        if "system" in self.spec:              # a System's basins: its record's format
            check_system_record(self.path, have.get("system"), self.spec["system"])
        diff = [system_difference(have[k], self.spec[k]) if k == "system" else
                f"{k}={have.get(k)!r} there, {self.spec.get(k)!r} here"
                for k in spec_differences(have, self.spec)]
        diff += [f"the {a} values differ" for a, v in zip(self.axes, self.values)
                 if a not in self.group or not (self.group[a].shape == v.shape and
                                                np.array_equal(self.group[a][...], v))]
        if diff:
            raise ValueError(f"store {self.path!r} was made with other parameters ("
                             + "; ".join(diff) + "): use another store, or remove it to "
                             "start over")

    def resume(self, batches, per_batch):
        """(first batch to compute, the mapper's records of the catalogue before it): the
        marks of a resumed store, or none (a new one: its mark array is sized here)."""
        done = done_array(self.group)
        if done.shape == (0,):
            done.resize((batches,))
            self.group[PROGRESS].attrs.update(per_batch=per_batch)
        if done.shape != (batches,) or self.group[PROGRESS].attrs["per_batch"] != per_batch:
            raise self._refused("was made in other batches of starts (another stickslip "
                                "version or batch size)")
        first = int(np.argmin(np.append(done[...], 0)))      # marked in order: a prefix
        if first == 0:
            return 0, None
        return first, self.group[PROGRESS].attrs["entries"]

    def done(self, k, mapper):
        self.group[PROGRESS].attrs.update(entries=mapper.records())
        done_array(self.group)[k] = 1                  # last: marks the batch as finished

    @property
    def grid(self):
        return self.arrays["attractor"]

    def write(self, lo, hi, labels, conv):
        ny = self.shape[1]
        pos = lo
        while pos < hi:                      # each pass writes at least one start
            r, c = divmod(pos, ny)
            if c == 0 and hi - pos >= ny:
                end = pos + (hi - pos) // ny * ny
                where = slice(r, end // ny), slice(None)
                part = (hi - pos) // ny, ny
            else:
                end = min(hi, (r + 1) * ny)
                where = r, slice(c, c + end - pos)
                part = (end - pos,)
            self.provisional[where] = labels[pos - lo:end - lo].reshape(part)
            self.arrays["convergence"][where] = conv[pos - lo:end - lo].reshape(part)
            pos = end

    def relabel(self, new):
        lab = self.arrays["attractor"]
        step = lab.chunks[0]
        for a in range(0, self.shape[0], step):
            lab[a:a + step] = new[self.provisional[a:a + step]]

    def dataset(self, cat, title, attrs):
        import xarray as xr
        import zarr
        meta = described(xr.Dataset({"attractor": (self.axes, np.zeros((1, 1), np.int32)),
                                     "convergence": (self.axes, np.zeros((1, 1), np.int32))},
                                    coords={a: [0.0] for a in self.axes}), title, attrs)
        for name in meta.variables:
            extra = cat.flag_attrs() if name == "attractor" else {}
            self.group[name].attrs.update(_json_safe({**meta[name].attrs, **extra}))
        self.group.attrs.update(_json_safe(meta.attrs))
        with warnings.catch_warnings():   # "consolidated metadata is not in the v3 spec"
            warnings.simplefilter("ignore")
            zarr.consolidate_metadata(self.group.store)
        return xr.open_zarr(self.path, consolidated=True)


def batches_kept(store) -> str | None:
    """'k/N batches of starts' that a basins store holds, or None where there is no
    readable basins store at that path (an interrupted run's message)."""
    import zarr
    try:
        group = zarr.open_group(os.fspath(store), mode="r")
        marks = done_marks(group)
    except (OSError, KeyError, ValueError):
        return None
    return f"{int(marks.sum())}/{marks.size} batches of starts"


def _json_safe(attrs: dict) -> dict:
    """Attributes as JSON values (numpy arrays and scalars to lists and Python numbers)."""
    return {k: v.tolist() if isinstance(v, (np.ndarray, np.generic)) else v
            for k, v in attrs.items()}


def catalogue_of(ds) -> list[dict]:
    """The attractors of a basins Dataset (its ``catalogue`` attribute) as dicts."""
    return json.loads(ds.attrs["catalogue"])["attractors"]
