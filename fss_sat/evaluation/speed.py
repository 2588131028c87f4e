"""The speed benchmark behind `fss-sat bench --speed` (issue 28, item 4): exact samplers against greedy.

Per task and sampler (`GreedyCoocSampler` fitted on a walk of `train_frames` states, the default
`MaxSatSampler()` and the default `CompiledSampler()`, both fitted with `fit()`, no observed
states), measured side by side in one process:

- `fit_s`: one `fit` call;
- `per_frame_ms`: the median of `frames` single-frame `predict` calls, each on a new frame; the
  three samplers take turns on the same frame (greedy, then MaxSAT, then compiled);
- `batch_ms_per_frame`: one `predict` on a batch of `batch` new frames, divided by `batch`, the
  median of `repeats` batches, each new and run by all three in turn;
- `ratio_per_frame`, `ratio_batch`: those times over greedy's on the same frames;
- compiled only: `marginals_frames_per_s` (warm `predict_proba` on a batch of new frames, fewer
  than `batch` when one call would pass `marginal_budget_s`), `ratio_marginals` (its time per
  frame over greedy's batch time per frame), `first_warm_map` (the first `predict` after `fit`,
  on a batch, over the warm batch median) and `first_warm_marginals` (the same for the first
  `predict_proba`, on a second freshly fitted sampler);
- the exactness spot check: every frame MaxSAT and compiled both answered, single or batched,
  must reach the same objective (the sum of log-odds over the true atoms) within `tol`;
  `mismatches` counts those that do not, `max_objective_diff` is the largest difference, and
  `invalid` counts batch answers the MaxSAT sampler's hard constraints reject (greedy's too);
- `meets_cap`: the issue's caps, computed (`cap_for`).

Frames are never reused: `MaxSatSampler` answers a repeated frame from its cache (by integer
weights), so every measurement draws new ones (`FreshFrames`: logit +-`margin` plus
N(0, `sigma`) noise around the states of a seeded random walk). A compiled sampler that passes
its compile budget falls back to MaxSAT with a warning: the row says `fallback` and keeps the
warning in `note`; a sampler that fails to fit is recorded with its error, never raised.
Before the first task the process is warmed up once (`warm_process`), so fit times and first
calls measure what each task costs, not the imports and thread pools a process loads once.

The cost curve (`part` "curve") is per-frame time only, for greedy, MaxSAT and compiled on
`curve` tasks (blocksworld 4-14 blocks, the IPC gripper with 2-8 balls); `plot_speed` draws it.
Tasks are `domain/pNN` (shipped), `domain:N` (generated, as `fss-sat bench --problems`) or
`gripper-ipc:N`: the IPC's untyped gripper with N balls (N = 4 is the IPC's prob01, 144
features; the typed shipped generator `gripper:4` has 20).
"""

from __future__ import annotations

import gc
import math
import time
import warnings
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fss_sat.errors import FssSatError, InputError
from fss_sat.evaluation.speed_report import SAMPLERS, plot_speed, speed_table  # the output half

if TYPE_CHECKING:
    from fss_sat.compiled import CompileConfig

DEFAULT_TASKS: tuple[str, ...] = (
    "tables/p03", "gripper-ipc:4", "containers/p05",
    "blocksworld:6", "blocksworld:8", "blocksworld:10", "blocksworld:12",
)
CURVE_TASKS: tuple[str, ...] = tuple(f"blocksworld:{n}" for n in range(4, 15)) + tuple(f"gripper-ipc:{n}" for n in range(2, 9))
QUICK_CURVE_TASKS: tuple[str, ...] = ("blocksworld:4", "blocksworld:6", "blocksworld:8", "gripper-ipc:2", "gripper-ipc:4")

#: the issue's caps (ratios to greedy; seconds for the compiled fit)
MAXSAT_SMALL_CAP = 3.0  # the kitchen-like, gripper and containers tasks (up to 144 features)
MAXSAT_LARGE_CAP = 10.0  # blocksworld up to 12 blocks (up to 200 features)
COMPILED_BATCH_CAP = 3.0
COMPILED_MARGINALS_CAP = 20.0  # marginals time per frame over greedy's batch time per frame
COMPILED_FIT_CAP_S = 2.0
FIRST_WARM_CAP = 2.0

