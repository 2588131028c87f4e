"""The IPC development set (tests/data/ipc_dev, a verbatim copy of 63 problems of the Fast
Downward benchmark collection, one row each of its MANIFEST.tsv) against Fast Downward.

For every problem (ids `dir/problem`, the problem file without `.pddl`):

0. Fast Downward's translator accepts the files and does not reduce them to a trivial task;
a. `load_task` loads the problem and `compile_task` compiles it with the default rules (what
   `fss-sat compile` runs);
b. every pair of atoms FD declares mutex (its finite-domain variables and mutex groups) that are
   both fss_sat features is unsatisfiable together with the hard clauses;
c. soundness: every state that seeded random walks of FD's own SAS+ task visit (conditional
   effects and layered axioms evaluated, `fd_oracle.random_walk`), read as an fss_sat state,
   satisfies every hard clause; the walks start from FD's initial state, which must be ours;
d. action costs: each ground action FD also has costs what FD's operator of the same name costs,
   and `task.cost_metric` is FD's metric.

These are real users' files (action costs, numeric fluents, `object` as a type, ADL compiled to
axioms): a failure here is either work still to do in fss_sat or a bug, never a reason to skip.
Every FD translation runs once per session (cached); its files go to a temporary folder
removed at exit. Marked `ipc` and `slow`, and `oracle` where FD runs: FD alone takes about
2.5 minutes over the whole set.
"""

from __future__ import annotations

import atexit
import csv
import functools
import shutil
import tempfile
import warnings
from pathlib import Path

import fd_oracle
import numpy as np
import pytest
from conftest import DATA, slow_unless
from pysat.solvers import Solver

IPC_DEV = DATA / "ipc_dev"
MANIFEST = IPC_DEV / "MANIFEST.tsv"

# random walks of FD's SAS+ task per problem (test c): a few seconds at most on the largest
N_WALKS, WALK_LENGTH, SEED = 20, 50, 0

pytestmark = pytest.mark.ipc  # and `slow`: every per-problem case but the two of LOOP_CASES


def manifest() -> list[tuple[str, str, str]]:
    """(dir, problem file, domain file) for every row of MANIFEST.tsv, in file order."""
    with MANIFEST.open(newline="") as f:
        return [(r["dir"], r["problem"], r["domain"]) for r in csv.DictReader(f, delimiter="\t")]


ROWS = manifest()
CASES = [(d, p) for d, p, _ in ROWS]
IDS = [f"{d}/{Path(p).stem}" for d, p in CASES]
# the edit loop (`-m "not slow"`) runs two small problems (STRIPS, ADL); the full suite all 63
LOOP_CASES = slow_unless(CASES, [("gripper", "prob01.pddl"), ("nurikabe-opt18-adl", "p01.pddl")])
_DOMAIN = {(d, p): dom for d, p, dom in ROWS}


def paths(d: str, problem: str) -> tuple[Path, Path]:
    return IPC_DEV / d / _DOMAIN[d, problem], IPC_DEV / d / problem


_WORK = Path(tempfile.mkdtemp(prefix="fss-ipc-dev-fd-"))  # FD's SAS+ files, removed at exit
atexit.register(shutil.rmtree, _WORK, ignore_errors=True)


def _translate(d: str, problem: str) -> fd_oracle.SasTask:
    return fd_oracle.translate(*paths(d, problem), _WORK / d / Path(problem).stem)


_AHEAD: dict = {}  # (dir, problem) -> Future of `_translate`, filled by `translate_ahead`


def translate_ahead(cases) -> None:
    """Start FD's translations of `cases`, in order, one at a time on a background thread (the
    translator runs in its own process): tests/conftest.py calls this once the session is
    collected, so on a machine with a free core the translations run while the tests before
    this module do (at nice 10, so they take no time from a test that could use the core).
    `sas` waits for its case's translation; an error is raised in that test."""
    import os
    import sys
    import threading
    from concurrent.futures import Future

    todo = [c for c in dict.fromkeys(cases) if c not in _AHEAD]
    _AHEAD.update((c, Future()) for c in todo)

    def work() -> None:
        if sys.platform.startswith("linux"):  # this thread, and the translators it forks, yield to the tests
            try:
                os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 10)
            except OSError:
                pass
        for c in todo:
            fut = _AHEAD[c]
            if fut.set_running_or_notify_cancel():
                try:
                    fut.set_result(_translate(*c))
                except BaseException as e:  # noqa: BLE001  (re-raised by `sas` in the test that needs it)
                    fut.set_exception(e)

    if todo:
        threading.Thread(target=work, name="fd-translate-ahead", daemon=True).start()


@functools.cache
def sas(d: str, problem: str) -> fd_oracle.SasTask:
    """FD's SAS+ task, every variable kept (`--keep-unimportant-variables`)."""
    ahead = _AHEAD.get((d, problem))
    return ahead.result() if ahead is not None else _translate(d, problem)


@functools.cache
def walk(d: str, problem: str) -> np.ndarray:
    return fd_oracle.random_walk(sas(d, problem), N_WALKS, WALK_LENGTH, SEED)


@functools.cache
def task(d: str, problem: str):
    from fss_sat import load_task
    from fss_sat.errors import PddlWarning

    with warnings.catch_warnings():  # lenient readings warn once per file (tests/test_pddl_lenient.py)
        warnings.simplefilter("ignore", PddlWarning)
        return load_task(*paths(d, problem))


