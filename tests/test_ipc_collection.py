"""The IPC-style collection under tests/data/ipc against independent oracles.

Every `tests/data/ipc/<domain>/p*.pddl` with its `domain.pddl`:

1. Fast Downward's translator accepts the files (the validity oracle for the files themselves);
2. `load_task` loads them;
3. soundness: every BFS-reachable state satisfies every hard clause of `compile_task(task)`
   (the default rules), and every constraint holds semantically;
4. every mutex pair of Fast Downward's SAS+ task is unsatisfiable under our CNF;
5. our BFS equals a BFS of FD's own SAS+ task (`tests/fd_oracle.py`), state by state;
6. the model count of `static,invariants,cycles` is reported (printed, `-s` or `-rP` shows it)
   and asserted only to be at least the number of reachable states.

The problems are small (at most ~12,000 reachable states), so each case takes well under 5 s.
"""

from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from pathlib import Path

import fd_oracle
import numpy as np
import pytest
from conftest import DATA, slow_unless
from pysat.solvers import Solver

IPC = DATA / "ipc"
MAX_STATES = 50_000


def collection() -> list[tuple[str, str]]:
    """(domain, problem) for every problem file of the collection, sorted."""
    return [
        (d.name, p.stem)
        for d in sorted(x for x in IPC.iterdir() if (x / "domain.pddl").is_file())
        for p in sorted(d.glob("p*.pddl"))
    ]


CASES = collection()
IDS = [f"{d}/{p}" for d, p in CASES]
# the edit loop (`-m "not slow"`) runs these six; the full suite every problem
LOOP_CASES = slow_unless(CASES, [("blocks-derived", "p01"), ("briefcase", "p01"), ("lenient-flags", "p01"),
                                 ("lights-exists", "p01"), ("miconic-adl", "p01"), ("sections-order", "p01")])


def paths(domain: str, problem: str) -> tuple[Path, Path]:
    return IPC / domain / "domain.pddl", IPC / domain / f"{problem}.pddl"


_WORK = Path(tempfile.mkdtemp(prefix="fss-ipc-fd-"))  # FD's SAS+ files, removed at exit
atexit.register(shutil.rmtree, _WORK, ignore_errors=True)


@functools.cache
def sas(domain: str, problem: str) -> fd_oracle.SasTask:
    return fd_oracle.translate(*paths(domain, problem), _WORK / domain / problem)


@functools.cache
def sas_states(domain: str, problem: str) -> np.ndarray:
    return fd_oracle.reachable(sas(domain, problem), max_states=MAX_STATES)


@functools.cache
def task(domain: str, problem: str):
    from fss_sat import load_task

    return load_task(*paths(domain, problem))


@functools.cache
def space(domain: str, problem: str):
    from fss_sat import StateSpace

    return StateSpace.build(task(domain, problem), max_states=MAX_STATES)


@functools.cache
def default_encoding(domain: str, problem: str):
    from fss_sat.encode import compile_task

    return compile_task(task(domain, problem))


# ---------------------------------------------------------------- the collection itself


def test_the_collection_is_broad():
    domains = sorted({d for d, _ in CASES})
    assert len(domains) >= 25, domains
    for d in domains:
        assert (IPC / d / "p01.pddl").is_file(), f"{d} has no p01.pddl"
    kinds = {d: fd_oracle.pddl_features(paths(d, "p01")[0].read_text(), paths(d, "p01")[1].read_text()) for d in domains}
    adl = [d for d, k in kinds.items() if k["class"] == "ADL"]
    assert len(adl) >= 5, adl
    used = {u for k in kinds.values() for u in k["used"]}
    for feature in ("forall-eff", "when", "exists", "or", "imply", "derived", "either", "constants", "=", "neg-pre",
                    "untyped", "digit-names", "domain-sections-out-of-order", "no-requirements-section"):
        assert feature in used, f"no domain uses {feature}"
    assert any(k["undeclared"] for k in kinds.values()), "no domain with missing requirement flags"


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", LOOP_CASES, ids=IDS)
def test_fast_downward_accepts_the_files(domain, problem):
    s = sas(domain, problem)
    assert not s.trivial, f"FD simplified {domain}/{problem} to a trivial task:\n{s.stdout[-800:]}"
    n = len(sas_states(domain, problem))
    assert 10 <= n <= 20_000, f"{domain}/{problem}: {n} reachable SAS+ states, outside 10..20,000"


