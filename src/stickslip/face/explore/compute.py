"""What the explorer computes, without any web code: every view is one call of the public
API on the current point, bounded, and returned as a typed result that the page draws and
the export writes.

The current point is an Oscillator (paper eq. 6: eta, M, N, u0, lam, xfk, xfs, xv) plus the
run settings: n breakaways kept after ``transient`` discarded ones, the start (x0, v0, t0)
and the phase of the Poincare section.  The views:

    bifurcation   x_n (eq. 19) against one parameter over a window [lo, hi] at ``points``
                  values (:func:`stickslip.bifurcation`), drawn as a density image of
                  RASTER_ROWS rows x one column per value; exponent, period and motion
                  per value under it;
    orbit         the point alone: its map summary (bifurcation at one value), the Lyapunov
                  convergence (:func:`stickslip.lyapunov`), the Poincare section
                  (:func:`stickslip.poincare_section`) and the time series / phase portrait
                  (:func:`stickslip.simulate`) over the kept breakaways, stick marked;
    plane         lyapunov / period / motion over two parameters: a sweep store
                  (:func:`stickslip.sweeps.open_sweep`) or a live grid, row by row with
                  :func:`stickslip.bifurcation` (same numbers as the diagram), refined
                  tile by tile (:mod:`.refine`).
    orbits        the period-p orbits of H at the point (:func:`stickslip.periodic_orbits`),
                  each continued over the diagram's window (:func:`stickslip.continuation`):
                  the branches drawn over the diagram, with their special points;
    basin         the basins of attraction at the point (:func:`stickslip.basins`) over a
                  small grid of starts (x0, v0) at the point's t0.

Bounds (LIMITS): text fields are short, n and transient are capped, and each request does
at most ``work`` breakaways; a view that would do more is computed at fewer values (or a
coarser grid) and says so in its ``note``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ...analysis.attractors import start_box
from ...analysis.basins import basins, catalogue_of
from ...analysis.bifurcation import bifurcation
from ...analysis.exponents import lyapunov
from ...analysis.orbits import continuation, periodic_orbits
from ...analysis.orbits.residual import wrap
from ...analysis.sections import poincare_section
from ...core import _runner as R
from ...core.friction import SHAPE_RANGE, parse_law
from ...core.model import LAW_PARAMETERS, Oscillator
from ...core.simulate import simulate
from ...plots.orbits import runs
from ...core.solution import LyapunovResult, PoincareSection, Trajectory

__all__ = ["LIMITS", "Limits", "FIELDS", "DEFAULTS", "SWEEPABLE", "PLANE_VARIABLES", "Point",
           "Window", "BifurcationView", "OrbitView", "PlaneView", "parse_point",
           "check_parameter", "default_window", "bifurcation_view", "raster", "orbit_view",
           "time_series_window", "parse_count", "parse_range", "plane_view", "store_fields",
           "store_plane_view", "MAX_ORBIT_PERIOD", "OrbitsView", "orbits_view",
           "branch_lines", "special_marks", "BasinView", "basin_axes", "basin_view",
           "point_fields", "fields_with"]


@dataclass(frozen=True)
class Limits:
    """What one request may cost.  field_chars: characters per text field; n, transient:
    breakaways per value; points: values of a diagram; work: breakaways of one request
    (values x (n + transient)); samples: dense samples of the time series; grid: points per
    axis of a live parameter plane."""
    field_chars: int = 40
    n: int = 100_000
    transient: int = 100_000
    points: int = 4000
    work: int = 4_000_000
    samples: int = 20_000
    grid: int = 256


LIMITS = Limits()
LAW_CHARS = 120              # the friction field holds a law's repr
RASTER_ROWS = 400            # y resolution of the bifurcation image (one column per value)
SAMPLES_PER_BREAKAWAY = 100  # time-series resolution
SHOWN_BREAKAWAYS = 20        # the time series shows the first kept breakaways

#: the page's text fields, in order; start: v0 empty = stuck on the belt
FIELDS = ("eta", "M", "N", "u0", "lam", "xfk", "xfs", "xv", "friction", "n", "transient",
          "x0", "v0", "t0", "phase")
_INTS = ("M", "N", "n", "transient")
# float parameters for the views: the oscillator's and the friction law's (paths)
SWEEPABLE = ("eta", "u0", "lam", "xfk", "xfs", "xv",
             *sorted({f"friction.{n}" for names in LAW_PARAMETERS.values() for n in names}))


def point_fields(osc: Oscillator) -> dict:
    """The oscillator's fields of the page (text): with a law, friction is its repr and
    x_fs, x_fk are empty (they are the law's)."""
    d = {k: repr(getattr(osc, k)) for k in ("eta", "M", "N", "u0", "lam", "xfk", "xfs", "xv")}
    d["friction"] = ""
    if osc.friction is not None:
        d.update(xfk="", xfs="", friction=repr(osc.friction))
    return d


def _defaults() -> dict:
    d = point_fields(Oscillator(eta=2.304, M=3, N=5))       # the paper's Fig. 6 system
    d.update(n="200", transient="500", x0="0.0", v0="", t0="0.0", phase="0.0")
    return d


DEFAULTS = _defaults()


@dataclass(frozen=True)
class Point:
    """The current point: the oscillator and the run settings of every view."""
    osc: Oscillator
    n: int = 200
    transient: int = 500
    x0: float = 0.0
    v0: float | None = None
    t0: float = 0.0
    phase: float = 0.0

    @property
    def start(self) -> dict:
        return dict(x0=self.x0, v0=self.v0, t0=self.t0)

    def value(self, parameter: str) -> float:
        """The point's value of a parameter (a law's by its path, friction.vs, or a sweep
        store's coordinate, friction_vs)."""
        if parameter.startswith(("friction.", "friction_")):
            law = self.osc.law
            name = parameter[len("friction."):]
            if not hasattr(law, name):
                raise ValueError(f"parameter {parameter!r}: the {law.name} law has "
                                 + ", ".join(f"friction.{n}" for n in LAW_PARAMETERS[law.name]))
            return float(getattr(law, name))
        return float(getattr(self.osc, parameter))

    def moved(self, **changes) -> Point:
        """The point with some oscillator parameters changed (validated again)."""
        return dataclasses.replace(self, osc=self.osc.replace(**changes))


def _number(name: str, text: str, integer: bool, blank=False):
    """A field's text as a number (None for an empty field if `blank`), or the text itself
    for the API to reject in its own words."""
    if not isinstance(text, str):
        raise ValueError(f"{name} must be given as text; got {type(text).__name__}")
    if len(text) > LIMITS.field_chars:
        raise ValueError(f"{name}: at most {LIMITS.field_chars} characters; got {len(text)}")
    s = text.strip()
    if blank and not s:
        return None
    try:
        return int(s) if integer else float(s)
    except ValueError:
        pass
    try:
        return float(s)                 # "2.5" for M: the API says it is not an integer
    except ValueError:
        return s


def parse_point(fields: dict) -> Point:
    """The Point the page's fields describe; ValueError with the API's own text."""
    missing = [f for f in FIELDS if f not in fields]
    if missing:
        raise ValueError(f"missing fields: {', '.join(missing)}")
    num = {k: _number(k, fields[k], k in _INTS, blank=k in ("xfk", "xfs"))
           for k in FIELDS if k not in ("v0", "friction")}
    law = _law_field(fields["friction"])
    osc = Oscillator(friction=law, **{k: num[k] for k in ("eta", "M", "N", "u0", "lam", "xfk",
                                                           "xfs", "xv")})
    n = R.check_count("n", num["n"], hi=LIMITS.n)
    transient = R.check_count("transient", num["transient"], lo=0, hi=LIMITS.transient)
    v0 = _number("v0", fields["v0"], False, blank=True)
    R.start_state(osc, num["x0"], v0, num["t0"])          # the API's checks of the start
    # the phase is checked by poincare_section (its own message, in the orbit view)
    return Point(osc=osc, n=n, transient=transient, x0=float(num["x0"]),
                 v0=None if v0 is None else float(v0), t0=float(num["t0"]),
                 phase=num["phase"])


def _law_field(text):
    """The friction field: empty (Coulomb from x_fs, x_fk) or a law's repr (parse_law); with
    a law the x_fs, x_fk fields stay empty (the Oscillator says so otherwise)."""
    if not isinstance(text, str) or len(text) > LAW_CHARS:
        raise ValueError(f"friction: at most {LAW_CHARS} characters of text")
    return parse_law(text)


def fields_with(fields: dict, values: dict) -> dict:
    """The page's text fields with parameter values set (a map click): a plain parameter
    its field, a law's (``friction.vs``, or a store's coordinate ``friction_vs``) the
    friction field's law, rewritten with that value."""
    out = dict(fields)
    for k, v in values.items():
        if k.startswith(("friction.", "friction_")):
            law = parse_law(out["friction"])
            if law is None:
                raise ValueError(f"{k}: the point has no friction law (Coulomb: x_fs, x_fk)")
            out["friction"] = repr(dataclasses.replace(law, **{k[len("friction."):]: float(v)}))
        else:
            out[k] = repr(float(v))
    return out


def check_parameter(name: str, parameter) -> str:
    if parameter not in SWEEPABLE:
        raise ValueError(f"{name} must be one of {', '.join(SWEEPABLE)}; got {parameter!r}")
    return parameter


# -- the bifurcation diagram -------------------------------------------------------------
@dataclass(frozen=True)
class Window:
    """A diagram window: ``parameter`` from lo to hi, x shown from ylo to yhi (None: the
    range of the data, found when it is computed)."""
    parameter: str
    lo: float
    hi: float
    ylo: float | None = None
    yhi: float | None = None

    def __post_init__(self):
        check_parameter("parameter", self.parameter)
        for name in ("lo", "hi", "ylo", "yhi"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"window {name} must be a finite number; got {v!r}")
        if not self.lo < self.hi:
            raise ValueError(f"window must have lo < hi; got [{self.lo!r}, {self.hi!r}]")
        if (self.ylo is None) != (self.yhi is None) or (
                self.ylo is not None and not self.ylo < self.yhi):
            raise ValueError(f"window must have ylo < yhi; got [{self.ylo!r}, {self.yhi!r}]")


def default_window(point: Point, parameter: str, width: float = 0.1) -> Window:
    """[v - h, v + h] around the point's value v (h = width * max(|v|, 0.5)), cut to where
    the oscillator is defined (eta > 0; u0, lam, xfk >= 0; xfk <= xfs)."""
    v = point.value(check_parameter("parameter", parameter))
    h = width * max(abs(v), 0.5)
    lo, hi = v - h, v + h
    floor = {"eta": 1e-3 * v, "u0": 0.0, "lam": 0.0, "xfk": 0.0, "xfs": point.osc.xfk,
             "friction.vs": 1e-3 * v, "friction.shape": SHAPE_RANGE[0],
             "friction.kinetic": 0.0, "friction.viscous": 0.0, "friction.delta": 0.0}
    lo = max(lo, floor.get(parameter, lo))
    if parameter == "friction.shape":
        hi = min(hi, SHAPE_RANGE[1])
    if parameter == "xfk":
        hi = min(hi, point.osc.xfs)
    if not lo < hi:                                  # xfk = xfs: widen on the free side
        lo, hi = (lo - h, lo) if parameter == "xfk" else (hi, hi + h)
    return Window(parameter, lo, hi)


@dataclass(frozen=True, repr=False)
class BifurcationView:
    """A computed diagram.  ds: the Dataset of :func:`stickslip.bifurcation` at ``values``
    parameter values (``requested`` were asked for: fewer when a limit was hit, see note);
    image: (RASTER_ROWS, values) counts of kept breakaways per pixel of the window
    [lo, hi] x [ylo, yhi] (window with ylo, yhi resolved)."""
    point: Point
    window: Window
    values: int
    requested: int
    ds: object
    image: np.ndarray
    note: str

    def __repr__(self):
        w = self.window
        return (f"BifurcationView({w.parameter} in [{w.lo:.6g}, {w.hi:.6g}], {self.values} "
                f"values x {self.point.n} iterates{'; ' + self.note if self.note else ''})")


def _fit(requested: int, per_point: int, what: str) -> tuple[int, str]:
    """How many of `requested` points fit LIMITS.work breakaways, and the note if not all."""
    fit = max(1, LIMITS.work // per_point)
    if fit >= requested:
        return requested, ""
    return fit, (f"limit hit: {fit} {what} instead of {requested} (at most "
                 f"{LIMITS.work:,} breakaways per view; lower n or transient for more)")


def bifurcation_view(point: Point, window: Window, points: int = 1000) -> BifurcationView:
    """The diagram of ``window`` at ``points`` values (fewer if LIMITS.work is hit)."""
    requested = R.check_count("points", points, lo=2, hi=LIMITS.points)
    m, note = _fit(requested, point.n + point.transient, "values")
    m = max(m, 2)
    ds = bifurcation(point.osc, window.parameter, np.linspace(window.lo, window.hi, m),
                     n=point.n, transient=point.transient, progress=False, **point.start)
    x = ds["x"].values
    if window.ylo is None:
        window = dataclasses.replace(window, **_data_range(x))
    image = raster(x, window.ylo, window.yhi, RASTER_ROWS)
    return BifurcationView(point, window, m, requested, ds, image, note)


def _data_range(x: np.ndarray) -> dict:
    """ylo, yhi: the finite values of x with a 3 % margin (+-0.5 around a single value)."""
    ok = x[np.isfinite(x)]
    if ok.size == 0:
        return dict(ylo=-1.0, yhi=1.0)
    lo, hi = float(ok.min()), float(ok.max())
    pad = 0.03 * (hi - lo) if hi > lo else 0.5
    return dict(ylo=lo - pad, yhi=hi + pad)


def raster(x: np.ndarray, ylo: float, yhi: float, rows: int) -> np.ndarray:
    """Counts of x[i, :] in `rows` equal bins of [ylo, yhi): an image (rows, len(x)) with
    one column per parameter value (row 0 at ylo).  Points outside and nan are left out."""
    m = x.shape[0]
    with np.errstate(invalid="ignore"):
        r = np.floor((x - ylo) / (yhi - ylo) * rows)
    ok = np.isfinite(r) & (r >= 0) & (r < rows)
    col = np.broadcast_to(np.arange(m)[:, None], x.shape)
    flat = r[ok].astype(np.int64) * m + col[ok]
    return np.bincount(flat, minlength=rows * m).reshape(rows, m)


# -- the orbit of the point --------------------------------------------------------------
@dataclass(frozen=True, repr=False)
class OrbitView:
    """The orbit of the point.  summary: :func:`stickslip.bifurcation` at the point's value
    alone (exponent, period, motion as in the diagram); exponent: :func:`stickslip.lyapunov`
    (its running mean is the convergence curve); section: the Poincare section at
    point.phase; trajectory: :func:`stickslip.simulate` over the first kept breakaways
    (dense samples) from t_a to t_b, window = (t_a, t_b, dt); stuck: per sample, True while
    the mass sticks to the belt."""
    point: Point
    summary: object
    exponent: LyapunovResult
    section: PoincareSection
    trajectory: Trajectory
    stuck: np.ndarray
    window: tuple
    note: str

    @property
    def period(self) -> int:
        return int(self.summary["period"].values[0])

    @property
    def motion(self) -> str:
        return str(self.summary["motion"].values[0])

    def __repr__(self):
        return (f"OrbitView(A={self.exponent.exponent:.6g}, period={self.period}, "
                f"motion={self.motion!r})")


def orbit_view(point: Point) -> OrbitView:
    osc, n, tr, start = point.osc, point.n, point.transient, point.start
    summary = bifurcation(osc, "eta", [osc.eta], n=n, transient=tr, progress=False, **start)
    exponent = lyapunov(osc, n, tr, **start)
    section = poincare_section(osc, n, point.phase, tr, **start)
    window = time_series_window(point)
    trajectory, stuck, note = _time_series(point, *window)
    return OrbitView(point, summary, exponent, section, trajectory, stuck, window, note)


def time_series_window(point: Point) -> tuple[float, float, float]:
    """(t_a, t_b, dt) of the time series: from just before the first kept breakaway to the
    SHOWN_BREAKAWAYS-th, SAMPLES_PER_BREAKAWAY samples each; 10 forcing periods from t0
    when there are not two breakaways (permanent stick or slip)."""
    from ...core.maps import stick_slip_map
    orbit = stick_slip_map(point.osc, min(point.n, SHOWN_BREAKAWAYS), point.transient,
                           **point.start)
    T = point.osc.period
    if len(orbit) >= 2:
        t_a, t_b = max(point.t0, orbit.t[0] - 0.02 * T), orbit.t[-1] + 0.02 * T
        k = len(orbit)
    else:
        t_a, t_b, k = point.t0, point.t0 + 10 * T, SHOWN_BREAKAWAYS
    dt = (t_b - t_a) / min(LIMITS.samples, SAMPLES_PER_BREAKAWAY * k)
    return t_a, t_b, dt


def _time_series(point: Point, t_a: float, t_b: float, dt: float):
    """simulate() to t_a without samples, then on to t_b with samples from the state there
    (a restart in stick or slip continues the same motion: both are memoryless)."""
    osc = point.osc
    head = simulate(osc, t_a, **point.start)
    tau, x, v, _ = head.final
    traj = simulate(osc, t_b, x0=x, v0=v, t0=tau, dt=dt)
    ev = traj.events
    idx = np.searchsorted(ev.time, traj.t, side="right") - 1
    first = 0 if v == osc.xv else 1
    mode = np.where(idx >= 0, ev.mode[np.maximum(idx, 0)], first)
    note = "" if traj.stop_reason is None else f"time series stopped: {traj.stop_reason}"
    return traj, mode == 0, note


# -- the parameter plane -----------------------------------------------------------------
PLANE_VARIABLES = ("lyapunov", "period", "motion")


@dataclass(frozen=True, repr=False)
class PlaneView:
    """A parameter plane: ds has dims (x, y) (the two parameters) and the variables of a
    sweep store (lyapunov, lyapunov_error, period, motion, last_x); source: "live" or the
    store's path; note: a limit that was hit (or "")."""
    ds: object
    source: str
    note: str

    @property
    def dims(self) -> tuple[str, str]:
        return tuple(self.ds["lyapunov"].dims)

    def __repr__(self):
        (a, b), s = self.dims, self.ds["lyapunov"].shape
        return f"PlaneView({a} x {b}: {s[0]} x {s[1]} from {self.source})"


def parse_count(name: str, text: str, lo: int, hi: int) -> int:
    """An integer field (e.g. the diagram's number of values) in [lo, hi]."""
    return R.check_count(name, _number(name, text, True), lo=lo, hi=hi)


def parse_range(name: str, lo_text: str, hi_text: str) -> tuple[float, float]:
    """Two float fields lo < hi (the plane's axis ranges)."""
    lo, hi = (_number(name, t, False) for t in (lo_text, hi_text))
    if not all(isinstance(v, float) and math.isfinite(v) for v in (lo, hi)) or not lo < hi:
        raise ValueError(f"{name} must be two finite numbers lo < hi; got {lo_text!r}, "
                         f"{hi_text!r}")
    return lo, hi


def plane_view(point: Point, xname: str, xs, yname: str, ys, note: str = "") -> PlaneView:
    """The live plane: for each y value one :func:`stickslip.bifurcation` along x."""
    import xarray as xr
    check_parameter("x axis", xname)
    if check_parameter("y axis", yname) == xname:
        raise ValueError(f"the plane's axes must be two different parameters; got {xname!r}"
                         " twice")
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    if xs.size * ys.size * (point.n + point.transient) > LIMITS.work:
        raise ValueError(f"plane of {xs.size} x {ys.size} points exceeds {LIMITS.work:,} "
                         "breakaways")
    cols = [bifurcation(point.moved(**{yname: float(y)}).osc, xname, xs, n=point.n,
                        transient=point.transient, progress=False, **point.start)
            for y in ys]
    data = {v: ((xname, yname), np.stack([c[v].values for c in cols], axis=1))
            for v in ("lyapunov", "lyapunov_error", "period", "motion")}
    data["last_x"] = ((xname, yname), np.stack([c["x"].values[:, -1] for c in cols], axis=1))
    attrs = {k: v for k, v in cols[0].attrs.items() if k not in (xname, yname, "parameter",
                                                                 "title")}
    ds = xr.Dataset(data, coords={xname: xs, yname: ys}, attrs=attrs)
    return PlaneView(ds, "live", note)


def store_fields(attrs: dict, fields: dict) -> dict:
    """The page's fields with the fixed parameters and settings of a sweep store."""
    out = dict(fields)
    for k in FIELDS:
        if k in attrs and k not in ("v0", "friction"):
            out[k] = repr(attrs[k])
    if "friction" in attrs:        # a law as Oscillator.params() writes it: name, fields
        # (a swept field as its coordinate, friction_vs: the server gives its middle value)
        args = ", ".join(f"{k[len('friction.'):]}={v!r}" for k, v in attrs.items()
                         if k.startswith(("friction.", "friction_")))
        out.update(friction=f"{attrs['friction']}({args})", xfk="", xfs="")
    if "v0" in attrs:
        out["v0"] = "" if isinstance(attrs["v0"], str) else repr(attrs["v0"])
    return out


def store_plane_view(store, largest: int = 1024) -> PlaneView:
    """A 2-D sweep store (:func:`stickslip.sweeps.open_sweep`), every `s`-th point per
    axis so that neither exceeds `largest` (the note says so)."""
    from ...sweeps import open_sweep
    ds = open_sweep(store)
    if ds["lyapunov"].ndim != 2:
        raise ValueError(f"store {store!s} has axes {ds['lyapunov'].dims}: the explorer shows"
                         " 2-D sweeps")
    shape = ds["lyapunov"].shape
    step = max(1, -(-max(shape) // largest))
    dims = ds["lyapunov"].dims
    if step > 1:
        ds = ds.isel({d: slice(None, None, step) for d in dims})
    note = (f"limit hit: every {step}th point of the {shape[0]} x {shape[1]} store shown"
            if step > 1 else "")
    ds = ds[["lyapunov", "lyapunov_error", "period", "motion", "last_x"]].load()
    return PlaneView(ds.assign_attrs(stride=step), str(store), note)


# -- periodic orbits over the diagram ----------------------------------------------------
MAX_ORBIT_PERIOD = 4      # p the page looks for (periodic_orbits scans 2048 phases x p)
ORBIT_POINTS = 400        # continuation's max_points for one branch
MAX_BRANCHES = 8          # branches continued in one request
CROSS_TOL = 0.05          # rad: a branch passing an orbit's value this close holds it


@dataclass(frozen=True, repr=False)
class OrbitsView:
    """Periodic orbits over a diagram window.

    orbits : every period-p orbit of H at the point's value v of the window's parameter
        (:func:`stickslip.periodic_orbits`), stable and unstable;
    branches : :func:`stickslip.continuation` over [window.lo, window.hi] of each orbit
        that no earlier branch passes through (at most MAX_BRANCHES, ORBIT_POINTS each);
    on : per orbit, the index of the branch through it (-1: not continued);
    failed : (orbit index, message) of each orbit whose continuation raised;
    note : the limits that were hit (or "")."""
    point: Point
    window: Window
    period: int
    orbits: tuple
    branches: tuple
    on: tuple
    failed: tuple
    note: str

    def __repr__(self):
        w = self.window
        return (f"OrbitsView(period {self.period} at {w.parameter}="
                f"{self.point.value(w.parameter):.6g}: {len(self.orbits)} orbits on "
                f"{len(self.branches)} branches over [{w.lo:.6g}, {w.hi:.6g}])")


def orbits_view(point: Point, window: Window, period: int = 1,
                max_points: int = ORBIT_POINTS) -> OrbitsView:
    """The period-p orbits at the point, each continued across the window.

    The orbits are found at v = the point's value of window.parameter (which must lie in
    [lo, hi]); the first is continued, every other orbit the branch passes through at v is
    marked as on it (:func:`_passes`), the next orbit not on a branch is continued, and so
    on (bounded by the number of orbits and MAX_BRANCHES)."""
    p = R.check_count("orbit period", period, lo=1, hi=MAX_ORBIT_PERIOD)
    par, v = window.parameter, point.value(window.parameter)
    if not window.lo <= v <= window.hi:
        raise ValueError(f"periodic orbits: the point's {par} = {v:.6g} is outside the "
                         f"diagram's window [{window.lo:.6g}, {window.hi:.6g}]; they are "
                         "found at the point and continued across the window (Back, "
                         "Reset, or pick a point in it)")
    orbits = tuple(periodic_orbits(point.osc, period=p))
    on, branches, failed, notes = [-1] * len(orbits), [], [], []
    for i, orb in enumerate(orbits):
        if on[i] >= 0:
            continue
        if len(branches) == MAX_BRANCHES:
            notes.append(f"limit hit: {MAX_BRANCHES} branches continued, "
                         f"{on.count(-1)} orbits not")
            break
        try:
            b = continuation(orb, par, (window.lo, window.hi), max_points=max_points,
                             progress=False)
        except ValueError as e:
            failed.append((i, str(e)))
            continue
        for j in _passes(b, v, orbits) | {i}:
            if on[j] < 0:
                on[j] = len(branches)
        branches.append(b)
    capped = sum(sp.code is not None and sp.code.capped for b in branches for sp in b.special)
    if capped:
        notes.append(f"limit hit: {capped} branch ends at {max_points} points")
    return OrbitsView(point, window, p, orbits, tuple(branches), tuple(on), tuple(failed),
                      "; ".join(notes))


def _passes(branch, value: float, orbits) -> set:
    """Indices of the orbits the branch passes through at parameter `value`: where the
    branch crosses `value`, its breakaway phases linearly interpolated between the two
    points (on the circle), each matched to the nearest orbit phase of the same slip
    direction within CROSS_TOL."""
    mu = branch[_variable(branch)].values
    phi, d = branch["phi_all"].values, branch["direction_all"].values
    refs = [(k, o.phi[j], o.direction[j]) for k, o in enumerate(orbits)
            for j in range(o.period)]
    side = np.sign(mu - value)
    found = set()
    for c in np.flatnonzero(side[1:] != side[:-1]):
        w = (value - mu[c]) / (mu[c + 1] - mu[c])
        at = phi[c] + w * wrap(phi[c + 1] - phi[c])
        dirs = d[c] if w < 0.5 else d[c + 1]
        for a, di in zip(at, dirs):
            gap = [abs(wrap(a - ph)) if dd == di else math.inf for _, ph, dd in refs]
            best = int(np.argmin(gap))
            if gap[best] < CROSS_TOL:
                found.add(refs[best][0])
    return found


def _variable(branch) -> str:
    return branch.attrs["parameter"].replace("[", "_").replace("]", "")


def branch_lines(view: OrbitsView) -> list[tuple]:
    """(branch, stable, values, x) for each piece of the overlay: per branch and breakaway
    (x_all[:, k]), each run of equal stability (|m| < 1) going on to the next run's first
    point, so that the pieces join (as :func:`stickslip.plots.orbits.draw_branch`)."""
    out = []
    for b, branch in enumerate(view.branches):
        mu, x = branch[_variable(branch)].values, branch["x_all"].values
        stable = branch["stable"].values
        for lo, hi in runs(stable):
            sl = slice(lo, hi + 2)           # on to the next run's first point
            for k in range(x.shape[1]):
                out.append((b, bool(stable[lo]), mu[sl], x[sl, k]))
    return out


def special_marks(view: OrbitsView) -> list[tuple]:
    """(branch, kind, value, x, error, detail) of each breakaway of the orbit at each special
    point (fold, period doubling, grazing; not the branches' ends) of every branch."""
    return [(b, sp.kind, sp.value, float(x), sp.error, sp.detail)
            for b, branch in enumerate(view.branches) for sp in branch.special
            if sp.kind != "end" and sp.orbit is not None for x in sp.orbit.x]


# -- the basin of the point --------------------------------------------------------------
BASIN_SIDE = 60           # starts per axis of the basin plane


@dataclass(frozen=True, repr=False)
class BasinView:
    """The basins of attraction at the point: ds is :func:`stickslip.basins` over the starts
    (x0, v0) of :func:`basin_axes` at t0 = point.t0, with the point's n and transient;
    side x side starts (``requested`` asked for; fewer when LIMITS.work was hit, see note)."""
    point: Point
    ds: object
    side: int
    requested: int
    note: str

    @property
    def attractors(self) -> list[dict]:
        """The catalogue: label, name, kind, period, share, ... of each attractor."""
        return catalogue_of(self.ds)

    def __repr__(self):
        names = ", ".join(a["name"] for a in self.attractors)
        return f"BasinView({self.side} x {self.side} starts: {names})"


def basin_axes(osc: Oscillator, side: int) -> tuple[np.ndarray, np.ndarray]:
    """x0 in [-X, X] and v0 in x_v + [-V, V], `side` values each: the box of
    :func:`stickslip.analysis.attractors.start_box` (every position where the mass can stay
    stuck, and the speeds of a free oscillation that large)."""
    X, V = start_box(osc)
    return np.linspace(-X, X, side), np.linspace(osc.xv - V, osc.xv + V, side)


def basin_view(point: Point, side: int = BASIN_SIDE) -> BasinView:
    """The basins over side x side starts, or the largest square grid within LIMITS.work
    breakaways (side^2 (n + transient))."""
    requested = R.check_count("basin starts per axis", side, lo=2, hi=LIMITS.grid)
    fit = max(2, math.isqrt(LIMITS.work // (point.n + point.transient)))
    side, note = min(requested, fit), ""
    if side < requested:
        note = (f"limit hit: basin {side} x {side} instead of {requested} x {requested} "
                f"(at most {LIMITS.work:,} breakaways per view; lower n or transient)")
    xs, vs = basin_axes(point.osc, side)
    ds = basins(point.osc, x0=xs, v0=vs, t0=point.t0, n=point.n, transient=point.transient,
                progress=False)
    return BasinView(point, ds, side, requested, note)
