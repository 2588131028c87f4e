"""The rich console, and progress bars on stderr shown only when stderr is a terminal.

The library never prints: it takes `progress(done, total)` callbacks, and these bars are them.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager


def console(stderr: bool = False):
    from rich.console import Console

    return Console(stderr=stderr, highlight=False, soft_wrap=True)


def show_progress() -> bool:
    """Progress bars go to stderr only when it is a terminal (never into logs or pipes)."""
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):  # pragma: no cover - closed or replaced stderr
        return False


def _progress():
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    columns = [TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn()]
    return Progress(*columns, console=console(stderr=True), transient=True)


@contextmanager
def progress_bar(description: str, total: float | None = None, *, enabled: bool = True):
    """A rich progress bar on stderr; yields a bar with `advance(n)` and `update(completed)`.

    The bar is also callable as `bar(done, total=None)`, the library's progress-callback
    signature (`StateSpace.build(progress=...)`, `compile_circuit(progress=...)`, ...).
    Disabled, it is a no-op: nothing is printed and rich is not imported.
    """
    if not enabled:
        yield _NullBar()
        return
    with _progress() as prog:
        tid = prog.add_task(description, total=total)
        yield _Bar(prog, tid)


@contextmanager
def progress_stages(*, enabled: bool = True):
    """Bars for a library call with named stages: yields `report(stage, done, total=None)`.

    Each new stage name gets its own bar below the earlier ones; this is the callback
    `fss_sat.debug.check(progress=...)` takes. Disabled, `report` does nothing.
    """
    if not enabled:
        yield _null_stage
        return
    with _progress() as prog:
        tids: dict[str, object] = {}

        def report(stage: str, done: float, total: float | None = None) -> None:
            tid = tids.get(stage)
            if tid is None:
                tid = tids[stage] = prog.add_task(stage, total=total)
            prog.update(tid, completed=done, total=total)

        yield report


def _null_stage(stage: str, done: float, total: float | None = None) -> None:
    pass


class _NullBar:
    def __call__(self, done: float, total: float | None = None) -> None:
        pass

    def describe(self, text: str) -> None:
        pass

    def advance(self, n: float = 1) -> None:
        pass

    def update(self, completed: float, total: float | None = None) -> None:
        pass


class _Bar:
    def __init__(self, prog, tid) -> None:
        self._prog, self._tid = prog, tid

    def __call__(self, done: float, total: float | None = None) -> None:
        self.update(done, total)

    def describe(self, text: str) -> None:
        """Replace the bar's label (e.g. the block of work now running)."""
        self._prog.update(self._tid, description=text)

    def advance(self, n: float = 1) -> None:
        self._prog.advance(self._tid, n)

    def update(self, completed: float, total: float | None = None) -> None:
        if total is None:
            self._prog.update(self._tid, completed=completed)
        else:
            self._prog.update(self._tid, completed=completed, total=total)
