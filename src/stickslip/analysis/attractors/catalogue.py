"""The catalogue being collected: an entry per attractor (its reference tail and member
count), tails assigned to entries in the order given by the identification rules of the
package docstring, and the entries sorted canonically into :class:`.Attractor` s at the end."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .matching import (_TWO_PI, GRID_CELLS, KINDS, MATCH_TOL, OVERLAP, _cell_index,
                       _cycle_convergence, _on_reversals, _settled, cells, cycle_distance,
                       overlap, widen)
from .result import Attractor
from .signature import attractor_signature
from .slip_only import REVERSING, SLIP_ONLY_REASON, slip_only_cycle
from .tails import _Tails


@dataclass
class _Entry:
    """An attractor being collected: its reference (first) tail and member count."""
    kind: str
    period: int
    key: int                    # slip direction of a permanent slip, else 0
    cycle: np.ndarray           # reference phases: the cycle (periodic) or the tail
    cycle_dir: np.ndarray
    cycle_x: np.ndarray
    cells: np.ndarray | None    # cells its tails visited (non-periodic), grown as they join
    exponent: float
    forcing_periods: int
    start: tuple
    count: int = 0
    signature: tuple = ()       # a slip-only orbit's segments (stroboscopic orbit)

    def record(self) -> dict:
        """The entry as JSON values, exactly (floats by repr; cells as the indices set)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out.update({k: out[k].tolist() for k in ("cycle", "cycle_dir", "cycle_x")},
                   cells=None if self.cells is None else np.flatnonzero(self.cells).tolist(),
                   exponent=None if math.isnan(self.exponent) else self.exponent,
                   start=list(self.start), signature=list(self.signature))
        return out

    @classmethod
    def from_record(cls, rec: dict) -> _Entry:
        """The entry of :meth:`record`."""
        cells = None
        if rec["cells"] is not None:
            cells = np.zeros(2 * GRID_CELLS, bool)
            cells[rec["cells"]] = True
        return cls(**{**rec, "cycle": np.array(rec["cycle"], float),
                      "cycle_dir": np.array(rec["cycle_dir"], float),
                      "cycle_x": np.array(rec["cycle_x"], float), "cells": cells,
                      "exponent": math.nan if rec["exponent"] is None else rec["exponent"],
                      "start": tuple(rec["start"]), "signature": tuple(rec["signature"])})


