"""A `GroundProblem` as Fast Downward's SAS+ task (translator output format, version 3), so
the search runs without the translator.

On a large ground task the translator is the bottleneck: it parses the ground actions as PDDL
and instantiates them again (IPC parking-sat14, 51,772 actions: 45 s of a 60 s limit). Here each
feature an action, a condition or the goal mentions is a binary variable (value 0
`NegatedAtom`, 1 `Atom`), and fss_sat's own invariant groups that hold in the start state are
the task's mutex groups, which the landmark heuristics read. Groups from invariant synthesis
are inductive, so they hold in every state reached from a state where they hold.

Effects keep the ground task's semantics: an effect fires when its condition holds and none of
its `unless` cubes does (add wins); "not (a and b)" becomes one effect per way of falsifying
each cube. Each goal disjunction is a derived variable with one rule per case.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from itertools import product

from fss_sat.planning.ground_problem import GroundEffectSpec, GroundProblem

MAX_SPLIT = 256  # effects one `unless` expansion may produce; past it, the caller uses the PDDL path


class TooWide(Exception):
    """An effect's `unless` cubes multiply into more than MAX_SPLIT cases."""


def _mentioned(gp: GroundProblem) -> list[int]:
    used: set[int] = set(gp.goal[0]) | set(gp.goal[1])
    for d in gp.goal_any:
        for pos, neg in d:
            used.update(pos)
            used.update(neg)
    for a in gp.actions:
        used.update(a.pre[0])
        used.update(a.pre[1])
        for e in a.effects:
            used.add(e.atom)
            used.update(e.when[0])
            used.update(e.when[1])
            for pos, neg in e.unless:
                used.update(pos)
                used.update(neg)
    return sorted(used)


def _conditions(e: GroundEffectSpec) -> Iterator[dict[int, int]]:
    """Every conjunction (feature -> value) under which `e` fires; contradictory ones skipped."""
    base = {i: 1 for i in e.when[0]} | {i: 0 for i in e.when[1]}
    if any(i in e.when[0] for i in e.when[1]):
        return
    ways: list[list[tuple[int, int]]] = []
    for pos, neg in e.unless:
        falsify = [(i, 0) for i in pos] + [(i, 1) for i in neg]
        if not falsify:
            return  # "not true": the effect never fires
        ways.append(falsify)
    n = 1
    for w in ways:
        n *= len(w)
    if n > MAX_SPLIT:
        raise TooWide(f"{n} cases")
    seen: set[tuple[tuple[int, int], ...]] = set()
    for pick in product(*ways):
        cond = dict(base)
        if any(cond.setdefault(i, v) != v for i, v in pick):
            continue
        key = tuple(sorted(cond.items()))
        if key not in seen:
            seen.add(key)
            yield cond


def to_sas(gp: GroundProblem, mutex_groups: Sequence[Sequence[int]] = ()) -> str:
    """The SAS+ text of `gp` (deterministic). Operator k is named `a<k>`, like the PDDL path.
    `mutex_groups`: feature groups of which at most one is true in every reachable state.
    Raises `TooWide` where an effect would split into more than MAX_SPLIT effects."""
    features = _mentioned(gp)
    var = {f: k for k, f in enumerate(features)}
    names = gp.atoms if gp.atoms else tuple(f"f{i}" for i in range(gp.n_features))

    def fact_name(i: int) -> str:
        name, *args = names[i].strip("()").split()
        return f"{name}({', '.join(args)})"

    out = ["begin_version", "3", "end_version", "begin_metric", "1" if gp.metric else "0", "end_metric"]
    n_derived = len(gp.goal_any)
    out.append(str(len(features) + n_derived))
    for f in features:
        a = fact_name(f)
        out += ["begin_variable", f"var{var[f]}", "-1", "2", f"NegatedAtom {a}", f"Atom {a}", "end_variable"]
    for k in range(n_derived):
        out += ["begin_variable", f"var{len(features) + k}", "0", "2",
                f"NegatedAtom fss-goal-{k + 1}()", f"Atom fss-goal-{k + 1}()", "end_variable"]
    init = set(gp.init)
    groups = []
    for g in mutex_groups:
        kept = sorted({var[i] for i in g if i in var})
        if len(kept) >= 2 and sum(1 for i in g if i in init) <= 1:
            groups.append(kept)
    out.append(str(len(groups)))
    for kept in groups:
        out += ["begin_mutex_group", str(len(kept)), *(f"{v} 1" for v in kept), "end_mutex_group"]
    out.append("begin_state")
    out += ["1" if f in init else "0" for f in features]
    out += ["0"] * n_derived
    out.append("end_state")
    goal = sorted([(var[i], 1) for i in gp.goal[0]] + [(var[i], 0) for i in gp.goal[1]])
    goal += [(len(features) + k, 1) for k in range(n_derived)]
    out += ["begin_goal", str(len(goal)), *(f"{v} {x}" for v, x in goal), "end_goal"]
    operators: list[str] = []
    n_ops = 0
    for k, a in enumerate(gp.actions):
        pre = {i: 1 for i in a.pre[0]} | {i: 0 for i in a.pre[1]}
        effects: list[str] = []
        touched: set[int] = set()
        for e in a.effects:
            post = 1 if e.value else 0
            for cond in _conditions(e):
                if any(pre.get(i, v) != v for i, v in cond.items()):
                    continue  # the precondition contradicts it: never fires
                rest = sorted((var[i], v) for i, v in cond.items() if i not in pre)
                effects.append(" ".join([str(len(rest)), *(f"{v} {x}" for v, x in rest),
                                         str(var[e.atom]), str(pre.get(e.atom, -1)), str(post)]))
                touched.add(e.atom)
        if not effects:
            continue  # changes nothing (Fast Downward's reader refuses an operator without effects)
        prevail = sorted((var[i], v) for i, v in pre.items() if i not in touched)
        n_ops += 1
        operators += ["begin_operator", f"a{k}", str(len(prevail)), *(f"{v} {x}" for v, x in prevail),
                      str(len(effects)), *effects, str(a.cost if gp.metric else 1), "end_operator"]
    out.append(str(n_ops))
    out += operators
    rules: list[str] = []
    n_rules = 0
    for k, d in enumerate(gp.goal_any):
        for pos, neg in d:
            cond = sorted([(var[i], 1) for i in pos] + [(var[i], 0) for i in neg])
            rules += ["begin_rule", str(len(cond)), *(f"{v} {x}" for v, x in cond),
                      f"{len(features) + k} 0 1", "end_rule"]
            n_rules += 1
    out.append(str(n_rules))
    out += rules
    return "\n".join(out) + "\n"
