"""Action costs, the numeric part of PDDL that Fast Downward reads, taken out of the parse tree.

IPC files since 2008 declare `(:functions (total-cost) - number ...)`, set static cost
functions in `:init` (`(= (road-length a b) 5)`), add to the total with
`(increase (total-cost) N)` or `(increase (total-cost) (road-length ?from ?to))` in an
action's effect, and ask for `(:metric minimize (total-cost))`. `take_costs` reads exactly that,
takes it out of the tree (a new tree: nodes are immutable), so that nothing after parsing (the `pddl` package's transformer,
validation, lifting) sees numeric nodes, and refuses any other numeric construct (a fluent
that actions change, `decrease`/`assign`/`scale-up`, numeric conditions, arithmetic in a cost,
another metric, a fractional or negative value) with a one-line `PddlError` naming the construct
and FILE:LINE:COL. `ground_cost` gives each ground action its cost as Fast Downward does: 1 for
every action without the metric, else the sum of its increases (0 where it has none).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

from fss_sat.domain.ast import Leaf, Node
from fss_sat.domain.tree import child_tree, declared_names, direct_names, node_position, subtrees
from fss_sat.errors import GroundingError, PddlError

TOTAL_COST = "total-cost"
_ONLY = "only action costs, (increase (total-cost) N) or (increase (total-cost) (f ?x ...)) with f static, are supported"


@dataclass(frozen=True, slots=True)
class CostTerm:
    """One `(increase (total-cost) ...)` of an action: a constant, or a static function term
    whose arguments are action parameters (by position) or constants (by name)."""

    value: int | None  # the constant, or None for a function term
    function: str | None = None
    args: tuple[int | str, ...] = ()
    where: str = ""  # FILE:LINE:COL of the increase


@dataclass(frozen=True, slots=True)
class DomainCosts:
    """The numeric declarations of a domain: function arities and each action's increases."""

    functions: Mapping[str, int] = field(default_factory=lambda: MappingProxyType({}))
    actions: Mapping[str, tuple[CostTerm, ...]] = field(default_factory=lambda: MappingProxyType({}))


@dataclass(frozen=True, slots=True)
class ProblemCosts:
    """The numeric part of a problem: `:init` function values and whether the metric is set."""

    values: Mapping[tuple[str, tuple[str, ...]], int] = field(default_factory=lambda: MappingProxyType({}))
    metric: bool = False


def take_costs(tree: Node, path: str, kind: str, original: str = "") -> tuple[Node, DomainCosts | ProblemCosts]:
    """The domain or problem `tree` without its action-cost constructs, and what they say.
    `original`, the source as written, is quoted in messages. Raises `PddlError` at the first
    numeric construct beyond action costs."""
    refuse_numeric_conditions(tree, path, original)
    changes: dict[int, list] = {}
    costs = (_domain_costs if kind == "domain" else _problem_costs)(tree, path, original, changes)
    return tree.edit(changes), costs


def refuse_numeric_conditions(tree, path: str, original: str = "") -> None:
    """`PddlError` at the first numeric comparison in a precondition, goal or effect condition."""
    for node in tree.subtrees("gd"):
        if any(isinstance(c, Node) and c.data == "f_exp" for c in node.children):
            raise PddlError(f"{_at(path, node)}: numeric condition {_quote(node, original)} is not supported: {_ONLY}")


