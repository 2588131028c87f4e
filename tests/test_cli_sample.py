"""`fss-sat sample` end to end, and its bad-input contract."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import problem_paths, run_cli, space, task

from fss_sat.io import read_states, write_probabilities
from fss_sat.samplers import ExactSampler


def _probs(n=8, seed=0):
    t = task("tables", "p01")
    rng = np.random.default_rng(seed)
    return t, rng.random((n, t.n_features))


@pytest.mark.parametrize("sampler", ["threshold", "greedy", "maxsat", "exact"])
def test_sample_writes_states_csv(tmp_path, sampler):
    t, P = _probs()
    pcsv = tmp_path / "p.csv"
    write_probabilities(t, P, pcsv)
    out = tmp_path / "out.csv"
    r = run_cli("sample", *problem_paths("tables", "p01"), "--probs", str(pcsv), "--sampler", sampler, "-o", str(out))
    assert r.returncode == 0, r.stderr
    X = read_states(t, out)
    assert X.shape == P.shape
    if sampler in ("maxsat", "exact"):
        assert np.array_equal(X, ExactSampler(t).fit(space=space("tables", "p01")).predict(P))
    if sampler == "threshold":
        assert np.array_equal(X, P >= 0.5)


def test_sample_reads_jsonl_with_rc2(tmp_path):
    t, P = _probs(4, seed=1)
    path = tmp_path / "p.jsonl"
    path.write_text("".join(json.dumps(dict(zip(t.features, row.tolist()))) + "\n" for row in P))
    r = run_cli("sample", *problem_paths("tables", "p01"), "--probs", str(path), "--backend", "rc2")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 5 and lines[0].startswith('"on-table(milk-carton,wood-table)"')


def _bad_csv(tmp_path, mutate):
    t, P = _probs(3)
    text = write_probabilities(t, P)
    path = tmp_path / "bad.csv"
    path.write_text(mutate(text, t))
    return path


def _replace_cell(text, row, col, value):
    import csv
    import io

    rows = list(csv.reader(io.StringIO(text)))
    rows[row][col] = value
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()


@pytest.mark.parametrize(
    "mutate,needle",
    [
        (lambda s, t: _replace_cell(s, 2, 3, "1.7"), r"bad.csv:3: row 1, column 'on-table(milk-carton,black-table)': probability 1.7 is outside [0, 1]"),
        (lambda s, t: _replace_cell(s, 1, 2, "nan"), "row 0, column 'on-table(milk-carton,white-table)': value is NaN"),
        (lambda s, t: _replace_cell(s, 3, 1, "high"), "row 2, column 'on-table(milk-carton,wood-table)': value 'high' is not a number"),
        (lambda s, t: _replace_cell(s, 0, 1, "on-table(spoon,wood-table)"), "column 2 'on-table(spoon,wood-table)' is not a feature"),
        (lambda s, t: "\n".join(",".join(r.split(",")[:-1]) for r in s.splitlines()) + "\n", "missing feature column robot-gripper-empty()"),
        (lambda s, t: "", "probabilities file is empty"),
    ],
)
def test_bad_probability_files_exit_2(tmp_path, mutate, needle):
    path = _bad_csv(tmp_path, mutate)
    r = run_cli("sample", *problem_paths("tables", "p01"), "--probs", str(path))
    assert r.returncode == 2, r.stdout
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], lines
    assert "Traceback" not in r.stderr


def test_missing_prior_fills_half(tmp_path):
    t, P = _probs(2)
    text = write_probabilities(t, P)
    path = tmp_path / "m.csv"
    # drop the last column (robot-gripper-empty())
    import csv
    import io

    rows = [r[:-1] for r in csv.reader(io.StringIO(text))]
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    path.write_text(buf.getvalue())
    r = run_cli("sample", *problem_paths("tables", "p01"), "--probs", str(path), "--missing", "prior", "--sampler", "exact")
    assert r.returncode == 0, r.stderr


def test_missing_probs_file_and_bad_sampler(tmp_path):
    r = run_cli("sample", *problem_paths("tables", "p01"), "--probs", str(tmp_path / "none.csv"))
    assert r.returncode == 2 and "none.csv: probabilities file not found" in r.stderr
    t, P = _probs(2)
    write_probabilities(t, P, tmp_path / "p.csv")
    r = run_cli("sample", *problem_paths("tables", "p01"), "--probs", str(tmp_path / "p.csv"), "--sampler", "magic")
    assert r.returncode == 2 and "unknown sampler 'magic'" in r.stderr


@pytest.mark.slow
@pytest.mark.torch
@pytest.mark.parametrize("sampler", ["nn", "nn+greedy", "nn+maxsat", "nn+exact"])
def test_neural_samplers_from_the_cli(tmp_path, sampler):
    from fss_sat.evaluation.trajectories import random_walk
    from fss_sat.io import write_states

    t = task("tables", "p01")
    rng = np.random.default_rng(0)
    Y = random_walk(t, 120, random_state=rng).states
    P = 1 / (1 + np.exp(-(np.where(Y, 1.5, -1.5) + rng.normal(0, 1, Y.shape))))
    write_states(t, Y, tmp_path / "train.csv")
    write_probabilities(t, P, tmp_path / "train_p.csv")
    write_probabilities(t, P[:10], tmp_path / "test_p.csv")
    r = run_cli(
        "sample", *problem_paths("tables", "p01"), "--probs", str(tmp_path / "test_p.csv"), "--sampler", sampler,
        "--train", str(tmp_path / "train.csv"), "--train-probs", str(tmp_path / "train_p.csv"), "-o", str(tmp_path / "o.csv"),
    )
    assert r.returncode == 0, r.stderr
    X = read_states(t, tmp_path / "o.csv")
    assert X.shape == (10, t.n_features)
    if sampler in ("nn+maxsat", "nn+exact"):  # greedy only cancels, so only these two guarantee validity
        assert space("tables", "p01").contains_many(X).all()


def test_neural_sampler_without_training_data_exits_2(tmp_path):
    t, P = _probs(3)
    write_probabilities(t, P, tmp_path / "p.csv")
    r = run_cli("sample", *problem_paths("tables", "p01"), "--probs", str(tmp_path / "p.csv"), "--sampler", "nn+maxsat")
    assert r.returncode == 2 and "neural samplers need training data: --train STATES.csv --train-probs P.csv" in r.stderr