#: the keys of every row, in order (the `--json` objects)
SPEED_KEYS: tuple[str, ...] = (
    "part", "task", "spec", "domain", "features", "sampler", "fit_s", "per_frame_ms", "batch_ms_per_frame",
    "ratio_per_frame", "ratio_batch", "marginals_frames_per_s", "marginals_ms_per_frame", "ratio_marginals",
    "marginals_frames", "first_warm_map", "first_warm_marginals", "mismatches", "frames_checked",
    "max_objective_diff", "invalid", "timeouts", "fast_path", "by_circuit", "by_matching", "frames", "repeats", "batch",
    "fallback", "error", "note", "meets_cap", "cap_detail",
)


@dataclass(frozen=True, slots=True)
class SpeedConfig:
    """One speed run. `tasks` make the table, `curve` the cost curve (either may be empty);
    `compile_config` is passed to `CompiledSampler(config=...)` (None: its default budgets)."""

    tasks: tuple[str, ...] = DEFAULT_TASKS
    curve: tuple[str, ...] = CURVE_TASKS
    frames: int = 200  # single-frame predict calls per sampler and task
    batch: int = 200  # frames per batch call
    repeats: int = 5  # batches per task, each new
    curve_frames: int = 50  # single-frame calls per curve point
    train_frames: int = 2000  # greedy's training walk
    walk_frames: int = 2000  # the walk the test frames are drawn around
    fail_prob: float = 0.1
    margin: float = 2.0  # logit of a true atom's view (false: -margin)
    sigma: float = 1.5  # logit noise
    seed: int = 0
    marginal_budget_s: float = 5.0  # seconds one compiled predict_proba batch may take
    frame_budget_s: float = 60.0  # the single-frame loop stops past this (at least 5 frames)
    compile_config: CompileConfig | None = None
    tol: float = 1e-6  # nats: objective agreement between MaxSAT and compiled


def quick_config(**overrides: Any) -> SpeedConfig:
    """`--quick`: every table task, fewer frames and repeats, a five-point curve."""
    base: dict[str, Any] = dict(frames=30, repeats=2, curve=QUICK_CURVE_TASKS, curve_frames=15, marginal_budget_s=2.0)
    return SpeedConfig(**(base | overrides))


def check_config(cfg: SpeedConfig) -> None:
    """One-line `InputError`s for the counts and budgets."""
    if not cfg.tasks and not cfg.curve:
        raise InputError("speed bench: no tasks and no curve tasks")
    for what in ("frames", "batch", "repeats", "curve_frames", "train_frames", "walk_frames"):
        v = getattr(cfg, what)
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise InputError(f"speed bench: {what} must be a count >= 1, got {v!r}")
    for what in ("marginal_budget_s", "frame_budget_s", "sigma", "tol"):
        v = getattr(cfg, what)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InputError(f"speed bench: {what} must be a positive number, got {v!r}")
    if not 0.0 <= cfg.fail_prob <= 1.0:
        raise InputError(f"speed bench: fail_prob {cfg.fail_prob} is outside [0, 1]")


# ------------------------------------------------------------------ tasks

#: the IPC's gripper domain (untyped STRIPS, as in tests/data/ipc_dev/gripper/domain.pddl)
IPC_GRIPPER_DOMAIN = """\
(define (domain gripper-strips)
   (:predicates (room ?r) (ball ?b) (gripper ?g) (at-robby ?r) (at ?b ?r) (free ?g) (carry ?o ?g))
   (:action move
       :parameters (?from ?to)
       :precondition (and (room ?from) (room ?to) (at-robby ?from))
       :effect (and (at-robby ?to) (not (at-robby ?from))))
   (:action pick
       :parameters (?obj ?room ?gripper)
       :precondition (and (ball ?obj) (room ?room) (gripper ?gripper) (at ?obj ?room) (at-robby ?room) (free ?gripper))
       :effect (and (carry ?obj ?gripper) (not (at ?obj ?room)) (not (free ?gripper))))
   (:action drop
       :parameters (?obj ?room ?gripper)
       :precondition (and (ball ?obj) (room ?room) (gripper ?gripper) (carry ?obj ?gripper) (at-robby ?room))
       :effect (and (at ?obj ?room) (free ?gripper) (not (carry ?obj ?gripper)))))
"""