@functools.cache
def encoding(d: str, problem: str):
    from fss_sat import compile_task

    return compile_task(task(d, problem))  # the default rules, as `fss-sat compile`


def action_key(a) -> str:
    """An fss_sat ground action named as FD names its operators: `name arg1 arg2`."""
    return " ".join((a.name, *a.args))


# ---------------------------------------------------------------- the set itself


def test_the_manifest_names_existing_files():
    assert len(ROWS) == 63, len(ROWS)
    assert len(set(CASES)) == len(CASES), "a problem is listed twice"
    assert len({d for d, _ in CASES}) >= 35
    for d, p in CASES:
        for f in paths(d, p):
            assert f.is_file(), f"MANIFEST.tsv names {f.relative_to(IPC_DEV)}, which is missing"


@pytest.mark.oracle
@pytest.mark.parametrize("d,problem", LOOP_CASES, ids=IDS)
def test_fast_downward_translates(d, problem):
    s = sas(d, problem)
    assert not s.trivial, f"FD simplified {d}/{problem} to a trivial task:\n{s.stdout[-800:]}"
    assert s.operators, f"FD's task for {d}/{problem} has no operators"


# ---------------------------------------------------------------- a. loads and compiles


@pytest.mark.parametrize("d,problem", LOOP_CASES, ids=IDS)
def test_loads_and_compiles(d, problem):
    t = task(d, problem)
    assert t.n_features > 0 and len(t.actions) > 0, (t.n_features, len(t.actions))
    enc = encoding(d, problem)
    assert enc.n_features == t.n_features


# ---------------------------------------------------------------- b. FD's mutex pairs


@pytest.mark.oracle
@pytest.mark.parametrize("d,problem", LOOP_CASES, ids=IDS)
def test_fast_downward_mutex_pairs_are_unsatisfiable(d, problem):
    t = task(d, problem)
    enc = encoding(d, problem)
    pairs = [(a, b) for a, b in fd_oracle.mutex_pairs(fd_oracle.fd_groups(sas(d, problem)))
             if a in t.index and b in t.index]
    missed = fd_oracle.missed_pairs(enc, pairs)
    assert not missed, f"{len(missed)} of {len(pairs)} FD mutex pairs are jointly satisfiable, e.g. {missed[:5]}"


# ---------------------------------------------------------------- c. soundness on FD's states


@pytest.mark.oracle
@pytest.mark.parametrize("d,problem", LOOP_CASES, ids=IDS)
def test_states_of_fast_downward_random_walks_satisfy_the_hard_clauses(d, problem):
    t = task(d, problem)
    enc = encoding(d, problem)
    s = sas(d, problem)
    bits = fd_oracle.to_features(s, t, walk(d, problem))
    ours = np.zeros(t.n_features, dtype=bool)
    ours[list(t.init)] = True
    diff = [f"{'+' if bits[0, i] else '-'}{t.features[i]}" for i in np.flatnonzero(bits[0] != ours)]
    assert not diff, f"FD's initial state differs from ours (+ FD only, - ours only): {diff[:10]}"
    states = np.unique(bits, axis=0)
    var = [enc.var(f) for f in t.features]
    with Solver(name="m22", bootstrap_with=[list(c) for c in enc.clauses]) as solver:
        for row in states:
            if solver.solve(assumptions=[v if x else -v for v, x in zip(var, row.tolist())]):
                continue
            true = {t.features[i] for i in np.flatnonzero(row)}
            broken = [(c.rule, str(c.source)) for c in enc.constraints if not c.holds(true)]
            pytest.fail(f"a state FD reaches violates the hard clauses ({len(states)} states checked); "
                        f"violated: {broken[:5]}; state: {sorted(true)}")


# ---------------------------------------------------------------- d. action costs


@pytest.mark.oracle
@pytest.mark.parametrize("d,problem", LOOP_CASES, ids=IDS)
def test_action_costs_equal_fast_downward_operator_costs(d, problem):
    t = task(d, problem)
    s = sas(d, problem)
    assert isinstance(t.cost_metric, bool), type(t.cost_metric)
    assert t.cost_metric == s.metric, f"cost_metric {t.cost_metric}, FD's metric {s.metric}"
    bad_type = [(str(a), a.cost) for a in t.actions if type(a.cost) is not int]
    assert not bad_type, f"costs that are not int: {bad_type[:5]}"
    ours: dict[str, set[int]] = {}
    for a in t.actions:
        ours.setdefault(action_key(a), set()).add(a.cost)
    theirs: dict[str, set[int]] = {}
    for o in s.operators:
        theirs.setdefault(o.key, set()).add(o.cost)
    common = sorted(ours.keys() & theirs.keys())
    if theirs:
        assert common, (f"no ground action in common with FD's {len(theirs)} operators: "
                        f"ours e.g. {sorted(ours)[:3]}, FD's e.g. {sorted(theirs)[:3]}")
    wrong = [(n, sorted(ours[n]), sorted(theirs[n])) for n in common if ours[n] != theirs[n]]
    assert not wrong, f"{len(wrong)} of {len(common)} shared actions cost other than FD's (ours, FD's): {wrong[:5]}"
