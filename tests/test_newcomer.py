"""What a newcomer meets first (issue 25): `fss-sat --version`, CSV files saved by a
spreadsheet (a UTF-8 byte-order mark before the header), and the hint when torch is missing."""

from __future__ import annotations

import csv
import importlib.metadata
import io
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import run_cli, task

import fss_sat.cli
import fss_sat.io as fio

BOM = b"\xef\xbb\xbf"
VERSION = importlib.metadata.version("fss_sat")


# --- --version ------------------------------------------------------------------------------

def test_version_prints_the_distribution_version_and_exits_0():
    r = run_cli("--version")
    assert r.returncode == 0, r.stderr
    assert r.stdout == f"fss-sat {VERSION}\n" and r.stderr == ""


def test_version_in_process_and_after_a_command_name(capsys):
    assert fss_sat.cli.main(["--version"]) == 0
    assert capsys.readouterr().out == f"fss-sat {VERSION}\n"
    with pytest.raises(SystemExit) as exc:  # argparse's path: --version anywhere before the command
        fss_sat.cli.build_parser().parse_args(["--version", "features"])
    assert exc.value.code == 0
    assert capsys.readouterr().out == f"fss-sat {VERSION}\n"


@pytest.mark.skipif(shutil.which("fss-sat") is None, reason="the fss-sat script is not on PATH")
def test_version_console_script():
    r = subprocess.run(["fss-sat", "--version"], capture_output=True, text=True, timeout=120)
    assert (r.returncode, r.stdout) == (0, f"fss-sat {VERSION}\n")


def test_help_lists_version():
    r = run_cli("--help")
    assert r.returncode == 0 and "--version" in r.stdout


# --- CSV with a byte-order mark -------------------------------------------------------------

T = ("tables", "p01")


def _bom(path, text: str):
    path.write_bytes(BOM + text.encode("utf-8"))
    return path


def _plain(path, text: str):
    path.write_bytes(text.encode("utf-8"))
    return path


def _states_csv(tmp_path, *, bom: bool):
    t = task(*T)
    X = np.array([t.init_bits()], dtype=bool)
    text = fio.write_states(t, X, None)
    path = tmp_path / ("states_bom.csv" if bom else "states.csv")
    return (_bom if bom else _plain)(path, text), X


def _probs_csv(tmp_path, *, bom: bool, frame: bool = False):
    t = task(*T)
    P = np.round(np.linspace(0.05, 0.95, t.n_features)[None, :], 6)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow((["frame"] if frame else []) + list(t.features))  # with `frame`, the BOM sits before it
    w.writerow((["f0"] if frame else []) + [f"{v:.6f}" for v in P[0]])
    path = tmp_path / ("probs_bom.csv" if bom else "probs.csv")
    return (_bom if bom else _plain)(path, buf.getvalue()), P


def test_write_helpers_write_no_bom(tmp_path):
    path, _ = _states_csv(tmp_path, bom=False)
    assert not path.read_bytes().startswith(BOM)


def test_states_csv_with_bom_reads_as_without(tmp_path):
    t = task(*T)
    plain, X = _states_csv(tmp_path, bom=False)
    bom, _ = _states_csv(tmp_path, bom=True)
    assert bom.read_bytes().startswith(BOM)
    assert np.array_equal(fio.read_states(t, bom), fio.read_states(t, plain))
    assert np.array_equal(fio.read_states(t, bom), X)


@pytest.mark.parametrize("frame", [False, True], ids=["no-frame-column", "frame-column"])
def test_probabilities_csv_with_bom_reads_as_without(tmp_path, frame):
    t = task(*T)
    bom, P = _probs_csv(tmp_path, bom=True, frame=frame)
    frames = fio.read_frames(t, bom)
    assert np.allclose(frames.P, P, atol=1e-6)
    assert frames.labels == (("f0",) if frame else None)
    assert np.allclose(fio.read_probabilities(t, bom), P, atol=1e-6)


def test_probabilities_jsonl_with_bom(tmp_path):
    t = task(*T)
    path = _bom(tmp_path / "p.jsonl", json.dumps({"robot-gripper-empty()": 0.9}) + "\n")
    P = fio.read_probabilities(t, path, missing="prior")
    assert P.shape == (1, t.n_features)
    assert P[0, t.index["robot-gripper-empty()"]] == pytest.approx(0.9)


def test_actions_file_with_bom(tmp_path):
    t = task(*T)
    path = _bom(tmp_path / "actions.txt", f"-\n{t.actions[0]}\n")
    assert fio.read_actions(t, path) == [None, t.canonical[0]]


def test_cli_sample_and_check_read_bom_files(tmp_path):
    probs, _ = _probs_csv(tmp_path, bom=True, frame=True)
    states, _ = _states_csv(tmp_path, bom=True)
    out = tmp_path / "out.csv"
    r = run_cli("sample", *T, "--probs", str(probs), "--sampler", "threshold", "-o", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert out.read_text().splitlines()[1].startswith("f0,")
    r = run_cli("check", *T, "--states", str(states), "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["sound"] is True
    r = run_cli("explain", *T, "--state-file", str(states), cwd=tmp_path)
    assert r.returncode == 0, r.stderr


# --- the torch hint -------------------------------------------------------------------------

def test_torch_hint_names_the_extra_not_a_checkout(monkeypatch):
    from fss_sat.errors import InputError
    from fss_sat.samplers import neural

    monkeypatch.setitem(sys.modules, "torch", None)  # `import torch` now raises ImportError
    with pytest.raises(InputError) as exc:
        neural._torch()
    msg = str(exc.value)
    assert "pip install 'fss_sat[torch]'" in msg
    assert "-e" not in msg.split() and ".[torch]" not in msg.replace("fss_sat[torch]", "")


def test_the_top_level_surface_is_small_and_every_name_resolves():
    """`fss_sat.__all__` holds at most 20 names, each importable; the rest live in their rooms."""
    import importlib

    import fss_sat

    assert len(fss_sat.__all__) <= 20 and fss_sat.__all__ == sorted(fss_sat.__all__, key=str)
    for name in fss_sat.__all__:
        assert getattr(fss_sat, name) is not None
    for room, name in [("fss_sat.constraints", "Constraint"), ("fss_sat.encode", "Encoding"),
                       ("fss_sat.compiled", "compile_circuit"), ("fss_sat.debug", "Explanation"),
                       ("fss_sat.errors", "PddlError"), ("fss_sat.features", "parse_atom"),
                       ("fss_sat.statespace", "StateSpaceConfig"), ("fss_sat.temporal", "TransitionModel"),
                       ("fss_sat.planning", "Planner")]:
        assert hasattr(importlib.import_module(room), name), (room, name)
    with pytest.raises(AttributeError, match="no attribute 'PddlError'"):
        fss_sat.PddlError  # noqa: B018 - moved to fss_sat.errors
