"""The crash paths found by review: each is one `error:` line and exit 2 (CLI) or an
`InputError` (API), before any work; large and grayscale images are read, empty ones refused."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import run_cli, task

from fss_sat.errors import InputError


@pytest.fixture(scope="module")
def states_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("states") / "s.csv"
    r = run_cli("states", "tables", "p01", "-o", str(path))
    assert r.returncode == 0, r.stderr
    return path


@pytest.mark.parametrize("case", ["existing file", "under a file", "negative seed"])
def test_render_refuses_bad_output_and_seed_before_work(tmp_path, states_csv, case):
    afile = tmp_path / "afile"
    afile.write_text("x")
    out, extra = {"existing file": (afile, []), "under a file": (afile / "sub", []),
                  "negative seed": (tmp_path / "imgs", ["--seed", "-1"])}[case]
    r = run_cli("render", "tables", "p01", "--states", str(states_csv), "-o", str(out), *extra)
    assert r.returncode == 2 and r.stderr.startswith("error: ") and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.slow
@pytest.mark.planner
def test_plan_cli_exit_codes(tmp_path):
    r = run_cli("plan", "tables", "p01", "--json")
    assert r.returncode == 0 and '"status": "found"' in r.stdout
    r = run_cli("plan", "tables", "p01", "--state", "on-table(x)")
    assert r.returncode == 2 and r.stderr.startswith("error: unknown atom")
    r = run_cli("plan", "tables", "p01", "--timeout", "-3")
    assert r.returncode == 2 and "--timeout" in r.stderr


def test_image_estimator_arguments_and_images():
    from fss_sat.scenes import ImageEstimator, layout_for, render_states

    t = task("tables", "p01")
    for bad in ("5", None, float("nan"), True, -1):
        with pytest.raises(InputError, match="tolerance"):
            ImageEstimator(t, tolerance=bad)
    est = ImageEstimator(t)
    for bad in (None, "frame.png", 3):
        with pytest.raises(InputError, match="images must be"):
            est.estimate_probabilities(bad)
    with pytest.raises(InputError, match="empty"):
        est.estimate_probabilities(np.zeros((0, 0, 3), np.uint8))
    with pytest.raises(InputError, match=r"got shape \(4, 4, 2\)"):
        est.estimate_probabilities(np.zeros((4, 4, 2), np.uint8))
    img = np.asarray(render_states(t, layout_for(t), t.init_bits()[None, :])[0])
    rgb = est.estimate_probabilities(img)
    gray = est.estimate_probabilities(img.mean(axis=2).astype(np.uint8))
    assert gray.shape == (1, t.n_features)  # one grayscale image, not a batch of rows
    # a large image is read at the working size: same answer as the image it was scaled from
    big = np.repeat(np.repeat(img, 12, axis=0), 12, axis=1)
    assert max(big.shape) > 1024
    assert np.allclose(est.estimate_probabilities(big), rgb)


def test_bench_plots_into_a_folder_that_cannot_be_made_fails_before_the_benchmark():
    r = run_cli("bench", "--quick", "--plots", "/proc/fss_sat_plots")  # /proc takes no new folders, even as root
    assert r.returncode == 2 and r.stderr.startswith("error: /proc/fss_sat_plots: cannot write --plots")
    assert "Traceback" not in r.stderr and r.stdout == ""  # nothing was benchmarked
