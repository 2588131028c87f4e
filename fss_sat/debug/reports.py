"""Value types of `fss_sat.debug`: violations, explanations and check reports.

Frozen dataclasses with `describe()` / `to_json()`; `ARROW` and the `StageProgress` callback
type of `check` live here too, so every debug module shares them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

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
    over the reachable states). `wrong_atoms` (`atom: why`) are the static and derived atoms
    the state gets wrong (`judge_atoms`); any of them makes the state invalid.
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
    wrong_atoms: tuple[str, ...] = ()
    features_valid: bool | None = None  # the verdict on the features alone (None: same as `valid`)

    def to_json(self) -> dict:
        return {
            "valid": self.valid,
            "check": self.check,
            "wrong_atoms": list(self.wrong_atoms),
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
