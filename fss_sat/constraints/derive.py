"""Derive a task's constraints from its rule sources, in a fixed order.

Rules: `static` (relaxed reachability), `invariants` (monotonicity invariant synthesis),
`h2` (h^2 mutexes, optional), `cooc` (pairwise co-occurrence mutexes from states: the
reachable states by default, or observed states), `cycles` (acyclic relations, all cycle
lengths). The default is `DEFAULT_RULES`, every rule but the optional `h2` (so the golden
encodings stay as they are); `cooc` from observed states is only as sound as the observations.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from fss_sat.constraints.base import Constraint, ConstraintConfig
from fss_sat.domain import Task
from fss_sat.errors import InputError, StateSpaceError

RULES = ("static", "invariants", "h2", "cooc", "cycles")
DEFAULT_RULES = ("static", "invariants", "cooc", "cycles")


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
) -> tuple[Constraint, ...]:
    """Every constraint of the selected rules, deterministic in order and content.

    Without `cooc_states`, `cooc` uses the BFS-reachable states and is skipped (not guessed)
    when there are more than `config.cooc_max_states`. `reachable` saves that BFS when the
    caller already ran it: the `StateSpace`, or an int N when BFS stopped past N states.
    """
    cfg = config or ConstraintConfig()
    chosen = parse_rules(rules)
    from fss_sat.constraints.static import static_constraints

    static = static_constraints(task)
    invariants: tuple[Constraint, ...] = ()
    if "invariants" in chosen or "cycles" in chosen:
        from fss_sat.constraints.invariants import invariant_constraints

        invariants = invariant_constraints(task)
    out: list[Constraint] = []
    if "static" in chosen:
        out.extend(static)
    if "invariants" in chosen:
        out.extend(invariants)
    if "h2" in chosen:
        from fss_sat.constraints.h2 import h2_constraints

        out.extend(h2_constraints(task, cfg))
    if "cooc" in chosen:
        out.extend(_cooc(task, cooc_states, cfg, reachable))
    if "cycles" in chosen:
        from fss_sat.constraints.cycles import cycle_constraints

        out.extend(cycle_constraints(task, (*static, *invariants)))
    return tuple(out)


def _cooc(task: Task, states: np.ndarray | None, cfg: ConstraintConfig, reachable: Any = None) -> tuple[Constraint, ...]:
    from fss_sat.constraints.cooccurrence import cooccurrence_constraints

    if states is not None:
        return cooccurrence_constraints(task, states, source="observed states")
    from fss_sat.statespace import StateSpace

    if isinstance(reachable, int) and reachable >= cfg.cooc_max_states:
        return ()  # the caller's BFS already passed the cap
    if isinstance(reachable, StateSpace):
        if len(reachable) > cfg.cooc_max_states:
            return ()
        return cooccurrence_constraints(task, reachable.bit_matrix(), source="reachable states")
    try:
        space = StateSpace.build(task, max_states=cfg.cooc_max_states)
    except StateSpaceError:
        return ()
    return cooccurrence_constraints(task, space.bit_matrix(), source="reachable states")

