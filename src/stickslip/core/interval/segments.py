"""One step of the stick-to-slip map H over a ball of breakaway times, with proven events.

``step(model, T0, d, guide)`` follows the motion from a breakaway at any time tau0 in the ball
T0 (direction d) to the next breakaway, segment by segment, along the event sequence that the
float engine found (``guide``), and proves it:

* on each segment the switching function (slip: g = sig (x' - x_v); stick: |G| < x_fs) is
  proven nonzero from the segment's start up to the lower end of the next event's interval,
  by mean-value enclosures f(c) + f'(S)(S - c) on pieces S, bisected where a piece fails
  (a slip starts at belt speed, g(0) = 0 exactly: there g' > 0 on [0, h] is proven instead);
* each event is a proven simple root: interval Newton N(U) = c - f(c)/f'(U) inside U, with
  f'(U) of the proven crossing sign (g' < 0 into belt speed, d G' > 0 at a breakaway), so
  for every tau0 in T0 exactly one root lies in U and none before;
* what happens at belt speed is proven: |G| < x_fs (stick) or sig G < -x_fs (reversal).

Along the way the variations of the engine (``_kernels/engine.py``: the transition matrix of
each slip and the saltation of each switch, shared/notes/nonsmooth-sensitivity.md) give the
enclosure of H' = d tau_{n+1} / d tau_n over the whole ball T0: each formula is evaluated on
balls that contain the true values at every tau0, so the result contains H'(tau0) for all of
them.  Anything that is not proven raises ``NotProven`` with the reason; callers turn it
into ``ok = False`` and never let it escape as an error.
"""

from __future__ import annotations

from dataclasses import dataclass

from flint import arb

from .closed_form import BallModel, hull

__all__ = ["NotProven", "ProvenEvent", "ProvenStep", "step", "flow", "advance", "STICK", "BREAKAWAY", "REVERSAL"]

STICK, BREAKAWAY, REVERSAL = "stick", "breakaway", "reversal"
MAX_PIECES = 20000       # pieces of one segment's sign proof
MIN_PIECE = 1e-13        # relative width below which a failing piece is not split again
MAX_INFLATE = 12         # epsilon-inflations of an event's Newton interval


class NotProven(Exception):
    """A step of a proof that could not be done; the message says which and where."""


@dataclass(frozen=True)
class ProvenEvent:
    """A switching event: its kind, the enclosure of its absolute time tau, the mode after
    it (0 stick, +-1 slip direction), the enclosure of the switching function's slope
    there (its sign is the proven crossing direction) and of the position x there."""
    kind: str
    time: arb
    mode: int
    slope: arb
    x: arb


@dataclass(frozen=True)
class ProvenStep:
    """H from a ball of breakaway times: the next breakaway's time and direction, the
    enclosure of H' over the ball, and the proven events on the way."""
    time: arb
    direction: int
    derivative: arb
    events: tuple


def step(model: BallModel, T0: arb, d: int, guide) -> ProvenStep:
    """H on the ball T0 of breakaway times into slip direction d, along ``guide``: the float
    engine's events of this step, (kind, tau, mode after) triples ending with the breakaway
    (its mode is the new slip direction, the one event whose outcome the guide chooses:
    which limit G reaches is then proven)."""
    if not guide or guide[-1][0] != BREAKAWAY:
        raise NotProven("the float walk's events end without a breakaway")
    col = (arb(1), model.forcing(T0, 1), arb(0))          # (dtau, dx, dv) at a breakaway
    t, _, _, mode, cols, events = advance(model, T0, model.breakaway_x(T0, d), model.xv, d,
                                          [col], guide, True)
    return ProvenStep(t, mode, cols[0][0], events)


