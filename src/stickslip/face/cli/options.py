"""What every ``stickslip`` subcommand shares: one-line errors, the oscillator's options,
the output options, and writing a Dataset and its figure."""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

from ... import plots
from . import interrupt
from ...core.backend import BACKENDS, BackendUnavailable
from ...core.friction import Coulomb, Rational, Stribeck
from ...core.model import LAW_PARAMETERS, Oscillator

__all__ = ["add_oscillator_options", "add_output_options", "add_length_options",
           "oscillator_from", "write_data",
           "subcommand", "fail", "Parser", "start_kwargs", "dataset_attrs", "finish",
           "Interrupted", "check_output", "check_outputs", "figure_path", "DATA_SUFFIXES",
           "FIGURE_SUFFIXES", "CREATES_FOLDERS", "run", "interrupt_said_once",
           "nothing_written_yet",
           "add_backend_option"]

DATA_SUFFIXES = (".nc", ".csv")
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
#: said in the --help of every output option
CREATES_FOLDERS = "missing folders are created"


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) and examples kept as written."""

    def __init__(self, *a, **kw):
        kw.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*a, **kw)

    def error(self, message):
        fail(message)


def fail(message, code=2):
    print(f"stickslip: error: {message}", file=sys.stderr)
    raise SystemExit(code)


class Interrupted(Exception):
    """Ctrl-C stopped a command: the message says what was kept and how to go on
    (``run`` prints it as one line, exit code 130).  at_once: the process ends right after
    that line (``interrupt.end_now``), not once its other threads have finished."""

    def __init__(self, message: str, at_once: bool = False):
        super().__init__(message)
        self.at_once = at_once


@contextlib.contextmanager
def interrupt_said_once():
    """bifurcation() warns when Ctrl-C stops it (the API returns what it finished); a
    command says so in its one ``Interrupted`` line instead, not in a warning as well."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "bifurcation sweep interrupted", RuntimeWarning)
        yield


@contextlib.contextmanager
def nothing_written_yet():
    """Ctrl-C in this block (a single-orbit command's run, before any file is written) is
    ``Interrupted(NOTHING_KEPT, at_once=True)``: the process ends right after its one line,
    as nothing can be lost, where the interpreter's own exit (tearing down numba, xarray,
    ...) takes most of a second."""
    try:
        yield
    except KeyboardInterrupt:
        raise Interrupted(interrupt.NOTHING_KEPT, at_once=True) from None


def run(args) -> int:
    """Run a parsed command: its outputs checked first (``args.check``), then the work.
    A user's mistake, a missing package or an unusable file or folder is one
    ``stickslip: error:`` line (exit 2), Ctrl-C one ``stickslip: interrupted:`` line saying
    what was kept and how to go on (exit 130); never a traceback."""
    try:
        if getattr(args, "check", None) is not None:
            args.check(args)
        with interrupt.kept_interrupts():
            args.func(args)
    except (ValueError, BackendUnavailable) as e:
        fail(str(e))
    except ImportError as e:
        missing = _missing_package(e)
        if missing is None:          # not a package the user can install: a bug, shown whole
            raise
        fail(missing)
    except OSError as e:
        fail(f"{e.filename or ''}{': ' if e.filename else ''}{e.strerror or e}: check the "
             "path and that you may write there")
    except (KeyboardInterrupt, Interrupted) as e:
        said = str(e) if isinstance(e, Interrupted) else interrupt.NOTHING_KEPT
        print(f"stickslip: interrupted: {said}", file=sys.stderr)
        if getattr(e, "at_once", False):
            interrupt.end_now(130)
        raise SystemExit(130) from None
    return 0


_PACKAGES = ("zarr", "dask", "distributed", "fsspec", "xarray", "scipy", "matplotlib",
             "numba", "tqdm", "pandas", "netCDF4", "h5netcdf")


def _missing_package(e: ImportError) -> str | None:
    """What to install when a package is missing: its name from a ModuleNotFoundError, or
    from a library's own words (xarray: 'The zarr package is required ...').  None for any
    other ImportError (e.g. a name missing inside stickslip itself)."""
    name = (e.name or "").split(".")[0] if isinstance(e, ModuleNotFoundError) else ""
    if not name:
        name = next((k for k in _PACKAGES if f"{k} package" in str(e)
                     or f"No module named '{k}" in str(e)), "")
    if not name or name == "stickslip":
        return None
    return (f"the Python package {name!r} is not installed (stickslip needs it): "
            f"pip install {name}")


