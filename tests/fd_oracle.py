"""Fast Downward's translator as a test oracle (GPL, run as a subprocess, never imported).

- `translate(domain, problem, workdir)`: run `python -m fast_downward.translate` and parse its
  SAS+ output into a `SasTask` (variables, mutex groups, initial state, operators, axioms).
- `fd_groups(sas)` / `_fd_groups(dpath, ppath, tmp)`: FD's mutex groups as lists of our atom
  names (every finite-domain variable is a group, plus every `begin_mutex_group`).
- `mutex_pairs(groups)`: the atom pairs those groups declare mutex.
- `reachable(sas)`: a breadth-first search of the SAS+ task itself (conditional effects and
  layered axioms included), vectorised over the frontier.
- `random_walk(sas, n_walks, length, seed)`: the states that seeded random walks of the SAS+ task
  visit (the same successor generation as `reachable`), for tasks too big to search.
- `project(sas, task, bits)`: fss_sat states (a bool `S x F` matrix) as SAS+ states, to compare
  the two state spaces state by state; `to_features(sas, task, rows)` goes the other way.
- `missed_pairs(enc, pairs)`: the atom pairs an fss_sat `Encoding`'s hard clauses do not forbid.
- Operator costs (`SasOperator.cost`, the last line of each `begin_operator` block) and whether
  the task has a cost metric (`SasTask.metric`, the `begin_metric` block).
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


class TranslateError(AssertionError):
    """FD's translator exited with a non-zero status (the message holds its stderr)."""


@dataclass
class SasVariable:
    name: str
    axiom_layer: int  # -1: a state variable; >= 0: derived (set by axioms)
    values: list[str]  # raw value names: "Atom on(a, b)", "NegatedAtom on(a, b)", "<none of those>"

    @property
    def atoms(self) -> list[str | None]:
        """Our atom name of each value (`on(a,b)`), None for negated / none-of-those values."""
        return [_norm(v) for v in self.values]


@dataclass
class SasOperator:
    name: str
    pre: list[tuple[int, int]]  # prevail conditions and pre_post preconditions (var, val)
    effects: list[tuple[list[tuple[int, int]], int, int]]  # (conditions, var, new value)
    cost: int = 1  # FD: 1 for every operator without a metric, else the instantiated (increase (total-cost) ...)

    @property
    def key(self) -> str:
        """The ground action as `name arg1 arg2` (FD writes a zero-arity one as `name `)."""
        return " ".join(self.name.split())


@dataclass
class SasAxiom:
    conditions: list[tuple[int, int]]
    var: int
    value: int


@dataclass
class SasTask:
    variables: list[SasVariable]
    mutex_groups: list[list[tuple[int, int]]]
    init: list[int]
    goal: list[tuple[int, int]]
    operators: list[SasOperator]
    axioms: list[SasAxiom]
    metric: bool = False  # `(:metric minimize (total-cost))`: operator costs are the action costs
    stdout: str = ""
    seconds: float = 0.0
    state_vars: list[int] = field(default_factory=list)  # the non-derived variables

    def __post_init__(self) -> None:
        self.state_vars = [i for i, v in enumerate(self.variables) if v.axiom_layer < 0]

    @property
    def trivial(self) -> bool:
        """FD replaced the task by a trivially (un)solvable one (the stdout says why)."""
        return "Generating unsolvable task" in self.stdout or "Generating solvable task" in self.stdout \
            or "Simplified to empty goal" in self.stdout


def _norm(v: str) -> str | None:
    return v[5:].replace(", ", ",").replace(" ", "") if v.startswith("Atom ") else None


def run_translate(dpath: str | Path, ppath: str | Path, workdir: Path, *extra: str, timeout: float = 300) -> tuple[Path, str, float]:
    """Run FD's translator; return (SAS file, stdout, wall seconds). `TranslateError` on failure."""
    import time

    workdir.mkdir(parents=True, exist_ok=True)
    sas = workdir / "output.sas"
    if sas.exists():
        sas.unlink()
    start = time.perf_counter()
    r = subprocess.run(
        [sys.executable, "-m", "fast_downward.translate", str(Path(dpath).resolve()), str(Path(ppath).resolve()),
         "--sas-file", str(sas.resolve()), *extra],
        capture_output=True, text=True, cwd=workdir, timeout=timeout,
    )
    elapsed = time.perf_counter() - start
    if r.returncode != 0:
        raise TranslateError(f"FD translate exited {r.returncode} on {dpath} {ppath}:\n{(r.stdout + r.stderr)[-2000:]}")
    return sas, r.stdout, elapsed


