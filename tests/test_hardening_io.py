"""Issue 12, files and CLI output: one-line errors (exit 2, no traceback), output paths checked
before any work, every input row gives an output row, frame labels kept, RC2 on zero weights."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest
from conftest import problem_paths, run_cli, task

from fss_sat.cli import main
from fss_sat.errors import InputError
from fss_sat.io import read_frames, read_probabilities, read_states, write_probabilities, write_states

DP = problem_paths("tables", "p01")


def cli(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code: int, err: str, needle: str) -> None:
    assert code == 2, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), lines
    assert needle in lines[0], lines[0]


def _t():
    return task("tables", "p01")


def _csv_text(rows: list[list[str]]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()


def _probs_csv(tmp_path: Path, P: np.ndarray, name: str = "p.csv") -> Path:
    path = tmp_path / name
    write_probabilities(_t(), P, path)
    return path


# ------------------------------------------------------------------ (a) output paths, before any work


@pytest.mark.parametrize("command", ["sample", "states", "compile"])
@pytest.mark.parametrize("where,needle", [("missing/out.csv", "does not exist"), (".", "is a directory")])
def test_output_into_missing_dir_or_onto_dir_fails_first(capsys, tmp_path, command, where, needle):
    extra = ["--probs", str(tmp_path / "no-such-probs.csv")] if command == "sample" else []
    # the probabilities file does not exist either: the output is checked before anything is read
    code, _, err = cli(capsys, command, *DP, *extra, "-o", str(tmp_path / where))
    assert_one_line_error(code, err, needle)


def test_output_under_a_file_fails(capsys, tmp_path):
    (tmp_path / "f").write_text("x")
    code, _, err = cli(capsys, "states", *DP, "-o", str(tmp_path / "f" / "s.csv"))
    assert_one_line_error(code, err, "is not a directory")


def test_compile_all_out_dir_under_a_file_fails_first(capsys, tmp_path, monkeypatch):
    import fss_sat.cli.cmd_compile as cc

    monkeypatch.setattr(cc, "_compile_all", lambda *a: pytest.fail("compiled before checking --out-dir"))
    (tmp_path / "f").write_text("x")
    code, _, err = cli(capsys, "compile", "--all", "--out-dir", str(tmp_path / "f" / "enc"))
    assert_one_line_error(code, err, "is not a directory")


@pytest.mark.parametrize("flag,where", [("--json", "missing/b.json"), ("--json", "."), ("--plots", "f/plots")])
def test_bench_outputs_checked_before_the_run(capsys, tmp_path, monkeypatch, flag, where):
    import fss_sat.evaluation.bench as eb  # `fss-sat bench` imports the runner when it runs

    monkeypatch.setattr(eb, "run_bench", lambda *a, **k: pytest.fail("benchmark ran before checking outputs"))
    (tmp_path / "f").write_text("x")
    code, _, err = cli(capsys, "bench", "--quick", flag, str(tmp_path / where))
    assert_one_line_error(code, err, str(tmp_path / where))


class _Row:
    def to_dict(self) -> dict:
        return {"sampler": "threshold"}


class _Report:
    rows = [_Row()]


@pytest.mark.parametrize("target", ["-", "b.json"])
def test_bench_json_dash_is_stdout(capsys, tmp_path, monkeypatch, target):
    import fss_sat.evaluation.bench as eb  # `fss-sat bench` imports the runner and report when it runs
    import fss_sat.evaluation.report as er

    monkeypatch.setattr(eb, "run_bench", lambda *a, **k: _Report())
    monkeypatch.setattr(er, "markdown_table", lambda r: "| table |\n")
    path = target if target == "-" else str(tmp_path / target)
    code, out, err = cli(capsys, "bench", "--quick", "--json", path)
    assert code == 0, err
    text = out if target == "-" else Path(path).read_text()
    assert json.loads(text) == [{"sampler": "threshold"}]


def test_sample_output_dash_is_stdout(capsys, tmp_path):
    pcsv = _probs_csv(tmp_path, np.full((2, _t().n_features), 0.3))
    code, out, err = cli(capsys, "sample", *DP, "--probs", str(pcsv), "--sampler", "threshold", "-o", "-")
    assert code == 0, err
    assert len(out.splitlines()) == 3 and not (Path("-")).exists()


def test_output_errors_end_to_end(tmp_path):
    r = run_cli("states", "tables", "p01", "-o", str(tmp_path / "nope" / "s.csv"))
    assert_one_line_error(r.returncode, r.stderr, "does not exist")


# ------------------------------------------------------------------ (b, c) CSV rows and line numbers


def test_csv_with_no_non_empty_cell(capsys, tmp_path):
    path = tmp_path / "p.csv"
    path.write_text(",,,\n , ,\n")
    code, _, err = cli(capsys, "sample", *DP, "--probs", str(path))
    assert_one_line_error(code, err, "p.csv: probabilities file has no header")


def _with_rows(tmp_path: Path, rows: list[list[str] | str]) -> Path:
    """A probabilities CSV of the tables task: header, then rows (lists of cells or raw lines)."""
    t = _t()
    text = _csv_text([["frame", *t.features]])
    for r in rows:
        text += r if isinstance(r, str) else _csv_text([r])
    path = tmp_path / "p.csv"
    path.write_text(text)
    return path


def test_all_empty_row_is_a_no_evidence_frame(tmp_path):
    t = _t()
    full = ["0", *["0.2"] * t.n_features]
    path = _with_rows(tmp_path, [full, [""] * (t.n_features + 1), ["2", *["0.8"] * t.n_features]])
    P = read_probabilities(t, path)
    assert P.shape == (3, t.n_features)
    assert np.all(P[1] == 0.5) and np.all(P[0] == 0.2) and np.all(P[2] == 0.8)


def test_empty_cell_is_no_evidence(tmp_path):
    t = _t()
    row = ["0", *["0.2"] * t.n_features]
    row[3] = ""
    P = read_probabilities(t, _with_rows(tmp_path, [row]))
    assert P[0, 2] == 0.5 and P[0, 0] == 0.2


def test_blank_lines_in_the_middle_are_frames_trailing_ones_ignored(tmp_path):
    t = _t()
    row = ["x", *["0.2"] * t.n_features]
    path = _with_rows(tmp_path, [row, "\n", "   \n", row, "\n", "\n"])
    frames = read_frames(t, path)
    assert frames.P.shape == (4, t.n_features)
    assert np.all(frames.P[1:3] == 0.5) and frames.labels == ("x", "", "", "x")


def test_a_quoted_empty_cell_is_a_one_cell_row_not_a_blank_line(tmp_path):
    t = _t()
    row = ["0", *["0.2"] * t.n_features]
    with pytest.raises(InputError, match=rf"p.csv:3: row 1 has 1 cells, header has {t.n_features + 1}"):
        read_probabilities(t, _with_rows(tmp_path, [row, '""\n', row]))


def test_error_after_an_empty_row_names_the_real_line(capsys, tmp_path):
    t = _t()
    good = ["0", *["0.2"] * t.n_features]
    bad = ["3", *["0.2"] * t.n_features]
    bad[2] = "high"
    # line 2 good, 3 all empty, 4 blank, 5-6 one record with a quoted two-line frame label, 7 bad
    path = _with_rows(tmp_path, [good, [""] * (t.n_features + 1), "\n", ['two\nlines', *["0.1"] * t.n_features], bad])
    code, _, err = cli(capsys, "sample", *DP, "--probs", str(path))
    assert_one_line_error(code, err, "p.csv:7: row 4, column 'on-table(milk-carton,white-table)': value 'high' is not a number")


def test_every_input_row_gives_an_output_row_with_its_frame_label(capsys, tmp_path):
    t = _t()
    rows = [["f10", *["0.9"] * t.n_features], [""] * (t.n_features + 1), ["f,12", *["0.1"] * t.n_features]]
    out = tmp_path / "out.csv"
    code, _, err = cli(capsys, "sample", *DP, "--probs", str(_with_rows(tmp_path, rows)), "--sampler", "threshold", "-o", str(out))
    assert code == 0, err
    got = list(csv.reader(io.StringIO(out.read_text())))
    assert got[0] == ["frame", *t.features, "timed_out", "gap_bound"]
    assert [r[0] for r in got[1:]] == ["f10", "", "f,12"]
    assert [r[-2:] for r in got[1:]] == [["0", ""]] * 3  # threshold claims no optimum: no gap bound
    assert read_states(t, out).tolist() == [[True] * t.n_features, [True] * t.n_features, [False] * t.n_features]


def test_states_csv_blank_row_is_an_error_naming_its_line(tmp_path):
    t = _t()
    text = write_states(t, np.zeros((2, t.n_features), dtype=bool))
    lines = text.splitlines(keepends=True)
    path = tmp_path / "s.csv"
    path.write_text(lines[0] + lines[1] + "\n" + lines[2])
    with pytest.raises(InputError, match=r"s.csv:3: row 1, column 'on-table\(milk-carton,wood-table\)': empty cell"):
        read_states(t, path)


# ------------------------------------------------------------------ (d, e) JSONL


def _jsonl(tmp_path: Path, lines: list[str]) -> Path:
    path = tmp_path / "p.jsonl"
    path.write_text("\n".join(lines) + "\n")
    return path


def _obj(value: str = "0.3", atom: str = "robot-gripper-empty()") -> str:
    t = _t()
    return "{" + ", ".join(f'"{f}": {value if f == atom else "0.3"}' for f in t.features) + "}"


@pytest.mark.parametrize(
    "line,needle",
    [
        ("[" * 100_000 + "]" * 100_000, "p.jsonl:2: invalid JSON: nested too deeply"),
        ('{"robot-gripper-empty()": ' + "1" * 5000 + "}", "p.jsonl:2: invalid JSON: Exceeds the limit (4300 digits)"),
        ("[0.1, 0.2]", "p.jsonl:2: row 1: expected a JSON object"),
        ("0.5", "p.jsonl:2: row 1: expected a JSON object"),
        ("{oops", "p.jsonl:2:2: invalid JSON"),
        (_obj('"0.5"'), "p.jsonl:2: row 1: atom 'robot-gripper-empty()': value '0.5' is not a number"),
        (_obj("true"), "p.jsonl:2: row 1: atom 'robot-gripper-empty()': value True is a boolean"),
        (_obj("[0.5]"), "p.jsonl:2: row 1: atom 'robot-gripper-empty()': value [0.5] is not a number"),
        (_obj("NaN"), "p.jsonl:2: row 1: atom 'robot-gripper-empty()': value is NaN"),
        (_obj("Infinity"), "p.jsonl:2: row 1: atom 'robot-gripper-empty()': probability inf is outside [0, 1]"),
        (_obj("1.5"), "p.jsonl:2: row 1: atom 'robot-gripper-empty()': probability 1.5 is outside [0, 1]"),
        (_obj("-0.1"), "p.jsonl:2: row 1: atom 'robot-gripper-empty()': probability -0.1 is outside [0, 1]"),
        (_obj("1" * 400), "p.jsonl:2: row 1: atom 'robot-gripper-empty()': probability 111"),
        ('{"on-table(spoon,wood-table)": 0.5}', "p.jsonl:2: row 1: unknown atom 'on-table(spoon,wood-table)'"),
    ],
)
def test_bad_jsonl_line_exits_2_naming_file_line_and_atom(capsys, tmp_path, line, needle):
    code, _, err = cli(capsys, "sample", *DP, "--probs", str(_jsonl(tmp_path, [_obj(), line])))
    assert_one_line_error(code, err, needle)


def test_jsonl_partial_line_hint_names_the_cli_flag(capsys, tmp_path):
    code, _, err = cli(capsys, "sample", *DP, "--probs", str(_jsonl(tmp_path, ['{"robot-gripper-empty()": 0.5}'])))
    assert_one_line_error(code, err, "p.jsonl:1: row 0: input dict: missing feature on-table(milk-carton,wood-table)")
    assert "and 9 more (use --missing prior" in err


def test_jsonl_rows_in_order_blank_middle_line_is_a_frame_no_frame_column(capsys, tmp_path):
    t = _t()
    rng = np.random.default_rng(3)
    P = rng.random((3, t.n_features))
    lines = [json.dumps({"frame": i, **dict(zip(t.features, row.tolist()))}) for i, row in enumerate(P)]
    path = _jsonl(tmp_path, [lines[0], "", lines[1], lines[2], "", ""])
    code, out, err = cli(capsys, "sample", *DP, "--probs", str(path), "--sampler", "threshold")
    assert code == 0, err
    header, *rows = list(csv.reader(io.StringIO(out)))
    assert header == [*t.features, "timed_out", "gap_bound"]
    expect = np.vstack([P[0], np.full(t.n_features, 0.5), P[1], P[2]]) >= 0.5
    assert np.array_equal(np.array([r[:-2] for r in rows]) == "1", expect)


# ------------------------------------------------------------------ (f) states -o


def test_states_output_streams_in_chunks(capsys, tmp_path, monkeypatch):
    from conftest import space

    import fss_sat.cli.cmd_states as cs

    monkeypatch.setattr(cs, "CHUNK", 7)  # 54 states: several chunks and a ragged last one
    out = tmp_path / "s.csv"
    code, _, err = cli(capsys, "states", *DP, "-o", str(out))
    assert code == 0, err
    assert np.array_equal(read_states(_t(), out), space("tables", "p01").bit_matrix())


def test_states_out_of_memory_is_one_line(capsys, tmp_path, monkeypatch):
    import fss_sat.statespace as ss

    def boom(words, n):
        raise MemoryError

    monkeypatch.setattr(ss, "unpack_rows", boom)
    code, _, err = cli(capsys, "states", *DP, "-o", str(tmp_path / "s.csv"))
    assert_one_line_error(code, err, "out of memory for the reachable states; lower --max-states or use --count")


# ------------------------------------------------------------------ (g) RC2 with zero weights


def _maxsat(backend: str):
    from fss_sat.samplers import MaxSatSampler

    return MaxSatSampler(_t(), backend=backend, portfolio=False).fit()  # the solver itself, not the circuit tier


def test_rc2_all_zero_weights_matches_cpsat_and_is_valid():
    t = _t()
    P = np.full((2, t.n_features), 0.5)
    rc2, cp = _maxsat("rc2"), _maxsat("cpsat")
    a, b = rc2.predict(P), cp.predict(P)
    assert np.array_equal(a, b)
    assert all(rc2.satisfies(x) and cp.satisfies(x) for x in (*a, *b))


def test_rc2_all_null_jsonl_line_end_to_end(tmp_path):
    t = _t()
    nulls = json.dumps({f: None for f in t.features})
    path = _jsonl(tmp_path, [nulls, nulls])
    r = run_cli("sample", "tables", "p01", "--probs", str(path), "--backend", "rc2")
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stdout.splitlines()) == 3


def test_rc2_never_gets_a_zero_weight_soft_clause(monkeypatch):
    import pysat.examples.rc2 as rc2mod
    from conftest import space

    from fss_sat.samplers import ExactSampler, log_likelihood

    seen: list[list[int]] = []

    real = rc2mod.RC2.__init__

    def spy(self, formula, *a, **k):
        seen.append(list(formula.wght))
        real(self, formula, *a, **k)

    monkeypatch.setattr(rc2mod.RC2, "__init__", spy)
    t = _t()
    rng = np.random.default_rng(0)
    P = rng.random((6, t.n_features))
    P[:, ::2] = 0.5  # half the weights round to 0
    s = _maxsat("rc2")
    s.fast_path = False
    X = s.predict(P)
    assert seen and all(w > 0 for ws in seen for w in ws)
    ex = ExactSampler(t).fit(space=space("tables", "p01"))
    assert np.allclose(log_likelihood(P, X), log_likelihood(P, ex.predict(P)), atol=1e-6 * t.n_features)
