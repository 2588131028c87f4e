"""The relaxed-reachability grounder (`fss_sat.domain.ground`) against the cross-product one.

Oracle: the ground actions of the current `Task` (cross product with static pruning) whose
positive preconditions are reachable in the delete relaxation, by a fixpoint over
`task.actions` written here (rounds over all actions, a conditional effect firing once its
action and its positive condition are reached). For conjunctive tasks (one schema per action,
no hidden parameters, no derived predicates) the grounder's reached bindings must be exactly
those actions, in order; for ADL tasks they must cover them, and instantiating the bindings the
way load.py does (`_instantiate`, `assemble`, then `relaxed_prune`) must give exactly the
oracle's ground actions, byte for byte and in order.
"""

from __future__ import annotations

import importlib.util
import itertools
import json
import os
import random
import re
import subprocess
import sys
import warnings
from pathlib import Path
from unittest import mock

import pytest
from conftest import DATA, ROOT, loop_problems, problem_paths, shipped_problems, task

from fss_sat import load_task
from fss_sat.domain import GroundAction, Task
from fss_sat.domain import ground_schemas as L
from fss_sat.domain.ground import relaxed_exploration
from fss_sat.domain.relaxation import relaxed_prune
from fss_sat.errors import FssSatError

# ---------------------------------------------------------------- oracle and wiring


def _oracle(actions: tuple[GroundAction, ...], init) -> tuple[list[GroundAction], set[int]]:
    """Relaxed-reachable ground actions (in order) and atoms: rounds until nothing changes."""
    reached = set(init)
    fired = [False] * len(actions)
    changed = True
    while changed:
        changed = False
        for k, a in enumerate(actions):
            if not fired[k] and reached.issuperset(a.pre_pos):
                fired[k] = changed = True
            if fired[k]:
                new = set(a.add).union(*(e.add for e in a.cond if reached.issuperset(e.pos))) - reached
                if new:
                    reached |= new
                    changed = True
    return [a for a, f in zip(actions, fired) if f], reached


def _inputs(t: Task) -> tuple:
    pred_map = {p.name: p for p in t.predicates}
    return t.schemas, t.objects, t.object_types, t.types, pred_map, [t.atoms[i] for i in t.init], t.static_atoms


def _conjunctive(t: Task) -> bool:
    return (
        len({s.name for s in t.schemas}) == len(t.schemas)
        and not any(s.n_hidden for s in t.schemas)
        and not any(p.derived for p in t.predicates)
    )


def _check(t: Task) -> None:
    """Reached bindings equal (conjunctive) or cover (ADL) the oracle's ground actions."""
    r = relaxed_exploration(*_inputs(t), None)
    acts, atoms = _oracle(t.actions, t.init)
    expected = [(a.name, a.args) for a in acts]
    got = [(s.name, b[: len(b) - s.n_hidden]) for s, bs in zip(t.schemas, r.reached) for b in bs]
    assert len(r.bindings) == len(r.reached) == len(t.schemas)
    if _conjunctive(t):
        assert got == expected, t.name
        assert r.bindings == r.reached
        assert r.atoms == tuple(t.atoms[i] for i in sorted(atoms)), t.name
    else:
        assert set(expected) <= set(got), t.name
        assert {t.atoms[i] for i in atoms} <= set(r.atoms), t.name
    for bs, rs in zip(r.bindings, r.reached):
        assert set(rs) <= set(bs) and list(bs) == sorted(bs, key=lambda b: [t.objects.index(o) for o in b])


def _check_wired(domain, problem) -> tuple[Task, Task]:
    """`load_task` with every type-consistent binding (the cross product, the oracle's input)
    and by default (relaxed grounding, wired): the default's ground actions must be exactly the
    relaxed-reachable ones of the cross product, in order."""
    full = load_task(domain, problem, reachable_only=False)
    t = load_task(domain, problem)
    assert t.actions == tuple(_oracle(full.actions, full.init)[0]), t.name
    assert (t.atoms, t.init, t.static_atoms, t.goal) == (full.atoms, full.init, full.static_atoms, full.goal)
    return full, t