def parse_sas(text: str) -> SasTask:
    lines = text.splitlines()
    pos = 0

    def nxt() -> str:
        nonlocal pos
        line = lines[pos]
        pos += 1
        return line

    def expect(tag: str) -> None:
        line = nxt()
        assert line == tag, f"SAS parse: expected {tag!r}, got {line!r} at line {pos}"

    expect("begin_version")
    nxt()
    expect("end_version")
    expect("begin_metric")
    metric = bool(int(nxt()))
    expect("end_metric")
    variables = []
    for _ in range(int(nxt())):
        expect("begin_variable")
        name = nxt()
        layer = int(nxt())
        n = int(nxt())
        values = [nxt() for _ in range(n)]
        expect("end_variable")
        variables.append(SasVariable(name, layer, values))
    groups = []
    for _ in range(int(nxt())):
        expect("begin_mutex_group")
        n = int(nxt())
        groups.append([tuple(map(int, nxt().split())) for _ in range(n)])
        expect("end_mutex_group")
    expect("begin_state")
    init = [int(nxt()) for _ in variables]
    expect("end_state")
    expect("begin_goal")
    goal = [tuple(map(int, nxt().split())) for _ in range(int(nxt()))]
    expect("end_goal")
    operators = []
    for _ in range(int(nxt())):
        expect("begin_operator")
        name = nxt()
        pre = [tuple(map(int, nxt().split())) for _ in range(int(nxt()))]
        effects = []
        for _ in range(int(nxt())):
            f = list(map(int, nxt().split()))
            nc = f[0]
            cond = [(f[1 + 2 * k], f[2 + 2 * k]) for k in range(nc)]
            var, old, new = f[1 + 2 * nc :]
            if old != -1:
                pre.append((var, old))
            effects.append((cond, var, new))
        cost = int(nxt())
        expect("end_operator")
        operators.append(SasOperator(name, pre, effects, cost))
    axioms = []
    for _ in range(int(nxt())):
        expect("begin_rule")
        cond = [tuple(map(int, nxt().split())) for _ in range(int(nxt()))]
        var, _old, new = map(int, nxt().split())
        expect("end_rule")
        axioms.append(SasAxiom(cond, var, new))
    return SasTask(variables, groups, init, goal, operators, axioms, metric)


def translate(dpath: str | Path, ppath: str | Path, workdir: Path, *, keep_unimportant: bool = True) -> SasTask:
    """FD's SAS+ task for a domain and problem. `keep_unimportant` (the default) keeps the
    variables that do not influence the goal, so the SAS+ state space is the full one."""
    extra = ("--keep-unimportant-variables",) if keep_unimportant else ()
    sas, out, secs = run_translate(dpath, ppath, workdir, *extra)
    task = parse_sas(sas.read_text())
    task.stdout, task.seconds = out, secs
    return task


# ---------------------------------------------------------------- mutex groups


def fd_groups(sas: SasTask) -> list[list[str]]:
    """Every variable's atom values as a group, then every mutex group, as our atom names
    (negated and none-of-those values dropped). Derived variables are left out."""
    groups = [[a for a in v.atoms if a] for v in sas.variables if v.axiom_layer < 0]
    for g in sas.mutex_groups:
        groups.append([a for var, val in g if (a := sas.variables[var].atoms[val])])
    return groups


def _fd_groups(dpath: str, ppath: str, tmp: Path) -> list[list[str]]:
    """FD's mutex groups with the translator's default options (tests/test_constraints.py)."""
    return fd_groups(translate(dpath, ppath, tmp, keep_unimportant=False))


def mutex_pairs(groups: list[list[str]]) -> set[tuple[str, str]]:
    """Distinct atom pairs (sorted) that some group declares mutually exclusive."""
    out = set()
    for g in groups:
        u = sorted(set(g))
        for i, a in enumerate(u):
            for b in u[i + 1 :]:
                out.add((a, b))
    return out


# ---------------------------------------------------------------- SAS+ search


class _Compiled:
    def __init__(self, sas: SasTask) -> None:
        def arr(pairs):
            return (np.array([v for v, _ in pairs], dtype=np.int64), np.array([x for _, x in pairs], dtype=np.int16))

        self.ops = [(arr(o.pre), [(arr(c), var, new) for c, var, new in o.effects]) for o in sas.operators]
        layers = sorted({v.axiom_layer for v in sas.variables if v.axiom_layer >= 0})
        self.layers = [
            [(arr(a.conditions), a.var, a.value) for a in sas.axioms if sas.variables[a.var].axiom_layer == layer]
            for layer in layers
        ]
        self.derived = np.array([i for i, v in enumerate(sas.variables) if v.axiom_layer >= 0], dtype=np.int64)
        self.defaults = np.array([sas.init[i] for i in self.derived], dtype=np.int16)
        self.state_vars = np.array(sas.state_vars, dtype=np.int64)


