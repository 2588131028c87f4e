"""Multi-hop cycle bans for binary fluent relations that are acyclic in every reachable state.

Detection is an induction over actions, checked per ground action with a SAT solver:
- the initial graph of relation R is acyclic;
- an action adds at most one R edge `R(a,b)`; with `a = b` its precondition must be
  unsatisfiable under the sound constraints (static facts and invariants);
- otherwise the precondition, under those constraints, must rule out that after the action's
  deletes `a` still has an incoming R edge *and* `b` still has an outgoing one. A new cycle
  through `a -> b` needs a path `b ~> a` of old edges, which needs both. Edges the sound
  constraints fix false are left out of those two sets (they cannot hold), so most checks
  need no SAT call.
If every action passes, no reachable state has an R cycle: states are reached from an acyclic
init by actions, each preserving acyclicity. A relation that fails any check is not declared
acyclic, so the result is sound whenever the constraints it uses are sound.

Conditional effects: an R edge a conditional effect adds counts as a possible add (so an
action with two different possible R edges fails). The checks above are made once per way
the single edge can be added, assuming the precondition and, for a conditional add, that
effect's condition (when it does not hold, the edge is not added and nothing changes R). A
conditional delete is relied on only when its condition is among those assumed literals.
"""

from __future__ import annotations

from collections.abc import Sequence

from fss_sat.constraints.base import Constraint, find_cycle
from fss_sat.constraints.cnf import VarPool, primitive_clauses
from fss_sat.domain import Task
from fss_sat.solve.sat import SatSession


def candidate_relations(task: Task) -> list[tuple[str, tuple[str, ...]]]:
    """Binary fluent predicates with objects that can appear in both argument positions."""
    out = []
    for p in task.predicates:
        if not p.fluent or p.arity != 2:
            continue
        first = task.objects_of(p.params[0][1])
        second = set(task.objects_of(p.params[1][1]))
        nodes = tuple(o for o in first if o in second)
        if len(nodes) >= 2:
            out.append((p.name, nodes))
    return out


class _SoundnessCheck:
    """A SAT session (`fss_sat.solve.sat`) over the sound constraints' clauses, built on the
    first query (so pysat is loaded only when a check needs it) and shared by every relation's
    proof: each cycle query adds its clauses under fresh selector variables it assumes, so
    queries do not interfere."""

    def __init__(self, task: Task, sound: Sequence[Constraint]) -> None:
        self.task, self.sound = task, sound
        self._session: SatSession | None = None

    def solve(self, assumptions: list[int], *clauses: list[int]) -> bool:
        """Whether the sound clauses, the `assumptions` and the given `clauses` are satisfiable."""
        if self._session is None:
            pool = VarPool(self.task)
            self._session = SatSession([cl for c in self.sound for cl in primitive_clauses(c, pool)], n_vars=pool.top)
        return self._session.solve_with(clauses, assumptions)

    def close(self) -> None:
        if self._session is not None:
            self._session.close()
            self._session = None


def prove_acyclic(
    task: Task, pred: str, nodes: Sequence[str], sound: Sequence[Constraint], solver: _SoundnessCheck | None = None
) -> str | None:
    """None if `pred` is proved acyclic; otherwise the reason the proof failed. `solver` (over
    the same `sound` constraints) lets several proofs share one SAT solver."""
    if solver is None:
        own = _SoundnessCheck(task, sound)
        try:
            return prove_acyclic(task, pred, nodes, sound, own)
        finally:
            own.close()
    idx = task.index
    init_true = [task.features[i] for i in task.init if task.atoms[i].predicate == pred]
    cyc = find_cycle(init_true)
    if cyc is not None:
        return f"the initial state has the cycle {' -> '.join(cyc)}"
    node_set = set(nodes)
    # per node, the variables of its possible incoming and outgoing edges (in `nodes` order);
    # edges the sound constraints fix false cannot hold, so they need no solver call
    fixed_false = {idx[a] for c in sound if c.kind == "fixed_false" for a in c.atoms if a in idx}
    into: dict[str, list[int]] = {v: [] for v in nodes}
    out_of: dict[str, list[int]] = {v: [] for v in nodes}
    for u in nodes:
        for v in nodes:
            i = idx.get(f"{pred}({u},{v})")
            if i is not None and i not in fixed_false:
                into[v].append(i + 1)
                out_of[u].append(i + 1)
    for act in task.actions:
        ways: dict[int, list[tuple[int, ...]]] = {}  # edge -> assumed condition literals per way to add it
        for i in act.add:
            ways.setdefault(i, []).append(())
        for e in act.cond:
            for i in e.add:
                ways.setdefault(i, []).append((*(p + 1 for p in e.pos), *(-(q + 1) for q in e.neg)))
        edges = [i for i in ways if task.atoms[i].predicate == pred
                 and task.atoms[i].args[0] in node_set and task.atoms[i].args[1] in node_set]
        if not edges:
            continue
        if len(edges) > 1:
            return f"action {act} may add {len(edges)} {pred} edges at once"
        a, b = task.atoms[edges[0]].args
        pre = [i + 1 for i in act.pre_pos] + [-(i + 1) for i in act.pre_neg]
        for cond in ways[edges[0]]:
            assumed = pre + list(cond)
            if a == b:
                if solver.solve(assumed):
                    return f"action {act} can add the self-loop {pred}({a},{a})"
                continue
            held = set(assumed)
            deleted = set(act.delete)
            for e in act.cond:
                if all(p + 1 in held for p in e.pos) and all(-(q + 1) in held for q in e.neg):
                    deleted.update(e.delete)
            into_a = [v for v in into[a] if v - 1 not in deleted]
            out_b = [v for v in out_of[b] if v - 1 not in deleted]
            if not into_a or not out_b:
                continue
            if solver.solve(assumed, into_a, out_b):
                return f"action {act} may close a cycle through {pred}({a},{b})"
    return None


