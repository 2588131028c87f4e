"""Ground lifted normal-form schemas into `GroundAction`s over feature indices.

Simple schemas are ground by arithmetic on feature indices (`indexer`); the others become
`Instance`s (precondition DNF, effects) and `instantiate.assemble` merges the instances of
one ground action. `load_task`'s grounding stage calls `ground_actions`.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

from fss_sat.domain import dnf as D
from fss_sat.domain.instantiate import Grounder, Instance, assemble
from fss_sat.domain.model import ActionSchema, GroundAction, LiftedLiteral, is_subtype
from fss_sat.errors import GroundingError
from fss_sat.features import Atom

ARITHMETIC = True  # ground simple schemas with `indexer` (tests switch it off to compare)
ARITHMETIC_MIN_ROWS = 2000
"""A simple schema with fewer bindings is ground by the generic path: below this, importing numpy
for `indexer` costs more than it saves (start-up of `fss-sat features` on small problems)."""


def objects_of(objects, object_types, types, union: tuple[str, ...]) -> list[str]:
    """The objects (in declaration order) whose type is in the type `union` or below it."""
    return [o for o in objects if any(is_subtype(types, object_types[o], t) for t in union)]


def ground_actions(
    schemas, objects, object_types, types, pred_map, index, static_true, dpath, grounder=None, action_pos=None, bindings=None
):
    """Ground every schema over `bindings` (per schema, from `ground.relaxed_groundings`: they
    pass the static checks already), or when None over every type-consistent binding, pruning
    by static preconditions.

    Simple schemas are ground by arithmetic on feature indices (`indexer`); the others become
    `Instance`s (precondition DNF, effects) and `instantiate.assemble` merges the instances of
    one ground action (precondition disjuncts, hidden `exists` parameters). The result is
    ordered by schema, then by argument objects.
    """
    if grounder is None:
        fluent = frozenset(p.name for p in pred_map.values() if p.fluent)
        grounder = Grounder(objects, object_types, types, fluent, index, static_true)
    where = dict(action_pos or {})
    for s in schemas:
        where.setdefault(s.name, dpath)
    derived = frozenset(p.name for p in pred_map.values() if p.derived)
    same_name = Counter(s.name for s in schemas)
    indexer = None
    simple: dict[str, list[GroundAction]] = {}
    instances: list[Instance] = []
    effect_cache: dict = {}
    for k, s in enumerate(schemas):
        var_pos = {v: i for i, (v, _) in enumerate(s.params)}
        fluent_pre = [
            lit for lit in s.precondition
            if lit.atom.predicate != "=" and (pred_map[lit.atom.predicate].fluent or pred_map[lit.atom.predicate].derived)
        ]
        rows = bindings[k] if bindings is not None else _cross_product(s, var_pos, objects, object_types, types,
                                                                        pred_map, static_true)
        if ARITHMETIC and (bindings is None or len(rows) >= ARITHMETIC_MIN_ROWS):
            from fss_sat.domain.indexer import FeatureIndexer, ground_simple, is_simple

            if is_simple(s, same_name[s.name], derived):
                if indexer is None:
                    indexer = FeatureIndexer(list(pred_map.values()), objects, grounder.objects_of)
                simple[s.name] = ground_simple(s, list(rows), fluent_pre, indexer, where[s.name])
                continue
        for b in rows:
            inst = _instantiate(s, b, var_pos, fluent_pre, grounder, where[s.name], effect_cache)
            if inst is not None:
                instances.append(inst)
    rank = {name: i for i, name in enumerate(where)}
    merged: dict[str, list[GroundAction]] = {}
    for a in assemble(instances, rank, {o: i for i, o in enumerate(objects)}, where):
        merged.setdefault(a.name, []).append(a)
    merged.update(simple)
    return tuple(a for name in sorted(merged, key=rank.__getitem__) for a in merged[name])


def _cross_product(s: ActionSchema, var_pos, objects, object_types, types, pred_map, static_true):
    """The bindings of `s` over its parameter types whose static and `=` preconditions hold,
    lexicographic in object order; each check runs at the depth where its variables are bound."""
    domains = [objects_of(objects, object_types, types, t) for _, t in s.params]
    checks: list[list[LiftedLiteral]] = [[] for _ in range(len(s.params) + 1)]
    for lit in s.precondition:
        p = pred_map.get(lit.atom.predicate)
        if lit.atom.predicate == "=" or not (p.fluent or p.derived):
            depth = max((var_pos[a] + 1 for a in lit.atom.args if a in var_pos), default=0)
            checks[depth].append(lit)

    def holds(lit: LiftedLiteral, binding: Sequence[str]) -> bool:
        args = tuple(binding[var_pos[a]] if a in var_pos else a for a in lit.atom.args)
        truth = args[0] == args[1] if lit.atom.predicate == "=" else Atom(lit.atom.predicate, args) in static_true
        return truth == lit.positive

    def rec(binding: list[str]):
        depth = len(binding)
        if not all(holds(lit, binding) for lit in checks[depth]):
            return
        if depth == len(s.params):
            yield tuple(binding)
            return
        for o in domains[depth]:
            binding.append(o)
            yield from rec(binding)
            binding.pop()

    return rec([])


def _instantiate(s: ActionSchema, binding, var_pos, fluent_pre, grounder: Grounder, where: str, cache: dict) -> Instance | None:
    """One binding of `s`: None when its precondition can never hold. Effects depend only on
    the visible parameters, so they are ground once per ground action (`cache`)."""
    env = {v: binding[i] for v, i in var_pos.items()}
    owner = f"{where}: action '{s.name}'"
    try:
        pre = grounder.conjunction(fluent_pre, env)
    except D.TooLarge as exc:
        raise GroundingError(f"{owner}: precondition has {exc}") from None
    if not pre:
        return None
    args = tuple(binding[: len(s.params) - s.n_hidden])
    key = (s.name, args)
    if key not in cache:
        try:
            cache[key] = (
                grounder.adds(s.add, env, owner),
                grounder.deletes(s.delete, env),
                tuple(grounder.effects(s.cond_effects, env, owner)),
            )
        except D.TooLarge as exc:
            raise GroundingError(f"{owner}: an effect condition has {exc}") from None
    add, dele, effs = cache[key]
    return Instance(s.name, args, pre, add, dele, effs)