def ipc_gripper_problem(balls: int) -> str:
    """The IPC gripper problem with `balls` balls in rooma, to be moved to roomb (the IPC's
    prob01 at 4 balls, objects in its order)."""
    if isinstance(balls, bool) or not isinstance(balls, int) or balls < 1:
        raise InputError(f"gripper-ipc: need at least one ball, got {balls!r}")
    bs = [f"ball{k}" for k in range(balls, 0, -1)]
    init = ["(room rooma)", "(room roomb)", *(f"(ball {b})" for b in bs), "(at-robby rooma)", "(free left)",
            "(free right)", *(f"(at {b} rooma)" for b in bs), "(gripper left)", "(gripper right)"]
    goal = " ".join(f"(at {b} roomb)" for b in bs)
    return (f"(define (problem strips-gripper-{balls})\n   (:domain gripper-strips)\n"
            f"   (:objects rooma roomb {' '.join(bs)} left right)\n   (:init {' '.join(init)})\n"
            f"   (:goal (and {goal})))\n")


@dataclass(frozen=True, slots=True, eq=False)
class SpeedTask:
    """A resolved task: its spec, a label for the table, the domain name the caps read, the Task."""

    spec: str
    label: str
    domain: str
    task: Any


def _label(spec: str) -> str:
    dom, _, size = spec.partition(":")
    if size and dom == "blocksworld":
        return f"blocksworld, {size} block{'' if size == '1' else 's'}"
    if size and dom in ("gripper-ipc", "gripper"):
        return f"gripper, {size} ball{'' if size == '1' else 's'} ({'IPC' if dom == 'gripper-ipc' else 'typed'})"
    if spec == "tables/p03":
        return "kitchen-like (tables/p03)"
    return spec


def speed_task(spec: str, domains_dir: str | Path | None = None) -> SpeedTask:
    """Resolve `domain/pNN`, `domain:N[xM]` (`fss_sat.evaluation.bench.resolve_problems`) or
    `gripper-ipc:N` to a loaded task."""
    import tempfile

    from fss_sat.domain import load_task
    from fss_sat.evaluation.bench import default_domains_dir, resolve_problems

    spec = spec.strip()
    if spec.startswith("gripper-ipc:"):
        size = spec.split(":", 1)[1]
        try:
            balls = int(size)
        except ValueError:
            raise InputError(f"problem '{spec}': size must be a number of balls") from None
        text = ipc_gripper_problem(balls)
        base = Path(tempfile.mkdtemp(prefix="fss_sat_"))
        (base / "domain.pddl").write_text(IPC_GRIPPER_DOMAIN)
        (base / f"gripper-ipc-{balls}.pddl").write_text(text)
        return SpeedTask(spec, _label(spec), "gripper-ipc", load_task(base / "domain.pddl", base / f"gripper-ipc-{balls}.pddl"))
    if "/" not in spec and ":" not in spec:
        raise InputError(f"problem '{spec}': give domain/pNN, domain:N or gripper-ipc:N")
    ddir = Path(domains_dir) if domains_dir is not None else default_domains_dir()
    ref = resolve_problems((), [spec], ddir)[0]
    return SpeedTask(spec, _label(spec), ref.domain, load_task(ref.domain_path, ref.problem_path))


class FreshFrames:
    """New noisy frames on every `take`: the next walk states (cycling), each atom's logit
    `+-margin` plus fresh N(0, sigma) noise, so no frame repeats (probability zero)."""

    def __init__(self, states: np.ndarray, rng: np.random.Generator, margin: float, sigma: float) -> None:
        self.states = np.asarray(states, dtype=bool)
        self.rng = rng
        self.margin = float(margin)
        self.sigma = float(sigma)
        self.pos = 0
        self.taken = 0

    def take(self, n: int) -> np.ndarray:
        idx = (self.pos + np.arange(n)) % len(self.states)
        self.pos = int((self.pos + n) % len(self.states))
        self.taken += n
        S = self.states[idx]
        z = np.where(S, self.margin, -self.margin) + self.rng.normal(0.0, self.sigma, S.shape)
        return 1.0 / (1.0 + np.exp(-z))


