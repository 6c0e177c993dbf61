"""``stickslip reproduce``: every figure of Cheng & Zu, its data, and a report on each claim.

The paper does not state the parameter ranges of its figures; the ranges below contain every
feature its text names (section 4) and are written into each data file and the report:

    Fig. 3(a-f)  eta in [0.2, 3.0]    (eta < 0.75 of 3a, eta = 2.304 of Fig. 4, the jump at
                                       2.43 of 3b, the windows of Figs. 5 and 6)
    Fig. 5       eta in [1.7975, 1.810], M/N = 1/3    (stated in the paper)
    Fig. 6       eta in [1.955, 1.980],  M = N = 1    (stated in the paper)
    Fig. 7(a-e)  u0 in [0, 2.0]        (u0 = 0.6 of Fig. 8, the window of Fig. 9, the onset
                                        of purely periodic motion)
    Fig. 9       u0 in [0.145, 0.152], M = N = 1       (stated in the paper)
    extra        Fig. 3(b) followed forward and backward over eta in [2.30, 2.60] (the jump);
                 M/N = 9/7 against u0 in [0, 2.0] (the claim "only periodic" of section 4.2)
    orbits       (issue 12, ORBITS) Fig. 3(b)'s loop explained by continuation over
                 [2.30, 2.60]; Fig. 6's cascade located from eta = 1.956 on [1.95, 1.962];
                 the fold and period-doubling curves of the period-1 to 3 orbits of
                 M/N = 3/5 over eta in [0.5, 3], u0 in [0.05, 1.5] (the README's map)
    proofs       (issue 24) the folds and orbits of Fig. 3(b)'s loop and the first
                 doublings of Fig. 6 proven in ball arithmetic; chaos at M/N = 3/5,
                 eta = 2.304 (Fig. 4) proven by covering relations of H^k, or not

Other parameters are eq. (22): lam = 0, xfk = 2.5, xfs = 4, xv = 1, u0 = 0.25, eta = 2/3.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...core.model import Oscillator

__all__ = ["DIAGRAMS", "POINTS", "LYAPUNOV_STARTS", "ORBITS", "CURVES_PLANE", "CHAOS_POINT",
           "Grid", "Diagram", "OrbitStudy"]


@dataclass(frozen=True)
class Grid:
    """Sweep settings: number of values, kept iterates, transient, exponent iterates."""
    values: int
    n: int
    transient: int
    lyapunov: int


@dataclass(frozen=True)
class Diagram:
    """One bifurcation diagram of the paper (or an extra one for a claim)."""
    key: str
    title: str
    M: int
    N: int
    parameter: str
    lo: float
    hi: float
    full: Grid
    quick: Grid
    follow: object = False
    extra: bool = False

    def oscillator(self) -> Oscillator:
        return Oscillator(M=self.M, N=self.N)


_WIDE = (Grid(1000, 120, 500, 800), Grid(160, 80, 300, 300))
_ZOOM = (Grid(600, 200, 2000, 1000), Grid(100, 100, 1000, 400))


def _diagrams():
    d = []
    for key, (M, N) in zip("abcdef", [(3, 5), (1, 3), (1, 9), (5, 1), (9, 1), (1, 1)]):
        d.append(Diagram(f"3{key}", f"Fig. 3({key}): M = {M}, N = {N}", M, N, "eta", 0.2, 3.0,
                         *_WIDE))
    d.append(Diagram("5", "Fig. 5: M = 1, N = 3 (enlargement of 3b)", 1, 3, "eta", 1.7975,
                     1.810, *_ZOOM))
    d.append(Diagram("6a", "Fig. 6(a): M = N = 1 (enlargement of 3f)", 1, 1, "eta", 1.955,
                     1.980, *_ZOOM))
    for key, (M, N) in zip("abcde", [(4, 17), (1, 9), (3, 1), (9, 1), (1, 1)]):
        d.append(Diagram(f"7{key}", f"Fig. 7({key}): M = {M}, N = {N}", M, N, "u0", 0.0, 2.0,
                         *_WIDE))
    # the window of Fig. 9 attracts slowly (exponent ~ -0.004): long transient
    d.append(Diagram("9", "Fig. 9: M = N = 1 (enlargement of 7e)", 1, 1, "u0", 0.145, 0.152,
                     Grid(300, 200, 20000, 1000), Grid(60, 100, 15000, 400)))
    d.append(Diagram("3b_jump", "Fig. 3(b), followed forward and backward", 1, 3, "eta", 2.30,
                     2.60, Grid(300, 60, 400, 400), Grid(100, 40, 300, 300), follow="both",
                     extra=True))
    d.append(Diagram("7_9over7", "M = 9, N = 7 against u0", 9, 7, "u0", 0.0, 2.0, *_WIDE,
                     extra=True))
    return tuple(d)


DIAGRAMS = _diagrams()
# Figs. 4 and 8: (key, oscillator, section points, exponent iterates full / quick)
POINTS = (("4", dict(M=3, N=5, eta=2.304), (4000, 1000), (100_000, 20_000)),
          ("8", dict(M=4, N=17, u0=0.6), (4000, 1000), (100_000, 20_000)))
LYAPUNOV_STARTS = ((0.0, None), (0.5, None), (4.0, 1.5), (-1.0, 0.0))   # (x0, v0) for Fig. 4


@dataclass(frozen=True)
class OrbitStudy:
    """A study of periodic orbits as objects (issue 12): its key (for ``only``), title and
    settings, full and quick (keyword arguments of its computation in :mod:`.orbits`)."""
    key: str
    title: str
    full: dict
    quick: dict


ORBITS = (
    OrbitStudy("3b_loop", "Fig. 3(b): the hysteresis loop explained (M = 1, N = 3)",
               dict(eta_mid=2.46), dict(eta_mid=2.46)),
    OrbitStudy("6_cascade", "Fig. 6: the period-doubling cascade located (M = N = 1)",
               dict(levels=7), dict(levels=5)),
    # lines: u0 of the lines searched for orbits; starts: eta values per line; the map:
    # grid (eta values, u0 values), n iterates after a transient
    OrbitStudy("curves", "Fold and period-doubling curves over the (eta, u0) map, M = 3, "
               "N = 5", dict(lines=(0.25, 0.8, 1.3), starts=12, grid=(100, 60), n=200,
                             transient=200),
               dict(lines=(0.25, 0.8), starts=6, grid=(50, 30), n=150, transient=150)),
    # the paper's claims proven in ball arithmetic (issue 24), from the two studies above:
    # doublings: Fig. 6 doublings proven (None: every level located); chaos: keyword
    # arguments of certify_chaos at CHAOS_POINT
    OrbitStudy("proofs", "Proofs: the paper's claims in ball arithmetic",
               # any positive entropy bound proves the chaos: the 6-cell proof (~12 s), not
               # the sharper 4096-cell one (~130 s, more than the rest of reproduce)
               dict(doublings=None, chaos=dict(max_k=12, cells=1024, max_cells=6)),
               dict(doublings=2, chaos=dict(max_k=12, cells=1024, max_cells=6))),
)
#: the point where the paper reports chaos (exponent 0.051), for the proofs study
CHAOS_POINT = dict(M=3, N=5, eta=2.304)
#: the plane of the "curves" study: the README's (eta, u0) map
CURVES_PLANE = dict(M=3, N=5, parameters=("eta", "u0"), bounds=((0.5, 3.0), (0.05, 1.5)),
                    periods=(1, 2, 3))
