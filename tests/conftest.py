"""Shared fixtures: shipped domain paths and a cache of loaded tasks and state spaces."""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

import pytest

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


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "fss_sat", *args], capture_output=True, text=True, cwd=cwd or ROOT, timeout=600
    )


@pytest.fixture
def tmp(tmp_path: Path) -> Path:
    return tmp_path

