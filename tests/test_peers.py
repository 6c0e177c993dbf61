"""The benchmark's peers (benchmarks/peers.py) compute the same motion as the engine, so the
speed comparison of benchmarks/bench_engine.py compares like with like.

Both peers are written from the paper without the engine's kernels; here they must reproduce
the engine's first events (kinds exactly, times to their own accuracy) at the paper's chaotic
case and at a damped case, and the engine's map iterates (breakaway times).
"""

import sys
from pathlib import Path

import numpy as np
import pytest

import stickslip as ss

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from peers import ClosedFormPeer, IvpPeer  # noqa: E402

N_EVENTS = 12
# peer (a) integrates at rtol 1e-10; peer (b) evaluates the closed form and refines roots
# with brentq to 1e-14: these bound their event-time errors over a dozen events
TOL = {IvpPeer: 1e-8, ClosedFormPeer: 1e-12}
CASES = [dict(eta=2.304, M=3, N=5), dict(eta=2.304, M=3, N=5, lam=0.1)]


def _engine_events(osc, n):
    ev = ss.simulate(osc, 400.0, max_events=n).events
    return ev.time[:n], list(ev.kind[:n]), ev.x[:n]


@pytest.mark.parametrize("kw", CASES)
@pytest.mark.parametrize("peer", [IvpPeer, ClosedFormPeer])
def test_peer_events_match_engine(peer, kw):
    osc = ss.Oscillator(**kw)
    t, kinds, x = _engine_events(osc, N_EVENTS)
    got = peer(osc).events(N_EVENTS)
    assert [g[2] for g in got] == kinds
    np.testing.assert_allclose([g[0] for g in got], t, rtol=0, atol=TOL[peer])
    np.testing.assert_allclose([g[1] for g in got], x, rtol=0, atol=10 * TOL[peer])


def test_peer_breakaways_are_the_engine_map_iterates():
    osc = ss.Oscillator(eta=2.304, M=3, N=5)
    orbit = ss.stick_slip_map(osc, 10, transient=0)
    np.testing.assert_allclose(ClosedFormPeer(osc).breakaways(10), orbit.t, rtol=0,
                               atol=1e-11)


def test_peers_reject_unsupported_damping():
    with pytest.raises(ValueError, match="lam"):
        IvpPeer(ss.Oscillator(lam=2.5))
