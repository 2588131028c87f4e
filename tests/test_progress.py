"""Progress (issue 12): library functions take an optional `progress` callback and never print;
the CLI draws rich bars on stderr only when it is a terminal, so under pytest (stderr captured,
not a tty) nothing extra reaches stderr."""

from __future__ import annotations

import json

import numpy as np
from conftest import DOMAINS, problem_paths, task

from fss_sat.cli import main
from fss_sat.compiled import CompiledCircuit, compile_circuit, count_models
from fss_sat.debug import check
from fss_sat.statespace import StateSpace


class Calls(list):
    def __call__(self, *args) -> None:
        self.append(args)


def test_bfs_reports_states_found_per_layer(capsys):
    cb = Calls()
    sp = StateSpace.build(task("blocksworld", "p04"), progress=cb)
    assert cb and all(total is None for _, total in cb)
    found = [n for n, _ in cb]
    assert found == sorted(found) and found[-1] == len(sp) == 125
    assert capsys.readouterr() == ("", "")


def test_compile_and_count_report_levels(capsys):
    t = task("blocksworld", "p05")
    cb = Calls()
    circuit = compile_circuit(t, progress=cb)
    F = t.n_features
    assert cb[-1] == (2 * F, 2 * F) and [d for d, _ in cb] == list(range(1, 2 * F + 1))
    counted = Calls()
    assert count_models(circuit, progress=counted) == 866
    assert counted[-1] == (F, F)
    again = Calls()
    assert CompiledCircuit(circuit).model_count(progress=again) == 866 and again[-1] == (F, F)
    states = Calls()
    compile_circuit(t, route="states", progress=states)
    assert states[-1] == (2 * F, 2 * F)
    assert capsys.readouterr() == ("", "")


def test_check_reports_its_stages(capsys):
    cb = Calls()
    rep = check(task("blocksworld", "p04"), rules="static,invariants", progress=cb)
    assert rep.complete is False
    stages = list(dict.fromkeys(stage for stage, _, _ in cb))
    assert stages == ["BFS", "deriving constraints", "static", "invariants", "compiling", "counting models", "spurious model"]
    assert capsys.readouterr() == ("", "")


def test_compile_task_reports_every_rule_and_the_cooc_bfs(capsys):
    from fss_sat.encode import compile_task

    cb = Calls()
    compile_task(task("blocksworld", "p04"), rules="static,invariants,h2,cooc,cycles", progress=cb)
    stages = list(dict.fromkeys(stage for stage, _, _ in cb))
    assert stages == ["static", "invariants", "h2", "cooc BFS", "cycles", "encoding"]
    bfs = [done for stage, done, _ in cb if stage == "cooc BFS"]
    assert bfs == sorted(bfs) and bfs[-1] == 125  # every reachable state of blocksworld p04
    assert cb[-1] == ("encoding", 1, 1)
    assert capsys.readouterr() == ("", "")


def test_run_many_reports_frames(capsys):
    from fss_sat.evaluation.batch import SamplerJob, run_many

    t = task("tables", "p01")
    rng = np.random.default_rng(0)
    P = rng.random((25, t.n_features))
    job = SamplerJob(*problem_paths("tables", "p01"), "threshold")
    cb = Calls()
    res = run_many([(job, P), (job, P[:5])], chunk=10, progress=cb)
    assert [r.states.shape[0] for r in res] == [25, 5]
    done = [d for d, _ in cb]
    assert done == sorted(done) and cb[-1] == (30, 30) and all(tot == 30 for _, tot in cb)
    assert capsys.readouterr() == ("", "")


def test_bench_reports_frames(capsys):
    from fss_sat.evaluation.bench import BenchConfig, resolve_problems, run_bench

    cfg = BenchConfig(
        problems=resolve_problems(["tables"], ["p01"], DOMAINS), estimators=("vlm",), samplers=("threshold",),
        seeds=(0,), frames=20, train_frames=20,
    )
    cb, status = Calls(), Calls()
    run_bench(cfg, progress=cb, status=status)
    assert cb[-1] == (20, 20) and all(tot == 20 for _, tot in cb)
    assert status and all(isinstance(s, str) for (s,) in status)
    assert capsys.readouterr() == ("", "")


def test_cli_prints_no_bars_when_stderr_is_not_a_terminal(capsys):
    assert main(["check", "blocksworld", "p03", "--json"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and json.loads(out)["n_models"] == 22
    assert main(["states", "blocksworld", "p03", "--count"]) == 0
    assert capsys.readouterr() == ("22\n", "")
    args = ["--problems", "tables/p01", "--estimators", "vlm", "--samplers", "threshold", "--seeds", "0"]
    assert main(["bench", *args, "--frames", "20", "--train-frames", "20"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and "threshold" in out


def test_disabled_bars_accept_the_progress_callback_signature(capsys):
    from fss_sat.cli.common import progress_bar, progress_stages

    with progress_bar("x", enabled=False) as bar:
        bar(3, 10)
        bar.update(4)
        bar.advance()
        bar.describe("y")
    with progress_stages(enabled=False) as report:
        report("BFS", 5, None)
    assert capsys.readouterr() == ("", "")
