"""Derive a task's constraints from its rule sources, in a fixed order.

Rules: `static` (relaxed reachability), `invariants` (monotonicity invariant synthesis),
`h2` (h^2 mutexes, optional), `cooc` (pairwise co-occurrence mutexes from states: the
reachable states by default, or observed states), `cycles` (acyclic relations, all cycle
lengths). The default is `DEFAULT_RULES`, every rule but the optional `h2` (so the golden
encodings stay as they are); `cooc` from observed states is only as sound as the observations.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from fss_sat.constraints.base import Constraint, ConstraintConfig
from fss_sat.domain import Task
from fss_sat.errors import InputError, StateSpaceError

if TYPE_CHECKING:  # observed states are arrays; the default rules load no numpy on small tasks
    import numpy as np

RULES = ("static", "invariants", "h2", "cooc", "cycles")
DEFAULT_RULES = ("static", "invariants", "cooc", "cycles")

Progress = Callable[[str, float, float | None], None]  # (stage, done, total or None)


def parse_rules(text: str | Sequence[str] | None) -> tuple[str, ...]:
    """`"static,cycles"` or a sequence to a validated tuple in canonical rule order."""
    if text is None:
        return DEFAULT_RULES
    items = [r.strip() for r in (text.split(",") if isinstance(text, str) else text) if r.strip()]
    for r in items:
        if r not in RULES:
            raise InputError(f"unknown rule '{r}': choose from {', '.join(RULES)}")
    if not items:
        raise InputError("--rules is empty")
    return tuple(r for r in RULES if r in items)


def derive_constraints(
    task: Task,
    *,
    rules: str | Sequence[str] | None = None,
    cooc_states: np.ndarray | None = None,
    config: ConstraintConfig | None = None,
    reachable: Any = None,
    progress: Progress | None = None,
) -> tuple[Constraint, ...]:
    """Every constraint of the selected rules, deterministic in order and content.

    Without `cooc_states`, `cooc` uses the BFS-reachable states and is skipped (not guessed)
    when there are more than `config.cooc_max_states` states, or states x features past
    `config.cooc_max_cells` (the BFS stops as soon as its layer
    growth forecasts that: `statespace.search(forecast=True)`) and, without a BFS at all, when
    the task has more than `config.cooc_max_actions` ground actions. `reachable` saves that BFS when the
    caller already ran it: the `StateSpace`, or an int N when BFS stopped past N states.

    `progress(stage, done, total)` is called as each rule starts and ends (`static`,
    `invariants`, `h2` per pass with the reached atoms, `cooc BFS` per layer with the states
    so far, `cycles`; `total` None when unknown). The library never prints.
    """
    cfg = config or ConstraintConfig()
    chosen = parse_rules(rules)
    report = progress if progress is not None else _quiet
    from fss_sat.constraints.static import static_constraints

    report("static", 0, 1)
    static = static_constraints(task)
    report("static", 1, 1)
    invariants: tuple[Constraint, ...] = ()
    if "invariants" in chosen or "cycles" in chosen:
        from fss_sat.constraints.invariants import invariant_constraints

        report("invariants", 0, 1)
        invariants = invariant_constraints(task)
        report("invariants", 1, 1)
    out: list[Constraint] = []
    if "static" in chosen:
        out.extend(static)
    if "invariants" in chosen:
        out.extend(invariants)
    if "h2" in chosen:
        from fss_sat.constraints.h2 import h2_constraints

        out.extend(h2_constraints(task, cfg, progress=lambda done, total: report("h2", done, total)))
    if "cooc" in chosen:
        out.extend(_cooc(task, cooc_states, cfg, reachable, lambda done, total: report("cooc BFS", done, total)))
    if "cycles" in chosen:
        from fss_sat.constraints.cycles import cycle_constraints

        report("cycles", 0, 1)
        out.extend(cycle_constraints(task, (*static, *invariants)))
        report("cycles", 1, 1)
    return tuple(out)


def _quiet(stage: str, done: float, total: float | None = None) -> None:
    pass


def _cooc(task: Task, states: np.ndarray | None, cfg: ConstraintConfig, reachable: Any = None,
          progress: Callable[[int, int | None], None] | None = None) -> tuple[Constraint, ...]:
    from fss_sat.constraints.cooccurrence import bit_cooccurrence_constraints, cooccurrence_constraints

    if states is not None:
        return cooccurrence_constraints(task, states, source="observed states")
    from fss_sat.bfs import search
    from fss_sat.packed import unpack_rows
    from fss_sat.statespace import StateSpace

    cap = min(cfg.cooc_max_states, cfg.cooc_max_cells // max(1, task.n_features))
    if isinstance(reachable, int) and reachable >= cap:
        return ()  # the caller's BFS already passed the cap
    if isinstance(reachable, StateSpace):
        if len(reachable) > cap:
            return ()
        return cooccurrence_constraints(task, reachable.bit_matrix(), source="reachable states")
    if len(task.actions) > cfg.cooc_max_actions:
        return ()  # a BFS this wide passes the state cap long before it ends (grids: 50k actions)
    try:
        found = search(task, max_states=cap, forecast=True, progress=progress)
    except StateSpaceError:
        return ()
    if found.rows is not None:  # a small search: its states are ints, numpy is not needed
        return bit_cooccurrence_constraints(task, found.rows, source="reachable states")
    return cooccurrence_constraints(task, unpack_rows(found.words, task.n_features), source="reachable states")

