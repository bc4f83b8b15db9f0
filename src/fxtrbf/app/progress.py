"""The one progress bar of fxtrbf's commands (reproduce, campaigns, tuning), on ``tqdm``.

One line on stderr with the count, the rate and the time left; redrawn in place on a terminal,
and in a log (not a terminal) a line at most every few seconds; nothing for the first second (a
command refused at once prints its error line alone). ``enabled=False`` (``--quiet``) draws
nothing.
"""

from __future__ import annotations

import sys


class Progress:
    """A progress bar over ``total`` items of ``what`` (runs, trials), titled ``title``.

    Args:
        total: Items to do.
        enabled: Whether to draw anything.
        what: What the items are, for the unit.
        title: The bar's title.
    """

    def __init__(self, total: int, enabled: bool, what: str = "runs",
                 title: str = "campaign") -> None:
        self.total, self.done = total, 0
        self.enabled = enabled and total > 0
        self._bar = None
        if self.enabled:
            from tqdm import tqdm

            tty = sys.stderr.isatty()
            self._bar = tqdm(total=total, desc=title, unit=f" {what}", file=sys.stderr,
                             dynamic_ncols=tty, ncols=None if tty else 100, ascii=not tty,
                             mininterval=0.1 if tty else 5.0, leave=True,
                             delay=1.0)  # nothing drawn for a command that stops at once

    def advance(self, count: int = 1, label: str | None = None) -> None:
        """Count ``count`` more done (and show ``label``, e.g. the run just finished)."""
        self.done += count
        if self._bar is not None:
            if label is not None:
                self._bar.set_postfix_str(label, refresh=False)
            self._bar.update(count)
            if self.done >= self.total:
                self.close()

    def show(self, label: str) -> None:
        """Show ``label`` (what the command does now) without counting anything."""
        if self._bar is not None:
            self._bar.set_postfix_str(label)

    def close(self) -> None:
        """End the bar's line (idempotent)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
