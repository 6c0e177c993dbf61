"""What the sweep tests share (tests/ is on sys.path): stores compared bit for bit, the chunk
objects and done marks of a local store, a sweep killed with SIGKILL in the middle, and a
System recorded as older stores did."""

import signal
import subprocess
import time
from pathlib import Path

import numpy as np

from stickslip import sweeps


def old_system_record(system) -> str:
    """A System as the sweep and basins stores recorded it before System.to_dict (the
    parent of commit 606e63e): a store that older stickslip left behind."""
    import json
    return json.dumps({"M": system.M.tolist(), "K": system.K.tolist(), "C": system.C.tolist(),
                       "contacts": [repr(c.__dict__) for c in system.contacts],
                       "forcing": [repr(h) for h in system.forcing]})


def bits(ds) -> dict:
    """Every variable and coordinate as exact bytes (floats compared bit for bit)."""
    out = {}
    for name in list(ds.data_vars) + list(ds.coords):
        a = np.asarray(ds[name].values)
        out[name] = (a.dtype.str, a.shape, a.tobytes())
    return out


def same(a, b):
    assert bits(a) == bits(b)


def chunk_files(store, variables=sweeps.VARIABLES) -> dict:
    """mtime of every data chunk object of these variables of a local store, by path."""
    root = Path(store)
    return {str(p.relative_to(root)): p.stat().st_mtime_ns for v in variables
            for p in (root / v / "c").rglob("*") if _chunk_object(p)}


def _chunk_object(p: Path) -> bool:
    """A chunk file (not a temporary '.partial' one left by a write a kill interrupted)."""
    return p.is_file() and not p.name.endswith(".partial")


def done_blocks(store) -> set:
    """'i/j' of every chunk whose done marker is written."""
    d = Path(store) / "_progress" / "done" / "c"
    return {str(p.relative_to(d)) for p in d.rglob("*") if _chunk_object(p)} if d.exists() \
        else set()


def kill_midway(cmd, store, total: int, variables=sweeps.VARIABLES, at_least: int = 1,
                timeout: float = 120) -> dict:
    """Run cmd (a sweep writing `store`, `total` chunks) in a subprocess and SIGKILL it as
    soon as `at_least` chunks are marked done (polled every 10 ms; gives up after `timeout`
    seconds or when the process ends by itself).  Asserts that it died of the kill with some
    but not all chunks marked; returns the mtimes of the marked chunks' data objects (a
    resumed run must leave them untouched)."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + timeout
    while (len(done_blocks(store)) < at_least and proc.poll() is None
           and time.monotonic() < deadline):
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    marked = done_blocks(store)
    assert at_least <= len(marked) < total, "the kill must land in the middle of the sweep"
    kept = {k: t for k, t in chunk_files(store, variables).items()
            if k.partition("/c/")[2] in marked}
    assert kept
    return kept
