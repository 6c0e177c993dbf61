"""Coexisting attractors of the stick-to-slip map at one parameter point (issue 13).

Modules, one job each: :mod:`.starts` (start states), :mod:`.tails` (the kernel runs and
the tails' periods, exponents and kinds), :mod:`.matching` (when two tails are one
attractor), :mod:`.slip_only` (slip-only motion with reversals), :mod:`.catalogue` (the
entries being collected, sorted at the end), :mod:`.signature` (an attractor's segments),
:mod:`.result` (:class:`Attractor`, :class:`Catalogue`) and :mod:`.mapper`
(:class:`AttractorMapper`: starts in, labels and the growing catalogue out; and
:func:`attractors`).

Many starts (x0, v0, t0) at one parameter point run through the batch kernel (one parameter
row repeated, one start state per row, all cores).  After ``transient`` breakaways each start
leaves a tail of ``n`` breakaways phi_i (eq. 16) with slip directions d_i = +-1; from the
tail come its period p (:func:`classify.detect_period` over the last 2 max_period + 1
points, tolerance PERIOD_TOL), its Lyapunov exponent A (eq. 21 over the tail) and its kind
(:func:`classify.classify_motion`).

Identification: when two tails are the same attractor.
    periodic        the same period p and the same cycle: for some cyclic shift s,
                    |phi_i - psi_{i+s}| <= MATCH_TOL (distance on the circle) and
                    d_i = e_{i+s} for every i of the cycle;
    quasi-periodic, chaotic
                    the same kind and overlapping phase sets on a grid of GRID_CELLS arcs
                    of the circle per slip direction: with A the cells a tail visits and
                    E the cells the attractor's tails so far visited (their union, grown
                    as tails join), E+ widened by one cell on each side, the tail is on
                    the attractor when |A & E+| >= OVERLAP |A|.  Distinct attractors have
                    disjoint invariant sets: they are told apart when those lie more than
                    a cell (2 pi / GRID_CELLS) apart.  Short tails sample a chaotic set
                    sparsely, and so does its exponent estimate: use n >= 1000 there;
                    a tail shorter than classify.min_aperiodic_tail(max_period) (129 for
                    max_period 64) is never put here: it is unresolved (issue 19);
    permanent slip  the same slip direction: for lam > 0 every slip motion tends to the
                    single steady response x_p(tau) -+ xfk of that direction (for lam = 0
                    the slip motions are a neutral family; it is one entry);
    permanent stick one entry (the mass rides the belt for ever);
    slip-only with reversals
                    a run the engine stopped after MAX_BETWEEN reversals with no stick ("no
                    breakaway": H is undefined) ends at a reversal; its attractor is the
                    stable stroboscopic orbit through it (a fixed point of P^k, k <=
                    SLIP_ONLY_PERIODS, that never sticks: analysis.orbits.strobe), kind
                    "permanent slip"; another such run is on it when its last reversal
                    (phase, x) lies within MATCH_TOL of one of the orbit's reversals.  With
                    no such orbit the run stays unresolved.  A batch runs first with a
                    probe of PROBE_BETWEEN reversals (tails); a run it stops that is on no
                    known orbit runs again with the full bound, so that orbits are found
                    from full runs only (``_Collector.settle_probes``).
A tail that is none of these (motion "unresolved", a negative exponent with no period in
the window, or a run stopped for another reason, e.g. "no switching event") is unresolved:
label -1, counted in ``Catalogue.unresolved``, never an attractor.

Labels.  Tails are matched in a canonical order (starts sorted by (x0, v0, t0); a basin grid
in its own C order) and the first tail of an attractor is its representative; the catalogue
is then sorted by (kind in KINDS order, period, smallest phase, slip direction).  A label so
depends on which attractors were found, never on the order of the starts or on which start
found an attractor first.

Convergence time of a start: the number of breakaways before its orbit comes within
MATCH_TOL of its attractor's cycle (periodic; the nearest cycle point, same direction) or
into its attractor's widened cells (non-periodic) and stays there; for permanent slip or
stick the number of breakaways before the last one.
"""

from .catalogue import _Collector
from .mapper import AttractorMapper, Labels, attractors, count_attractors
from .matching import GRID_CELLS, KINDS, MATCH_TOL, OVERLAP, cells, cycle_distance, overlap
from .result import Attractor, Catalogue, described
from .starts import canonical_order, check_starts, engine_states, random_starts, start_box
from .tails import BYTES_PER_START, _Tails, check_run, check_size

__all__ = ["GRID_CELLS", "KINDS", "MATCH_TOL", "OVERLAP", "Attractor", "AttractorMapper",
           "Catalogue", "attractors", "random_starts"]