# ---------------------------------------------------------------- shipped and test data


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem", loop_problems(shipped_problems()))
def test_shipped_problems(domain, problem):
    full, wired = _check_wired(*problem_paths(domain, problem))
    _check(full)
    assert wired.actions == task(domain, problem).actions


def _data_pairs() -> list[tuple[Path, Path]]:
    """(domain, problem) files under tests/data in one folder whose domain names match."""

    def name(text: str, key: str) -> str | None:
        m = re.search(rf"\(\s*{key}\s+([^\s()]+)", text, re.I)
        return m.group(1).lower() if m else None

    out = []
    ipc_dev = DATA / "ipc_dev"  # the IPC problems: test_ipc_dev.py (their cross products are huge)
    for folder in sorted({p.parent for p in DATA.rglob("*.pddl")} - {p.parent for p in ipc_dev.rglob("*.pddl")}):
        texts = {p: p.read_text(errors="replace") for p in sorted(folder.glob("*.pddl"))}
        domains = {p: name(x, "domain") for p, x in texts.items() if re.search(r"\(\s*define\s*\(\s*domain", x, re.I)}
        for p, x in texts.items():
            if re.search(r"\(\s*define\s*\(\s*problem", x, re.I):
                out += [(d, p) for d, n in domains.items() if n is not None and n == name(x, ":domain")]
    return out


@pytest.mark.slow
@pytest.mark.oracle
def test_every_loadable_problem_under_tests_data():
    checked = adl = 0
    for d, p in _data_pairs():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                t, _ = _check_wired(d, p)
            except FssSatError:
                continue  # bad_* and unsupported_* files are refused by the loader by design
            _check(t)
        checked += 1
        adl += not _conjunctive(t)
    assert checked >= 20 and adl >= 1, (checked, adl)


# ---------------------------------------------------------------- random tasks


