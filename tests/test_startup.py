"""Fast start (issue 12): `import fss_sat`, `fss-sat --help` and `fss-sat features` load no
solver, torch, scikit-learn, scipy or matplotlib; `features` and `compile` of a small task load
no numpy, rich or benchmark code either. Each check runs in a fresh interpreter, so
nothing this test session imported can hide a heavy import. No timing is asserted here; see
`benchmarks/bench_startup.py` for the numbers."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import ROOT

HEAVY = ("pysat", "ortools", "torch", "sklearn", "scipy", "matplotlib")

PROBE = """
import contextlib, io, json, sys
BODY
heavy = sorted({m.split('.')[0] for m in sys.modules} & set(HEAVY))
print(json.dumps(heavy))
""".replace("HEAVY", repr(HEAVY))

CASES = {
    "import fss_sat": "import fss_sat",
    "import every public name's module lazily": "import fss_sat\nassert 'load_task' in fss_sat.__all__ and 'list_domains' in dir(fss_sat)",
    "fss_sat.cli.build_parser()": "import fss_sat.cli\nfss_sat.cli.build_parser()",
    "fss-sat --help": (
        "import fss_sat.cli\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        fss_sat.cli.main(['--help'])\n"
        "    except SystemExit as e:\n"
        "        assert e.code == 0\n"
    ),
    "fss-sat features tables p01": (
        "import fss_sat.cli\n"
        "out = io.StringIO()\n"
        "with contextlib.redirect_stdout(out):\n"
        "    assert fss_sat.cli.main(['features', 'tables', 'p01']) == 0\n"
        "assert 'robot-gripper-empty()' in out.getvalue().split()\n"
    ),
}


def _heavy_modules(body: str) -> list[str]:
    r = subprocess.run(
        [sys.executable, "-c", PROBE.replace("BODY", body)], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("body", CASES.values(), ids=CASES.keys())
def test_start_up_loads_no_heavy_module(body):
    assert _heavy_modules(body) == []


def test_lazy_names_resolve_to_the_real_objects():
    import fss_sat
    from fss_sat.domain import load_task
    from fss_sat.samplers import ThresholdSampler
    from fss_sat.shipped import list_domains

    assert fss_sat.load_task is load_task
    assert fss_sat.list_domains is list_domains and fss_sat.ThresholdSampler is ThresholdSampler
    assert "tables" in {d.name for d in fss_sat.list_domains()}
    for name in fss_sat.__all__:
        if name not in {"NeuralSampler", "NeuralConfig", "Pipeline", "TorchCircuit"}:  # torch extras
            assert getattr(fss_sat, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        fss_sat.nope  # noqa: B018


# what the two hot commands may not load on a small task, beyond HEAVY: numpy (its import
# costs as much as Fast Downward's whole translation of a small task), rich (no table is
# drawn for a pipe or a file), the benchmark, and pysat's cardinality encodings
LEAN = ("numpy", "rich", "fss_sat.evaluation", "pysat.card")
LEAN_CASES = {
    "fss-sat features gripper p02": "fss_sat.cli.main(['features', 'gripper', 'p02'])",
    "fss-sat compile gripper p02 -o FILE": "fss_sat.cli.main(['compile', 'gripper', 'p02', '-o', OUT])",
    "fss-sat compile blocksworld p04 (a cycle proof)": "fss_sat.cli.main(['compile', 'blocksworld', 'p04', '-o', OUT])",
}


@pytest.mark.parametrize("call", LEAN_CASES.values(), ids=LEAN_CASES.keys())
def test_features_and_compile_of_a_small_task_stay_lean(call, tmp_path):
    body = (
        "import contextlib, io, sys, fss_sat.cli\n"
        f"OUT = {str(tmp_path / 'x.wcnf')!r}\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    assert {call} == 0\n"
        f"loaded = sorted(m for m in sys.modules if any(m == x or m.startswith(x + '.') for x in {LEAN!r}))\n"
        "print(json.dumps(loaded))\n"
    )
    r = subprocess.run(
        [sys.executable, "-c", "import json\n" + body], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.strip().splitlines()[-1]) == []
