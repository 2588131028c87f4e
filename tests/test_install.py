"""A non-editable `pip install .` into a fresh virtualenv works from outside the checkout, and
the sdist and wheel hold what they must (issue 12).

The fresh venv is made `--without-pip`; a `.pth` file puts a folder of links to this
interpreter's installed packages (dependencies, pip, setuptools) on its path, leaving out
fss_sat's own editable install, so nothing is downloaded and `fss_sat` itself comes only from
the new install. Lines of a `.pth` file are only added to `sys.path`: the outer venv's
`.pth` files, the editable finder among them, are not run. Every build works on a temporary
copy of the tree, so no build artefact lands in the checkout.
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import tarfile
import tomllib
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.install  # builds and pip-installs the package

ROOT = Path(__file__).resolve().parents[1]
_SKIP_LINKS = ("fss_sat", "__editable__", "_fss_sat", "__pycache__")  # the outer install of fss_sat
_IGNORED = shutil.ignore_patterns(".git", ".venv", ".ci-venv", "build", "dist", "*.egg-info", "__pycache__",
                                  ".pytest_cache", ".hypothesis", ".benchmarks", "out")


def _run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def _copy_tree(dst: Path) -> Path:
    """Copy the checkout's files (tracked and untracked, not ignored) to `dst`; an sdist is copied whole."""
    dst.mkdir(parents=True)
    listed = None
    if (ROOT / ".git").exists() and shutil.which("git"):
        r = _run(["git", "ls-files", "-co", "--exclude-standard", "-z"], ROOT)
        if r.returncode == 0:
            listed = [f for f in r.stdout.split("\0") if f and (ROOT / f).is_file()]
    if listed is None:  # an unpacked sdist: no git
        shutil.copytree(ROOT, dst, ignore=_IGNORED, dirs_exist_ok=True)
        return dst
    for rel in listed:
        (dst / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, dst / rel)
    return dst


def _outer_site_packages() -> list[Path]:
    dirs = [Path(p) for p in site.getsitepackages()]
    if site.ENABLE_USER_SITE:
        dirs.append(Path(site.getusersitepackages()))
    return [d for d in dirs if d.is_dir()]


def _link_farm(dst: Path) -> Path:
    """A folder of links to every package of this interpreter except fss_sat's own install."""
    dst.mkdir()
    for sp in _outer_site_packages():
        for entry in sp.iterdir():
            name = entry.name
            if name.startswith(_SKIP_LINKS) or name.endswith(".pth") or (dst / name).exists():
                continue
            (dst / name).symlink_to(entry, target_is_directory=entry.is_dir())
    return dst


class Venv:
    """A fresh virtualenv with fss_sat installed non-editable; `run` works from `outside`."""

    def __init__(self, base: Path) -> None:
        self.base = base
        self.dir = base / "venv"
        subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(self.dir)], check=True, timeout=120)
        self.python = self.dir / "bin" / "python"
        self.script = self.dir / "bin" / "fss-sat"
        self.outside = base / "elsewhere"  # a working directory outside the checkout
        self.outside.mkdir()
        self.env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV", "PIP_"))}
        self.env |= {"PIP_DISABLE_PIP_VERSION_CHECK": "1", "PIP_NO_INDEX": "1", "PIP_NO_CACHE_DIR": "1"}
        self.site = Path(self.py("import sysconfig; print(sysconfig.get_paths()['purelib'])").stdout.strip())
        (self.site / "outer_packages.pth").write_text(f"{_link_farm(base / 'outer')}\n")

    def py(self, code: str) -> subprocess.CompletedProcess:
        return _run([str(self.python), "-c", code], self.outside, self.env)

    def run(self, *args: str) -> subprocess.CompletedProcess:
        return _run([str(self.script), *args], self.outside, self.env)

    def module(self, name: str, *args: str) -> subprocess.CompletedProcess:
        return _run([str(self.python), "-m", name, *args], self.outside, self.env)

    def pip(self, *args: str) -> subprocess.CompletedProcess:
        return _run([str(self.python), "-m", "pip", *args], self.outside, self.env, timeout=600)


@pytest.fixture(scope="module")
def venv(tmp_path_factory) -> Venv:
    base = tmp_path_factory.mktemp("install")
    v = Venv(base)
    v.importable_before = v.py("import fss_sat").returncode == 0
    src = _copy_tree(base / "src")
    r = v.pip("install", "--no-deps", "--no-build-isolation", str(src))
    assert r.returncode == 0, r.stdout + r.stderr
    return v


def _ok(r: subprocess.CompletedProcess) -> str:
    assert r.returncode == 0, f"exit {r.returncode}\n{r.stdout}\n{r.stderr}"
    assert "Traceback" not in r.stderr, r.stderr
    return r.stdout


@pytest.mark.slow
def test_fresh_venv_sees_no_fss_sat_before_install(venv):
    assert not venv.importable_before  # the outer editable install is not visible
    assert _ok(venv.py("import numpy, pddl, pysat, ortools; print('deps ok')")).strip() == "deps ok"


@pytest.mark.slow
def test_installed_package_lives_in_the_new_venv(venv):
    out = _ok(venv.py(
        "import fss_sat, fss_sat.shipped as s; print(fss_sat.__file__); print(s.domains_root()); print(s.encodings_root())"
    ))
    pkg, droot, eroot = (Path(line).resolve() for line in out.splitlines())
    site_dir = venv.site.resolve()
    for p in (pkg, droot, eroot):
        assert p.is_relative_to(site_dir), f"{p} is not in {site_dir}"
        assert not p.is_relative_to(ROOT.resolve()), f"{p} is in the checkout"
    assert (droot / "tables" / "p01.pddl").is_file()
    assert (eroot / "tables" / "p01.wcnf").is_file()


