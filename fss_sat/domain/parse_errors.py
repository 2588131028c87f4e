"""Lark parse errors as one-line `PddlError`s naming FILE:LINE:COL and the source as written.

A parse failure inside a construct fss_sat names (`probabilistic`, `:durative-action`, an
unknown requirement flag, numeric `:init` values) is reported as that construct at its opening
parenthesis (`why_unparsed`); others as the unexpected token, character or end of file.
`error_offset` and `word_around` tell the parser whether a failure is at a name that starts
with a digit; `locate_named` places an error of the `pddl` package at the name it quotes.
"""

from __future__ import annotations

import re

from fss_sat.errors import PddlError

# list heads the grammar does not know, named when a parse fails inside them
_UNSUPPORTED_HEADS = {
    "probabilistic": "probabilistic effects (probabilistic)",
    ":durative-action": "durative actions (:durative-action)",
    ":process": "PDDL+ processes (:process)",
    ":event": "PDDL+ events (:event)",
    ":constraints": "state-trajectory constraints (:constraints)",
    "preference": "preferences (preference)",
}
_WORD = re.compile(r"[^\s();]+")


def error_offset(exc) -> int | None:
    """The character offset a Lark parse error points at (None at the end of the text)."""
    tok = getattr(exc, "token", None)
    if tok is not None:
        return None if tok.type == "$END" else tok.start_pos
    return getattr(exc, "pos_in_stream", None)


def word_around(text: str, pos: int) -> str:
    """The word (no spaces, parentheses or `;`) that holds offset `pos`, without a leading `?`."""
    start = pos
    while start > 0 and not (text[start - 1].isspace() or text[start - 1] in "();"):
        start -= 1
    m = _WORD.match(text, start)
    return m.group(0).lstrip("?") if m else ""


def parse_error(exc, text: str, original: str, path: str, kind: str) -> PddlError:
    """The one-line `PddlError` of a Lark parse error (FILE:LINE:COL, the source as written)."""
    from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedToken

    if isinstance(exc, UnexpectedEOF):
        line, col = _end_of(text)
        return PddlError(f"{path}:{line}:{col}: malformed {kind}: unexpected end of file (unbalanced parentheses?)")
    if isinstance(exc, UnexpectedToken):
        tok = exc.token
        if tok.type == "$END":
            line, col = _end_of(text)
            return PddlError(f"{path}:{line}:{col}: malformed {kind}: unexpected end of file")
        why = why_unparsed(original, tok.start_pos, kind)
        if why:
            return PddlError(f"{path}:{why[0]}:{why[1]}: {why[2]}")
        value = original[tok.start_pos:tok.end_pos] if tok.start_pos is not None and tok.end_pos is not None else tok.value
        return PddlError(f"{path}:{exc.line}:{exc.column}: malformed {kind}: unexpected token '{value}'")
    if isinstance(exc, UnexpectedCharacters):
        why = why_unparsed(original, exc.pos_in_stream, kind)
        if why:
            return PddlError(f"{path}:{why[0]}:{why[1]}: {why[2]}")
        char = original[exc.pos_in_stream]
        return PddlError(f"{path}:{exc.line}:{exc.column}: malformed {kind}: unexpected character {char!r}")
    return PddlError(f"{path}:{exc.line}:{exc.column}: malformed {kind}")  # pragma: no cover - other lark input errors


def why_unparsed(text: str, pos: int | None, kind: str) -> tuple[int, int, str] | None:
    """(line, column, message) for a parse error at offset `pos` that meets a construct fss_sat
    names, else None.

    The heads of the lists open at `pos` (comments skipped) name unsupported constructs
    (`_UNSUPPORTED_HEADS`, reported at their opening parenthesis), unknown requirement flags
    and numeric values in `:init` (which the grammar for names that start with a digit reads
    as names where a number belongs).
    """
    if pos is None:
        return None
    heads: list[list] = []  # [head word or None, offset of its "("]
    i = 0
    while i < pos:
        c = text[i]
        if c == ";":
            j = text.find("\n", i)
            i = len(text) if j < 0 else j
        elif c == "(":
            heads.append([None, i])
            i += 1
        elif c == ")":
            if heads:
                heads.pop()
            i += 1
        elif c.isspace():
            i += 1
        else:
            m = _WORD.match(text, i)
            if heads and heads[-1][0] is None:
                heads[-1][0] = m.group(0).lower()
            i = m.end()
    m = _WORD.match(text, pos)
    word = m.group(0) if m else ""
    if heads and heads[-1][0] is None:
        heads[-1][0] = word.lower()
    for head, at in reversed(heads):
        if head in _UNSUPPORTED_HEADS:
            return (*_line_col(text, at), f"{_UNSUPPORTED_HEADS[head]} are not supported")
    if heads and heads[-1][0] == ":requirements" and word.startswith(":"):
        return (*_line_col(text, pos), f"requirement '{word.lower()}' is not supported")
    if kind == "problem" and len(heads) >= 3 and heads[1][0] == ":init" and heads[2][0] == "=":
        return (*_line_col(text, heads[2][1]), "numeric initial values (= ...) are not supported")
    return None


def _line_col(text: str, offset: int) -> tuple[int, int]:
    """1-based (line, column) of a character offset."""
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def locate_named(tree, message: str) -> tuple[int, int] | None:
    """Position of the first source token equal to a name quoted in `message`, if any."""
    from fss_sat.domain.ast import Leaf

    names = [n.lower() for n in re.findall(r"'([^'\s]+)'", message)]
    tokens = list(tree.scan_values(lambda v: isinstance(v, Leaf) and v.type == "NAME"))
    for name in names:
        for tok in tokens:
            if tok.value.lower() == name:
                return tok.line, tok.column
    return None


def _end_of(text: str) -> tuple[int, int]:
    lines = text.split("\n")
    return len(lines), len(lines[-1]) + 1
