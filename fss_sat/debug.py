"""Domain-constraint debugging: explain one state, check a whole constraint set.

- `explain(task, state)`: is the state valid (reachable by BFS when the space is enumerable,
  otherwise by the constraints), which constraints it violates with their provenance, a
  minimum set of feature flips that repairs it (a minimum correction set: RC2 MaxSAT with the
  current values as weight-1 soft units over the hard clauses of `encode`), and a smallest
  unsatisfiable subset (pysat `OptUx`) of the constraint clause groups plus the state's literals.
- `check(task)`: soundness (every reachable and every observed state satisfies the
  constraints), completeness (the exact number of feature-projected models, counted on the
  compiled decision diagram, against the reachable states, with one spurious model and a
  minimal literal core that no reachable state contains), dead and constant atoms, and
  clauses per rule.

Everything is deterministic: constraints in derivation order, atoms in canonical feature order.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from fss_sat.compiled import CompileConfig
from fss_sat.constraints.base import Constraint, edge_of, find_cycle
from fss_sat.domain import Task
from fss_sat.encode import Encoding, encode
from fss_sat.errors import InputError, SolverError, StateSpaceError
from fss_sat.statespace import StateSpace

ARROW = " \u2192 "

#: `progress(stage, done, total)` of `check`: stage names such as `BFS` or `counting models`,
#: `total` None when unknown. The CLI draws one bar per stage; the library never prints.
StageProgress = Callable[[str, int, "int | None"], None]


# ---------------------------------------------------------------- value types


@dataclass(frozen=True, slots=True)
class Violation:
    """A constraint a state breaks: its rule, lifted source and the atoms that break it.

    For at-most-one / exactly-one groups `atoms` are the group's true atoms (the whole group
    when none is true); for an acyclic relation `source` names the cycle and `atoms` are its
    edges; for fixed atoms they are the atoms with the wrong value.
    """

    rule: str
    kind: str
    source: str
    atoms: tuple[str, ...]
    constraint: int  # index into the constraint tuple that was checked

    def describe(self) -> str:
        return f"{self.rule}: {self.source}"

    def to_json(self) -> dict:
        return {"rule": self.rule, "source": self.source, "atoms": list(self.atoms)}


@dataclass(frozen=True, slots=True)
class CoreItem:
    """One member of a minimal unsatisfiable subset: a constraint's clauses or a state literal.

    `kind` is `constraint` (rule, source and the constraint's atoms) or `state` (one atom and
    the value the state gives it).
    """

    kind: str
    rule: str = ""
    source: str = ""
    atoms: tuple[str, ...] = ()
    value: bool | None = None

    def describe(self) -> str:
        if self.kind == "state":
            return f"{self.atoms[0]} = {'true' if self.value else 'false'}"
        return f"{self.rule}: {self.source}"

    def to_json(self) -> dict:
        if self.kind == "state":
            return {"kind": "state", "atom": self.atoms[0], "value": bool(self.value)}
        return {"kind": "constraint", "rule": self.rule, "source": self.source, "atoms": list(self.atoms)}


@dataclass(frozen=True, slots=True)
class Explanation:
    """Why one state is (in)valid and how to repair it; see `explain`.

    `min_flips` are the features whose value changes in a minimum correction set, in canonical
    order; `flipped_state` is the repaired state's true atoms. `flipped_reachable` is the BFS
    verdict on it (None without BFS): False means the constraints are incomplete here, and then
    `nearest_reachable_flips` gives a minimum flip set to a reachable state (Hamming distance
    over the reachable states).
    """

    task: str
    state: tuple[str, ...]
    valid: bool
    check: str
    satisfies_constraints: bool
    violated: tuple[Violation, ...]
    min_flips: tuple[str, ...]
    flipped_state: tuple[str, ...]
    flipped_reachable: bool | None
    nearest_reachable_flips: tuple[str, ...] | None
    mus: tuple[CoreItem, ...]
    n_constraints: int

    def to_json(self) -> dict:
        return {
            "valid": self.valid,
            "check": self.check,
            "violated": [v.to_json() for v in self.violated],
            "min_flips": list(self.min_flips),
            "mus": [m.to_json() for m in self.mus],
        }


@dataclass(frozen=True, slots=True)
class RowViolation:
    """A state (observed row, or reachable-state index) that breaks the constraints.

    `violated` holds `rule: source` strings; an observed row that satisfies every constraint
    but is not reachable (incomplete constraints) gets the single entry `bfs: ...`.
    """

    row: int
    violated: tuple[str, ...]

    def to_json(self) -> dict:
        return {"row": self.row, "violated": list(self.violated)}


@dataclass(frozen=True, slots=True)
class SpuriousModel:
    """A model of the constraints that is not reachable, with a minimal literal core.

    `core` is a subset-minimal set of the model's literals (`atom` or `not atom`) that no
    reachable state agrees with: the missing constraint in miniature. It is made of true
    atoms only whenever the true atoms alone are already contained in no reachable state.
    """

    atoms: tuple[str, ...]
    core: tuple[str, ...]

    def to_json(self) -> dict:
        return {"atoms": list(self.atoms), "core": list(self.core)}


@dataclass(frozen=True, slots=True)
class CheckReport:
    """Soundness, completeness, dead/constant atoms and rule sizes of a constraint set.

    `sound` is None when nothing could be checked (no BFS, no observed states); `complete` is
    None without BFS, or when the model count stopped at the cap before a spurious model
    showed up. `n_models` is exact (a Python int of any size) unless `model_count_capped`,
    which happens only when the constraints' decision diagram does not fit its budget.
    `atoms_from` says where dead/constant atoms come from: `bfs` (exact) or `constraints`
    (atoms the hard clauses force; sound, possibly fewer than the truth).
    """

    task: str
    sound: bool | None
    complete: bool | None
    n_models: int
    n_reachable: int | None
    model_count_capped: bool
    spurious_example: SpuriousModel | None
    dead_atoms: tuple[str, ...]
    constant_atoms: tuple[str, ...]
    atoms_from: str
    rules: tuple[tuple[str, int], ...]
    observed_violations: tuple[RowViolation, ...]
    n_observed: int
    n_unsound_reachable: int
    unsound_example: RowViolation | None
    n_constraints: int
    n_features: int = -1  # fluent features of the task (0: no action changes any atom)

    def to_json(self) -> dict:
        return {
            "sound": self.sound,
            "complete": self.complete,
            "n_models": self.n_models,
            "n_reachable": self.n_reachable,
            "model_count_capped": self.model_count_capped,
            "spurious_example": None if self.spurious_example is None else self.spurious_example.to_json(),
            "dead_atoms": list(self.dead_atoms),
            "constant_atoms": list(self.constant_atoms),
            "rules": dict(self.rules),
            "observed_violations": [v.to_json() for v in self.observed_violations],
        }


# ---------------------------------------------------------------- helpers


def state_bits(task: Task, state: Iterable[str] | Sequence[bool] | np.ndarray) -> np.ndarray:
    """A state as a bool row: true atom names (a list, or one string split on whitespace;
    unknown atoms raise `InputError`) or a bool row of length F."""
    if isinstance(state, np.ndarray) and state.dtype.kind in "biuf":
        row = state
    else:
        items = state.split() if isinstance(state, str) else list(state)
        if all(isinstance(x, str) for x in items):  # static atoms are accepted and ignored
            return task.bits_from_atoms(n for n in items if _is_feature_name(task, n) or not task.is_static_name(n))
        if any(isinstance(x, str) for x in items):
            raise InputError("a state is either atom names or a bool row, not a mix")
        row = np.asarray(items)
    if row.ndim != 1 or row.shape[0] != task.n_features:
        raise InputError(f"state has shape {row.shape}, expected ({task.n_features},) for {task.name}")
    if row.dtype != bool and not np.isin(row, (0, 1)).all():
        raise InputError("a bool state row must hold only 0/1 or True/False")
    return row.astype(bool)


def _is_feature_name(task: Task, name: str) -> bool:
    return name.replace(" ", "").lower() in task.index


def _constraints(task: Task, constraints: Sequence[Constraint] | None, rules, reachable=None) -> tuple[Constraint, ...]:
    if constraints is not None:
        return tuple(constraints)
    from fss_sat.constraints.derive import derive_constraints

    return derive_constraints(task, rules=rules, reachable=reachable)


def _space(task: Task, max_states: int, progress: Callable[[int, int | None], None] | None = None) -> StateSpace | None:
    try:
        return StateSpace.build(task, max_states=max_states, progress=progress)
    except StateSpaceError:
        return None


def _stage(progress: StageProgress, name: str) -> Callable[[int, int | None], None]:
    """The `(done, total)` callback of one named stage."""
    return lambda done, total=None: progress(name, done, total)


def _circuit(enc: Encoding, config: CompileConfig | None, progress: StageProgress | None):
    """The compiled diagram of the constraints' feature projection, or None past its budget
    (or when a rule cannot be projected, or the constraints have no model: the enumeration
    fallback then counts, or finds none)."""
    from fss_sat.compiled import compile_encoding

    try:
        return compile_encoding(enc, config=config, progress=None if progress is None else _stage(progress, "compiling"))
    except SolverError:
        return None


def _exact_count(circuit, progress: StageProgress | None) -> int:
    from fss_sat.compiled import count_models

    return count_models(circuit, progress=None if progress is None else _stage(progress, "counting models"))


def _spurious_from_circuit(circuit, reach: np.ndarray, progress: StageProgress | None) -> np.ndarray:
    """A model of `circuit` outside the reachable rows: the product of the two diagrams."""
    from fss_sat.compiled import compile_states, model_outside

    cb = None if progress is None else _stage(progress, "spurious model")
    unbounded = CompileConfig(max_nodes=1 << 62, max_seconds=1e9)  # at most S x F nodes: BFS already bounded S
    states = compile_states(reach, order=circuit.order, config=unbounded, progress=cb)
    m = model_outside(circuit, states)
    if m is None:  # pragma: no cover - only when the counts disagree with the diagrams
        raise SolverError("the model count says incomplete but no spurious model was found")
    return m


def _enumerate_models(enc: Encoding, cap: int, progress: StageProgress | None) -> tuple[list[np.ndarray], bool]:
    """Up to `cap` feature-projected models by blocking clauses, and whether there are more."""
    from fss_sat.models import iter_feature_models

    models: list[np.ndarray] = []
    for m in iter_feature_models(enc, cap=cap + 1):
        models.append(m)
        if progress is not None and len(models) % 1000 == 0:
            progress("counting models (blocking clauses)", min(len(models), cap), cap)
    return models, len(models) > cap


def violation(c: Constraint, index: int, true_atoms: frozenset[str]) -> Violation | None:
    """The `Violation` of constraint `c` by a state's true atoms, or None if `c` holds."""
    if c.holds(true_atoms):
        return None
    on = tuple(a for a in c.atoms if a in true_atoms)
    if c.kind == "acyclic":
        cyc = find_cycle(list(on)) or []
        pred = c.atoms[0].split("(")[0]
        edges = tuple(f"{pred}({u},{v})" for u, v in zip(cyc, cyc[1:]))
        return Violation(c.rule, c.kind, f"cycle {ARROW.join(cyc)} of the acyclic relation {pred}", edges, index)
    if c.kind == "fixed_true":
        atoms = tuple(a for a in c.atoms if a not in true_atoms)
    elif c.kind == "exactly_one" and not on:
        atoms = c.atoms
    else:
        atoms = on
    return Violation(c.rule, c.kind, c.source, atoms, index)


