"""Every bad input through the API and the CLI gives a clear message naming the parameter
(issue 6).  The cases are listed, with their messages, in docs/verification.md."""

import shlex
import subprocess
import sys

import pytest

from verification.bad_inputs import API_CASES, CLI_CASES, cli_message


def test_there_are_at_least_thirty_cases():
    assert len(API_CASES) + len(CLI_CASES) >= 30 and len(API_CASES) >= 30


@pytest.mark.parametrize("what, call, names", API_CASES, ids=[c[0] for c in API_CASES])
def test_api_bad_input_raises_value_error_naming_the_parameter(what, call, names):
    with pytest.raises(ValueError) as exc:
        call()
    msg = str(exc.value)
    for name in names:
        assert name in msg, (what, msg)
    assert "\n" not in msg


@pytest.fixture(scope="module")
def store_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("stores")
    (d / "foreign.zarr").write_text("not a zarr store\n")
    return d


@pytest.mark.parametrize("cmd, names", CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_cli_bad_input_is_one_line_exit_2(cmd, names, store_dir, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                    # nothing may be written anywhere else
    code, err = cli_message(shlex.split(cmd.format(tmp=store_dir)))
    assert code == 2, (cmd, code, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("stickslip: error:"), err
    assert "Traceback" not in err
    for name in names:
        assert name in lines[0], (cmd, err)
    assert list(tmp_path.iterdir()) == []          # refused before any output


def test_cli_bad_input_in_a_real_process(tmp_path):
    """The installed entry point: exit status 2, one line on stderr, no traceback."""
    p = subprocess.run([sys.executable, "-m", "stickslip", "lyapunov", "--xfs", "-1"],
                       capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert p.returncode == 2
    assert p.stderr.strip().count("\n") == 0 and "xfs" in p.stderr
    assert "Traceback" not in p.stderr
