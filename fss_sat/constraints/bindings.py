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

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from fss_sat.domain import GroundAction, Task
from fss_sat.domain.relaxation import relaxed_actions

if TYPE_CHECKING:  # numpy loads only for the array form of `relaxed_reachable_actions`
    import numpy as np


@dataclass(frozen=True, slots=True)
class SchemaBindings:
    """The relaxed-reachable groundings of one schema, summarised per parameter."""

    count: int  # reachable ground actions of the schema
    objects: tuple[tuple[str, ...], ...]  # objects each visible parameter takes, in object order
    distinct: tuple[tuple[int, int], ...]  # parameter pairs (i < j) never bound to one object


def relaxed_reachable_actions(task: Task) -> np.ndarray:
    """Bool mask: whether each ground action is applicable in the delete relaxation, where a
    conditional effect fires once its action and its positive condition are reached (the
    counting fixpoint `fss_sat.domain.relaxation.relaxed_actions`, linear in the task)."""
    import numpy as np

    return np.array(relaxed_actions(task.actions, task.init), dtype=bool)


def summarise(n_params: int, groundings: Sequence[GroundAction], objects: Sequence[str]) -> SchemaBindings:
    """Objects per parameter (in `objects` order) and never-equal parameter pairs of
    `groundings`, the ground actions of one schema."""
    pos = {o: i for i, o in enumerate(objects)}
    taken = tuple(
        tuple(objects[i] for i in sorted({pos[g.args[j]] for g in groundings})) for j in range(n_params)
    )
    distinct = tuple(
        (i, j) for i in range(n_params) for j in range(i + 1, n_params) if all(g.args[i] != g.args[j] for g in groundings)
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
    live = relaxed_actions(task.actions, task.init)
    by_name: dict[str, list[GroundAction]] = {s.name: [] for s in task.schemas}
    for a, ok in zip(task.actions, live):
        if ok and a.name in by_name:
            by_name[a.name].append(a)
    out: dict[str, SchemaBindings] = {}
    for s in task.schemas:
        n = len(s.params) - getattr(s, "n_hidden", 0)  # `n_hidden` comes with ADL schemas
        acts = by_name[s.name]
        if s.name not in out and all(len(a.args) == n for a in acts):
            out[s.name] = summarise(n, acts, task.objects)
    return out