def violations(task: Task, constraints: Sequence[Constraint], bits: np.ndarray) -> tuple[Violation, ...]:
    """Every constraint a state (bool row) violates, in constraint order."""
    true_atoms = frozenset(task.atoms_from_bits(bits))
    out = (violation(c, i, true_atoms) for i, c in enumerate(constraints))
    return tuple(v for v in out if v is not None)


def violated_rows(task: Task, constraints: Sequence[Constraint], bits: np.ndarray) -> np.ndarray:
    """Bool `N x C`: entry (r, k) is true when state r violates constraint k (vectorised)."""
    rows = np.asarray(bits, dtype=bool)
    out = np.zeros((rows.shape[0], len(constraints)), dtype=bool)
    for k, c in enumerate(constraints):
        if not c.atoms:
            continue
        idx = [task.feature_index(a) for a in c.atoms]
        sub = rows[:, idx]
        n = sub.sum(axis=1)
        if c.kind == "fixed_false":
            out[:, k] = n > 0
        elif c.kind == "fixed_true":
            out[:, k] = n < len(idx)
        elif c.kind in ("at_most_one", "mutex"):
            out[:, k] = n > 1
        elif c.kind == "exactly_one":
            out[:, k] = n != 1
        elif c.kind == "nand":
            out[:, k] = n == len(idx)
        else:  # acyclic: transitive closure over the nodes (Warshall, vectorised over rows)
            pos = {v: i for i, v in enumerate(c.nodes)}
            m = len(c.nodes)
            reach = np.zeros((rows.shape[0], m, m), dtype=bool)
            for j, a in enumerate(c.atoms):
                u, v = edge_of(a)
                reach[:, pos[u], pos[v]] = sub[:, j]
            for w in range(m):
                reach |= reach[:, :, w, None] & reach[:, None, w, :]
            out[:, k] = reach[:, np.arange(m), np.arange(m)].any(axis=1)
    return out


