"""A newcomer's first hour without a traceback (issue 11, defects 1-6): every case is run
through the real command (``python -m stickslip ...`` in a subprocess) and must end in one
line on stderr with a non-zero exit code."""

import ctypes
import fcntl
import math
import os
import pty
import select
import signal
import socket
import struct
import subprocess
import sys
import termios
import time
from pathlib import Path

import distributed
import numpy as np
import pytest

import stickslip as ss
from stickslip import sweeps
from stickslip.face.cli import main
from stickslip.face.cli.options import _missing_package
from stickslip.sweeps.plan import _make_plan

ROOT = Path(__file__).resolve().parents[1]
HUGE = ["--transient", str(3 * 10**8)]       # minutes of work: a check after it would time out


def cli(args, cwd, timeout=120, env=None, preexec_fn=None):
    """(exit code, stdout, stderr) of ``python -m stickslip args`` run in cwd."""
    r = subprocess.run([sys.executable, "-m", "stickslip", *map(str, args)], cwd=cwd,
                       capture_output=True, text=True, timeout=timeout,
                       env={**os.environ, **(env or {})}, preexec_fn=preexec_fn)
    return r.returncode, r.stdout, r.stderr


# runs several commands in one fresh process (each as `python -m stickslip` would run it),
# so that a test of many cases pays the start-up (imports, compiled kernels) once
DRIVER = """
import contextlib, io, json, sys, time, traceback
from stickslip.face.cli import main
results = []
for argv in json.loads(sys.argv[1]):
    err, t = io.StringIO(), time.perf_counter()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as e:
            code = e.code
        except BaseException:
            traceback.print_exc()
            code = None
    results.append([code, err.getvalue(), time.perf_counter() - t])
print(json.dumps(results))
"""


def clis(cases, cwd, timeout=60, env=None, preexec_fn=None):
    """[(exit code, "", stderr, seconds)] of each command line in `cases`, in one process;
    `timeout` bounds them all (a check made after minutes of work fails it)."""
    import json
    r = subprocess.run([sys.executable, "-c", DRIVER, json.dumps([list(map(str, c))
                                                                   for c in cases])],
                       cwd=cwd, capture_output=True, text=True, timeout=timeout,
                       env={**os.environ, **(env or {})}, preexec_fn=preexec_fn)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    return [(code, "", err, seconds) for code, err, seconds in json.loads(r.stdout)]


def one_error(result, *words, code=2) -> str:
    """The single ``stickslip: error:`` line of a failed command, holding every word."""
    rc, _, err = result[:3]
    assert "Traceback" not in err and "Warning" not in err, err
    lines = err.strip().splitlines()
    assert rc == code and len(lines) == 1 and lines[0].startswith("stickslip: error: "), err
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def small_store(path) -> Path:
    sweeps.sweep(ss.Oscillator(M=3, N=5), {"eta": [2.2, 2.3], "u0": [0.2, 0.3]}, n=60,
                 transient=20, store=str(path), progress=False)
    return Path(path)


