"""Helpers shared by the CLI commands: task arguments, output checks and rich output."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover - `fss-sat --help` loads no numpy / PDDL parser
    from fss_sat.domain import Task


def add_task_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("domain", metavar="DOMAIN", help="PDDL domain file, or a shipped domain name (tables; see fss-sat domains)")
    p.add_argument("problem", metavar="PROBLEM", help="PDDL problem file, or a shipped problem name (p01)")
    add_strict_arg(p)
    p.add_argument("--timings", action="store_true",
                   help="print the seconds of each loading stage (read, parse, ..., ground) to stderr")


def add_strict_arg(p: argparse.ArgumentParser) -> None:
    """`--strict`: refuse what loading otherwise accepts with a warning (see `load_task`)."""
    p.add_argument(
        "--strict", action="store_true",
        help="refuse PDDL that loads with a warning: a construct without its :requirements flag, sections out of order",
    )


def task_from(args: argparse.Namespace) -> Task:
    from fss_sat.domain import load_task

    task = load_task(args.domain, args.problem, strict=getattr(args, "strict", False))
    if getattr(args, "timings", False):
        sys.stderr.write(format_timings(task.timings))
    return task


def format_timings(timings) -> str:
    """`timings: read 0.001 s, parse 0.012 s, ...` and the total, one line."""
    parts = ", ".join(f"{k} {v:.3f} s" for k, v in timings.items())
    return f"timings: {parts}; total {sum(timings.values()):.3f} s\n"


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


# the rich console and progress bars live in cli/progress.py; re-exported for the commands
from fss_sat.cli.progress import console, print_table, progress_bar, progress_stages, show_progress  # noqa: E402,F401