def _flip_names(task: Task, a: np.ndarray, b: np.ndarray) -> tuple[str, ...]:
    return tuple(task.features[i] for i in np.flatnonzero(a != b))


def min_correction(enc: Encoding, bits: np.ndarray) -> np.ndarray:
    """A satisfying feature row at minimum Hamming distance from `bits` (RC2, weight-1 soft units)."""
    from pysat.examples.rc2 import RC2

    w = enc.wcnf()
    for lit in enc.assumptions(bits):
        w.append([lit], weight=1)
    with RC2(w) as rc2:
        model = rc2.compute()
    if model is None:
        raise SolverError(f"{enc.task.name}: the constraints are unsatisfiable; no state satisfies them")
    return enc.feature_model(model)


def minimal_core(enc: Encoding, bits: np.ndarray) -> tuple[CoreItem, ...]:
    """A smallest MUS (pysat `OptUx`) of constraint clause groups plus the state's literals.

    Each constraint's clauses are guarded by one selector, so the core names whole
    constraints; every constraint and every state literal weighs 1, so the core is the
    shortest conflict between the state and the rules. () when the state satisfies them.
    """
    from pysat.examples.optux import OptUx
    from pysat.formula import WCNF

    if enc.satisfies(bits):
        return ()
    task = enc.task
    by_constraint: dict[int, list[int]] = {}
    for g in enc.groups:
        by_constraint.setdefault(g.constraint, []).extend(range(g.start, g.end))
    order = sorted(by_constraint)
    sel = {ci: enc.n_vars + 1 + k for k, ci in enumerate(order)}
    w = WCNF()
    for ci in order:
        for j in by_constraint[ci]:
            w.append([*enc.clauses[j], -sel[ci]])
    softs: list[tuple[str, int]] = [("c", ci) for ci in order]
    for ci in order:
        w.append([sel[ci]], weight=1)
    for i, lit in enumerate(enc.assumptions(bits)):
        w.append([lit], weight=1)
        softs.append(("s", i))
    with OptUx(w) as ox:
        mus = ox.compute()
    picked = sorted(softs[k - 1] for k in mus or ())
    out = []
    for what, i in picked:
        if what == "c":
            c = enc.constraints[i]
            out.append(CoreItem("constraint", c.rule, c.source, c.atoms))
        else:
            out.append(CoreItem("state", atoms=(task.features[i],), value=bool(bits[i])))
    return tuple(out)