# -- 1. a sweep on a cluster with a relative --out ---------------------------------------------
def test_store_paths_are_made_absolute(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    plan = lambda store: _make_plan(ss.Oscillator(), {"eta": [1.0]}, 10, 0, store, None,
                                    0.0, None, 0.0, 8, None)
    assert plan("rel/g.zarr").url == str(tmp_path / "rel" / "g.zarr")
    assert plan("file://rel.zarr").url == f"file://{tmp_path / 'rel.zarr'}"
    assert plan("memory://m.zarr").url == "memory://m.zarr"      # a URL is left as given


def test_cluster_sweep_relative_out_and_unreachable_store(tmp_path, monkeypatch, capsys):
    """The workers run in another folder than the command: a relative --out must reach
    them as the same store; a store they cannot open is one line saying what they see."""
    grid = ["--grid", "eta=2.2:2.4:3", "--M", "3", "--N", "5", "--n", "80", "--transient", "20",
            "--no-progress"]
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        assert set(client.run(os.getcwd).values()) != {str(tmp_path)}
        rc, out, err = cli(["sweep", *grid, "--scheduler", cluster.scheduler_address,
                            "--out", "sub/g.zarr"], cwd=tmp_path)
        assert rc == 0 and "Traceback" not in err, err
        monkeypatch.chdir(tmp_path)      # here, in this process: the client's memory only
        with pytest.raises(SystemExit) as e:
            main(["sweep", *grid, "--scheduler", cluster.scheduler_address,
                  "--out", "memory://m.zarr"])
        line = one_error((e.value.code, "", capsys.readouterr().err), "memory://m.zarr",
                         "not reachable", "1 of 1 Dask workers")
        assert "No group found" in line          # what the worker saw
        import fsspec
        fsspec.filesystem("memory").rm("/m.zarr", recursive=True)
    there = sweeps.open_sweep(tmp_path / "sub" / "g.zarr")
    here = sweeps.sweep(ss.Oscillator(M=3, N=5), {"eta": np.linspace(2.2, 2.4, 3)}, n=80,
                        transient=20, store=str(tmp_path / "local.zarr"), progress=False)
    for v in sweeps.VARIABLES:
        np.testing.assert_array_equal(there[v].values, here[v].values)


# -- 2. user errors are one line ---------------------------------------------------------------
def test_missing_package_is_one_line_naming_it(tmp_path):
    fake = tmp_path / "fake"
    (fake / "zarr").mkdir(parents=True)
    (fake / "zarr" / "__init__.py").write_text(
        "raise ModuleNotFoundError(\"No module named 'zarr'\", name='zarr')\n")
    env = {"PYTHONPATH": os.pathsep.join([str(fake), os.environ.get("PYTHONPATH", "")])}
    work = tmp_path / "work"
    work.mkdir()
    one_error(cli(["sweep", "--grid", "eta=1:2:2", "--out", "m.zarr"], cwd=work, env=env),
              "'zarr' is not installed", "pip install zarr")
    for r in clis([["plot-map", "m.zarr"]], cwd=work, env=env):
        one_error(r, "'zarr' is not installed", "pip install zarr")
    # xarray's own words carry no module name: the package is found in the message
    assert "pip install zarr" in _missing_package(
        ImportError("The zarr package is required for working with Zarr stores"))
    # a name missing inside stickslip is a bug to show whole, not a package to install
    assert _missing_package(ImportError("cannot import name 'f' from 'stickslip.core.maps'",
                                        name="stickslip.core.maps")) is None


def _no_override():
    """preexec_fn: drop the capabilities that let root write anywhere (CAP_DAC_OVERRIDE,
    CAP_DAC_READ_SEARCH) from the bounding set, so that the command run next is refused a
    read-only folder as anyone else would be."""
    if os.geteuid() == 0:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
        for cap in (1, 2):
            if prctl(24, cap, 0, 0, 0) != 0:                # PR_CAPBSET_DROP
                raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


@pytest.fixture
def read_only(tmp_path):
    """A folder nobody may write in, for a command started with preexec_fn=_no_override;
    checked to refuse a write indeed."""
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    probe = subprocess.run([sys.executable, "-c", f"open({str(ro / 'x')!r}, 'w')"],
                           capture_output=True, text=True, preexec_fn=_no_override)
    assert probe.returncode == 1 and "PermissionError" in probe.stderr, probe.stderr
    yield ro
    ro.chmod(0o755)


def test_read_only_outputs_are_one_line_before_any_work(tmp_path, read_only):
    store = small_store(tmp_path / "s.zarr")
    cases = [["map", *HUGE, "-o", read_only / "x.nc"],
             ["map", *HUGE, "-o", tmp_path / "x.nc", "--figure", read_only / "x.png"],
             ["reproduce", "--out", read_only / "figs"],
             ["sweep", "--grid", "eta=1:3:2000", *HUGE, "--out", read_only / "m.zarr"],
             ["plot-map", store, "--out", read_only / "p.png"]]
    for r in clis(cases, cwd=tmp_path, timeout=40, preexec_fn=_no_override):
        one_error(r, "cannot write in", str(read_only), "Permission denied")
        assert r[3] < 5                                      # checked before any work
    assert list(read_only.iterdir()) == [] and not (tmp_path / "x.nc").exists()


def test_outputs_under_a_file_existing_file_and_foreign_folder(tmp_path):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("y")
    under, file, folder = clis([["map", *HUGE, "-o", "afile/x.nc"],
                                ["sweep", "--grid", "eta=1:2:2", "--out", "afile"],
                                ["sweep", "--grid", "eta=1:2:2", "--out", "other"]],
                               cwd=tmp_path, timeout=40)
    one_error(under, "'afile' is a file, not a folder")
    one_error(file, "--out 'afile' is a file, not a folder")
    one_error(folder, "not a Zarr store", "choose another store name")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "other"]
    assert [p.name for p in (tmp_path / "other").iterdir()] == ["notes.txt"]


