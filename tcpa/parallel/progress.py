"""Progress bars (rich) for long work: shown on a terminal, silent with --quiet or when the
output is not a terminal."""

from __future__ import annotations

import sys


class Progress:
    """``with Progress(total, "fitting") as bar: bar.advance()``; also an optuna callback."""

    def __init__(self, total: int, description: str, enabled: bool | None = None):
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.total = total
        self.description = description
        self._p = None

    def __enter__(self):
        if self.enabled:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn
            from rich.progress import Progress as RichProgress

            self._p = RichProgress(
                TextColumn("{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[rate]}"),
                TimeRemainingColumn(),
                console=Console(stderr=True),
                transient=True,
            )
            self._p.start()
            self._task = self._p.add_task(self.description, total=self.total, rate="")
        return self

    def set_total(self, total: int) -> None:
        self.total = total
        if self._p is not None:
            self._p.update(self._task, total=total)

    def advance(self, n: int = 1, description: str | None = None) -> None:
        if self._p is not None:
            task = self._p.tasks[0]
            speed = task.speed
            self._p.update(
                self._task,
                advance=n,
                rate=f"{speed:.1f}/s" if speed else "",
                **({"description": description} if description else {}),
            )

    def __call__(self, study=None, trial=None) -> None:  # optuna callback signature
        self.advance()

    def __exit__(self, *exc):
        if self._p is not None:
            self._p.stop()
        return False