def _random_pddl(rng: random.Random, adl: bool) -> tuple[str, str]:
    """A small random domain and problem: types, constants, statics, (in)equalities, negative
    literals, variables repeated in an atom or only typed; with `adl`, also `or`, `exists`,
    `imply`, `forall`/`when` effects and a `:derived` predicate."""
    hier = rng.random() < 0.4
    types = ["ta", "tb", "tc"] if hier else (["ta", "tb"] if rng.random() < 0.5 else ["ta"])

    def sub(t: str, anc: str) -> bool:
        return t == anc or (hier and anc == "tc")

    objs = {t: [f"{t}{i}" for i in range(rng.randint(1, 3))] for t in types}
    consts = {"ka": types[0]} if rng.random() < 0.3 else {}
    arities = [rng.choice([0, 1, 1, 2, 2, 2, 3]) for _ in range(rng.randint(2, 5))]
    preds = [(f"p{i}", [rng.choice(types) for _ in range(n)]) for i, n in enumerate(arities)]
    derived = [("d0", [rng.choice(types) for _ in range(rng.randint(0, 1))])] if adl and rng.random() < 0.4 else []
    effect_preds = preds[: max(1, len(preds) - 1)]  # the last predicate is often static

    def atom(scope, pool_preds, strict: bool):
        p, ts = rng.choice(pool_preds)
        args = []
        for t in ts:
            fits = (lambda vt, t=t: sub(vt, t)) if strict else (lambda vt, t=t: sub(vt, t) or sub(t, vt))
            pool = [v for v, vt in scope if fits(vt)] + [k for k, kt in consts.items() if fits(kt)]
            if not pool:
                return None
            args.append(rng.choice(pool))
        return f"({' '.join([p, *args])})"

    def lit(scope, pool_preds=None):
        a = atom(scope, pool_preds or preds + derived, strict=False)
        return a if a is None or rng.random() < 0.7 else f"(not {a})"

    def formula(scope, depth: int) -> str | None:
        r = rng.random()
        if adl and depth < 2 and r < 0.15:
            parts = [f for f in (formula(scope, depth + 1) for _ in range(2)) if f]
            return f"(or {' '.join(parts)})" if parts else None
        if adl and depth < 2 and r < 0.25:
            t = rng.choice(types)
            z = f"?z{depth}{rng.randint(0, 9)}"
            inner = formula([*scope, (z, t)], depth + 1)
            return f"(exists ({z} - {t}) {inner})" if inner else None
        if adl and depth < 2 and r < 0.3:
            a, b = formula(scope, depth + 1), formula(scope, depth + 1)
            return f"(imply {a} {b})" if a and b else None
        return lit(scope)

    actions = []
    for n in range(rng.randint(1, 4)):
        params = [(f"?v{j}", rng.choice(types)) for j in range(rng.randint(0, 3))]
        pre = [f for f in (formula(params, 0) for _ in range(rng.randint(0, 3))) if f]
        if len(params) >= 2 and rng.random() < 0.4:
            (a, ta), (b, tb) = rng.sample(params, 2)
            if sub(ta, tb) or sub(tb, ta):
                pre.append(f"(not (= {a} {b}))" if rng.random() < 0.8 else f"(= {a} {b})")
        if params and rng.random() < 0.2:
            v, t = params[0]
            for p, ts in preds:
                if len(ts) == 2 and all(sub(t, x) for x in ts):
                    pre.append(f"({p} {v} {v})")  # a variable repeated in one atom
                    break
        eff = [a for a in (atom(params, effect_preds, True) for _ in range(rng.randint(0, 2))) if a]
        eff += [f"(not {a})" for a in (atom(params, effect_preds, True) for _ in range(rng.randint(0, 2))) if a]
        eff += [f"(not {a})" for a in pre if re.fullmatch(r"\(p\d[^()]*\)", a) and rng.random() < 0.5]
        if adl:
            for _ in range(rng.randint(0, 2)):
                t = rng.choice(types)
                scope = [*params, ("?w", t)] if rng.random() < 0.6 else params
                cond = formula(scope, 1) or "(and)"
                body = atom(scope, effect_preds, True)
                if body is None:
                    continue
                body = body if rng.random() < 0.75 else f"(not {body})"
                when = f"(when {cond} {body})"
                eff.append(f"(forall (?w - {t}) {when})" if len(scope) > len(params) else when)
        if eff:
            ps = " ".join(f"{v} - {t}" for v, t in params)
            body = f":precondition (and {' '.join(pre)}) :effect (and {' '.join(eff)})"
            actions.append(f"(:action a{n} :parameters ({ps}) {body})")
    if not actions:
        actions.append("(:action noop :parameters () :precondition (and) :effect (and))")
    decl = "ta tb - tc tc" if hier else " ".join(types)
    cdecl = f"(:constants {' '.join(f'{k} - {t}' for k, t in consts.items())})" if consts else ""
    pdecl = " ".join(
        "(" + " ".join([p, *(f"?a{j} - {t}" for j, t in enumerate(ts))]) + ")" for p, ts in preds + derived
    )
    rules = ""
    for p, ts in derived:
        head = [(f"?h{j}", t) for j, t in enumerate(ts)]
        body = " ".join(f for f in (formula(head, 0), formula(head, 1)) if f) or "(and)"
        rec = " ".join(v for v, _ in head)
        recursive = f"(or (and {body}) (and ({p} {rec})))" if rng.random() < 0.3 else f"(and {body})"
        rules += f"(:derived ({p} {' '.join(f'{v} - {t}' for v, t in head)}) {recursive})"
    reqs = ":adl :derived-predicates" if adl else ":strips :typing :negative-preconditions :equality"
    domain = f"""(define (domain r) (:requirements {reqs} :typing)
      (:types {decl}) {cdecl} (:predicates {pdecl}) {rules} {' '.join(actions)})"""
    every = {**{o: t for t, os in objs.items() for o in os}, **consts}
    ground = [
        f"({' '.join([p, *combo])})"
        for p, ts in preds
        for combo in itertools.product(*[[o for o, ot in every.items() if sub(ot, t)] for t in ts])
    ]
    odecl = " ".join(f"{o} - {t}" for t, os in objs.items() for o in os)
    init = " ".join(g for g in ground if rng.random() < 0.3)
    return domain, f"(define (problem q) (:domain r) (:objects {odecl}) (:init {init}) (:goal (and)))"