@pytest.mark.slow
def test_demo_runs_from_outside(venv):
    # `fss-sat demo` is being written (issue 12); once it prints, also assert a non-empty stdout.
    assert venv.run("demo").returncode == 0


@pytest.mark.slow
def test_features_by_name_match_in_process(venv):
    from fss_sat import load_task

    out = _ok(venv.run("features", "tables", "p01"))
    assert out.splitlines() == [str(f) for f in load_task("tables", "p01").features]


@pytest.mark.slow
def test_domains_lists_what_ships(venv):
    from fss_sat.shipped import list_domains

    assert "tables" in _ok(venv.run("domains"))
    listed = json.loads(_ok(venv.run("domains", "--json")))
    assert [(d["name"], d["problems"]) for d in listed] == [(d.name, list(d.problems)) for d in list_domains()]


@pytest.mark.slow
def test_quick_start_with_names(venv):
    code = (
        "from fss_sat import load_task, MaxSatSampler\n"
        "task = load_task('tables', 'p01')\n"
        "s = MaxSatSampler(task)\n"
        "state = s({f: 0.9 for f in task.features})\n"
        "assert set(state) == set(task.features)\n"
        "print(sum(state.values()))\n"
    )
    assert int(_ok(venv.py(code)).strip()) > 0


def test_problems_write_only_under_out(venv):
    before = sorted(p for p in (venv.site / "fss_sat").rglob("*") if "__pycache__" not in p.parts)
    r = venv.module("fss_sat.problems")  # no default that would write into site-packages
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and r.stderr.startswith("error: --out"), r.stderr
    gen = venv.outside / "gen"
    _ok(venv.module("fss_sat.problems", "--out", str(gen)))
    assert sorted(p.relative_to(gen) for p in gen.rglob("*.pddl")) == sorted(
        p.relative_to(venv.site / "fss_sat" / "domains") for p in (venv.site / "fss_sat" / "domains").rglob("*.pddl")
    )
    after = sorted(p for p in (venv.site / "fss_sat").rglob("*") if "__pycache__" not in p.parts)
    assert after == before


@pytest.mark.slow
def test_zz_uninstall_leaves_nothing(venv):
    # last in this module (pytest keeps file order): the other tests share this install
    _ok(venv.pip("uninstall", "-y", "fss_sat"))
    assert not (venv.site / "fss_sat").exists()
    assert not list(venv.site.glob("fss_sat-*"))


@pytest.fixture(scope="module")
def dists(tmp_path_factory) -> tuple[list[str], list[str], list[str], str]:
    """(sdist names, wheel names, copied files, build stderr), built from a copy of the tree."""
    base = tmp_path_factory.mktemp("dists")
    src = _copy_tree(base / "src")
    out = base / "out"
    code = (
        "import sys; from setuptools import build_meta as b\n"
        f"s = b.build_sdist({str(out)!r}); w = b.build_wheel({str(out)!r}); print('DISTS', s, w)\n"
    )
    r = _run([sys.executable, "-W", "always", "-c", code], src)
    assert r.returncode == 0, r.stdout + r.stderr
    sdist_name, wheel_name = [ln for ln in r.stdout.splitlines() if ln.startswith("DISTS ")][-1].split()[1:]
    with tarfile.open(out / sdist_name) as t:
        sdist = [n.split("/", 1)[1] for n in t.getnames() if "/" in n]
    with zipfile.ZipFile(out / wheel_name) as z:
        wheel = z.namelist()
    copied = [p.relative_to(src).as_posix() for p in src.rglob("*") if p.is_file() and "egg-info" not in str(p)]
    return sdist, wheel, copied, r.stderr


@pytest.mark.slow
def test_sdist_holds_what_its_tests_need(dists):
    sdist, _, copied, _ = dists
    names = set(sdist)
    for need in ("tests/conftest.py", "README.md", "LICENSE", "pyproject.toml", "MANIFEST.in",
                 "domains/tables/p01.pddl", "encodings/tables/p01.wcnf"):
        assert need in names, need
    assert any(n.startswith("tests/data/") for n in names)
    wanted = [f for f in copied if f.startswith(("tests/", "domains/", "encodings/", "benchmarks/", "fss_sat/"))]
    assert sorted(set(wanted) - names) == []
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]


@pytest.mark.slow
def test_wheel_holds_package_data_and_every_subpackage(dists):
    _, wheel, copied, _ = dists
    names = set(wheel)
    for kind, ext in (("domains", "pddl"), ("encodings", "wcnf")):
        shipped = {f for f in copied if f.startswith(f"{kind}/") and f.endswith(f".{ext}")}
        assert shipped and {f"fss_sat/{f}" for f in shipped} <= names, kind
    py = {f for f in copied if f.startswith("fss_sat/") and f.endswith(".py")}
    assert py <= names, sorted(py - names)
    assert not [n for n in names if n.startswith(("tests/", "domains/", "encodings/", "benchmarks/"))]


@pytest.mark.slow
def test_build_gives_no_setuptools_warning(dists):
    stderr = dists[3]
    assert "Warning" not in stderr, stderr  # e.g. license-table deprecation, package-data abuse


def test_pyproject_packages_cover_every_subpackage():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = {
        ".".join(d.relative_to(ROOT).parts)
        for d in [ROOT / "fss_sat", *(ROOT / "fss_sat").rglob("*")]
        if d.is_dir() and "__pycache__" not in d.parts and any(d.glob("*.py"))
    }
    mapped = {pkg for pkg in cfg.get("package-dir", {}) if pkg.startswith("fss_sat.")}
    assert set(cfg["packages"]) == folders | mapped, "add new fss_sat subpackages to pyproject's `packages`"
