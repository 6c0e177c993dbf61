import numpy as np
import pytest

import stickslip as ss


@pytest.fixture(scope="session")
def paper_osc():
    """Fig. 4: M=3, N=5, eta=2.304, other parameters eq. (22)."""
    return ss.Oscillator(eta=2.304, M=3, N=5)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
