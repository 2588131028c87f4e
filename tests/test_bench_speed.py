"""`fss-sat bench --speed` (fss_sat.evaluation.speed): the rows, ratios, checks and output, never the timings."""

from __future__ import annotations

import functools
import json
import math
import sys

import numpy as np
import pytest
from conftest import ROOT, run_cli

from fss_sat.compiled import CompileConfig
from fss_sat.errors import InputError, SolverError
from fss_sat.evaluation.speed import (
    SAMPLERS,
    SPEED_KEYS,
    FreshFrames,
    SpeedConfig,
    meets_cap,
    plot_speed,
    run_speed,
    speed_table,
    speed_task,
)

TASKS = ("tables/p01", "blocksworld:4")
CURVE = ("blocksworld:3", "gripper-ipc:1")
TIMED = ("fit_s", "per_frame_ms", "batch_ms_per_frame", "ratio_per_frame", "ratio_batch", "marginals_frames_per_s",
         "marginals_ms_per_frame", "ratio_marginals", "marginals_frames", "first_warm_map", "first_warm_marginals",
         "meets_cap", "cap_detail")


def config(**kw) -> SpeedConfig:
    base = dict(tasks=TASKS, curve=CURVE, frames=4, batch=10, repeats=2, curve_frames=3, train_frames=100, walk_frames=100)
    return SpeedConfig(**(base | kw))


@functools.cache
def rows() -> tuple[dict, ...]:
    return tuple(run_speed(config()))


def test_rows_and_columns():
    rs = rows()
    assert all(tuple(r) == SPEED_KEYS for r in rs)
    table = [r for r in rs if r["part"] == "table"]
    curve = [r for r in rs if r["part"] == "curve"]
    assert [(r["spec"], r["sampler"]) for r in table] == [(t, s) for t in TASKS for s in SAMPLERS]
    assert [(r["spec"], r["sampler"]) for r in curve] == [(t, s) for t in CURVE for s in SAMPLERS]
    assert [r["features"] for r in table[::3]] == [13, 29]
    for r in table:
        assert r["frames"] == 4 and r["repeats"] == 2 and r["batch"] == 10 and r["error"] is None
        assert r["fit_s"] >= 0 and r["per_frame_ms"] > 0 and r["batch_ms_per_frame"] > 0
        compiled = r["sampler"] == "compiled"
        for k in ("marginals_frames_per_s", "first_warm_map", "first_warm_marginals", "ratio_marginals"):
            assert (r[k] is not None) == compiled, (r["sampler"], k)
        assert r["meets_cap"] in (("-",) if r["sampler"] == "greedy" else ("yes", "no"))
    for r in curve:
        assert r["frames"] == 3 and r["per_frame_ms"] > 0 and r["batch_ms_per_frame"] is None


def test_ratios_are_computed_from_the_measured_times():
    rs = rows()
    for part in ("table", "curve"):
        for spec in {r["spec"] for r in rs if r["part"] == part}:
            g, *others = [r for r in rs if r["part"] == part and r["spec"] == spec]
            assert g["sampler"] == "greedy" and g["ratio_per_frame"] == 1.0
            for r in others:
                assert r["ratio_per_frame"] == pytest.approx(r["per_frame_ms"] / g["per_frame_ms"])
                if part == "table":
                    assert r["ratio_batch"] == pytest.approx(r["batch_ms_per_frame"] / g["batch_ms_per_frame"])
            if part == "table":
                c = others[-1]
                assert c["ratio_marginals"] == pytest.approx(c["marginals_ms_per_frame"] / g["batch_ms_per_frame"])
                assert c["marginals_frames_per_s"] * c["marginals_ms_per_frame"] == pytest.approx(1e3)
                assert 1 <= c["marginals_frames"] <= 10


def test_exact_samplers_agree_and_are_valid_on_small_tasks():
    for r in rows():
        if r["sampler"] == "greedy":
            assert r["mismatches"] is None
            continue
        assert r["mismatches"] == 0 and r["max_objective_diff"] <= 1e-6 and r["timeouts"] == 0
        assert r["frames_checked"] == (4 + 2 * 10 if r["part"] == "table" else 3)  # every frame both answered
        if r["part"] == "table":
            assert r["invalid"] == 0 and not r["fallback"]
    assert any(r["invalid"] for r in rows() if r["sampler"] == "greedy")  # the check can fail