def _holds(rows: np.ndarray, cond) -> np.ndarray:
    vars_, vals = cond
    if not len(vars_):
        return np.ones(rows.shape[0], dtype=bool)
    return (rows[:, vars_] == vals).all(axis=1)


def _axioms(c: _Compiled, rows: np.ndarray) -> None:
    """Evaluate the derived variables in place: defaults, then each layer to its fixpoint."""
    if not len(c.derived):
        return
    rows[:, c.derived] = c.defaults
    for rules in c.layers:
        changed = True
        while changed:
            changed = False
            for cond, var, val in rules:
                m = _holds(rows, cond) & (rows[:, var] != val)
                if m.any():
                    rows[m, var] = val
                    changed = True


def reachable(sas: SasTask, *, max_states: int = 200_000) -> np.ndarray:
    """The reachable states of the SAS+ task (`S x V` over every variable, derived ones
    evaluated), by BFS; states are told apart by their non-derived variables.
    `RuntimeError` past `max_states`."""
    c = _Compiled(sas)
    init = np.array([sas.init], dtype=np.int16)
    _axioms(c, init)
    key = lambda row: row[c.state_vars].tobytes()  # noqa: E731
    seen = {key(init[0])}
    layers = [init]
    frontier = init
    while frontier.shape[0]:
        succ = []
        for pre, effects in c.ops:
            m = _holds(frontier, pre)
            if not m.any():
                continue
            old = frontier[m]
            new = old.copy()
            for cond, var, val in effects:
                cm = _holds(old, cond)
                new[cm, var] = val
            succ.append(new)
        if not succ:
            break
        cand = np.concatenate(succ)
        _axioms(c, cand)
        fresh = []
        for row in cand:
            k = key(row)
            if k not in seen:
                seen.add(k)
                fresh.append(row)
        if len(seen) > max_states:
            raise RuntimeError(f"SAS+ task has more than {max_states} reachable states")
        frontier = np.array(fresh, dtype=np.int16).reshape(len(fresh), len(sas.variables))
        layers.append(frontier)
    return np.concatenate(layers)


def project(sas: SasTask, task, bits: np.ndarray) -> np.ndarray:
    """fss_sat states (bool `S x F` over `task.features`) as SAS+ states over the non-derived
    variables (`S x len(sas.state_vars)`). An atom that is not one of our features takes its
    value from our initial state (static). A variable with two true atoms gets -2, one with
    none where no value stands for "none" gets -1: neither is a state of the SAS+ task."""
    bits = np.asarray(bits, dtype=bool)
    static_true = {str(a) for a in task.static_atoms}
    out = np.full((bits.shape[0], len(sas.state_vars)), -1, dtype=np.int16)
    for j, var in enumerate(sas.state_vars):
        vals = sas.variables[var].atoms
        count = np.zeros(bits.shape[0], dtype=np.int16)
        other = [k for k, a in enumerate(vals) if a is None]
        for k, a in enumerate(vals):
            if a is None:
                continue
            col = bits[:, task.index[a]] if a in task.index else np.full(bits.shape[0], a in static_true)
            out[col, j] = k
            count += col
        if other:
            out[count == 0, j] = other[0]
        out[count > 1, j] = -2
    return out


