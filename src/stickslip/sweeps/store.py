"""The Zarr store of a sweep: created with every fixed setting, checked against the plan when
resumed, written chunk by chunk (data first, the chunk's ``done`` mark last), read back as
an xarray Dataset.

Layout.  The root group holds the grid axes and the variables, each with CF ``long_name``
and ``units`` (:mod:`stickslip.core.metadata`), and as attributes every setting (the spec
a resumed run is checked against) plus title, source and references.  ``motion`` is stored
as its label strings (Zarr "string"; "" where not computed), and ``sweep()`` and
``open_sweep`` return the same labels (numpy strings, ``MOTION_DTYPE``).  The bookkeeping
-- one ``done`` mark per chunk -- lives in the subgroup ``_progress`` (``_progress/done``,
dims ``chunk_<axis>``), which ``xarray.open_zarr`` does not show.  Stores made before this
layout (``done`` and an int8 ``motion`` at the root) are read and resumed as they are.
"""

from __future__ import annotations

import dataclasses
import os
import warnings

import numpy as np

from .._version import __version__
from ..analysis.classify import MOTIONS
from ..core.metadata import REFERENCES, variable_attrs
from ..core.progress import PROGRESS, create_done, done_array, done_marks, spec_differences
from .plan import _DTYPES, _FILL, MULTISTART_ATTRS, _check_chunks, _need, _Plan


#: attributes that describe a store but do not make its numbers (not checked on resume)
_DESCRIPTIVE = ("stickslip_version", "title", "source", "references")
#: settings the user never gives: checked on resume, but a refusal names only what the user
#: can change (s_cap follows from eta and N, which are named themselves)
_INTERNAL = ("s_cap", "period_tol", "exponent_tol", "stickslip_sweep")


def _stored(array, values: np.ndarray) -> np.ndarray:
    """A chunk's motion codes as the store keeps them: label strings (an int8 array in a
    store made before the string layout)."""
    return values if array.dtype.kind in "iu" else _decode_motion(values)


def _write_chunk(group, plan: _Plan, block, result: dict) -> None:
    sl = plan.slices(block)
    for v in plan.variables:
        group[v][sl] = _stored(group[v], result[v]) if v == "motion" else result[v]
    done_array(group)[tuple(block)] = 1           # last: marks the chunk as finished


def _open_group(plan: _Plan, mode: str):
    zarr = _need("zarr")
    return zarr.open_group(plan.url, mode=mode, storage_options=plan.storage_options)


def _not_a_store(plan: _Plan) -> ValueError:
    return ValueError(f"store {plan.url!r} exists and is not a Zarr store (a file, or a "
                      "folder of other data): choose another store name, or remove it")


def _create_store(plan: _Plan):
    zarr = _need("zarr")
    try:
        group = zarr.open_group(plan.url, mode="w-", storage_options=plan.storage_options)
    except FileExistsError:            # zarr: "Cannot create '' with mode 'w-'"
        raise _not_a_store(plan) from None
    for dim, vals in zip(plan.dims, plan.values):
        a = group.create_array(dim, shape=vals.shape, dtype=vals.dtype, chunks=vals.shape,
                               dimension_names=[dim], attributes=variable_attrs(dim))
        a[:] = vals
    for v in plan.variables:
        text = v == "motion"
        group.create_array(v, shape=plan.shape, dtype=str if text else _DTYPES[v],
                           chunks=plan.chunks, fill_value="" if text else _FILL[v],
                           dimension_names=list(plan.dims),
                           attributes=variable_attrs(v) or MULTISTART_ATTRS[v])
    create_done(group, plan.nblocks, [f"chunk_{k}" for k in plan.dims],
                "bookkeeping of stickslip.sweep: done = 1 where a chunk is written whole "
                "(its data first, this mark last); not data")
    # written last: a store without these attributes is incomplete
    group.attrs.update(plan.spec(), **_description(plan.dims), stickslip_version=__version__)
    with warnings.catch_warnings():   # "consolidated metadata is not in the v3 spec": fine
        warnings.simplefilter("ignore")
        zarr.consolidate_metadata(group.store)
    return group


def _check_store(group, plan: _Plan) -> None:
    have = dict(group.attrs)
    if "stickslip_sweep" not in have:
        raise ValueError(f"store {plan.url!r} exists but is not a complete stickslip sweep "
                         "store (another program's data, or interrupted while being created): "
                         "remove it or choose another store")
    want = plan.spec()
    differ = spec_differences(have, want, _DESCRIPTIVE)
    diff = [f"{k}={have.get(k)!r} there, {want.get(k)!r} here" for k in differ
            if k not in _INTERNAL]
    for dim, vals in zip(plan.dims, plan.values):
        if dim not in group or not (group[dim].shape == vals.shape
                                    and np.array_equal(group[dim][...], vals)):
            diff.append(f"the {dim} values differ")
    if diff:
        raise ValueError(f"store {plan.url!r} was made with other parameters ("
                         + "; ".join(diff) + "): use another store, or remove it to start over")
    if differ:
        raise ValueError(f"store {plan.url!r} was made by stickslip "
                         f"{have.get('stickslip_version', '(unknown version)')} with other "
                         "internal settings (event search horizon or tolerances): use another "
                         "store, or remove it to start over")


