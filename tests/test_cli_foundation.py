"""CLI through a real subprocess: features, states and the bad-input contract."""

from __future__ import annotations

import pytest
from conftest import DATA, problem_paths, run_cli, task

from fss_sat import load_task
from fss_sat.io import read_states


def test_features_prints_canonical_order():
    r = run_cli("features", *problem_paths("blocksworld", "p03"))
    assert r.returncode == 0, r.stderr
    assert tuple(r.stdout.splitlines()) == task("blocksworld", "p03").features


def test_states_count_and_csv(tmp_path):
    r = run_cli("states", *problem_paths("tables", "p01"), "--count")
    assert r.returncode == 0 and r.stdout.strip() == "54"
    out = tmp_path / "states.csv"
    r = run_cli("states", *problem_paths("tables", "p01"), "-o", str(out))
    assert r.returncode == 0, r.stderr
    t = load_task(*problem_paths("tables", "p01"))
    M = read_states(t, out)
    assert M.shape == (54, t.n_features)
    assert len({row.tobytes() for row in M}) == 54


def test_states_cap_is_an_input_error():
    r = run_cli("states", *problem_paths("blocksworld", "p05"), "--count", "--max-states", "10")
    assert r.returncode == 2 and r.stderr.startswith("error: ") and "max_states" in r.stderr


@pytest.mark.parametrize(
    "problem,needle",
    [
        ("nope.pddl", "problem file not found"),
        ("bad_malformed.pddl", "bad_malformed.pddl:"),
        ("bad_undeclared_object.pddl", "undeclared object 'zz'"),
        ("bad_undeclared_predicate.pddl", "undeclared predicate 'floating'"),
        ("bad_type_mismatch.pddl", "type mismatch"),
        ("bad_other_domain.pddl", "problem is for domain 'gripper'"),
    ],
)
def test_bad_input_exits_2_with_one_error_line(problem, needle):
    r = run_cli("features", problem_paths("tables", "p01")[0], str(DATA / problem))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0]
    assert "Traceback" not in r.stderr


def test_usage_error_exits_2():
    r = run_cli("states")
    assert r.returncode == 2 and r.stderr.startswith("error: ")
