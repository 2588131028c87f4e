"""PDDL text to the `pddl` package's objects and a positioned parse tree, safely from any thread.

The `pddl` package's `DomainParser`/`ProblemParser` share one stateful transformer per
parser instance (it records the type hierarchy, predicates and constants while it walks),
so one instance used from two threads, or reused after a failed parse, reports
"parser is in an unexpected state" about a valid file. Here the package's grammar is built
once into one Lark LALR parser (immutable after construction, cached on disk so start-up
stays fast), every call parses its own tree, and a fresh transformer of the package turns
that tree into `Domain`/`Problem` objects. The same positioned tree gives source positions
for every error, including those the `pddl` package raises while transforming.
"""

from __future__ import annotations

import os
import sys
import threading
from dataclasses import dataclass
from pathlib import Path

from fss_sat.errors import InputError, PddlError

_LOCK = threading.Lock()
_LARK = None


def _cache_file() -> str | None:
    """A per-user cache path for the compiled grammar, or None when no cache dir is writable."""
    try:
        import lark
        import pddl

        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "fss_sat"
        base.mkdir(parents=True, exist_ok=True)
        version = f"pddl{pddl.__version__}-lark{lark.__version__}-py{sys.version_info[0]}{sys.version_info[1]}"
        return str(base / f"grammar-{version}.lark")
    except Exception:  # no home, read-only file system: build without a cache
        return None


def _parser():
    """The one Lark parser for PDDL domains and problems (built on first use, under a lock)."""
    global _LARK
    with _LOCK:
        if _LARK is None:
            from lark import Lark
            from pddl.parser import GRAMMAR_FILE, PARSERS_DIRECTORY

            options = dict(
                parser="lalr", import_paths=[PARSERS_DIRECTORY], start=["domain", "problem"], propagate_positions=True
            )
            grammar = GRAMMAR_FILE.read_text()
            cache = _cache_file()
            try:
                _LARK = Lark(grammar, cache=cache or False, **options)
            except Exception:  # a corrupt or foreign cache file: build from the grammar
                _LARK = Lark(grammar, **options)
        return _LARK


def read_text(path: str | Path, what: str) -> str:
    """The text of a PDDL file; `InputError` naming the file when it is missing or unreadable."""
    from fss_sat.shipped import is_file

    p = Path(path)
    if not is_file(p):
        raise InputError(f"{path}: {what} file not found")
    try:
        return p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read {what} file: {first_line(exc)}") from None


def first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0].strip() if text else type(exc).__name__


def parse(text: str, path: str, kind: str):
    """Return (`pddl` object, positioned Lark tree) for a `kind` in {"domain", "problem"}.

    Every failure is a one-line `PddlError` naming FILE:LINE:COL.
    """
    from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

    try:
        tree = _parser().parse(text, start=kind)
    except UnexpectedEOF:
        line, col = _end_of(text)
        raise PddlError(f"{path}:{line}:{col}: malformed {kind}: unexpected end of file (unbalanced parentheses?)") from None
    except UnexpectedToken as exc:
        tok = exc.token
        if tok.type == "$END":
            line, col = _end_of(text)
            raise PddlError(f"{path}:{line}:{col}: malformed {kind}: unexpected end of file") from None
        raise PddlError(f"{path}:{exc.line}:{exc.column}: malformed {kind}: unexpected token '{tok.value}'") from None
    except UnexpectedCharacters as exc:
        raise PddlError(f"{path}:{exc.line}:{exc.column}: malformed {kind}: unexpected character {exc.char!r}") from None
    except UnexpectedInput as exc:  # pragma: no cover - other lark input errors
        raise PddlError(f"{path}:{exc.line}:{exc.column}: malformed {kind}") from None
    except RecursionError:  # pragma: no cover - the LALR parser itself is iterative
        raise PddlError(f"{path}:1:1: {kind} is nested too deeply") from None

    if kind == "domain":
        from pddl.parser.domain import DomainTransformer as transformer_cls
    else:
        from pddl.parser.problem import ProblemTransformer as transformer_cls
    try:
        obj = transformer_cls().transform(tree)
    except VisitError as exc:
        line, col = node_position(exc.obj)
        if getattr(exc.obj, "data", None) == kind:  # raised by the `Domain`/`Problem` constructor
            line, col = _locate_named(tree, first_line(exc.orig_exc)) or (line, col)
        raise PddlError(f"{path}:{line}:{col}: invalid {kind}: {first_line(exc.orig_exc)}") from None
    except RecursionError:
        raise PddlError(f"{path}:1:1: {kind} is nested too deeply to transform") from None
    except Exception as exc:  # the `pddl` package raises plain exceptions from its constructors
        raise PddlError(f"{path}:1:1: invalid {kind}: {first_line(exc)}") from None
    return obj, tree


def _locate_named(tree, message: str) -> tuple[int, int] | None:
    """Position of the first source token equal to a name quoted in `message`, if any."""
    import re

    from lark import Token

    names = [n.lower() for n in re.findall(r"'([^'\s]+)'", message)]
    tokens = list(tree.scan_values(lambda v: isinstance(v, Token) and v.type == "NAME"))
    for name in names:
        for tok in tokens:
            if tok.value.lower() == name:
                return tok.line, tok.column
    return None


def _end_of(text: str) -> tuple[int, int]:
    lines = text.split("\n")
    return len(lines), len(lines[-1]) + 1


def node_position(node) -> tuple[int, int]:
    """(line, column) of a Lark tree or token; (1, 1) when it carries none."""
    line = getattr(node, "line", None)
    if line is None:
        meta = getattr(node, "meta", None)
        if meta is not None and not getattr(meta, "empty", True):
            return meta.line, meta.column
        return 1, 1
    return line, getattr(node, "column", 1) or 1


# ---------------------------------------------------------------- positioned names from the tree


@dataclass(frozen=True, slots=True)
class Pos:
    """A name in the source with its 1-based line and column."""

    name: str
    line: int
    column: int


def subtrees(tree, rule: str):
    """Every subtree named `rule`, top-down, in source order."""
    return [t for t in tree.iter_subtrees_topdown() if t.data == rule]


def direct_names(tree) -> list[Pos]:
    """NAME tokens that are direct children of `tree`, lower-cased, with positions."""
    from lark import Token

    return [
        Pos(c.value.lower(), c.line, c.column) for c in tree.children if isinstance(c, Token) and c.type == "NAME"
    ]


def declared_names(typed_list) -> list[Pos]:
    """The declared names of a `typed_list_name`/`typed_list_variable` (not their types)."""
    from lark import Token

    out: list[Pos] = []
    skip = False
    for c in typed_list.children:
        if isinstance(c, Token) and c.type == "TYPE_SEP":
            skip = True  # the next child is the type, not a declared name
        elif skip:
            skip = False
        elif isinstance(c, Token) and c.type == "NAME":
            out.append(Pos(c.value.lower(), c.line, c.column))
    return out


def names_under(tree, rule: str) -> list[Pos]:
    """Names declared by the typed lists under every `rule` subtree (objects, constants)."""
    return [p for sub in subtrees(tree, rule) for tl in subtrees(sub, "typed_list_name") for p in declared_names(tl)]
