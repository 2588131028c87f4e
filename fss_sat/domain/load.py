"""Load a PDDL domain and problem and ground them into a `Task`.

Supported: STRIPS with `:typing` (type hierarchies and `either`), constants, negative
preconditions and equality. Anything else (conditional effects, quantifiers, disjunctions,
numeric fluents, derived predicates) raises `PddlError` naming the construct.

The `pddl` package keeps declarations in frozensets, so declaration order (which fixes the
canonical feature order) and source positions (for error messages) are read from the parse
tree (see `fss_sat.domain.parse`).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path

from fss_sat.domain.goal import goal_of
from fss_sat.domain.lift import conjuncts, effects, type_union
from fss_sat.domain.model import ROOT_TYPE, ActionSchema, GroundAction, LiftedAtom, LiftedLiteral, PredicateSchema, Task, is_subtype
from fss_sat.domain.parse import direct_names, names_under, parse, read_text, subtrees
from fss_sat.domain.validate import validate_domain, warn_negative_init
from fss_sat.errors import GroundingError, PddlError
from fss_sat.features import Atom


def load_task(domain: str | Path, problem: str | Path) -> Task:
    """Parse a domain and a problem with the `pddl` package and ground them.

    Each of `domain` and `problem` is a file path, PDDL text (a `str` starting with `(` or
    `;`, or spanning lines, as s3e and unified-planning accept) or a shipped name:
    `load_task("tables", "p01")` (see `fss_sat.shipped`).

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
    domain, dtree = parse(dtext, dpath, "domain")
    validate_domain(dtree, dpath)
    problem, ptree = parse(ptext, ppath, "problem")
    warn_negative_init(ptree, ppath)

    if domain.functions:
        line, col = _first_position(dtree, "functions")
        raise PddlError(f"{dpath}:{line}:{col}: numeric fluents (:functions) are not supported")
    if domain.derived_predicates:
        line, col = _first_position(dtree, "derived_predicates")
        raise PddlError(f"{dpath}:{line}:{col}: derived predicates (:derived) are not supported")

    dom_name = domain.name.lower()
    if problem.domain_name.lower() != dom_name:
        line, col = _first_position(ptree, "problem_domain")
        raise GroundingError(
            f"{ppath}:{line}:{col}: problem is for domain '{problem.domain_name}', but {dpath} defines '{domain.name}'"
        )

    types: dict[str, str | None] = {}
    for t, parent in (domain.types or {}).items():
        types[t.lower()] = parent.lower() if parent else (None if t.lower() == ROOT_TYPE else ROOT_TYPE)
    types.setdefault(ROOT_TYPE, None)

    # predicates and actions in declaration order (validate_domain rejects duplicates)
    pred_order = [direct_names(s)[0].name for b in subtrees(dtree, "predicates") for s in subtrees(b, "atomic_formula_skeleton")]
    preds_by_name = {p.name.lower(): p for p in domain.predicates}
    action_names = [direct_names(a)[0] for a in subtrees(dtree, "action_def")]
    actions_by_name = {a.name.lower(): a for a in domain.actions}

    schemas: list[ActionSchema] = []
    for pos in action_names:
        a = actions_by_name[pos.name]
        where = f"{dpath}:{pos.line}:{pos.column}"
        params = tuple((f"?{v.name.lower()}", type_union(v.type_tags)) for v in a.parameters)
        pre = conjuncts(a.precondition, pos.name, where)
        add, delete = effects(a.effect, pos.name, where)
        schemas.append(ActionSchema(pos.name, params, tuple(pre), tuple(add), tuple(delete)))

    changed = {x.predicate for s in schemas for x in (*s.add, *s.delete)}
    predicates: list[PredicateSchema] = []
    for pname in pred_order:
        p = preds_by_name[pname]
        params = tuple((f"?{v.name.lower()}", type_union(v.type_tags)) for v in p.terms)
        predicates.append(PredicateSchema(pname, params, pname in changed))
    pred_map = {p.name: p for p in predicates}

    # objects: domain constants first, then problem objects, in declaration order
    object_types: dict[str, str] = {}
    objects: list[str] = []
    const_pos = names_under(dtree, "constants")
    obj_pos = names_under(ptree, "objects")
    tagged = {c.name.lower(): c.type_tags for c in domain.constants}
    tagged_obj = {o.name.lower(): o.type_tags for o in problem.objects}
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
    for pos_pred, args, line, col in _init_atoms(ptree):
        check_atom(pos_pred, args, f"{ppath}:{line}:{col}")
        init_atoms.append(Atom(pos_pred, tuple(args)))
    for pred, args, line, col in _goal_atoms(ptree):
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

    ground = _ground_actions(schemas, objects, object_types, task_types, pred_map, index, static_true, dpath)
    return Task(
        domain_name=dom_name,
        problem_name=problem.name.lower(),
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
        goal=goal_of(problem.goal, index, static_true),
        static_init=tuple(dict.fromkeys(a for a in init_atoms if not pred_map[a.predicate].fluent)),
        init_span=_span(ptree, "init"),
    )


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


