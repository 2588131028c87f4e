"""`check` counts models exactly on the compiled decision diagram (issue 12), and a domain with
no actions (no fluent features: every state is `:init`) works end to end."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import DATA, space, task

from fss_sat.cli import main
from fss_sat.compiled import CompileConfig, compile_encoding, compile_states, count_models, model_outside
from fss_sat.debug import check
from fss_sat.encode import compile_task

NO_ACTIONS = (str(DATA / "no_actions_domain.pddl"), str(DATA / "no_actions_problem.pddl"))
BUGGY = (str(DATA / "buggy_blocksworld.pddl"), str(DATA / "buggy_blocksworld_p03.pddl"))

#: reachable states of blocksworld with N blocks; the derived constraints are complete there
BLOCKSWORLD_STATES = {"p03": 22, "p04": 125, "p05": 866, "p06": 7057}  # p07: 65,990 (slower)


@pytest.mark.parametrize(("problem", "n"), BLOCKSWORLD_STATES.items())
def test_exact_count_equals_the_reachable_states_of_blocksworld(problem, n):
    rep = check(task("blocksworld", problem))
    assert (rep.n_models, rep.n_reachable, rep.model_count_capped) == (n, n, False)
    assert type(rep.n_models) is int
    assert rep.complete is True and rep.sound is True and rep.spurious_example is None


def test_count_is_arbitrary_precision_beyond_int64():
    t = task("blocksworld", "p08")  # 89 features; static rules alone constrain none of them
    rep = check(t, rules="static", max_states=10)
    assert rep.n_models == 2**89 and type(rep.n_models) is int and not rep.model_count_capped
    assert rep.n_reachable is None and rep.complete is None
    assert json.loads(json.dumps(rep.to_json()))["n_models"] == 2**89  # JSON keeps every digit


def test_the_readme_walkthrough_counts_every_unconstrained_assignment():
    from fss_sat import load_task

    bug = load_task(*BUGGY)
    rep = check(bug)
    assert (rep.n_models, rep.n_reachable, rep.model_count_capped) == (2**19, 151_932, False)
    assert rep.complete is False and rep.spurious_example is not None
    model = bug.bits_from_atoms(rep.spurious_example.atoms)
    assert not space_of(bug).contains(model)


def space_of(t):
    from fss_sat.statespace import StateSpace

    return StateSpace.build(t, max_states=200_000)


def test_budget_fallback_still_reports_the_cap():
    t = task("blocksworld", "p05")
    rep = check(t, model_cap=100, compile_config=CompileConfig(max_nodes=1))
    assert rep.model_count_capped and rep.n_models == 100 and rep.complete is None


def test_model_outside_finds_a_spurious_model_or_none():
    t = task("blocksworld", "p04")
    reach = space("blocksworld", "p04").bit_matrix()
    full = compile_encoding(compile_task(t))
    weak = compile_encoding(compile_task(t, rules="static,invariants"))
    assert model_outside(full, compile_states(reach, order=full.order)) is None
    m = model_outside(weak, compile_states(reach, order=weak.order))
    assert m is not None and m.shape == (t.n_features,)
    assert compile_task(t, rules="static,invariants").satisfies(m)
    assert not space("blocksworld", "p04").contains(m)
    assert count_models(weak) == 345


# ---------------------------------------------------------------- a domain with no actions


def test_no_actions_check_cli(capsys):
    assert main(["check", *NO_ACTIONS, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["n_models"], out["n_reachable"], out["model_count_capped"]) == (1, 1, False)
    assert out["sound"] is True and out["complete"] is True and out["rules"] == {}
    assert main(["check", *NO_ACTIONS]) == 0
    captured = capsys.readouterr()
    assert "every state is :init" in captured.out and captured.err == ""


@pytest.mark.parametrize("sampler", ["compiled", "threshold", "exact", "maxsat"])
def test_no_actions_sample_cli(tmp_path, capsys, sampler):
    probs = tmp_path / "p.jsonl"
    probs.write_text('{"fragile(vase)": 0.9}\n{"fragile(vase)": 0.1}\n{"at(cup,table)": 0.7}\n')  # static atoms only
    out = tmp_path / "out.csv"
    assert main(["sample", *NO_ACTIONS, "--probs", str(probs), "--sampler", sampler, "-o", str(out)]) == 0
    assert "Traceback" not in capsys.readouterr().err
    lines = out.read_text().splitlines()
    # no features: a header of the status columns only, and one row per frame
    gap = "" if sampler == "threshold" else "0"
    assert lines == ["timed_out,gap_bound", *[f"0,{gap}"] * 3]


def test_no_actions_compiled_passes():
    from fss_sat import CompiledSampler, load_task

    t = load_task(*NO_ACTIONS)
    assert t.n_features == 0
    s = CompiledSampler(t).fit()
    P = np.zeros((3, 0))
    assert s.predict(P).shape == (3, 0) and s.predict_proba(P).shape == (3, 0)
    assert s.sample(P, 2, random_state=0).shape == (3, 2, 0)
    assert s.compiled_.model_count() == 1 and np.allclose(s.compiled_.log_partition(P), 0.0)
    assert s({"fragile(vase)": 0.9}) == {}
