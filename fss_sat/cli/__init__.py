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

COMMANDS = ("domains", "features", "states", "compile", "sample", "check", "explain", "bench", "render", "demo")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, status 2, no usage dump
        sys.stderr.write(f"error: {message}\n")
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="fss-sat", description="Most likely valid PDDL state from per-atom probabilities.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        module = importlib.import_module(f"fss_sat.cli.cmd_{name}")
        module.register(sub)
    return parser


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings from the library (e.g. a dropped negative `:init` literal) as one stderr line."""
    sys.stderr.write(f"warning: {message}\n")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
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
