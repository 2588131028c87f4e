"""Fast Downward on a `GroundProblem`: the ground task written as PDDL, solved by the Fast
Downward driver that up-fast-downward ships (its wheel carries the binaries).

The problem does not go through unified-planning's model: building it checks every new
action's name against all earlier ones, so a ground task of 23,763 actions (IPC agricola) took
88 s to build and 50 s to write back as PDDL, where this writer takes well under a second. In
the PDDL (`to_pddl`) each feature keeps its own atom over the task's objects, the actions are
the ground ones as 0-ary actions `a<k>`, each goal disjunction is a 0-ary derived atom, and
costs are `(increase (total-cost) c)` under `(:metric minimize (total-cost))`.

Configurations: lama-first (satisficing); with `optimal`, A* with LM-cut, with h^max where
there are conditional effects, and blind where the goal has disjunctions (derived atoms: LM-cut
supports neither, and h^max may be unsafe with axioms). A search that ends without a plan but
without a proof is rerun with blind A*, which proves unsolvability. Exit codes follow Fast
Downward's documented ones.
"""

from __future__ import annotations

import importlib.resources
import math
import os
import re
import subprocess
import sys
import tempfile

from fss_sat.planning.ground_problem import Cube, GroundProblem
from fss_sat.planning.sas import TooWide, to_sas

Reply = tuple[str, tuple[int, ...] | None, str, str]  # status, action indices, message, engine
FOUND = (0, 1, 2, 3)
UNSOLVABLE = (10, 11)
INCOMPLETE = (12, 13)
OUT_OF_TIME = (21, 23, 24)
OUT_OF_MEMORY = (20, 22)
KILLED_BY_LIMIT = (232, -24, 152)  # a component killed by the driver's CPU limit (SIGXCPU)
# Fast Downward's invariant synthesis checks every candidate against every pair of an action's
# effects: on a ground action with thousands of conditional effects (IPC rubiks-cube: 2,016
# each) it ran past 120 s, where the task solves in a second without it. Past this many
# conditional effects in one action, the translator gets no invariant candidates.
MAX_CONDITIONAL_EFFECTS_FOR_INVARIANTS = 500
# Past this many ground actions the task goes to the search as SAS+ (`sas.to_sas`), skipping the
# translator, which parses and instantiates ground PDDL at about 1 ms an action (IPC parking,
# 51,772 actions: 45 s); below it the translator's own invariants (multi-valued variables) win.
SAS_ABOVE_ACTIONS = 10_000


def to_pddl(gp: GroundProblem) -> tuple[str, str]:
    """The domain and problem text of `gp` (deterministic: same problem, same bytes).

    Features keep their own atoms (`(on a b)`, over the task's objects as constants) while the
    actions are the ground ones, 0-ary `a<k>`: Fast Downward's invariant synthesis then finds
    the mutex groups it would find on the lifted task (it needs the predicates: with one 0-ary
    predicate per feature, its candidates blow up, 10 s on 8-block blocksworld, and it finds
    none, which left its landmarks too weak for childsnack within 120 s).
    """
    atom = list(gp.atoms)
    preds: dict[str, int] = {}
    objects: dict[str, None] = {}
    for a in atom:
        name, *args = a[1:-1].split()
        preds.setdefault(name, len(args))
        objects.update(dict.fromkeys(args))

    def cube(c: Cube) -> str:
        pos, neg = c
        parts = [atom[i] for i in pos] + [f"(not {atom[i]})" for i in neg]
        return parts[0] if len(parts) == 1 else f"(and {' '.join(parts)})"

    reqs = ":strips :negative-preconditions :disjunctive-preconditions :conditional-effects"
    reqs += " :derived-predicates" if gp.goal_any else ""
    reqs += " :action-costs" if gp.metric else ""
    goal_names = []  # one 0-ary derived predicate per disjunction of the goal (see below)
    for k in range(1, len(gp.goal_any) + 1):
        name = f"fss-goal-{k}"
        while name in preds:
            name += "-"
        goal_names.append(name)
    out = [f"(define (domain fss-ground) (:requirements {reqs})",
           "(:constants " + " ".join(objects) + ")" if objects else "",
           "(:predicates " + " ".join(f"({' '.join([n, *(f'?x{j}' for j in range(k))])})" for n, k in preds.items())
           + "".join(f" ({n})" for n in goal_names) + ")"]
    if gp.metric:
        out.append("(:functions (total-cost) - number)")
    # A goal disjunction is a derived atom: in the goal itself, Fast Downward's translator would
    # multiply the disjunctions out (optical-telegraphs: 48^4 cases).
    for name, d in zip(goal_names, gp.goal_any):
        out.append(f"(:derived ({name}) (or {' '.join(cube(c) for c in d)}))")
    for k, a in enumerate(gp.actions):
        effects = []
        for e in a.effects:
            lit = atom[e.atom] if e.value else f"(not {atom[e.atom]})"
            cond = ([cube(e.when)] if e.when != ((), ()) else []) + [f"(not {cube(u)})" for u in e.unless]
            if not cond:
                effects.append(lit)
            else:
                effects.append(f"(when {cond[0] if len(cond) == 1 else '(and ' + ' '.join(cond) + ')'} {lit})")
        if gp.metric:
            effects.append(f"(increase (total-cost) {a.cost})")
        pre = cube(a.pre) if a.pre != ((), ()) else "(and)"
        out.append(f"(:action a{k} :parameters () :precondition {pre} :effect (and {' '.join(effects)}))")
    out.append(")")
    goal = ([cube(gp.goal)] if gp.goal != ((), ()) else []) + [f"({n})" for n in goal_names]
    init = " ".join(atom[i] for i in gp.init) + (" (= (total-cost) 0)" if gp.metric else "")
    problem = (f"(define (problem fss-state) (:domain fss-ground) (:init {init}) "
               f"(:goal (and {' '.join(goal)}))" + (" (:metric minimize (total-cost))" if gp.metric else "") + ")")
    return "\n".join(out) + "\n", problem + "\n"


