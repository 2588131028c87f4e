"""Every Python block in docs/ runs as written, from a folder outside the checkout."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from conftest import ROOT

BLOCKS = [(path.name, k, code) for path in sorted((ROOT / "docs").glob("*.md"))
          for k, code in enumerate(re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.S))]


@pytest.mark.planner
@pytest.mark.parametrize("name,k,code", BLOCKS, ids=[f"{n}:{k}" for n, k, _ in BLOCKS])
def test_docs_python_block_runs(tmp_path, name, k, code):
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert r.returncode == 0, f"{name} block {k}:\n{r.stderr[-3000:]}"