# ------------------------------------------------------------------ measuring


def objective(P: np.ndarray, X: np.ndarray) -> np.ndarray:
    """The exact samplers' objective per frame: the sum of log-odds (at t = 0.5) over the true atoms."""
    from fss_sat.samplers.base import log_odds

    return (log_odds(P, 0.5) * np.asarray(X, dtype=bool)).sum(axis=1)


class _Run:
    """One sampler on one task: the fitted sampler (or its error) and what was measured."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.sampler: Any = None
        self.fit_s: float | None = None
        self.fallback = False
        self.error: str | None = None
        self.note: str | None = None
        self.single_ms: list[float] = []
        self.batch_s: list[float] = []
        self.outputs: list[tuple[np.ndarray, np.ndarray]] = []  # (P, X) of every timed call, for the checks
        self.batch_outputs: list[tuple[np.ndarray, np.ndarray]] = []
        self.frames_routed = 0
        self.fast = 0
        self.circuit = 0
        self.matching = 0
        self.timeouts = 0

    def timed_predict(self, P: np.ndarray) -> tuple[np.ndarray, float]:
        t0 = time.perf_counter()
        X = self.sampler.predict(P)
        dt = time.perf_counter() - t0
        res = getattr(self.sampler, "result_", None)
        if res is not None and self.name != "greedy":
            self.frames_routed += len(res.fast_path)
            self.fast += int(np.sum(res.fast_path))
            self.circuit += int(np.sum(res.by_circuit)) if res.by_circuit is not None else 0
            self.matching += int(np.sum(res.by_matching)) if res.by_matching is not None else 0
            self.timeouts += int(np.sum(res.timed_out))
        return X, dt


def _make(name: str, st: SpeedTask, cfg: SpeedConfig) -> Any:
    from fss_sat.samplers import CompiledSampler, GreedyCoocSampler, MaxSatSampler

    if name == "greedy":
        return GreedyCoocSampler(st.task)
    if name == "maxsat":
        return MaxSatSampler(st.task)
    return CompiledSampler(st.task, config=cfg.compile_config)


def _fit(run: _Run, st: SpeedTask, cfg: SpeedConfig, train: np.ndarray) -> None:
    """Fit one sampler, timed; a compile-budget fallback or an error is recorded, not raised."""
    s = _make(run.name, st, cfg)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        t0 = time.perf_counter()
        try:
            s.fit(train) if run.name == "greedy" else s.fit()
        except FssSatError as exc:
            run.error = f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
            return
        run.fit_s = time.perf_counter() - t0
    run.sampler = s
    if run.name == "compiled" and getattr(s, "fallback_", None) is not None:
        run.fallback = True
        msgs = [str(w.message).splitlines()[0] for w in caught if issubclass(w.category, RuntimeWarning)]
        run.note = "fallback: " + (msgs[0] if msgs else "no circuit")


def _fit_all(st: SpeedTask, cfg: SpeedConfig, train: np.ndarray) -> dict[str, _Run]:
    runs = {name: _Run(name) for name in SAMPLERS}
    for run in runs.values():
        _fit(run, st, cfg, train)
    return runs


def _single_frames(runs: dict[str, _Run], frames: FreshFrames, n: int, budget_s: float) -> int:
    """`n` single-frame predicts per sampler, taking turns on each new frame; returns the frames run."""
    live = [r for r in runs.values() if r.sampler is not None]
    spent = 0.0
    done = 0
    for i in range(n):
        P = frames.take(1)
        for r in live:
            X, dt = r.timed_predict(P)
            r.single_ms.append(dt * 1e3)
            r.outputs.append((P, X))
            spent += dt
        done = i + 1
        if spent > budget_s and done >= 5:
            break
    return done


def _batches(runs: dict[str, _Run], frames: FreshFrames, batch: int, repeats: int, budget_s: float) -> int:
    """`repeats` batches of new frames, each run by every sampler in turn; returns the batches run."""
    live = [r for r in runs.values() if r.sampler is not None]
    spent = 0.0
    done = 0
    for k in range(repeats):
        P = frames.take(batch)
        for r in live:
            X, dt = r.timed_predict(P)
            r.batch_s.append(dt)
            r.outputs.append((P, X))
            r.batch_outputs.append((P, X))
            spent += dt
        done = k + 1
        if spent > budget_s:
            break
    return done


def _check(runs: dict[str, _Run], tol: float) -> tuple[int | None, int, float | None]:
    """(mismatches, frames compared, largest |objective difference|) between MaxSAT and compiled
    (their `outputs` hold the same frames in the same order: every timed call runs both)."""
    m, c = runs["maxsat"], runs["compiled"]
    if m.sampler is None or c.sampler is None:
        return None, 0, None
    bad, n, worst = 0, 0, 0.0
    for (Pm, Xm), (Pc, Xc) in zip(m.outputs, c.outputs):
        d = np.abs(objective(Pm, Xm) - objective(Pc, Xc))
        bad += int((d > tol).sum())
        n += len(d)
        worst = max(worst, float(d.max(initial=0.0)))
    return bad, n, worst


def _invalid(runs: dict[str, _Run], judge: Any) -> dict[str, int | None]:
    """Batch answers per sampler that the MaxSAT sampler's hard constraints reject."""
    out: dict[str, int | None] = {}
    for name, r in runs.items():
        if judge is None or r.sampler is None:
            out[name] = None
            continue
        out[name] = sum(int(not judge.satisfies(x)) for _, X in r.batch_outputs for x in X)
    return out


