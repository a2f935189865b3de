"""Progress of the long commands, on stderr only (stdout keeps the JSON and the tables).

On a terminal, a tqdm bar; otherwise (a log file, CI, a pipe) one plain line per
``every`` items and one at the end. Every long command shows it by default and takes
``--no-progress`` (:func:`add_progress_option`).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterable, Iterator
from typing import Any, TextIO, TypeVar

T = TypeVar("T")

#: Lines a non-terminal run prints at most per bar (plus the last one).
LINES_PER_BAR = 20


def add_progress_option(parser: argparse.ArgumentParser, what: str = "finished items") -> None:
    """Add ``--no-progress`` (destination ``no_progress``) to ``parser``.

    Args:
        parser: the command's parser.
        what: what the progress counts, for the help text (e.g. "episodes").
    """
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help=f"no progress on stderr (shown by default: a bar on a terminal, else lines of {what})",
    )


class Progress:
    """A counter of finished items shown on a stream (stderr by default).

    Args:
        total: the number of items, or None when unknown.
        desc: what is counted, printed first on every line.
        enabled: False shows nothing.
        every: items between two plain lines (None: about ``LINES_PER_BAR`` lines in all).
        stream: where to write (default ``sys.stderr``).
        bar: force the tqdm bar on (True) or off (False); None: a bar when the stream is a
            terminal.
        initial: items already done (a resumed run).
    """

    def __init__(
        self,
        total: int | None,
        desc: str,
        *,
        enabled: bool = True,
        every: int | None = None,
        stream: TextIO | None = None,
        bar: bool | None = None,
        initial: int = 0,
    ) -> None:
        self.total = total
        self.desc = desc
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self.done = initial
        if every is None:
            every = max(1, math.ceil((total or LINES_PER_BAR) / LINES_PER_BAR))
        self.every = every
        isatty = getattr(self.stream, "isatty", None)
        use_bar = bar if bar is not None else bool(isatty and isatty())
        self._bar = None
        if enabled and use_bar:
            from tqdm import tqdm

            self._bar = tqdm(total=total, desc=desc, file=self.stream, leave=False, initial=initial)

    def update(self, n: int = 1, note: str = "") -> None:
        """``n`` more items are done; ``note`` describes the last one (e.g. its result)."""
        if not self.enabled:
            return
        before = self.done
        self.done += n
        if self._bar is not None:
            if note:
                self._bar.set_postfix_str(note, refresh=False)
            self._bar.update(n)
            return
        last = self.total is not None and self.done >= self.total
        if last or self.done // self.every > before // self.every:
            self.line(note)

    def line(self, note: str = "") -> None:
        """Print the count now (a plain line, or the bar's postfix)."""
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.set_postfix_str(note)
            return
        count = f"{self.done}/{self.total}" if self.total is not None else str(self.done)
        text = f"{self.desc}: {count}" + (f" ({note})" if note else "")
        print(text, file=self.stream, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def progress_iter(
    items: Iterable[T], total: int | None, desc: str, enabled: bool = True
) -> Iterator[T]:
    """Yield ``items``, counting each one once the caller asks for the next."""
    with Progress(total, desc, enabled=enabled) as prog:
        for item in items:
            yield item
            prog.update()
