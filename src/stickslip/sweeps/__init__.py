"""Parameter-plane sweeps: the map at every point of a grid, streamed to a chunked Zarr
store, resumable, bit-identical locally or on a Dask cluster (see :mod:`.run`)."""

from .plan import AXES, MAX_PERIOD, VARIABLES
from .run import sweep
from .store import open_sweep

__all__ = ["sweep", "open_sweep", "AXES", "VARIABLES", "MAX_PERIOD"]
