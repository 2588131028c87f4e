"""`fss-sat demo`: the main job on two embedded frames, computed by the package at run time.

1. **The seed paper's Figure 1 scene** on the shipped `tables` domain, problem `p01` (the
   paper's items and tables: milk-carton, green-bottle, red-apple on wood-, white- and
   black-table). The paper's text gives no numbers for Figure 1b, so `TABLES_FRAME` holds
   probabilities of our own, chosen in its spirit: the carton is likely on the wood table
   but also above t = 0.2 on the white table and in the gripper, and the gripper is likely
   holding the green bottle but also "empty". Thresholding at t = 0.2 (Figure 1c) then puts
   one item in two places and the gripper in three states; the greedy co-occurrence sampler
   (Figure 1d) cancels the same four (canceled, canceler) pairs as the figure's list; MaxSAT
   returns the exact maximum-likelihood valid state.
2. **A 3-cycle** on the shipped `blocksworld` `p03` (3 blocks): `on(a,b) on(b,c) on(c,a)` is
   highly probable. Every pair of those atoms co-occurs in some reachable state, so a sampler
   that only compares pairs cannot see the cycle; MaxSAT, with the `acyclic(on)` rule, can.

Only the input probabilities are embedded; everything else is computed by `run_demo()` into
frozen dataclasses, printed by `render` (rich) or `Demo.to_json`, deterministically.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

#: Figure 1b in spirit (see the module docstring): one probability per feature of tables p01.
TABLES_FRAME: Mapping[str, float] = {
    "on-table(milk-carton,wood-table)": 0.81,
    "on-table(milk-carton,white-table)": 0.43,
    "on-table(milk-carton,black-table)": 0.06,
    "on-table(green-bottle,wood-table)": 0.04,
    "on-table(green-bottle,white-table)": 0.17,
    "on-table(green-bottle,black-table)": 0.05,
    "on-table(red-apple,wood-table)": 0.08,
    "on-table(red-apple,white-table)": 0.12,
    "on-table(red-apple,black-table)": 0.74,
    "robot-gripping(milk-carton)": 0.27,
    "robot-gripping(green-bottle)": 0.88,
    "robot-gripping(red-apple)": 0.09,
    "robot-gripper-empty()": 0.52,
}

#: The (canceled, canceler) list printed under Figure 1d of the seed paper, for comparison.
FIGURE_1D_PAIRS: tuple[tuple[str, str], ...] = (
    ("robot-gripper-empty()", "robot-gripping(green-bottle)"),
    ("robot-gripping(milk-carton)", "robot-gripping(green-bottle)"),
    ("on-table(milk-carton,white-table)", "on-table(milk-carton,wood-table)"),
    ("robot-gripping(milk-carton)", "on-table(milk-carton,wood-table)"),
)

#: A blocksworld p03 frame whose most probable atoms form the cycle a -> b -> c -> a.
BLOCKS_FRAME: Mapping[str, float] = {
    "on(a,a)": 0.02,
    "on(a,b)": 0.91,
    "on(a,c)": 0.06,
    "on(b,a)": 0.07,
    "on(b,b)": 0.02,
    "on(b,c)": 0.86,
    "on(c,a)": 0.78,
    "on(c,b)": 0.05,
    "on(c,c)": 0.02,
    "ontable(a)": 0.08,
    "ontable(b)": 0.10,
    "ontable(c)": 0.16,
    "clear(a)": 0.18,
    "clear(b)": 0.04,
    "clear(c)": 0.05,
    "handempty()": 0.90,
    "holding(a)": 0.26,
    "holding(b)": 0.05,
    "holding(c)": 0.04,
}

THRESHOLD = 0.2  # the paper's Figure 1 threshold, used by every method (a prior for MaxSAT)

METHODS = ("threshold", "greedy", "maxsat")
METHOD_LABEL = {"threshold": "threshold t", "greedy": "greedy FSS", "maxsat": "MaxSAT"}


# ---------------------------------------------------------------- value types


@dataclass(frozen=True, slots=True)
class RuleCount:
    """How many of one rule's constraints a state satisfies."""

    rule: str
    satisfied: int
    total: int


