"""The bookkeeping of a resumable Zarr store, shared by every writer that resumes: a sweep
(:mod:`stickslip.sweeps.store`) and the labels of a basin grid
(:mod:`stickslip.analysis.basins`).

A store holds its data at the root and, in the subgroup ``_progress`` (which
``xarray.open_zarr`` does not show), one ``done`` mark per unit of work (a sweep's chunk, a
basin grid's batch of starts).  A unit is written data first and its mark last, so a kill
in between leaves it unmarked and it is computed again on resume.  The root's attributes
hold the spec (every setting that makes the numbers what they are); a resumed run whose
spec differs is refused (:func:`spec_differences`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["PROGRESS", "create_done", "done_array", "done_marks", "spec_differences"]

PROGRESS = "_progress"          # subgroup of the bookkeeping, hidden from open_zarr


def create_done(group, shape, dims, comment: str):
    """The ``_progress/done`` array of a new store: one mark (0) per unit of work, shape
    ``shape`` on dimensions ``dims``, the subgroup described by ``comment``."""
    return group.create_group(PROGRESS, attributes={"comment": comment}).create_array(
        "done", shape=tuple(shape), dtype="u1", chunks=(1,) * len(shape), fill_value=0,
        dimension_names=list(dims))


def done_array(group):
    """The array of done marks: ``_progress/done``, or ``done`` at the root of a sweep store
    made before the subgroup."""
    return group[f"{PROGRESS}/done"] if PROGRESS in group else group["done"]


def done_marks(group) -> np.ndarray:
    """1 for every unit written whole, 0 for the others."""
    return done_array(group)[...]


def spec_differences(have: dict, want: dict, descriptive=()) -> list[str]:
    """The keys (sorted) whose values differ between a store's attributes ``have`` and the
    spec ``want`` of the run resuming it, those in ``descriptive`` (which describe a store
    but do not make its numbers) left out."""
    return [k for k in sorted(set(want) | set(have))
            if k not in descriptive and have.get(k) != want.get(k)]
