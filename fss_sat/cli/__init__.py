"""The `fss-sat` command line. Each sub-command lives in its own module with `register(sub)`.

Exit status: 0 on success, 2 on bad input or usage, with one `error: ...` line on stderr.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from collections.abc import Sequence

from fss_sat.errors import FssSatError

COMMANDS = ("domains", "features", "states", "compile", "sample", "check", "explain", "plan", "bench", "render", "demo")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, status 2, no usage dump
        sys.stderr.write(f"error: {message}\n")
        raise SystemExit(2)


def version() -> str:
    """The installed distribution's version (`importlib.metadata`), or "unknown" when fss_sat
    runs from a source tree that was never installed."""
    from importlib import metadata

    try:
        return metadata.version("fss_sat")
    except metadata.PackageNotFoundError:
        return "unknown"


class _Version(argparse.Action):
    """`--version`: prints `fss-sat <version>` and exits 0. The version is looked up only when
    asked for, so building the parser reads no package metadata."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS, **kw: object) -> None:
        super().__init__(option_strings, dest=dest, default=argparse.SUPPRESS, nargs=0,
                         help="print fss-sat's version and exit")

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        parser.exit(_print_version())


def _print_version() -> int:
    sys.stdout.write(f"fss-sat {version()}\n")
    return 0


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The `fss-sat` parser; with `command`, one of `COMMANDS`, only that sub-command is
    registered (what `main` parses a command line with: start-up imports one command module
    and builds one sub-parser, not ten)."""
    parser = _Parser(prog="fss-sat", description="Most likely valid PDDL state from per-atom probabilities.")
    parser.add_argument("--version", action=_Version)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in (command,) if command in COMMANDS else COMMANDS:
        module = importlib.import_module(f"fss_sat.cli.cmd_{name}")
        module.register(sub)
    return parser


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings from the library (e.g. a dropped negative `:init` literal) as one stderr line."""
    sys.stderr.write(f"warning: {message}\n")


def main(argv: Sequence[str] | None = None) -> int:
    if argv is None:  # the process's own command line: it may tune its allocator (never on import)
        from fss_sat.cli.allocator import keep_freed_memory

        keep_freed_memory()
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--version"]:  # before any command module is imported
        return _print_version()
    parser = build_parser(argv[0] if argv else None)  # usage, --help and unknown commands: all of them
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _warning_line
            return int(args.func(args) or 0)
    except FssSatError as exc:
        sys.stderr.write(f"error: {exc}\n")
        return 2
    except KeyboardInterrupt:  # pragma: no cover
        sys.stderr.write("error: interrupted\n")
        return 130
    except BrokenPipeError:  # pragma: no cover - e.g. `| head`
        return 0
