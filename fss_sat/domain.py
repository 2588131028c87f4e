"""Parse a PDDL domain and problem with the `pddl` package and ground them into a `Task`.

Supported: STRIPS with `:typing` (type hierarchies and `either`), constants, negative
preconditions and equality. Anything else (conditional effects, quantifiers, disjunctions,
numeric fluents, derived predicates) raises `PddlError` naming the construct.

The `pddl` package keeps declarations in frozensets, so declaration order (which fixes the
canonical feature order) and source positions (for error messages) are read from the parse
tree of the same package's grammar.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fss_sat.errors import GroundingError, InputError, PddlError
from fss_sat.features import Atom, parse_atom

ROOT_TYPE = "object"


@dataclass(frozen=True, slots=True)
class PredicateSchema:
    """A lifted predicate: its name, typed parameters and whether any action changes it."""

    name: str
    params: tuple[tuple[str, tuple[str, ...]], ...]  # (variable, union of types)
    fluent: bool

    @property
    def arity(self) -> int:
        return len(self.params)


@dataclass(frozen=True, slots=True)
class LiftedAtom:
    """An atom over variables (`?x`) and constants; predicate `=` is equality."""

    predicate: str
    args: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.predicate}({','.join(self.args)})"


@dataclass(frozen=True, slots=True)
class LiftedLiteral:
    atom: LiftedAtom
    positive: bool

    def __str__(self) -> str:
        return str(self.atom) if self.positive else f"not {self.atom}"


@dataclass(frozen=True, slots=True)
class ActionSchema:
    """A lifted STRIPS action: conjunctive precondition, add and delete lists."""

    name: str
    params: tuple[tuple[str, tuple[str, ...]], ...]
    precondition: tuple[LiftedLiteral, ...]
    add: tuple[LiftedAtom, ...]
    delete: tuple[LiftedAtom, ...]


@dataclass(frozen=True, slots=True)
class GroundAction:
    """A ground action over feature indices. Delete excludes atoms it also adds (add wins)."""

    name: str
    args: tuple[str, ...]
    pre_pos: tuple[int, ...]
    pre_neg: tuple[int, ...]
    add: tuple[int, ...]
    delete: tuple[int, ...]

    def __str__(self) -> str:
        return f"{self.name}({','.join(self.args)})"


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
    features: tuple[str, ...] = field(init=False)
    index: Mapping[str, int] = field(init=False)

    def __post_init__(self) -> None:
        names = tuple(str(a) for a in self.atoms)
        object.__setattr__(self, "features", names)
        object.__setattr__(self, "index", {n: i for i, n in enumerate(names)})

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
        """True if `name` is a type-consistent grounding of a static predicate."""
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

    def bits_from_atoms(self, names: Iterable[str]) -> np.ndarray:
        """Bit row with the named features true; unknown atoms raise `InputError`."""
        bits = np.zeros(self.n_features, dtype=bool)
        for n in names:
            bits[self.feature_index(n)] = True
        return bits

    def atoms_from_bits(self, bits: Sequence[bool] | np.ndarray) -> tuple[str, ...]:
        row = np.asarray(bits, dtype=bool)
        if row.shape != (self.n_features,):
            raise InputError(f"state has shape {row.shape}, expected ({self.n_features},) for {self.name}")
        return tuple(self.features[i] for i in np.flatnonzero(row))

    def applicable(self, bits: np.ndarray) -> tuple[GroundAction, ...]:
        b = np.asarray(bits, dtype=bool)
        return tuple(a for a in self.actions if b[list(a.pre_pos)].all() and not b[list(a.pre_neg)].any())

    def apply(self, bits: np.ndarray, action: GroundAction) -> np.ndarray:
        out = np.array(bits, dtype=bool, copy=True)
        out[list(action.delete)] = False
        out[list(action.add)] = True
        return out

    def action_by_name(self, name: str) -> GroundAction:
        key = name.replace(" ", "").lower()
        for a in self.actions:
            if str(a) == key:
                return a
        raise InputError(f"unknown ground action '{name}' for {self.name}")


def is_subtype(types: Mapping[str, str | None], t: str, ancestor: str) -> bool:
    """True if type `t` equals `ancestor` or descends from it (every type descends from object)."""
    if ancestor == ROOT_TYPE:
        return True
    seen: list[str] = []
    cur: str | None = t
    while cur is not None and cur not in seen:
        if cur == ancestor:
            return True
        seen.append(cur)
        cur = types.get(cur)
    return False


# ---------------------------------------------------------------- source positions


@dataclass(frozen=True, slots=True)
class _Pos:
    name: str
    line: int
    column: int


@functools.cache
def _raw_parser(start: str):  # pragma: no cover - trivial cache
    from lark import Lark
    from pddl.parser import GRAMMAR_FILE, PARSERS_DIRECTORY

    return Lark(
        GRAMMAR_FILE.read_text(),
        parser="lalr",
        import_paths=[PARSERS_DIRECTORY],
        start=start,
        propagate_positions=True,
    )


@functools.cache
def _semantic_parser(kind: str):
    if kind == "domain":
        from pddl.parser.domain import DomainParser

        return DomainParser()
    from pddl.parser.problem import ProblemParser

    return ProblemParser()


def _tokens(tree, rule: str) -> list:
    """NAME tokens directly under every `rule` subtree, in source order."""
    from lark import Token, Tree

    out = []
    for sub in tree.iter_subtrees_topdown():
        if isinstance(sub, Tree) and sub.data == rule:
            out.append([c for c in sub.children if isinstance(c, Token) and c.type == "NAME"])
    return out


def _names_with_pos(tree, rule: str) -> list[_Pos]:
    """Declared names (`typed_list_name` under `rule`) with positions, in source order."""
    from lark import Token, Tree

    out: list[_Pos] = []
    for sub in tree.iter_subtrees_topdown():
        if isinstance(sub, Tree) and sub.data == rule:
            for tl in sub.iter_subtrees_topdown():
                if tl.data == "typed_list_name":
                    skip = False
                    for c in tl.children:
                        if isinstance(c, Token) and c.type == "TYPE_SEP":
                            skip = True  # the next child is the type, not a declared name
                        elif skip:
                            skip = False
                        elif isinstance(c, Token) and c.type == "NAME":
                            out.append(_Pos(c.value.lower(), c.line, c.column))
    return out


def _read(path: str | Path, what: str) -> str:
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: {what} file not found")
    try:
        return p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read {what} file: {exc}") from None


def _parse(text: str, path: str, kind: str):
    """Return (pddl object, raw lark tree); syntax errors become one-line `PddlError`s."""
    from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

    try:
        tree = _raw_parser(kind).parse(text)
    except UnexpectedEOF:
        raise PddlError(f"{path}: unexpected end of file (unbalanced parentheses?)") from None
    except UnexpectedToken as exc:
        tok = exc.token
        what = "end of file" if tok.type == "$END" else f"token '{tok.value}'"
        raise PddlError(f"{path}:{exc.line}:{exc.column}: malformed {kind}: unexpected {what}") from None
    except UnexpectedCharacters as exc:
        raise PddlError(
            f"{path}:{exc.line}:{exc.column}: malformed {kind}: unexpected character '{exc.char}'"
        ) from None
    except UnexpectedInput as exc:  # pragma: no cover - other lark input errors
        raise PddlError(f"{path}:{exc.line}:{exc.column}: malformed {kind}") from None
    try:
        obj = _semantic_parser(kind)(text)
    except VisitError as exc:
        raise PddlError(f"{path}: invalid {kind}: {_first_line(exc.orig_exc)}") from None
    except Exception as exc:  # the pddl package raises plain exceptions on semantic errors
        raise PddlError(f"{path}: invalid {kind}: {_first_line(exc)}") from None
    return obj, tree


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


# ---------------------------------------------------------------- lifted conversion


def _type_union(tags: Iterable[str]) -> tuple[str, ...]:
    tags = sorted(t.lower() for t in tags)
    return tuple(tags) if tags else (ROOT_TYPE,)


def _term(t) -> str:
    from pddl.logic.terms import Variable

    return f"?{t.name.lower()}" if isinstance(t, Variable) else t.name.lower()


def _conjuncts(formula, action: str, path: str, line: int) -> list[LiftedLiteral]:
    """Flatten a precondition into literals; reject anything that is not a conjunction."""
    from pddl.logic.base import And, Not
    from pddl.logic.predicates import EqualTo, Predicate

    if formula is None:
        return []
    if isinstance(formula, And):
        return [lit for op in formula.operands for lit in _conjuncts(op, action, path, line)]
    if isinstance(formula, Predicate):
        return [LiftedLiteral(LiftedAtom(formula.name.lower(), tuple(_term(t) for t in formula.terms)), True)]
    if isinstance(formula, EqualTo):
        return [LiftedLiteral(LiftedAtom("=", (_term(formula.left), _term(formula.right))), True)]
    if isinstance(formula, Not):
        inner = _conjuncts(formula.argument, action, path, line)
        if len(inner) == 1 and inner[0].positive:
            return [LiftedLiteral(inner[0].atom, False)]
    raise PddlError(f"{path}:{line}: action '{action}': unsupported precondition {_construct(formula)}")


def _effects(effect, action: str, path: str, line: int) -> tuple[list[LiftedAtom], list[LiftedAtom]]:
    from pddl.logic.base import And, Not
    from pddl.logic.predicates import Predicate

    add: list[LiftedAtom] = []
    delete: list[LiftedAtom] = []

    def walk(e) -> None:
        if e is None:
            return
        if isinstance(e, And):
            for op in e.operands:
                walk(op)
        elif isinstance(e, Predicate):
            add.append(LiftedAtom(e.name.lower(), tuple(_term(t) for t in e.terms)))
        elif isinstance(e, Not) and isinstance(e.argument, Predicate):
            a = e.argument
            delete.append(LiftedAtom(a.name.lower(), tuple(_term(t) for t in a.terms)))
        else:
            raise PddlError(f"{path}:{line}: action '{action}': unsupported effect {_construct(e)}")

    walk(effect)
    return add, delete


def _construct(node) -> str:
    names = {
        "When": "conditional effect (when)",
        "Forall": "universally quantified effect (forall)",
        "ForallCondition": "universal quantifier (forall)",
        "ExistsCondition": "existential quantifier (exists)",
        "Or": "disjunction (or)",
        "Imply": "implication (imply)",
        "OneOf": "non-deterministic effect (oneof)",
    }
    kind = type(node).__name__
    if kind in names:
        return f"{names[kind]} '{node}'"
    if "Function" in kind or kind in {"Increase", "Decrease", "Assign", "ScaleUp", "ScaleDown"} or "Than" in kind:
        return f"numeric fluent expression '{node}'"
    return f"'{node}' ({kind})"


# ---------------------------------------------------------------- loading


def load_task(domain_path: str | Path, problem_path: str | Path) -> Task:
    """Parse `domain_path` and `problem_path` with the `pddl` package and ground them.

    Either may also be a shipped name: `load_task("tables", "p01")` (see `fss_sat.shipped`).

    Raises `InputError` for missing files, `PddlError` for malformed or unsupported PDDL and
    `GroundingError` when the problem does not fit the domain. Messages name file and line.
    """
    from fss_sat.shipped import resolve_task_paths

    dpath, ppath = resolve_task_paths(domain_path, problem_path)
    dtext = _read(dpath, "domain")
    ptext = _read(ppath, "problem")
    domain, dtree = _parse(dtext, dpath, "domain")
    problem, ptree = _parse(ptext, ppath, "problem")

    if domain.functions:
        raise PddlError(f"{dpath}: numeric fluents (:functions) are not supported")
    if domain.derived_predicates:
        raise PddlError(f"{dpath}: derived predicates (:derived) are not supported")

    dom_name = domain.name.lower()
    if problem.domain_name.lower() != dom_name:
        line = _first_token_line(ptree, "problem_domain")
        raise GroundingError(
            f"{ppath}:{line}: problem is for domain '{problem.domain_name}', but {dpath} defines '{domain.name}'"
        )

    types: dict[str, str | None] = {}
    for t, parent in (domain.types or {}).items():
        types[t.lower()] = parent.lower() if parent else (None if t.lower() == ROOT_TYPE else ROOT_TYPE)
    types.setdefault(ROOT_TYPE, None)

    # predicates in declaration order
    pred_order = [toks[0].value.lower() for toks in _tokens(dtree, "atomic_formula_skeleton") if toks]
    preds_by_name = {p.name.lower(): p for p in domain.predicates}
    action_lines = {toks[0].value.lower(): toks[0].line for toks in _tokens(dtree, "action_def") if toks}

    schemas: list[ActionSchema] = []
    action_order = [toks[0].value.lower() for toks in _tokens(dtree, "action_def") if toks]
    actions_by_name = {a.name.lower(): a for a in domain.actions}
    for aname in action_order:
        a = actions_by_name[aname]
        line = action_lines.get(aname, 0)
        params = tuple((f"?{v.name.lower()}", _type_union(v.type_tags)) for v in a.parameters)
        pre = _conjuncts(a.precondition, aname, dpath, line)
        add, delete = _effects(a.effect, aname, dpath, line)
        schemas.append(ActionSchema(aname, params, tuple(pre), tuple(add), tuple(delete)))

    changed = {x.predicate for s in schemas for x in (*s.add, *s.delete)}
    predicates: list[PredicateSchema] = []
    seen_preds: list[str] = []
    for pname in pred_order:
        if pname in seen_preds or pname not in preds_by_name:
            continue
        seen_preds.append(pname)
        p = preds_by_name[pname]
        params = tuple((f"?{v.name.lower()}", _type_union(v.type_tags)) for v in p.terms)
        predicates.append(PredicateSchema(pname, params, pname in changed))
    pred_map = {p.name: p for p in predicates}

    for s in schemas:  # every atom an action mentions must be a declared predicate
        for lit in (*(x.atom for x in s.precondition), *s.add, *s.delete):
            if lit.predicate != "=" and lit.predicate not in pred_map:
                raise PddlError(f"{dpath}:{action_lines.get(s.name, 0)}: action '{s.name}' uses undeclared predicate '{lit.predicate}'")

    # objects: domain constants first, then problem objects, in declaration order
    object_types: dict[str, str] = {}
    objects: list[str] = []
    const_pos = _names_with_pos(dtree, "constants")
    obj_pos = _names_with_pos(ptree, "objects")
    tagged = {c.name.lower(): c.type_tags for c in domain.constants}
    tagged_obj = {o.name.lower(): o.type_tags for o in problem.objects}
    for pos, tags, path in [(p, tagged, dpath) for p in const_pos] + [(p, tagged_obj, ppath) for p in obj_pos]:
        name = pos.name
        if name in object_types:
            raise GroundingError(f"{path}:{pos.line}:{pos.column}: object '{name}' declared twice")
        tt = _type_union(tags.get(name, ()))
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
    )


def _objects_of(objects, object_types, types, union: tuple[str, ...]) -> list[str]:
    return [o for o in objects if any(is_subtype(types, object_types[o], t) for t in union)]


def _first_token_line(tree, rule: str) -> int:
    toks = _tokens(tree, rule)
    return toks[0][0].line if toks and toks[0] else 0


def _atom_nodes(tree, under: str):
    from lark import Token, Tree

    for sub in tree.iter_subtrees_topdown():
        if isinstance(sub, Tree) and sub.data == under:
            for node in sub.iter_subtrees_topdown():
                if node.data == "atomic_formula_name":
                    pred_tok = None
                    args = []
                    for c in node.children:
                        if isinstance(c, Tree) and c.data == "predicate":
                            pred_tok = next(t for t in c.children if isinstance(t, Token))
                        elif isinstance(c, Token) and c.type == "NAME":
                            if pred_tok is None:
                                pred_tok = c
                            else:
                                args.append(c.value.lower())
                    if pred_tok is not None:
                        yield pred_tok.value.lower(), args, pred_tok.line, pred_tok.column
                elif node.data == "atomic_formula_term":
                    toks = [t for t in node.scan_values(lambda v: isinstance(v, Token) and v.type == "NAME")]
                    if toks:
                        yield toks[0].value.lower(), [t.value.lower() for t in toks[1:]], toks[0].line, toks[0].column


def _init_atoms(tree):
    return list(_atom_nodes(tree, "init"))


def _goal_atoms(tree):
    return [a for a in _atom_nodes(tree, "goal") if a[0] != "="]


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
