"""Value types of lifted monotonicity invariants: `InvariantPart` and `Invariant`.

A part is one predicate with its arguments mapped to invariant parameters, at most one of
them `COUNTED` (free within an instance); an invariant is a set of parts sharing parameters.
Synthesis lives in `fss_sat.constraints.invariants`, the balance proof in
`fss_sat.constraints.balance` (on schemas normalised by `fss_sat.constraints.normal_schemas`,
restricted to the bindings `fss_sat.constraints.bindings` finds reachable).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

COUNTED = -1
"""Marker in `InvariantPart.args` for the counted (existentially free) argument."""

_NAMES = ("?x", "?y", "?z", "?w", "?v", "?u", "?t", "?s", "?r", "?q")


def _var_name(i: int) -> str:
    return _NAMES[i] if i < len(_NAMES) else f"?p{i}"


# ---------------------------------------------------------------- value types


@dataclass(frozen=True, slots=True, order=True)
class InvariantPart:
    """One predicate of an invariant.

    `args[j]` is the index of the invariant parameter at argument position `j`, or `COUNTED`
    for the at most one argument that ranges freely within an instance.
    """

    predicate: str
    args: tuple[int, ...]

    @property
    def counted(self) -> int | None:
        """Position of the counted argument, or None when every argument is a parameter."""
        return self.args.index(COUNTED) if COUNTED in self.args else None

    @property
    def param_positions(self) -> tuple[int, ...]:
        """Argument position of each invariant parameter, in parameter order."""
        pos = [0] * sum(1 for a in self.args if a != COUNTED)
        for j, k in enumerate(self.args):
            if k != COUNTED:
                pos[k] = j
        return tuple(pos)

    def instance(self, atom_args: Sequence[str]) -> tuple[str, ...]:
        """The parameter values of the instance a ground atom of this predicate belongs to."""
        return tuple(atom_args[j] for j in self.param_positions)

    def render(self, names: Sequence[str], counted: str) -> str:
        return f"{self.predicate}({','.join(counted if k == COUNTED else names[k] for k in self.args)})"


@dataclass(frozen=True, slots=True)
class Invariant:
    """A lifted at-most-one invariant: parameter names and parts, at most one part per predicate.

    `excluded` lists parameter bindings whose instance has two true initial atoms: the balance
    proof is per instance, so the claim holds for every other binding (as in Fast Downward).
    """

    parameters: tuple[str, ...]
    parts: tuple[InvariantPart, ...]
    excluded: tuple[tuple[str, ...], ...] = ()

    @property
    def predicates(self) -> tuple[str, ...]:
        return tuple(p.predicate for p in self.parts)

    def part(self, predicate: str) -> InvariantPart | None:
        for p in self.parts:
            if p.predicate == predicate:
                return p
        return None

    def describe(self, binding: Sequence[str] = ()) -> str:
        """`{...}` plus ` for ?x=a` when a ground binding of the parameters is given."""
        if not binding:
            return str(self)
        return f"{self} for {', '.join(f'{n}={v}' for n, v in zip(self.parameters, binding))}"

    def __str__(self) -> str:
        """Parts in order; each counted argument gets its own name after the parameters'."""
        fresh = (n for i in itertools.count(len(self.parameters)) if (n := _var_name(i)) not in self.parameters)
        return "{" + ", ".join(
            p.render(self.parameters, next(fresh) if p.counted is not None else "") for p in self.parts
        ) + "}"
