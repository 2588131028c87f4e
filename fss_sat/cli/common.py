"""Helpers shared by the CLI commands: task arguments, rich output and progress bars."""

from __future__ import annotations

import argparse
import json
import sys
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover - `fss-sat --help` loads no numpy / PDDL parser
    from fss_sat.domain import Task


def add_task_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("domain", metavar="DOMAIN", help="PDDL domain file, or a shipped domain name (tables; see fss-sat domains)")
    p.add_argument("problem", metavar="PROBLEM", help="PDDL problem file, or a shipped problem name (p01)")


def task_from(args: argparse.Namespace) -> Task:
    from fss_sat.domain import load_task

    return load_task(args.domain, args.problem)


def console(stderr: bool = False):
    from rich.console import Console

    return Console(stderr=stderr, highlight=False, soft_wrap=True)


def print_json(obj: object) -> None:
    sys.stdout.write(json.dumps(obj, indent=2, sort_keys=False) + "\n")


def check_output_path(path: str | None, what: str) -> None:
    """Before any work: an output file's folder exists and is writable, and it is not a folder.

    None or `-` is stdout. Raises `InputError` naming the path.
    """
    import os
    from pathlib import Path

    from fss_sat.errors import InputError

    if path is None or path == "-":
        return
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{path}: {what} is a directory, expected a file path")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        why = "is not a directory" if parent.exists() else "does not exist"
        raise InputError(f"{path}: cannot write {what}: {parent} {why}")
    if not os.access(parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise InputError(f"{path}: cannot write {what}: permission denied")


def check_output_dir(path: str | None, what: str) -> None:
    """Before any work: an output folder is a writable folder, or can be made (its nearest existing
    ancestor is a writable folder). Raises `InputError` naming the path."""
    import os
    from pathlib import Path

    from fss_sat.errors import InputError

    if path is None:
        return
    p = Path(path).absolute()
    base = next(q for q in (p, *p.parents) if q.exists())
    if not base.is_dir():
        raise InputError(f"{path}: cannot write {what}: {base} is not a directory")
    if not os.access(base, os.W_OK | os.X_OK):
        raise InputError(f"{path}: cannot write {what}: permission denied on {base}")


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