# ---------------------------------------------------------------- fss_sat against the oracles


@pytest.mark.parametrize("domain,problem", LOOP_CASES, ids=IDS)
def test_load_task_loads(domain, problem):
    t = task(domain, problem)
    assert t.n_features > 0 and len(t.actions) > 0
    assert t.domain_path.endswith("domain.pddl") and t.problem_path.endswith(f"{problem}.pddl")


@pytest.mark.parametrize("domain,problem", LOOP_CASES, ids=IDS)
def test_every_reachable_state_satisfies_the_hard_clauses(domain, problem):
    t = task(domain, problem)
    enc = default_encoding(domain, problem)
    M = space(domain, problem).bit_matrix()
    with Solver(name="m22", bootstrap_with=[list(c) for c in enc.clauses]) as s:
        for row in M:
            assert s.solve(assumptions=[i + 1 if v else -(i + 1) for i, v in enumerate(row.tolist())]), (
                f"reachable state violates the CNF: {t.atoms_from_bits(row)}"
            )
    sample = [set(t.atoms_from_bits(row)) for row in M[:: max(1, len(M) // 200)]]
    for c in enc.constraints:
        for true in sample:
            assert c.holds(true), (c.rule, c.source, sorted(true))


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", LOOP_CASES, ids=IDS)
def test_fast_downward_mutex_pairs_are_unsatisfiable_under_ours(domain, problem):
    t = task(domain, problem)
    enc = default_encoding(domain, problem)
    pairs = [(a, b) for a, b in fd_oracle.mutex_pairs(fd_oracle.fd_groups(sas(domain, problem)))
             if a in t.index and b in t.index]
    missed = fd_oracle.missed_pairs(enc, pairs)
    assert not missed, f"{len(missed)} of {len(pairs)} FD mutex pairs are jointly satisfiable, e.g. {missed[:5]}"


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", LOOP_CASES, ids=IDS)
def test_bfs_equals_fast_downward_sas_bfs(domain, problem):
    s = sas(domain, problem)
    theirs = sas_states(domain, problem)
    ours = space(domain, problem)
    projected = fd_oracle.project(s, task(domain, problem), ours.bit_matrix())
    a = {r.tobytes() for r in projected}
    b = {r[s.state_vars].tobytes() for r in theirs}
    assert len(ours) == len(theirs), f"BFS {len(ours)} states, FD's SAS+ task {len(theirs)}"
    assert len(a) == len(ours), "two of our states project to one SAS+ state"
    assert a == b, f"{len(a - b)} of our states are not SAS+ states, {len(b - a)} SAS+ states are missing"


def model_count(enc, at_least: int) -> tuple[int, bool]:
    """(count, exact) of the feature-projected models: exact on the compiled decision diagram,
    else enumerated by blocking clauses up to `at_least` (then `count >= at_least`)."""
    from fss_sat.compiled import compile_encoding, count_models
    from fss_sat.compiled.compile import CompileConfig
    from fss_sat.errors import SolverError
    from fss_sat.models import enumerate_count

    try:
        circuit = compile_encoding(enc, config=CompileConfig(max_nodes=400_000, max_seconds=2.0))
        return int(count_models(circuit)), True
    except SolverError:
        n, capped = enumerate_count(enc, cap=at_least)
        return n, not capped


@pytest.mark.parametrize("domain,problem", LOOP_CASES, ids=IDS)
def test_model_count_of_the_lifted_rules_is_reported(domain, problem, record_property):
    from fss_sat.encode import compile_task

    t = task(domain, problem)
    n = len(space(domain, problem))
    enc = compile_task(t, rules="static,invariants,cycles")
    count, exact = model_count(enc, n)
    ratio = f"{count / n:.3g}x" if exact else "n/a"
    print(f"\n{domain}/{problem}: reachable {n}, models(static,invariants,cycles) "
          f"{count if exact else f'>={count}'} ({ratio}), features {t.n_features}, clauses {len(enc.clauses)}")
    record_property("reachable", n)
    record_property("models", count if exact else f">={count}")
    assert count >= n
