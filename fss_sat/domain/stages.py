"""The stages of `load_task`, each a function from one frozen `LoadContext` to the next.

`read` resolves the sources, `parse` gives the positioned trees (with action costs taken out),
`declare` the types, predicates and objects in declaration order, `lift` the actions and
`:derived` rules in normal form, `facts` the `:init` atoms and the features, `ground` the
ground actions with their costs, and `assemble` the `Task` with its goal. Each stage adds its
own fields (`dataclasses.replace`), so what a stage needs is named, not passed positionally.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from fss_sat.domain import dnf as D
from fss_sat.domain.costs import DomainCosts, ProblemCosts, ground_cost
from fss_sat.domain.facts import goal_facts, init_facts, static_truth
from fss_sat.domain.goal import Goal, goal_of
from fss_sat.domain.ground import relaxed_groundings
from fss_sat.domain.ground_schemas import ground_actions, objects_of
from fss_sat.domain.instantiate import Grounder, goal_from
from fss_sat.domain.lenient import NameMap
from fss_sat.domain.lift import Axioms, lift_action, lift_derived, lift_goal
from fss_sat.domain.model import ROOT_TYPE, ActionSchema, GroundAction, PredicateSchema, is_subtype
from fss_sat.domain.normalise import Lifter
from fss_sat.domain.parse import parse as parse_text
from fss_sat.domain.parse import read_text
from fss_sat.domain.read_formula import type_union
from fss_sat.domain.relaxation import relaxed_prune
from fss_sat.domain.task import Task
from fss_sat.domain.tree import direct_names, first_position, names_under, span, subtrees
from fss_sat.domain.validate import validate_domain, warn_negative_init
from fss_sat.errors import GroundingError, PddlError
from fss_sat.features import Atom


@dataclass(frozen=True, slots=True)
class LoadContext:
    """What the stages of `load_task` know so far (None or empty: not yet computed)."""

    domain: str | Path
    problem: str | Path
    strict: bool = False
    reachable_only: bool = True
    # read
    dtext: str = ""
    ptext: str = ""
    dpath: str = ""
    ppath: str = ""
    # parse
    names: NameMap | None = None
    pddl_domain: Any = None
    pddl_problem: Any = None
    dtree: Any = None
    ptree: Any = None
    dcosts: DomainCosts = field(default_factory=DomainCosts)
    pcosts: ProblemCosts = field(default_factory=ProblemCosts)
    # declare
    types: Mapping[str, str | None] = field(default_factory=dict)
    pred_order: tuple[str, ...] = ()
    objects: tuple[str, ...] = ()
    object_types: Mapping[str, str] = field(default_factory=dict)
    constants: frozenset[str] = frozenset()
    # lift
    lifter: Lifter | None = None
    schemas: tuple[ActionSchema, ...] = ()
    rules: tuple = ()
    action_pos: Mapping[str, str] = field(default_factory=dict)
    predicates: tuple[PredicateSchema, ...] = ()
    # facts
    init_atoms: tuple[Atom, ...] = ()
    atoms: tuple[Atom, ...] = ()
    static_true: frozenset[Atom] = frozenset()
    init: tuple[int, ...] = ()
    # ground
    grounder: Grounder | None = None
    actions: tuple[GroundAction, ...] = ()

    def objects_of(self, union: tuple[str, ...]) -> list[str]:
        return objects_of(self.objects, self.object_types, self.types, union)

    @property
    def original(self):
        """A name of the `pddl` package's objects as the source spells it."""
        return self.names.original

    @property
    def pred_map(self) -> dict[str, PredicateSchema]:
        return {p.name: p for p in self.predicates}

    @property
    def derived(self) -> frozenset[str]:
        return frozenset(p.name for p in self.predicates if p.derived)


def pddl_text(arg: str | Path) -> str | None:
    """`arg` itself when it is PDDL text rather than a path or a name, else None."""
    if not isinstance(arg, str):
        return None
    head = arg.lstrip()
    if head.startswith(("(", ";")) or "\n" in arg:
        return arg
    return None


def read(ctx: LoadContext) -> LoadContext:
    """The two texts and the paths that messages name (`<domain string>` for a text)."""
    from fss_sat.shipped import resolve_task_paths

    dtext, ptext = pddl_text(ctx.domain), pddl_text(ctx.problem)
    dpath, ppath = "<domain string>", "<problem string>"
    if dtext is None or ptext is None:
        d, p = resolve_task_paths("" if dtext is not None else ctx.domain, "" if ptext is not None else ctx.problem)
        if dtext is None:
            dpath, dtext = d, read_text(d, "domain")
        if ptext is None:
            ppath, ptext = p, read_text(p, "problem")
    return replace(ctx, dtext=dtext, ptext=ptext, dpath=str(dpath), ppath=str(ppath))


