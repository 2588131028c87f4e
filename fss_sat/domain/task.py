"""`Task`: a grounded planning task, the object every part of fss_sat works on.

Features (the fluent ground atoms, in canonical order) name the columns of every array API;
the task also holds the static atoms, the ground actions, the initial state, the goal, and
what `with_init` needs to write the problem back as PDDL.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from fss_sat.domain import dnf as D
from fss_sat.domain.model import ActionSchema, GroundAction, PredicateSchema, is_subtype
from fss_sat.errors import InputError
from fss_sat.features import Atom, parse_atom

if TYPE_CHECKING:
    import numpy as np

    from fss_sat.domain.goal import Goal

_GOAL_LOCK = threading.Lock()  # a lazily grounded goal is computed once, whichever thread asks first


@dataclass(frozen=True, eq=False)
class Task:
    """A grounded planning task: features in canonical order, static atoms, actions, init.

    `features[i]` names column i of every array API in fss_sat.
    """

    domain_name: str
    problem_name: str
    domain_path: str
    problem_path: str
    types: Mapping[str, str | None]
    objects: tuple[str, ...]
    object_types: Mapping[str, str]
    predicates: tuple[PredicateSchema, ...]
    schemas: tuple[ActionSchema, ...]
    atoms: tuple[Atom, ...]
    static_atoms: frozenset[Atom]
    actions: tuple[GroundAction, ...]
    init: tuple[int, ...]
    domain_text: str = ""  # the PDDL sources, for planners and `with_init`
    problem_text: str = ""
    goal_spec: Goal | Callable[[], Goal] | None = field(default=None, repr=False)  # see `goal`
    static_init: tuple[Atom, ...] = ()  # true static atoms in `:init` source order
    init_span: tuple[int, int] | None = None  # characters of the `(:init ...)` block in problem_text
    derived_values: Mapping[Atom, tuple[tuple[int, ...], ...]] = field(default_factory=dict, repr=False)  # DNFs
    numeric_init: tuple[str, ...] = ()  # the `(= (f ...) n)` entries of `:init`, kept by `with_init`
    cost_metric: bool = False  # `(:metric minimize (total-cost))`: `GroundAction.cost` is the file's
    timings: Mapping[str, float] = field(default_factory=dict, repr=False)  # seconds per `load_task` stage
    features: tuple[str, ...] = field(init=False)
    index: Mapping[str, int] = field(init=False)
    canonical: tuple[int, ...] = field(init=False)  # per action: index of its first copy (same name)

    def __post_init__(self) -> None:
        names = tuple(str(a) for a in self.atoms)
        object.__setattr__(self, "features", names)
        object.__setattr__(self, "index", {n: i for i, n in enumerate(names)})
        first: dict[str, int] = {}
        object.__setattr__(self, "canonical", tuple(first.setdefault(str(a), k) for k, a in enumerate(self.actions)))

    @property
    def goal(self) -> Goal | None:
        """The problem's goal over features. A goal over derived atoms can take seconds to
        ground into its normal form, and features and constraints never need it, so `load_task`
        may leave it as a function (`goal_spec`) that runs here, once, on first use."""
        spec = self.goal_spec
        if callable(spec):
            with _GOAL_LOCK:
                spec = self.goal_spec
                if callable(spec):
                    spec = spec()
                    object.__setattr__(self, "goal_spec", spec)
        return spec

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["goal_spec"] = self.goal  # a pickled task carries its goal, not the function
        return state

    @property
    def n_features(self) -> int:
        return len(self.features)

    @property
    def name(self) -> str:
        return f"{self.domain_name}/{self.problem_name}"

    def predicate(self, name: str) -> PredicateSchema:
        for p in self.predicates:
            if p.name == name:
                return p
        raise InputError(f"unknown predicate '{name}' in domain '{self.domain_name}'")

    def objects_of(self, types: Iterable[str]) -> tuple[str, ...]:
        """Objects whose type is any of `types` or a subtype, in problem order."""
        wanted = tuple(types)
        return tuple(o for o in self.objects if any(is_subtype(self.types, self.object_types[o], t) for t in wanted))

    def init_bits(self) -> np.ndarray:
        import numpy as np

        bits = np.zeros(self.n_features, dtype=bool)
        bits[list(self.init)] = True
        return bits

    def feature_index(self, name: str) -> int:
        """Column of a feature name; `InputError` naming the atom when it is not a feature."""
        key = name.replace(" ", "").lower()
        if key in self.index:
            return self.index[key]
        raise InputError(f"unknown atom '{name}': not a feature of {self.name}")

    def is_static_name(self, name: str) -> bool:
        """True if `name` is a type-consistent grounding of a predicate that is not a feature:
        a static one, or a derived one (a function of the state; see `is_derived_name`)."""
        try:
            atom = parse_atom(name)
        except InputError:
            return False
        for p in self.predicates:
            if p.name == atom.predicate and not p.fluent and p.arity == len(atom.args):
                return all(
                    a in self.object_types and any(is_subtype(self.types, self.object_types[a], t) for t in types)
                    for a, (_, types) in zip(atom.args, p.params)
                )
        return False

    def is_derived_name(self, name: str) -> bool:
        """True if `name` is a type-consistent grounding of a `:derived` predicate."""
        try:
            atom = parse_atom(name)
        except InputError:
            return False
        return self.is_static_name(name) and any(p.derived and p.name == atom.predicate for p in self.predicates)

    def derived_holds(self, name: str, bits: Sequence[bool] | np.ndarray) -> bool:
        """Whether the ground derived atom `name` is true in the state `bits`, by its rules
        (its DNF over features, `fss_sat.domain.derived`). `InputError` if `name` is not one."""
        if not self.is_derived_name(name):
            raise InputError(f"'{name}' is not a derived atom of {self.name}")
        return D.holds(self.derived_values.get(parse_atom(name), D.FALSE), bits)

    def bits_from_atoms(self, names: Iterable[str]) -> np.ndarray:
        """Bit row with the named features true; unknown atoms raise `InputError`."""
        import numpy as np

        bits = np.zeros(self.n_features, dtype=bool)
        for n in names:
            bits[self.feature_index(n)] = True
        return bits

    def atoms_from_bits(self, bits: Sequence[bool] | np.ndarray) -> tuple[str, ...]:
        import numpy as np

        row = np.asarray(bits, dtype=bool)
        if row.shape != (self.n_features,):
            raise InputError(f"state has shape {row.shape}, expected ({self.n_features},) for {self.name}")
        return tuple(self.features[i] for i in np.flatnonzero(row))

    def applicable(self, bits: np.ndarray) -> tuple[GroundAction, ...]:
        import numpy as np

        b = np.asarray(bits, dtype=bool)
        return tuple(a for a in self.actions if b[list(a.pre_pos)].all() and not b[list(a.pre_neg)].any())

    def apply(self, bits: np.ndarray, action: GroundAction) -> np.ndarray:
        """The successor state: deletes, then adds (conditional effects read `bits`)."""
        import numpy as np

        before = np.asarray(bits, dtype=bool)
        out = np.array(before, dtype=bool, copy=True)
        fired = [e for e in action.cond if before[list(e.pos)].all() and not before[list(e.neg)].any()]
        out[list(action.delete)] = False
        for e in fired:
            out[list(e.delete)] = False
        out[list(action.add)] = True
        for e in fired:
            out[list(e.add)] = True
        return out

    def state_bits(self, state: Mapping[str, Any] | Sequence[bool] | np.ndarray) -> np.ndarray:
        """A full state as a bit row: a dict over every feature (static atoms ignored) or a row.

        Unknown atoms, values other than true/false/0/1 and missing features raise `InputError`.
        """
        import numpy as np

        if not isinstance(state, Mapping):
            row = np.asarray(state)
            if row.shape != (self.n_features,):
                raise InputError(f"state has shape {row.shape}, expected ({self.n_features},) for {self.name}")
            if row.dtype != bool and not np.isin(row, (0, 1)).all():
                raise InputError(f"state of {self.name} has values other than 0 and 1")
            return row.astype(bool)
        bits = np.zeros(self.n_features, dtype=bool)
        seen = np.zeros(self.n_features, dtype=bool)
        for name, value in state.items():
            if not isinstance(value, (bool, np.bool_)) and value not in (0, 1):
                raise InputError(f"atom '{name}': state value {value!r} is not true or false")
            if self.is_static_name(name):
                continue
            i = self.feature_index(name)
            bits[i], seen[i] = bool(value), True
        if not seen.all():
            missing = [self.features[i] for i in np.flatnonzero(~seen)]
            raise InputError(f"state gives no value for '{missing[0]}' ({len(missing)} feature(s) of {self.name} missing)")
        return bits

    def goal_satisfied(self, state: Mapping[str, Any] | Sequence[bool] | np.ndarray) -> bool:
        """Whether a state satisfies the problem's goal."""
        if self.goal is None:
            raise InputError(f"{self.problem_path}: the task has no goal")
        if self.goal.unsupported:
            raise InputError(f"{self.problem_path}: {self.goal.unsupported}")
        return self.goal.satisfied(self.state_bits(state))

    def with_init(self, state: Mapping[str, Any] | Sequence[bool] | np.ndarray) -> str:
        """The problem as PDDL text with `state` as its `:init` (static atoms kept, byte-stable).

        Everything but the `(:init ...)` block is the problem's own text. The block lists the
        true static atoms in source order, then the true features in canonical order, then
        the numeric entries (action costs) of the original `:init`.
        """
        import numpy as np

        from fss_sat.domain.pddl_text import replace_init

        bits = self.state_bits(state)
        if self.init_span is None or not self.problem_text:
            raise InputError(f"{self.name}: the task keeps no problem text to rewrite")
        atoms = [*self.static_init, *(self.atoms[i] for i in np.flatnonzero(bits))]
        return replace_init(self.problem_text, self.init_span, atoms, self.numeric_init)

    def action_by_name(self, name: str) -> GroundAction:
        """The canonical (first) copy of the ground action `name` (case and spaces ignored).

        An action with a disjunctive precondition has several copies (see `GroundAction`);
        use `actions_by_name` for all of them and `applicable_copy` for the one a state allows.
        """
        return self.actions_by_name(name)[0]

    def actions_by_name(self, name: str) -> tuple[GroundAction, ...]:
        """Every copy of the ground action `name`, in action order; `InputError` if none."""
        table = self.__dict__.get("_by_name")
        if table is None:
            grouped: dict[str, list[GroundAction]] = {}
            for a in self.actions:
                grouped.setdefault(str(a), []).append(a)
            table = {k: tuple(v) for k, v in grouped.items()}
            object.__setattr__(self, "_by_name", table)
        copies = table.get(name.replace(" ", "").lower()) if isinstance(name, str) else None
        if not copies:
            raise InputError(f"unknown ground action '{name}' for {self.name}")
        return copies

    def applicable_copy(self, bits: Sequence[bool] | np.ndarray, name: str) -> GroundAction | None:
        """The copy of the ground action `name` whose precondition holds in `bits`, or None.

        Copies have mutually exclusive preconditions, so at most one holds. An unknown name
        raises `InputError`.
        """
        import numpy as np

        b = np.asarray(bits, dtype=bool)
        for a in self.actions_by_name(name):
            if b[list(a.pre_pos)].all() and not b[list(a.pre_neg)].any():
                return a
        return None

    def effects(self, bits: Sequence[bool] | np.ndarray, action: GroundAction) -> tuple[tuple[int, ...], tuple[int, ...]]:
        """`(add, delete)` of `action` in `bits`: its simple effects and those of the conditional
        effects that fire (conditions read in `bits`); delete leaves out what is added (adds win).
        `apply(bits, action)` is `bits` with these deleted, then added."""
        import numpy as np

        before = np.asarray(bits, dtype=bool)
        fired = [e for e in action.cond if before[list(e.pos)].all() and not before[list(e.neg)].any()]
        add = set(action.add).union(*(e.add for e in fired))
        dele = set(action.delete).union(*(e.delete for e in fired)) - add
        return tuple(sorted(add)), tuple(sorted(dele))
