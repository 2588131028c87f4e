"""Helpers shared by the CLI commands: task arguments, rich output and progress bars."""

from __future__ import annotations

import argparse
import json
import sys
from contextlib import contextmanager

from fss_sat.domain import Task, load_task


def add_task_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("domain", metavar="DOMAIN", help="PDDL domain file")
    p.add_argument("problem", metavar="PROBLEM", help="PDDL problem file")


def task_from(args: argparse.Namespace) -> Task:
    return load_task(args.domain, args.problem)


def console(stderr: bool = False):
    from rich.console import Console

    return Console(stderr=stderr, highlight=False, soft_wrap=True)


def print_json(obj: object) -> None:
    sys.stdout.write(json.dumps(obj, indent=2, sort_keys=False) + "\n")


@contextmanager
def progress_bar(description: str, total: float | None = None, *, enabled: bool = True):
    """A rich progress bar on stderr; yields `advance(n)` / `update(completed)` callables."""
    if not enabled:
        yield _NullBar()
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    columns = [TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn()]
    with Progress(*columns, console=console(stderr=True), transient=True) as prog:
        tid = prog.add_task(description, total=total)
        yield _Bar(prog, tid)


class _NullBar:
    def advance(self, n: float = 1) -> None:
        pass

    def update(self, completed: float) -> None:
        pass


class _Bar:
    def __init__(self, prog, tid) -> None:
        self._prog, self._tid = prog, tid

    def advance(self, n: float = 1) -> None:
        self._prog.advance(self._tid, n)

    def update(self, completed: float) -> None:
        self._prog.update(self._tid, completed=completed)
