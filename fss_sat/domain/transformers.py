"""The `pddl` package's transformers, subclassed to see given requirements and fill gaps.

A positioned parse tree becomes `Domain`/`Problem` objects through a fresh transformer per
parse (the package's transformers are stateful, so nothing is shared between threads). The
subclasses add the requirement flags the lenient parser detected (`missing_requirements`) to
the declared ones, read an action without `:precondition` or `:effect` as the empty
conjunction, and give the problem transformer the typed variable lists that quantified goals
need.
"""

from __future__ import annotations

import functools


def transformer(kind: str, requirements: set[str]):
    """A fresh transformer of the package that sees `requirements` (flags like ":typing") declared."""
    from pddl.requirements import Requirements

    known = {r.value for r in Requirements}
    domain_cls, problem_cls = _transformer_classes()
    seen = frozenset(Requirements(flag[1:]) for flag in requirements if flag[1:] in known)
    return domain_cls(seen) if kind == "domain" else problem_cls(seen)


@functools.cache
def _transformer_classes():
    """Subclasses of the package's transformers that add given requirements to the declared ones.

    Built once; each parse makes its own instances, so nothing is shared between threads.
    """
    from lark import Tree
    from pddl.parser.domain import DomainTransformer
    from pddl.parser.problem import ProblemTransformer
    from pddl.requirements import _extend_domain_requirements

    class _Domain(DomainTransformer):
        def __init__(self, seen) -> None:
            super().__init__()
            self._seen = seen
            self._requirements = set(seen)
            self._extended_requirements = _extend_domain_requirements(self._requirements)

        def requirements(self, args):
            super().requirements(args)
            self._requirements |= self._seen
            self._extended_requirements = _extend_domain_requirements(self._requirements)
            return dict(requirements=set(self._requirements))

        def types(self, args):
            """`object`, the root type, is always available: the package drops it as a parent
            (`a - object`) and then refused `?x - object` and a type declared as `object`."""
            from pddl.custom_types import name

            out = super().types(args)
            out["types"].setdefault(name("object"), None)
            return out

        def domain(self, args):  # `Domain` checks typing against the requirements the transformer saw
            return super().domain([*args[:-1], dict(requirements=set(self._requirements)), args[-1]])

        def action_def(self, args):
            """The package pairs up the body's children and type-checks both parts: an absent
            `:precondition` or `:effect` (legal PDDL) is the empty conjunction."""
            from pddl.logic.base import And

            body = args[5]
            if isinstance(body, Tree):
                kids = [c for c in body.children if c is not None]
                for key in (":precondition", ":effect"):
                    if not any(isinstance(c, str) and c.lower() == key for c in kids[::2]):
                        kids += [key, And()]
                body = Tree(body.data, kids, body.meta)
            return super().action_def([*args[:5], body, *args[6:]])

    class _Problem(ProblemTransformer):
        def __init__(self, seen) -> None:
            super().__init__()
            self._domain_transformer = _Domain(seen)

        def requirements(self, args):
            out = super().requirements(args)
            dt = self._domain_transformer
            dt._requirements |= out[1]
            dt._extended_requirements = _extend_domain_requirements(dt._requirements)
            return out

        # the package's problem transformer lacks these, so `forall`/`exists` goals failed with
        # "'Tree' object is not iterable"; the domain transformer reads them the same way
        def typed_list_variable(self, args):
            return self._domain_transformer.typed_list_variable(args)

        def type_def(self, args):
            return self._domain_transformer.type_def(args)

    return _Domain, _Problem
