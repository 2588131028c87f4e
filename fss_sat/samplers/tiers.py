"""The solver tiers of the MaxSAT portfolio (`MaxSatSampler`), and the measurements behind them.

Per frame: the fast path (the thresholded state is valid), then a compiled circuit when the
task is small enough for one, then the solver. With `cycles="auto"` the solver itself starts
from lazy cycle bans (cheapest on noisy views) and switches to the transitive-closure encoding
for a frame that keeps producing cycles (frames of low probabilities, where lazy bans stall).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from fss_sat.constraints.base import Constraint, edge_of
from fss_sat.constraints.forest import forest_cuts, is_functional
from fss_sat.encode import Encoding
from fss_sat.errors import SolverError
from fss_sat.solve import make_backend

#: The portfolio's circuit tier: tasks of at most this many features get a compiled circuit
#: when it fits `PORTFOLIO_MAX_NODES` (a node budget, so the choice is deterministic). Measured:
#: blocksworld 8 (89 features) compiles in 0.5 s to 85,806 nodes and answers a frame whose
#: probabilities are all 0 in 7 ms, where CP-SAT takes 72 ms (blocksworld 6: 1.9 against 127 ms);
#: blocksworld 10 (131 features) passes the budget after 0.21 s, blocksworld 12 (181) after
#: 0.37 s, while gripper with 35 balls (144 features) compiles in 0.03 s to 39,065 nodes and then
#: answers a batch frame in a few microseconds, so the cap sits above both.
PORTFOLIO_MAX_FEATURES = 256
#: The portfolio's matching tier (`fss_sat.samplers.matching`), for tasks without a circuit: at
#: most this many assignment relaxations per frame before the frame goes to the solver.
#: Blocksworld 10 and 12, noisy frames: a median of 1 relaxation, a mean of 5.5, and
#: 0.33 / 0.37 ms a frame where CP-SAT takes 2.7 ms; frames where every weight ties run past
#: the limit and go to the solver.
MATCHING_MAX_NODES = 64
#: A single frame on a circuit of more than `MATCHING_ONE_FRAME_MIN_NODES` nodes tries the
#: matching tier first, with `MATCHING_ONE_FRAME_NODES` relaxations, then the circuit. Measured
#: per frame, circuit / matching: blocksworld 8 (85,806 nodes) 0.75 / 0.14 ms, containers p05
#: (906) 0.18 / 0.13 ms; below about 500 nodes the circuit's scalar pass is the faster one
#: (tables p03, 132 nodes: 0.12 / 0.20 ms).
MATCHING_ONE_FRAME_MIN_NODES = 500
MATCHING_ONE_FRAME_NODES = 8
#: A batch on a circuit of more than `MATCHING_BATCH_MIN_NODES` nodes first takes the matching
#: route for all its frames at once (`fss_sat.samplers.matching_batch`: the root relaxation,
#: then one level below it for the frames the root leaves); the frames it does not prove go
#: through the circuit. Measured per frame in batches of 200 noisy frames, circuit alone / root
#: first: blocksworld 6 (6,844 nodes) 0.018 / 0.025 ms, blocksworld 8 (85,806 nodes) 0.176 /
#: 0.033 ms. With the hand row and column (`fss_sat.samplers.matching_hands`) the root proves 94% of
#: blocksworld 8's noisy frames, 90% at 10 blocks, 85% at 12, and the level below 99.6%, 98.6%
#: and 97.1%: the level costs less than a circuit pass on the few frames left.
MATCHING_BATCH_MIN_NODES = 20_000
MATCHING_TRIAL = 16  # frames before the tier may be judged not to pay (`MaxSatSampler._matching_pays`)
SOLVED_CACHE = 1024  # frames answered from memory per fitted sampler, by their integer weights
PORTFOLIO_MAX_NODES = 200_000

#: CP-SAT presolve costs more than it saves on small models (measured: tables 8x6 1.6 -> 1.0 ms
#: without it), and helps from about a hundred variables on (blocksworld 12, 181 features, lazy
#: bans: noisy views 5.1 / 12.9 / 14.8 ms median at sigma 1 / 2 / 4 without it, 3.5 / 3.8 /
#: 5.4 ms with it). Core-based search goes with it on large models holding the closure, where
#: frames of low probabilities need strong lower bounds (blocksworld 12, all p = 0.1: 6.0 s ->
#: 0.7 s median), and stays off elsewhere (tables 8x6, all p = 0.1: 2.9 -> 32 ms with it)
PRESOLVE_MIN_VARS = 100

#: SatParameters for every portfolio cpsat backend. Probing in presolve costs more than it finds
#: on these models (blocksworld 12 / 20 / 30, lazy bans, median ms at noisy sigma 4 and uniform:
#: 6.9 / 8.2 -> 5.3 / 5.6, 25.3 / 81.0 -> 12.7 / 39.7, 27.4 / 65.5 -> 26.1 / 47.4; the levels
#: model, every p = 0: 40.6 -> 29.4 ms on blocksworld 12, unchanged on 30). A second
#: linearization level was measured too: neutral on lazy bans, 2-5x slower on the levels model.
CPSAT_PARAMS = {"cp_model_probing_level": 0}


def cpsat_backend(enc: Encoding, *, presolve: bool | None = None):
    """The cpsat backend for an encoding: cardinality groups as native AtMostOne / ExactlyOne
    (no auxiliaries), the rest as clauses; presolve only on large models unless `presolve`."""
    hard: list[list[int]] = []
    eo: list[list[int]] = []
    amo: list[list[int]] = []
    n_vars = enc.n_features
    for g in enc.groups:
        c = enc.constraints[g.constraint]
        if c.kind in ("at_most_one", "exactly_one"):
            (eo if c.kind == "exactly_one" else amo).append([enc.var(a) for a in c.atoms])
        else:
            for cl in enc.clauses[g.start : g.end]:
                hard.append(list(cl))
                n_vars = max(n_vars, max(abs(v) for v in cl))
    big = n_vars >= PRESOLVE_MIN_VARS
    cyclic = any(c.kind == "acyclic" for c in enc.constraints)
    pre = big if presolve is None else presolve
    return make_backend(
        "cpsat", hard, enc.n_vars, exactly_one=eo, at_most_one=amo, presolve=pre, core=big and cyclic,
        params=CPSAT_PARAMS,
    )


def ranked_is_strong(base: Encoding, acyclic: Sequence[Constraint]) -> bool:
    """Whether `ranked_backend` would give every relation forest cuts (each is functional)."""
    return all(len(c.nodes) >= 2 and is_functional(c, base.constraints) for c in acyclic)


def ranked_backend(base: Encoding, acyclic: Sequence[Constraint], index: Mapping[str, int]) -> tuple[Any, bool]:
    """`(backend, strong)`: the cpsat backend of `base` (an encoding without the `acyclic`
    constraints) with one level integer per node of each relation, exact acyclicity, plus the
    forest cuts of each functional relation (`fss_sat.constraints.forest`); presolve on. `strong`
    says every relation got cuts. Measured, every p = 0 / 0.1: blocksworld 12 71 / 74 ms (the
    closure with core search: 0.7-1.2 s), 20 0.3 s, 30 0.9 / 1.4 s (the closure: 10 s timeouts);
    levels without cuts time out at 10 s already on blocksworld 8."""
    backend = cpsat_backend(base, presolve=True)
    strong = True
    for c in acyclic:
        pos = {u: k for k, u in enumerate(c.nodes)}
        edges = []
        for a in c.atoms:
            u, v = edge_of(a)
            edges.append((index[a] + 1, pos[u], pos[v]))
        backend.add_acyclic(edges, len(c.nodes))
        cuts = forest_cuts(c, base.constraints)
        strong = strong and bool(cuts)
        for atoms, bound in cuts:
            backend.add_at_most([index[a] + 1 for a in atoms], bound)
    return backend, strong



#: `cycles="auto"`: a frame that needs more than this many new lazy bans is solved again with
#: the transitive-closure encoding. Measured (CP-SAT): noisy views of blocksworld 12 / 20 need
#: 1-3 bans in all (lazy 25 / 18 ms median, closure 32 / 70 ms); frames with every p = 0 need
#: hundreds and time out at 10 s, where the closure takes 85 ms on blocksworld 8.
AUTO_BANS_PER_FRAME = 8


def portfolio_circuit(enc: Encoding):
    """The circuit tier: a `CompiledCircuit` of the hard encoding, or None when the task has
    more than `PORTFOLIO_MAX_FEATURES` features or the circuit passes `PORTFOLIO_MAX_NODES`."""
    if not 0 < enc.n_features <= PORTFOLIO_MAX_FEATURES:
        return None
    from fss_sat.compiled import CompiledCircuit, compile_encoding
    from fss_sat.compiled.compile import CompileConfig

    try:
        circuit = compile_encoding(enc, config=CompileConfig(max_nodes=PORTFOLIO_MAX_NODES, max_seconds=1e9))
        return CompiledCircuit(circuit).warm()
    except SolverError:
        return None