def cycle_constraints(task: Task, sound: Sequence[Constraint]) -> tuple[Constraint, ...]:
    """`acyclic` constraints for each relation proved acyclic (see module docstring).

    Only edges that can be true count: those the sound constraints fix false (relaxed
    unreachable) are left out, and so is every edge between two strongly connected components
    of the remaining edge graph, which no cycle can use. One `acyclic` constraint per component
    of two or more nodes, so the encodings grow with the edges that can close a cycle, not with
    all groundings (a bipartite relation such as `at(key,place)` needs none).
    """
    fixed_false = {a for c in sound if c.kind == "fixed_false" for a in c.atoms}
    out = []
    solver = _SoundnessCheck(task, sound)
    try:
        proved = [(pred, nodes) for pred, nodes in candidate_relations(task)
                  if prove_acyclic(task, pred, nodes, sound, solver) is None]
    finally:
        solver.close()
    for pred, nodes in proved:
        loops = tuple(f"{pred}({u},{u})" for u in nodes if f"{pred}({u},{u})" in task.index)
        if loops:
            out.append(Constraint(f"acyclic({pred})", "fixed_false", f"self-loops of the acyclic relation {pred}", loops))
        possible = {
            (u, v) for u in nodes for v in nodes
            if u != v and (e := f"{pred}({u},{v})") in task.index and e not in fixed_false
        }
        for comp in strongly_connected(nodes, possible):
            inside = set(comp)
            atoms = tuple(f"{pred}({u},{v})" for u in comp for v in comp if (u, v) in possible and v in inside)
            part = "" if len(comp) == len(nodes) else f" of its {len(nodes)} ({len(atoms)} possible edges)"
            out.append(
                Constraint(
                    f"acyclic({pred})",
                    "acyclic",
                    f"relation {pred} over {len(comp)} objects{part} has no cycle in any reachable state (induction over actions)",
                    atoms,
                    comp,
                )
            )
    return tuple(out)


def strongly_connected(nodes: Sequence[str], edges: set[tuple[str, str]]) -> list[tuple[str, ...]]:
    """The strongly connected components of two or more nodes of the graph (`nodes`, `edges`),
    each in `nodes` order, ordered by their first node (Tarjan's algorithm, iterative)."""
    succ: dict[str, list[str]] = {u: [] for u in nodes}
    for u in nodes:
        succ[u] = [v for v in nodes if (u, v) in edges]
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    comps: list[list[str]] = []
    for root in nodes:
        if root in index:
            continue
        work = [(root, 0)]
        while work:
            u, i = work.pop()
            if i == 0:
                index[u] = low[u] = len(index)
                stack.append(u)
                on_stack.add(u)
            if i < len(succ[u]):
                work.append((u, i + 1))
                v = succ[u][i]
                if v not in index:
                    work.append((v, 0))
                elif v in on_stack:
                    low[u] = min(low[u], index[v])
                continue
            if low[u] == index[u]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == u:
                        break
                comps.append(comp)
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[u])
    pos = {u: k for k, u in enumerate(nodes)}
    out = [tuple(sorted(c, key=pos.__getitem__)) for c in comps if len(c) >= 2]
    return sorted(out, key=lambda c: pos[c[0]])