def parse(ctx: LoadContext) -> LoadContext:
    """Positioned trees and the `pddl` package's objects of both files, checked against each other."""
    names = NameMap.of(ctx.dtext, ctx.ptext)  # names that start with a digit, as the `pddl` package holds them
    domain, dtree, dcosts = parse_text(ctx.dtext, ctx.dpath, "domain", strict=ctx.strict, names=names)
    validate_domain(dtree, ctx.dpath)
    problem, ptree, pcosts = parse_text(ctx.ptext, ctx.ppath, "problem", strict=ctx.strict, domain=domain, names=names)
    warn_negative_init(ptree, ctx.ppath)
    o = names.original
    if o(problem.domain_name) != o(domain.name):
        line, col = first_position(ptree, "problem_domain")
        raise GroundingError(f"{ctx.ppath}:{line}:{col}: problem is for domain '{o(problem.domain_name)}', but "
                             f"{ctx.dpath} defines '{o(domain.name)}'")
    return replace(ctx, names=names, pddl_domain=domain, pddl_problem=problem, dtree=dtree, ptree=ptree,
                   dcosts=dcosts, pcosts=pcosts)


def declare(ctx: LoadContext) -> LoadContext:
    """Types, predicate order and objects (domain constants first), in declaration order."""
    o, domain, problem = ctx.original, ctx.pddl_domain, ctx.pddl_problem
    types: dict[str, str | None] = {}
    for t, parent in (domain.types or {}).items():
        types[o(t)] = o(parent) if parent else (None if o(t) == ROOT_TYPE else ROOT_TYPE)
    types.setdefault(ROOT_TYPE, None)
    pred_order = tuple(direct_names(s)[0].name for b in subtrees(ctx.dtree, "predicates")
                       for s in subtrees(b, "atomic_formula_skeleton"))
    object_types: dict[str, str] = {}
    objects: list[str] = []
    const_pos = names_under(ctx.dtree, "constants")
    tagged = {o(c.name): tuple(map(o, c.type_tags)) for c in domain.constants}
    tagged_obj = {o(x.name): tuple(map(o, x.type_tags)) for x in problem.objects}
    declared = [(p, tagged, ctx.dpath) for p in const_pos] + [(p, tagged_obj, ctx.ppath)
                                                              for p in names_under(ctx.ptree, "objects")]
    for pos, tags, path in declared:
        if pos.name in object_types:
            raise GroundingError(f"{path}:{pos.line}:{pos.column}: object '{pos.name}' declared twice")
        union = type_union(tags.get(pos.name, ()))
        for t in union:
            if t not in types:
                raise GroundingError(f"{path}:{pos.line}:{pos.column}: object '{pos.name}' has undeclared type '{t}'")
        object_types[pos.name] = union[0]
        objects.append(pos.name)
    return replace(ctx, types=types, pred_order=pred_order, objects=tuple(objects), object_types=object_types,
                   constants=frozenset(p.name for p in const_pos))


def lift(ctx: LoadContext) -> LoadContext:
    """Actions and `:derived` rules in normal form (`lift`), and the predicates with what they are.

    A predicate is fluent when some effect names it; a static atom over objects is decided from
    `:init` already. `forall` expands over the objects, so this follows `declare`."""
    o, dtree = ctx.original, ctx.dtree
    preds_by_name = {o(p.name): p for p in ctx.pddl_domain.predicates}
    arity = {p: len(preds_by_name[p].terms) for p in ctx.pred_order}
    derived = frozenset(
        direct_names(subtrees(d, "atomic_formula_skeleton")[0])[0].name for d in subtrees(dtree, "derived_predicates")
    )
    changed = {
        n.children[1].value.lower() for e in subtrees(dtree, "p_effect") for n in subtrees(e, "atomic_formula_term")
        if n.children[1].type != "EQUAL_OP"
    } - derived
    truth = static_truth([(p, tuple(a)) for p, a, _, _ in init_facts(ctx.ptree)],
                         frozenset(ctx.pred_order) - changed - derived)
    lifter = Lifter(ctx.dpath, arity, ctx.constants, derived, ctx.objects_of, static=truth,
                    types=frozenset(ctx.types), matches=truth)
    axioms = Axioms()
    schemas, rules, action_pos = lift_domain(dtree, lifter, axioms)
    predicates = [
        PredicateSchema(name, tuple((f"?{o(v.name)}", type_union(map(o, v.type_tags))) for v in preds_by_name[name].terms),
                        name in changed, name in derived)
        for name in ctx.pred_order
    ]
    # derived predicates made for conditions past the budget (`lift.Axioms`), after the declared ones
    predicates.extend(PredicateSchema(name, params, False, True) for name, params in axioms.heads.items())
    return replace(ctx, lifter=lifter, schemas=tuple(schemas), rules=tuple(rules), action_pos=action_pos,
                   predicates=tuple(predicates))