def _inputs(gp: GroundProblem, via: str) -> tuple[dict[str, str], list[str]]:
    """The files Fast Downward reads ({name: text}) and the translator's options."""
    if via == "sas" or (via == "auto" and len(gp.actions) > SAS_ABOVE_ACTIONS):
        try:
            return {"output.sas": to_sas(gp, gp.mutex_groups)}, []
        except TooWide:
            if via == "sas":
                raise
    domain, problem = to_pddl(gp)
    widest = max((sum(1 for e in a.effects if e.when != ((), ()) or e.unless) for a in gp.actions), default=0)
    translate = ["--invariant-generation-max-candidates", "0"] if widest > MAX_CONDITIONAL_EFFECTS_FOR_INVARIANTS else []
    return {"domain.pddl": domain, "problem.pddl": problem}, translate


def solve_fd(gp: GroundProblem, *, optimal: bool, timeout: float, via: str = "auto") -> Reply:
    """Plan for `gp` with Fast Downward within `timeout` seconds (its `--overall-time-limit`).

    `via`: `pddl` (the translator reads `to_pddl`), `sas` (the search reads `to_sas`), or `auto`
    (SAS+ past SAS_ABOVE_ACTIONS ground actions)."""
    if optimal:  # LM-cut has neither conditional effects nor axioms (the goal's disjunctions)
        search = "astar(blind())" if gp.goal_any else "astar(hmax())" if gp.has_conditional_effects else "astar(lmcut())"
        config, name = ["--search", search], f"fast-downward {search}"
    else:
        config, name = ["--alias", "lama-first"], "fast-downward lama-first"
    files, translate = _inputs(gp, via)
    with tempfile.TemporaryDirectory(prefix="fss-fd-") as tmp:
        for fname, text in files.items():
            with open(os.path.join(tmp, fname), "w") as f:
                f.write(text)
        inputs = list(files)
        code, steps, log = _run(tmp, config, timeout, inputs, translate)
        if code in INCOMPLETE:  # no plan, no proof: blind A* is complete
            name = f"{name}, then astar(blind())"
            code, steps, log = _run(tmp, ["--search", "astar(blind())"], timeout, inputs, translate)
    if code in FOUND and steps is not None:
        return "found", steps, "", name
    if code in UNSOLVABLE or code in INCOMPLETE:
        return "unsolvable", None, "Fast Downward proved that no plan exists from the state", name
    if code in OUT_OF_TIME or code is None or code in KILLED_BY_LIMIT:
        return "timeout", None, f"Fast Downward found no plan within {timeout:g} s", name
    if code in OUT_OF_MEMORY:
        return "error", None, "Fast Downward ran out of memory", name
    if code in (34, 37):
        return "unsupported", None, f"Fast Downward ({' '.join(config)}) does not support this problem: {log}", name
    return "error", None, f"Fast Downward exited with code {code}: {log}", name


def _run(tmp: str, config: list[str], timeout: float, inputs: list[str],
         translate: list[str] | None = None) -> tuple[int | None, tuple[int, ...] | None, str]:
    """(exit code or None on timeout, the plan's action indices or None, the log's last line);
    `translate`: options for Fast Downward's translator."""
    driver = importlib.resources.files("up_fast_downward").joinpath("downward/fast-downward.py")
    plan = os.path.join(tmp, "plan")
    if os.path.exists(plan):
        os.remove(plan)
    alias = config if config[0] == "--alias" else []
    cmd = [sys.executable, str(driver), "--plan-file", plan, "--overall-time-limit", f"{max(1, math.ceil(timeout))}s",
           *alias, *inputs,
           *(["--translate-options", *translate] if translate else []),
           *([] if alias else ["--search-options", *config])]
    # The driver and its translator and search stay in the worker's process group, which the
    # caller kills as a whole at its time limit (a session of their own outlived the worker).
    proc = subprocess.Popen(cmd, cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        log, _ = proc.communicate(timeout=timeout + 10)  # the driver's own limit first
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        return None, None, ""
    lines = [line for line in log.splitlines() if line.strip()]
    last = lines[-1].strip()[:200] if lines else "(no output)"
    if not os.path.exists(plan):
        return proc.returncode, None, last
    with open(plan) as f:
        steps = tuple(int(m.group(1)) for m in re.finditer(r"^\(a(\d+)\s*\)", f.read(), flags=re.M))
    return proc.returncode, steps, last