def flow(model: BallModel, t0: arb, x0, v0, mode: int, guide, t_end: arb):
    """The motion from the state (x0, v0) at the fixed time t0 (mode: the slip direction;
    x0, v0 balls) to the fixed time t_end, along the guide's events, none of them a stick
    at t_end.  Returns (x, v, J, events), J the 2 x 2 enclosure of d(x, v)(t_end)/d(x0, v0).
    """
    cols = [(arb(0), arb(1), arb(0)), (arb(0), arb(0), arb(1))]
    at_belt = bool(v0 == model.xv)
    t, x, v, mode, cols, events = advance(model, t0, x0, v0, mode, cols, guide, at_belt)
    if mode == 0:
        raise NotProven("the motion is stuck at the end time: not supported")
    where = f"the last slip, from tau = {float(t.mid()):.12g} to the end time"
    st = model.slip_start(t, x, v, mode)
    S = t_end - t
    # the end as a float at or above S's upper end (the proof must cover all of S)
    _no_event(model, st, float(S.upper()) * (1 + 1e-15) + 1e-300, where,
              at_belt or bool(events))
    x1, v1, _ = model.slip(st, S)
    acc0 = model.acceleration(t, x, v, mode)
    J = [model.transition(S, dx - v * dt, dv - acc0 * dt) for dt, dx, dv in cols]
    return x1, v1, ((J[0][0], J[1][0]), (J[0][1], J[1][1])), events


def advance(model, t, x, v, mode, cols, guide, at_belt):
    """Follow the motion from (t, x, v) in `mode` through the guide's events, proving each,
    and carry the perturbation columns (dtau, dx, dv) (engine.next_event's variations).

    at_belt: the first slip starts at belt speed (x' = x_v: its g(0) = 0 exactly).
    Returns (t, x, v, mode, cols, events) after the last event."""
    events = []
    for i, (kind, tau, new) in enumerate(guide):
        where = f"segment {i + 1} from tau = {float(t.mid()):.12g}"
        if mode == 0:
            if kind != BREAKAWAY:
                raise NotProven(f"{where}: the float walk has a {kind} after a stick")
            U, slope = _stick_end(model, t, x, new, float(tau - t.mid()), where)
            t = t + U
            f1 = model.forcing(t, 1)
            g1 = slope * new         # G'(t2): dtau2 = (dx - x_v dtau) / G', dx2 = F'(t2) dtau2
            cols = [(dt2, f1 * dt2, arb(0))
                    for dt2 in ((dx - model.xv * dt) / g1 for dt, dx, _ in cols)]
            x, v, mode = model.breakaway_x(t, new), model.xv, new
            events.append(ProvenEvent(BREAKAWAY, t, new, slope, x))
            at_belt = True
            continue
        st = model.slip_start(t, x, v, mode)
        acc0 = model.acceleration(t, x, v, mode)
        U, slope = _slip_end(model, st, float(tau - t.mid()), where, at_belt)
        x1, _, acc1 = model.slip(st, U)
        out = []
        for dt, dx, dv in cols:
            fx, fv = model.transition(U, dx - v * dt, dv - acc0 * dt)
            dt1 = -fv / acc1
            out.append((dt1, fx + model.xv * dt1, arb(0)))
        cols = out
        t, x, v = t + U, x1, model.xv
        G = model.needed_friction(t, x)
        if model.inside_stick(G):
            got, mode = STICK, 0
        elif model.reverses(G, mode):
            got, mode = REVERSAL, -mode
        else:
            raise NotProven(f"{where}: at belt speed |G| = x_fs is not excluded (G = {G}): "
                            "a stick-or-reversal grazing")
        if got != kind:
            raise NotProven(f"{where}: proven {got} where the float walk has {kind}")
        events.append(ProvenEvent(got, t, mode, slope, x))
        at_belt = True
    return t, x, v, mode, cols, tuple(events)


def _slip_end(model, st, guess, where, at_belt):
    """The slip st's end at belt speed: the proven root interval U (times after t0) of
    g = sig (x' - x_v), g' = sig x'' < 0 there, and g > 0 proven before it."""
    f, df = _relative_velocity(model, st)
    U, lo, slope = _root(f, df, guess, -1, st.t0, where + " (slip to belt speed)")
    _no_event(model, st, lo, where, at_belt)
    return U, slope


def _relative_velocity(model, st):
    """g(u) at thin u and g'(S) over S of the slip st (g = sig (x' - x_v))."""
    def f(u):
        return model.relative_velocity(model.slip(st, u)[1], st.sig)

    def df(S):
        return st.sig * model.slip(st, S)[2]
    return f, df


