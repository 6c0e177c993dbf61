"""The layers of the package: each module imports only from its own layer or those below,
and no two modules import each other, directly or around a circle.

    0  _kernels, _version   compiled kernels (Numba), the version string
    1  core                 model, runner, solution types, simulate, the map H
    2  analysis             exponents, sections, classification, parameters, bifurcation
    3  sweeps               parameter-plane sweeps to Zarr
    4  plots                figures
    5  face                 what the user touches: CLI, reproduce, explorer
    6  stickslip            the package itself, which re-exports the public API

A new module is placed by its folder; one in a folder not listed here fails the test until
its layer is named.  Two rules more: the layers above core reach the kernels only through
core (``core/_engine.py``), and every compiled function lives in ``_kernels`` (whose
stale-cache guard covers only that folder).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import stickslip

ROOT = Path(stickslip.__file__).parent
VERIFICATION = Path(__file__).resolve().parent.parent / "verification"
LAYERS = {"_kernels": 0, "_version": 0, "core": 1, "analysis": 2, "sweeps": 3, "plots": 4,
          "face": 5}
TOP = 6
# top-level modules that only give a public name to what a layer below holds
PUBLIC_NAMES = {"__main__", "friction", "models"}


def _name(path: Path, root: Path) -> str:
    parts = (root.name,) + path.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules(root: Path) -> dict[str, Path]:
    return {_name(p, root): p for p in sorted(root.rglob("*.py"))}


MODULES = {**_modules(ROOT), **_modules(VERIFICATION)}
PACKAGE = sorted(m for m in MODULES if m.split(".")[0] == "stickslip")


def layer(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1 or parts[1] in PUBLIC_NAMES:
        return TOP
    if parts[1] not in LAYERS:
        raise AssertionError(f"{module}: folder {parts[1]!r} has no layer; add it to LAYERS "
                             "in tests/test_architecture.py and to docs/architecture.md")
    return LAYERS[parts[1]]


def _package_of(module: str) -> str:
    return module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]


def imports(module: str) -> set[str]:
    """The modules of this project that `module` imports anywhere in its source (functions
    included): ``from X import name`` counts as X.name where that is a module."""
    tree = ast.parse(MODULES[module].read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                pkg = _package_of(module).split(".")
                pkg = pkg[:len(pkg) - node.level + 1]
                base = ".".join(pkg + ([base] if base else []))
            subs = [f"{base}.{a.name}" for a in node.names]
            found |= {s for s in subs if s in MODULES} or {base}
    return {m for m in found if m in MODULES}


GRAPH = {m: imports(m) for m in MODULES}


@pytest.mark.parametrize("module", PACKAGE)
def test_no_module_imports_a_higher_layer(module):
    up = sorted(m for m in GRAPH[module] if layer(m) > layer(module))
    assert not up, f"{module} (layer {layer(module)}) imports higher layers: {up}"


def test_no_import_circles():
    """Depth-first search for a back edge in the import graph of the package and of the
    verification campaign."""
    state, path, circles = {}, [], []

    def visit(m):
        state[m] = "open"
        path.append(m)
        for n in sorted(GRAPH[m]):
            if state.get(n) == "open":
                circles.append(path[path.index(n):] + [n])
            elif n not in state:
                visit(n)
        path.pop()
        state[m] = "done"

    for m in sorted(GRAPH):
        if m not in state:
            visit(m)
    assert not circles, "import circles: " + "; ".join(" -> ".join(c) for c in circles)


KERNEL_IMPORTS_ALLOWED: set = set()      # none: every module above core goes through it


def test_nothing_above_core_imports_the_kernels():
    """analysis, sweeps, plots, face and the package itself import nothing from _kernels:
    what they need of the compiled engine goes through core (docs/architecture.md)."""
    bad = {m: sorted(n for n in GRAPH[m] if n.split(".")[:2] == ["stickslip", "_kernels"])
           for m in PACKAGE if layer(m) > LAYERS["core"] and m not in KERNEL_IMPORTS_ALLOWED}
    bad = {m: found for m, found in bad.items() if found}
    assert not bad, f"modules above core importing _kernels: {bad}"


# numba's compilers: a module naming one (decorator, call or import) holds compiled code
COMPILERS = {"njit", "jit", "cfunc", "vectorize", "guvectorize", "stencil", "generated_jit"}
NUMBA_NAMES = {"numba", "nb", "cuda"}       # numba.njit, cuda.jit; not np.vectorize
# compiled code known to live outside _kernels: none (issue 20 moved the last, the SIGINT
# handler's cfunc, away: Ctrl-C now waits for the end of a part of a run instead)
COMPILED_OUTSIDE_KERNELS: set = set()


def compiled_code(module: str) -> list[str]:
    """Where `module` names one of numba's COMPILERS: 'line: name'."""
    return compiled_code_in(MODULES[module].read_text())


