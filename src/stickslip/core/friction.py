"""Friction laws: the force a contact's belt exerts, as a function of the sliding speed.

A law gives mu(s) >= 0, the friction force's magnitude at sliding speed s = |w| >= 0,
w = x' - x_v the velocity of the mass relative to its belt (non-dimensional, the same
units as the paper's x_f: force / (m omega_0^2), a length).  In slip the force is
-mu(|w|) sgn(w); in stick the belt supplies whatever force keeps w = 0, as long as its
magnitude is at most the static limit mu(0).

``Coulomb`` is the seed's law (Cheng & Zu, eq. 6): mu(0) = x_fs, mu(s > 0) = x_fk.
``Stribeck`` and ``Rational`` fall with the sliding speed (velocity weakening, the cause of
self-excited stick-slip); both are continuous at s = 0 (mu(0+) = mu(0)), so a breakaway
leaves the belt tangentially (shared/notes/models-and-proofs.md, section 1).  ``Custom``
takes any Numba-compilable mu(s) >= 0 and its slope.

Each law gives its static limit mu(0), its slip level at belt speed mu(0+) (``slip_limit``),
mu(s) and the slope mu'(s) (the viscous term inside mu, so one slope covers it), and for the
compiled engine a code and its parameters (``row_code``, ``row_params``: see
``_kernels/layout.py``).
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from numbers import Real

__all__ = ["FrictionLaw", "Coulomb", "Stribeck", "Rational", "Custom", "LAW_CODES",
           "parse_law"]

# the Stribeck shapes allowed (Stribeck's docstring says why)
SHAPE_RANGE = (1.0, 16.0)
# law codes of the parameter row (``_kernels/layout.py: LAW``)
LAW_CODES = {"coulomb": 0, "stribeck": 1, "rational": 2, "custom": 3}


def check_real(name: str, value, lo: float = 0.0) -> float:
    """A finite real >= lo, else a ValueError naming the parameter and its range."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite real number >= {lo:g}; got {value!r}")
    if value < lo:
        raise ValueError(f"{name} must be >= {lo:g}; got {value!r}")
    return float(value)