def _domain_costs(tree: Node, path: str, original: str, changes: dict[int, list]) -> DomainCosts:
    functions: dict[str, int] = {}
    for section in subtrees(tree, "functions"):
        skeletons = subtrees(section, "f_typed_list_atomic_function_skeleton")
        for tl in skeletons:
            for c in tl.children:
                if isinstance(c, Leaf) and c.type != "TYPE_SEP" and c.value.lower() != "number":
                    raise PddlError(f"{path}:{c.line}:{c.column}: object fluents (functions of type '{c.value}') "
                                    f"are not supported: {_ONLY}")
        for skel in subtrees(section, "atomic_function_skeleton"):
            name = direct_names(skel)[0]
            if name.name in functions:
                raise PddlError(f"{path}:{name.line}:{name.column}: function '{name.name}' declared twice")
            params = child_tree(skel, "typed_list_variable")
            functions[name.name] = len(declared_names(params)) if params is not None else 0
    if subtrees(tree, "functions"):
        changes[id(tree)] = [c for c in tree.children if getattr(c, "data", None) != "functions"]

    actions: dict[str, tuple[CostTerm, ...]] = {}
    for action in subtrees(tree, "action_def"):
        aname = direct_names(action)[0].name
        params = child_tree(child_tree(action, "action_parameters"), "typed_list_variable")
        position = {v.name: i for i, v in enumerate(declared_names(params))} if params is not None else {}
        terms: list[CostTerm] = []
        taken: set[int] = set()
        for effect in subtrees(action, "effect"):
            kept = []
            for c in effect.children:
                num = _num_effect(c)
                if num is None:
                    kept.append(c)
                    continue
                if effect is not _top_effect(action):
                    raise PddlError(f"{_at(path, num)}: action '{aname}': {_quote(num, original)} inside forall is "
                                    f"not supported: {_ONLY}")
                terms.append(_cost_term(num, path, original, aname, position, functions))
                taken.add(id(num))
            if len(kept) != len(effect.children):
                changes[id(effect)] = kept if any(getattr(c, "type", None) == "AND" for c in kept) else _empty_and(effect)
        for node in subtrees(action, "num_effect"):  # under `when`: conditional costs
            if id(node) in taken:
                continue
            raise PddlError(f"{_at(path, node)}: action '{aname}': {_quote(node, original)} inside when is not "
                            f"supported: {_ONLY}")
        if terms:
            actions[aname] = tuple(terms)
    return DomainCosts(MappingProxyType(functions), MappingProxyType(actions))


def _top_effect(action):
    """The `effect` node of an action's `:effect` (None when it has none or it is `()`)."""
    for body in subtrees(action, "emptyor_effect"):
        return child_tree(body, "effect")
    return None


def _num_effect(node):
    """The `num_effect` a `c_effect` child of an `effect` consists of, else None."""
    if getattr(node, "data", None) != "c_effect":
        return None
    p = child_tree(node, "p_effect")
    return child_tree(p, "num_effect") if p is not None else None


def _empty_and(effect) -> list:
    """The children of `(and)`, positioned where `effect` was: what remains of an effect that
    was one increase."""
    return [Leaf.at("LPAR", "(", effect), Leaf.at("AND", "and", effect), Leaf.at("RPAR", ")", effect)]


def _cost_term(num, path: str, original: str, aname: str, position: Mapping[str, int],
               functions: Mapping[str, int]) -> CostTerm:
    """The `CostTerm` of one `num_effect`, refused unless it is `(increase (total-cost) X)` with
    X a non-negative integer or a static function term over parameters and constants."""
    where = _at(path, num)
    op = num.children[1]
    head = child_tree(num, "f_head")
    target = direct_names(head)[0].name if head is not None and direct_names(head) else ""
    if not (isinstance(op, Leaf) and op.type == "INCREASE") or target != TOTAL_COST or _head_args(head):
        raise PddlError(f"{where}: action '{aname}': numeric effect {_quote(num, original)} is not supported: {_ONLY}")
    amount = child_tree(num, "f_exp")
    literal = child_tree(amount, "num_literal")
    if literal is not None:
        return CostTerm(_integer(literal.children[0], path, original, f"action '{aname}': cost"), where=where)
    fhead = child_tree(amount, "f_head")
    if fhead is None or len(amount.children) != 1:
        raise PddlError(f"{where}: action '{aname}': arithmetic in {_quote(num, original)} is not supported: {_ONLY}")
    fname = direct_names(fhead)[0].name
    if fname == TOTAL_COST or fname not in functions:
        why = "total-cost itself" if fname == TOTAL_COST else f"undeclared function '{fname}'"
        raise PddlError(f"{_at(path, fhead)}: action '{aname}': cost {_quote(fhead, original)} uses {why}")
    args: list[int | str] = []
    for kind, name, node in _head_args(fhead):
        if kind == "variable":
            if name not in position:
                raise PddlError(f"{_at(path, node)}: action '{aname}': cost uses ?{name}, which is not a parameter")
            args.append(position[name])
        else:
            args.append(name)
    if len(args) != functions[fname]:
        raise PddlError(f"{_at(path, fhead)}: action '{aname}': function '{fname}' takes {functions[fname]} "
                        f"arguments, got {len(args)}")
    return CostTerm(None, fname, tuple(args), where)