# ---------------------------------------------------------------- explain


def explain(
    task: Task,
    state: Iterable[str] | Sequence[bool] | np.ndarray,
    *,
    constraints: Sequence[Constraint] | None = None,
    rules: str | Sequence[str] | None = None,
    max_states: int = 200_000,
) -> Explanation:
    """Explain one assignment (true atom names or a bool row) against the task's constraints.

    `constraints` default to `derive_constraints(task, rules=rules)`. Validity is BFS
    reachability when the space has at most `max_states` states, else constraint satisfaction.
    """
    bits = state_bits(task, state)
    space = _space(task, max_states)
    cons = _constraints(task, constraints, rules, reachable=space if space is not None else max_states)
    enc = encode(task, cons)
    viol = violations(task, cons, bits)
    sat = enc.satisfies(bits)
    if not sat and not viol:  # pragma: no cover - the encoding is exact for every kind
        raise SolverError(f"{task.name}: the state falsifies the clauses but no constraint reports it")
    if sat:
        fixed, mus = bits, ()
    else:
        fixed, mus = min_correction(enc, bits), minimal_core(enc, bits)
    flipped_reachable = None if space is None else space.contains(fixed)
    nearest = None
    if space is not None and not flipped_reachable:
        M = space.bit_matrix()
        nearest = _flip_names(task, bits, M[int(np.argmin((M != bits).sum(axis=1)))])
    return Explanation(
        task=task.name,
        state=task.atoms_from_bits(bits),
        valid=space.contains(bits) if space is not None else sat,
        check="bfs" if space is not None else "constraints",
        satisfies_constraints=sat,
        violated=viol,
        min_flips=_flip_names(task, bits, fixed),
        flipped_state=task.atoms_from_bits(fixed),
        flipped_reachable=flipped_reachable,
        nearest_reachable_flips=nearest,
        mus=mus,
        n_constraints=len(cons),
    )


