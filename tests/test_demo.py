"""`fss-sat demo` (issue 12): runs in-process from any directory, and its states pass an
independent oracle (BFS reachability, brute-force argmax over the reachable states)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import fss_sat
from fss_sat.cli import main
from fss_sat.demo import BLOCKS_FRAME, FIGURE_1D_PAIRS, TABLES_FRAME, THRESHOLD, run_demo


@pytest.fixture(scope="module")
def demo():
    return run_demo()


def _frame_and_space(domain: str, problem: str, frame):
    task = fss_sat.load_task(domain, problem)
    assert set(frame) == set(task.features)  # the embedded frame covers every feature, nothing else
    p = np.array([frame[f] for f in task.features])
    return task, p, fss_sat.StateSpace.build(task)


def _bits(task, atoms) -> np.ndarray:
    return task.bits_from_atoms(atoms)


def _oracle_argmax(p: np.ndarray, reachable: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Best reachable state under log-odds shifted by -logit(t), its score and the runner-up's."""
    w = np.log(p / (1 - p)) - math.log(THRESHOLD / (1 - THRESHOLD))
    scores = reachable.astype(float) @ w
    order = np.argsort(-scores, kind="stable")
    return reachable[order[0]], float(scores[order[0]]), float(scores[order[1]])


def test_cli_demo_runs_from_another_directory(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["demo"]) == 0
    out = capsys.readouterr().out
    # the broken rules, with provenance
    assert "{on-table(?x,?y), robot-gripping(?x)} for ?x=milk-carton" in out
    assert "{robot-gripping(?x), robot-gripper-empty()}" in out
    assert "never co-occur in 54 reachable states" in out
    assert "cycle a → b → c → a of the acyclic relation on" in out
    # Figure 1d's pairs and the final valid states
    assert "the same 4 pairs as the list under Figure 1d" in out
    assert "on-table(milk-carton,wood-table) on-table(red-apple,black-table) robot-gripping(green-bottle)" in out
    assert "on(a,b) on(b,c) ontable(c) clear(a) handempty()" in out
    assert "all 28 constraints hold" in out and "all 54 constraints hold" in out
    assert "Traceback" not in out
    assert not list(tmp_path.iterdir())  # writes nothing


def test_cli_demo_is_deterministic(capsys):
    assert main(["demo"]) == 0
    first = capsys.readouterr().out
    assert main(["demo"]) == 0
    assert capsys.readouterr().out == first


def test_cli_demo_json_parses(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["demo", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    scenes = {s["scene"]: s for s in data["scenes"]}
    assert set(scenes) == {"tables", "blocksworld"}
    for s in scenes.values():
        assert [r["method"] for r in s["rows"]] == ["threshold", "greedy", "maxsat"]
        mx = s["rows"][2]
        assert mx["reachable"] and mx["violated"] == []
        assert all(v["satisfied"] == v["total"] for v in mx["satisfied_per_rule"].values())
    assert scenes["tables"]["probabilities"] == dict(TABLES_FRAME)
    assert [tuple(p) for p in scenes["tables"]["cancel_pairs"]] == list(run_demo().scenes[0].cancel_pairs)
    gr = scenes["blocksworld"]["rows"][1]
    assert [v["rule"] for v in gr["violated"]] == ["acyclic(on)"]


@pytest.mark.oracle
def test_tables_scene_against_oracle(demo):
    task, p, space = _frame_and_space("tables", "p01", TABLES_FRAME)
    sc = demo.scenes[0]
    assert (sc.domain, sc.problem, sc.n_reachable) == ("tables", "p01", len(space))

    th = sc.row("threshold")
    assert np.array_equal(_bits(task, th.atoms), p >= THRESHOLD)
    assert not space.contains(_bits(task, th.atoms))  # thresholding gives an unreachable state
    assert not th.reachable
    assert {v.rule for v in th.violated} == {"invariant", "cooc"}

    assert sorted(sc.cancel_pairs) == sorted(FIGURE_1D_PAIRS)  # the figure's list, computed

    best, score, runner_up = _oracle_argmax(p, space.bit_matrix())
    assert score - runner_up > 1e-3  # a unique optimum, so any exact solver must return it
    ms = sc.row("maxsat")
    assert ms.reachable and space.contains(_bits(task, ms.atoms))
    assert np.array_equal(_bits(task, ms.atoms), best)
    assert ms.score == pytest.approx(score)
    assert ms.violated == () and all(r.satisfied == r.total for r in ms.per_rule)
    assert ms.n_satisfied == sc.n_constraints


@pytest.mark.oracle
def test_blocksworld_scene_against_oracle(demo):
    task, p, space = _frame_and_space("blocksworld", "p03", BLOCKS_FRAME)
    sc = demo.scenes[1]
    reach = space.bit_matrix()

    gr = sc.row("greedy")
    cycle = ("on(a,b)", "on(b,c)", "on(c,a)")
    assert set(cycle) <= set(gr.atoms)
    assert not space.contains(_bits(task, gr.atoms))  # greedy cannot repair the cycle
    assert [v.rule for v in gr.violated] == ["acyclic(on)"]
    # why: every pair of the cycle's edges co-occurs in some reachable state
    idx = [task.feature_index(a) for a in cycle]
    for i in range(3):
        for j in range(i + 1, 3):
            assert (reach[:, idx[i]] & reach[:, idx[j]]).any()

    best, score, runner_up = _oracle_argmax(p, reach)
    assert score - runner_up > 1e-3
    ms = sc.row("maxsat")
    assert ms.reachable and space.contains(_bits(task, ms.atoms))
    assert np.array_equal(_bits(task, ms.atoms), best)
    assert ms.violated == () and ms.n_satisfied == sc.n_constraints
    assert not sc.row("threshold").reachable


def test_default_cpsat_sampler_agrees(demo):
    """The demo uses RC2 only to start faster; `MaxSatSampler(task, threshold=0.2)` (CP-SAT) agrees."""
    for sc, frame in zip(demo.scenes, (TABLES_FRAME, BLOCKS_FRAME)):
        task = fss_sat.load_task(sc.domain, sc.problem)
        state = fss_sat.MaxSatSampler(task, threshold=THRESHOLD)(dict(frame))
        assert tuple(a for a in task.features if state[a]) == sc.row("maxsat").atoms
