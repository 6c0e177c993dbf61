"""The stickslip command: every subcommand writes data and a figure; bad options fail in one
line with exit code 2."""

import subprocess
import sys
import types

import numpy as np
import pytest
import xarray as xr

import stickslip as ss
from stickslip.face import cli
from stickslip.face.cli import build_parser, main

PAPER = ["--eta", "2.304", "--M", "3", "--N", "5"]


def test_lyapunov_command_matches_api(tmp_path, capsys):
    out = tmp_path / "l.nc"
    assert main(["lyapunov", *PAPER, "--n", "3000", "-o", str(out)]) == 0
    ds = xr.load_dataset(out, engine="scipy")
    ref = ss.lyapunov(ss.Oscillator(eta=2.304, M=3, N=5), 3000)
    assert ds.attrs["exponent"] == pytest.approx(ref.exponent, rel=1e-12)
    np.testing.assert_allclose(ds["running"].values, ref.running)
    assert (tmp_path / "l.png").stat().st_size > 1000
    assert f"{ref.exponent:.6g}" in capsys.readouterr().out


def test_simulate_map_poincare_write_files(tmp_path):
    assert main(["simulate", *PAPER, "--t-end", "60", "--dt", "0.1",
                 "-o", str(tmp_path / "s.nc"), "--figure", str(tmp_path / "s.pdf")]) == 0
    s = xr.load_dataset(tmp_path / "s.nc", engine="scipy")
    traj = ss.simulate(ss.Oscillator(eta=2.304, M=3, N=5), 60, dt=0.1)
    np.testing.assert_allclose(s["x"].values, traj.x)
    assert len(s["event"]) == len(traj.events) and (tmp_path / "s.pdf").exists()

    assert main(["map", *PAPER, "--n", "200", "-o", str(tmp_path / "m.csv"),
                 "--no-figure"]) == 0
    import pandas as pd
    m = pd.read_csv(tmp_path / "m.csv")
    orbit = ss.stick_slip_map(ss.Oscillator(eta=2.304, M=3, N=5), 200)
    np.testing.assert_allclose(m["x"].values, orbit.x, atol=1e-12)
    assert not (tmp_path / "m.png").exists()

    assert main(["poincare", *PAPER, "--n", "100", "--phase", "1.0",
                 "-o", str(tmp_path / "p.nc")]) == 0
    p = xr.load_dataset(tmp_path / "p.nc", engine="scipy")
    sec = ss.poincare_section(ss.Oscillator(eta=2.304, M=3, N=5), 100, phase=1.0)
    np.testing.assert_allclose(p["x"].values, sec.x)


def test_bifurcation_command(tmp_path, capsys):
    out = tmp_path / "b.nc"
    assert main(["bifurcation", "--M", "1", "--N", "3", "--range", "2.40", "2.50",
                 "--num", "6", "--n", "20", "--transient", "100", "--follow", "both",
                 "-o", str(out)]) == 0
    # issue 19: each sweep counts its own 6 values (not "periodic: 12" for 6 values)
    counts = capsys.readouterr().out
    for sweep in ("forward", "backward"):
        line = counts.split(f"{sweep}: ", 1)[1].split(";")[0].split("\n")[0]
        assert sum(int(c.split(": ")[1]) for c in line.split(", ")) == 6, counts
    ds = xr.load_dataset(out, engine="scipy")
    ref = ss.bifurcation(ss.Oscillator(M=1, N=3), "eta", np.linspace(2.4, 2.5, 6), n=20,
                         transient=100, follow="both")
    np.testing.assert_allclose(ds["x"].values, ref["x"].values)
    assert ds.attrs["follow"] == "both" and (tmp_path / "b.png").exists()


@pytest.mark.parametrize("argv, word", [
    (["simulate", "--eta", "-1"], "eta"),
    (["map", "--M", "2", "--N", "4"], "coprime"),
    (["lyapunov", "--n", "0"], "n must"),
    (["bifurcation", "--range", "1", "2", "--parameter", "mass"], "parameter"),
    (["bifurcation", "--range", "1"], "--range"),
    (["poincare", "--eta", "abc"], "--eta"),
    (["simulate", "-o", "x.txt"], ".nc or .csv"),
    (["map", "--harmonic", "0.1"], "--harmonic"),
    (["nosuch"], "invalid choice"),
])
def test_bad_options_one_line_exit_2(argv, word, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("stickslip: error:") and word in err
    assert "Traceback" not in err


def test_entry_point_no_traceback(tmp_path):
    r = subprocess.run([sys.executable, "-m", "stickslip", "simulate", "--xfs", "1"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [r.stderr.strip()]
    assert "xfs must be >= xfk" in r.stderr


def test_help_has_examples(capsys):
    for cmd in ("simulate", "map", "lyapunov", "poincare", "bifurcation", "reproduce"):
        with pytest.raises(SystemExit) as e:
            main([cmd, "--help"])
        assert e.value.code == 0
        assert "example:" in capsys.readouterr().out


def test_command_groups_register_their_subcommands(monkeypatch):
    """The parser is built from the command-group modules: a new group's register(sub)
    is all it takes to add its subcommands."""
    fake = types.ModuleType("plane_group")

    def register(sub):
        sub.add_parser("plane").set_defaults(func=lambda args: None)
    fake.register = register
    monkeypatch.setattr(cli, "GROUPS", (*cli.GROUPS, fake))
    args = build_parser().parse_args(["plane"])
    assert callable(args.func)


def test_lam_is_described_as_the_papers_damping(capsys):
    # issue 19, item 15: lam = c/(m omega_0) is twice the damping ratio (critical at 2);
    # the help called it "the damping ratio"
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    lam = text.rsplit("--lam LAM", 1)[1].split("--xfk", 1)[0]
    assert "c/(m omega_0)" in lam and "critical at 2" in lam and "damping ratio" not in lam
    from stickslip.core.metadata import variable_attrs
    assert "damping ratio" not in variable_attrs("lam")["long_name"]
