"""Progress reporting, passed in by the caller (the numerical code decides nothing about it).

Long runs (:func:`inspro.montecarlo.monte_carlo`) take a ``progress`` argument: any object
with ``start(total, desc)``, ``update(n)`` and ``close()`` (:class:`ProgressMeter`). The
library's default is :class:`NoProgress`; the CLI passes a :class:`TqdmProgress`, which
draws a bar on stderr only once a run has lasted ``delay`` seconds (short runs stay quiet).

Examples:
    >>> from inspro import progress
    >>> meter = progress.NoProgress()
    >>> meter.start(10, "work"); meter.update(10); meter.close()
"""

from __future__ import annotations

import sys
from typing import Any, Protocol, runtime_checkable

__all__ = ["NoProgress", "ProgressMeter", "TqdmProgress", "as_meter"]


@runtime_checkable
class ProgressMeter(Protocol):
    """What a long computation calls: ``start`` once (with the number of units, or None
    where an iteration's length is not known ahead), ``update`` per unit of work done,
    ``close`` at the end (also on error)."""

    def start(self, total: int | None, desc: str) -> None: ...

    def update(self, n: int = 1) -> None: ...

    def close(self) -> None: ...


class NoProgress:
    """Reports nothing (the library's default)."""

    def start(self, total: int | None, desc: str) -> None:
        """Begin a run of ``total`` units (None: not known ahead; ignored)."""

    def update(self, n: int = 1) -> None:
        """``n`` more units done (ignored)."""

    def close(self) -> None:
        """End of the run (ignored)."""


class TqdmProgress:
    """A tqdm bar on ``file`` (default stderr), shown once the run has lasted ``delay`` s.

    Args:
        delay: seconds before the bar appears (short runs draw nothing).
        file: the stream to draw on.
    """

    def __init__(self, delay: float = 3.0, file=None):
        self.delay = delay
        self.file = file
        self._bar: Any = None

    def start(self, total: int | None, desc: str) -> None:
        """Create the (delayed) bar for ``total`` units (None: a counter, no percentage)."""
        from tqdm import tqdm

        self._bar = tqdm(
            total=total, desc=desc, unit="call", delay=self.delay, file=self.file or sys.stderr
        )

    def update(self, n: int = 1) -> None:
        """Advance the bar by ``n`` units."""
        if self._bar is not None:
            self._bar.update(n)

    def close(self) -> None:
        """Close the bar (erasing nothing it drew)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def as_meter(progress) -> ProgressMeter:
    """``None`` / ``False``: :class:`NoProgress`; ``True``: a :class:`TqdmProgress`; a
    :class:`ProgressMeter` as it is. Anything else is a ValueError."""
    if progress is None or progress is False:
        return NoProgress()
    if progress is True:
        return TqdmProgress()
    if isinstance(progress, ProgressMeter):
        return progress
    raise ValueError(
        f"progress={progress!r}; expected None, a bool or an object with start(total, desc), "
        "update(n) and close() (inspro.progress.ProgressMeter)"
    )
