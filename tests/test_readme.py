"""The README is short, its quick start prints what its comments say, its install and test
commands are the ones CI runs, and every page under docs/ is listed and every link resolves.
(tests/test_docs.py runs every Python block of the README and of docs/.)"""

from __future__ import annotations

import re

import pytest
from conftest import ROOT
from test_docs import FENCE, PAGES, RUN, python_blocks, run_block

README = ROOT / "README.md"
MAX_LINES = 250

# an unpacked sdist has the README and .ci/run but (until MANIFEST.in grafts them) no docs/ or
# .ci/constraints.txt: the checks that need those run in a checkout only
in_checkout = pytest.mark.skipif(not (ROOT / "docs" / "index.md").is_file() or not (ROOT / ".ci" / "constraints.txt").is_file(),
                                 reason="docs/ or .ci/constraints.txt is not in this tree (an unpacked sdist)")


def _section(title: str) -> str:
    text = README.read_text()
    start = text.index(f"\n## {title}\n")
    end = text.find("\n## ", start + 4)
    return text[start : end if end != -1 else len(text)]


def test_readme_is_short():
    n = len(README.read_text().splitlines())
    assert n < MAX_LINES, f"README.md has {n} lines: move detail into docs/"


@in_checkout
def test_install_and_test_commands_are_what_ci_runs():
    blocks = [code for info, code in ((m.group(1).strip(), m.group(2)) for m in FENCE.finditer(_section("Install and test")))
              if info == ""]
    assert blocks, "the Install and test section has no command block"
    readme = [line.strip() for line in blocks[0].splitlines() if line.strip()]
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()
          if line.strip().startswith(("pip install", "python -m pytest"))]
    assert readme == ci, f"README: {readme}\n.ci/run: {ci}"
    assert any("-c .ci/constraints.txt" in line for line in readme)  # torch pinned as CI pins it
    pins = (ROOT / ".ci" / "constraints.txt").read_text().split()
    assert "torch==2.13.0" in pins and "s3e==0.5.0" in pins


def _comment_text(code: str) -> str:
    """The block's comments, joined, with whitespace collapsed (wrapped comment lines rejoin)."""
    lines = [line.split("#", 1)[1].strip() for line in code.splitlines() if "#" in line]
    return " ".join(" ".join(lines).split())


def test_quick_start_runs_and_prints_what_its_comments_say(tmp_path):
    blocks = [code for _, info, code in python_blocks(README) if info == RUN and code in _section("Quick start")]
    assert len(blocks) == 1, "the Quick start is one python block"
    r = run_block(blocks[0], tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    printed = r.stdout.strip().splitlines()
    assert printed == [
        "['on-table(milk-carton,white-table)', 'on-table(milk-carton,wood-table)', 'robot-gripper-empty()', "
        "'robot-gripping(green-bottle)']",
        "['on-table(milk-carton,wood-table)', 'on-table(red-apple,black-table)', 'robot-gripping(green-bottle)']",
        "[0.315 0.315 0.315]",
    ], printed
    comments = _comment_text(blocks[0])
    for line in printed:  # every printed line is shown in the comments, as printed
        assert " ".join(line.split()) in comments, line
    assert "tie" in comments and "black-table" in comments


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


@in_checkout
def test_every_docs_page_is_listed_in_the_index():
    index = (ROOT / "docs" / "index.md").read_text()
    missing = [p.name for p in sorted((ROOT / "docs").glob("*.md")) if p.name != "index.md" and f"({p.name})" not in index]
    assert not missing, f"docs/index.md does not list {missing}"
    assert "(docs/index.md)" in README.read_text()


@in_checkout
def test_relative_links_and_anchors_resolve():
    broken = []
    for page in [*PAGES, ROOT / "docs" / "index.md"]:
        text = FENCE.sub("", page.read_text())  # links inside code blocks are not links
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+:", target):
                continue
            path, _, anchor = target.partition("#")
            dest = (page.parent / path).resolve() if path else page
            if not dest.exists():
                broken.append(f"{page.name}: {target}")
            elif anchor and dest.suffix == ".md":
                slugs = {_slug(h) for h in re.findall(r"^#+ (.+)$", FENCE.sub("", dest.read_text()), flags=re.M)}
                if anchor not in slugs:
                    broken.append(f"{page.name}: {target} (no such heading)")
    assert not broken, broken
