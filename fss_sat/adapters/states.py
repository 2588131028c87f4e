"""Full-state assembly for `ConstrainedEstimator`: the atoms a state holds beyond the features.

A constrained state holds every feature, every static atom (its `:init` value) and every
ground `:derived` atom (its value computed from the features). `load_task` keeps neither the
static groundings nor a table of derived atoms, so they are rebuilt here from the task; `_key`
normalises an estimator's atom spelling to the task's.
"""

from __future__ import annotations

import itertools
from typing import Any

from fss_sat.domain import Task
from fss_sat.errors import InputError
from fss_sat.features import Atom


def _static_groundings(task: Task) -> list[str]:
    """Every type-consistent grounding of every static predicate, in domain and object order."""
    out = []
    for p in task.predicates:
        if not p.fluent:
            domains = [task.objects_of(types) for _, types in p.params]
            out += [str(Atom(p.name, combo)) for combo in itertools.product(*domains)]
    return out


def _derived_table(task: Task) -> dict[str, Any]:
    """Ground derived atom name -> its DNF over the features (`fss_sat.domain.dnf`), for every
    type-consistent grounding of every `:derived` predicate; {} without any.

    `load_task` compiles these DNFs into the conditions that use them and keeps no table, so
    they are compiled again here from the domain text, exactly as `load_task` does.
    """
    derived = sorted(p.name for p in task.predicates if p.derived)
    if not derived:
        return {}
    import warnings

    from fss_sat.domain.derived import DerivedTable
    from fss_sat.domain.instantiate import Grounder
    from fss_sat.domain.normalise import Lifter
    from fss_sat.domain.parse import parse
    from fss_sat.domain.stages import lift_domain
    from fss_sat.domain.tree import names_under

    if not task.domain_text:
        raise InputError(f"{task.name}: the task keeps no domain text to evaluate its derived predicates")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # load_task has warned about the same text already
        _, dtree, _ = parse(task.domain_text, task.domain_path, "domain")
    fluent = frozenset(p.name for p in task.predicates if p.fluent)
    names = frozenset(derived)
    lifter = Lifter(
        task.domain_path, {p.name: p.arity for p in task.predicates}, frozenset(c.name for c in names_under(dtree, "constants")),
        names, task.objects_of,
        lambda atom: None if atom.predicate in fluent or atom.predicate in names or atom.predicate == "="
        else Atom(atom.predicate, atom.args) in task.static_atoms,
    )
    _, rules, _ = lift_domain(dtree, lifter)
    grounder = Grounder(task.objects, task.object_types, task.types, fluent, {a: i for i, a in enumerate(task.atoms)},
                        task.static_atoms)
    table = DerivedTable(rules, grounder, derived)
    out: dict[str, Any] = {}
    for p in task.predicates:
        if p.derived:
            for combo in itertools.product(*(task.objects_of(types) for _, types in p.params)):
                atom = Atom(p.name, combo)
                out[str(atom)] = table.value(atom)
    return out


def _key(name: str) -> str:
    return str(name).replace(" ", "").lower()
