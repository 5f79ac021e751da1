"""Progress of long loops (training epochs, replayed samples) and the bar that shows it.

A `Progress` is a callable `progress(done, total)`: a long loop calls it after each finished
step with the number of steps done so far and the planned total; a loop that stops early (BAL's
early stopping) ends with one call `progress(done, done)`. It only watches: it must not change
what the loop computes.

Functions with a long loop take `progress=None`. Code that does not build the model itself (the
pipeline's `train_*` functions construct and fit it inside) is reached with `reporting`::

    with ProgressBar("train bal", "epoch") as bar, reporting(bar):
        model = train_bal(...)      # BAL.fit finds the bar through `current(None)`

An explicit `progress=` argument wins over `reporting`; outside a `reporting` block nothing is
reported. `ProgressBar` is the command line's display: a tqdm bar on stderr, so that stdout keeps
only the summary lines.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Any

__all__ = ["Progress", "ProgressBar", "current", "reporting"]

Progress = Callable[[int, int], None]
"""`progress(done, total)`: steps finished so far and the planned number of steps."""

_REPORTING: ContextVar[Progress | None] = ContextVar("devrobot_progress", default=None)


@contextmanager
def reporting(progress: Progress | None) -> Iterator[Progress | None]:
    """Report the long loops run inside the block to `progress` (None: report nothing)."""
    token = _REPORTING.set(progress)
    try:
        yield progress
    finally:
        _REPORTING.reset(token)


def current(progress: Progress | None) -> Progress | None:
    """`progress` if given, else the callable of the enclosing `reporting` block, else None."""
    return progress if progress is not None else _REPORTING.get()


class ProgressBar:
    """A tqdm bar on stderr fed by `progress(done, total)` calls (a `Progress`).

    The bar opens at the first call (when the total is known) and closes when `done` reaches
    `total` (so that a summary printed next starts on its own line), with `close()` or at the
    end of a `with` block; `enabled=False` makes every call a no-op (`--no-progress`).
    """

    def __init__(self, desc: str, unit: str, *, enabled: bool = True) -> None:
        self.desc = desc
        self.unit = unit
        self.enabled = enabled
        self._bar: Any = None

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(
                total=total, desc=self.desc, unit=self.unit, file=sys.stderr, dynamic_ncols=True
            )
        elif total != self._bar.total:
            self._bar.total = total
        self._bar.update(done - self._bar.n)
        if done >= total:
            self.close()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