def test_unreachable_scheduler_fails_fast(tmp_path):
    with socket.socket() as s:               # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    # timed inside the process (clis), so that a loaded machine's slow interpreter start
    # does not count: the command gives up after its own 5 s, not distributed's 30 s
    (result,) = clis([["sweep", "--grid", "eta=1:2:2", "--scheduler",
                       f"tcp://127.0.0.1:{port}"]], cwd=tmp_path, timeout=60)
    one_error(result, "cannot connect to a Dask scheduler", "dask scheduler")
    assert result[3] < 20, f"gave up after {result[3]:.1f} s"


def test_malformed_scheduler_address(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as e:
        main(["sweep", "--grid", "eta=1:2:2", "--scheduler", "nohost"])
    one_error((e.value.code, "", capsys.readouterr().err), "--scheduler nohost",
              "tcp://HOST:PORT")


# -- 3. outputs are checked before the computation ---------------------------------------------
BAD_OUTPUTS = [
    (["map", *HUGE, "-o", "out.txt"], ["--out must end in .nc or .csv", "out.txt"]),
    (["map", *HUGE, "--figure", "out.jpg"], ["--figure must end in .png, .pdf or .svg"]),
    (["bifurcation", "--range", "1", "2", "--num", "3", *HUGE, "-o", "bad.txt"],
     ["--out must end in .nc or .csv"]),
    (["plot-map", "nosuch.zarr", "--out", "p.gif"], ["--out must end in .png, .pdf or .svg"]),
]


def test_bad_output_names_fail_before_any_work(tmp_path):
    """Each command would work for minutes before writing: the refusal comes first."""
    results = clis([args for args, _ in BAD_OUTPUTS], cwd=tmp_path, timeout=40)
    for (args, words), r in zip(BAD_OUTPUTS, results):
        one_error(r, *words)
        assert r[3] < 5, args
    assert list(tmp_path.iterdir()) == []


def test_missing_folders_are_created_and_help_says_so(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["map", "--n", "20", "--transient", "10", "-o", "a/b/m.csv",
                 "--figure", "c/m.svg"]) == 0
    assert (tmp_path / "a/b/m.csv").stat().st_size > 0 and (tmp_path / "c/m.svg").exists()
    for cmd in ("map", "bifurcation", "sweep", "plot-map", "reproduce"):
        with pytest.raises(SystemExit) as e:
            main([cmd, "--help"])
        out = " ".join(capsys.readouterr().out.split())
        assert e.value.code == 0 and "missing folders are created" in out, cmd


# -- 4. the default install runs the README's quick start --------------------------------------
def test_default_install_has_the_sweep_packages(capsys):
    try:
        import tomllib
    except ImportError:                  # Python 3.10
        import tomli as tomllib
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    base = {d.split(">")[0].split("=")[0].strip() for d in project["dependencies"]}
    assert {"zarr", "dask", "distributed", "fsspec", "xarray"} <= base
    assert "sweep" in project["optional-dependencies"]    # pip install 'stickslip[sweep]' works
    assert main([]) == 2                                  # no command: the help
    out = capsys.readouterr().out
    assert "sweep" in out and "plot-map" in out           # always there, no extra needed


# -- 5. the sweep grid is never changed silently -----------------------------------------------
@pytest.mark.parametrize("grid, words", [
    (["--grid", "M=1:2:3"], ["--grid M", "M is an integer", "1, 1.5, 2"]),
    (["--grid", "N=1,2.5"], ["--grid N", "N is an integer", "1, 2.5"]),
    (["--grid", "eta=1:2:3", "--grid", "u0=0.1,0.2", "--grid", "eta=2:3:4"],
     ["--grid eta is given twice"]),
])
def test_grid_refuses_fractional_integers_and_repeated_axes(tmp_path, monkeypatch, capsys,
                                                          grid, words):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as e:
        main(["sweep", *grid])
    one_error((e.value.code, "", capsys.readouterr().err), *words)
    assert list(tmp_path.iterdir()) == []


def test_m_sharing_a_factor_with_n_is_computed_in_lowest_terms(tmp_path):
    """M = 1..6 at N = 3: M = 3 and 6 are the forcings 1/1 and 2/1, computed as such and
    listed in the store; the exponents agree with lyapunov() on the reduced oscillators."""
    n, transient = 300, 100
    rc, out, err = cli(["sweep", "--grid", "M=1:6:6", "--N", "3", "--eta", "2.0", "--n", n,
                        "--transient", transient, "--out", "m.zarr", "--no-progress"],
                       cwd=tmp_path)
    assert rc == 0, err
    ds = sweeps.open_sweep(tmp_path / "m.zarr")
    assert ds.attrs["coprime_reduced"] == "3/3 -> 1/1; 6/3 -> 2/1"
    for m, exponent in zip(ds["M"].values, ds["lyapunov"].values):
        g = math.gcd(int(m), 3)
        ref = ss.lyapunov(ss.Oscillator(eta=2.0, M=int(m) // g, N=3 // g), n, transient)
        assert exponent == pytest.approx(ref.exponent, rel=1e-9, abs=1e-12), m
    # the coprime points are what a grid of them alone gives, bit for bit
    alone = sweeps.sweep(ss.Oscillator(eta=2.0, N=3), {"M": [1, 2, 4, 5]}, n=n,
                         transient=transient, store=str(tmp_path / "alone.zarr"),
                         progress=False)
    assert "coprime_reduced" not in alone.attrs
    for v in sweeps.VARIABLES:
        np.testing.assert_array_equal(ds[v].values[[0, 1, 3, 4]], alone[v].values)


# -- 6. Ctrl-C: one behaviour for every command ------------------------------------------------
def interrupted(args, cwd, after: bytes | None, delay=0.5, timeout=90):
    """Run the command with stderr on a terminal (so that progress bars show), send it
    SIGINT `delay` s after `after` appeared on stderr (None: after `delay` s), and return
    (exit code, the last line on stderr, all of stderr, seconds from the signal to the
    command's end, to within the 0.1 s of a read)."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    p = subprocess.Popen([sys.executable, "-m", "stickslip", *map(str, args)], cwd=cwd,
                         stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    err, sent, start = b"", None, time.monotonic()
    try:
        while time.monotonic() - start < timeout:
            if select.select([master], [], [], 0.1)[0]:
                try:
                    chunk = os.read(master, 65536)
                except OSError:              # the command closed its terminal: it ended
                    chunk = b""
                if not chunk:
                    break
                err += chunk
            if sent is None and (after is None or after in err):
                sent = time.monotonic() + delay
            if sent is not None and sent <= time.monotonic() and p.poll() is None:
                p.send_signal(signal.SIGINT)
                sent, signalled = math.inf, time.monotonic()
        rc = p.wait(timeout=max(1.0, timeout - (time.monotonic() - start)))
        took = time.monotonic() - signalled if sent == math.inf else math.nan
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        os.close(master)
    text = err.decode(errors="replace")
    lines = [s for s in text.replace("\r", "\n").split("\n") if s.strip()]
    return rc, lines[-1] if lines else "", text, took


def assert_interrupted(result, *words):
    rc, last, text, _ = result
    assert rc == 130, text[-2000:]
    assert "Traceback" not in text and "Warning" not in text, text[-2000:]
    assert last.startswith("stickslip: interrupted: ") and text.count("stickslip:") == 1, last
    for w in words:
        assert w in last, (w, last)


def test_ctrl_c_sweep_says_the_same_command_resumes(tmp_path):
    args = ["sweep", "--grid", "eta=2.2:2.4:8", "--grid", "u0=0.25,0.5,0.8", "--M", "3",
            "--N", "5", "--n", "50000", "--transient", "500", "--chunks", "1,3", "--out", "s.zarr"]
    assert_interrupted(interrupted(args, tmp_path, after=b"chunk/s"), "chunks are kept in s.zarr",
                       "run the same command again to resume")
    done = sweeps.open_sweep(tmp_path / "s.zarr").attrs["chunks_done"]
    assert 0 <= done < 8


def test_ctrl_c_bifurcation_keeps_what_finished(tmp_path):
    args = ["bifurcation", "--range", "0.2", "3", "--num", "400", "--n", "100", "--transient",
            "20000", "-o", "b.nc"]
    assert_interrupted(interrupted(args, tmp_path, after=b"value"), "diagram points finished",
                       "in b.nc", "run the same command again")
    assert (tmp_path / "b.nc").exists()


def test_ctrl_c_reproduce_keeps_what_finished(tmp_path):
    assert_interrupted(interrupted(["reproduce", "--out", "figs"], tmp_path, after=b"figure"),
                       "finished in figs", "report.md", "run the same command again")
    assert (tmp_path / "figs" / "report.md").exists()


@pytest.mark.parametrize("command", [["lyapunov", *HUGE], ["map", *HUGE],
                                     ["poincare", "--transient-periods", str(10**9)],
                                     ["simulate", "--t-end", "1e9", "--dt", "1e6"]])
def test_ctrl_c_one_orbit_command(tmp_path, command):
    """A run of minutes, for its kernel a single call before issue 20: on a terminal it
    shows its progress bar once it has run a second (the signal is sent 0.5 s after the
    bar, so in the run, not in a start-up slowed by a loaded machine: a fixed 5 s from the
    start once fell in the imports), and Ctrl-C must end it within a second of the signal
    (the run is made in parts of ~0.1 s, and Python raises KeyboardInterrupt between two),
    not after the run; the bar is cleared, and nothing is written."""
    result = interrupted([*command, "-o", "o.nc"], tmp_path, after=b"%|", delay=0.5,
                         timeout=40)
    assert_interrupted(result, "nothing was written", "run the same command")
    assert result[3] < 1.0, f"exit {result[3]:.2f} s after the signal"
    assert not (tmp_path / "o.nc").exists()


def test_ctrl_c_lost_in_a_weakref_callback_is_delivered_again():
    """Python only prints a KeyboardInterrupt raised in a __del__ or weakref callback (the
    garbage collector runs them anywhere): seen as a reproduce that ran on after Ctrl-C."""
    import weakref
    from stickslip.face.cli.interrupt import kept_interrupts

    class Thing:
        pass

    def callback(_):
        raise KeyboardInterrupt
    caught, start = False, time.monotonic()
    with kept_interrupts():
        try:
            thing = Thing()
            ref = weakref.ref(thing, callback)
            del thing                                 # the callback runs here, and is lost
            while time.monotonic() - start < 5:       # ... and delivered again in this loop
                pass
        except KeyboardInterrupt:
            caught = True
    assert caught and time.monotonic() - start < 1 and ref() is None
