"""Run a sampler over many frames in chunks, serially, through joblib, or on a Dask cluster.

Frames are split into chunks of about `chunk` (100) frames, one joblib task each: one task per
frame doubles the wall time (ANCHORS.md). A task carries a `SamplerJob` (the task's PDDL paths,
the registry name, the `SamplerSpec` and the training data); each worker builds the task,
the encoding and the solver once and keeps the fitted sampler in a worker-side cache keyed by
`SamplerJob.key` (paths, name, spec and a digest of the training data). The cache is
per thread, since a fitted sampler's solver is not safe to share between threads (a Dask
worker in a `LocalCluster(processes=False)` is a thread).

Parallelism follows joblib: `n_jobs` and any active `joblib.parallel_config(backend=...)`
(e.g. `backend="dask"` inside a `distributed.Client`); `dask="tcp://host:port"` (or a
`Client`) connects to that cluster and runs on its workers. Scripts that start worker
processes need an `if __name__ == "__main__":` guard.
"""

from __future__ import annotations

import hashlib
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fss_sat.errors import InputError
from fss_sat.evaluation.metrics import predict_at_threshold, timed_predict_with_status
from fss_sat.evaluation.registry import SamplerSpec, TrainingData

DEFAULT_CHUNK = 100
#: seconds to wait for a Dask scheduler given by address
CONNECT_TIMEOUT = 10.0


def _digest(*arrays: np.ndarray | None) -> str:
    h = hashlib.sha1()
    for a in arrays:
        if a is None:
            h.update(b"none")
            continue
        arr = np.ascontiguousarray(a)
        h.update(str((arr.dtype.str, arr.shape)).encode())
        h.update(arr.tobytes())
    return h.hexdigest()


@dataclass(frozen=True, slots=True, eq=False)
class SamplerJob:
    """Everything a worker needs to build a fitted sampler: task files, registry name, spec, training data."""

    domain_path: str
    problem_path: str
    sampler: str
    spec: SamplerSpec = SamplerSpec()
    train_states: np.ndarray | None = None
    train_probs: np.ndarray | None = None

    @property
    def key(self) -> tuple[str, str, str, SamplerSpec, str]:
        """The worker-cache key: identical jobs share one fitted sampler per worker thread."""
        return (
            str(self.domain_path),
            str(self.problem_path),
            self.sampler,
            self.spec,
            _digest(self.train_states, self.train_probs),
        )

    def build(self):
        """Load the task and make the fitted sampler through the registry (no caching)."""
        from fss_sat.domain import load_task
        from fss_sat.evaluation.registry import make_sampler

        task = load_task(self.domain_path, self.problem_path)
        return make_sampler(self.sampler, task, self.spec, TrainingData(self.train_states, self.train_probs))


@dataclass(frozen=True, slots=True)
class BatchResult:
    """States at the spec's threshold, scores (`predict_proba`, or None), per-frame ms, and the
    states at each extra threshold (`T x N x F`, or None); per frame, whether the solver timed
    out and its gap bound in nats (NaN where the sampler claims no optimum)."""

    states: np.ndarray
    scores: np.ndarray | None
    ms: np.ndarray
    threshold_states: np.ndarray | None
    thresholds: tuple[float, ...] = ()
    timed_out: np.ndarray | None = None
    gap_bound: np.ndarray | None = None


# ------------------------------------------------------------------ worker side

_local = threading.local()


def _cache() -> dict:
    c = getattr(_local, "cache", None)
    if c is None:
        c = _local.cache = {}
    return c


def worker_sampler(job: SamplerJob):
    """The fitted sampler for `job` in this worker thread, built on first use."""
    cache = _cache()
    key = job.key
    s = cache.get(key)
    if s is None:
        s = cache[key] = job.build()
    return s


def clear_cache() -> None:
    """Forget this thread's fitted samplers."""
    _cache().clear()


def run_chunk(
    job: SamplerJob, P: np.ndarray, thresholds: Sequence[float] = (), scores: bool = True
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
    """One chunk on a worker: timed per-frame `predict` with solver status, optional scores and
    threshold sweep."""
    sampler = worker_sampler(job)
    arr = np.array(P, dtype=float)  # a private, writable copy (joblib may hand in a read-only memmap)
    out, ms, timed, gap = timed_predict_with_status(sampler, arr)
    S = sampler.predict_proba(arr) if scores else None
    T = None
    if thresholds:
        T = np.zeros((len(thresholds), *arr.shape), dtype=bool)
        for k, t in enumerate(thresholds):
            T[k] = out if float(t) == float(sampler.threshold) else predict_at_threshold(sampler, float(t), arr)
    return out, S, ms, T, timed, gap


# ------------------------------------------------------------------ driver


def chunks(n: int, size: int = DEFAULT_CHUNK) -> list[slice]:
    """Contiguous slices of about `size` frames covering `range(n)`."""
    if size < 1:
        raise InputError(f"chunk size must be at least 1, got {size}")
    k = max(1, round(n / size)) if n else 0
    edges = np.linspace(0, n, k + 1).round().astype(int) if k else np.array([0])
    return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]