def compiled_code_in(source: str) -> list[str]:
    """Where the Python `source` names one of numba's COMPILERS: 'line: name'."""
    found = []
    for node in ast.walk(ast.parse(source)):
        names = []
        if isinstance(node, ast.Name):
            names = [node.id]
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and \
                node.value.id in NUMBA_NAMES:
            names = [node.attr]
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("numba"):
            names = [a.name for a in node.names]
        found += [f"{node.lineno}: {n}" for n in names if n in COMPILERS]
    return found


def test_every_compiled_function_is_in_the_kernels():
    """The kernels' cache guard hashes the sources of _kernels only; compiled code elsewhere
    would keep stale machine code when a kernel it calls changes."""
    outside = {m: compiled_code(m) for m in PACKAGE if layer(m) > LAYERS["_kernels"]}
    outside = {m: where for m, where in outside.items() if where}
    assert set(outside) == COMPILED_OUTSIDE_KERNELS, (
        f"compiled code outside _kernels: {outside} (known, to move: "
        f"{sorted(COMPILED_OUTSIDE_KERNELS)}; move it into _kernels, wrapped in core)")


def test_the_compiled_code_test_sees_compilers():
    """The checker itself: decorators (bare and called), attribute forms and imports."""
    assert any(w.endswith(": njit") for w in compiled_code("stickslip._kernels.engine"))
    assert any(w.endswith(": jit") for w in compiled_code("stickslip._kernels.cuda"))
    assert compiled_code_in("import numba\n@numba.cfunc('void(int32)')\ndef h(s):\n"
                            "    pass\n") == ["2: cfunc"]
    assert compiled_code_in("from numba import cfunc\n") == ["1: cfunc"]
    assert not compiled_code("stickslip.core.maps")      # imports numba, compiles nothing
    assert not compiled_code("stickslip.face.explore.app")  # np.vectorize is not numba's


# The model's formulas live in core (core/physics.py) and the kernels: above core, no
# arithmetic or comparison may take an operand built from the damping or friction
# coefficients (the fields lam, xfk, xfs, or names so called) or from the forcing (a call of
# forcing, harmonics or forcing_derivative).  The belt speed xv is not in the list: it is
# also the stuck velocity, which start states and plots use as a coordinate.
MODEL_COEFFICIENTS = {"lam", "xfk", "xfs"}
MODEL_CALLS = {"forcing", "harmonics", "forcing_derivative"}


def _model_term(node) -> bool:
    """Whether the expression `node` contains a model coefficient or a forcing call."""
    for n in ast.walk(node):
        if isinstance(n, ast.Attribute) and n.attr in MODEL_COEFFICIENTS or \
                isinstance(n, ast.Name) and n.id in MODEL_COEFFICIENTS:
            return True
        if isinstance(n, ast.Call):
            f = n.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if name.lstrip("_") in MODEL_CALLS:
                return True
    return False


def model_formulas(source: str) -> list[str]:
    """'line: expression' for each line of `source` holding an arithmetic operation or a
    comparison with a model term as an operand (the widest such expression per line);
    docstrings, comments and parameter names as strings are not code and never match."""
    found = {}
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.BinOp):
            operands = [node.left, node.right]
        elif isinstance(node, ast.UnaryOp):
            operands = [node.operand]
        elif isinstance(node, ast.AugAssign):
            operands = [node.target, node.value]
        elif isinstance(node, ast.Compare):
            operands = [node.left, *node.comparators]
        else:
            continue
        if any(_model_term(o) for o in operands):
            text = ast.unparse(node)
            if len(text) > len(found.get(node.lineno, "")):
                found[node.lineno] = text
    return [f"{line}: {text}" for line, text in sorted(found.items())]


def test_no_model_formula_above_core():
    """The needed friction, breakaway state, stick limit and forcing terms are written once,
    in core/physics.py (docs/architecture.md): a second friction law or an n-DOF model then
    changes core, not the analysis, sweeps, plots or faces."""
    bad = {m: model_formulas(MODULES[m].read_text()) for m in PACKAGE
           if layer(m) > LAYERS["core"]}
    bad = {m: where for m, where in bad.items() if where}
    assert not bad, f"formulas of the model above core (use stickslip.core.physics): {bad}"