class FrictionLaw:
    """The interface every law provides: its static limit and mu(s) for s > 0."""

    #: the law's name (``LAW_CODES``, the CLI's ``--friction``)
    name = "law"

    @property
    def static_limit(self) -> float:
        """mu(0): the largest force magnitude the belt can supply to a stuck contact."""
        raise NotImplementedError

    @property
    def slip_limit(self) -> float:
        """mu(0+): the force magnitude of a slip at belt speed (= mu(0) for a law continuous
        at 0, the kinetic level for Coulomb)."""
        return self.mu(0.0)

    def mu(self, s: float) -> float:
        """The friction force magnitude at sliding speed s > 0."""
        raise NotImplementedError

    def dmu(self, s: float) -> float:
        """The slope mu'(s) at sliding speed s > 0."""
        raise NotImplementedError

    def row_params(self) -> tuple:
        """(code, p0, p1, p2, p3): the law in the kernels' parameter row (layout.LAW ...)."""
        raise NotImplementedError

    def plain_fields(self) -> dict:
        """The law's parameters as plain values, by field name (file attributes, the record
        a sweep store keeps of what made it)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


@dataclass(frozen=True)
class Coulomb(FrictionLaw):
    """Coulomb friction with a static and a kinetic level.

    Parameters
    ----------
    static : float >= kinetic
        x_fs, the static limit mu(0) (the paper's 4.0 in eq. 22).
    kinetic : float >= 0
        x_fk, the force magnitude in slip at any speed (the paper's 2.5).
    """

    static: float = 4.0
    kinetic: float = 2.5

    def __post_init__(self):
        object.__setattr__(self, "kinetic", check_real("kinetic", self.kinetic))
        object.__setattr__(self, "static", check_real("static", self.static))
        _static_at_least_kinetic(self.static, self.kinetic)

    @property
    def static_limit(self) -> float:
        return self.static

    name = "coulomb"

    def mu(self, s: float) -> float:
        return self.kinetic

    @property
    def slip_limit(self) -> float:
        return self.kinetic

    def dmu(self, s: float) -> float:
        return 0.0

    def row_params(self) -> tuple:
        return (LAW_CODES["coulomb"], 0.0, 0.0, 0.0, 0.0)


def _static_at_least_kinetic(static, kinetic):
    if static < kinetic:
        raise ValueError(f"static must be >= kinetic (the static limit is at least the "
                         f"kinetic level); got static={static!r} < kinetic={kinetic!r}")


@dataclass(frozen=True)
class Stribeck(FrictionLaw):
    """Exponential Stribeck law with a viscous term:

        mu(s) = kinetic + (static - kinetic) exp(-(s / vs)^shape) + viscous s.

    Parameters
    ----------
    static : float >= kinetic
        mu(0), the static limit; mu is continuous at 0, so the slip starts at this level.
    kinetic : float >= 0
        The level the law falls to at large speed (without the viscous term).
    vs : float > 0
        The Stribeck speed: the width of the fall.
    shape : float in [1, 16]
        The exponent of the fall (1: exponential, 2: Gaussian), any real in ``SHAPE_RANGE``.
        Below 1 the slope mu'(0+) = -(static - kinetic) shape s^(shape-1) / vs^shape is
        infinite: the slip equation is not Lipschitz at belt speed, a slip from it is not
        unique (s'' = c s^shape has s = 0 and s ~ t^(2/(1-shape)) both) and H' has no
        variational equation, so shape < 1 is refused.  At 16 the fall is nearly a jump
        at s = vs (from 99 % to 1 % of the drop within s / vs in [0.75, 1.1]): the series'
        steps shrink like vs / shape, and u^shape overflows beyond s = 10^(308/shape) vs, so
        larger shapes (a jump law) are refused too.
        Whole shapes 1..4 take Cauchy products of u = s / vs; the others the power
        recurrence (``_kernels/series.py: power_terms``).
    viscous : float >= 0
        The viscous coefficient b of the term b s.
    """

    static: float
    kinetic: float
    vs: float
    shape: float = 1.0
    viscous: float = 0.0

    name = "stribeck"

    def __post_init__(self):
        for f in ("static", "kinetic", "viscous"):
            object.__setattr__(self, f, check_real(f, getattr(self, f)))
        v = self.vs
        if isinstance(v, bool) or not isinstance(v, Real) or not v > 0 or not math.isfinite(v):
            raise ValueError(f"vs must be a finite real number > 0; got {v!r}")
        object.__setattr__(self, "vs", float(v))
        v, (lo, hi) = self.shape, SHAPE_RANGE
        if (isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(v)
                or not lo <= v <= hi):
            raise ValueError(f"shape must be a finite real number in [{lo:g}, {hi:g}] (below 1 "
                             f"the law's slope at belt speed is infinite and a slip from it is "
                             f"not unique); got {v!r}")
        object.__setattr__(self, "shape", float(v))
        _static_at_least_kinetic(self.static, self.kinetic)

    @property
    def static_limit(self) -> float:
        return self.static

    @property
    def slip_limit(self) -> float:
        # mu(0) written out would be kinetic + (static - kinetic), not static to the last bit
        return self.static

    def mu(self, s: float) -> float:
        return (self.kinetic + (self.static - self.kinetic) * math.exp(-(s / self.vs) ** self.shape)
                + self.viscous * s)

    def dmu(self, s: float) -> float:
        # d/ds (s/vs)^shape = shape (s/vs)^(shape - 1) / vs (at s = 0: 1/vs for shape 1, 0
        # above: 0.0 ** 0.0 is 1)
        u = s / self.vs
        dz = self.shape * u ** (self.shape - 1.0) / self.vs
        return -(self.static - self.kinetic) * dz * math.exp(-u ** self.shape) + self.viscous

    def row_params(self) -> tuple:
        return (LAW_CODES["stribeck"], self.kinetic, self.vs, self.shape, self.viscous)


@dataclass(frozen=True)
class Rational(FrictionLaw):
    """The rational law of the block-on-belt textbook example: mu(s) = static / (1 + delta s).

    static : float >= 0, mu(0);  delta : float >= 0, how fast it falls (0: constant).
    """

    static: float
    delta: float

    name = "rational"

    def __post_init__(self):
        for f in ("static", "delta"):
            object.__setattr__(self, f, check_real(f, getattr(self, f)))

    @property
    def static_limit(self) -> float:
        return self.static

    def mu(self, s: float) -> float:
        return self.static / (1.0 + self.delta * s)

    def dmu(self, s: float) -> float:
        return -self.static * self.delta / (1.0 + self.delta * s) ** 2

    def row_params(self) -> tuple:
        return (LAW_CODES["rational"], self.delta, 0.0, 0.0, 0.0)


# speeds at which a Custom law is checked (0 and a wide range of slips)
CUSTOM_SAMPLES = (0.0, 1e-6, 1e-3, 0.01, 0.1, 0.5, 1.0, 2.0, 5.0, 10.0, 100.0, 1e4)


@dataclass(frozen=True, init=False)
class Custom(FrictionLaw):
    """A user's law: mu(s) >= 0 and its slope dmu(s), both Numba-compilable functions of one
    float (s = |w| >= 0).  Checked when made: both compile in nopython mode and give finite
    values, mu >= 0, at the speeds ``CUSTOM_SAMPLES``.

    The engine integrates its slip by DOP853 with dense output (``_kernels/custom_law.py``:
    mu and dmu give no Taylor coefficients for the series method), calling the two
    functions through C callbacks whose addresses the parameter row holds.  A pickled law
    compiles its functions again where it is unpickled (the addresses are this process's).
    The CUDA backend cannot call them and refuses the law.
    """

    mu_function: object
    dmu_function: object

    name = "custom"

    def __init__(self, mu, dmu):
        object.__setattr__(self, "mu_function", _compiled("mu", mu))
        object.__setattr__(self, "dmu_function", _compiled("dmu", dmu))
        from .._kernels.user import c_callback
        # kept on the law: the row's addresses are valid while these objects live
        object.__setattr__(self, "_callbacks", (c_callback(self.mu_function),
                                                c_callback(self.dmu_function)))
        for s in CUSTOM_SAMPLES:
            m = self.mu(s)
            if not math.isfinite(m) or m < 0.0:
                raise ValueError(f"mu must return a finite value >= 0 at every speed s >= 0; "
                                 f"got mu({s:g}) = {m!r}")
            d = self.dmu(s)
            if not math.isfinite(d):
                raise ValueError(f"dmu must return a finite slope at every speed s >= 0; "
                                 f"got dmu({s:g}) = {d!r}")

    @property
    def static_limit(self) -> float:
        return self.mu(0.0)

    def mu(self, s: float) -> float:
        return float(self.mu_function(float(s)))

    def dmu(self, s: float) -> float:
        return float(self.dmu_function(float(s)))

    def row_params(self) -> tuple:
        mu_cb, dmu_cb = self._callbacks
        return (LAW_CODES["custom"], float(mu_cb.address), float(dmu_cb.address), 0.0, 0.0)

    def __reduce__(self):
        # compiled again where unpickled: the callbacks' addresses belong to this process
        return (Custom, (self.mu_function.py_func, self.dmu_function.py_func))

    def plain_fields(self) -> dict:
        """Each function as its source text (module.name where Python keeps no source):
        compiled functions are no attribute a file can hold, and a store resumed with other
        functions must be told apart."""
        return {"mu_function": _function_text(self.mu_function),
                "dmu_function": _function_text(self.dmu_function)}


def _function_text(fn) -> str:
    import inspect
    py = getattr(fn, "py_func", fn)
    try:
        return inspect.getsource(py).strip()
    except (OSError, TypeError):
        return f"{getattr(py, '__module__', '?')}.{getattr(py, '__qualname__', repr(py))}"


def _compiled(name, fn):
    """fn compiled with numba in nopython mode for one float64, else a ValueError naming it."""
    from .._kernels.user import compile_scalar
    if not callable(fn):
        raise ValueError(f"{name} must be a Numba-compilable function of one float; got {fn!r}")
    try:
        return compile_scalar(fn)
    except Exception as e:     # numba's typing errors have many types: report them as one
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise ValueError(f"{name} must be a Numba-compilable function of one float "
                         f"(nopython mode); compiling it failed: {first}") from None


def parse_law(text: str) -> FrictionLaw | None:
    """A law written as its repr, e.g. ``Stribeck(static=1, kinetic=0.5, vs=0.5)`` (the name
    in any case; numbers positional or by keyword, in the law's own order): the explorer's
    friction field.  Empty text gives None (Coulomb from x_fs, x_fk); anything else that
    is not such a law is a ValueError naming the field and the laws."""
    laws = {"coulomb": Coulomb, "stribeck": Stribeck, "rational": Rational}
    s = text.strip()
    if not s:
        return None
    m = re.fullmatch(r"(\w+)\s*\((.*)\)", s)
    if not m or m.group(1).lower() not in laws:
        raise ValueError(f"friction must be empty (Coulomb) or a law such as "
                         f"Stribeck(static=1, kinetic=0.5, vs=0.5) or Rational(static=1, "
                         f"delta=0.5) (laws: {', '.join(laws)}); got {text!r}")
    pos, kw = [], {}
    for part in filter(None, (a.strip() for a in m.group(2).split(","))):
        key, _, val = part.rpartition("=")
        try:
            num = float(val)
        except ValueError:
            raise ValueError(f"friction: {part!r} is not a number (write name=value or a "
                             f"number); got {text!r}") from None
        if key:
            kw[key.strip()] = num
        elif kw:
            raise ValueError(f"friction: a number after a name=value; got {text!r}")
        else:
            pos.append(num)
    try:
        return laws[m.group(1).lower()](*pos, **kw)
    except TypeError as e:
        raise ValueError(f"friction: {e}; got {text!r}") from None
