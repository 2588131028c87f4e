"""Chunked runs through joblib and a local Dask cluster give exactly the serial results."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import problem_paths, slow_unless, task

from fss_sat.errors import InputError
from fss_sat.evaluation.batch import SamplerJob, chunks, clear_cache, run_batch, run_chunk, worker_sampler
from fss_sat.evaluation.estimators import estimate
from fss_sat.evaluation.metrics import COMPLETE_RULES
from fss_sat.evaluation.registry import SamplerSpec
from fss_sat.evaluation.trajectories import random_walk

THRESHOLDS = (0.2, 0.5, 0.8)


def _setup(n=230):
    t = task("tables", "p02")
    test = random_walk(t, n, fail_prob=0.1, random_state=0)
    train = random_walk(t, 300, fail_prob=0.1, random_state=1)
    return t, estimate(t, test, "vlm", 2), train.states


def _job(name, train):
    return SamplerJob(*problem_paths("tables", "p02"), name, SamplerSpec(rules=COMPLETE_RULES), train, None)


def _same(a, b):
    assert np.array_equal(a.states, b.states)
    assert np.array_equal(a.scores, b.scores)
    assert np.array_equal(a.threshold_states, b.threshold_states)
    assert a.ms.shape == b.ms.shape


def test_chunks_cover_the_frames_in_about_100():
    parts = chunks(230)
    assert [p.stop - p.start for p in parts] == [115, 115]
    assert chunks(1000)[0] == slice(0, 100) and chunks(1000)[-1].stop == 1000
    assert chunks(30) == [slice(0, 30)]
    with pytest.raises(InputError, match="chunk size"):
        chunks(10, 0)


def test_serial_batch_equals_one_call():
    t, P, train = _setup()
    job = _job("maxsat", train)
    res = run_batch(job, P, thresholds=THRESHOLDS, chunk=50)
    s = job.build()
    assert np.array_equal(res.states, s.predict(P))
    assert np.allclose(res.scores, s.predict_proba(P))
    assert np.array_equal(res.threshold_states[1], res.states)


def test_worker_cache_builds_once_per_job_key():
    t, P, train = _setup(20)
    clear_cache()
    job = _job("greedy", train)
    a = worker_sampler(job)
    run_chunk(job, P)
    assert worker_sampler(SamplerJob(job.domain_path, job.problem_path, "greedy", job.spec, train.copy(), None)) is a
    assert worker_sampler(_job("greedy", train[:50])) is not a  # other training data, other key


@pytest.mark.dask
@pytest.mark.parametrize("name", slow_unless(["threshold", "greedy", "maxsat", "exact"], ["exact"]))
def test_local_dask_cluster_matches_serial(name):
    distributed = pytest.importorskip("distributed")
    t, P, train = _setup()
    job = _job(name, train)
    serial = run_batch(job, P, thresholds=THRESHOLDS, chunk=100)
    with distributed.LocalCluster(n_workers=2, processes=False, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            _same(serial, run_batch(job, P, thresholds=THRESHOLDS, chunk=100, dask=client))
            _same(serial, run_batch(job, P, thresholds=THRESHOLDS, chunk=100, dask=cluster.scheduler_address))
            from joblib import parallel_config

            with parallel_config(backend="dask"):
                _same(serial, run_batch(job, P, thresholds=THRESHOLDS, chunk=100))


@pytest.mark.dask
def test_joblib_threads_match_serial():
    t, P, train = _setup()
    job = _job("maxsat", train)
    _same(run_batch(job, P, thresholds=THRESHOLDS), run_batch(job, P, thresholds=THRESHOLDS, n_jobs=2, backend="threading"))


@pytest.mark.dask
def test_bad_input(monkeypatch):
    import fss_sat.evaluation.batch

    monkeypatch.setattr(fss_sat.evaluation.batch, "CONNECT_TIMEOUT", 0.5)
    t, P, train = _setup(5)
    with pytest.raises(InputError, match="non-empty 2-D"):
        run_batch(_job("threshold", train), P[:0])
    with pytest.raises(InputError, match="unknown sampler"):
        run_batch(_job("nope", train), P)
    with pytest.raises(InputError, match="cannot connect"):
        run_batch(_job("threshold", train), P, dask="tcp://127.0.0.1:9")


@pytest.mark.slow
@pytest.mark.dask
def test_bench_cli_on_a_dask_scheduler_matches_serial(tmp_path):
    distributed = pytest.importorskip("distributed")
    import json

    from conftest import run_cli

    args = ["bench", "--quick", "--frames", "30", "--domains", "tables", "--estimators", "vlm", "--samplers", "threshold,greedy,exact"]
    r = run_cli(*args, "--json", str(tmp_path / "serial.json"))
    assert r.returncode == 0, r.stderr
    with distributed.LocalCluster(n_workers=2, processes=False, protocol="tcp", host="127.0.0.1", dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://")
        r = run_cli(*args, "--dask", cluster.scheduler_address, "--json", str(tmp_path / "dask.json"))
    assert r.returncode == 0, r.stderr
    a, b = (json.loads((tmp_path / f).read_text()) for f in ("serial.json", "dask.json"))
    strip = lambda rows: [{k: v for k, v in row.items() if not k.startswith("ms_")} for row in rows]  # noqa: E731
    assert strip(a) == strip(b)
