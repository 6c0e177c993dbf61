"""The kernels' stale-cache guard (``_kernels/__init__.py``): numba keys each cached kernel on
its own file only, so without the guard a kernel whose callee in another file changed loads
its old machine code, silently.

The test works on a copy of ``_kernels`` (under an otherwise empty package, so that nothing
else is imported or compiled): one process compiles and caches ``engine.abs_time``, whose
callee ``layout.two_prod`` is then edited; a new process must see the edit in abs_time.
Checked for numba's cache beside the sources and for a NUMBA_CACHE_DIR.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import stickslip

KERNELS = Path(stickslip.__file__).parent / "_kernels"
# tau = k T + r for k = 3, T = 2 (PER_HI, PER_LO = 0), r = 0.5
CALL = ("import numpy as np\n"
        "from stickslip._kernels import layout\n"
        "from stickslip._kernels.engine import abs_time\n"
        "prm = np.zeros(layout.PER_LO + layout.PER_HI + 1)\n"
        "prm[layout.PER_HI] = 2.0\n"
        "print(repr(abs_time(3.0, 0.5, prm)))\n")
EDIT = ("    return p, e\n", "    return p, e + 1.0\n")    # two_prod's last line, then shifted


def _package(root: Path) -> Path:
    """A package `stickslip` at root holding only a copy of _kernels (no cache)."""
    pkg = root / "stickslip"
    shutil.copytree(KERNELS, pkg / "_kernels", ignore=shutil.ignore_patterns("__pycache__"))
    (pkg / "__init__.py").write_text("")
    return root


def _abs_time(root: Path, cache_dir: Path | None) -> float:
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT")}
    env["PYTHONPATH"] = str(root)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = str(cache_dir)
    out = subprocess.run([sys.executable, "-c", CALL], capture_output=True, text=True,
                         env=env, cwd=root, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    return float(out.stdout)


@pytest.mark.parametrize("where", ["beside the sources", "NUMBA_CACHE_DIR"])
def test_a_changed_callee_recompiles_its_callers(tmp_path, where):
    root = _package(tmp_path / "src")
    cache_dir = tmp_path / "cache" if where == "NUMBA_CACHE_DIR" else None
    assert _abs_time(root, cache_dir) == 6.5          # compiled and cached
    layout = root / "stickslip" / "_kernels" / "layout.py"
    text = layout.read_text()
    assert text.count(EDIT[0]) == 1, "two_prod's return line moved: update EDIT"
    layout.write_text(text.replace(*EDIT))
    assert _abs_time(root, cache_dir) == 7.5          # the caller sees its callee's edit
    cached = list((root / "stickslip" / "_kernels" / "__pycache__").glob("engine.*.nbi")) \
        if cache_dir is None else list(cache_dir.rglob("engine.*.nbi"))
    assert cached, "abs_time was not cached: the test saw no cache at all"
