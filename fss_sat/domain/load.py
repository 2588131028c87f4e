"""Load a PDDL domain and problem and ground them into a `Task`.

Supported: STRIPS with `:typing` (type hierarchies and `either`), constants, negative
preconditions and equality, and ADL: `forall`, `exists`, `or`, `imply` and negated formulas
in preconditions, effect conditions and goals, `forall`/`when` effects, and stratified
`:derived` predicates (normal form: `fss_sat.domain.normalise`, `lift`; grounding:
`instantiate`, `derived`). Numeric fluents, durative actions and non-deterministic or
probabilistic effects raise `PddlError` naming the construct and FILE:LINE:COL.

The `pddl` package keeps declarations in frozensets, so declaration order (which fixes the
canonical feature order) and source positions (for error messages) are read from the parse
tree (see `fss_sat.domain.parse`; `:init` and goal atoms: `fss_sat.domain.facts`).
"""

from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

from fss_sat.domain import dnf as D
from fss_sat.domain.costs import DomainCosts, ProblemCosts, ground_cost
from fss_sat.domain.facts import goal_facts, init_facts, static_truth
from fss_sat.domain.goal import Goal, goal_of
from fss_sat.domain.ground import relaxed_groundings, relaxed_prune
from fss_sat.domain.indexer import FeatureIndexer, ground_simple, is_simple
from fss_sat.domain.instantiate import Grounder, Instance, assemble, goal_from
from fss_sat.domain.lenient import NameMap
from fss_sat.domain.lift import Axioms, lift_action, lift_derived, lift_goal
from fss_sat.domain.model import ROOT_TYPE, ActionSchema, GroundAction, LiftedLiteral, PredicateSchema, Task, is_subtype
from fss_sat.domain.normalise import Lifter
from fss_sat.domain.parse import parse, read_text
from fss_sat.domain.read_formula import type_union
from fss_sat.domain.tree import direct_names, first_position, names_under, span, subtrees
from fss_sat.domain.validate import validate_domain, warn_negative_init
from fss_sat.errors import GroundingError, PddlError
from fss_sat.features import Atom

_ARITHMETIC = True  # ground simple schemas with `indexer` (tests switch it off to compare)


