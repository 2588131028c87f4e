"""The delete relaxation over ground actions: which actions and atoms are reachable from a
state when deletes are ignored, by a counting fixpoint linear in the task.

`load_task` prunes ground actions with it, the `static` and binding rules read the reachable
atoms and actions, and the planner answers `unsolvable` where a goal atom is out of reach.
(Grounding itself runs the same relaxation lifted, as Datalog: `fss_sat.domain.ground`.)
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from itertools import accumulate

from fss_sat.domain.model import GroundAction


def relaxed_prune(actions: Sequence[GroundAction], init: Iterable[int]) -> tuple[GroundAction, ...]:
    """The ground actions applicable in the delete relaxation from `init`, in their order."""
    return tuple(a for a, live in zip(actions, relaxed_actions(actions, init)) if live)


def relaxed_actions(actions: Sequence[GroundAction], init: Iterable[int]) -> list[bool]:
    """Per ground action, whether it is applicable in the delete relaxation from `init`."""
    need, _ = _relaxed_counts(actions, init)
    starts = accumulate((1 + len(a.cond) for a in actions), initial=0)  # each action's trigger
    return [need[k] == 0 for _, k in zip(actions, starts)]


def relaxed_atoms(actions: Sequence[GroundAction], init: Iterable[int]) -> set[int]:
    """The feature indices reachable in the delete relaxation from `init` (init included)."""
    return _relaxed_counts(actions, init)[1]


def _relaxed_counts(actions: Sequence[GroundAction], init: Iterable[int]) -> tuple[list[int], set[int]]:
    """A counting fixpoint, linear in the task: a trigger per action (its positive preconditions)
    and per conditional effect (its action's positive preconditions and its own), each adding
    its adds once every atom it waits on is reached. Returns the atoms each trigger still
    waits on (0: fired; triggers in action order, each action's before its effects') and the
    reached atoms."""
    need: list[int] = []
    adds: list[tuple[int, ...]] = []
    waiting: dict[int, list[int]] = {}
    for a in actions:
        triggers = [(a.pre_pos, a.add)]
        triggers += [((*a.pre_pos, *e.pos), e.add) for e in a.cond]
        for pre, add in triggers:
            k = len(need)
            atoms = set(pre)
            for f in atoms:
                if f in waiting:
                    waiting[f].append(k)
                else:
                    waiting[f] = [k]
            need.append(len(atoms))
            adds.append(add)
    reached: set[int] = set()
    todo = list(dict.fromkeys(init))
    for k, n in enumerate(need):
        if n == 0:
            todo.extend(adds[k])
    while todo:
        f = todo.pop()
        if f in reached:
            continue
        reached.add(f)
        for k in waiting.get(f, ()):
            need[k] -= 1
            if need[k] == 0:
                todo.extend(adds[k])
    return need, reached
