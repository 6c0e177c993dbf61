"""Attractors and basins of an n-DOF System over a plane of start states (issue 22),
against the seed's (the Oscillator's AttractorMapper on the 1-DOF engine) for a one-mass
System, and against independent orbits (find_orbit) for two masses."""

import json

import numpy as np
import pytest
from test_ndof import TWO

from stickslip import Oscillator, System, attractors, basins, find_orbit

OSC = Oscillator(eta=2.46, M=1, N=3)     # two coexisting period-1 attractors (Fig. 3(b))


def test_one_mass_basins_are_the_seeds():
    """Over the (x0, v0) plane at t0 = 0, the one-mass System's basins on the plane
    ("q0[0]", "v0[0]") partition the starts exactly as the seed's basins do (the labels
    may be numbered otherwise), with two attractors of period 1 both ways."""
    a, b = np.linspace(-2, 2, 6), np.linspace(-1, 2, 6)
    seed = basins(OSC, x0=a, v0=b, t0=0.0, n=50, transient=100, progress=False)
    ds = basins(OSC.system, a, b, coordinates=("q0[0]", "v0[0]"), n=50, transient=100)
    s, d = seed.attractor.values.ravel(), ds.attractor.values.ravel()
    assert set(s) == {0, 1} and set(d) == {0, 1}
    pairs = set(zip(s, d))
    assert len(pairs) == 2 and len({p[0] for p in pairs}) == len({p[1] for p in pairs}) == 2
    assert ds.attractor.dims == ("q0_0", "v0_0")
    assert all(e["period"] == 1 for e in json.loads(ds.attrs["catalogue"]))


def test_two_mass_attractors_are_its_orbits():
    """TWO at frequency 1.3 has a stable period-1 and a stable period-2 orbit (find_orbit);
    attractors from starts on both plus random ones find exactly these two, each with
    its cycle states those of the orbit (1e-6), and a basin over ("q0[0]", "v0[1]")
    labels the orbit's own start with its attractor."""
    s = System(**TWO)
    one = find_orbit(s, q0=[0.466, 1.534], v0=[1.119, -0.492])
    cat = attractors(s, starts=[(one.q, one.v), (np.zeros(2), np.array([0.3, -0.2]))],
                     n=20, transient=40)
    periods = sorted(e.period for e in cat.attractors)
    assert periods == [1, 2]
    e1 = next(e for e in cat.attractors if e.period == 1)
    np.testing.assert_allclose(e1.states[0], np.concatenate([one.q, one.v]), atol=1e-6)
    e2 = next(e for e in cat.attractors if e.period == 2)
    orb2 = find_orbit(s, q0=e2.states[0][:2], v0=e2.states[0][2:], periods=2)
    gap = np.abs(orb2.states[:, None, :] - e2.states[None]).max(axis=2).min(axis=1)
    assert np.all(gap < 1e-6) and orb2.stable
    assert cat.labels[0] == e1.label and cat.labels[1] == e2.label


def test_a_tail_without_a_period_is_unresolved_not_one_merged_attractor():
    """A contracting tail whose period is not found yet (no transient: "periodic" by its
    negative exponent, period 0) has no cycle to match: unresolved (-1), as the seed's
    catalogue has it.  Before, such tails were 'periodic, period 0' attractors matched by
    overlapping boxes: 16 starts reaching TWO's two orbits came out as one attractor.
    Checked against the same starts after a long transient: starts sharing a label reach
    one attractor."""
    s = System(**TWO)
    short = attractors(s, starts=16, n=100, transient=0)
    assert not [e for e in short.attractors if e.kind == "periodic" and e.period == 0]
    long = attractors(s, starts=short.starts, n=20, transient=200)
    assert sorted(e.period for e in long.attractors) == [1, 2]      # both orbits reached
    for label in set(short.labels[short.labels >= 0]):
        assert len(set(long.labels[short.labels == label])) == 1