def run_batch(
    job: SamplerJob,
    P: np.ndarray,
    *,
    thresholds: Sequence[float] = (),
    scores: bool = True,
    chunk: int = DEFAULT_CHUNK,
    n_jobs: int | None = None,
    dask: Any = None,
    backend: str | None = None,
) -> BatchResult:
    """Run `job`'s sampler over the frames of `P` (`N x F`) in chunks and stitch the results.

    `n_jobs` / `backend` go to `joblib.Parallel` (None: whatever `joblib.parallel_config`
    says, serial by default); `dask` is a scheduler address or a `distributed.Client`.
    """
    return run_many([(job, P)], thresholds=thresholds, scores=scores, chunk=chunk, n_jobs=n_jobs, dask=dask, backend=backend)[0]


def run_many(
    work: Sequence[tuple[SamplerJob, np.ndarray]],
    *,
    thresholds: Sequence[float] = (),
    scores: bool = True,
    chunk: int = DEFAULT_CHUNK,
    n_jobs: int | None = None,
    dask: Any = None,
    backend: str | None = None,
    progress: Callable[[int, int | None], None] | None = None,
) -> list[BatchResult]:
    """Several `(job, P)` pairs at once: all their chunks go to one parallel map, so small
    jobs still fill the workers. Results come back in input order. `progress(frames done,
    frames in all)` is called as chunks finish (in order); the library never prints."""
    thr = tuple(float(t) for t in thresholds)
    tasks: list[tuple[int, SamplerJob, np.ndarray]] = []
    for w, (job, P) in enumerate(work):
        arr = np.asarray(P, dtype=float)
        if arr.ndim != 2 or arr.shape[0] == 0:
            raise InputError(f"probabilities must be a non-empty 2-D array, got shape {arr.shape}")
        tasks.extend((w, job, arr[sl]) for sl in chunks(arr.shape[0], chunk))
    if dask is not None:
        results = _run_dask(tasks, thr, scores, dask)
    else:
        results = _run_joblib(tasks, thr, scores, n_jobs, backend, progress)
    if progress is not None:
        n = sum(P.shape[0] for _, _, P in tasks)
        progress(n, n)
    out: list[BatchResult] = []
    for w in range(len(work)):
        mine = [r for (i, _, _), r in zip(tasks, results) if i == w]
        states = np.concatenate([r[0] for r in mine])
        S = np.concatenate([r[1] for r in mine]) if scores else None
        ms = np.concatenate([r[2] for r in mine])
        T = np.concatenate([r[3] for r in mine], axis=1) if thr else None
        timed = np.concatenate([r[4] for r in mine])
        gap = np.concatenate([r[5] for r in mine])
        out.append(BatchResult(states, S, ms, T, thr, timed, gap))
    return out


def _run_joblib(tasks, thr, scores, n_jobs, backend, progress=None) -> list:
    from joblib import Parallel, delayed

    kwargs: dict[str, Any] = {}
    if n_jobs is not None:
        kwargs["n_jobs"] = n_jobs
    if backend is not None:
        kwargs["backend"] = backend
    # with neither set and no active parallel_config, joblib runs the chunks in this thread
    calls = (delayed(run_chunk)(job, P, thr, scores) for _, job, P in tasks)
    if progress is None:
        return Parallel(**kwargs)(calls)
    total = sum(P.shape[0] for _, _, P in tasks)
    out, done = [], 0
    for (_, _, P), res in zip(tasks, Parallel(return_as="generator", **kwargs)(calls)):
        out.append(res)
        done += P.shape[0]
        progress(done, total)
    return out


def _run_dask(tasks, thr, scores, dask) -> list:
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - optional extra
        raise InputError("--dask needs dask[distributed]: pip install 'fss_sat[dask]'") from None
    from joblib import Parallel, delayed, parallel_config

    own = None
    if isinstance(dask, Client):
        client = dask
    else:
        try:
            own = client = Client(str(dask), timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            raise InputError(f"cannot connect to the Dask scheduler at {dask}: {exc}") from None
    try:
        with parallel_config(backend="dask", client=client, wait_for_workers_timeout=30):
            return Parallel(n_jobs=-1)(delayed(run_chunk)(job, P, thr, scores) for _, job, P in tasks)
    finally:
        if own is not None:
            own.close()