def test_cap_column_matches_the_cells():
    for r in rows():
        assert (r["meets_cap"], r["cap_detail"]) == meets_cap(r)
    base = dict.fromkeys(SPEED_KEYS) | {"part": "table", "domain": "tables", "features": 26, "sampler": "maxsat",
                                        "fallback": False, "mismatches": 0}
    assert meets_cap(base | {"ratio_per_frame": 2.9, "ratio_batch": 3.0}) == ("yes", "")
    assert meets_cap(base | {"ratio_per_frame": 2.9, "ratio_batch": 3.2})[0] == "no"
    assert meets_cap(base | {"ratio_per_frame": 1.0, "ratio_batch": 1.0, "mismatches": 2}) == ("no", "2 objective mismatches")
    bw = base | {"domain": "blocksworld", "features": 89, "ratio_per_frame": 9.5, "ratio_batch": 9.9}
    assert meets_cap(bw) == ("yes", "")
    assert meets_cap(bw | {"features": 239}) == ("-", "")
    comp = base | {"sampler": "compiled", "ratio_batch": 2.0, "ratio_marginals": 19.0, "fit_s": 1.0, "first_warm_map": 1.5,
                   "first_warm_marginals": 1.9}
    assert meets_cap(comp) == ("yes", "")
    assert meets_cap(comp | {"fit_s": 2.5}) == ("no", "fit 2.5 s > 2 s")
    assert meets_cap(comp | {"fallback": True}) == ("no", "fallback: no circuit")
    assert meets_cap(comp | {"first_warm_marginals": None}) == ("no", "first/warm marginals n/a > 2x")


def test_deterministic_apart_from_timings():
    again = run_speed(config())
    strip = [{k: v for k, v in r.items() if k not in TIMED} for r in rows()]
    assert strip == [{k: v for k, v in r.items() if k not in TIMED} for r in again]


def test_every_call_gets_new_frames(monkeypatch):
    """MaxSAT answers a repeated frame from its cache: no sampler may see a frame twice."""
    from fss_sat.samplers import CompiledSampler, GreedyCoocSampler, MaxSatSampler

    seen: dict[str, list[bytes]] = {}
    for cls in (GreedyCoocSampler, MaxSatSampler, CompiledSampler):
        orig = cls.predict

        def spy(self, P, orig=orig, name=cls.__name__):
            arr = np.asarray(P)
            caller = sys._getframe(1).f_globals["__name__"]  # the benchmark's calls, not a sampler's own
            if arr.shape[1] == 29 and caller == "fss_sat.evaluation.speed":  # the task, not the process warm-up
                seen.setdefault(name, []).extend(row.tobytes() for row in arr)
            return orig(self, P)

        monkeypatch.setattr(cls, "predict", spy)
    run_speed(config(tasks=("blocksworld:4",), curve=()))
    assert set(seen) == {"GreedyCoocSampler", "MaxSatSampler", "CompiledSampler"}
    for name, frames in seen.items():
        assert len(frames) >= 4 + 2 * 10 and len(set(frames)) == len(frames), name
    tail = 4 + 2 * 10  # the timed single frames and batches: the same frames for all three
    assert seen["GreedyCoocSampler"][-tail:] == seen["MaxSatSampler"][-tail:] == seen["CompiledSampler"][-tail:]


def test_fresh_frames_never_repeat_and_follow_the_walk():
    states = np.array([[True, False], [False, True]])
    src = FreshFrames(states, np.random.default_rng(0), 2.0, 1.5)
    P = np.vstack([src.take(3), src.take(5)])
    assert len({row.tobytes() for row in P}) == 8 and ((P > 0) & (P < 1)).all()
    assert src.taken == 8 and src.pos == 0
    big = FreshFrames(np.tile(states, (1, 50)), np.random.default_rng(1), 2.0, 1.5).take(2000)
    assert (big[0::2, 0] > 0.5).mean() > 0.85 and (big[1::2, 0] < 0.5).mean() > 0.85  # logit +-2, sd 1.5


def test_compile_failure_is_recorded_as_fallback():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the fallback warning is kept in the row, not raised
        rs = run_speed(config(tasks=("blocksworld:4",), curve=("blocksworld:3",), compile_config=CompileConfig(max_nodes=1)))
    comp = [r for r in rs if r["sampler"] == "compiled"]
    assert len(comp) == 2 and all(r["fallback"] and r["note"].startswith("fallback: ") and "falls back" in r["note"] for r in comp)
    t = comp[0]
    assert t["meets_cap"] == "no" and "fallback" in t["cap_detail"] and t["mismatches"] == 0
    assert t["marginals_frames_per_s"] > 0 and t["fast_path"] is not None  # the fallback's own routes
    assert "compiled (fallback)" in speed_table(rs) and "(fallback)" in speed_table(rs).split("cost curve")[1]