@dataclass(frozen=True, slots=True)
class StateRow:
    """One method's state on a frame.

    `score` is what MaxSAT maximises: the sum over true atoms of `logit(p) - logit(t)`
    (the log-likelihood with the threshold prior, up to a constant); `log_likelihood` is the
    plain `sum log p / log(1 - p)`. `violated` are the broken constraints with their lifted
    source; `explanation` is `fss_sat.explain`'s full answer for an invalid state.
    """

    method: str
    atoms: tuple[str, ...]
    bits: tuple[bool, ...]
    reachable: bool
    log_likelihood: float
    score: float
    violated: tuple  # tuple[fss_sat.debug.Violation, ...]
    per_rule: tuple[RuleCount, ...]
    explanation: object | None  # fss_sat.debug.Explanation for invalid states, else None

    @property
    def n_satisfied(self) -> int:
        return sum(r.satisfied for r in self.per_rule)

    def to_json(self) -> dict:
        return {
            "method": self.method,
            "atoms": list(self.atoms),
            "reachable": self.reachable,
            "log_likelihood": round(self.log_likelihood, 6),
            "score": round(self.score, 6),
            "violated": [v.to_json() for v in self.violated],
            "satisfied_per_rule": {r.rule: {"satisfied": r.satisfied, "total": r.total} for r in self.per_rule},
        }


@dataclass(frozen=True, slots=True)
class Scene:
    """One frame, its task and the states the three methods give."""

    key: str
    title: str
    note: str
    domain: str
    problem: str
    threshold: float
    probabilities: tuple[tuple[str, float], ...]  # canonical feature order
    n_reachable: int
    n_constraints: int
    cancel_pairs: tuple[tuple[str, str], ...]  # (canceled, canceler), in the greedy's visiting order
    rows: tuple[StateRow, ...]

    def row(self, method: str) -> StateRow:
        for r in self.rows:
            if r.method == method:
                return r
        raise KeyError(method)

    def to_json(self) -> dict:
        return {
            "scene": self.key,
            "title": self.title,
            "domain": self.domain,
            "problem": self.problem,
            "threshold": self.threshold,
            "probabilities": dict(self.probabilities),
            "n_reachable": self.n_reachable,
            "n_constraints": self.n_constraints,
            "cancel_pairs": [list(p) for p in self.cancel_pairs],
            "rows": [r.to_json() for r in self.rows],
        }


@dataclass(frozen=True, slots=True)
class Demo:
    scenes: tuple[Scene, ...]
    backend: str

    def to_json(self) -> dict:
        return {"backend": self.backend, "scenes": [s.to_json() for s in self.scenes]}


# ---------------------------------------------------------------- computing


def _scene(
    key: str, title: str, note: str, domain: str, problem: str, frame: Mapping[str, float], backend: str
) -> Scene:
    from fss_sat.debug import explain, violated_rows, violations
    from fss_sat.domain import load_task
    from fss_sat.samplers import GreedyCoocSampler, MaxSatSampler, ThresholdSampler
    from fss_sat.samplers.base import log_likelihood, log_odds
    from fss_sat.statespace import StateSpace

    task = load_task(domain, problem)
    space = StateSpace.build(task)
    P = np.array([[frame[f] for f in task.features]], dtype=float)

    greedy = GreedyCoocSampler(task, threshold=THRESHOLD).fit(space.bit_matrix())
    maxsat = MaxSatSampler(task, threshold=THRESHOLD, backend=backend).fit()
    cons = maxsat.constraints_  # every sound rule; the same set judges all three states
    states = {
        "threshold": ThresholdSampler(task, threshold=THRESHOLD).predict(P)[0],
        "greedy": greedy.predict(P)[0],
        "maxsat": maxsat.predict(P)[0],
    }
    W = log_odds(P, THRESHOLD)[0]
    rules = list(dict.fromkeys(c.rule for c in cons))  # in derivation order
    rule_of = np.array([c.rule for c in cons], dtype=object)
    rows = []
    for method in METHODS:
        bits = np.asarray(states[method], dtype=bool)
        broken = violated_rows(task, cons, bits[None, :])[0]
        per_rule = tuple(
            RuleCount(r, int(((rule_of == r) & ~broken).sum()), int((rule_of == r).sum())) for r in rules
        )
        reachable = space.contains(bits)
        ex = None if reachable else explain(task, bits, constraints=cons)
        rows.append(
            StateRow(
                method=method,
                atoms=task.atoms_from_bits(bits),
                bits=tuple(bool(b) for b in bits),
                reachable=bool(reachable),
                log_likelihood=float(log_likelihood(P, bits[None, :])[0]),
                score=float(W[bits].sum()),
                violated=violations(task, cons, bits),
                per_rule=per_rule,
                explanation=ex,
            )
        )
    return Scene(
        key=key, title=title, note=note, domain=domain, problem=problem, threshold=THRESHOLD,
        probabilities=tuple((f, float(frame[f])) for f in task.features),
        n_reachable=len(space),
        n_constraints=len(cons),
        cancel_pairs=tuple(greedy.cancel_pairs(P)),
        rows=tuple(rows),
    )