# -- outputs, checked before any work starts -------------------------------------------------
def check_output(path, option: str, suffixes=None, folder: bool = False) -> Path:
    """The output ``path`` of ``option``, refused (ValueError naming the option) before any
    work if its name or format is wrong or it cannot be written: a file name must end in
    one of ``suffixes``; an existing path must be a file (a folder when ``folder``); the
    nearest existing folder above it must take a new file (tried, and removed again).
    Missing folders in between are created only when the output is written."""
    path = Path(path).expanduser()
    if suffixes and path.suffix not in suffixes:
        names = ", ".join(suffixes[:-1]) + (" or " if len(suffixes) > 1 else "") + suffixes[-1]
        raise ValueError(f"{option} must end in {names}; got {path.name!r}")
    if path.exists() and path.is_dir() != folder:
        raise ValueError(f"{option} {str(path)!r} is a {'file' if folder else 'folder'}, "
                         f"not a {'folder' if folder else 'file'}: choose another name")
    if path.is_file():
        _try_write(path, option, lambda: open(path, "ab").close())   # appends nothing
        return path
    above = path if path.is_dir() else path.parent
    while not above.exists():
        above = above.parent
    if not above.is_dir():
        raise ValueError(f"{option} {str(path)!r}: {str(above)!r} is a file, not a folder")
    _try_write(above, option, lambda: os.unlink(tempfile.mkstemp(dir=above)[1]))
    return path


def _try_write(where: Path, option: str, attempt) -> None:
    try:
        attempt()
    except OSError as e:
        raise ValueError(f"{option}: cannot write in {str(where)!r} ({e.strerror or e}): "
                         "choose a place you can write to") from None


def figure_path(args) -> Path | None:
    """The figure file of a command with output options (None: --no-figure)."""
    if args.no_figure:
        return None
    return Path(args.figure) if args.figure else Path(args.out).with_suffix(".png")


def check_outputs(args) -> None:
    """The data file and the figure of a command with output options, checked."""
    check_output(args.out, "--out", DATA_SUFFIXES)
    if not args.no_figure:
        check_output(figure_path(args), "--figure", FIGURE_SUFFIXES)


# -- shared options ----------------------------------------------------------------------
def add_oscillator_options(p):
    """The oscillator's parameters (defaults: eq. 22 with M = N = 1)."""
    d = Oscillator()
    g = p.add_argument_group("oscillator (paper eq. 6; defaults eq. 22)")
    g.add_argument("--eta", type=float, default=d.eta, help="omega_1/omega_0 (default 2/3)")
    g.add_argument("--M", type=int, default=d.M, help="nu = M/N (default 1)")
    g.add_argument("--N", type=int, default=d.N, help="nu = M/N (default 1)")
    for name, what in (("u0", "excitation amplitude"), ("lam", "damping lambda = c/(m omega_0), critical at 2"),
                       ("xfk", "kinetic friction x_fk of the Coulomb law"),
                       ("xfs", "static friction x_fs of the Coulomb law"),
                       ("xv", "belt speed x_v")):
        # xfk, xfs default to None: given with --friction they are a conflict (Oscillator)
        g.add_argument(f"--{name}", type=float,
                       default=None if name in ("xfk", "xfs") else getattr(d, name),
                       help=f"{what} (default {getattr(d, name):g})")
    g.add_argument("--friction", choices=sorted(LAW_PARAMETERS), default=None,
                   help="the friction law (default: Coulomb with --xfs, --xfk); its "
                        "parameters: " + "; ".join(f"{k}: " + ", ".join(f"--{n}" for n in v)
                                                   for k, v in sorted(LAW_PARAMETERS.items())))
    for name in LAW_OPTIONS:
        g.add_argument(f"--{name}", type=float, default=None,
                       help=f"friction law parameter {name} (with --friction)")
    g.add_argument("--harmonic", action="append", metavar="A,n[,psi]",
                   help="general forcing: a harmonic A cos(n omega tau + psi) with omega = "
                        "eta/N (repeat for several; replaces u0, M)")
    s = p.add_argument_group("start (default: stuck on the belt at x = 0, tau = 0)")
    s.add_argument("--x0", type=float, default=0.0)
    s.add_argument("--v0", type=float, default=None, help="default: belt speed x_v (stuck)")
    s.add_argument("--t0", type=float, default=0.0)


def add_length_options(p, n: int, kept: str, transient: int = 500,
                       dropped: str = "breakaways discarded first"):
    """--n (what is kept) and --transient (breakaways run first and dropped): an orbit's
    length, one pair for every command that iterates the map H."""
    p.add_argument("--n", type=int, default=n, help=f"{kept} (default {n})")
    p.add_argument("--transient", type=int, default=transient,
                   help=f"{dropped} (default {transient})")


def add_backend_option(p):
    """--backend of the commands that run batches of the map (core.backend)."""
    p.add_argument("--backend", choices=BACKENDS, default="cpu",
                   help="where the map runs: cpu (all cores, default) or cuda (one GPU thread "
                   "per point; an error where no GPU is present, never a fallback)")


