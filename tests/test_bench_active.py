"""`fss-sat bench --active` (fss_sat.evaluation.active): prompts saved by active querying."""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest
from conftest import DOMAINS, problem_paths, run_cli, task

from fss_sat.errors import InputError
from fss_sat.evaluation.active import (
    ACTIVE_KEYS,
    ALL_ATOMS,
    DEFAULT_ACTIVE_PROBLEMS,
    ActiveBenchConfig,
    active_table,
    frame_seed,
    run_active_bench,
    s3e_prompts,
)
from fss_sat.evaluation.bench import resolve_problems

PROBLEMS = ("hanoi/p03", "blocksworld/p03")


def config(**kw) -> ActiveBenchConfig:
    base = dict(
        problems=resolve_problems([], list(PROBLEMS), DOMAINS), seeds=(0,), frames=6, train_frames=150,
        targets=(0.9, 1.0), priors=("uniform",),
    )
    return ActiveBenchConfig(**(base | kw))


@functools.cache
def rows() -> tuple[dict, ...]:
    return tuple(run_active_bench(config()))


def test_rows_and_columns():
    rs = rows()
    assert len(rs) == len(PROBLEMS) * (1 + 2 * 2)  # the baseline, then policies x targets
    assert all(tuple(r) == ACTIVE_KEYS for r in rs)
    assert [(r["policy"], r["target"]) for r in rs[:5]] == [
        (ALL_ATOMS, None), ("eig", 0.9), ("eig", 1.0), ("uncertainty", 0.9), ("uncertainty", 1.0),
    ]
    by = {(r["domain"], r["policy"], r["target"]): r for r in rs}
    hanoi = by["hanoi", ALL_ATOMS, None]
    assert (hanoi["features"], hanoi["open_atoms"], hanoi["all_atoms_prompts"]) == (24, 17, 42)
    for r in rs:
        assert r["frames"] == 6
        if r["policy"] == ALL_ATOMS:
            assert r["prompts"] == r["all_atoms_prompts"] and r["agreement"] == 1.0 and r["ratio"] == 1.0
            assert r["pr_auc"] == r["pr_auc_all"]
        assert r["ratio"] == pytest.approx(r["prompts"] / r["all_atoms_prompts"])
    table = active_table(list(rs))
    assert table.startswith("| " + " | ".join(ACTIVE_KEYS) + " |")
    assert len(table.splitlines()) == 2 + len(rs) + 1


def test_deterministic_apart_from_seconds():
    again = run_active_bench(config())
    strip = [{k: v for k, v in r.items() if k != "seconds_per_frame"} for r in rows()]
    assert strip == [{k: v for k, v in r.items() if k != "seconds_per_frame"} for r in again]


def test_target_one_asks_every_open_atom():
    for r in rows():
        if r["target"] == 1.0:
            assert r["prompts"] == r["open_atoms"] and r["agreement"] == 1.0 and r["confidence"] == 1.0
            assert r["pr_auc"] == pytest.approx(r["pr_auc_all"], abs=1e-12)  # the same answers, the same marginals
        elif r["policy"] != ALL_ATOMS:
            assert r["prompts"] < r["open_atoms"]  # 0.9 stops early on these problems
            assert 0.9 <= r["confidence"] < 1.0


def test_agreement_and_validity():
    for r in rows():
        assert 0.0 <= r["agreement"] <= 1.0 and 0.0 <= r["exact_match"] <= 1.0
        assert r["validity"] == 1.0  # BFS reachability: every decoded state is a reachable one
        assert 0.0 < r["pr_auc"] <= 1.0 and r["seconds_per_frame"] >= 0.0


def test_calibration_uses_the_training_frames_only(monkeypatch):
    """The observation model is fitted on the training walk (train_frames x open atoms)."""
    from fss_sat.querying import ObservationModel

    seen = []
    fit = ObservationModel.fit.__func__

    def spy(cls, probabilities, truths):
        seen.append(np.shape(probabilities))
        return fit(cls, probabilities, truths)

    monkeypatch.setattr(ObservationModel, "fit", classmethod(spy))
    run_active_bench(config(problems=resolve_problems([], ["blocksworld/p03"], DOMAINS), frames=3, seeds=(0, 1),
                            policies=("uncertainty",), targets=(0.8,)))
    assert seen == [(150, 16), (150, 16)]