def lift_domain(dtree, lifter: Lifter, axioms: Axioms | None = None):
    """`(schemas, derived rules, action name -> FILE:LINE:COL)` of a domain, in source order;
    the rules end with those of the derived predicates made for conditions past the budget
    (`axioms` collects them, with their parameters)."""
    schemas: list[ActionSchema] = []
    action_pos: dict[str, str] = {}
    axioms = axioms if axioms is not None else Axioms()
    try:
        for a in subtrees(dtree, "action_def"):
            pos = direct_names(a)[0]
            action_pos[pos.name] = f"{lifter.path}:{pos.line}:{pos.column}"
            schemas.extend(lift_action(a, lifter, axioms))
        rules = [r for d in subtrees(dtree, "derived_predicates") for r in lift_derived(d, lifter, axioms)]
    except RecursionError:
        raise PddlError(f"{lifter.path}:1:1: domain is nested too deeply to normalise") from None
    return schemas, rules + axioms.rules, action_pos


def facts(ctx: LoadContext) -> LoadContext:
    """`:init` and goal atoms checked against the declarations; the features in canonical order
    (every type-consistent grounding of every fluent predicate); static atoms and the init state."""
    pred_map = ctx.pred_map
    derived = ctx.derived

    def check_atom(pred: str, args: Sequence[str], where: str) -> None:
        if pred not in pred_map:
            raise GroundingError(f"{where}: undeclared predicate '{pred}'")
        p = pred_map[pred]
        if len(args) != p.arity:
            raise GroundingError(f"{where}: predicate '{pred}' takes {p.arity} arguments, got {len(args)}")
        for a, (var, ptypes) in zip(args, p.params):
            if a not in ctx.object_types:
                raise GroundingError(f"{where}: undeclared object '{a}' in {pred}({','.join(args)})")
            if not any(is_subtype(ctx.types, ctx.object_types[a], t) for t in ptypes):
                raise GroundingError(
                    f"{where}: type mismatch in {pred}({','.join(args)}): '{a}' is a {ctx.object_types[a]}, "
                    f"parameter {var} of '{pred}' expects {' or '.join(ptypes)}"
                )

    init_atoms: list[Atom] = []
    for pred, args, line, col in init_facts(ctx.ptree):
        check_atom(pred, args, f"{ctx.ppath}:{line}:{col}")
        if pred in derived:
            raise GroundingError(f"{ctx.ppath}:{line}:{col}: derived predicate '{pred}' cannot be listed in :init")
        init_atoms.append(Atom(pred, tuple(args)))
    for pred, args, line, col in goal_facts(ctx.ptree):
        check_atom(pred, args, f"{ctx.ppath}:{line}:{col}")
    atoms = tuple(Atom(p.name, tuple(combo)) for p in ctx.predicates if p.fluent
                  for combo in itertools.product(*(ctx.objects_of(t) for _, t in p.params)))
    index = {a: i for i, a in enumerate(atoms)}
    static_true = frozenset(a for a in init_atoms if not pred_map[a.predicate].fluent)
    init = tuple(sorted({index[a] for a in init_atoms if pred_map[a.predicate].fluent}))
    return replace(ctx, init_atoms=tuple(init_atoms), atoms=atoms, static_true=static_true, init=init)


def ground(ctx: LoadContext) -> LoadContext:
    """Ground actions (only the relaxed-reachable ones under `reachable_only`), with their costs."""
    pred_map, derived = ctx.pred_map, ctx.derived
    index = {a: i for i, a in enumerate(ctx.atoms)}
    fluent = frozenset(p.name for p in ctx.predicates if p.fluent)
    grounder = Grounder(list(ctx.objects), ctx.object_types, ctx.types, fluent, index, ctx.static_true)
    if derived:
        from fss_sat.domain.derived import DerivedTable

        DerivedTable(list(ctx.rules), grounder, sorted(derived))  # installs itself as grounder.derived
    bindings = None
    if ctx.reachable_only:
        init_fluent = [a for a in ctx.init_atoms if pred_map[a.predicate].fluent]
        bindings = relaxed_groundings(list(ctx.schemas), list(ctx.objects), ctx.object_types, ctx.types, pred_map,
                                      init_fluent, ctx.static_true, list(ctx.rules) if derived else ())
    actions = ground_actions(list(ctx.schemas), list(ctx.objects), ctx.object_types, ctx.types, pred_map, index,
                             ctx.static_true, ctx.dpath, grounder, ctx.action_pos, bindings)
    names = [s.name for s in ctx.schemas]
    if ctx.reachable_only and (derived or len(set(names)) < len(names) or any(s.n_hidden for s in ctx.schemas)):
        actions = relaxed_prune(actions, ctx.init)  # else the bindings were exactly the relaxed-reachable ones
    if ctx.pcosts.metric:
        actions = with_costs(actions, ctx.dcosts, ctx.pcosts)
    return replace(ctx, grounder=grounder, actions=tuple(actions))


