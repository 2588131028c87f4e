"""What the task's ground actions reveal about the parameter bindings of each action schema.

Only ground actions that are reachable in the delete relaxation can ever be applied, so the
invariant synthesis may restrict each schema to the bindings they use (as Fast Downward does):
`schema_bindings` lists, per schema, the objects each parameter takes and the parameter pairs
that are never bound to the same object. Sokoban's `push` with the player as the stone, or a
move between two cells that are not adjacent, are not ground actions, so the balance proof
never has to consider them. Relaxed reachability here includes conditional effects (an effect
fires in the relaxation once its action and its positive condition are reached).

Sound as long as `task.actions` holds every grounding applicable in some reachable state
(the loader prunes only groundings whose static or type-inconsistent preconditions fail).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fss_sat.domain import GroundAction, Task


@dataclass(frozen=True, slots=True)
class SchemaBindings:
    """The relaxed-reachable groundings of one schema, summarised per parameter."""

    count: int  # reachable ground actions of the schema
    objects: tuple[tuple[str, ...], ...]  # objects each visible parameter takes, in object order
    distinct: tuple[tuple[int, int], ...]  # parameter pairs (i < j) never bound to one object


def relaxed_reachable_actions(task: Task) -> np.ndarray:
    """Bool mask: whether each ground action is applicable in the delete relaxation.

    Triggers are the actions and their conditional effects; each counts its unreached
    positive conditions (an effect also waits for its action). Waves fire every trigger whose
    count is zero and decrement the counts of the facts they newly reach, vectorised over all
    trigger-fact edges, so the work is the task size times the depth of the relaxed plan graph.
    """
    acts = task.actions
    n_act = len(acts)
    conds = [e for a in acts for e in a.cond]
    owner = np.fromiter((k for k, a in enumerate(acts) for _ in a.cond), dtype=np.int64, count=len(conds))
    pres = [a.pre_pos for a in acts] + [e.pos for e in conds]
    adds = [a.add for a in acts] + [e.add for e in conds]
    n_trig = len(pres)
    pre_trig, pre_fact = _edges(pres)
    add_trig, add_fact = _edges(adds)
    need = np.bincount(pre_trig, minlength=n_trig)
    need[n_act:] += 1
    reached = task.init_bits()
    need -= np.bincount(pre_trig[reached[pre_fact]], minlength=n_trig)
    fired = np.zeros(n_trig, dtype=bool)
    while True:
        fire = (need == 0) & ~fired
        if not fire.any():
            return fired[:n_act]
        fired |= fire
        need[n_act:] -= fire[:n_act][owner]
        newly = np.zeros_like(reached)
        newly[add_fact[fire[add_trig]]] = True
        newly &= ~reached
        reached |= newly
        need -= np.bincount(pre_trig[newly[pre_fact]], minlength=n_trig)


def _edges(lists: Sequence[Sequence[int]]) -> tuple[np.ndarray, np.ndarray]:
    """(owner index, element) of every element of every list, as two int arrays."""
    lengths = np.fromiter(map(len, lists), dtype=np.int64, count=len(lists))
    items = np.fromiter(itertools.chain.from_iterable(lists), dtype=np.int64, count=int(lengths.sum()))
    return np.repeat(np.arange(len(lists), dtype=np.int64), lengths), items


def summarise(n_params: int, groundings: Sequence[GroundAction], objects: Sequence[str]) -> SchemaBindings:
    """Objects per parameter (in `objects` order) and never-equal parameter pairs of
    `groundings`, the ground actions of one schema."""
    pos = {o: i for i, o in enumerate(objects)}
    args = np.array([[pos[o] for o in g.args] for g in groundings], dtype=np.int64).reshape(len(groundings), n_params)
    taken = tuple(tuple(objects[i] for i in np.unique(args[:, j])) for j in range(n_params))
    distinct = tuple(
        (i, j) for i in range(n_params) for j in range(i + 1, n_params) if not (args[:, i] == args[:, j]).any()
    )
    return SchemaBindings(len(groundings), taken, distinct)


def schema_bindings(task: Task) -> dict[str, SchemaBindings]:
    """Per schema name, the summary of its relaxed-reachable ground actions.

    Ground actions are named by a schema's visible parameters (an ADL action is one schema per
    precondition disjunct, whose trailing `n_hidden` `exists` parameters are not part of the
    name), so the summary covers those; hidden parameters keep their declared types. A
    schema whose ground actions do not match its parameter list is left out, so callers fall
    back to the declared parameter types.
    """
    live = relaxed_reachable_actions(task)
    by_name: dict[str, list[GroundAction]] = {s.name: [] for s in task.schemas}
    for a, ok in zip(task.actions, live.tolist()):
        if ok and a.name in by_name:
            by_name[a.name].append(a)
    out: dict[str, SchemaBindings] = {}
    for s in task.schemas:
        n = len(s.params) - getattr(s, "n_hidden", 0)  # `n_hidden` comes with ADL schemas
        acts = by_name[s.name]
        if s.name not in out and all(len(a.args) == n for a in acts):
            out[s.name] = summarise(n, acts, task.objects)
    return out
