"""`fss-sat bench`: the paper's comparisons on small seeded runs, and the CLI end to end."""

from __future__ import annotations

import functools
import json

import pytest
from conftest import DOMAINS, run_cli

from fss_sat.errors import InputError
from fss_sat.evaluation.bench import ROW_KEYS, BenchConfig, resolve_problems, run_bench

KEYS = (
    "domain", "problem", "estimator", "sampler", "micro_pr_auc", "micro_roc_auc", "validity",
    "validity_auc", "exact_match", "hamming_acc", "atom_error", "ll_gap", "ms_median", "ms_p95", "frames",
    "timeouts", "gap_bound_max", "plan_found", "plan_success", "plan_timeouts",
)
TABLE_KEYS = KEYS[:-3]  # the plan columns are printed only when a run plans (--plan)


@functools.cache
def preset_rows():
    """Default problems (tables p03, realrobot p03), both presets, the four samplers, two seeds."""
    cfg = BenchConfig(problems=resolve_problems(["tables", "realrobot"], None, DOMAINS), seeds=(0, 1), frames=100)
    return {(r.domain, r.estimator, r.sampler): r for r in run_bench(cfg).rows}


def test_row_keys_are_the_json_contract():
    assert ROW_KEYS == KEYS


def test_help_names_the_default_samplers():
    """`fss-sat bench --help` lists the defaults without importing the benchmark."""
    from fss_sat.cli.cmd_bench import SAMPLERS_HELP
    from fss_sat.evaluation.bench import DEFAULT_SAMPLERS

    assert SAMPLERS_HELP == ",".join(DEFAULT_SAMPLERS)


def test_complete_samplers_are_always_valid():
    probs = ["tables/p01", "tables/p02", "realrobot/p01", "realrobot/p02", "blocksworld/p03", "blocksworld/p04"]
    cfg = BenchConfig(
        problems=resolve_problems([], probs, DOMAINS),
        estimators=("vlm",),
        samplers=("maxsat", "exact"),
        seeds=(0,),
        frames=40,
        train_frames=200,
        thresholds=(0.2, 0.5, 0.8),
    )
    report = run_bench(cfg)
    assert len(report.rows) == 12
    for r in report.rows:
        assert r.validity == 1.0 and r.validity_auc == 1.0, r
        assert abs(r.ll_gap) < 1e-5, r  # both return the maximum-likelihood valid state
    bw = [n for n in report.notes if n.name == "blocksworld/p04"][0]
    assert bw.n_dead == 4 and bw.validity_kind == "reachable"


@pytest.mark.slow
@pytest.mark.parametrize("domain", ["tables", "realrobot"])
def test_greedy_validity_at_least_threshold(domain):
    rows = preset_rows()
    for est in ("vlm", "vlm-instruct"):
        g, t = rows[domain, est, "greedy"], rows[domain, est, "threshold"]
        assert g.validity >= t.validity and g.validity_auc >= t.validity_auc
    g, t = rows[domain, "vlm", "greedy"], rows[domain, "vlm", "threshold"]
    assert g.validity > t.validity and g.validity_auc > t.validity_auc


@pytest.mark.slow
@pytest.mark.parametrize("domain", ["tables", "realrobot"])
@pytest.mark.parametrize("est", ["vlm", "vlm-instruct"])
def test_exact_marginals_rank_at_least_as_well_as_the_raw_estimator(domain, est):
    rows = preset_rows()
    raw = rows[domain, est, "threshold"].micro_pr_auc
    for s in ("maxsat", "exact"):
        assert rows[domain, est, s].micro_pr_auc >= raw
    assert rows[domain, est, "maxsat"].micro_pr_auc == pytest.approx(rows[domain, est, "exact"].micro_pr_auc)


@pytest.mark.slow
def test_rows_are_pooled_over_seeds():
    rows = preset_rows()
    assert {r.frames for r in rows.values()} == {200}
    assert all(0.0 <= r.validity <= 1.0 and r.ms_p95 >= r.ms_median for r in rows.values())


def test_resolve_problems_forms():
    refs = resolve_problems(["tables", "realrobot"], ["p02"], DOMAINS)
    assert [(r.domain, r.problem) for r in refs] == [("tables", "p02"), ("realrobot", "p02")]
    refs = resolve_problems(["tables"], ["blocksworld:4", "tables/p01"], DOMAINS)
    assert [(r.domain, r.problem) for r in refs] == [("tables", "p01"), ("blocksworld", "gen4")]
    with pytest.raises(InputError, match="unknown problem"):
        resolve_problems(["tables"], ["p99"], DOMAINS)
    with pytest.raises(InputError, match="unknown domain"):
        resolve_problems(["nope"], None, DOMAINS)


@pytest.mark.slow
def test_cli_quick_end_to_end(tmp_path):
    out, plots = tmp_path / "rows.json", tmp_path / "plots"
    r = run_cli("bench", "--quick", "--frames", "30", "--json", str(out), "--plots", str(plots))
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("| " + " | ".join(TABLE_KEYS) + " | frames_per_s |")
    assert "dead atoms excluded" in r.stdout and "BFS reachability" in r.stdout
    rows = json.loads(out.read_text())
    assert len(rows) == 2 * 2 * 4
    assert all(tuple(row) == KEYS for row in rows)
    assert {row["frames"] for row in rows} == {30}
    assert {row["sampler"] for row in rows} == {"threshold", "greedy", "maxsat", "exact"}
    names = sorted(p.name for p in plots.iterdir())
    assert "pr_tables_p03_vlm.png" in names and "validity_realrobot_p03.png" in names
    assert all((plots / n).stat().st_size > 1000 for n in names)


@pytest.mark.parametrize(
    "args,msg",
    [
        (["--samplers", "threshold,nope"], "unknown sampler 'nope'"),
        (["--estimators", "gpt4"], "unknown estimator 'gpt4'"),
        (["--domains", "nope"], "unknown domain 'nope'"),
        (["--problems", "tables/p99"], "unknown problem"),
        (["--frames", "0"], "--frames must be at least 1"),
        (["--seeds", "a,b"], "--seeds must be a comma list"),
        (["--threshold", "1.5"], "threshold"),
        (["--n-jobs", "x"], "invalid int value"),
        (["--bogus"], "unrecognized arguments"),
    ],
)
def test_cli_bad_options(args, msg):
    r = run_cli("bench", *args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and msg in lines[0], r.stderr


@pytest.mark.slow
def test_rows_report_solver_timeouts_and_gap_bounds():
    """maxsat and exact claim an optimum (gap 0, no timeouts here); threshold and greedy do not."""
    rows = preset_rows()
    for (_d, _e, s), r in rows.items():
        assert r.timeouts == 0
        if s == "maxsat":
            assert r.gap_bound_max == 0.0 and r.to_dict()["gap_bound_max"] == 0.0
        if s in ("threshold", "greedy"):
            assert r.to_dict()["gap_bound_max"] is None