def random_walk(sas: SasTask, n_walks: int = 20, length: int = 50, seed: int = 0) -> np.ndarray:
    """States that `n_walks` random walks of up to `length` steps from the initial state visit,
    each step an applicable operator drawn uniformly (`numpy.random.default_rng(seed)`); a walk
    ends early in a dead end. The successors are those of `reachable` (conditional effects read
    in the state before the operator, layered axioms evaluated after it). Returns the distinct
    states (`S x V` over every variable, derived ones evaluated), told apart by their
    non-derived variables, in the order first visited; the initial state is row 0."""
    c = _Compiled(sas)
    n_vars = len(sas.variables)
    offset = np.zeros(n_vars + 1, dtype=np.int64)
    offset[1:] = np.cumsum([len(v.values) for v in sas.variables])
    # applicability of every operator at once: the number of its preconditions a state satisfies
    pre_op = np.array([k for k, o in enumerate(sas.operators) for _ in o.pre], dtype=np.int64)
    pre_fact = np.array([offset[v] + x for o in sas.operators for v, x in o.pre], dtype=np.int64)
    n_pre = np.bincount(pre_op, minlength=len(sas.operators)) if len(sas.operators) else np.zeros(0, dtype=np.int64)
    rng = np.random.default_rng(seed)
    init = np.array([sas.init], dtype=np.int16)
    _axioms(c, init)
    key = lambda row: row[c.state_vars].tobytes()  # noqa: E731
    seen = {key(init[0])}
    out = [init[0].copy()]
    for _ in range(n_walks):
        state = init[0].copy()
        for _ in range(length):
            true = np.zeros(offset[-1], dtype=bool)
            true[offset[:-1] + state] = True
            met = np.bincount(pre_op, weights=true[pre_fact], minlength=len(sas.operators)) if len(pre_op) else n_pre
            applicable = np.flatnonzero(met == n_pre)
            if not len(applicable):
                break
            _pre, effects = c.ops[int(rng.choice(applicable))]
            old = state[None, :]
            new = old.copy()
            for cond, var, val in effects:
                if _holds(old, cond)[0]:
                    new[0, var] = val
            _axioms(c, new)
            state = new[0]
            k = key(state)
            if k not in seen:
                seen.add(k)
                out.append(state.copy())
    return np.array(out, dtype=np.int16).reshape(len(out), n_vars)


def to_features(sas: SasTask, task, rows: np.ndarray) -> np.ndarray:
    """SAS+ states (`S x V` over every variable, as `reachable` and `random_walk` return them)
    as fss_sat states, a bool `S x F` matrix over `task.features`. A feature that is the value
    of a variable (a state variable or a derived one) is true where the variable takes that
    value. A feature that no variable has is one FD found constant (relaxed-unreachable, or
    never changed by a reachable operator): it keeps its value in our initial state."""
    rows = np.asarray(rows)
    where = {a: (var, k) for var, v in enumerate(sas.variables) for k, a in enumerate(v.atoms) if a}
    init = np.zeros(task.n_features, dtype=bool)
    init[list(task.init)] = True
    out = np.empty((rows.shape[0], task.n_features), dtype=bool)
    for i, name in enumerate(task.features):
        if name in where:
            var, k = where[name]
            out[:, i] = rows[:, var] == k
        else:
            out[:, i] = init[i]
    return out


def missed_pairs(enc, pairs) -> list[tuple[str, str]]:
    """The atom pairs (both fss_sat features) that `enc`'s hard clauses allow together, sorted.
    Unit propagation from each atom settles most pairs at once (an atom that alone propagates
    to a conflict, or that propagates the other atom false); the rest get a SAT call each."""
    from pysat.solvers import Solver

    pairs = sorted(pairs)
    missed = []
    with Solver(name="m22", bootstrap_with=[list(cl) for cl in enc.clauses]) as s:
        implied: dict[str, set[int] | None] = {}
        for a, b in pairs:
            if a not in implied:
                ok, lits = s.propagate(assumptions=[enc.var(a)])
                implied[a] = set(lits) if ok else None
            known = implied[a]
            if known is None or -enc.var(b) in known:
                continue
            if s.solve(assumptions=[enc.var(a), enc.var(b)]):
                missed.append((a, b))
    return missed


# ---------------------------------------------------------------- PDDL feature summary (text only)

_IMPLIED = {
    ":adl": {":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions", ":equality",
             ":existential-preconditions", ":universal-preconditions", ":conditional-effects"},
    ":quantified-preconditions": {":existential-preconditions", ":universal-preconditions"},
}
_FLAG = {
    "typing": ":typing", "either": ":typing", "neg-pre": ":negative-preconditions", "=": ":equality",
    "exists": ":existential-preconditions", "forall-pre": ":universal-preconditions",
    "forall-eff": ":conditional-effects", "when": ":conditional-effects", "or": ":disjunctive-preconditions",
    "imply": ":disjunctive-preconditions", "derived": ":derived-predicates",
}
ADL_FEATURES = ("forall-pre", "forall-eff", "exists", "when", "or", "imply", "derived")


def sexp(text: str) -> list:
    """PDDL text as nested lists of lowercase tokens (comments dropped)."""
    import re

    text = re.sub(r";[^\n]*", " ", text).lower()
    stack: list[list] = [[]]
    for tok in re.findall(r"\(|\)|[^\s()]+", text):
        if tok == "(":
            stack.append([])
        elif tok == ")":
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(tok)
    return stack[0][0] if stack[0] else []