def test_the_model_formula_test_sees_formulas():
    """The checker itself: the formulas that analysis used to write out are found, in any
    spelling; coordinates, parameter bounds, names and text are not."""
    formulas = ["G = -osc.lam * osc.xv - x1 + float(osc.forcing(r1))",
                "E = d * G - osc.xfs",
                "acc = G - sig * p.xfk",
                "ok = abs(G) <= self.osc.xfs",
                "X = xfs + float(sum(amps)) + abs(lam * xv)",
                "g1 = d * (_forcing_derivative(osc, tau, 1) - osc.xv)",
                "X = sum(osc.harmonics()[0]) + 1.0",
                "total += osc.lam"]
    for code in formulas:
        assert model_formulas(code), code
    found = model_formulas("\n".join(formulas))                 # one entry per line
    assert found[0] == "1: -osc.lam * osc.xv - x1 + float(osc.forcing(r1))"
    assert len(found) == len(formulas)
    fine = ['"""G = -lam x_v - x + F(tau), stuck while |G| <= x_fs"""',
            "v = osc.xv + 1e-9 * direction",             # a start state beside the belt
            "hi = min(hi, point.osc.xfs)",                # a parameter's allowed range
            'floor = {"xfs": point.osc.xfk}',
            'ok = parameter == "xfk"',
            "G = needed_friction(osc, r1, x1)",
            "m = stick_margin(osc, G) - 1.0"]
    assert model_formulas("\n".join(fine)) == []


def test_the_layer_test_sees_imports():
    """The checker itself: it must see relative, function-level and `from .. import mod`
    imports, or the two tests above prove nothing."""
    assert "stickslip.core.maps" in GRAPH["stickslip.analysis.exponents"]
    assert "stickslip.plots" in GRAPH["stickslip.face.cli.options"]        # from ... import plots
    assert "stickslip.core.simulate" in GRAPH["stickslip.face.cli.orbit"]   # inside a function
    assert "verification.cases" in GRAPH["verification.heavy"]
    assert layer("stickslip.face.cli") == 5 and layer("stickslip") == TOP


def test_every_module_imports_alone():
    """Each module imports in a fresh interpreter state (sys.modules purged of stickslip
    between modules), so none relies on another having been imported first.  Every module
    is executed again on each import; only its bytecode, compiled from its source once, is
    kept between the imports (without .pyc files, PYTHONDONTWRITEBYTECODE, compiling the
    package's sources again for each of its modules was two thirds of the test's time)."""
    names = [m for m in PACKAGE if not m.endswith("__main__")]
    # two interpreters, each with every other module: the imports are CPU-bound, and CI
    # has two cores
    runs = [subprocess.Popen([sys.executable, "-c", _imports_alone(names[i::2])],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for i in range(2)]
    for run in runs:
        stdout, stderr = run.communicate(timeout=300)
        assert run.returncode == 0, stderr[-3000:]
        assert stdout.startswith("ok")


def _imports_alone(names: list[str]) -> str:
    """A script that imports each of `names` with sys.modules purged of stickslip first."""
    return ("import importlib, importlib.machinery as mach, sys\n"
            "compiled, get_code = {}, mach.SourceFileLoader.get_code\n"
            "def once(self, fullname):\n"
            "    path = self.get_filename(fullname)\n"
            "    if path not in compiled:\n"
            "        compiled[path] = get_code(self, fullname)\n"
            "    return compiled[path]\n"
            "mach.SourceFileLoader.get_code = once\n"
            f"for name in {names!r}:\n"
            "    for k in [k for k in sys.modules if k.split('.')[0] == 'stickslip']:\n"
            "        del sys.modules[k]\n"
            "    importlib.import_module(name)\n"
            "print('ok', len(" + repr(names) + "))\n")


def private_imports(module: str, package: str) -> list[str]:
    """The private names (a leading underscore) that `module` imports from `package` or its
    modules: 'line: name'."""
    found = []
    for node in ast.walk(ast.parse(MODULES[module].read_text())):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                pkg = _package_of(module).split(".")
                base = ".".join(pkg[:len(pkg) - node.level + 1] + ([base] if base else []))
            if base == package or base.startswith(package + "."):
                found += [f"{node.lineno}: {a.name}" for a in node.names
                          if a.name.startswith("_")]
    return found


def test_the_attractor_mapper_is_used_through_its_public_names():
    """Issue 20: basins and the sweeps map their starts through the public AttractorMapper,
    never the catalogue's internals (before: basins imported _Entry and collect)."""
    pkg = "stickslip.analysis.attractors"
    bad = {m: private_imports(m, pkg) for m in PACKAGE if not m.startswith(pkg)}
    bad = {m: found for m, found in bad.items() if found}
    assert not bad, f"private names of {pkg} imported from outside it: {bad}"
    assert private_imports("stickslip.analysis.attractors.mapper", pkg)   # the checker sees them
