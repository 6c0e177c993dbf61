"""Parameter sweeps of an n-DOF System (issue 22): the section map at every point of a grid
of path parameters ("forcing[0].frequency", "contacts[1].belt", ...), streamed to a
chunked Zarr store, resumable, locally or on Dask.

Per point (``analysis.system_bifurcation.point``: ``transient`` iterates of the
stroboscopic or breakaway map, then n, from one start (q0, v0, t0)) the store holds

    lyapunov        the largest Lyapunov exponent per unit time (exact Jacobians, QR);
    lyapunov_error  its convergence error;
    period          the section map's period (0: none; -1: not computed);
    motion          ``classify.classify_motion``'s label ("" where not computed).

Guarantees as the Oscillator's sweep (``sweeps.run``): a point depends on its parameters
and the fixed settings alone, so the numbers do not depend on the chunks, the workers or
an interruption; a chunk is written data first and its ``_progress/done`` mark last
(``core.progress``), so re-running the same call resumes, and a store made with other
settings is refused.
"""

from __future__ import annotations

import json
import os

import numpy as np

from .._version import __version__
from ..analysis.orbits.find import check_section
from ..analysis.orbits.system_orbit import check_forcing
from ..analysis.paths import dimension
from ..analysis.system_bifurcation import point
from ..analysis.system_parameters import (check_distinct, check_system_record, describe_system,
                                          system_difference, system_with, systems_along)
from ..core import _runner as R
from ..core.model import _real
from ..core.progress import create_done, done_array, done_marks, spec_differences
from ..core.simulate_system import _start
from .plan import _need, check_store

__all__ = ["system_sweep"]

VARIABLES = {"lyapunov": ("f8", np.nan), "lyapunov_error": ("f8", np.nan),
             "period": ("i8", -1)}
DEFAULT_CHUNK = 8


def system_sweep(system, grid: dict, n: int = 200, transient: int = 200,
                 store="map.zarr", chunks=None, client=None, *, q0=None, v0=None,
                 t0: float = 0.0, section: str = "strobe", contact: int = 0):
    """The System's section map over ``grid`` {path: 1-D values}, in the Zarr ``store``
    (a local path); returns its Dataset (read lazily).  chunks : points per axis in a
    chunk (default 8); client : a ``distributed.Client`` (its workers write their chunks:
    the store must be reachable from them) or None (here, one chunk after another)."""
    spec, systems = _plan(system, grid, n, transient, chunks, q0, v0, t0, section, contact)
    url = os.path.abspath(os.fspath(check_store(store, "a path (a local Zarr store)")))
    group = _open(url, spec)
    done = done_marks(group)
    todo = [b for b in np.ndindex(*done.shape) if not done[b]]
    if client is None:
        for b in todo:
            _write(group, spec, b, _compute(system, spec, b))
    else:
        futures = [client.submit(_chunk_task, url, system, spec, b, pure=False)
                   for b in todo]
        client.gather(futures)
    return open_system_sweep(url)


def _plan(system, grid, n, transient, chunks, q0, v0, t0, section, contact):
    """The checked settings, as the store's spec (JSON-safe), and the axes' Systems."""
    if not isinstance(grid, dict) or not grid:
        raise ValueError("grid must be a non-empty dict {parameter path: 1-D values}")
    n = R.check_count("n", n, lo=3)
    transient = R.check_count("transient", transient, lo=0)
    section = check_section(section)
    contact = R.check_count("contact", contact, lo=0, hi=len(system.contacts) - 1)
    t0 = _real("t0", t0)
    q, v = _start(system, q0, v0)
    check_distinct(system, grid)
    systems = {}
    for path, values in grid.items():
        systems[path] = systems_along(system, path, values)   # every value checked
        if section == "strobe":
            for s in systems[path]:
                check_forcing(s)
    dims = [dimension(p) for p in grid]
    if len(set(dims)) < len(dims):
        raise ValueError(f"grid: the parameters must differ; got {list(grid)}")
    shape = [len(systems[p]) for p in grid]
    chunks = [DEFAULT_CHUNK] * len(shape) if chunks is None else (
        [chunks] * len(shape) if isinstance(chunks, (int, np.integer)) else list(chunks))
    if len(chunks) != len(shape) or any(isinstance(c, bool) or not isinstance(
            c, (int, np.integer)) or c < 1 for c in chunks):
        raise ValueError(f"chunks must be an integer >= 1 or one per axis; got {chunks!r}")
    spec = {"stickslip_system_sweep": 1, "paths": list(grid), "dims": dims,
            "values": [np.asarray(grid[p], float).tolist() for p in grid],
            "shape": shape, "chunks": [int(c) for c in chunks], "n": n,
            "transient": transient, "section": section, "contact": contact, "t0": t0,
            "q0": q.tolist(), "v0": v.tolist(), "system": describe_system(system)}
    return spec, systems


