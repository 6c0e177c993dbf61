"""Sweeps of an n-DOF System over path parameters (issue 22): each point against the
one-value diagram (an independent run through bifurcation), resumption bit for bit,
Dask workers bit for bit, a one-mass System against the Oscillator's sweep."""

import distributed
import numpy as np
import pytest
from test_ndof import TWO

from stickslip import Oscillator, System, bifurcation, sweep
from stickslip.analysis.system_parameters import system_with
from stickslip.core.progress import done_array

from _sweep_helpers import old_system_record              # tests/ is on sys.path

GRID = {"forcing[0].frequency": [1.25, 1.3, 1.35], "contacts[0].belt": [0.9, 1.0]}
RUN = dict(n=10, transient=10, chunks=2, v0=[0.3, -0.2])
VARS = ("lyapunov", "lyapunov_error", "period", "motion")


@pytest.fixture(scope="module")
def ref(tmp_path_factory):
    path = tmp_path_factory.mktemp("sys") / "ref.zarr"
    return sweep(System(**TWO), GRID, store=str(path), **RUN).load(), path


def test_every_point_is_its_one_value_diagram(ref):
    ds, _ = ref
    s = System(**TWO)
    for i, f in enumerate(GRID["forcing[0].frequency"]):
        for j, b in enumerate(GRID["contacts[0].belt"]):
            one = bifurcation(system_with(s, "forcing[0].frequency", f), "contacts[0].belt",
                              [b], n=10, transient=10, v0=[0.3, -0.2])
            assert ds.lyapunov.values[i, j] == one.lyapunov.values[0]
            assert ds.period.values[i, j] == one.period.values[0]
            assert ds.motion.values[i, j] == one.motion.values[0]


def test_an_interrupted_store_resumes_bit_for_bit(ref, tmp_path):
    """A chunk left unmarked (a kill while it was written: its data half there) is
    computed again on the same call; the result equals the uninterrupted run bit for
    bit.  Other settings on that store are refused, naming them."""
    import zarr
    want, _ = ref
    path = tmp_path / "cut.zarr"
    sweep(System(**TWO), GRID, store=str(path), **RUN)
    group = zarr.open_group(str(path), mode="r+")
    group["lyapunov"][2:, :] = 123.0                   # a half-written chunk ...
    done_array(group)[1, 0] = 0                         # ... not marked done
    got = sweep(System(**TWO), GRID, store=str(path), **RUN).load()
    for v in VARS:
        np.testing.assert_array_equal(got[v].values, want[v].values)
    assert got.attrs["chunks_done"] == got.attrs["chunks_total"] == 2
    with pytest.raises(ValueError, match="other settings .*n"):
        sweep(System(**TWO), GRID, store=str(path), **{**RUN, "n": 11})


def test_a_store_of_an_older_system_record_is_refused_saying_so(ref, tmp_path):
    """A store whose System is recorded in the format before System.to_dict is refused
    with a message that names the store's version and what to do, not 'made with other
    settings' (the call is the same); a store of another System still says that, naming
    the parameter that differs by its path."""
    import zarr
    path = str(tmp_path / "old.zarr")
    sweep(System(**TWO), GRID, store=path, **RUN)
    zarr.open_group(path, mode="r+").attrs["system"] = old_system_record(System(**TWO))
    with pytest.raises(ValueError) as e:
        sweep(System(**TWO), GRID, store=path, **RUN)
    msg = str(e.value)
    assert "older stickslip" in msg and "stickslip_version: " in msg
    assert "remove the store" in msg and "other settings" not in msg
    # ... and names what differs in it, by path (not the two Systems' JSON, nor "system")
    with pytest.raises(ValueError, match=r"other settings \(system \(contacts\[1\].belt: "
                                         r"1.0 there, 0.9 here\)\)"):
        sweep(system_with(System(**TWO), "contacts[1].belt", 0.9), GRID, store=str(ref[1]),
              **RUN)
    with pytest.raises(ValueError, match=r"\(system \(stiffness\[0,1\]: -0.5 there, -0.4 "
                                         r"here\)\)"):
        sweep(system_with(System(**TWO), "stiffness[0,1]", -0.4), GRID, store=str(ref[1]),
              **RUN)