@pytest.mark.slow
@pytest.mark.oracle
@pytest.mark.parametrize("adl", [False, True])
def test_random_tasks(adl):
    rng = random.Random(15 + adl)
    checked = interesting = 0
    for _ in range(150):
        domain, problem = _random_pddl(rng, adl)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t, _ = _check_wired(domain, problem)
                _check(t)
        except FssSatError:
            continue  # the generator may write PDDL the loader refuses
        checked += 1
        interesting += 0 < len(_oracle(t.actions, t.init)[0]) < len(t.actions) or not _conjunctive(t)
    assert checked >= 100 and interesting >= 20, (checked, interesting)


@pytest.mark.oracle
def test_benchmark_generators():
    spec = importlib.util.spec_from_file_location("bench_grounding", ROOT / "benchmarks" / "bench_grounding.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    for _, make in bench.problems(quick=True):
        t, _ = _check_wired(*make())
        _check(t)
        assert [(a.name, a.args) for a in _oracle(t.actions, t.init)[0]] == bench.reachable_actions(t)


# ---------------------------------------------------------------- semantics and determinism


def _tiny(domain_body: str, objects: str, init: str) -> Task:
    domain = f"(define (domain d) (:requirements :adl :typing) (:types a b) {domain_body})"
    return load_task(domain, f"(define (problem p) (:domain d) (:objects {objects}) (:init {init}) (:goal (and)))")


@pytest.mark.oracle
def test_semantics_on_small_cases():
    t = _tiny(
        """(:constants b1 - b)
        (:predicates (p ?x - a) (q ?x - a ?y - a) (s ?x - a) (r ?y - b) (t ?y - b) (done))
        (:action pq :parameters (?x ?y - a) :precondition (and (p ?x) (not (p ?y)) (not (s ?y)))
          :effect (and (q ?x ?y)))
        (:action free :parameters (?y - b) :precondition (and (not (r ?y)) (not (t ?y))) :effect (done))
        (:action fire :parameters (?x - a) :precondition (and (q ?x ?x)) :effect (r b1))
        (:action make :parameters () :precondition (done)
          :effect (forall (?x - a) (when (s ?x) (p ?x))))""",
        "a1 a2 a3 - a b2 - b",
        "(p a1) (s a3) (t b2)",
    )
    r = relaxed_exploration(*_inputs(t), ())
    reached = dict(zip((s.name for s in t.schemas), r.reached))
    # `not p(y)` never blocks (p is fluent), but x = y makes it contradict p(x); s is static
    assert reached["pq"] == (("a1", "a2"), ("a3", "a1"), ("a3", "a2"))
    assert reached["free"] == (("b1",),)  # not r(y) never blocks, not t(y) is decided (static)
    assert reached["fire"] == ()  # q(x,x) needs p(x) and not p(x)
    assert reached["make"] == ((),)  # its conditional effect reaches p(a3)
    assert [str(a) for a in r.atoms] == ["p(a1)", "p(a3)", "q(a1,a2)", "q(a3,a1)", "q(a3,a2)", "done()"]
    _check(t)


@pytest.mark.oracle
def test_relaxed_prune_matches_the_oracle_and_keeps_order():
    t = task("hanoi", "p05")
    assert relaxed_prune(t.actions, t.init) == tuple(_oracle(t.actions, t.init)[0])
    assert relaxed_prune((), ()) == ()


def _fingerprint() -> str:
    out = []
    for d, p in [("hanoi", "p05"), ("blocksworld", "p04")]:
        out.append(relaxed_exploration(*_inputs(task(d, p))))
    adl = DATA / "ipc" / "miconic-adl"
    out.append(relaxed_exploration(*_inputs(load_task(adl / "domain.pddl", adl / "p01.pddl")), None))
    return json.dumps([[r.bindings, r.reached, [str(a) for a in r.atoms]] for r in out])


@pytest.mark.slow
def test_deterministic_across_runs_and_hash_seeds():
    assert _fingerprint() == _fingerprint()
    code = "import sys; sys.path.insert(0, 'tests'); from test_grounder import _fingerprint; print(_fingerprint())"
    runs = {
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True,
                       env={**os.environ, "PYTHONHASHSEED": seed}).stdout
        for seed in ("1", "2")
    }
    assert runs == {_fingerprint() + "\n"}