def _no_event(model, st, b, where, at_belt):
    """g > 0 proven on (0, b] of the slip st (on [0, b] unless at_belt: g(0) = 0)."""
    f, df = _relative_velocity(model, st)
    if at_belt and not bool(df(arb(0)) > 0):
        # g(0) = g'(0) = 0: the first piece, [0, b], needs g' > 0 on it, so no bisection
        # can prove it; say why instead of 'near u = 0 ... (a grazing, or the box ...)'
        raise NotProven(f"{where}: the slip leaves belt speed tangentially (relative "
                        f"acceleration {df(arb(0))} at its start; x_fs = x_fk makes every "
                        f"breakaway so), which these proofs do not separate from belt speed")

    def piece(a, b):
        S = hull(a, b)
        if a == 0.0 and at_belt:     # g(0) = 0 exactly: g increasing on [0, b] proves it
            return bool(df(S) > 0)
        c = arb(0.5 * (a + b))
        return bool(f(c) + df(S) * (S - c) > 0)

    _prove_pieces(piece, 0.0, b, where + ": slip relative velocity")


def _stick_end(model, t1, x1, d, guess, where):
    """The stick from (t1, x1)'s breakaway towards d: the proven root interval U of
    d G - x_fs with d G' > 0 there, and |G| < x_fs proven before it."""
    def f(u):
        return model.breakaway_excess(model.stick_friction(t1, x1, u)[0], d)

    def df(S):
        return d * model.stick_friction(t1, x1, S)[1]

    U, lo, slope = _root(f, df, guess, 1, t1, where + " (breakaway)")
    G_at = model.stick_friction(t1, x1, U)[0]
    if not bool(d * G_at > 0):
        raise NotProven(f"{where}: the breakaway's side d = {d:+d} is not proven")

    def piece(a, b):
        S = hull(a, b)
        c = arb(0.5 * (a + b))
        G, _ = model.stick_friction(t1, x1, c)
        _, G1 = model.stick_friction(t1, x1, S)
        return model.inside_stick(G + G1 * (S - c))

    _prove_pieces(piece, 0.0, lo, where + ": stick margin x_fs - |G|")
    return U, slope


def _root(f, df, guess, sign, t0, where):
    """Interval Newton with epsilon-inflation around the float guess of a root in u > 0.

    f(u): the switching function at a thin u (a ball: the segment's start is a ball);
    df(U): its slope over U, which must have the sign `sign`.  Returns (N, lo, slope): N the
    tightened root enclosure, [lo, hi] (floats) the interval in which the root is proven
    unique, slope the enclosure of f' on N."""
    w = 1e-12 * (1.0 + abs(guess)) + 4.0 * float(t0.rad())
    for _ in range(MAX_INFLATE):
        lo, hi = guess - w, guess + w
        if lo <= 0.0:
            raise NotProven(f"{where}: the event is not separated from the segment's start")
        U = hull(lo, hi)
        D = df(U)
        if not bool(sign * D > 0):
            raise NotProven(f"{where}: the switching function's slope {D} is not proven "
                            f"{'positive' if sign > 0 else 'negative'} around the event "
                            f"(not a proven simple root: a tangency?)")
        c = arb(U.mid())
        N = c - f(c) / D
        if bool(N > lo) and bool(N < hi):
            for _ in range(2):            # tighten: N(N) inside N
                c = arb(N.mid())
                N = N.intersection(c - f(c) / df(N))
            return N, lo, df(N)
        guess = float(N.mid())
        w = max(2.0 * w, 2.0 * float(N.rad()))
    raise NotProven(f"{where}: interval Newton did not enclose the event")


def _prove_pieces(piece, a, b, what):
    """Prove piece(lo, hi) on pieces covering [a, b], bisecting a piece that fails."""
    stack = [(a, b)]
    n = 0
    while stack:
        lo, hi = stack.pop()
        n += 1
        if piece(lo, hi):
            continue
        if n > MAX_PIECES or hi - lo < MIN_PIECE * (1.0 + abs(hi)):
            raise NotProven(f"{what} not proven nonzero near u = {lo:.12g} after the "
                            "segment's start (a grazing, or the box is too wide)")
        mid = 0.5 * (lo + hi)
        stack.append((mid, hi))
        stack.append((lo, mid))