# ---------------------------------------------------------------- check


def _row_violation(task: Task, cons: Sequence[Constraint], row: int, bits: np.ndarray, ks: np.ndarray) -> RowViolation:
    true_atoms = frozenset(task.atoms_from_bits(bits))
    found = (violation(cons[k], int(k), true_atoms) for k in ks)
    return RowViolation(row, tuple(v.describe() for v in found if v is not None))


def literal_core(task: Task, model: np.ndarray, reachable: np.ndarray) -> tuple[str, ...]:
    """Greedy deletion: a subset-minimal set of `model`'s literals no reachable row agrees with.

    True atoms alone are tried first; false literals are deleted before true ones, so the core
    keeps as few negative literals as the reachable states allow.
    """
    true_idx = np.flatnonzero(model)
    if not reachable[:, true_idx].all(axis=1).any():
        cand = [int(i) for i in true_idx]
    else:
        cand = [int(i) for i in np.flatnonzero(~model)] + [int(i) for i in true_idx]
    mism = (reachable[:, cand] != model[cand]).sum(axis=1)  # literals of the set each row breaks
    keep: list[int] = []
    for i in cand:
        differs = reachable[:, i] != model[i]
        if np.any(differs & (mism == 1)):  # deleting it would let some reachable row agree
            keep.append(i)
        else:
            mism = mism - differs
    return tuple(task.features[i] if model[i] else f"not {task.features[i]}" for i in sorted(keep))


def _forced_atoms(enc: Encoding) -> tuple[np.ndarray, np.ndarray]:
    """(dead, constant) bool masks: features the hard clauses force false / true."""
    from pysat.solvers import Solver

    F = enc.n_features
    dead = np.zeros(F, dtype=bool)
    const = np.zeros(F, dtype=bool)
    with Solver(name="m22", bootstrap_with=[list(c) for c in enc.clauses]) as s:
        if not s.solve():
            raise SolverError(f"{enc.task.name}: the constraints are unsatisfiable")
        model = enc.feature_model(s.get_model())
        for i in range(F):
            v = i + 1
            if model[i]:
                const[i] = not s.solve(assumptions=[-v])
            else:
                dead[i] = not s.solve(assumptions=[v])
    return dead, const


