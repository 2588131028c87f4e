"""The benchmark runner behind `fss-sat bench`: samplers x problems x estimator presets x seeds.

It reproduces the seed paper's Figure 3. For each problem, estimator and seed: a training walk
and a separate test walk (seeded random walks with action failures) give ground truth; the
synthetic estimator gives probabilities on both. Each sampler is built through the registry
with `TrainingData(train states, train probs)` (greedy's co-occurrence comes from the training
walk's true states, as in the paper), run on the test frames in chunks
(`fss_sat.evaluation.batch`), and scored with `fss_sat.evaluation.metrics`. Metrics pool the
test frames of all seeds; every row also carries the estimator's own `atom_error` (atoms wrong
at P >= 0.5, before any sampler), the error level its results are read at.
`fss_sat.evaluation.report` turns a `BenchReport` into the markdown table and the plots
(precision-recall curves, Figure 3a/b; validity bars, 3c/d).
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fss_sat.errors import InputError, StateSpaceError
from fss_sat.evaluation.plan_success import PlanScorer, make_planner

if TYPE_CHECKING:  # pragma: no cover - numpy loads when the benchmark runs, not at `--help`
    import numpy as np

DEFAULT_PROBLEMS = {
    "tables": "p03",
    "realrobot": "p03",
    "blocksworld": "p04",
    "gripper": "p02",
    "hanoi": "p03",
    "containers": "p03",
}
DEFAULT_SAMPLERS = ("threshold", "greedy", "maxsat", "exact")


@dataclass(frozen=True, slots=True)
class ProblemRef:
    """A benchmark problem: its domain name, problem name and PDDL paths."""

    domain: str
    problem: str
    domain_path: str
    problem_path: str


@dataclass(frozen=True, slots=True)
class BenchConfig:
    """One benchmark run. `estimators` holds preset names or `NoiseModel`s (named by `.name`)."""

    problems: tuple[ProblemRef, ...]
    estimators: tuple[Any, ...] = ("vlm", "vlm-instruct")
    samplers: tuple[str, ...] = DEFAULT_SAMPLERS
    seeds: tuple[int, ...] = (0, 1)
    frames: int = 300
    train_frames: int = 1000
    fail_prob: float = 0.1
    spec: Any = None  # SamplerSpec; None: SamplerSpec(rules=COMPLETE_RULES)
    thresholds: tuple[float, ...] = ()  # () = metrics.THRESHOLDS
    max_states: int = 200_000
    chunk: int = 100
    n_jobs: int | None = None
    dask: str | None = None
    plan: bool = False  # score plan success (needs fss_sat[planning])
    plan_timeout: float = 10.0  # planner seconds per distinct estimated state
    plan_frames: int | None = None  # plan the first N test frames of each seed (None: all)


@dataclass(frozen=True, slots=True)
class BenchRow:
    """One line of the table and of `--json`: exactly the keys of `ROW_KEYS`."""

    domain: str
    problem: str
    estimator: str
    sampler: str
    micro_pr_auc: float
    micro_roc_auc: float
    validity: float
    validity_auc: float
    exact_match: float
    hamming_acc: float
    atom_error: float  # the estimator's, before any sampler: atoms wrong at P >= 0.5 (as `threshold`), all atoms
    ll_gap: float
    ms_median: float
    ms_p95: float
    frames: int
    timeouts: int = 0  # frames whose solver hit the timeout (their states are the best found)
    gap_bound_max: float = math.nan  # the largest per-frame gap bound (nats); nan: no optimum claimed
    plan_found: float = math.nan  # `fss_sat.evaluation.plan_success`; nan when not planned
    plan_success: float = math.nan
    plan_timeouts: int | None = None

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in d.items()}


#: the keys of every `--json` row, in order
ROW_KEYS: tuple[str, ...] = tuple(f.name for f in fields(BenchRow))


@dataclass(frozen=True, slots=True, eq=False)
class BenchResult:
    """A row with what the plots and notes need: pooled kept labels and scores, validity curve."""

    row: BenchRow
    labels: np.ndarray
    scores: np.ndarray
    validity_curve: np.ndarray
    frames_per_s: float


@dataclass(frozen=True, slots=True)
class ProblemNote:
    """Per problem facts printed under the table."""

    name: str
    n_features: int
    n_states: int | None
    n_dead: int
    validity_kind: str
    ll_source: str
    fraction_false: float
    skipped: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True, eq=False)
class BenchReport:
    """A whole run: one result per (problem, estimator, sampler), the problem notes, the wall time."""

    results: tuple[BenchResult, ...]
    notes: tuple[ProblemNote, ...]
    seconds: float

    @property
    def rows(self) -> list[BenchRow]:
        return [r.row for r in self.results]


# ------------------------------------------------------------------ problems


def default_domains_dir() -> Path:
    """The shipped domains, wherever the package is installed (the checkout's `domains/` when editable)."""
    from fss_sat.shipped import domains_root

    return domains_root()


def resolve_problems(domains: Sequence[str], problems: Sequence[str] | None, domains_dir: Path) -> tuple[ProblemRef, ...]:
    """Problems from `--domains` and `--problems` items `pNN`, `domain/pNN` or `domain:N[xM]` (generated)."""
    out: list[ProblemRef] = []
    qualified: dict[str, list[str]] = {}
    plain: list[str] = []
    for item in problems or ():
        if "/" in item or ":" in item:
            dom = item.split("/" if "/" in item else ":", 1)[0]
            qualified.setdefault(dom, []).append(item)
        else:
            plain.append(item)
    order = list(dict.fromkeys([*domains, *qualified]))
    for dom in order:
        items = qualified.get(dom) or [f"{dom}/{p}" for p in plain]
        if not items:
            if dom not in DEFAULT_PROBLEMS and not (domains_dir / dom / "domain.pddl").is_file():
                raise InputError(f"unknown domain '{dom}': no {domains_dir / dom / 'domain.pddl'}")
            items = [f"{dom}/{DEFAULT_PROBLEMS.get(dom) or _first_problem(domains_dir, dom)}"]
        for it in items:
            out.append(_problem_ref(it, domains_dir))
    if not out:
        raise InputError("no problems selected: give --domains or --problems")
    return tuple(out)


def _first_problem(domains_dir: Path, dom: str) -> str:
    found = sorted((domains_dir / dom).glob("p*.pddl"))
    if not found:
        raise InputError(f"domain '{dom}' has no problems under {domains_dir / dom}")
    return found[0].stem


def _problem_ref(item: str, domains_dir: Path) -> ProblemRef:
    if ":" in item:
        dom, size = item.split(":", 1)
        try:
            dims = tuple(int(x) for x in size.lower().split("x"))
        except ValueError:
            raise InputError(f"problem '{item}': size must be N or NxM") from None
        from fss_sat.problems import generated_task

        try:
            task = generated_task(dom, *dims)
        except (ValueError, TypeError) as exc:
            raise InputError(f"problem '{item}': {exc}") from None
        return ProblemRef(dom, f"gen{size}", task.domain_path, task.problem_path)
    dom, prob = item.split("/", 1)
    d, p = domains_dir / dom / "domain.pddl", domains_dir / dom / f"{prob}.pddl"
    if not d.is_file():
        raise InputError(f"unknown domain '{dom}': no {d}")
    if not p.is_file():
        raise InputError(f"unknown problem '{item}': no {p}")
    return ProblemRef(dom, prob, str(d), str(p))


# ------------------------------------------------------------------ running


def _nanmax(a: np.ndarray) -> float:
    """The largest non-NaN value, NaN when there is none (no sampler claimed an optimum)."""
    import numpy as np

    return float(np.nanmax(a)) if a.size and not np.isnan(a).all() else math.nan


def seed_frames(task, model, seed: int, frames: int, train_frames: int, fail_prob: float, *, train_probs: bool = True):
    """One seed's `(train, test, P_train, P)`: the training and test walks and the estimator's
    probabilities on them (`P_train` None unless `train_probs`). The seed layout (walks
    `[seed, 0]`, `[seed, 1]`; estimator noise `[seed, 2]`, `[seed, 3]`; the persistent bias
    `estimator_seed=seed`) is the benchmark's, shared with `fss_sat.evaluation.active`."""
    from fss_sat.evaluation.trajectories import random_walk

    train = random_walk(task, train_frames, fail_prob=fail_prob, random_state=[seed, 0])
    test = random_walk(task, frames, fail_prob=fail_prob, random_state=[seed, 1])
    P_train = model.probabilities(task, train, [seed, 2], estimator_seed=seed) if train_probs else None
    P = model.probabilities(task, test, [seed, 3], estimator_seed=seed)
    return train, test, P_train, P


def problem_oracle(task, max_states: int):
    """`(space, judge, keep)` for one problem: its BFS `StateSpace` (None past `max_states`),
    the validity judge (BFS reachability, else the complete constraint set) and the mask of
    atoms that are not dead, as every benchmark of this package scores them."""
    from fss_sat.evaluation import metrics as M
    from fss_sat.statespace import StateSpace

    try:
        space = StateSpace.build(task, max_states=max_states)
    except StateSpaceError:
        space = None
    judge = M.validity_judge(task, space=space) if space is not None else M.constraint_judge(task)
    return space, judge, ~M.dead_atoms(task, space)


def _noise_model(est: Any, task):
    from fss_sat.evaluation.estimators import preset
    from fss_sat.evaluation.vision import VISION_PRESETS, vision_preset

    if not isinstance(est, str) and callable(getattr(est, "probabilities", None)):
        return est  # a NoiseModel, VisionEstimator or LearnedVisionEstimator (the same interface)
    return vision_preset(str(est)) if str(est) in VISION_PRESETS else preset(str(est), task)


def run_bench(
    cfg: BenchConfig,
    progress: Callable[[int, int | None], None] | None = None,
    status: Callable[[str], None] | None = None,
) -> BenchReport:
    """Run every (problem, estimator, sampler) over all seeds and score the pooled test frames.

    `progress(done, total)` counts test frames run (problems x estimators x seeds x samplers x
    frames); `status(text)` names the block being run. Neither prints by itself.
    """
    from fss_sat.evaluation import metrics as M
    from fss_sat.evaluation.registry import SamplerSpec, sampler_names

    t_start = time.perf_counter()
    spec = cfg.spec or SamplerSpec(rules=M.COMPLETE_RULES)
    thresholds = cfg.thresholds or M.THRESHOLDS
    known = sampler_names()
    for s in cfg.samplers:
        if s not in known:
            raise InputError(f"unknown sampler '{s}': choose from {', '.join(known)}")
    if cfg.plan_frames is not None and cfg.plan_frames < 1:
        raise InputError(f"plan frames must be at least 1, got {cfg.plan_frames}")
    planner = make_planner(cfg.plan_timeout) if cfg.plan else None
    client = _connect(cfg.dask) if isinstance(cfg.dask, str) else None
    try:
        return _run(cfg, spec, thresholds, client if client is not None else cfg.dask, progress, status, t_start, planner)
    finally:
        if client is not None:
            client.close()
        if planner is not None:
            planner.close()


def _connect(address: str):
    """One Dask client for the whole run (workers keep their fitted samplers between calls)."""
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - optional extra
        raise InputError("--dask needs dask[distributed]: pip install 'fss_sat[dask]'") from None
    from fss_sat.evaluation import batch

    try:
        return Client(address, timeout=batch.CONNECT_TIMEOUT)
    except (OSError, TimeoutError) as exc:
        raise InputError(f"cannot connect to the Dask scheduler at {address}: {exc}") from None


def _run(cfg: BenchConfig, spec, thresholds, dask, progress, status, t_start: float, planner=None) -> BenchReport:
    import numpy as np

    from fss_sat.domain import load_task
    from fss_sat.evaluation import metrics as M
    from fss_sat.evaluation.batch import SamplerJob, run_many
    from fss_sat.evaluation.estimators import fraction_false

    results: list[BenchResult] = []
    notes: list[ProblemNote] = []
    per_block = len(cfg.seeds) * cfg.frames  # test frames of one (problem, estimator, sampler)
    total = len(cfg.problems) * len(cfg.estimators) * len(cfg.samplers) * per_block
    done = 0

    def report(n: int, _total: int | None = None) -> None:
        if progress is not None:
            progress(done + n, total)

    report(0)
    for ref in cfg.problems:
        if status is not None:
            status(f"{ref.domain}/{ref.problem}: BFS and random walks")
        task = load_task(ref.domain_path, ref.problem_path)
        space, judge, keep = problem_oracle(task, cfg.max_states)
        skipped = tuple(s for s in cfg.samplers if s == "exact" and space is None)
        samplers = [s for s in cfg.samplers if s not in skipped]
        ll_source = "exact"
        ff: list[float] = []
        scorer = PlanScorer(task, planner) if planner is not None else None
        for est in cfg.estimators:
            model = _noise_model(est, task)
            pooled: dict[str, dict[str, list]] = {
                s: {"Y": [], "raw": [], "S": [], "X": [], "T": [], "ms": [], "gap": [], "plan": [], "timed": [], "bound": []}
                for s in samplers
            }
            work, meta = [], []
            for seed in cfg.seeds:
                # only the neural samplers learn from the estimator's outputs (rendering them costs)
                needs = any(s.startswith("nn") for s in samplers)
                train, test, P_train, P = seed_frames(
                    task, model, seed, cfg.frames, cfg.train_frames, cfg.fail_prob, train_probs=needs
                )
                ff.append(fraction_false(test.states, keep))
                opt, ll_source = M.optimal_log_likelihood(task, P, space=space, max_states=cfg.max_states, timeout=spec.timeout)
                for name in samplers:
                    work.append((SamplerJob(ref.domain_path, ref.problem_path, name, spec, train.states, P_train), P))
                    meta.append((name, test.states, P, opt))
            if status is not None:
                status(f"{task.name} {model.name}: {len(work)} runs of {', '.join(samplers)}")
            # every seed x sampler run of this estimator in one parallel map (chunks of ~100 frames)
            runs = run_many(work, thresholds=thresholds, chunk=cfg.chunk, n_jobs=cfg.n_jobs, dask=dask, progress=report)
            done += len(cfg.samplers) * per_block  # skipped samplers count as done
            report(0)
            for (name, Y_true, P, opt), res in zip(meta, runs):
                acc = pooled[name]
                acc["Y"].append(Y_true)
                acc["raw"].append(P >= 0.5)  # the threshold sampler's rule at 0.5 (s3e's prob >= confidence)
                acc["S"].append(res.scores)
                acc["X"].append(res.states)
                acc["T"].append(res.threshold_states)
                acc["ms"].append(res.ms)
                acc["gap"].append(opt - _ll(P, res.states))
                acc["timed"].append(res.timed_out)
                acc["bound"].append(res.gap_bound)
                k = cfg.plan_frames or len(Y_true)
                acc["plan"].append((res.states[:k], Y_true[:k]))
            for name in samplers:
                acc = pooled[name]
                Y, S, X = np.concatenate(acc["Y"]), np.concatenate(acc["S"]), np.concatenate(acc["X"])
                T = np.concatenate(acc["T"], axis=1)
                curve = np.array([float(judge(T[k]).mean()) for k in range(T.shape[0])])
                lat = M.Latency.from_ms(np.concatenate(acc["ms"]))
                if scorer is not None and status is not None:
                    status(f"{task.name} {model.name} {name}: planning")
                plan = scorer.row_cells(acc["plan"]) if scorer is not None else {}
                row = BenchRow(
                    domain=ref.domain,
                    problem=ref.problem,
                    estimator=model.name,
                    sampler=name,
                    micro_pr_auc=M.micro_pr_auc(Y, S, keep),
                    micro_roc_auc=M.micro_roc_auc(Y, S, keep),
                    validity=M.validity(X, judge),
                    validity_auc=float(curve.mean()),
                    exact_match=M.exact_match(Y, X),
                    hamming_acc=M.hamming_acc(Y, X, keep),
                    atom_error=1.0 - M.hamming_acc(Y, np.concatenate(acc["raw"])),
                    ll_gap=float(np.concatenate(acc["gap"]).mean()),
                    ms_median=lat.ms_median,
                    ms_p95=lat.ms_p95,
                    frames=int(Y.shape[0]),
                    timeouts=int(np.concatenate(acc["timed"]).sum()),
                    gap_bound_max=_nanmax(np.concatenate(acc["bound"])),
                    **plan,
                )
                results.append(BenchResult(row, Y[:, keep], S[:, keep], curve, lat.frames_per_s))
        notes.append(
            ProblemNote(
                name=f"{ref.domain}/{ref.problem}",
                n_features=task.n_features,
                n_states=len(space) if space is not None else None,
                n_dead=int((~keep).sum()),
                validity_kind=judge.kind,
                ll_source=ll_source,
                fraction_false=float(np.mean(ff)) if ff else float("nan"),
                skipped=skipped,
            )
        )
    return BenchReport(tuple(results), tuple(notes), time.perf_counter() - t_start)


def _ll(P: np.ndarray, X: np.ndarray) -> np.ndarray:
    from fss_sat.samplers.base import log_likelihood

    return log_likelihood(P, X)