def test_a_sampler_that_cannot_fit_is_recorded(monkeypatch):
    from fss_sat.samplers import MaxSatSampler

    def broken(self, *a, **k):
        raise SolverError("no solver today")

    monkeypatch.setattr(MaxSatSampler, "fit", broken)
    rs = run_speed(config(tasks=("tables/p01",), curve=()))
    m = next(r for r in rs if r["sampler"] == "maxsat")
    assert m["error"] == "SolverError: no solver today" and m["per_frame_ms"] is None and m["meets_cap"] == "no"
    assert next(r for r in rs if r["sampler"] == "compiled")["mismatches"] is None  # nothing to compare with
    assert "tables/p01 maxsat: SolverError: no solver today" in speed_table(rs)


def test_table_text():
    text = speed_table(list(rows()), 1.5)
    lines = text.splitlines()
    assert lines[0].startswith("| task | features | sampler | fit s | per-frame ms") and lines[0].endswith("| meets cap |")
    assert len([ln for ln in lines if ln.startswith("| ")]) == 2 + 2 * 3 + 2  # two headers, table rows, curve rows
    assert "| cost curve | features |" in text and text.endswith("total 1.5 s\n")


def test_ipc_gripper_is_the_ipc_problem():
    from fss_sat.domain import load_task

    ipc = load_task(ROOT / "tests/data/ipc_dev/gripper/domain.pddl", ROOT / "tests/data/ipc_dev/gripper/prob01.pddl")
    ours = speed_task("gripper-ipc:4")
    assert ours.task.features == ipc.features
    assert ours.task.n_features == 144 and ours.label == "gripper, 4 balls (IPC)"
    assert speed_task("gripper:4").task.n_features == 20  # the typed generator


def test_config_errors_are_input_errors():
    with pytest.raises(InputError, match="frames must be a count"):
        run_speed(config(frames=0))
    with pytest.raises(InputError, match="give domain/pNN"):
        run_speed(config(tasks=("p03",)))
    with pytest.raises(InputError, match="need at least one ball"):
        run_speed(config(tasks=("gripper-ipc:0",)))
    with pytest.raises(InputError, match="no cost-curve rows"):
        plot_speed([r for r in rows() if r["part"] == "table"], "/tmp/never.png")


def test_cli_writes_json_and_png(tmp_path):
    out, plots = tmp_path / "rows.json", tmp_path / "plots"
    r = run_cli("bench", "--speed", "--quick", "--problems", "blocksworld:3", "--frames", "3", "--train-frames", "50",
                "--json", str(out), "--plots", str(plots))
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("| task | features | sampler |")
    got = json.loads(out.read_text())
    assert all(tuple(g) == SPEED_KEYS for g in got)
    assert [g["sampler"] for g in got if g["part"] == "table"] == list(SAMPLERS)
    assert {g["spec"] for g in got if g["part"] == "curve"} == {"blocksworld:4", "blocksworld:6", "blocksworld:8",
                                                                "gripper-ipc:2", "gripper-ipc:4"}
    assert all(g["frames"] == 3 for g in got if g["part"] == "table")
    assert not any(isinstance(v, float) and math.isnan(v) for g in got for v in g.values())
    png = plots / "speed_curve.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 1000


@pytest.mark.parametrize(
    "args,msg",
    [
        (["--speed", "--samplers", "greedy"], "--samplers does not apply to --speed"),
        (["--speed", "--active"], "--active does not apply to --speed"),
        (["--speed", "--policies", "eig"], "--policies does not apply to --speed"),
        (["--speed", "--threshold", "0.3"], "--threshold does not apply to --speed"),
        (["--speed", "--seeds", "1"], "--seeds does not apply to --speed"),
        (["--speed", "--frames", "0"], "--frames must be at least 1"),
        (["--speed", "--problems", "p03"], "give domain/pNN, domain:N or gripper-ipc:N"),
    ],
)
def test_cli_bad_options(args, msg):
    r = run_cli("bench", *args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and msg in lines[0], r.stderr
