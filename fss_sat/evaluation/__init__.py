"""Evaluation: estimators, trajectories, metrics, the sampler registry, batch runs and the benchmark.

- `registry`: sampler names, `SamplerSpec` and `make_sampler` (used by the CLI and benchmarks);
- `estimators`: synthetic VLM-style noise models and real estimator outputs;
- `trajectories`: seeded random walks with action failures, saved and loaded;
- `metrics`: PR/ROC AUC, validity, exact match, latency;
- `batch`: chunked sampler runs, serial, joblib or Dask;
- `bench`: the benchmark runner (`run_bench`), `report`: its markdown table and plots.

Nothing is imported here, so `import fss_sat.evaluation` loads no numpy or solver.
"""