def test_plot_map_and_export_read_a_system_store(ref, tmp_path, capsys):
    """`stickslip export` and `plot-map` (open_sweep) read a System's sweep store (before:
    'cannot be read as a Zarr store: Consolidated metadata ... not found'); a basins
    store is named as one."""
    import pandas as pd

    from stickslip import basins
    from stickslip.face.cli import main
    from stickslip.sweeps import open_sweep
    want, path = ref
    got = open_sweep(str(path)).load()
    for v in VARS:
        np.testing.assert_array_equal(got[v].values, want[v].values)
    csv = tmp_path / "sys.csv"
    assert main(["export", str(path), "--out", str(csv)]) == 0
    table = pd.read_csv(csv)
    assert len(table) == want.lyapunov.size
    np.testing.assert_array_equal(table["lyapunov"].values, want.lyapunov.values.ravel())
    assert main(["plot-map", str(path), "--out", str(tmp_path / "m.png")]) == 0
    assert (tmp_path / "m.png").stat().st_size > 1000
    b = str(tmp_path / "b.zarr")
    basins(System(**TWO), [0.0, 0.5], [-0.4, 0.4], coordinates=("q0[0]", "v0[1]"), n=5,
           transient=5, store=b)
    capsys.readouterr()
    with pytest.raises(SystemExit):
        main(["plot-map", b, "--out", str(tmp_path / "b.png")])
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is a basins store, not a sweep store" in err[0]


def test_dask_workers_give_the_same_store(ref, tmp_path):
    want, _ = ref
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as c, distributed.Client(c) as cl:
        got = sweep(System(**TWO), GRID, store=str(tmp_path / "dask.zarr"), client=cl,
                    **RUN).load()
    for v in VARS:
        np.testing.assert_array_equal(got[v].values, want[v].values)


def test_one_mass_sweep_is_the_oscillators(tmp_path):
    """The one-mass System's sweep on its breakaway section along damping[0] has the
    Oscillator's periods and motions along lam (the seed's sweep of H)."""
    osc = Oscillator(eta=0.55, u0=1.0, lam=0.05)
    seed = sweep(osc, {"lam": [0.05, 0.12]}, n=40, transient=30, store=str(tmp_path / "o"),
                 progress=False).load()
    got = sweep(osc.system, {"damping[0]": [0.05, 0.12]}, n=40, transient=30,
                store=str(tmp_path / "s"), section="breakaway").load()
    np.testing.assert_array_equal(got.period.values, seed.period.values)
    np.testing.assert_array_equal(got.motion.values, seed.motion.values)


@pytest.mark.parametrize("kw, words", [
    (dict(grid={}), "grid must be a non-empty dict"),
    (dict(grid={"stiff[0]": [1.0]}), "is not a System parameter"),
    (dict(grid={"forcing[0].frequency": [1.3]}, x0=1.0), "x0 is for an Oscillator"),
    (dict(grid={"forcing[0].frequency": [1.3]}, chunks=0), "chunks must be an integer"),
    (dict(grid={"forcing[0].frequency": [1.3, -1.0]}), "values[1] = -1.0"),
    # one symmetric entry twice: the map would silently hold only the second axis
    (dict(grid={"stiffness[0,1]": [-0.5, -0.4], "stiffness[1,0]": [-0.5, -0.4]}),
     "'stiffness[0,1]' and 'stiffness[1,0]' are the same parameter (the matrix is symmetric"),
    (dict(grid={"mass[1]": [1.2, 1.3], "mass[1,1]": [1.2, 1.3]}),
     "'mass[1]' and 'mass[1,1]' are the same parameter"),
])
def test_bad_input_names_the_parameter(kw, words, tmp_path):
    with pytest.raises(ValueError) as e:
        sweep(System(**TWO), store=str(tmp_path / "x.zarr"), **kw)
    assert words in str(e.value)


def test_a_store_that_is_not_a_path_is_named():
    """store=None (as one might write for 'in memory'): one ValueError naming store, not
    a TypeError from os.fspath."""
    with pytest.raises(ValueError, match=r"store must be a path \(a local Zarr store\); "
                                         r"got None"):
        sweep(System(**TWO), {"forcing[0].frequency": [1.3]}, n=5, transient=5, store=None)