def add_output_options(p, default_stem):
    g = p.add_argument_group(f"output (checked before any work; {CREATES_FOLDERS})")
    g.add_argument("-o", "--out", default=f"{default_stem}.nc", metavar="FILE",
                   help=f"data file, .nc (NetCDF) or .csv (default {default_stem}.nc)")
    g.add_argument("--figure", metavar="FILE",
                   help="figure file, .png, .pdf or .svg (default: the data file's name, "
                   ".png)")
    g.add_argument("--no-figure", action="store_true", help="do not draw a figure")
    p.set_defaults(check=check_outputs)


# every law parameter option (--static, --kinetic, --vs, ...), in a stable order
LAW_OPTIONS = tuple(dict.fromkeys(n for names in LAW_PARAMETERS.values() for n in names))
# the parameters a law cannot do without (the others have defaults)
LAW_REQUIRED = {"coulomb": ("static", "kinetic"), "stribeck": ("static", "kinetic", "vs"),
                "rational": ("static", "delta")}
LAWS = {law.name: law for law in (Coulomb, Stribeck, Rational)}


def law_from(args):
    """The friction law of --friction and its parameter options, or None (Coulomb from
    --xfk/--xfs); ValueError naming the option that is missing or not the law's."""
    given = {n: getattr(args, n) for n in LAW_OPTIONS if getattr(args, n, None) is not None}
    name = getattr(args, "friction", None)
    if name is None:
        if given:
            raise ValueError(f"--{next(iter(given))} is a friction law parameter: give "
                             "--friction too")
        return None
    allowed = LAW_PARAMETERS[name]
    for level, what in (("xfs", "static"), ("xfk", "kinetic")):
        if getattr(args, level, None) is not None:
            raise ValueError(f"--{level} sets Coulomb's {what} level when --friction is not "
                             f"given; with --friction {name} give "
                             + ", ".join(f"--{n}" for n in LAW_REQUIRED[name]))
    bad = [n for n in given if n not in allowed]
    if bad:
        raise ValueError(f"--{bad[0]} is not a parameter of the {name} law (it takes "
                         + ", ".join(f"--{n}" for n in allowed) + ")")
    missing = [n for n in LAW_REQUIRED[name] if n not in given]
    if missing:
        raise ValueError(f"--friction {name} needs " + ", ".join(f"--{n}" for n in missing))
    return LAWS[name](**given)


def oscillator_from(args) -> Oscillator:
    """The Oscillator the options describe (ValueError on a bad value)."""
    friction = {k: getattr(args, k) for k in ("lam", "xfk", "xfs", "xv")}
    law = law_from(args)
    if law is not None:
        friction["friction"] = law
    if not args.harmonic:
        return Oscillator(eta=args.eta, M=args.M, N=args.N, u0=args.u0, **friction)
    amps, mults, phases = [], [], []
    for h in args.harmonic:
        parts = h.split(",")
        try:
            if len(parts) not in (2, 3):
                raise ValueError
            amps.append(float(parts[0]))
            mults.append(int(parts[1]))
            phases.append(float(parts[2]) if len(parts) == 3 else 0.0)
        except ValueError:
            raise ValueError(f"--harmonic must be A,n or A,n,psi (amplitude, integer "
                             f"multiple, phase); got {h!r}") from None
    return Oscillator.general(args.eta / args.N, amps, mults, phases, **friction)


def start_kwargs(args):
    return dict(x0=args.x0, v0=args.v0, t0=args.t0)


# -- data and figures ------------------------------------------------------------------
def write_data(ds, path) -> list[Path]:
    """Write a Dataset: NetCDF for .nc; for .csv one table per set of dimensions (the
    first at ``path``, others at path_<dims>.csv).  Returns the paths written."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".csv":
        groups = {}
        for name, var in ds.data_vars.items():
            groups.setdefault(var.dims, []).append(name)
        out = []
        for i, (dims, names) in enumerate(groups.items()):
            p = path if i == 0 else path.with_name(f"{path.stem}_{'_'.join(dims)}.csv")
            ds[names].to_dataframe().to_csv(p)
            out.append(p)
        return out
    if path.suffix != ".nc":
        raise ValueError(f"--out must end in .nc or .csv; got {path.name!r}")
    ds.to_netcdf(path, engine="scipy")
    return [path]


def dataset_attrs(osc: Oscillator, **more) -> dict:
    a = {k: (np.asarray(v, float) if isinstance(v, tuple) else v)
         for k, v in osc.params().items()}
    a.update({k: ("" if v is None else v) for k, v in more.items()})
    return a


def finish(args, ds, draw):
    """Write the data and the figure; print where they are."""
    written = write_data(ds, args.out)
    if not args.no_figure:
        written += plots.save(draw(), figure_path(args))
    for p in written:
        print(f"wrote {p}")


def subcommand(subparsers, name, help, func, example):
    p = subparsers.add_parser(name, help=help, description=f"{help}\n\nexample:\n  "
                              f"{example}")
    p.set_defaults(func=func)
    return p


