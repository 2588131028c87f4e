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


def add_state_args(p: argparse.ArgumentParser, default: str = "") -> None:
    """`--state "ATOM ..."` or `--state-file S.csv [--row N]` (`state_from` reads them)."""
    p.add_argument("--state", metavar='"ATOM ATOM ..."',
                   help=f"the true atoms, separated by spaces (no spaces inside an atom){default}")
    p.add_argument("--state-file", metavar="STATES.csv", help="read the state from a States CSV")
    p.add_argument("--row", type=int, metavar="N", help="0-based data row of --state-file (default: its only row)")


def state_from(args: argparse.Namespace, task: Task):
    """The state that `add_state_args` options name: a list of true atoms or a bool row."""
    from fss_sat.errors import InputError

    if args.row is not None and not args.state_file:
        raise InputError("--row needs --state-file")
    if args.state is not None and args.state_file is not None:
        raise InputError("give at most one of --state or --state-file")
    if args.state is not None:
        state = args.state.split()
        broken = [a for a in state if a.count("(") != a.count(")")]
        if broken:
            raise InputError(
                f"--state: '{broken[0]}' is not a whole atom; atoms are separated by spaces, "
                "so write them without inner spaces, e.g. on(a,b)"
            )
        return state
    from fss_sat.io import read_states

    rows = read_states(task, args.state_file)
    if args.row is None:
        if rows.shape[0] != 1:
            raise InputError(f"{args.state_file}: {rows.shape[0]} rows; choose one with --row N")
        return rows[0]
    if not 0 <= args.row < rows.shape[0]:
        raise InputError(f"{args.state_file}: --row {args.row} is out of range [0, {rows.shape[0]})")
    return rows[args.row]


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
    """Before any work: an output folder is a writable folder, made here if it is missing (so a
    folder that cannot be made, e.g. under /proc, fails now, not after the work). Raises
    `InputError` naming the path."""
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
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{path}: cannot write {what}: {exc.strerror or exc}") from None


# the rich console and progress bars live in cli/progress.py; re-exported for the commands
from fss_sat.cli.progress import console, print_table, progress_bar, progress_stages, show_progress  # noqa: E402,F401
