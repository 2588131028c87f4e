"""Grounding time: the cross product of parameter types against the relaxed-reachability grounder.

For generated large problems (grid worlds, logistics, blocksworld, gripper) prints a markdown
table: objects, schemas, cross-product candidates (the product of the parameter type sizes,
summed over schemas), ground actions of the cross product (`load_task(...,
reachable_only=False)`: every binding whose static preconditions hold), the relaxed-reachable
ones (`load_task`'s default), medians over `--repeats` of `load_task` both ways and of the
relaxed fixpoint alone (`relaxed_groundings`). The speed-up is the cross-product load over the
default load. Times are CPU seconds (`time.process_time`). Each row first checks that the
default's ground actions are exactly the relaxed-reachable ones of the cross product, in order
(a counting fixpoint written here).

Run: python benchmarks/bench_grounding.py [--repeats 3] [--quick]
"""

from __future__ import annotations

import argparse
import gc
import math
import random
import statistics
import time
from collections.abc import Callable

from fss_sat import load_task
from fss_sat.domain import Task
from fss_sat.domain.ground import relaxed_groundings
from fss_sat.problems.blocksworld import blocksworld_domain, blocksworld_problem
from fss_sat.problems.gripper import gripper_domain, gripper_problem

# ---------------------------------------------------------------- generators

_GRID_ACTIONS = """
  (:action unlock
    :parameters (?curpos ?lockpos{P} ?key{K} ?shape{S})
    :precondition (and {TP}(conn ?curpos ?lockpos) (key-shape ?key ?shape) (lock-shape ?lockpos ?shape)
                       (at-robot ?curpos) (locked ?lockpos) (holding ?key))
    :effect (and (open ?lockpos) (not (locked ?lockpos))))
  (:action move
    :parameters (?curpos ?nextpos{P})
    :precondition (and {TM}(at-robot ?curpos) (conn ?curpos ?nextpos) (open ?nextpos))
    :effect (and (at-robot ?nextpos) (not (at-robot ?curpos))))
  (:action pickup
    :parameters (?curpos{P} ?key{K})
    :precondition (and {TU}(at-robot ?curpos) (at ?key ?curpos) (arm-empty))
    :effect (and (holding ?key) (not (at ?key ?curpos)) (not (arm-empty))))
  (:action pickup-and-loose
    :parameters (?curpos{P} ?newkey ?oldkey{K})
    :precondition (and {TL}(at-robot ?curpos) (holding ?oldkey) (at ?newkey ?curpos))
    :effect (and (holding ?newkey) (at ?oldkey ?curpos) (not (holding ?oldkey)) (not (at ?newkey ?curpos))))
  (:action putdown
    :parameters (?curpos{P} ?key{K})
    :precondition (and {TU}(at-robot ?curpos) (holding ?key))
    :effect (and (arm-empty) (at ?key ?curpos) (not (holding ?key)))))
"""