@pytest.mark.parametrize("call, words", [
    (lambda s: basins(s, [0, 1], [0, 1], coordinates=("q0[0]", "w0[1]")),
     "'w0[1]' must be 'q0[i]' or 'v0[i]'"),
    (lambda s: basins(s, [0, 1], [0, 1], coordinates=("q0[0]", "q0[0]")), "must differ"),
    (lambda s: basins(s, [0, 1], [1, 0], coordinates=("q0[0]", "v0[1]")),
     "strictly increasing"),
    (lambda s: basins(s, [0, 1], None, coordinates=("q0[0]", "v0[1]")), "coordinates:"),
    (lambda s: basins(s, [0, 1], [0, 1], coordinates=("q0[0]", "v0[5]")), "i in [0, 1]"),
    (lambda s: basins(Oscillator(), [0, 1], [0, 1], coordinates=("q0[0]", "v0[0]")),
     "coordinates and base are for a System"),
    (lambda s: attractors(s, starts=[([0.0], [0.0, 0.0])]), "starts[0]: q0 must be"),
    (lambda s: basins(s, [0, 1], [0, 1], coordinates=("q0[0]", "v0[1]"), base=([0.0], None)),
     "base = (q0, v0): q0 must be a finite vector of 2"),
    (lambda s: basins(s, [0, 1], [0, 1], coordinates=("q0[0]", "v0[1]"), base=5),
     "base must be a pair (q0, v0)"),
    (lambda s: attractors(System(**{**TWO, "forcing": []})), "forcing: the stroboscopic map"),
], ids=lambda x: x if isinstance(x, str) else "")
def test_bad_input_names_the_parameter(call, words):
    with pytest.raises(ValueError) as e:
        call(System(**TWO))
    assert words in str(e.value)


def test_two_mass_basins_store_resumes_bit_identical(tmp_path, monkeypatch):
    """basins of a System with store= (batches of 16 starts, done marks as a sweep's):
    the labels and convergence are those in memory; a run killed after its first batch
    and called again computes only the rest and gives the same arrays; a store made with
    other settings is refused; progress=True gives the same labels."""
    from stickslip.analysis.attractors.system import SystemAttractorMapper
    s = System(**TWO)
    a, b = np.linspace(-0.5, 0.5, 5), np.linspace(-0.4, 0.4, 4)     # 20 starts: 2 batches
    kw = dict(coordinates=("q0[0]", "v0[1]"), n=20, transient=40)
    mem = basins(s, a, b, **kw)
    assert len(json.loads(mem.attrs["catalogue"])) >= 1
    calls, real = [], SystemAttractorMapper.map

    def killed(self, starts):
        calls.append(len(starts))
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(self, starts)
    monkeypatch.setattr(SystemAttractorMapper, "map", killed)
    path = tmp_path / "b.zarr"
    with pytest.raises(KeyboardInterrupt):
        basins(s, a, b, store=path, **kw)
    calls.clear()
    monkeypatch.setattr(SystemAttractorMapper, "map",
                        lambda self, st: (calls.append(len(st)), real(self, st))[1])
    got = basins(s, a, b, store=path, **kw)
    assert calls == [4]                              # only the second batch
    for name in ("attractor", "convergence"):
        assert np.array_equal(got[name].values, mem[name].values)
    assert got.attrs["catalogue"] == mem.attrs["catalogue"]
    with pytest.raises(ValueError, match="other parameters.*n="):
        basins(s, a, b, store=path, **{**kw, "n": 21})
    bar = basins(s, a, b, progress=True, **kw)
    assert np.array_equal(bar.attractor.values, mem.attractor.values)


def test_a_basins_store_of_another_system_names_what_differs(tmp_path):
    """Resumed with another System, a basins store's refusal names the differing
    parameter by path, not the two Systems as JSON text (kilobytes for a chain)."""
    from stickslip.analysis.system_parameters import system_with
    s, path = System(**TWO), str(tmp_path / "b.zarr")
    kw = dict(coordinates=("q0[0]", "v0[1]"), n=5, transient=5, store=path)
    basins(s, [0.0, 0.5], [-0.4, 0.4], **kw)
    with pytest.raises(ValueError) as e:
        basins(system_with(s, "forcing[0].amplitude", 0.5), [0.0, 0.5], [-0.4, 0.4], **kw)
    assert "other parameters (system (forcing[0].amplitude: 0.6 there, 0.5 here))" \
        in str(e.value) and '"mass"' not in str(e.value)


def test_a_basins_store_of_an_older_system_record_is_refused_saying_so(tmp_path):
    """A System's basins store whose System is recorded in the format before
    System.to_dict: refused saying it was made by an older stickslip and what to do,
    not 'made with other parameters' (the call is the same)."""
    import zarr
    from _sweep_helpers import old_system_record              # tests/ is on sys.path

    from stickslip.core.progress import PROGRESS
    s, path = System(**TWO), str(tmp_path / "old.zarr")
    kw = dict(coordinates=("q0[0]", "v0[1]"), n=5, transient=5, store=path)
    basins(s, [0.0, 0.5], [-0.4, 0.4], **kw)
    progress = zarr.open_group(path, mode="r+")[PROGRESS]
    progress.attrs["spec"] = {**progress.attrs["spec"], "system": old_system_record(s)}
    with pytest.raises(ValueError) as e:
        basins(s, [0.0, 0.5], [-0.4, 0.4], **kw)
    assert "older stickslip" in str(e.value) and "remove the store" in str(e.value)
    assert "other parameters" not in str(e.value)
