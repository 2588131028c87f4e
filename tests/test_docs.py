"""Every Python block of README.md and docs/ runs as written, from a temporary folder outside
the checkout.

A block is a fenced block whose info string starts with `python`. ```` ```python ```` blocks run;
a block that is not meant to run is fenced ```` ```python no-run ````, visibly, and such blocks
are few. Console examples (```` ``` ````, ```` ```console ````) do not run.
"""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from conftest import ROOT

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```[ \t]*$", re.S | re.M)
RUN, NO_RUN = "python", "python no-run"
MAX_NO_RUN = 3  # across README.md and docs/: more means the docs show code nobody checks

# a block that uses an optional extra carries its marker, once pyproject.toml registers it
_REGISTERED = {m.split(":")[0].strip()
               for m in tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]["markers"]}
_NEEDS = {"planner": ("fss_sat.planning",), "s3e": ("from s3e", "import s3e"), "vision": ("from PIL", "import PIL"),
          "torch": ("import torch", "NeuralSampler", "LearnedImageEstimator"), "dask": ("dask",)}


def _marks(code: str) -> list:
    return [getattr(pytest.mark, m) for m, needles in _NEEDS.items()
            if m in _REGISTERED and any(n in code for n in needles)]


def python_blocks(path: Path) -> list[tuple[int, str, str]]:
    """`(k, info, code)` for the k-th block of `path` whose info string starts with `python`."""
    out = []
    for m in FENCE.finditer(path.read_text()):
        info = " ".join(m.group(1).split())
        if info.split(" ")[0].lower() in ("python", "py", "python3", "pycon"):
            out.append((len(out), info, m.group(2)))
    return out


def _name(path: Path) -> str:
    return str(path.relative_to(ROOT))


ALL = [(_name(p), k, info, code) for p in PAGES for k, info, code in python_blocks(p)]


def _param(name: str, k: int, code: str):
    return pytest.param(name, k, code, id=f"{name}:{k}", marks=_marks(code))


RUNNABLE = [_param(name, k, code) for name, k, info, code in ALL if info == RUN]


def run_block(code: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, timeout=600)


@pytest.mark.parametrize("name,k,code", RUNNABLE)
def test_python_block_runs(tmp_path, name, k, code):
    r = run_block(code, tmp_path)
    assert r.returncode == 0, f"{name} python block {k}:\n{r.stderr[-3000:]}"


def test_every_python_block_runs_or_is_marked_no_run():
    odd = [f"{name} block {k}: ```{info}" for name, k, info, _ in ALL if info not in (RUN, NO_RUN)]
    assert not odd, "fence Python blocks as ```python (runs) or ```python no-run (does not): " + "; ".join(odd)
    no_run = [f"{name}:{k}" for name, k, info, _ in ALL if info == NO_RUN]
    assert len(no_run) <= MAX_NO_RUN, f"too many blocks that do not run: {no_run}"


@pytest.mark.skipif(not (ROOT / "docs").is_dir(), reason="no docs/ in this tree (an unpacked sdist)")
def test_the_pages_have_python_blocks_to_run():
    names = [name for name, _, info, _ in ALL if info == RUN]
    assert "README.md" in names and "docs/planning.md" in names and "docs/s3e.md" in names, names


# --- the s3e drop-in page: the block runs and does what its comments say -------------------

S3E_CHECKS = """
import numpy as np
from fss_sat.statespace import StateSpace
true_atoms = sorted(k for k, v in state.items() if v and task.is_static_name(k) is False)
assert true_atoms == sorted(["on-table(milk-carton,wood-table)", "on-table(red-apple,white-table)",
                             "robot-gripping(green-bottle)"]), true_atoms
assert result.flipped == ("on-table(milk-carton,white-table)", "robot-gripper-empty()"), result.flipped
space = StateSpace.build(task)
raw = estimator(images)
assert not space.contains(np.array([raw[f] for f in task.features]))  # thresholding: invalid
assert space.contains(np.array([state[f] for f in task.features]))
assert out.found and out.plan and execute(task, state, out.plan)
print("S3E PAGE OK")
"""


@pytest.mark.skipif(not (ROOT / "docs" / "s3e.md").is_file(), reason="no docs/ in this tree (an unpacked sdist)")
@pytest.mark.parametrize("page", [pytest.param("docs/s3e.md", marks=_marks("fss_sat.planning from s3e from PIL"))])
def test_s3e_drop_in_block_does_what_it_says(tmp_path, page):
    blocks = [code for _, info, code in python_blocks(ROOT / page) if info == RUN]
    assert len(blocks) == 1, f"expected one python block in {page}"
    r = run_block(blocks[0] + S3E_CHECKS, tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.strip().endswith("S3E PAGE OK")
