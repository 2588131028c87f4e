"""`check(task)`: soundness, completeness (exact model count on the compiled diagram, or
blocking-clause enumeration past its budget), a spurious model with its literal core, dead
and constant atoms, and clauses per rule, for a whole constraint set.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from fss_sat.compiled import CompileConfig
from fss_sat.constraints.base import Constraint
from fss_sat.debug.common import _constraints, _space, _stage, violated_rows, violation
from fss_sat.debug.reports import CheckReport, RowViolation, SpuriousModel, StageProgress
from fss_sat.domain import Task
from fss_sat.encode import Encoding, encode
from fss_sat.errors import InputError, SolverError

# ---------------------------------------------------------------- check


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
    from fss_sat.models import forced_features

    return forced_features(enc)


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
    cons = _constraints(task, constraints, rules, reachable=space if space is not None else max_states, progress=progress)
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