class _Collector:
    """Assigns tails to entries in the order given, creating an entry for a tail that
    matches none (package docstring: identification); entries are sorted at the end."""

    def __init__(self, osc):
        self.osc = osc
        self.entries: list[_Entry] = []
        self._cycles = {}      # slip_only_cycle by (phase, x, direction): settle_probes's

    def assign(self, tails: _Tails, starts: np.ndarray):
        """(labels, convergence) of a batch, labels indexing self.entries (-1 unresolved)."""
        b = len(starts)
        labels = np.full(b, -1, np.int64)
        conv = np.full(b, -1, np.int64)
        resolved = np.isin(tails.kind, KINDS) & ~((tails.kind == "periodic") &
                                                  (tails.period == 0))
        for kind in KINDS:
            rows = np.nonzero(resolved & (tails.kind == kind))[0]
            if kind == "periodic":
                for p in np.unique(tails.period[rows]):
                    self._periodic(tails, starts, rows[tails.period[rows] == p], int(p),
                                   labels, conv)
            elif kind in ("quasi-periodic", "chaotic"):
                self._nonperiodic(tails, starts, rows, kind, labels, conv)
            elif len(rows):
                self._steady(tails, starts, rows, kind, labels, conv)
        if tails.reason is not None:
            rows = np.nonzero((tails.reason == SLIP_ONLY_REASON) & (tails.mode != 0)
                              & (labels == -1))[0]
            if len(rows):
                self._reversing(tails, starts, rows, labels, conv)
        for e in range(len(self.entries)):
            self.entries[e].count += int(np.sum(labels == e))
        return labels, conv

    # periodic: cycles compared under all cyclic shifts
    def _periodic(self, tails, starts, rows, p, labels, conv):
        cyc = tails.phi[rows, -p:]
        cdir = tails.direction[rows, -p:]
        todo = np.ones(len(rows), bool)
        for e, ent in enumerate(self.entries):
            if ent.kind == "periodic" and ent.period == p and todo.any():
                same = todo & (cycle_distance(cyc, cdir, ent.cycle, ent.cycle_dir)
                               <= MATCH_TOL)
                labels[rows[same]] = e
                todo &= ~same
        while todo.any():                    # each pass makes one entry: at most len(rows)
            i = int(np.argmax(todo))
            r = rows[i]
            t = tails.t[r]
            self.entries.append(_Entry(
                kind="periodic", period=p, key=0, cycle=cyc[i].copy(), cycle_dir=cdir[i].copy(),
                cycle_x=tails.x[r, -p:].copy(), cells=None,
                exponent=float(np.mean(np.log(np.abs(tails.derivative[r, -p:])))),
                forcing_periods=int(np.rint((t[-1] - t[-1 - p]) / self.osc.period)),
                start=tuple(float(s) for s in starts[r])))
            same = todo & (cycle_distance(cyc, cdir, cyc[i], cdir[i]) <= MATCH_TOL)
            labels[rows[same]] = len(self.entries) - 1
            todo &= ~same
        for e in np.unique(labels[rows]):
            ent = self.entries[e]
            sel = rows[labels[rows] == e]
            conv[sel] = _cycle_convergence(tails, sel, ent.cycle, ent.cycle_dir)

    # quasi-periodic / chaotic: overlapping cells of the circle grid
    def _nonperiodic(self, tails, starts, rows, kind, labels, conv):
        if not len(rows):
            return
        tail = tails.tail
        mask = cells(tails.phi[rows, tail], tails.direction[rows, tail])
        todo = np.ones(len(rows), bool)
        for e, ent in enumerate(self.entries):
            if ent.kind == kind:
                self._absorb(mask, todo, ent, e, rows, labels)
        while todo.any():                    # each pass makes one entry: at most len(rows)
            i = int(np.argmax(todo))
            r = rows[i]
            self.entries.append(_Entry(
                kind=kind, period=0, key=0, cycle=tails.phi[r, tail].copy(),
                cycle_dir=tails.direction[r, tail].copy(), cycle_x=tails.x[r, tail].copy(),
                cells=mask[i].copy(), exponent=float(tails.exponent[r]), forcing_periods=0,
                start=tuple(float(s) for s in starts[r])))
            self._absorb(mask, todo, self.entries[-1], len(self.entries) - 1, rows, labels)
        for e in np.unique(labels[rows]):
            sel = rows[labels[rows] == e]
            inside = widen(self.entries[e].cells[None])[0][_cell_index(tails.phi[sel],
                                                                       tails.direction[sel])]
            conv[sel] = _settled(inside)

    @staticmethod
    def _absorb(mask, todo, ent, e, rows, labels):
        """Give entry e the tails (todo) on it, growing its cells, until none joins (each
        pass takes at least one tail, so at most len(rows) passes)."""
        while todo.any():
            same = todo & (overlap(mask, ent.cells) >= OVERLAP)
            if not same.any():
                return
            labels[rows[same]] = e
            ent.cells |= mask[same].any(axis=0)
            todo &= ~same

    # permanent slip (per direction) and permanent stick
    def _steady(self, tails, starts, rows, kind, labels, conv):
        keys = tails.mode[rows] if kind == "permanent slip" else np.zeros(len(rows), np.int8)
        for key in np.unique(keys):
            sel = rows[keys == key]
            e = next((j for j, ent in enumerate(self.entries)
                      if ent.kind == kind and ent.key == key), None)
            if e is None:
                self.entries.append(_Entry(
                    kind=kind, period=0, key=int(key), cycle=np.empty(0),
                    cycle_dir=np.empty(0, np.int8), cycle_x=np.empty(0), cells=None,
                    exponent=np.nan, forcing_periods=0,
                    start=tuple(float(s) for s in starts[sel[0]])))
                e = len(self.entries) - 1
            labels[sel] = e
            conv[sel] = tails.count[sel]

    # slip-only motion with reversals: its stroboscopic orbit
    def _reversing(self, tails, starts, rows, labels, conv):
        """Rows stopped after MAX_BETWEEN reversals without a stick: each ends at a
        reversal (phase, x); it is on an entry when that is within MATCH_TOL of one of the
        entry's reversals, else its stroboscopic orbit (:func:`.slip_only.slip_only_cycle`) makes a new
        entry, or the row stays unresolved when there is none."""
        phase, x = self._final_reversals(tails, rows)
        todo = np.ones(len(rows), bool)
        for e, ent in self._slip_only_entries():
            if todo.any():
                same = todo & _on_reversals(phase, x, ent)
                labels[rows[same]] = e
                todo &= ~same
        while todo.any():                    # each pass settles row i: at most len(rows)
            i = int(np.argmax(todo))
            todo[i] = False
            ent = self._slip_only_entry(phase[i], x[i], tails.mode[rows[i]],
                                        starts[rows[i]])
            if ent is None:
                continue                     # no stable slip-only orbit: unresolved
            self.entries.append(ent)
            same = todo & _on_reversals(phase, x, ent)
            same[i] = True
            labels[rows[same]] = len(self.entries) - 1
            todo &= ~same
        found = rows[labels[rows] >= 0]
        conv[found] = tails.count[found]

    def _slip_only_entry(self, phase, x, direction, start):
        """The entry of the stable slip-only orbit through the reversal (phase, x)
        (:func:`.slip_only.slip_only_cycle`); None if there is none."""
        cyc = self._cycle(phase, x, direction)
        return None if cyc is None else _Entry(**cyc, start=tuple(float(s) for s in start))

    def _cycle(self, phase, x, direction) -> dict | None:
        """slip_only_cycle through the reversal (phase, x), once per batch (settle_probes
        finds it first)."""
        key = (float(phase), float(x), int(direction))
        if key not in self._cycles:
            self._cycles[key] = slip_only_cycle(self.osc, phase, x, direction)
        return self._cycles[key]

    def _final_reversals(self, tails, rows):
        """(phase, x) of the final state of rows stopped "no breakaway": a reversal."""
        return np.mod(tails.final[rows, 1] * self.osc.omega, _TWO_PI), tails.final[rows, 2]

    def _slip_only_entries(self):
        """(label, entry) of the slip-only orbits with reversals found so far."""
        return [(e, ent) for e, ent in enumerate(self.entries)
                if ent.kind == "permanent slip" and ent.key == REVERSING]

    def settle_probes(self, tails: _Tails, starts: np.ndarray, full) -> None:
        """Make a batch run with a probe bound (tails.PROBE_BETWEEN switches between two
        breakaways) what a run with the full bound gives, before it is assigned.

        A row the probe stopped "no breakaway" is kept when its final reversal is within
        MATCH_TOL of a reversal of a slip-only orbit already known: an entry, or the orbit
        of a row rerun before it in this batch (the entry :meth:`_reversing` will make from
        that row).  Any other such row is run again from its start with the full bound,
        ``full(starts) -> _Tails``, and put in its place: entries come only from full runs,
        and only the first start on each slip-only orbit pays the full bound."""
        self._cycles = {}
        rows = np.nonzero(tails.reason == SLIP_ONLY_REASON)[0]
        if not len(rows):
            return
        known = [ent for _, ent in self._slip_only_entries()]
        phase, x = self._final_reversals(tails, rows)
        for j, r in enumerate(rows):
            if tails.mode[r] != 0 and self._on_any(phase[j], x[j], known):
                continue
            tails.put([r], full(starts[r:r + 1]))
            if tails.reason[r] != SLIP_ONLY_REASON or tails.mode[r] == 0:
                continue                            # not slip-only: assigned as it is
            p, xr = self._final_reversals(tails, r)
            if not self._on_any(p, xr, known):      # a new orbit: _reversing's new entry
                cyc = self._cycle(p, xr, tails.mode[r])
                if cyc is not None:
                    known.append(_Entry(**cyc, start=()))

    @staticmethod
    def _on_any(phase, x, entries) -> bool:
        """Whether the reversal (phase, x) is on one of the entries (_on_reversals)."""
        return any(_on_reversals(np.array([phase]), np.array([x]), ent)[0] for ent in entries)

    def finish(self, n_starts: int):
        """(attractors sorted canonically, their unresolved share, renumbering): new[l] is
        the final label of provisional label l, new[-1] = -1 (unresolved stays -1)."""
        order = sorted(range(len(self.entries)), key=lambda e: self._sort_key(self.entries[e]))
        new = np.empty(len(self.entries) + 1, np.int32)
        new[-1] = -1
        new[order] = np.arange(len(order))
        out = tuple(self._attractor(self.entries[e], lab, n_starts)
                    for lab, e in enumerate(order))
        unresolved = (n_starts - sum(e.count for e in self.entries)) / n_starts
        return out, unresolved, new

    @staticmethod
    def _sort_key(ent):
        low = float(ent.cycle.min()) if len(ent.cycle) else 0.0
        return (KINDS.index(ent.kind), ent.period, low, ent.key)

    def _attractor(self, ent, label, n_starts) -> Attractor:
        orbit, x, dirs = ent.cycle, ent.cycle_x, ent.cycle_dir
        if ent.kind == "periodic":
            j = int(np.argmin(orbit))
            orbit, x, dirs = (np.roll(a, -j) for a in (orbit, x, dirs))
        return Attractor(kind=ent.kind, period=ent.period,
                         signature=attractor_signature(self.osc, ent.kind, ent.period, ent.key,
                                                       orbit, dirs, ent.signature or None),
                         orbit=orbit, x=x, direction=dirs.astype(np.int8),
                         share=ent.count / n_starts, exponent=ent.exponent,
                         forcing_periods=ent.forcing_periods, start=ent.start, label=label)