def _prepare_store(plan: _Plan, chunks_given: bool):
    """Open the store to resume it (checked against the plan), or create it."""
    zarr = _need("zarr")
    try:
        group = zarr.open_group(plan.url, mode="r+", storage_options=plan.storage_options)
    except FileNotFoundError:
        return plan, _create_store(plan)
    except FileExistsError:            # a file at the store's path
        raise _not_a_store(plan) from None
    if not chunks_given and "chunks" in group.attrs:     # resume with the store's chunks
        plan = dataclasses.replace(plan, chunks=_check_chunks(group.attrs["chunks"], plan.shape))
    _check_store(group, plan)
    return plan, group


def _description(dims, version: str = __version__) -> dict:
    """title, source and references of a store (CF), besides its spec."""
    return {"title": f"stickslip sweep: the stick-to-slip map H over {' x '.join(dims)}",
            "source": f"stickslip {version}", "references": REFERENCES}


MOTION_DTYPE = "<U15"            # the motion labels in a Dataset


def _decode_motion(codes):
    return np.asarray(MOTIONS + ("",))[codes]     # -1 (not computed) -> ""


def _fixed_width(labels):
    return labels.astype(MOTION_DTYPE)


def _store_kind(zarr, url, storage_options) -> str | None:
    """What the Zarr group at ``url`` holds: "system" (a System's sweep, ``sweeps.system``,
    read as well), "basins" (``basins(store=)``), "other", or None where no group opens
    (open_sweep's own reading then names the reason)."""
    try:
        group = zarr.open_group(url, mode="r", storage_options=storage_options)
    except Exception:
        return None
    if "stickslip_system_sweep" in group.attrs:
        return "system"
    if PROGRESS in group and "stickslip_basins" in group[PROGRESS].attrs.get("spec", {}):
        return "basins"
    return "other"


def open_sweep(store, storage_options: dict | None = None):
    """The Dataset of a sweep store (an Oscillator's, or a System's: ``open_system_sweep``),
    lazily (dask) read: grid axes as coordinates, fixed
    parameters and settings as attributes, ``motion`` as its labels ("" where not
    computed), CF long_name / units on every variable; chunks_done / chunks_total counted
    from the store's bookkeeping (which the Dataset does not show)."""
    xr = _need("xarray")
    zarr = _need("zarr")
    url = os.fspath(store)
    kind = _store_kind(zarr, url, storage_options)
    if kind == "system":                       # its own reader (not consolidated)
        from .system import open_system_sweep
        return open_system_sweep(url)
    if kind == "basins":
        raise ValueError(f"store {url!r} is a basins store, not a sweep store: read it with "
                         f"xarray.open_zarr({url!r}, consolidated=False)")
    try:
        ds = xr.open_zarr(url, consolidated=True, storage_options=storage_options)
        group = zarr.open_group(url, mode="r", storage_options=storage_options)
    except (FileNotFoundError, KeyError, ValueError) as e:
        raise ValueError(f"store {url!r} cannot be read as a Zarr store: {e}") from None
    if "stickslip_sweep" not in ds.attrs or not (PROGRESS in group or "done" in group):
        raise ValueError(f"store {url!r} is not a stickslip sweep store")
    done = done_marks(group)
    if "done" in ds:                           # a store made before the _progress subgroup
        ds = ds.drop_vars("done")
    motion = ds["motion"]            # as fixed-width numpy strings (Zarr's come variable-width)
    as_text = _decode_motion if motion.dtype.kind in "iu" else _fixed_width   # int8: old store
    ds["motion"] = motion.copy(data=motion.data.map_blocks(as_text, dtype=MOTION_DTYPE))
    if motion.dtype.kind in "iu":
        ds["motion"].attrs = {}
    for name in ds.variables:
        ds[name].attrs = {**variable_attrs(str(name)), **ds[name].attrs}
    made_by = ds.attrs.get("stickslip_version", __version__)
    for key, value in _description(ds["motion"].dims, made_by).items():
        ds.attrs.setdefault(key, value)
    ds.attrs["chunks_done"] = int(done.sum())
    ds.attrs["chunks_total"] = int(done.size)
    return ds