def load_task(domain: str | Path, problem: str | Path, *, strict: bool = False, reachable_only: bool = True) -> Task:
    """Parse a domain and a problem with the `pddl` package and ground them.

    Each of `domain` and `problem` is a file path, PDDL text (a `str` starting with `(` or
    `;`, or spanning lines, as s3e and unified-planning accept) or a shipped name:
    `load_task("tables", "p01")` (see `fss_sat.shipped`).

    PDDL is case-insensitive: keywords and names are read in lower case (`(AND ...)` as in
    IPC-2000 files). Read leniently, each with one `PddlWarning` per file: a construct whose
    `:requirements` flag is missing (Fast Downward and unified-planning accept it; a problem
    also has its domain's flags), domain sections (`:requirements`, `:types`, `:constants`,
    `:predicates`, `:functions`) in any order (as Fast Downward) and problem sections in any
    order (which both refuse), names that start with a digit (as Fast Downward; every name
    fss_sat shows is the source's) and a type declared twice in `:types` (read as Fast Downward
    does, see `fss_sat.domain.parse`). `strict=True` refuses each of these instead, with the
    `pddl` package's own message where it has one (`fss_sat.domain.parse`).

    Raises `InputError` for missing files, `PddlError` for malformed or unsupported PDDL and
    `GroundingError` when the problem does not fit the domain. Messages name the file (or
    `<domain string>`) with line and column.
    """
    from fss_sat.shipped import resolve_task_paths

    dtext = pddl_text(domain)
    ptext = pddl_text(problem)
    if dtext is None or ptext is None:
        dpath, ppath = resolve_task_paths("" if dtext is not None else domain, "" if ptext is not None else problem)
    if dtext is None:
        dtext = read_text(dpath, "domain")
    else:
        dpath = "<domain string>"
    if ptext is None:
        ptext = read_text(ppath, "problem")
    else:
        ppath = "<problem string>"
    names = NameMap.of(dtext, ptext)  # names that start with a digit, as the `pddl` package holds them
    o = names.original
    domain, dtree, dcosts = parse(dtext, dpath, "domain", strict=strict, names=names)
    validate_domain(dtree, dpath)
    problem, ptree, pcosts = parse(ptext, ppath, "problem", strict=strict, domain=domain, names=names)
    warn_negative_init(ptree, ppath)

    dom_name = o(domain.name)
    if o(problem.domain_name) != dom_name:
        line, col = first_position(ptree, "problem_domain")
        raise GroundingError(
            f"{ppath}:{line}:{col}: problem is for domain '{o(problem.domain_name)}', but {dpath} defines '{dom_name}'"
        )

    types: dict[str, str | None] = {}
    for t, parent in (domain.types or {}).items():
        types[o(t)] = o(parent) if parent else (None if o(t) == ROOT_TYPE else ROOT_TYPE)
    types.setdefault(ROOT_TYPE, None)

    # predicates in declaration order (validate_domain rejects duplicates)
    pred_order = [direct_names(s)[0].name for b in subtrees(dtree, "predicates") for s in subtrees(b, "atomic_formula_skeleton")]
    preds_by_name = {o(p.name): p for p in domain.predicates}

    # objects: domain constants first, then problem objects, in declaration order
    object_types: dict[str, str] = {}
    objects: list[str] = []
    const_pos = names_under(dtree, "constants")
    obj_pos = names_under(ptree, "objects")
    tagged = {o(c.name): tuple(map(o, c.type_tags)) for c in domain.constants}
    tagged_obj = {o(x.name): tuple(map(o, x.type_tags)) for x in problem.objects}
    for pos, tags, path in [(p, tagged, dpath) for p in const_pos] + [(p, tagged_obj, ppath) for p in obj_pos]:
        name = pos.name
        if name in object_types:
            raise GroundingError(f"{path}:{pos.line}:{pos.column}: object '{name}' declared twice")
        tt = type_union(tags.get(name, ()))
        for t in tt:
            if t not in types:
                raise GroundingError(f"{path}:{pos.line}:{pos.column}: object '{name}' has undeclared type '{t}'")
        object_types[name] = tt[0]
        objects.append(name)

    task_types = dict(types)

    # actions and :derived rules in normal form (fss_sat.domain.lift), in declaration order;
    # `forall` preconditions expand over the objects, so this follows the objects
    arity = {p: len(preds_by_name[p].terms) for p in pred_order}
    derived = frozenset(
        direct_names(subtrees(d, "atomic_formula_skeleton")[0])[0].name for d in subtrees(dtree, "derived_predicates")
    )
    # fluent: named by some effect; a static atom over objects is decided from :init already
    changed = {
        n.children[1].value.lower() for e in subtrees(dtree, "p_effect") for n in subtrees(e, "atomic_formula_term")
        if n.children[1].type != "EQUAL_OP"
    } - derived
    truth = static_truth([(p, tuple(a)) for p, a, _, _ in init_facts(ptree)], frozenset(pred_order) - changed - derived)
    lifter = Lifter(
        dpath, arity, frozenset(p.name for p in const_pos), derived,
        lambda union: _objects_of(objects, object_types, task_types, union),
        static=truth, types=frozenset(task_types), matches=truth,
    )
    axioms = Axioms()
    schemas, rules, action_pos = _lift(dtree, lifter, axioms)
    predicates: list[PredicateSchema] = []
    for pname in pred_order:
        p = preds_by_name[pname]
        params = tuple((f"?{o(v.name)}", type_union(map(o, v.type_tags))) for v in p.terms)
        predicates.append(PredicateSchema(pname, params, pname in changed, pname in derived))
    # derived predicates made for effect conditions past the budget (`lift.Axioms`), after the declared ones
    predicates.extend(PredicateSchema(name, params, False, True) for name, params in axioms.heads.items())
    derived = derived | frozenset(axioms.heads)
    pred_map = {p.name: p for p in predicates}

    def check_atom(pred: str, args: Sequence[str], where: str) -> None:
        if pred not in pred_map:
            raise GroundingError(f"{where}: undeclared predicate '{pred}'")
        p = pred_map[pred]
        if len(args) != p.arity:
            raise GroundingError(f"{where}: predicate '{pred}' takes {p.arity} arguments, got {len(args)}")
        for a, (var, ptypes) in zip(args, p.params):
            if a not in object_types:
                raise GroundingError(f"{where}: undeclared object '{a}' in {pred}({','.join(args)})")
            if not any(is_subtype(task_types, object_types[a], t) for t in ptypes):
                raise GroundingError(
                    f"{where}: type mismatch in {pred}({','.join(args)}): '{a}' is a {object_types[a]}, "
                    f"parameter {var} of '{pred}' expects {' or '.join(ptypes)}"
                )

    # init atoms with positions, in source order
    init_atoms: list[Atom] = []
    for pos_pred, args, line, col in init_facts(ptree):
        check_atom(pos_pred, args, f"{ppath}:{line}:{col}")
        if pos_pred in derived:
            raise GroundingError(f"{ppath}:{line}:{col}: derived predicate '{pos_pred}' cannot be listed in :init")
        init_atoms.append(Atom(pos_pred, tuple(args)))
    for pred, args, line, col in goal_facts(ptree):
        check_atom(pred, args, f"{ppath}:{line}:{col}")

    # features: every type-consistent grounding of every fluent predicate, canonical order
    atoms: list[Atom] = []
    for p in predicates:
        if not p.fluent:
            continue
        domains = [_objects_of(objects, object_types, task_types, t) for _, t in p.params]
        for combo in itertools.product(*domains):
            atoms.append(Atom(p.name, tuple(combo)))
    index = {a: i for i, a in enumerate(atoms)}

    static_true = frozenset(a for a in init_atoms if not pred_map[a.predicate].fluent)
    init = tuple(sorted({index[a] for a in init_atoms if pred_map[a.predicate].fluent}))

    fluent = frozenset(p.name for p in predicates if p.fluent)
    grounder = Grounder(objects, object_types, task_types, fluent, index, static_true)
    if derived:
        from fss_sat.domain.derived import DerivedTable

        DerivedTable(rules, grounder, sorted(derived))  # installs itself as grounder.derived
    bindings = None
    if reachable_only:
        init_fluent = [a for a in init_atoms if pred_map[a.predicate].fluent]
        bindings = relaxed_groundings(
            schemas, objects, object_types, task_types, pred_map, init_fluent, static_true, rules if derived else ()
        )
    ground = _ground_actions(
        schemas, objects, object_types, task_types, pred_map, index, static_true, dpath, grounder, action_pos, bindings
    )
    names = [s.name for s in schemas]
    if reachable_only and (derived or len(set(names)) < len(names) or any(s.n_hidden for s in schemas)):
        ground = relaxed_prune(ground, init)  # else the bindings were exactly the relaxed-reachable ones
    if pcosts.metric:
        ground = with_costs(ground, dcosts, pcosts)
    goal_lifter = Lifter(ppath, arity, frozenset(objects), derived, lifter.objects_of, lifter.static, lifter.types,
                         lifter.matches)
    return Task(
        domain_name=dom_name,
        problem_name=o(problem.name),
        domain_path=dpath,
        problem_path=ppath,
        types=task_types,
        objects=tuple(objects),
        object_types=object_types,
        predicates=tuple(predicates),
        schemas=tuple(schemas),
        atoms=tuple(atoms),
        static_atoms=static_true,
        actions=ground,
        init=init,
        domain_text=dtext,
        problem_text=ptext,
        goal=_goal(problem.goal, ptree, goal_lifter, grounder, o),
        static_init=tuple(dict.fromkeys(a for a in init_atoms if not pred_map[a.predicate].fluent)),
        init_span=span(ptree, "init"),
        cost_metric=pcosts.metric,
    )


