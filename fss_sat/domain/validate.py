"""Strict checks of PDDL source that the `pddl` package accepts but that would ground wrongly.

The package does not check action bodies against `:predicates`, keeps only the last of two
actions with the same name, and accepts duplicate predicates and parameters. Each of those
would silently change the reachable states, so each is a one-line `PddlError` naming
FILE:LINE:COL. A negative literal in `:init` is dropped with a `PddlWarning` (closed world).
"""

from __future__ import annotations

import warnings

from fss_sat.domain.tree import Pos, declared_names, direct_names, subtrees
from fss_sat.errors import PddlError, PddlWarning

_QUANTIFIERS = ("forall", "exists")


def validate_domain(tree, path: str) -> None:
    """Raise `PddlError` at the first predicate, action or atom that breaks the declarations."""
    arity = _predicate_arities(tree, path)
    constants = {p.name for sub in subtrees(tree, "constants") for tl in subtrees(sub, "typed_list_name")
                 for p in declared_names(tl)}
    seen_actions: dict[str, Pos] = {}
    for action in subtrees(tree, "action_def"):
        name = direct_names(action)[0]
        if name.name in seen_actions:
            first = seen_actions[name.name]
            raise PddlError(f"{path}:{name.line}:{name.column}: action '{name.name}' defined twice (first at line {first.line})")
        seen_actions[name.name] = name
        params = _unique_variables(subtrees(action, "action_parameters")[0], path, f"action '{name.name}'")
        _check_body(action, path, name.name, arity, constants, params)


def warn_negative_init(tree, path: str) -> None:
    """Warn once per negative `:init` literal: it is dropped, since absent atoms are false."""
    from fss_sat.domain.ast import Leaf

    for init in subtrees(tree, "init"):
        for lit in subtrees(init, "literal_name"):
            if any(isinstance(c, Leaf) and c.type == "NOT" for c in lit.children):
                atom = subtrees(lit, "atomic_formula_name")[0]
                names = [t.value.lower() for t in atom.scan_values(lambda v: isinstance(v, Leaf) and v.type == "NAME")]
                line, col = atom.meta.line, atom.meta.column
                text = f"(not ({' '.join(names)}))"
                warnings.warn(
                    PddlWarning(f"{path}:{line}:{col}: negative literal {text} in :init is dropped (closed world: unlisted atoms are false)"),
                    stacklevel=4,
                )


def _predicate_arities(tree, path: str) -> dict[str, int]:
    arity: dict[str, int] = {}
    first: dict[str, Pos] = {}
    for block in subtrees(tree, "predicates"):
        for skel in subtrees(block, "atomic_formula_skeleton"):
            name = direct_names(skel)[0]
            if name.name in arity:
                raise PddlError(
                    f"{path}:{name.line}:{name.column}: predicate '{name.name}' declared twice (first at line {first[name.name].line})"
                )
            # a repeated parameter name, `(in ?obj ?obj)` (IPC logistics00), only names a position:
            # Fast Downward reads it, so it is not checked here (actions' parameters are)
            lists = [c for c in skel.children if getattr(c, "data", None) == "typed_list_variable"]
            arity[name.name] = len(declared_names(lists[0])) if lists else 0
            first[name.name] = name
    return arity


def _unique_variables(node, path: str, owner: str) -> list[str]:
    """Variables of the `typed_list_variable` directly under `node`; a repeated one raises."""
    lists = [c for c in node.children if getattr(c, "data", None) == "typed_list_variable"]
    out: list[str] = []
    for v in declared_names(lists[0]) if lists else []:
        if v.name in out:
            raise PddlError(f"{path}:{v.line}:{v.column}: {owner} declares parameter ?{v.name} twice")
        out.append(v.name)
    return out


def _check_body(action, path: str, aname: str, arity: dict[str, int], constants: set[str], params: list[str]) -> None:
    """Every atom in the precondition and effect: declared predicate, arity, variables in scope."""
    from fss_sat.domain.ast import Leaf, Node

    body = [c for c in action.children if isinstance(c, Node) and c.data == "action_body_def"]
    stack = [(c, frozenset(params)) for c in (body[0].children if body else []) if isinstance(c, Node)]
    while stack:
        node, scope = stack.pop()
        if node.data == "atomic_formula_term":
            _check_atom(node, path, aname, arity, constants, scope)
            continue
        if node.data in ("f_exp", "f_head", "num_effect"):
            continue  # numeric expressions are refused later, with their own message
        tokens = [c for c in node.children if isinstance(c, Leaf)]
        if any(t.value.lower() in _QUANTIFIERS for t in tokens):
            qvars = [c for c in node.children if isinstance(c, Node) and c.data == "typed_list_variable"]
            scope = scope | {v.name for q in qvars for v in declared_names(q)}
        stack.extend((c, scope) for c in reversed(node.children) if isinstance(c, Node))


def _check_atom(node, path: str, aname: str, arity: dict[str, int], constants: set[str], scope: frozenset[str]) -> None:
    from fss_sat.domain.ast import Leaf, Node

    head = node.children[1]
    terms = node.children[2:-1]
    where = f"{path}:{head.line}:{head.column}: action '{aname}'"
    if head.type != "EQUAL_OP":
        pred = head.value.lower()
        if pred not in arity:
            raise PddlError(f"{where} uses undeclared predicate '{pred}'")
        if len(terms) != arity[pred]:
            raise PddlError(f"{where}: predicate '{pred}' takes {arity[pred]} arguments, got {len(terms)}")
    for t in terms:
        if isinstance(t, Leaf):  # a variable: `?` NAME
            if t.value.lower() not in scope:
                raise PddlError(f"{path}:{t.line}:{t.column}: action '{aname}' uses undeclared variable ?{t.value.lower()}")
        elif isinstance(t, Node) and t.data == "constant":
            c = t.children[0]
            if c.value.lower() not in constants:
                raise PddlError(
                    f"{path}:{c.line}:{c.column}: action '{aname}' uses '{c.value.lower()}', which is not a declared constant"
                )
