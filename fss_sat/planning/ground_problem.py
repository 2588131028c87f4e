"""What a planner receives: fss_sat's own ground task from one state, never the PDDL text.

`ground_problem(task, state)` keeps the ground actions that can ever fire from `state` (the
delete relaxation reaches their preconditions; none with a contradictory precondition), the
goal as `Goal` reads it, and each action's cost. Because it is built from what `load_task`
read and normalised, everything `load_task` accepts can be planned: STRIPS, ADL (conditional
effects, quantifiers, derived atoms: all compiled into the ground actions) and action costs.

PDDL lets an action add and delete one atom, and the add wins. A planner that reads effects
one by one need not agree, so the conflict is settled here: a delete is kept only where no
add of the same atom fires (`GroundEffectSpec.unless`).

Questions the ground task settles are answered here without an engine (`Settled`): a goal
that is false in every state or whose positive atoms the delete relaxation never reaches is
`unsolvable`; a goal that already holds is `found` with the empty plan.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fss_sat.domain.pddl_text import pddl_atom
from fss_sat.domain.relaxation import relaxed_actions, relaxed_atoms

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from fss_sat.domain import Task

Cube = tuple[tuple[int, ...], tuple[int, ...]]  # (features true, features false)


@dataclass(frozen=True, slots=True)
class GroundEffectSpec:
    """Set `atom` to `value` when the conjunction `when` (`pos`, `neg`) holds before the
    action and none of the cubes of `unless` does (under those, an add of the same atom fires,
    and the add wins)."""

    atom: int
    value: bool
    when: Cube
    unless: tuple[Cube, ...] = ()


@dataclass(frozen=True, slots=True)
class GroundActionSpec:
    """One ground action as the engine sees it: `index` into `Task.actions`, precondition,
    effects (plain ints, so it pickles cheaply to the planner process) and cost."""

    index: int
    pre: Cube
    effects: tuple[GroundEffectSpec, ...]
    cost: int


@dataclass(frozen=True, slots=True)
class GroundProblem:
    """A propositional planning problem over the task's features."""

    name: str
    n_features: int
    init: tuple[int, ...]  # the true features of the start state
    actions: tuple[GroundActionSpec, ...]
    goal: Cube  # features every goal state has true / false
    goal_any: tuple[tuple[Cube, ...], ...]  # and at least one cube of each of these disjunctions
    metric: bool  # minimise total cost (`(:metric minimize (total-cost))`), else plan length
    atoms: tuple[str, ...] = ()  # each feature as a PDDL atom, `(on a b)`: what an engine may call it
    mutex_groups: tuple[tuple[int, ...], ...] = ()  # inductive invariant groups: at most one true

    @property
    def has_conditional_effects(self) -> bool:
        return any(e.when != ((), ()) or e.unless for a in self.actions for e in a.effects)


@dataclass(frozen=True, slots=True)
class Settled:
    """An answer the ground task gives without an engine: `status` and why."""

    status: str  # "found" (the empty plan) or "unsolvable"
    message: str


def ground_problem(task: Task, bits: np.ndarray) -> GroundProblem | Settled:
    """The planning problem from the state `bits` (a bool row over the features)."""
    goal = task.goal
    assert goal is not None and not goal.unsupported  # the caller answers those
    if not goal.static_ok:
        return Settled("unsolvable", "the goal is false in every state (a static or equality literal of it fails)")
    if goal.satisfied(bits):
        return Settled("found", "the goal already holds in the state")
    true_features = tuple(int(i) for i in bits.nonzero()[0])
    live = [k for k, ok in enumerate(relaxed_actions(task.actions, true_features)) if ok]
    reached = relaxed_atoms([task.actions[k] for k in live], true_features)
    missing = [i for i in goal.pos if i not in reached]
    if missing:
        return Settled("unsolvable", f"goal atom '{task.features[missing[0]]}' is unreachable even ignoring deletes")
    if any(not any(set(c.pos) <= reached for c in d) for d in goal.disjunctions):
        return Settled("unsolvable", "no case of the goal is reachable even ignoring deletes")
    actions = tuple(_spec(task, k) for k in live if not set(task.actions[k].pre_pos) & set(task.actions[k].pre_neg))
    return GroundProblem(
        name=task.name,
        n_features=task.n_features,
        init=true_features,
        actions=actions,
        goal=(goal.pos, goal.neg),
        goal_any=tuple(tuple((c.pos, c.neg) for c in d) for d in goal.disjunctions),
        metric=task.cost_metric,
        atoms=tuple(pddl_atom(a) for a in task.atoms),
        mutex_groups=invariant_groups(task),
    )


_GROUPS: dict[int, tuple[Task, tuple[tuple[int, ...], ...]]] = {}  # id(task) -> (task, groups): a few recent tasks
_GROUPS_LOCK = threading.Lock()


def invariant_groups(task: Task) -> tuple[tuple[int, ...], ...]:
    """The feature groups of the task's invariants (`derive_constraints(rules="invariants")`)
    of which at most one is true; cached for the last few tasks (planning one task from many
    states derives them once)."""
    with _GROUPS_LOCK:
        hit = _GROUPS.get(id(task))
        if hit is not None and hit[0] is task:
            return hit[1]
    from fss_sat.constraints.derive import derive_constraints

    index = task.index
    groups = tuple(tuple(sorted(index[a] for a in c.atoms)) for c in derive_constraints(task, rules="invariants")
                   if c.rule == "invariant" and c.kind in ("at_most_one", "exactly_one", "mutex"))
    with _GROUPS_LOCK:
        _GROUPS[id(task)] = (task, groups)
        while len(_GROUPS) > 8:
            del _GROUPS[next(iter(_GROUPS))]
    return groups


def _spec(task: Task, k: int) -> GroundActionSpec:
    """Action `k` with every delete guarded by the adds of the same atom (add wins)."""
    a = task.actions[k]
    always = ((), ())
    adds: dict[int, list[Cube]] = {}
    for i in a.add:
        adds.setdefault(i, []).append(always)
    for e in a.cond:
        for i in e.add:
            adds.setdefault(i, []).append((e.pos, e.neg))
    effects = [GroundEffectSpec(i, True, always) for i in a.add]
    effects += [GroundEffectSpec(i, False, always, tuple(adds.get(i, ()))) for i in a.delete]
    for e in a.cond:
        when = (e.pos, e.neg)
        effects += [GroundEffectSpec(i, True, when) for i in e.add]
        for i in e.delete:
            guards = adds.get(i, ())
            if always not in guards and when not in guards:  # else an add of it always fires with it
                effects.append(GroundEffectSpec(i, False, when, tuple(guards)))
    # An add of an atom the precondition (or the effect's condition) requires true changes
    # nothing, nor a delete of one required false; dropped, since Fast Downward's invariant
    # synthesis counts such an add as unbalanced (IPC parking's move-curb-to-curb(c, x, x) left
    # it no mutex group at all). The delete guards above still see every add.
    pos, neg = set(a.pre_pos), set(a.pre_neg)
    effects = [e for e in effects if not (e.atom in (pos if e.value else neg) or e.atom in e.when[0 if e.value else 1])]
    return GroundActionSpec(k, (a.pre_pos, a.pre_neg), tuple(effects), a.cost)