def _head_args(head) -> list[tuple[str, str, object]]:
    """The arguments of an `f_head`: ("variable" | "constant", lower-case name, node)."""
    out = []
    for c in head.children[2:-1] if head is not None else ():
        if isinstance(c, Leaf) and c.type == "NAME":
            out.append(("variable", c.value.lower(), c))
        elif isinstance(c, Node) and c.data == "constant":
            out.append(("constant", c.children[0].value.lower(), c.children[0]))
    return out


def _problem_costs(tree: Node, path: str, original: str, changes: dict[int, list]) -> ProblemCosts:
    values: dict[tuple[str, tuple[str, ...]], int] = {}
    for init in subtrees(tree, "init"):
        kept = []
        for el in init.children:
            if not (getattr(el, "data", None) == "init_el"
                    and any(isinstance(c, Leaf) and c.type == "EQUAL_OP" for c in el.children)):
                kept.append(el)
                continue
            term = child_tree(el, "basic_function_term")
            words = [c.value.lower() for c in term.children if isinstance(c, Leaf) and c.type == "NAME"]
            key = (words[0], tuple(words[1:]))
            value = _integer(child_tree(el, "num_literal").children[0], path, original,
                             f"initial value of {_quote(term, original)}")
            if values.get(key, value) != value:
                raise PddlError(f"{_at(path, el)}: conflicting initial values for {_quote(term, original)}: "
                                f"{values[key]} and {value}")
            values[key] = value
        if len(kept) != len(init.children):
            changes[id(init)] = kept
    metric = False
    for spec in subtrees(tree, "metric_spec"):
        how = spec.children[2]
        body = child_tree(spec, "metric_f_exp")
        term = child_tree(body, "basic_function_term") if body is not None and len(body.children) == 1 else None
        words = [c.value.lower() for c in term.children if isinstance(c, Leaf)
                 and c.type == "NAME"] if term is not None else []
        if not (isinstance(how, Leaf) and how.type == "MINIMIZE") or words != [TOTAL_COST]:
            raise PddlError(f"{_at(path, spec)}: metric {_quote(spec, original)} is not supported: only "
                            "(:metric minimize (total-cost)) is")
        metric = True
    if metric:
        changes[id(tree)] = [c for c in tree.children if getattr(c, "data", None) != "metric_spec"]
    return ProblemCosts(MappingProxyType(values), metric)


def _integer(token, path: str, original: str, what: str) -> int:
    """A NUMBER token as a non-negative integer (Fast Downward refuses fractions and negatives)."""
    text = original[token.start_pos:token.end_pos] if original else token.value
    try:
        value = int(text)
    except ValueError:
        raise PddlError(f"{path}:{token.line}:{token.column}: {what} is {text}: only non-negative integers are "
                        "supported (as in Fast Downward)") from None
    if value < 0:
        raise PddlError(f"{path}:{token.line}:{token.column}: {what} is {text}: costs cannot be negative")
    return value


def ground_cost(terms: Sequence[CostTerm], args: Sequence[str], values: Mapping[tuple[str, tuple[str, ...]], int],
                action: str) -> int:
    """The cost of the ground action `action(args)` under the metric: the sum of its increases,
    each function term looked up in `:init` (a missing value is a `GroundingError`, as in FD)."""
    total = 0
    for t in terms:
        if t.value is not None:
            total += t.value
            continue
        key = (t.function, tuple(args[a] if isinstance(a, int) else a for a in t.args))
        if key not in values:
            raise GroundingError(f"{t.where}: action {action}({','.join(args)}) costs ({key[0]} {' '.join(key[1])}), "
                                 "which :init does not set")
        total += values[key]
    return total


def _at(path: str, node) -> str:
    line, col = node_position(node)
    return f"{path}:{line}:{col}"


def _quote(node, original: str) -> str:
    """The source text of `node` as written (whitespace collapsed), or its rule name."""
    meta = getattr(node, "meta", None)
    if original and meta is not None and not meta.empty:
        return " ".join(original[meta.start_pos:meta.end_pos].split())
    return f"({getattr(node, 'data', node)})"
