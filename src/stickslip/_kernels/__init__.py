"""Compiled kernels (Numba, cached): plain scalar float64 code, no Python objects inside.

layout      the flat parameter row and its derived constants
closed_form slip / stick solutions and their derivatives between events
events      root search that cannot miss a switching event
engine      event-to-event state machine, the one event loop, the map H and its derivative,
            batch entry, the dense solution's segment states
walk        H^p from a given breakaway and the stroboscopic advance (on the same event loop)
ndof        the n-DOF engine's event search (exponential-polynomial switching functions)
ndof_loop   the n-DOF engine's event loop: mode table by stuck set, resolution, records
codegen     how the n-DOF kernels are compiled: loops kept scalar and rolled (LLVM options)
orbit_stats a row's period, sum of ln|H'| and exponent error; the batch entry that takes them

The scalar kernels are compiled with ``_nrt=False``: they never allocate, and without Numba's
runtime no atomic reference count of the parameter array is taken around every call (that
cost 15% of the map's time).  A kernel that must allocate (``prange`` batch entry) keeps it.
"""

import hashlib
from pathlib import Path

from numba import njit


def _cache_dir(here: Path) -> Path:
    """The folder numba caches this package's kernels in: it picks one per source folder
    (``__pycache__`` here, NUMBA_CACHE_DIR when set, a user-wide folder when this one is
    read-only), so a probe kernel defined here is given the same one as every kernel."""
    probe = njit(cache=True)(_probe)          # not compiled: only its cache is located
    try:
        return Path(probe._cache._cache_path)
    except AttributeError:                    # a numba without that attribute
        return here / "__pycache__"


def _probe():
    return 0


def _drop_stale_cache() -> None:
    """Numba keys each cached kernel on its own file only, so a kernel whose callee in another
    file changed would load stale machine code.  Key the whole cache on all kernel sources:
    when their hash changes, the cached kernels are deleted (and compiled again on first use).
    Every compiled function of the package lives in this folder (tests/test_architecture.py
    checks it), so every one is covered, wherever numba keeps its cache (``_cache_dir``).
    """
    here = Path(__file__).resolve().parent
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sorted(here.glob("*.py"))))
    cache = _cache_dir(here)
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
        cache.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:
        pass


_drop_stale_cache()