def with_costs(actions: Sequence[GroundAction], dcosts: DomainCosts, pcosts: ProblemCosts) -> tuple[GroundAction, ...]:
    """`actions` with the costs of the metric (`costs.ground_cost`; 0 for an action without increase)."""
    from dataclasses import replace

    out = []
    for a in actions:
        terms = dcosts.actions.get(a.name, ())
        out.append(replace(a, cost=ground_cost(terms, a.args, pcosts.values, a.name) if terms else 0))
    return tuple(out)


def _objects_of(objects, object_types, types, union: tuple[str, ...]) -> list[str]:
    return [o for o in objects if any(is_subtype(types, object_types[o], t) for t in union)]


def pddl_text(arg: str | Path) -> str | None:
    """`arg` itself when it is PDDL text rather than a path or a name, else None."""
    if not isinstance(arg, str):
        return None
    head = arg.lstrip()
    if head.startswith(("(", ";")) or "\n" in arg:
        return arg
    return None


def _lift(dtree, lifter: Lifter, axioms: Axioms | None = None):
    """`(schemas, derived rules, action name -> FILE:LINE:COL)` of a domain, in source order;
    the rules end with those of the derived predicates made for effect conditions (`axioms`
    collects them, with their parameters)."""
    schemas: list[ActionSchema] = []
    action_pos: dict[str, str] = {}
    axioms = axioms if axioms is not None else Axioms()
    try:
        for a in subtrees(dtree, "action_def"):
            pos = direct_names(a)[0]
            action_pos[pos.name] = f"{lifter.path}:{pos.line}:{pos.column}"
            schemas.extend(lift_action(a, lifter, axioms))
        rules = [r for d in subtrees(dtree, "derived_predicates") for r in lift_derived(d, lifter, axioms)] + axioms.rules
    except RecursionError:
        raise PddlError(f"{lifter.path}:1:1: domain is nested too deeply to normalise") from None
    return schemas, rules, action_pos


def _goal(formula, ptree, lifter: Lifter, grounder: Grounder, original=str.lower) -> Goal:
    """The goal: `goal_of` for a conjunction of literals without derived atoms, else normalised
    (`original`: a name of the `pddl` package's formula as the source spells it)."""
    goal = goal_of(formula, grounder.index, grounder.static_true, original)
    heads = {n.children[1].value.lower() for g in subtrees(ptree, "goal") for n in subtrees(g, "atomic_formula_term")
             if n.children[1].type != "EQUAL_OP"}
    if not goal.unsupported and not heads & lifter.derived:
        return goal
    try:
        return goal_from(lift_goal(subtrees(ptree, "goal")[0], lifter), grounder)
    except RecursionError:
        raise PddlError(f"{lifter.path}:1:1: the goal is nested too deeply to normalise") from None
    except D.TooLarge as exc:
        return Goal((), (), False, f"the goal has {exc} in disjunctive normal form")


def _ground_actions(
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
    indexer = FeatureIndexer(list(pred_map.values()), objects, grounder.objects_of) if _ARITHMETIC else None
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
        if indexer is not None and is_simple(s, same_name[s.name], derived):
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
    domains = [_objects_of(objects, object_types, types, t) for _, t in s.params]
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
