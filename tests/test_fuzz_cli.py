"""Hypothesis feeds the CLI what the world feeds it, in-process: random bytes, random CSV and
JSONL rows, and random token edits of real PDDL files.

The only outcomes allowed are success (exit 0) and a `FssSatError` turned into one
`error: ...` line with exit 2; any other exception escapes `main` and fails the test. On
success, every input row gives exactly one output row.
"""

from __future__ import annotations

import csv
import io
import json
import re
from pathlib import Path

import pytest
from conftest import problem_paths, task
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fss_sat.cli import main

FUZZ = settings(max_examples=int(__import__("os").environ.get("FSS_FUZZ_EXAMPLES", "60")), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
TABLES = task("tables", "p01")


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    capsys.readouterr()
    rc = main(list(argv))
    out, err = capsys.readouterr()
    assert rc in (0, 2), (rc, err)
    if rc == 2:
        assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    return rc, out, err


def _frames_in(lines: list[str]) -> int:
    """Input rows that are frames: all of them but blank lines at the end of the file (see io.py)."""
    n = len(lines)
    while n and not lines[n - 1].strip():
        n -= 1
    return n


def _output_rows(path: Path) -> int:
    rows = list(csv.reader(io.StringIO(path.read_text())))
    return len(rows) - 1  # minus the header


# ---------------------------------------------------------------- probabilities files

cells = st.one_of(
    st.floats(min_value=0, max_value=1).map(repr),
    st.sampled_from(["", " ", "0", "1", "0.5", "nan", "inf", "-0.1", "1.5", "1e-12", "true", "x", "0,3"]),
    st.text(max_size=4),
)
columns = st.lists(
    st.one_of(st.sampled_from(TABLES.features), st.sampled_from(["frame", "on-table(spoon,wood-table)", "", "x("])),
    min_size=0,
    max_size=16,
)


@pytest.mark.slow
@FUZZ
@given(header=columns, rows=st.lists(st.lists(cells, max_size=18), max_size=6), sampler=st.sampled_from(["threshold", "greedy", "maxsat"]))
def test_random_csv(tmp_path, capsys, header, rows, sampler):
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    probs, out = tmp_path / "p.csv", tmp_path / "out.csv"
    probs.write_text(buf.getvalue())
    rc, _, _ = _run(capsys, "sample", "tables", "p01", "--probs", str(probs), "--sampler", sampler, "--missing", "prior", "-o", str(out))
    if rc == 0:
        assert _output_rows(out) == _frames_in(buf.getvalue().splitlines()[1:])


values = st.one_of(
    st.none(),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-2, max_value=2),
    st.booleans(),
    st.text(max_size=3),
    st.lists(st.floats(min_value=0, max_value=1), max_size=2),
)
objects = st.dictionaries(st.sampled_from([*TABLES.features, "frame", "nope()", "robot-gripping(wood-table)"]), values, max_size=14)
lines = st.one_of(objects.map(json.dumps), st.sampled_from(["", "{", "[]", "null", "1", '"x"', "{}", "[" * 5000 + "]" * 5000]))


@pytest.mark.slow
@FUZZ
@given(body=st.lists(lines, max_size=6), backend=st.sampled_from(["rc2", "cpsat"]))
def test_random_jsonl(tmp_path, capsys, body, backend):
    probs, out = tmp_path / "p.jsonl", tmp_path / "out.csv"
    probs.write_text("".join(f"{line}\n" for line in body))
    rc, _, _ = _run(capsys, "sample", "tables", "p01", "--probs", str(probs), "--sampler", "maxsat", "--backend", backend, "--missing", "prior", "-o", str(out))
    if rc == 0:
        assert _output_rows(out) == _frames_in(body)


@pytest.mark.slow
@FUZZ
@given(data=st.binary(max_size=300), suffix=st.sampled_from([".csv", ".jsonl"]))
def test_random_bytes(tmp_path, capsys, data, suffix):
    probs, out = tmp_path / f"p{suffix}", tmp_path / "out.csv"
    probs.write_bytes(data)
    _run(capsys, "sample", "tables", "p01", "--probs", str(probs), "-o", str(out))
    states = tmp_path / "s.csv"
    states.write_bytes(data)
    _run(capsys, "check", "tables", "p01", "--states", str(states), "--json")


# ---------------------------------------------------------------- PDDL token edits

TOKEN = re.compile(r"\(|\)|[^\s()]+")


def _tokens(path: str) -> list[str]:
    return TOKEN.findall(Path(path).read_text())


PDDL = {name: tuple(_tokens(f)) for name, f in zip(("domain", "problem"), problem_paths("blocksworld", "p03"))}
VOCAB = sorted({t for toks in PDDL.values() for t in toks} | {"-", "?", ":init", "(not", "either", "=", "?zz", "0.5"})

edits = st.lists(
    st.tuples(st.sampled_from(["delete", "insert", "replace", "swap"]), st.integers(min_value=0, max_value=10**6), st.sampled_from(VOCAB)),
    min_size=1,
    max_size=3,
)


def _edit(tokens: tuple[str, ...], ops) -> str:
    toks = list(tokens)
    for op, at, word in ops:
        i = at % max(len(toks), 1)
        if op == "delete" and toks:
            del toks[i]
        elif op == "insert":
            toks.insert(i, word)
        elif op == "replace" and toks:
            toks[i] = word
        elif op == "swap" and len(toks) > 1:
            j = (i + 1) % len(toks)
            toks[i], toks[j] = toks[j], toks[i]
    return " ".join(toks)


@FUZZ
@given(which=st.sampled_from(["domain", "problem"]), ops=edits)
def test_random_pddl_token_edits(tmp_path, capsys, which, ops):
    texts = {k: " ".join(v) for k, v in PDDL.items()}
    texts[which] = _edit(PDDL[which], ops)
    d, p = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    d.write_text(texts["domain"])
    p.write_text(texts["problem"])
    rc, out, _ = _run(capsys, "features", str(d), str(p))
    if rc == 0:
        _run(capsys, "states", str(d), str(p), "--count", "--max-states", "5000")
        _run(capsys, "compile", str(d), str(p), "--rules", "static,invariants,cycles", "-o", str(tmp_path / "x.wcnf"))


@pytest.mark.parametrize("which", ["domain", "problem"])
def test_unedited_tokens_load(tmp_path, capsys, which):
    """The fuzzer's starting point is valid: joined tokens load to the real features."""
    d, p = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    d.write_text(" ".join(PDDL["domain"]))
    p.write_text(" ".join(PDDL["problem"]))
    rc, out, _ = _run(capsys, "features", str(d), str(p))
    assert rc == 0 and out.split() == list(task("blocksworld", "p03").features)