# ---------------------------------------------------------------- arithmetic grounding of simple schemas


def _both_paths(domain, problem) -> tuple[Task, Task]:
    """`load_task` with simple schemas ground by `indexer` (the default above
    `ARITHMETIC_MIN_ROWS` bindings, forced here for all) and by the generic
    `Instance` path, both ways of grounding (relaxed and cross product)."""
    out = []
    for reachable_only in (True, False):
        with mock.patch.object(L, "ARITHMETIC_MIN_ROWS", 0):  # every simple schema by arithmetic
            fast = load_task(domain, problem, reachable_only=reachable_only)
        with mock.patch.object(L, "ARITHMETIC", False):
            slow = load_task(domain, problem, reachable_only=reachable_only)
        assert fast.actions == slow.actions, fast.name
        out.append(fast)
    return out[0], out[1]


@pytest.mark.slow
def test_arithmetic_grounding_equals_the_generic_path():
    checked = simple = 0
    pairs = [problem_paths(d, p) for d, p in shipped_problems()] + _data_pairs()
    for d, p in pairs:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                t, _ = _both_paths(d, p)
            except FssSatError:
                continue
        checked += 1
        simple += any(not s.cond_effects and not s.n_hidden for s in t.schemas)
    rng = random.Random(7)
    for adl in (False, True):
        for _ in range(40):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    _both_paths(*_random_pddl(rng, adl))
                except FssSatError:
                    continue
            checked += 1
    assert checked >= 80 and simple >= 30, (checked, simple)


def test_feature_indexer_matches_the_feature_order():
    import numpy as np

    from fss_sat.domain.indexer import FeatureIndexer
    from fss_sat.domain.model import LiftedAtom

    for d, p in [("hanoi", "p05"), ("tables", "p03")]:
        t = task(d, p)
        ix = FeatureIndexer(t.predicates, t.objects, t.objects_of)
        assert ix.n_features == t.n_features
        for pred in dict.fromkeys(a.predicate for a in t.atoms):
            rows = [i for i, a in enumerate(t.atoms) if a.predicate == pred]
            arity = len(t.atoms[rows[0]].args)
            ids = np.array([[t.objects.index(o) for o in t.atoms[i].args] for i in rows], dtype=np.int64)
            lifted = LiftedAtom(pred, tuple(f"?v{j}" for j in range(arity)))
            got = ix.indices(lifted, {f"?v{j}": j for j in range(arity)}, ids.reshape(len(rows), arity))
            assert got.tolist() == rows
        # an object of the wrong type is not type-consistent: -1
        pred = next(p for p in t.predicates if p.fluent and p.arity)
        wrong = [i for i, o in enumerate(t.objects) if o not in t.objects_of(pred.params[0][1])]
        if wrong:
            lifted = LiftedAtom(pred.name, tuple(f"?v{j}" for j in range(pred.arity)))
            row = np.array([[wrong[0]] * pred.arity], dtype=np.int64)
            assert ix.indices(lifted, {f"?v{j}": j for j in range(pred.arity)}, row).tolist() == [-1]