def with_costs(actions: Sequence[GroundAction], dcosts: DomainCosts, pcosts: ProblemCosts) -> tuple[GroundAction, ...]:
    """`actions` with the costs of the metric (`costs.ground_cost`; 0 for an action without increase)."""
    out = []
    for a in actions:
        terms = dcosts.actions.get(a.name, ())
        out.append(replace(a, cost=ground_cost(terms, a.args, pcosts.values, a.name) if terms else 0))
    return tuple(out)


def assemble(ctx: LoadContext, timings: Mapping[str, float] | None = None) -> Task:
    """The `Task`, with its goal (normalised where it is more than a conjunction of literals)."""
    pred_map = ctx.pred_map
    return Task(
        domain_name=ctx.original(ctx.pddl_domain.name),
        problem_name=ctx.original(ctx.pddl_problem.name),
        domain_path=ctx.dpath,
        problem_path=ctx.ppath,
        types=dict(ctx.types),
        objects=ctx.objects,
        object_types=dict(ctx.object_types),
        predicates=ctx.predicates,
        schemas=ctx.schemas,
        atoms=ctx.atoms,
        static_atoms=ctx.static_true,
        actions=ctx.actions,
        init=ctx.init,
        domain_text=ctx.dtext,
        problem_text=ctx.ptext,
        goal_spec=goal(ctx),
        static_init=tuple(dict.fromkeys(a for a in ctx.init_atoms if not pred_map[a.predicate].fluent)),
        init_span=span(ctx.ptree, "init"),
        derived_values=ctx.grounder.derived.values() if ctx.grounder.derived is not None else {},
        numeric_init=numeric_init(ctx),
        cost_metric=ctx.pcosts.metric,
        timings=timings if timings is not None else {},
    )


def numeric_init(ctx: LoadContext) -> tuple[str, ...]:
    """The problem's numeric `:init` entries as PDDL, names as written, in sorted order."""
    values = dict(ctx.pcosts.values)
    if ctx.pcosts.metric:
        values.setdefault(("total-cost", ()), 0)
    return tuple(f"(= ({' '.join(ctx.original(x) for x in (name, *args))}) {value})"
                 for (name, args), value in sorted(values.items()))


def goal(ctx: LoadContext) -> Goal | Callable[[], Goal]:
    """The goal: `goal_of` for a conjunction of literals without derived atoms, else normalised:
    lifted here (so errors name the file at load time), grounded by the function returned
    (`Task.goal` runs it on first use: grounding derived atoms' normal forms is the slow part)."""
    lf = ctx.lifter
    grounder = ctx.grounder
    found = goal_of(ctx.pddl_problem.goal, grounder.index, grounder.static_true, ctx.original)
    heads = {n.children[1].value.lower() for g in subtrees(ctx.ptree, "goal") for n in subtrees(g, "atomic_formula_term")
             if n.children[1].type != "EQUAL_OP"}
    if not found.unsupported and not heads & ctx.derived:
        return found
    goal_lifter = Lifter(ctx.ppath, lf.arity, frozenset(ctx.objects), ctx.derived, lf.objects_of, lf.static, lf.types,
                         lf.matches)
    try:
        lifted = lift_goal(subtrees(ctx.ptree, "goal")[0], goal_lifter)
    except RecursionError:
        raise PddlError(f"{goal_lifter.path}:1:1: the goal is nested too deeply to normalise") from None

    def ground_goal() -> Goal:
        try:
            return goal_from(lifted, grounder)
        except RecursionError:
            raise PddlError(f"{goal_lifter.path}:1:1: the goal is nested too deeply to ground") from None
        except D.TooLarge as exc:
            return Goal((), (), False, f"the goal has {exc} in disjunctive normal form")

    if not heads & ctx.derived:
        return ground_goal()  # no derived atom: grounding is as cheap as lifting
    return ground_goal
