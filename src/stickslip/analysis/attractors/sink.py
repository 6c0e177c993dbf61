"""The sinks of a mapper's labels and its progress bar, shared by the Oscillator's
:class:`.mapper.AttractorMapper` and the System's :class:`.system.SystemAttractorMapper`
(both feed batches of labels to a sink: :class:`Labels` in memory, or a basins store)."""

from __future__ import annotations

import numpy as np

from ...core import bars

__all__ = ["Labels", "progress_bar"]


class Labels:
    """Labels and convergence times of m starts, in memory (8 bytes a start): the sink of
    :meth:`AttractorMapper.map_batches` that keeps nothing to resume."""

    def __init__(self, m: int):
        self.labels = np.empty(m, np.int32)
        self.convergence = np.empty(m, np.int32)

    def write(self, lo, hi, labels, conv):
        self.labels[lo:hi], self.convergence[lo:hi] = labels, conv

    def relabel(self, new):
        self.labels = new[self.labels]

    def resume(self, batches, per_batch):
        return 0, None           # in memory: nothing to resume

    def done(self, k, mapper):
        pass


def progress_bar(progress, total, per_start, what):
    """A bar over starts (``core.bars``: by default where stderr is a terminal and the
    starts need more than LONG_WORK breakaways)."""
    return bars.progress_bar(progress, total, "start", what, work=total * per_start)