def _marginals(run: _Run, st: SpeedTask, cfg: SpeedConfig, frames: FreshFrames) -> dict[str, Any]:
    """Compiled marginals: the batch size the budget allows, then a freshly fitted sampler's
    first `predict_proba` and its warm calls on new batches of that size."""
    s = run.sampler
    s.predict_proba(frames.take(1))
    t0 = time.perf_counter()
    s.predict_proba(frames.take(1))
    one = max(time.perf_counter() - t0, 1e-9)
    n = int(max(1, min(cfg.batch, cfg.marginal_budget_s // one)))
    fresh = _make("compiled", st, cfg)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the fallback warning, already recorded
        fresh.fit()
    t0 = time.perf_counter()
    fresh.predict_proba(frames.take(n))
    first = time.perf_counter() - t0
    warm: list[float] = []
    for _ in range(cfg.repeats):
        t0 = time.perf_counter()
        fresh.predict_proba(frames.take(n))
        warm.append(time.perf_counter() - t0)
        if sum(warm) > cfg.marginal_budget_s:
            break
    w = float(np.median(warm))
    return {"marginals_frames": n, "marginals_frames_per_s": n / w, "marginals_ms_per_frame": w / n * 1e3,
            "first_warm_marginals": first / w}


def _empty_row(part: str, st: SpeedTask, name: str) -> dict[str, Any]:
    row: dict[str, Any] = dict.fromkeys(SPEED_KEYS)
    row.update(part=part, task=st.label, spec=st.spec, domain=st.domain, features=int(st.task.n_features), sampler=name,
               fallback=False)
    return row


def _ratio(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None or b <= 0 else a / b


def _median(xs: list[float]) -> float | None:
    return float(np.median(xs)) if xs else None


def cap_for(sampler: str, domain: str, features: int) -> float | None:
    """The issue's MaxSAT cap on both ratios: 3x on tasks of up to 144 features other than
    blocksworld (the kitchen-like, gripper and containers tasks), 10x up to 200 features
    (blocksworld with 6 to 12 blocks); None past 200. Compiled: `COMPILED_BATCH_CAP` up to 200."""
    if features > 200:
        return None
    if sampler == "maxsat":
        return MAXSAT_SMALL_CAP if domain != "blocksworld" and features <= 144 else MAXSAT_LARGE_CAP
    if sampler == "compiled":
        return COMPILED_BATCH_CAP
    return None


def meets_cap(row: dict[str, Any]) -> tuple[str, str]:
    """("yes" | "no" | "-", what fails): the issue's caps on one table row, from its cells."""
    name = row["sampler"]
    limit = cap_for(name, row["domain"], row["features"])
    if name == "greedy" or row["part"] != "table" or limit is None:
        return "-", ""
    if row["error"]:
        return "no", "did not fit"
    fails: list[str] = []

    def over(key: str, cap: float, what: str, unit: str = "x") -> None:
        v = row[key]
        if v is None or not v <= cap:
            fails.append(f"{what} {'n/a' if v is None else f'{v:.3g}{unit}'} > {cap:g}{unit}")

    if name == "maxsat":
        over("ratio_per_frame", limit, "per frame")
        over("ratio_batch", limit, "batch")
    elif row["fallback"]:
        fails.append("fallback: no circuit")
    else:
        over("ratio_batch", COMPILED_BATCH_CAP, "batch")
        over("ratio_marginals", COMPILED_MARGINALS_CAP, "marginals")
        over("fit_s", COMPILED_FIT_CAP_S, "fit", " s")
        over("first_warm_map", FIRST_WARM_CAP, "first/warm map")
        over("first_warm_marginals", FIRST_WARM_CAP, "first/warm marginals")
    if row["mismatches"]:
        fails.append(f"{row['mismatches']} objective mismatches")
    return ("no", "; ".join(fails)) if fails else ("yes", "")


def _walks(st: SpeedTask, cfg: SpeedConfig) -> tuple[np.ndarray, FreshFrames]:
    from fss_sat.evaluation.trajectories import random_walk

    key = [int(cfg.seed), zlib.crc32(st.spec.encode())]
    train = random_walk(st.task, cfg.train_frames, fail_prob=cfg.fail_prob, random_state=[*key, 0])
    test = random_walk(st.task, cfg.walk_frames, fail_prob=cfg.fail_prob, random_state=[*key, 1])
    return train.states, FreshFrames(test.states, np.random.default_rng([*key, 2]), cfg.margin, cfg.sigma)


def _table_rows(st: SpeedTask, cfg: SpeedConfig) -> list[dict[str, Any]]:
    train, frames = _walks(st, cfg)
    gc.collect()
    runs = _fit_all(st, cfg, train)
    comp = runs["compiled"]
    first_map = None
    if comp.sampler is not None:  # the first predict after fit, before anything else runs
        first_map = comp.timed_predict(frames.take(cfg.batch))[1]
    for r in runs.values():  # warm-up, untimed (new frames all the same)
        if r.sampler is not None:
            r.sampler.predict(frames.take(1))
            r.sampler.predict(frames.take(cfg.batch))
    gc.collect()
    _single_frames(runs, frames, cfg.frames, cfg.frame_budget_s)
    _batches(runs, frames, cfg.batch, cfg.repeats, cfg.frame_budget_s)
    marg = _marginals(comp, st, cfg, frames) if comp.sampler is not None else {}
    bad, checked, worst = _check(runs, cfg.tol)
    invalid = _invalid(runs, runs["maxsat"].sampler)
    g = runs["greedy"]
    g_frame, g_batch = _median(g.single_ms), _median(g.batch_s)
    g_batch_ms = None if g_batch is None else g_batch / cfg.batch * 1e3
    rows = []
    for name, r in runs.items():
        row = _empty_row("table", st, name)
        per_frame = _median(r.single_ms)
        batch = _median(r.batch_s)
        batch_ms = None if batch is None else batch / cfg.batch * 1e3
        row.update(
            fit_s=r.fit_s, per_frame_ms=per_frame, batch_ms_per_frame=batch_ms,
            ratio_per_frame=_ratio(per_frame, g_frame), ratio_batch=_ratio(batch_ms, g_batch_ms),
            frames=len(r.single_ms), repeats=len(r.batch_s), batch=cfg.batch, fallback=r.fallback,
            error=r.error, note=r.note, invalid=invalid[name],
        )
        if name != "greedy" and r.sampler is not None:
            row.update(mismatches=bad, frames_checked=checked, max_objective_diff=worst, timeouts=r.timeouts,
                       fast_path=r.fast / r.frames_routed if r.frames_routed else None,
                       by_circuit=r.circuit / r.frames_routed if r.frames_routed else None,
                       by_matching=r.matching / r.frames_routed if r.frames_routed else None)
        if name == "compiled" and r.sampler is not None:
            row.update(marg)
            row["ratio_marginals"] = _ratio(marg.get("marginals_ms_per_frame"), g_batch_ms)
            row["first_warm_map"] = _ratio(first_map, batch)
            if not r.fallback:
                row["fast_path"] = None  # no fast path: the matching relaxation or the circuit answers
        rows.append(row)
    for row in rows:
        row["meets_cap"], row["cap_detail"] = meets_cap(row)
    return rows


def _curve_rows(st: SpeedTask, cfg: SpeedConfig) -> list[dict[str, Any]]:
    train, frames = _walks(st, cfg)
    gc.collect()
    runs = _fit_all(st, cfg, train)
    for r in runs.values():
        if r.sampler is not None:
            r.sampler.predict(frames.take(1))
    _single_frames(runs, frames, cfg.curve_frames, cfg.frame_budget_s)
    bad, checked, worst = _check(runs, cfg.tol)
    rows = []
    for name, r in runs.items():
        row = _empty_row("curve", st, name)
        row.update(fit_s=r.fit_s, per_frame_ms=_median(r.single_ms), frames=len(r.single_ms), fallback=r.fallback,
                   error=r.error, note=r.note, meets_cap="-", cap_detail="")
        if name != "greedy" and r.sampler is not None:
            row.update(mismatches=bad, frames_checked=checked, max_objective_diff=worst, timeouts=r.timeouts)
        rows.append(row)
    g = rows[0]["per_frame_ms"]
    for row in rows:
        row["ratio_per_frame"] = _ratio(row["per_frame_ms"], g)
    return rows


def warm_process() -> None:
    """Fit and run the three samplers once on a tiny task (blocksworld, 3 blocks), untimed, so
    that imports, solver libraries and thread pools load before the first measurement: fit
    times and first calls then measure what each task costs, not what the process does once."""
    cfg = SpeedConfig(tasks=("blocksworld:3",), curve=(), train_frames=50, walk_frames=50)
    st = speed_task("blocksworld:3")
    train, frames = _walks(st, cfg)
    for run in _fit_all(st, cfg, train).values():
        if run.sampler is not None:
            run.sampler.predict(frames.take(1))
            run.sampler.predict(frames.take(8))
            run.sampler.predict_proba(frames.take(8))


def run_speed(
    cfg: SpeedConfig,
    progress: Callable[[int, int | None], None] | None = None,
    status: Callable[[str], None] | None = None,
    domains_dir: str | Path | None = None,
) -> list[dict[str, Any]]:
    """The table rows (`part` "table", per task greedy, maxsat, compiled), then the curve rows
    (`part` "curve"), each with the keys `SPEED_KEYS`. `progress(done, total)` counts tasks;
    `domains_dir` is where `domain/pNN` tasks are found (default: the shipped domains)."""
    check_config(cfg)
    todo = [("table", s) for s in cfg.tasks] + [("curve", s) for s in cfg.curve]
    resolved: dict[str, SpeedTask] = {}
    for _, spec in todo:  # bad specs fail before any measurement
        if spec not in resolved:
            resolved[spec] = speed_task(spec, domains_dir)
    rows: list[dict[str, Any]] = []
    if progress is not None:
        progress(0, len(todo))
    if status is not None:
        status("warming up the process")
    warm_process()
    for k, (part, spec) in enumerate(todo):
        st = resolved[spec]
        if status is not None:
            status(f"{part} {spec} ({st.task.n_features} features)")
        rows.extend(_table_rows(st, cfg) if part == "table" else _curve_rows(st, cfg))
        if progress is not None:
            progress(k + 1, len(todo))
    return rows


__all__ = [
    "CURVE_TASKS", "DEFAULT_TASKS", "IPC_GRIPPER_DOMAIN", "QUICK_CURVE_TASKS", "SAMPLERS", "SPEED_KEYS",
    "FreshFrames", "SpeedConfig", "SpeedTask", "cap_for", "check_config", "ipc_gripper_problem", "meets_cap",
    "objective", "plot_speed", "quick_config", "run_speed", "speed_table", "speed_task",
]
