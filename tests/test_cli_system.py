"""`stickslip system SPEC.json`: a System read from a JSON file, simulated exactly; its
data are the API's, bit for bit, and a bad file or option is one line naming it."""

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from test_ndof import THREE

from stickslip import System, simulate
from stickslip.face.cli import main

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "two_masses.json"


def test_the_example_file_runs_as_the_api(tmp_path, capsys):
    """The shipped example, run by the command, gives the API's samples and events bit for
    bit, a figure, and attrs["system"] that rebuilds the System of the file."""
    out = tmp_path / "r.nc"
    assert main(["system", str(EXAMPLE), "--t-end", "60", "--dt", "0.1", "-o", str(out)]) == 0
    ds = xr.load_dataset(out)
    s = System.from_dict(json.loads(EXAMPLE.read_text()))
    tr = simulate(s, 60.0, q0=[0.0, 0.0], dt=0.1)
    np.testing.assert_array_equal(ds.q.values, tr.q)
    np.testing.assert_array_equal(ds.event_time.values, tr.events.time)
    np.testing.assert_array_equal(ds.event_contact.values, tr.events.contact)
    assert list(ds.event_kind.values) == list(tr.events.kind)
    assert System.from_dict(json.loads(ds.attrs["system"])).to_dict() == s.to_dict()
    assert (tmp_path / "r.png").stat().st_size > 1000
    assert f"{len(tr.events)} switching events" in capsys.readouterr().out


def test_a_direction_contact_and_a_start_from_the_command_line(tmp_path):
    """THREE (a contact along a direction between two masses) written to a file with
    System.to_dict, started from --q0/--v0: the API's events from the same start."""
    spec = tmp_path / "three.json"
    spec.write_text(json.dumps(System(**THREE).to_dict()))
    out = tmp_path / "t.nc"
    assert main(["system", str(spec), "--t-end", "40", "--q0", "0.1,0,-0.2", "--v0",
                 "0.8,0.3,0.0", "-o", str(out), "--no-figure"]) == 0
    tr = simulate(System(**THREE), 40.0, q0=[0.1, 0.0, -0.2], v0=[0.8, 0.3, 0.0])
    np.testing.assert_array_equal(xr.load_dataset(out).event_time.values, tr.events.time)


@pytest.mark.parametrize("content, args, words", [
    (None, [], "SPEC: cannot read"),
    ("{mass: 1}", [], "is not JSON"),
    ('{"mass": [1.0]}', [], "missing key 'stiffness'"),
    ('{"mass": [1], "stiffness": [1], "contacts": [{"dof": 0, "friction": null}]}', [],
     "contacts[0].friction must be a friction law"),
    (EXAMPLE.read_text(), ["--q0", "1,2,3"], "--q0 must have 2 entries"),
    (EXAMPLE.read_text(), ["--v0", "a,b"], "--v0 must be 2 comma-separated numbers"),
])
def test_a_bad_spec_or_start_is_one_line(tmp_path, capsys, content, args, words):
    spec = tmp_path / "s.json"
    if content is not None:
        spec.write_text(content)
    with pytest.raises(SystemExit) as e:
        main(["system", str(spec), *args, "-o", str(tmp_path / "x.nc")])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("stickslip: error: ") and words in err[0], err
    assert not (tmp_path / "x.nc").exists()


def test_a_run_cut_short_says_where_it_stopped(tmp_path, capsys):
    """A System whose run the event search gives up on (a stiff mode, stiffness 1e10):
    the summary gives the span actually run, not [0, t_end], and one 'stickslip:
    warning:' line says why, not a Python warning with a source line."""
    spec = tmp_path / "stiff.json"
    data = json.loads(EXAMPLE.read_text())
    data["stiffness"] = [[1e10, -0.5], [-0.5, 0.8]]
    spec.write_text(json.dumps(data))
    assert main(["system", str(spec), "--t-end", "100", "-o", str(tmp_path / "s.nc"),
                 "--no-figure"]) == 0
    out, err = capsys.readouterr()
    assert "in [0, 2.00001e-05]; stopped: step limit" in out
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("stickslip: warning: simulate stopped at")