def _walk_condition(f, out: set[str], positive: bool = True) -> None:
    if not isinstance(f, list) or not f:
        return
    head = f[0]
    if head == "and":
        for g in f[1:]:
            _walk_condition(g, out, positive)
    elif head == "not":
        inner = f[1] if len(f) > 1 else None
        if isinstance(inner, list) and inner and inner[0] not in ("and", "or", "imply", "exists", "forall", "not", "="):
            out.add("neg-pre")
        _walk_condition(inner, out, not positive)
    elif head in ("or", "imply"):
        out.add(head)
        for g in f[1:]:
            _walk_condition(g, out, positive)
    elif head in ("exists", "forall"):
        out.add("exists" if head == "exists" else "forall-pre")  # syntactic, as requirement flags are
        _walk_condition(f[2] if len(f) > 2 else None, out, positive)
    elif head == "=":
        out.add("=")


def _walk_effect(f, out: set[str]) -> None:
    if not isinstance(f, list) or not f:
        return
    if f[0] == "and":
        for g in f[1:]:
            _walk_effect(g, out)
    elif f[0] == "forall":
        out.add("forall-eff")
        _walk_effect(f[2] if len(f) > 2 else None, out)
    elif f[0] == "when":
        out.add("when")
        _walk_condition(f[1], out)
        _walk_effect(f[2] if len(f) > 2 else None, out)
    elif f[0] in ("increase", "decrease", "assign", "scale-up", "scale-down"):
        out.add("numeric")


def pddl_features(domain_text: str, problem_text: str = "") -> dict:
    """What a domain (and problem) uses: `{"class": "STRIPS"|"ADL", "used": [...],
    "declared": [...], "undeclared": [...]}` (`undeclared`: requirement flags the constructs
    need but `:requirements` does not declare)."""
    import re

    d = sexp(domain_text)
    used: set[str] = set()
    declared: set[str] = set()
    bnf = [":requirements", ":types", ":constants", ":predicates", ":functions"]
    heads = []
    for sec in d[2:] if len(d) > 2 else ():
        if not isinstance(sec, list) or not sec:
            continue
        head = sec[0]
        heads.append(head)
        if head == ":requirements":
            declared |= set(sec[1:])
        elif head == ":types":
            used.add("typing")
            toks = sec[1:]
            declared_types = [x for i, x in enumerate(toks) if x != "-" and (i == 0 or toks[i - 1] != "-")]
            if len(declared_types) != len(set(declared_types)):
                used.add("type-declared-twice")
        elif head == ":constants":
            used.add("constants")
        elif head == ":functions":
            used.add("numeric")
        elif head == ":derived":
            used.add("derived")
            _walk_condition(sec[2] if len(sec) > 2 else None, used)
        elif head == ":action":
            keys = sec[2::2]
            if ":precondition" not in keys:
                used.add("no-precondition")
            for k, v in zip(sec[2::2], sec[3::2]):
                if k == ":precondition":
                    _walk_condition(v, used)
                elif k == ":effect":
                    _walk_effect(v, used)
    order = [bnf.index(h) for h in heads if h in bnf]
    if order != sorted(order):
        used.add("domain-sections-out-of-order")
    if ":requirements" not in heads:
        used.add("no-requirements-section")
    if "typing" not in used:
        used.add("untyped")
    if re.search(r"\(\s*either\b", domain_text, re.I):
        used.add("either")
    if re.search(r"\((AND|NOT|OR|DEFINE|:INIT|:GOAL|:OBJECTS)\b", domain_text + problem_text):
        used.add("uppercase-keywords")
    if problem_text:
        p = sexp(problem_text)
        for sec in p[2:] if len(p) > 2 else ():
            if not isinstance(sec, list) or not sec:
                continue
            if sec[0] == ":goal":
                goal: set[str] = set()
                _walk_condition(sec[1] if len(sec) > 1 else None, goal)
                used |= {f"goal-{g}" for g in goal}
            elif sec[0] == ":requirements":
                used.add("problem-requirements")
            elif sec[0] == ":objects":
                if any(isinstance(x, str) and x[:1].isdigit() for x in sec[1:]):
                    used.add("digit-names")
    flags = set(declared)
    for f in list(declared):
        flags |= _IMPLIED.get(f, set())
    if not declared:
        flags.add(":strips")
    need = {_FLAG[u.removeprefix("goal-")] for u in used if u.removeprefix("goal-") in _FLAG}
    undeclared = sorted(need - flags)
    adl = any(u in ADL_FEATURES for u in used)
    return {"class": "ADL" if adl else "STRIPS", "used": sorted(used), "declared": sorted(declared),
            "undeclared": undeclared}
