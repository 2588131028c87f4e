"""`fss-sat` tunes its own process's allocator (glibc's malloc), never an importer's."""

from __future__ import annotations

import subprocess
import sys

import fss_sat.cli
from fss_sat.cli.allocator import keep_freed_memory


def test_keep_freed_memory_applies_on_linux_and_is_harmless_elsewhere(monkeypatch):
    if sys.platform.startswith("linux"):
        assert keep_freed_memory() is True
    monkeypatch.setattr(sys, "platform", "darwin")
    assert keep_freed_memory() is False


def test_main_with_arguments_leaves_the_allocator_alone(monkeypatch):
    called = []
    monkeypatch.setattr("fss_sat.cli.allocator.keep_freed_memory", lambda: called.append(1))
    assert fss_sat.cli.main(["--version"]) == 0
    assert called == []


def test_the_command_line_still_runs_end_to_end():
    out = subprocess.run([sys.executable, "-m", "fss_sat", "features", "tables", "p01"], capture_output=True, text=True)
    assert out.returncode == 0 and "robot-gripper-empty()" in out.stdout
