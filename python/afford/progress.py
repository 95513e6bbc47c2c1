"""Progress of long calls (``afford.compare``, ``afford.explore``): plain lines, the CLI's,
every few seconds and at the end.

``progress=None`` (the default) writes them to ``sys.stderr`` when it is not a terminal (a
pipe, a log file, a notebook; a terminal shows the comparison's bar instead), ``progress=True``
writes them there in any case, ``progress=False`` silences them, and a callable receives each
line (a ``str`` such as ``afford: compare: 2/6 runs done, 10.0 s elapsed, ETA 20 s``) instead.
"""

from __future__ import annotations

import sys
import time
from typing import Callable, Union

from . import _native

Progress = Union[bool, None, Callable[[str], object]]

#: Seconds between two lines.
EVERY: float = _native.PROGRESS_EVERY


def to_stderr(line: str) -> None:
    """Writes a progress line to ``sys.stderr``."""
    print(line, file=sys.stderr, flush=True)


def sink(progress: Progress) -> Callable[[str], object] | None:
    """Where the lines of ``progress`` go (see the module documentation), or ``None``."""
    if progress is None:
        return None if sys.stderr.isatty() else to_stderr
    if progress is True:
        return to_stderr
    if progress is False:
        return None
    if callable(progress):
        return progress
    raise TypeError(f"progress: expected None, a bool or a callable, got {type(progress).__name__}")


class Lines:
    """The lines of a loop run in Python, to ``lines`` (what ``sink`` returns): ``update(done)``
    after each unit sends one when ``EVERY`` seconds have passed since the last,
    ``finish(done)`` the last one."""

    def __init__(self, lines: Callable[[str], object] | None, what: str, unit: str, total: int):
        self.sink, self.what, self.unit, self.total = lines, what, unit, total
        self.began = self.last = time.monotonic()

    def update(self, done: int) -> None:
        now = time.monotonic()
        if self.sink is not None and now - self.last >= EVERY:
            self.last = now
            self.send(done)

    def finish(self, done: int) -> None:
        if self.sink is not None:
            self.send(done)

    def send(self, done: int) -> None:
        elapsed = time.monotonic() - self.began
        self.sink(_native.progress_line(self.what, self.unit, done, self.total, elapsed))
