"""Progress bars on stderr, one rule for every tool: a tqdm bar where ``progress`` is True,
none where it is False, and by default (None) a bar when stderr is a terminal and the work
is long.  The bar is cleared when it closes (``leave=False``), so a command's own last line
(its result, or "stickslip: interrupted: ...") stays the last thing on the terminal."""

from __future__ import annotations

import sys

__all__ = ["LONG_WORK", "NoBar", "progress_bar"]

# Breakaways (or events) from which a tool shows its bar by default: ~1 s of the engine
# (~2.5e6 a second measured on one core).
LONG_WORK = 2_000_000


class NoBar:
    """The bar of a run that shows none (``n``: the units done, as tqdm's)."""

    n = 0

    def update(self, k=1):
        pass

    def close(self):
        pass


def progress_bar(progress, total, unit: str, desc: str, work: float | None = None,
                 delay: float = 0.0):
    """A tqdm bar over ``total`` units of ``unit``, or a NoBar.

    progress : True / False force it; None shows it when stderr is a terminal and ``work``
    (the run's size in breakaways; None: unknown, shown) exceeds LONG_WORK.
    delay : seconds before the bar first shows (a run shorter than that shows none).
    """
    if progress is None:
        progress = sys.stderr.isatty() and (work is None or work > LONG_WORK)
    if not progress:
        return NoBar()
    from tqdm.auto import tqdm
    return tqdm(total=total, unit=unit, desc=desc, leave=False, delay=delay)