def run_demo(backend: str = "rc2") -> Demo:
    """Both demo scenes, computed now, with the MaxSAT `backend` (`rc2`, the default because it
    starts faster than OR-Tools, or `cpsat`: both exact, the same states)."""
    tables = _scene(
        "tables",
        "Figure 1 of the seed paper: tables p01",
        "Probabilities in the spirit of Figure 1b (the paper prints no numbers): the carton is likely "
        "on the wood table, also above t on the white table and in the gripper; the gripper likely "
        "holds the green bottle, yet also looks empty.",
        "tables",
        "p01",
        TABLES_FRAME,
        backend,
    )
    blocks = _scene(
        "blocksworld",
        "A 3-cycle greedy cannot repair: blocksworld p03",
        "on(a,b), on(b,c) and on(c,a) are all likely. Each pair of them co-occurs in some reachable "
        "state, so pairwise co-occurrence cancels nothing among them; only a cycle rule sees the cycle.",
        "blocksworld",
        "p03",
        BLOCKS_FRAME,
        backend,
    )
    return Demo((tables, blocks), backend)


# ---------------------------------------------------------------- rendering


def _fmt_p(p: float) -> str:
    return f"{p:.2f}"


def render(demo: Demo, console=None) -> None:
    """Print the demo with rich tables (to `console`, default stdout)."""
    from rich.console import Console
    from rich.table import Table

    out = console or Console(highlight=False, soft_wrap=False)
    out.print("[bold]fss-sat demo[/bold]: per-atom probabilities -> the most likely state that obeys the domain")
    for n, sc in enumerate(demo.scenes, 1):
        t = sc.threshold
        out.print()
        out.rule(f"[bold]{n}. {sc.title}[/bold]")
        out.print(sc.note)
        out.print(
            f"{sc.domain} {sc.problem}: {len(sc.probabilities)} features, {sc.n_reachable} reachable states (BFS), "
            f"{sc.n_constraints} constraints derived from the PDDL"
        )

        fig = " (cf. Figure 1b)" if sc.key == "tables" else ""
        probs = Table(title=f"the frame: per-atom probabilities{fig}", title_justify="left")
        probs.add_column("feature")
        probs.add_column("p", justify="right")
        probs.add_column(f"p >= {t:g}", justify="center")
        for f, p in sc.probabilities:
            probs.add_row(f, _fmt_p(p), "1" if p >= t else "")
        out.print(probs)

        th, gr, ms = sc.row("threshold"), sc.row("greedy"), sc.row("maxsat")
        _print_state(out, f"thresholding at t = {t:g}" + (" (Figure 1c)" if sc.key == "tables" else ""), th)
        if th.violated:
            _print_violations(out, "rules the thresholded state breaks", th)

        pairs = Table(
            title="greedy co-occurrence sampler (the paper's FSS): (canceled, canceler) pairs, in the order "
            "applied; the canceler has the higher p",
            title_justify="left",
        )
        pairs.add_column("#", justify="right")
        pairs.add_column("canceled")
        pairs.add_column("canceler")
        for i, (a, b) in enumerate(sc.cancel_pairs, 1):
            pairs.add_row(str(i), a, b)
        if not sc.cancel_pairs:
            pairs.add_row("", "(none)", "")
        out.print(pairs)
        if sc.key == "tables":
            if tuple(sc.cancel_pairs) == FIGURE_1D_PAIRS:
                out.print(f"the same {len(FIGURE_1D_PAIRS)} pairs, in the same order, as the list under Figure 1d")
            elif sorted(sc.cancel_pairs) == sorted(FIGURE_1D_PAIRS):
                out.print(
                    f"the same {len(FIGURE_1D_PAIRS)} pairs as the list under Figure 1d; one canceler cancels its "
                    "partners at once, and the figure lists them in another order"
                )
            else:
                out.print("NOT the pairs listed under Figure 1d")
        _print_state(out, "greedy" + (" (Figure 1d)" if sc.key == "tables" else ""), gr)
        if gr.violated:
            _print_violations(out, "rules the greedy state still breaks", gr)
        _print_state(out, f"MaxSAT ({demo.backend}, prior -logit({t:g}) on every log-odds)", ms)

        rules = Table(title="constraints satisfied, per rule", title_justify="left")
        rules.add_column("rule")
        for m in METHODS:
            rules.add_column(METHOD_LABEL[m], justify="right")
        for k, rc in enumerate(th.per_rule):
            cells = []
            for r in (th, gr, ms):
                c = r.per_rule[k]
                cells.append(f"{c.satisfied}/{c.total}" + ("" if c.satisfied == c.total else " !"))
            rules.add_row(rc.rule, *cells)
        rules.add_section()
        rules.add_row("all", *(f"{r.n_satisfied}/{sc.n_constraints}" for r in (th, gr, ms)))
        out.print(rules)

        summary = Table(
            title="the three states (score = sum over true atoms of logit p - logit t, what MaxSAT maximises)",
            title_justify="left",
        )
        summary.add_column("method")
        summary.add_column("reachable (BFS)", justify="center")
        summary.add_column("broken", justify="right")
        summary.add_column("score", justify="right")
        for r in (th, gr, ms):
            summary.add_row(
                METHOD_LABEL[r.method], "yes" if r.reachable else "NO", str(len(r.violated)), f"{r.score:.3f}"
            )
        out.print(summary)
    out.print()
    final = Table(title="in short: is each method's state valid (reachable from :init)?", title_justify="left")
    final.add_column("frame")
    for m in METHODS:
        final.add_column(METHOD_LABEL[m], justify="center")
    for sc in demo.scenes:
        final.add_row(f"{sc.domain} {sc.problem}", *(_verdict(sc.row(m)) for m in METHODS))
    out.print(final)