def test_frame_seed_is_a_fixed_function_of_seed_and_frame():
    assert frame_seed(0, 3) == frame_seed(0, 3)
    assert len({frame_seed(s, i) for s in range(3) for i in range(50)}) == 150


@pytest.mark.s3e
def test_all_atoms_prompts_match_s3e_ground_predicates():
    from s3e.pddl import ground_predicates, parse_domain_problem

    for item, n in zip(DEFAULT_ACTIVE_PROBLEMS, (26, 42, 19)):
        dom, prob = item.split("/")
        assert s3e_prompts(task(dom, prob)) == n == len(ground_predicates(parse_domain_problem(*problem_paths(dom, prob))))


def test_config_errors_are_input_errors():
    with pytest.raises(InputError, match="unknown policy 'greedy'"):
        run_active_bench(config(policies=("greedy",)))
    with pytest.raises(InputError, match="target must be a probability"):
        run_active_bench(config(targets=(0.0,)))
    with pytest.raises(InputError, match="frames must be a count"):
        run_active_bench(config(frames=0))


def test_help_names_the_default_problems():
    from fss_sat.cli.cmd_bench import ACTIVE_HELP

    assert ACTIVE_HELP == ",".join(DEFAULT_ACTIVE_PROBLEMS)


def test_cli_writes_json_and_png(tmp_path):
    out, plots = tmp_path / "rows.json", tmp_path / "plots"
    r = run_cli("bench", "--active", "--problems", "blocksworld/p03", "--seeds", "0", "--frames", "3",
                "--train-frames", "100", "--policies", "uncertainty", "--targets", "0.9,1",
                "--priors", "uniform", "--json", str(out), "--plots", str(plots))
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("| " + " | ".join(ACTIVE_KEYS) + " |")
    got = json.loads(out.read_text())
    assert [(g["policy"], g["target"]) for g in got] == [(ALL_ATOMS, None), ("uncertainty", 0.9), ("uncertainty", 1.0)]
    assert all(tuple(g) == ACTIVE_KEYS and g["estimator"] == "vlm" for g in got)
    png = plots / "active_prompts.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 1000


@pytest.mark.parametrize(
    "args,msg",
    [
        (["--active", "--targets", "0.9,abc"], "--targets must be a comma list"),
        (["--active", "--targets", "1.5"], "not a confidence in (0, 1]"),
        (["--active", "--policies", "eig,greedy"], "unknown policy 'greedy'"),
        (["--active", "--priors", "uniform,markov"], "unknown prior 'markov'"),
        (["--priors", "previous"], "--priors needs --active"),
        (["--active", "--samplers", "exact"], "--samplers does not apply to --active"),
        (["--targets", "0.9"], "--targets needs --active"),
    ],
)
def test_cli_bad_options(args, msg):
    r = run_cli("bench", *args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and msg in lines[0], r.stderr


def test_the_previous_frame_prior_runs_on_the_walk_in_order():
    both = run_active_bench(config(priors=("uniform", "previous"), policies=("uncertainty",), targets=(0.95, 1.0),
                                   frames=12, problems=resolve_problems([], ["blocksworld/p03"], DOMAINS)))
    assert [(r["prior"], r["policy"], r["target"]) for r in both] == [
        (None, ALL_ATOMS, None), ("uniform", "uncertainty", 0.95), ("uniform", "uncertainty", 1.0),
        ("previous", "uncertainty", 0.95), ("previous", "uncertainty", 1.0)]
    for r in both[1:]:
        assert r["validity"] == 1.0 and r["agreement"] >= 0.8
    # target 1 asks everything whatever the prior: the same answers, the same states
    assert both[2]["prompts"] == both[4]["prompts"] == both[0]["open_atoms"] and both[4]["agreement"] == 1.0
