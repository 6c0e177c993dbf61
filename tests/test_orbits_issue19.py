"""Issue 19, periodic orbits and continuation: repeated orbits, branch switching from any
point of a cycle, steps and closed loops, planes, misplaced doublings, slip-only motion,
ends at bounds and the order of the special points."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from test_orbits import HYST, wrap

from stickslip import Oscillator, continuation, find_orbit, periodic_orbits, stick_slip_map
from stickslip.analysis.orbits import find_strobe_orbit
from stickslip.analysis.orbits.continuation import _returned
from stickslip.analysis.orbits.problem import BranchPoint, Problem, bound_reason
from stickslip.analysis.orbits.result import SpecialPoint
from stickslip.analysis.orbits.special import born_orbit
from stickslip.face.cli import main

ROOT = Path(__file__).resolve().parents[1]
CASCADE = Oscillator(eta=1.9575, M=1, N=1)      # the period-5 attractor of Fig. 6
SLIP = Oscillator(eta=2.0, M=1, N=1, u0=3.0)    # reverses at belt speed, never sticks
LOOP = ["continue", "--M", "1", "--N", "3", "--eta", "2.45", "--parameter", "eta",
        "--range", "2.3", "2.6"]


@pytest.fixture(scope="module")
def cycle5():
    return stick_slip_map(CASCADE, 5, transient=3000)


@pytest.fixture(scope="module")
def cascade(cycle5):
    """The period-5 branch continued from the cycle's last point (the point from which
    branch switching failed), its doubling, the period-10 branch born there and its
    doubling."""
    orb = find_orbit(CASCADE, phi=float(cycle5.phi[-1]), period=5,
                     direction=int(cycle5.direction[-1]))
    branch = continuation(orb, "eta", (1.95, 1.962))
    pd = next(sp for sp in branch.special if sp.kind == "period-doubling")
    child = continuation(branch, at=pd)
    pd2 = next(sp for sp in child.special if sp.kind == "period-doubling")
    return branch, pd, child, pd2


@pytest.fixture(scope="module")
def xv_branch():
    """The period-1 orbit of HYST continued in xv: it snakes through five folds and ends at a
    grazing of its stick."""
    return continuation(find_orbit(HYST, period=1), "xv", (0.65, 1.4), ds_max=0.05)


# -- 1. an orbit of smaller period is not a period-p orbit ----------------------------------

def test_find_orbit_refuses_a_repeated_orbit_and_names_its_minimal_period(cycle5):
    phi = float(cycle5.phi[0])
    with pytest.raises(ValueError, match=r"^period: .*minimal period 5, not 10.*period=5"):
        find_orbit(CASCADE, phi=phi, period=10, direction=-1)
    with pytest.raises(ValueError, match=r"minimal period 1, not 999.*period=1"):
        find_orbit(HYST, period=999)
    with pytest.raises(ValueError, match="period"):
        find_orbit(HYST, period=1001)           # the bound on periods
    orb = find_orbit(CASCADE, phi=phi, period=5, direction=-1)
    assert orb.period == 5 and orb.stable
    # a hand-made period-10 label on it cannot be continued (its m = m_5^2 would give a
    # false fold where the period-5 orbit doubles)
    twice = dataclasses.replace(orb, period=10)
    with pytest.raises(ValueError, match=r"^orb: .*minimal period 5, not 10"):
        continuation(twice, "eta", (1.95, 1.962))
    # periodic_orbits(period=10) lists no period-5 orbit, periodic_orbits(period=5) has two
    assert len(periodic_orbits(CASCADE, period=5, n_grid=512)) == 2
    for o in periodic_orbits(CASCADE, period=10, n_grid=512):
        assert all(abs(wrap(o.phi[q] - o.phi[0])) > 1e-9 for q in (1, 2, 5))


# -- 2. branch switching from every point of the cycle --------------------------------------

def test_branch_switching_works_from_every_point_of_the_cycle(cascade):
    branch, pd, child, pd2 = cascade
    # the case: the branch continued from the cycle's last point
    assert child.attrs["period"] == 10 and np.all(child.eta.values >= pd.value)
    for doubling in (pd, pd2):
        o = doubling.orbit
        born = []
        for j in range(o.period):
            turned = find_orbit(o.osc, phi=float(o.phi[j]), period=o.period,
                                direction=int(o.direction[j]))
            c, side = born_orbit(SpecialPoint("period-doubling", "eta", doubling.value,
                                              turned))
            assert c.period == 2 * o.period and side == 1
            born.append(np.sort(c.phi))
        # the same orbit whichever point the cycle was solved at
        for phis in born[1:]:
            assert np.allclose(phis, born[0], atol=1e-5)


# -- 3. steps and closed loops --------------------------------------------------------------

def test_a_first_step_longer_than_the_range_is_refused():
    orb = find_orbit(HYST, period=1)
    for ds in (10.0, 1.0):
        with pytest.raises(ValueError, match=r"ds must be in \(0, 0.3\]"):
            continuation(orb, "eta", (2.3, 2.6), ds=ds)
    b = continuation(orb, "eta", (2.3, 2.6), ds=0.3)     # at most ds_max from the start
    assert [sp.kind for sp in b.special].count("fold") == 2
    assert sorted(sp.detail for sp in b.special if sp.kind == "end") == \
        ["reached eta = 2.3", "reached eta = 2.6"]


def _point(problem, phi, mu):
    pt = problem.at_value(BranchPoint(u=np.array([phi, mu]), walk=None), mu)
    assert pt is not None and problem.tangent(pt, np.array([0.0, 1.0]))
    return pt


def test_a_closed_loop_is_confirmed_by_the_corrector():
    """A chord passing the start within a quarter step, heading the same way, is not enough:
    the branch must come back to the start itself, not to another sheet nearby."""
    problem = Problem(HYST, "eta", 1, -1)
    sheets = sorted((o for o in periodic_orbits(HYST, period=1) if o.direction[0] == -1
                     and o.stable), key=lambda o: o.phi[0])
    start_orb = find_orbit(HYST, period=1)
    other = next(o for o in sheets if abs(wrap(o.phi[0] - start_orb.phi[0])) > 1e-3)
    gap = abs(wrap(other.phi[0] - start_orb.phi[0]))
    start = _point(problem, start_orb.phi[0], 2.45)
    far = [_point(problem, start_orb.phi[0], v) for v in (2.40, 2.35)]
    # a step on the other stable sheet across eta = 2.45, long enough to pass the start
    a, b = (_point(problem, other.phi[0], v) for v in (2.449, 2.451))
    ds = 8 * gap
    assert not _returned(problem, [start, *far, a, b], ds)
    # a step on the start's own sheet across it: back at the start
    a, b = (_point(problem, start_orb.phi[0], v) for v in (2.449, 2.451))
    assert _returned(problem, [start, *far, a, b], 0.01)


# -- 4. a plane of one parameter ------------------------------------------------------------

def test_repeated_parameters_are_refused_by_the_api_and_the_cli(tmp_path, capsys):
    loop = continuation(find_orbit(HYST, period=1), "eta", (2.3, 2.6))
    fold = next(sp for sp in loop.special if sp.kind == "fold")
    with pytest.raises(ValueError, match=r"parameters\[1\] must differ from parameters\[0\]"):
        continuation(fold, ("eta", "eta"), ((2.3, 2.6), (2.3, 2.6)))
    with pytest.raises(SystemExit) as e:
        main([*LOOP, "--curve", "fold", "--parameter2", "eta", "--range2", "2.3", "2.6",
              "-o", str(tmp_path / "f.nc")])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("stickslip: error: --parameter2 must differ from --parameter")
    assert len(err.splitlines()) == 1


# -- 6. slip-only motion --------------------------------------------------------------------

def test_find_orbit_points_to_find_strobe_orbit_for_motion_that_never_sticks():
    for guess in ({}, {"phi": 1.0}, {"phi": 1.0, "period": 3}):
        with pytest.raises(ValueError, match=r"never sticks.*find_strobe_orbit\(osc, x, v"):
            find_orbit(SLIP, **guess)
    strobe = find_strobe_orbit(SLIP, x=0.0, v=0.0)
    assert strobe.stable and "stick" not in strobe.signature
    assert "reversal" in strobe.signature
    # its continuation takes parameter steps: one beyond the range is refused too
    with pytest.raises(ValueError, match=r"ds must be in \(0, 0.2\]"):
        continuation(strobe, "eta", (1.9, 2.1), ds=10.0)
    # both are shown in the README's section and the guide
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Periodic orbits and continuation")[1].split("\n## ")[0]
    guide = (ROOT / "docs" / "guide.md").read_text()
    part = guide.split("## Periodic orbits and continuation")[1].split("\n## ")[0]
    for text in (section, part):
        assert "find_orbit(" in text and "find_strobe_orbit(" in text


# -- 12. a doubling of another branch -------------------------------------------------------

def test_a_doubling_of_another_branch_is_named(cascade):
    _, pd, _, _ = cascade
    other = continuation(find_orbit(HYST, period=1), "eta", (2.44, 2.46), max_points=6)
    with pytest.raises(ValueError, match=r"^at: the period doubling at eta = 1.959.* not on "
                                         r"this branch"):
        continuation(other, at=pd)


# -- 13. options that would be ignored ------------------------------------------------------

@pytest.mark.parametrize("extra, named", [
    (["--parameter2", "u0", "--range2", "0.2", "0.3"], "--parameter2 and --range2"),
    (["--range2", "0.2", "0.3"], "--range2"),
    (["--parameter2", "u0"], "--parameter2")])
def test_plane_options_without_curve_are_refused(tmp_path, capsys, extra, named):
    with pytest.raises(SystemExit) as e:
        main([*LOOP, *extra, "-o", str(tmp_path / "b.nc")])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"stickslip: error: {named} only apply with --curve")
    assert len(err.splitlines()) == 1
    assert not (tmp_path / "b.nc").exists()


# -- 14. ends at bounds, and the order of the special points --------------------------------

def test_a_grazing_curve_reaches_the_edges_it_names(xv_branch):
    g = next(sp for sp in xv_branch.special if sp.kind == "grazing-stick")
    curve = continuation(g, ("xv", "eta"), ((0.65, 1.4), (2.42, 2.48)))
    eta = curve.eta.values
    assert eta.min() == pytest.approx(2.42, abs=1e-12)
    assert eta.max() == pytest.approx(2.48, abs=1e-12)
    ends = [sp.detail for sp in curve.special if sp.kind == "end"]
    assert sorted(ends) == ["reached eta = 2.42", "reached eta = 2.48"]
    assert np.all(np.abs(curve.z.values) < 1e-10)
    # where the point on a bound does not converge, the end says where it stopped
    text = bound_reason("eta", 2.42, 2.4245477713)
    assert "eta = 2.424547771" in text and not text.startswith("reached")


def test_special_points_are_listed_along_the_branch(xv_branch):
    """The branch snakes (five folds) and ends at a grazing: listed by parameter value, that
    end sat between two folds."""
    special = xv_branch.special
    assert special[0].kind == "end" and special[-1].kind == "end"
    assert [sp.kind for sp in special].count("fold") == 5
    xv, phi = xv_branch.xv.values, xv_branch.phi.values
    # each special point's place along s: the nearest branch point in (xv, phi)
    at = [int(np.argmin(np.abs(xv - sp.value) + np.abs(wrap(phi - sp.orbit.phi[0]))))
          for sp in special]
    assert at == sorted(at)
    # folds alternate: the branch turns back at each
    folds = [sp.value for sp in special if sp.kind == "fold"]
    steps = np.sign(np.diff(folds))
    assert np.all(steps[1:] == -steps[:-1])


def test_subperiod_gap_tells_a_repeated_orbit_from_a_true_one(cascade):
    # a continuation step that lands on a period-q orbit traversed p/q times from a point far
    # from every period-q orbit is a jump of the corrector (retried shorter), not the end of
    # the branch: the gap tells the two apart
    from stickslip.analysis.orbits.continuation import JUMP_GAP
    from stickslip.analysis.orbits.find import subperiod_gap
    from stickslip.analysis.orbits.residual import iterate
    _, pd, child, pd2 = cascade
    five, ten = pd.orbit, pd2.orbit
    twice = iterate(five.osc, float(five.phi[0]), int(five.direction[0]), 10)
    assert subperiod_gap(twice, 5) < 1e-9                      # the 5-orbit traversed twice
    walk = iterate(ten.osc, float(ten.phi[0]), int(ten.direction[0]), 10)
    assert subperiod_gap(walk, 5) > JUMP_GAP                    # a true period-10 orbit