def _verdict(row: StateRow) -> str:
    if row.reachable:
        return "valid"
    rules = ", ".join(dict.fromkeys(v.rule for v in row.violated))
    return f"INVALID ({rules or 'no rule broken, yet unreachable'})"


def _print_state(out, label: str, row: StateRow) -> None:
    verdict = "VALID: reachable from :init" if row.reachable else "INVALID: not reachable from :init"
    broken = f"{len(row.violated)} constraint(s) broken" if row.violated else f"all {row.n_satisfied} constraints hold"
    out.print(f"[bold]{label}[/bold]: {verdict} (BFS), {broken}")
    out.print("  " + " ".join(row.atoms), markup=False)


def _print_violations(out, title: str, row: StateRow) -> None:
    from rich.table import Table

    t = Table(title=f"{title} (fss_sat.explain: rule and lifted source)", title_justify="left")
    t.add_column("rule", no_wrap=True)
    t.add_column("lifted source (and true atoms it does not name)", overflow="fold")
    for v in row.violated:
        cell = v.source
        if not all(a in v.source for a in v.atoms):
            cell += "\n  true: " + "\n        ".join(v.atoms)
        t.add_row(v.rule, cell)
    out.print(t)
    ex = row.explanation
    if ex is not None and ex.min_flips:
        fixed = "reachable" if ex.flipped_reachable else "not reachable"
        flips = ", ".join(f"{a} {'1->0' if a in row.atoms else '0->1'}" for a in ex.min_flips)
        n = len(ex.min_flips)
        out.print(f"  fewest flips that repair it ({n}, {fixed}; not the most likely repair): {flips}", markup=False)