def _open(url, spec):
    """The store: created with the spec as its attributes, or, where it exists, checked
    against it (ValueError naming what differs)."""
    zarr = _need("zarr")
    if os.path.exists(url):
        try:
            group = zarr.open_group(url, mode="r+")
        except Exception:
            raise ValueError(f"store {url!r} exists and is not a Zarr store") from None
        have = {k: group.attrs.get(k) for k in spec}
        if "stickslip_system_sweep" not in group.attrs:
            raise ValueError(f"store {url!r} is not a System sweep store")
        check_system_record(url, have["system"], spec["system"],
                            group.attrs.get("stickslip_version"))
        diff = [system_difference(have[k], spec[k]) if k == "system" else k
                for k in spec_differences(have, json.loads(json.dumps(spec)))]
        if diff:
            raise ValueError(f"store {url!r} was made with other settings ({', '.join(diff)}"
                             f"): use another store, or the same settings to resume it")
        return group
    group = zarr.open_group(url, mode="w-")
    for dim, vals in zip(spec["dims"], spec["values"]):
        a = group.create_array(dim, shape=(len(vals),), dtype="f8",
                               dimension_names=[dim])
        a[:] = np.array(vals)
    for name, (dtype, fill) in VARIABLES.items():
        group.create_array(name, shape=tuple(spec["shape"]), dtype=dtype,
                           chunks=tuple(spec["chunks"]), fill_value=fill,
                           dimension_names=spec["dims"])
    group.create_array("motion", shape=tuple(spec["shape"]), dtype=str,
                       chunks=tuple(spec["chunks"]), fill_value="",
                       dimension_names=spec["dims"])
    nblocks = [-(-s // c) for s, c in zip(spec["shape"], spec["chunks"])]
    create_done(group, nblocks, [f"chunk_{d}" for d in spec["dims"]],
                "bookkeeping of stickslip's System sweep: done = 1 where a chunk is "
                "written whole (its data first, this mark last); not data")
    group.attrs.update(json.loads(json.dumps(spec)), stickslip_version=__version__)
    return group


def _slices(spec, block):
    return tuple(slice(b * c, min((b + 1) * c, s))
                 for b, c, s in zip(block, spec["chunks"], spec["shape"]))


def _compute(system, spec, block) -> dict:
    """Every point of one chunk (``analysis.system_bifurcation.point``)."""
    sl = _slices(spec, block)
    sizes = [s.stop - s.start for s in sl]
    out = {k: np.full(sizes, fill, dtype=dtype) for k, (dtype, fill) in VARIABLES.items()}
    out["motion"] = np.full(sizes, "", dtype=object)
    start = (np.array(spec["q0"]), np.array(spec["v0"]), spec["t0"])
    for local in np.ndindex(*sizes):
        s = system
        for path, vals, s0, k in zip(spec["paths"], spec["values"], sl, local):
            s = system_with(s, path, vals[s0.start + k])
        spec_, err, period, motion, _ = point(s, start, spec["transient"], spec["n"],
                                              spec["n"], spec["section"], spec["contact"])
        out["lyapunov"][local], out["lyapunov_error"][local] = spec_[0], err[0]
        out["period"][local], out["motion"][local] = period, motion
    return out


def _write(group, spec, block, result) -> None:
    sl = _slices(spec, block)
    for name in (*VARIABLES, "motion"):
        group[name][sl] = result[name]
    done_array(group)[tuple(block)] = 1          # last: the chunk is finished


def _chunk_task(url, system, spec, block) -> None:
    """One chunk on a Dask worker: computed and written there."""
    zarr = _need("zarr")
    group = zarr.open_group(url, mode="r+")
    _write(group, spec, block, _compute(system, spec, block))


def open_system_sweep(url):
    """The Dataset of a System sweep store (lazy), with chunks_done / chunks_total."""
    xr = _need("xarray")
    zarr = _need("zarr")
    ds = xr.open_zarr(url, consolidated=False)
    done = done_marks(zarr.open_group(url, mode="r"))
    ds.attrs.update(chunks_done=int(done.sum()), chunks_total=int(done.size))
    return ds
