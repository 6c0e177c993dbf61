"""Compiled kernels (Numba, cached): plain scalar float64 code, no Python objects inside.

layout      the flat parameter row and its derived constants
closed_form slip / stick solutions and their derivatives between events
events      root search that cannot miss a switching event
engine      event-to-event state machine, the map H and its derivative, batch entry
orbit_stats a row's period, sum of ln|H'| and exponent error; the batch entry that takes them

The scalar kernels are compiled with ``_nrt=False``: they never allocate, and without Numba's
runtime no atomic reference count of the parameter array is taken around every call (that
cost 15% of the map's time).  A kernel that must allocate (``prange`` batch entry) keeps it.
"""

import hashlib
import os
from pathlib import Path


def _drop_stale_cache() -> None:
    """Numba keys each cached kernel on its own file only, so a kernel whose callee in another
    file changed would load stale machine code.  Key the whole cache on all kernel sources:
    when their hash changes, the cached kernels are deleted (and compiled again on first use).
    Covers the default cache (``__pycache__`` here); NUMBA_CACHE_DIR users must clear their own.
    """
    here = Path(__file__).resolve().parent
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sorted(here.glob("*.py"))))
    cache = here / "__pycache__"
    stamp = cache / "kernels.sha256"
    try:
        if stamp.read_text() == digest.hexdigest():
            return
    except OSError:
        pass
    for f in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
        try:
            f.unlink()
        except OSError:     # removed by a concurrent process, or read-only: numba copes
            pass
    try:
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:
        pass


if not os.environ.get("NUMBA_CACHE_DIR"):
    _drop_stale_cache()
