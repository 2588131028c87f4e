"""Shared fixtures: shipped domain paths and a cache of loaded tasks and state spaces."""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from pathlib import Path

# One OpenMP/BLAS thread per process, this one and the CLI subprocesses it starts (set before
# numpy or torch is imported): on a machine of two cores shared with other work, torch's and
# OpenBLAS's spinning thread pools made training and the image estimator several times slower
# (120 epochs of the neural baseline: 8.8 s with two threads, 1.8 s with one). No test checks
# these pools; fss_sat's own threads (`compiled.passes`) do not read these variables.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOMAINS = ROOT / "domains"
DATA = Path(__file__).resolve().parent / "data"


def problem_paths(domain: str, problem: str) -> tuple[str, str]:
    return str(DOMAINS / domain / "domain.pddl"), str(DOMAINS / domain / f"{problem}.pddl")


def shipped_problems() -> list[tuple[str, str]]:
    out = []
    for d in sorted(p for p in DOMAINS.iterdir() if (p / "domain.pddl").is_file()):
        for f in sorted(d.glob("p*.pddl")):
            out.append((d.name, f.stem))
    return out


@functools.cache
def task(domain: str, problem: str):
    from fss_sat import load_task

    return load_task(*problem_paths(domain, problem))


@functools.cache
def space(domain: str, problem: str):
    from fss_sat import StateSpace

    return StateSpace.build(task(domain, problem), max_states=200_000)


# problems small enough for brute-force oracles in tests (a few thousand states at most)
SMALL = [
    ("blocksworld", "p02"), ("blocksworld", "p03"), ("blocksworld", "p04"), ("blocksworld", "p05"),
    ("tables", "p01"), ("tables", "p02"), ("tables", "p03"),
    ("realrobot", "p01"), ("realrobot", "p02"),
    ("gripper", "p01"), ("gripper", "p02"),
    ("hanoi", "p03"), ("hanoi", "p04"),
    ("containers", "p03"), ("containers", "p04"),
]


def slow_unless(cases, keep) -> list:
    """`cases` for `parametrize`, each case not in `keep` marked `slow`: the edit loop
    (`pytest -m "not slow"`) runs the cases in `keep`, the full suite runs them all."""
    keep = list(keep)
    missing = [k for k in keep if k not in cases]
    assert not missing, f"slow_unless: {missing} are not cases"
    return [c if c in keep else pytest.param(*(c if isinstance(c, tuple) else (c,)), marks=pytest.mark.slow)
            for c in cases]


# one small problem per shipped domain: what the edit loop keeps of the tests parametrised over
# the shipped problems (`loop_problems`); the full suite runs every problem
LOOP_PROBLEMS = [
    ("blocksworld", "p03"), ("tables", "p01"), ("realrobot", "p01"), ("gripper", "p01"), ("hanoi", "p03"), ("containers", "p03"),
]


def loop_problems(cases) -> list:
    """`slow_unless(cases, ...)` keeping the cases (tuples that start with domain, problem) of
    `LOOP_PROBLEMS`."""
    return slow_unless(cases, [c for c in cases if tuple(c[:2]) in LOOP_PROBLEMS])


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "fss_sat", *args], capture_output=True, text=True, cwd=cwd or ROOT, timeout=600
    )


def pytest_collection_finish(session) -> None:
    """Fast Downward's translations of the selected IPC dev problems start in the background
    (`test_ipc_dev.translate_ahead`): about two minutes of translator time that then overlaps the
    tests before that module when a core is free. The checks are unchanged: FD still translates
    every selected problem in every session."""
    if session.config.option.collectonly:
        return
    items = [i for i in session.items if i.module.__name__ == "test_ipc_dev" and hasattr(i, "callspec")
             and i.originalname != "test_loads_and_compiles"]  # every other per-problem test reads FD's task
    if items:
        items[0].module.translate_ahead([(i.callspec.params["d"], i.callspec.params["problem"]) for i in items])


@pytest.fixture
def tmp(tmp_path: Path) -> Path:
    return tmp_path



def assert_renders_per_seed(task, layout, states, effects, instruct: bool, frame: int) -> list:
    """Rendering `states` twice from seed 7 gives the same bytes, seed 8 other bytes, and frame
    `frame` alone (from the generator seeded [7, frame]) the bytes it has in the batch; returns
    the seed-7 images."""
    import numpy as np

    from fss_sat.scenes import render_state, render_states

    a = render_states(task, layout, states, effects=effects, instruct=instruct, seed=7)
    b = render_states(task, layout, states, effects=effects, instruct=instruct, seed=7)
    c = render_states(task, layout, states, effects=effects, instruct=instruct, seed=8)
    assert all(x.tobytes() == y.tobytes() for x, y in zip(a, b))
    assert any(x.tobytes() != z.tobytes() for x, z in zip(a, c))
    alone = render_state(task, layout, states[frame], effects=effects, instruct=instruct,
                         random_state=np.random.default_rng([7, frame]))
    assert alone.tobytes() == a[frame].tobytes()
    return a