def grid(n: int, keys: int, shapes: int, *, typed: bool, seed: int = 0) -> tuple[str, str]:
    """The IPC grid world on an n x n board: locked cells open with a key of their shape.

    `typed=False` is the original IPC-1 formulation: no types, unary type predicates.
    """
    rng = random.Random(seed)
    if typed:
        head = """(define (domain grid) (:requirements :strips :typing) (:types place key shape)
  (:predicates (conn ?x ?y - place) (key-shape ?k - key ?s - shape) (lock-shape ?x - place ?s - shape)
    (at ?r - key ?x - place) (at-robot ?x - place) (locked ?x - place) (holding ?k - key)
    (open ?x - place) (arm-empty))"""
        fill = dict(P=" - place", K=" - key", S=" - shape", TP="", TM="", TU="", TL="")
    else:
        head = """(define (domain grid) (:requirements :strips)
  (:predicates (conn ?x ?y) (key-shape ?k ?s) (lock-shape ?x ?s) (at ?r ?x) (at-robot ?x)
    (place ?p) (key ?k) (shape ?s) (locked ?x) (holding ?k) (open ?x) (arm-empty))"""
        fill = dict(
            P="", K="", S="",
            TP="(place ?curpos) (place ?lockpos) (key ?key) (shape ?shape) ",
            TM="(place ?curpos) (place ?nextpos) ",
            TU="(place ?curpos) (key ?key) ",
            TL="(place ?curpos) (key ?newkey) (key ?oldkey) ",
        )
    actions = _GRID_ACTIONS
    for k, v in fill.items():
        actions = actions.replace("{" + k + "}", v)
    domain = head + actions

    cells = [f"c{x}-{y}" for x in range(n) for y in range(n)]
    ks = [f"key{i}" for i in range(keys)]
    ss = [f"shape{i}" for i in range(shapes)]
    init = [f"(conn c{x}-{y} c{x + dx}-{y + dy})" for x in range(n) for y in range(n)
            for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)) if 0 <= x + dx < n and 0 <= y + dy < n]
    locked = set(rng.sample(cells[1:], max(1, len(cells) // 10)))
    for c in cells:
        init.append(f"(locked {c}) (lock-shape {c} {rng.choice(ss)})" if c in locked else f"(open {c})")
    for k in ks:
        init.append(f"(key-shape {k} {rng.choice(ss)}) (at {k} {rng.choice(cells)})")
    init += [f"(at-robot {cells[0]})", "(arm-empty)"]
    if not typed:
        init += [f"(place {c})" for c in cells] + [f"(key {k})" for k in ks] + [f"(shape {s})" for s in ss]
        objs = " ".join(cells + ks + ss)
    else:
        objs = f"{' '.join(cells)} - place {' '.join(ks)} - key {' '.join(ss)} - shape"
    problem = (f"(define (problem grid-{n}) (:domain grid) (:objects {objs})\n"
               f"  (:init {' '.join(init)})\n  (:goal (and (at {ks[0]} {cells[-1]}))))")
    return domain, problem


_LOGISTICS = """(define (domain logistics) (:requirements :strips :typing)
  (:types truck airplane - vehicle package vehicle - physobj airport location - place city place physobj - object)
  (:predicates (in-city ?loc - place ?city - city) (at ?obj - physobj ?loc - place) (in ?pkg - package ?veh - vehicle))
  (:action load-truck :parameters (?pkg - package ?truck - truck ?loc - place)
    :precondition (and (at ?truck ?loc) (at ?pkg ?loc))
    :effect (and (not (at ?pkg ?loc)) (in ?pkg ?truck)))
  (:action load-airplane :parameters (?pkg - package ?airplane - airplane ?loc - place)
    :precondition (and (at ?pkg ?loc) (at ?airplane ?loc))
    :effect (and (not (at ?pkg ?loc)) (in ?pkg ?airplane)))
  (:action unload-truck :parameters (?pkg - package ?truck - truck ?loc - place)
    :precondition (and (at ?truck ?loc) (in ?pkg ?truck))
    :effect (and (not (in ?pkg ?truck)) (at ?pkg ?loc)))
  (:action unload-airplane :parameters (?pkg - package ?airplane - airplane ?loc - place)
    :precondition (and (in ?pkg ?airplane) (at ?airplane ?loc))
    :effect (and (not (in ?pkg ?airplane)) (at ?pkg ?loc)))
  (:action drive-truck :parameters (?truck - truck ?loc-from - place ?loc-to - place ?city - city)
    :precondition (and (at ?truck ?loc-from) (in-city ?loc-from ?city) (in-city ?loc-to ?city))
    :effect (and (not (at ?truck ?loc-from)) (at ?truck ?loc-to)))
  (:action fly-airplane :parameters (?airplane - airplane ?loc-from - airport ?loc-to - airport)
    :precondition (at ?airplane ?loc-from)
    :effect (and (not (at ?airplane ?loc-from)) (at ?airplane ?loc-to))))"""


def logistics(cities: int, size: int, planes: int, packages: int, seed: int = 0) -> tuple[str, str]:
    """Logistics: `cities` cities of `size` locations (one an airport), a truck per city."""
    rng = random.Random(seed)
    cs = [f"city{i}" for i in range(cities)]
    aps = [f"apt{i}" for i in range(cities)]
    locs = [[f"loc{i}-{j}" for j in range(1, size)] for i in range(cities)]
    trucks = [f"truck{i}" for i in range(cities)]
    ps = [f"plane{i}" for i in range(planes)]
    pk = [f"pkg{i}" for i in range(packages)]
    places = [[a, *ls] for a, ls in zip(aps, locs)]
    init = [f"(in-city {p} {c})" for c, ps_ in zip(cs, places) for p in ps_]
    init += [f"(at {t} {rng.choice(pl)})" for t, pl in zip(trucks, places)]
    init += [f"(at {p} {rng.choice(aps)})" for p in ps]
    init += [f"(at {p} {rng.choice(rng.choice(places))})" for p in pk]
    objs = (f"{' '.join(cs)} - city {' '.join(aps)} - airport {' '.join(x for ls in locs for x in ls)} - location "
            f"{' '.join(trucks)} - truck {' '.join(ps)} - airplane {' '.join(pk)} - package")
    problem = (f"(define (problem logistics-{packages}) (:domain logistics) (:objects {objs})\n"
               f"  (:init {' '.join(init)})\n  (:goal (and (at {pk[0]} {aps[0]}))))")
    return _LOGISTICS, problem


def problems(quick: bool) -> list[tuple[str, Callable[[], tuple[str, str]]]]:
    if quick:
        return [
            ("grid 6x6 typed", lambda: grid(6, 3, 2, typed=True)),
            ("grid 4x4 untyped", lambda: grid(4, 2, 2, typed=False)),
            ("logistics 3x3, 6 pkg", lambda: logistics(3, 3, 1, 6)),
            ("blocksworld 10", lambda: (blocksworld_domain(), blocksworld_problem(10))),
            ("gripper 10", lambda: (gripper_domain(), gripper_problem(10))),
        ]
    return [
        ("grid 20x20 typed, 10 keys", lambda: grid(20, 10, 4, typed=True)),
        ("grid 8x8 untyped (IPC-1)", lambda: grid(8, 4, 3, typed=False)),
        ("logistics 10x4, 3 planes, 60 pkg", lambda: logistics(10, 4, 3, 60)),
        ("blocksworld 30", lambda: (blocksworld_domain(), blocksworld_problem(30))),
        ("blocksworld 100", lambda: (blocksworld_domain(), blocksworld_problem(100))),
        ("gripper 100", lambda: (gripper_domain(), gripper_problem(100))),
    ]


# ---------------------------------------------------------------- measuring


def _inputs(t: Task) -> tuple:
    """What load.py has at hand when it grounds, rebuilt from the task."""
    pred_map = {p.name: p for p in t.predicates}
    return (t.schemas, t.objects, t.object_types, t.types, pred_map, [t.atoms[i] for i in t.init], t.static_atoms)


def reachable_actions(t: Task) -> list[tuple[str, tuple[str, ...]]]:
    """(name, args) of the ground actions of `t` whose preconditions are relaxed-reachable.

    A counting fixpoint over rules `pre -> add`: one per action, one per conditional effect
    (`pre_pos` and the effect's positive condition -> its adds).
    """
    rules = [(set(a.pre_pos), a.add) for a in t.actions]
    rules += [(set(a.pre_pos) | set(e.pos), e.add) for a in t.actions for e in a.cond]
    missing = [len(pre) for pre, _ in rules]
    waiting: dict[int, list[int]] = {}
    for k, (pre, _) in enumerate(rules):
        for p in pre:
            waiting.setdefault(p, []).append(k)
    reached: set[int] = set()
    queue = list(t.init)
    ready = [k for k, m in enumerate(missing) if m == 0]
    while queue or ready:
        for k in ready:
            queue.extend(rules[k][1])
        ready = []
        while queue:
            x = queue.pop()
            if x in reached:
                continue
            reached.add(x)
            for k in waiting.get(x, ()):
                missing[k] -= 1
                if missing[k] == 0:
                    ready.append(k)
    return [(a.name, a.args) for k, a in enumerate(t.actions) if missing[k] == 0]


def _medians(fs: list[Callable[[], object]], repeats: int) -> list[float]:
    """Median CPU seconds of each `f()` (process time: steadier than wall time on a shared
    machine), the functions run in turn in every round so drifts in machine speed hit all."""
    times: list[list[float]] = [[] for _ in fs]
    for _ in range(repeats):
        for f, ts in zip(fs, times):
            gc.collect()
            t0 = time.process_time()
            f()
            ts.append(time.process_time() - t0)
    return [statistics.median(ts) for ts in times]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="small problems, for a smoke test")
    args = ap.parse_args()
    print("| problem | objects | schemas | cross-product candidates | ground actions (cross product) "
          "| relaxed-reachable | load_task, cross product (s) | load_task (s) | relaxed fixpoint alone (s) "
          "| speed-up |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, make in problems(args.quick):
        domain, problem = make()
        full = load_task(domain, problem, reachable_only=False)
        t = load_task(domain, problem)
        assert [(a.name, a.args) for a in t.actions] == reachable_actions(full), f"{name}: differs from the oracle"
        rules = () if not any(p.derived for p in full.predicates) else None
        t_cross, t_load, t_fix = _medians([
            lambda d=domain, p=problem: load_task(d, p, reachable_only=False),
            lambda d=domain, p=problem: load_task(d, p),
            lambda f=full, r=rules: relaxed_groundings(*_inputs(f), r),
        ], args.repeats)
        cand = sum(math.prod(len(full.objects_of(ty)) for _, ty in s.params) for s in full.schemas)
        print(f"| {name} | {len(full.objects)} | {len(full.schemas)} | {cand:,} | {len(full.actions):,} "
              f"| {len(t.actions):,} | {t_cross:.3f} | {t_load:.3f} | {t_fix:.3f} | {t_cross / t_load:.1f}x |",
              flush=True)


if __name__ == "__main__":
    main()
