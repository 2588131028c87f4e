"""The README's drop-in section is code that runs as shown (s3e estimator in, valid state and plan out)."""

from __future__ import annotations

import re
import subprocess
import sys

from conftest import ROOT

CHECKS = """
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
print("README OK")
"""


def _section_code(title: str) -> str:
    text = (ROOT / "README.md").read_text()
    section = text[text.index(f"## {title}") :]
    section = section[: section.index("\n## ", 3)]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1, f"expected one python block under '{title}'"
    return blocks[0]


def test_drop_in_section_runs_as_shown(tmp_path):
    code = _section_code("Drop-in for s3e") + CHECKS
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.strip().endswith("README OK")