def _span(tree, rule: str) -> tuple[int, int] | None:
    """Character span of the first `rule` subtree."""
    found = subtrees(tree, rule)
    meta = found[0].meta if found else None
    return (meta.start_pos, meta.end_pos) if meta is not None and not meta.empty else None


def _first_position(tree, rule: str) -> tuple[int, int]:
    """Line and column where the first `rule` subtree starts."""
    found = subtrees(tree, rule)
    meta = found[0].meta if found else None
    return (meta.line, meta.column) if meta is not None and not meta.empty else (1, 1)


def _init_atoms(tree):
    """(predicate, args, line, column) of every positive `:init` atom, in source order."""
    from lark import Token

    out = []
    for init in subtrees(tree, "init"):
        for lit in subtrees(init, "literal_name"):
            if any(isinstance(c, Token) and c.type == "NOT" for c in lit.children):
                continue  # dropped with a warning (closed world)
            for node in subtrees(lit, "atomic_formula_name"):
                names = [c for c in node.children if isinstance(c, Token) and c.type == "NAME"]
                out.append((names[0].value.lower(), [c.value.lower() for c in names[1:]], names[0].line, names[0].column))
    return out


def _goal_atoms(tree):
    """(predicate, args, line, column) of every goal atom over objects (not `=`), in source order."""
    from lark import Token

    out = []
    for goal in subtrees(tree, "goal"):
        for node in subtrees(goal, "atomic_formula_term"):
            head = node.children[1]
            if head.type == "EQUAL_OP":
                continue
            args = [t.value.lower() for t in node.scan_values(lambda v: isinstance(v, Token) and v.type == "NAME")][1:]
            out.append((head.value.lower(), args, head.line, head.column))
    return out


def _ground_actions(schemas, objects, object_types, types, pred_map, index, static_true, dpath):
    """Ground every schema over type-consistent bindings, pruning by static preconditions."""
    out: list[GroundAction] = []
    for s in schemas:
        var_pos = {v: i for i, (v, _) in enumerate(s.params)}
        domains = [_objects_of(objects, object_types, types, t) for _, t in s.params]
        # static checks, each attached to the depth at which all its variables are bound
        checks: list[list[LiftedLiteral]] = [[] for _ in range(len(s.params) + 1)]
        fluent_pre: list[LiftedLiteral] = []
        for lit in s.precondition:
            if lit.atom.predicate == "=" or not pred_map[lit.atom.predicate].fluent:
                depth = max((var_pos[a] + 1 for a in lit.atom.args if a in var_pos), default=0)
                checks[depth].append(lit)
            else:
                fluent_pre.append(lit)

        def holds(lit: LiftedLiteral, binding: Sequence[str]) -> bool:
            args = tuple(binding[var_pos[a]] if a in var_pos else a for a in lit.atom.args)
            if lit.atom.predicate == "=":
                truth = args[0] == args[1]
            else:
                truth = Atom(lit.atom.predicate, args) in static_true
            return truth == lit.positive

        def rec(binding: list[str]) -> None:
            depth = len(binding)
            if not all(holds(lit, binding) for lit in checks[depth]):
                return
            if depth == len(s.params):
                ga = _instantiate(s, binding, var_pos, fluent_pre, index, dpath)
                if ga is not None:
                    out.append(ga)
                return
            for o in domains[depth]:
                binding.append(o)
                rec(binding)
                binding.pop()

        rec([])
    return tuple(out)


def _instantiate(s: ActionSchema, binding, var_pos, fluent_pre, index, dpath) -> GroundAction | None:
    def ground(atom: LiftedAtom) -> Atom:
        return Atom(atom.predicate, tuple(binding[var_pos[a]] if a in var_pos else a for a in atom.args))

    pos: list[int] = []
    neg: list[int] = []
    for lit in fluent_pre:
        g = ground(lit.atom)
        if g not in index:  # not type-consistent: can never be true
            if lit.positive:
                return None
            continue
        (pos if lit.positive else neg).append(index[g])
    if set(pos) & set(neg):
        return None
    add: list[int] = []
    for atom in s.add:
        g = ground(atom)
        if g not in index:
            raise GroundingError(f"{dpath}: action '{s.name}' adds {g}, which is not type-consistent")
        add.append(index[g])
    dele = [index[ground(a)] for a in s.delete if ground(a) in index]
    add_set = sorted(set(add))
    del_set = sorted(set(dele) - set(add_set))
    return GroundAction(
        s.name, tuple(binding), tuple(sorted(set(pos))), tuple(sorted(set(neg))), tuple(add_set), tuple(del_set)
    )
