"""The Zarr store of a sweep: created with every fixed setting, checked against the plan when
resumed, written chunk by chunk (data first, the chunk's ``done`` mark last), read back as
an xarray Dataset."""

from __future__ import annotations

import dataclasses
import os
import warnings

import numpy as np

from .._version import __version__
from ..analysis.classify import MOTIONS
from .plan import _DTYPES, _FILL, VARIABLES, _check_chunks, _need, _Plan


def _write_chunk(group, plan: _Plan, block, result: dict) -> None:
    sl = plan.slices(block)
    for v in VARIABLES:
        group[v][sl] = result[v]
    group["done"][tuple(block)] = 1          # last: marks the chunk as finished


def _open_group(plan: _Plan, mode: str):
    zarr = _need("zarr")
    return zarr.open_group(plan.url, mode=mode, storage_options=plan.storage_options)


def _create_store(plan: _Plan):
    zarr = _need("zarr")
    group = zarr.open_group(plan.url, mode="w-", storage_options=plan.storage_options)
    for dim, vals in zip(plan.dims, plan.values):
        a = group.create_array(dim, shape=vals.shape, dtype=vals.dtype, chunks=vals.shape,
                               dimension_names=[dim])
        a[:] = vals
    for v in VARIABLES:
        a = group.create_array(v, shape=plan.shape, dtype=_DTYPES[v], chunks=plan.chunks,
                               fill_value=_FILL[v], dimension_names=list(plan.dims))
        if v == "motion":
            a.attrs.update(flag_values=list(range(len(MOTIONS))),
                           flag_meanings=" ".join(m.replace(" ", "_") for m in MOTIONS),
                           comment="-1: not computed")
    group.create_array("done", shape=plan.nblocks, dtype="u1", chunks=(1,) * len(plan.shape),
                       fill_value=0, dimension_names=[f"chunk_{k}" for k in plan.dims])
    # written last: a store without these attributes is incomplete
    group.attrs.update(plan.spec(), stickslip_version=__version__)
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
    diff = [f"{k}={have.get(k)!r} there, {want.get(k)!r} here"
            for k in sorted(set(want) | set(have)) if k != "stickslip_version"
            and have.get(k) != want.get(k)]
    for dim, vals in zip(plan.dims, plan.values):
        if dim not in group or not (group[dim].shape == vals.shape
                                    and np.array_equal(group[dim][...], vals)):
            diff.append(f"the {dim} values differ")
    if diff:
        raise ValueError(f"store {plan.url!r} was made with other parameters ("
                         + "; ".join(diff) + "): use another store, or remove it to start over")


def _prepare_store(plan: _Plan, chunks_given: bool):
    """Open the store to resume it (checked against the plan), or create it."""
    zarr = _need("zarr")
    try:
        group = zarr.open_group(plan.url, mode="r+", storage_options=plan.storage_options)
    except FileNotFoundError:
        return plan, _create_store(plan)
    if not chunks_given and "chunks" in group.attrs:     # resume with the store's chunks
        plan = dataclasses.replace(plan, chunks=_check_chunks(group.attrs["chunks"], plan.shape))
    _check_store(group, plan)
    return plan, group


def _decode_motion(codes):
    return np.asarray(MOTIONS + ("",))[codes]     # -1 (not computed) -> ""


def open_sweep(store, storage_options: dict | None = None):
    """The Dataset of a sweep store, lazily (dask) read: grid axes as coordinates, fixed
    parameters as attributes, ``motion`` decoded to its labels ("" where not computed)."""
    xr = _need("xarray")
    try:
        ds = xr.open_zarr(os.fspath(store), consolidated=True, storage_options=storage_options)
    except (FileNotFoundError, KeyError, ValueError) as e:
        raise ValueError(f"store {os.fspath(store)!r} cannot be read as a Zarr store: "
                         f"{e}") from None
    if "stickslip_sweep" not in ds.attrs or "done" not in ds:
        raise ValueError(f"store {os.fspath(store)!r} is not a stickslip sweep store")
    done = ds["done"].values
    ds = ds.drop_vars("done")
    codes = ds["motion"]
    ds["motion"] = codes.copy(data=codes.data.map_blocks(_decode_motion, dtype="<U15"))
    ds["motion"].attrs = {"long_name": "kind of motion", "values": list(MOTIONS)}
    ds.attrs["chunks_done"] = int(done.sum())
    ds.attrs["chunks_total"] = int(done.size)
    return ds
