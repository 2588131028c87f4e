"""PDDL text to the `pddl` package's objects and a positioned parse tree, safely from any thread.

The `pddl` package's `DomainParser`/`ProblemParser` share one stateful transformer per
parser instance (it records the type hierarchy, predicates and constants while it walks),
so one instance used from two threads, or reused after a failed parse, reports
"parser is in an unexpected state" about a valid file. Here the package's grammar is built
once into one Lark LALR parser (immutable after construction, cached on disk so start-up
stays fast), every call parses its own tree, and a fresh transformer of the package turns
that tree into `Domain`/`Problem` objects. The same positioned tree gives source positions
for every error, including those the `pddl` package raises while transforming.

Leniency, each with one `PddlWarning` line naming FILE:LINE:COL, and an error under
`strict=True`:

- sections in any order: the grammar is edited (`_GRAMMAR_EDITS`) so a domain's
  `:requirements`/`:types`/`:constants`/`:predicates`/`:functions` (as Fast Downward
  allows) and a problem's sections after `(problem NAME)` may come in any order; each at
  most once, and the tree is put back in the PDDL order before it is transformed
  (`lenient.in_pddl_order`), so the result is the one of the file in order;
- a construct used without its `:requirements` flag (`requirements.missing_requirements`):
  the flag is added to what the transformer sees. A problem sees its domain's flags too;
- names that start with a digit (`1st`, `10a`; the PDDL BNF and the `pddl` package want a
  letter, Fast Downward reads any word): a file the package's grammar refuses is parsed again
  with `NAME` widened (`_DIGIT_NAMES`), and the transformer gets a copy of the tree with those
  names spelled `PREFIX1st` (`lenient.NameMap`: a prefix that occurs nowhere in the texts, so the
  mapping is reversible and collision-free); `NameMap.original` and `NameMap.restore` map the
  package's names and messages back;
- a type declared more than once in `:types` (`lenient.one_parent_per_type`): Fast Downward gives it
  every declared parent; when those parents lie on one chain of the hierarchy that is the
  most specific one, which the package sees as the only declaration (parents on two branches
  are refused: fss_sat's types have one parent each).

PDDL is case-insensitive: the text is lower-cased (ASCII, so every offset stays put) before
it is parsed, so keywords such as `(AND ...)` and all names are read in lower case; messages
quote the source as written.

Action costs (`total-cost`, static cost functions, `increase`, the metric) are read and taken
out of the tree by `costs.take_costs`, so nothing after parsing sees numeric nodes. Refused with
the construct's name: numeric PDDL beyond action costs (`costs`), probabilistic,
non-deterministic and temporal PDDL (`requirements.refuse_unsupported`, and `parse_errors` for
what the grammar does not know).
The package's transformers, subclassed to see the detected flags, are in `transformers`.
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
import threading
import warnings
from pathlib import Path

from fss_sat.domain.ast import Leaf, Node
from fss_sat.domain.costs import take_costs
from fss_sat.domain.lenient import LOWER, NameMap, in_pddl_order, one_parent_per_type
from fss_sat.domain.parse_errors import error_offset, locate_named, parse_error, word_around
from fss_sat.domain.requirements import declared_requirements, implied, missing_requirements, refuse_unsupported
from fss_sat.domain.transformers import transformer
from fss_sat.domain.tree import node_position
from fss_sat.errors import InputError, PddlError, PddlWarning

_LOCK = threading.Lock()
_LARK: dict[bool, object] = {}  # digit names allowed -> the Lark parser

# (the package's rule, its replacement): sections in any order, each checked and put back in
# order by `lenient.in_pddl_order`. Inlined `_..._section` rules keep every section a direct child.
_GRAMMAR_EDITS = (
    (
        "domain: LPAR DEFINE domain_def [requirements] [types] [constants] [predicates] [functions] structure_def* RPAR",
        "domain: LPAR DEFINE domain_def _domain_section* structure_def* RPAR\n"
        "_domain_section: requirements | types | constants | predicates | functions",
    ),
    (
        "problem: LPAR DEFINE problem_def problem_domain [requirements] [objects] init goal [metric_spec] RPAR",
        "problem: LPAR DEFINE problem_def _problem_section* RPAR\n"
        "_problem_section: problem_domain | requirements | objects | init | goal | metric_spec",
    ),
)
_DIGIT_NAME = re.compile(r"[0-9][A-Za-z0-9_-]*")
# the package's NAME, and the one that also reads names starting with a digit as Fast Downward
# does. Lark tries NAME before NUMBER (the longer pattern), so the digit branch must not end
# inside a number: "10.5" stays a NUMBER.
_NAME_RULE = "NAME: /[a-zA-Z][a-zA-Z0-9-_]*/"
_DIGIT_NAMES = "NAME: /[a-zA-Z][a-zA-Z0-9\\-_]*|[0-9][a-zA-Z0-9\\-_]*(?![.a-zA-Z0-9\\-_])/"


def _grammar(digits: bool = False) -> str:
    """The package's grammar with `_GRAMMAR_EDITS` applied (each must match exactly once);
    with `digits`, `NAME` also reads words that start with a digit (`_DIGIT_NAMES`)."""
    from pddl.parser import GRAMMAR_FILE

    text = GRAMMAR_FILE.read_text()
    edits = _GRAMMAR_EDITS + (((_NAME_RULE, _DIGIT_NAMES),) if digits else ())
    for old, new in edits:
        pattern = r"^" + r"\s+".join(map(re.escape, old.split())) + r"[ \t]*$"
        text, n = re.subn(pattern, lambda _m, new=new: new, text, flags=re.M)
        if n != 1:  # pragma: no cover - a `pddl` release with another grammar
            raise RuntimeError(f"the pddl package's grammar has no rule '{old.split(':')[0]}' of the expected form")
    return text


def _cache_file(grammar: str) -> str | None:
    """A per-user cache path for the compiled grammar, or None when no cache dir is writable.

    The name carries a hash of the (edited) grammar text, so an edit never reuses a stale cache.
    """
    try:
        import lark
        import pddl

        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "fss_sat"
        base.mkdir(parents=True, exist_ok=True)
        digest = hashlib.sha256(grammar.encode()).hexdigest()[:16]
        version = f"pddl{pddl.__version__}-lark{lark.__version__}-py{sys.version_info[0]}{sys.version_info[1]}-{digest}"
        return str(base / f"grammar-{version}.lark")
    except Exception:  # no home, read-only file system: build without a cache
        return None


def _parser(digits: bool = False):
    """The Lark parser for PDDL domains and problems (built on first use, under a lock); with
    `digits`, the one whose names may start with a digit."""
    with _LOCK:
        if digits not in _LARK:
            from lark import Lark
            from pddl.parser import PARSERS_DIRECTORY

            options = dict(
                parser="lalr", import_paths=[PARSERS_DIRECTORY], start=["domain", "problem"], propagate_positions=True
            )
            grammar = _grammar(digits)
            cache = _cache_file(grammar)
            try:
                _LARK[digits] = Lark(grammar, cache=cache or False, **options)
            except Exception:  # a corrupt or foreign cache file: build from the grammar
                _LARK[digits] = Lark(grammar, **options)
        return _LARK[digits]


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


def parse(text: str, path: str, kind: str, *, strict: bool = False, domain=None, names: NameMap | None = None):
    """Return (`pddl` object, positioned tree, action costs) for a `kind` in {"domain", "problem"}.

    The tree (`fss_sat.domain.ast`: immutable nodes with positions) is of the lower-cased text (same offsets) and holds every name as written (lower
    case); the `pddl` object holds names that start with a digit as `names` spells them
    (`NameMap.original` reads them back; by default a `NameMap` of `text` alone: pass one of
    both files to read a domain and its problem). `domain` (the parsed `pddl` domain, for a
    problem) lends the problem its requirements. Leniencies (sections out of order, constructs
    whose `:requirements` flag is missing, names that start with a digit, a type declared
    twice) warn once per file and kind with `PddlWarning`; `strict=True` makes each of them an
    error (the `pddl` package's own message where it has one). Every failure is a one-line
    `PddlError` naming FILE:LINE:COL.
    """
    from lark.exceptions import VisitError

    names = names if names is not None else NameMap.of(text)
    tree, digit = _lark_parse(text.translate(LOWER), text, path, kind)
    if digit is not None:
        word = text[digit.start_pos:digit.end_pos]
        where = f"{path}:{digit.line}:{digit.column}"
        if strict:
            raise PddlError(f"{where}: malformed {kind}: name '{word}' starts with a digit (PDDL names start with a letter)")
        warnings.warn(PddlWarning(f"{where}: name '{word}' starts with a digit, outside the PDDL BNF; read as a name "
                                  "(Fast Downward reads it too, unified-planning refuses it)"), stacklevel=4)
    origin: dict[int, tuple] = {}
    tree = from_lark(tree, origin)  # nothing after this line sees Lark's trees (but the transformer)
    tree = in_pddl_order(tree, path, kind, strict)
    if kind == "domain":
        tree = one_parent_per_type(tree, path, strict)
    tree, numeric = take_costs(tree, path, kind, text)
    refuse_unsupported(tree, path)
    declared = declared_requirements(tree)
    if domain is not None:
        declared = implied(declared | {f":{r.value}" for r in domain.requirements})
    missing = missing_requirements(tree, declared)
    if not strict:
        for use in missing:
            warnings.warn(PddlWarning(f"{path}:{use.line}:{use.column}: uses {use.name} without declaring it in :requirements"), stacklevel=4)
    seen = declared if strict else declared | {use.name for use in missing}
    try:
        obj = transformer(kind, seen).transform(to_lark(names.mangle(tree) if digit is not None else tree, origin))
    except VisitError as exc:
        line, col = node_position(exc.obj)
        why = names.restore(first_line(exc.orig_exc))
        if getattr(exc.obj, "data", None) == kind:  # raised by the `Domain`/`Problem` constructor
            line, col = locate_named(tree, why) or (line, col)
        raise PddlError(f"{path}:{line}:{col}: invalid {kind}: {why}") from None
    except RecursionError:
        raise PddlError(f"{path}:1:1: {kind} is nested too deeply to transform") from None
    except Exception as exc:  # the `pddl` package raises plain exceptions from its constructors
        raise PddlError(f"{path}:1:1: invalid {kind}: {names.restore(first_line(exc))}") from None
    if strict and missing:  # a flag the package itself does not check
        use = missing[0]
        raise PddlError(f"{path}:{use.line}:{use.column}: invalid {kind}: uses {use.name} without declaring it in :requirements")
    return obj, tree, numeric


def from_lark(tree, origin: dict[int, tuple] | None = None) -> Node:
    """The Lark parse as immutable `Node`s and `Leaf`s, positions kept (iterative: any depth).
    `origin` collects `id(node) -> (node, Lark tree)`, so `to_lark` can reuse what no edit changed
    (the node is held too, so its id is never reused)."""
    from lark import Token, Tree

    def leaf(t: Token) -> Leaf:
        return Leaf(t.type, str(t), t.line or 1, t.column or 1, t.start_pos or 0, t.end_pos or 0)

    done: dict[int, Node] = {}
    stack = [(tree, False)]
    while stack:
        node, expanded = stack.pop()
        if not expanded:
            stack.append((node, True))
            stack.extend((c, False) for c in node.children if isinstance(c, Tree))
            continue
        kids = tuple(done.pop(id(c)) if isinstance(c, Tree) else leaf(c) if isinstance(c, Token) else c
                     for c in node.children)
        m = node.meta
        if getattr(m, "empty", True):
            new = Node(str(node.data), kids)
        else:
            new = Node(str(node.data), kids, m.line, m.column, m.start_pos, m.end_pos, False)
        done[id(node)] = new
        if origin is not None:
            origin[id(new)] = (new, node)
    return done[id(tree)]


def to_lark(node: Node, origin: dict[int, tuple] | None = None):
    """A `Node` tree as Lark's, for the `pddl` package's transformer (iterative: any depth);
    a node that `from_lark` made (`origin`) and no edit replaced is its Lark tree again."""
    origin = origin or {}
    from lark import Token, Tree
    from lark.tree import Meta

    def token(c: Leaf) -> Token:
        return Token(c.type, c.value, c.start_pos, c.line, c.column, end_pos=c.end_pos)

    done: dict[int, object] = {}
    stack = [(node, False)]
    while stack:
        n, expanded = stack.pop()
        known = origin.get(id(n))
        if known is not None and known[0] is n:
            done[id(n)] = known[1]
            continue
        if not expanded:
            stack.append((n, True))
            stack.extend((c, False) for c in n.children if isinstance(c, Node))
            continue
        meta = Meta()
        if not n.empty:
            meta.line, meta.column, meta.start_pos, meta.end_pos = n.line, n.column, n.start_pos, n.end_pos
            meta.empty = False
        kids = [done.pop(id(c)) if isinstance(c, Node) else token(c) if isinstance(c, Leaf) else c for c in n.children]
        done[id(n)] = Tree(n.data, kids, meta)
    return done[id(node)]


def _lark_parse(text: str, original: str, path: str, kind: str):
    """(positioned Lark tree of the lower-cased `text`, the first NAME token that starts with a
    digit or None); a `PddlError` naming FILE:LINE:COL when it does not parse.

    The package's grammar first; when it fails at a word that starts with a digit, the grammar
    that reads such names (a superset, so a tree it gives is one the other refused only for
    those names). Messages quote `original`, the text as written.
    """
    from lark.exceptions import UnexpectedInput

    try:
        return _parser().parse(text, start=kind), None
    except UnexpectedInput as exc:
        first = exc
    except RecursionError:  # pragma: no cover - the LALR parser itself is iterative
        raise PddlError(f"{path}:1:1: {kind} is nested too deeply") from None
    at = error_offset(first)
    if at is not None and _DIGIT_NAME.fullmatch(word_around(text, at)):
        try:
            tree = _parser(True).parse(text, start=kind)
        except UnexpectedInput as exc:  # another error further on: report that one
            first = exc
        except RecursionError:  # pragma: no cover
            raise PddlError(f"{path}:1:1: {kind} is nested too deeply") from None
        else:
            from lark import Token

            digit = next((t for t in tree.scan_values(lambda v: isinstance(v, Token) and v.type == "NAME")
                          if t.value[:1].isdigit()), None)
            return tree, digit
    raise parse_error(first, text, original, path, kind) from None
