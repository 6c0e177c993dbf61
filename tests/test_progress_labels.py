"""A single-orbit run's progress bar names the work the user asked for."""
import pytest

import stickslip as ss
from stickslip.core import _runner


@pytest.fixture
def labels(monkeypatch):
    seen = []
    real = _runner.progress_bar

    def recording(progress, total, unit, desc, **kw):
        seen.append(desc)
        return real(progress, total, unit, desc, **kw)

    monkeypatch.setattr(_runner, "progress_bar", recording)
    return seen


def test_lyapunov_bar_says_lyapunov_and_map_bar_says_map(labels):
    osc = ss.Oscillator()
    ss.lyapunov(osc, n=20, transient=5)
    ss.stick_slip_map(osc, n=20, transient=5)
    assert labels == ["lyapunov", "map"]
