"""The rich console, tables, and progress bars on stderr shown only when stderr is a terminal.

The library never prints: it takes `progress(done, total)` callbacks, and these bars are them.
rich is imported only when something is drawn on a terminal (`print_table` writes plain
aligned text to files and pipes), so scripted runs do not pay for it.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from contextlib import contextmanager


def console(stderr: bool = False):
    from rich.console import Console

    return Console(stderr=stderr, highlight=False, soft_wrap=True)


def is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # pragma: no cover - closed or replaced stream
        return False


def print_table(title: str, header: Sequence[str], rows: Sequence[Sequence[object]], *, stderr: bool = False,
                right: Sequence[int] = ()) -> None:
    """A titled table: rich on a terminal, else plain text (the title, then the header and rows
    with aligned columns). Columns listed in `right` are right-justified."""
    stream = sys.stderr if stderr else sys.stdout
    if is_terminal(stream):
        from rich.table import Table

        table = Table(title=title)
        for k, name in enumerate(header):
            table.add_column(name, justify="right" if k in right else "left")
        for row in rows:
            table.add_row(*map(str, row))
        console(stderr=stderr).print(table)
        return
    cells = [list(map(str, header)), *([str(x) for x in row] for row in rows)]
    widths = [max(len(r[k]) for r in cells) for k in range(len(header))]
    lines = [title] + [
        "  ".join(c.rjust(w) if k in right else c.ljust(w) for k, (c, w) in enumerate(zip(r, widths))).rstrip()
        for r in cells
    ]
    stream.write("\n".join(lines) + "\n")


def show_progress() -> bool:
    """Progress bars go to stderr only when it is a terminal (never into logs or pipes)."""
    return is_terminal(sys.stderr)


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