def check(
    task: Task,
    *,
    observed: np.ndarray | None = None,
    constraints: Sequence[Constraint] | None = None,
    rules: str | Sequence[str] | None = None,
    max_states: int = 200_000,
    model_cap: int = 100_000,
    compile_config: CompileConfig | None = None,
    progress: StageProgress | None = None,
) -> CheckReport:
    """Check a constraint set (default: `derive_constraints(task, rules=rules)`) for `task`.

    Soundness uses the BFS states (when at most `max_states`) and the `observed` bool rows;
    an observed row is reported when it violates a constraint or, with BFS, is unreachable.

    `n_models` is the exact number of feature assignments that satisfy the constraints,
    counted on the compiled decision diagram (`fss_sat.compiled`, a Python int, any size)
    whenever it fits `compile_config` (default `CompileConfig()`'s node and time budget).
    With BFS, the constraints are complete exactly when that count equals the number of
    reachable states that satisfy them, and a spurious model comes from a product walk of the
    diagram against the reachable states' diagram. Only when the diagram does not fit are the
    models enumerated with blocking clauses, stopping past `model_cap`
    (`model_count_capped`).

    `progress(stage, done, total)` is called as the stages advance (`BFS`, `compiling`,
    `counting models`, ...; `total` None when unknown). The library never prints.
    """
    if model_cap < 1:
        raise InputError(f"model_cap must be at least 1, got {model_cap}")
    space = _space(task, max_states, None if progress is None else _stage(progress, "BFS"))
    if progress is not None:
        progress("deriving constraints", 0, None)
    cons = _constraints(task, constraints, rules, reachable=space if space is not None else max_states)
    enc = encode(task, cons)
    if progress is not None:
        progress("deriving constraints", 1, 1)
    reach = space.bit_matrix() if space is not None else None

    unsound_n, unsound_ex = 0, None
    if reach is not None:
        bad = violated_rows(task, cons, reach)
        rows = np.flatnonzero(bad.any(axis=1))
        unsound_n = int(rows.size)
        if rows.size:
            r = int(rows[0])
            unsound_ex = _row_violation(task, cons, r, reach[r], np.flatnonzero(bad[r]))
    obs_viol: list[RowViolation] = []
    n_obs = 0
    if observed is not None:
        obs = np.asarray(observed, dtype=bool)
        if obs.ndim != 2 or obs.shape[1] != task.n_features:
            raise InputError(f"observed states have shape {obs.shape}, expected (N, {task.n_features})")
        n_obs = obs.shape[0]
        bad = violated_rows(task, cons, obs)
        unreachable = ~space.contains_many(obs) if space is not None and n_obs else np.zeros(n_obs, dtype=bool)
        for r in range(n_obs):
            if bad[r].any():
                obs_viol.append(_row_violation(task, cons, r, obs[r], np.flatnonzero(bad[r])))
            elif unreachable[r]:
                obs_viol.append(RowViolation(r, ("bfs: satisfies every constraint but is not reachable from :init",)))
    checked = reach is not None or n_obs > 0
    sound = (unsound_n == 0 and not obs_viol) if checked else None

    spurious = None
    complete: bool | None = None
    circuit = _circuit(enc, compile_config, progress)
    if circuit is not None:  # exact count; completeness by counting
        n_models = _exact_count(circuit, progress)
        capped = False
        if space is not None:
            complete = n_models == len(space) - unsound_n  # models ⊆ reachable  <=>  |models| = |models ∩ reachable|
            if not complete:
                m = _spurious_from_circuit(circuit, reach, progress)
                spurious = SpuriousModel(task.atoms_from_bits(m), literal_core(task, m, reach))
    else:  # too big to compile: enumerate with blocking clauses up to the cap
        models, capped = _enumerate_models(enc, model_cap, progress)
        n_models = model_cap if capped else len(models)
        if space is not None:
            M = np.asarray(models[:model_cap], dtype=bool).reshape(len(models[:model_cap]), task.n_features)
            outside = np.flatnonzero(~space.contains_many(M)) if M.shape[0] else np.zeros(0, dtype=int)
            if outside.size:
                m = M[int(outside[0])]
                spurious = SpuriousModel(task.atoms_from_bits(m), literal_core(task, m, reach))
                complete = False
            elif not capped:
                complete = True

    if reach is not None:
        dead, const = ~reach.any(axis=0), reach.all(axis=0)
        atoms_from = "bfs"
    else:
        dead, const = _forced_atoms(enc)
        atoms_from = "constraints"
    return CheckReport(
        task=task.name,
        sound=sound,
        complete=complete,
        n_models=n_models,
        n_reachable=None if space is None else len(space),
        model_count_capped=capped,
        spurious_example=spurious,
        dead_atoms=task.atoms_from_bits(dead),
        constant_atoms=task.atoms_from_bits(const),
        atoms_from=atoms_from,
        rules=tuple(enc.rule_sizes().items()),
        observed_violations=tuple(obs_viol),
        n_observed=n_obs,
        n_unsound_reachable=unsound_n,
        unsound_example=unsound_ex,
        n_constraints=len(cons),
        n_features=task.n_features,
    )
