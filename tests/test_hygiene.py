"""The checkout stays clean: no build product is tracked, and what make and the examples
write is ignored."""
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# what `make -C generated`, `make -C examples/embed_c`, the SIL program, the README's
# commands and the examples write by default
WRITTEN = ["generated/libtpv.a", "generated/libtpv.so", "generated/tpv_controller.o",
           "examples/embed_c/sil", "examples/embed_c/sil_trajectory.csv", "sil.csv",
           "out/trajectory.csv", "out/paper_section5/fig3_tracking_error.png", "mc/runs.csv",
           "report.json", "MUJOCO_LOG.TXT"]


def _git(*args):
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def git_checkout():
    if shutil.which("git") is None or _git("rev-parse", "--git-dir").returncode != 0:
        pytest.skip("not a git checkout: tracked files cannot be listed")


def test_no_tracked_file_is_ignored(git_checkout):
    r = _git("ls-files", "-ci", "--exclude-standard")
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == [], "tracked files that .gitignore says are build products"


def test_build_products_and_outputs_are_ignored(git_checkout):
    r = _git("check-ignore", "--no-index", *WRITTEN)
    assert sorted(r.stdout.split()) == sorted(WRITTEN)


def test_sources_are_not_ignored(git_checkout):
    r = _git("check-ignore", "--no-index", "generated/tpv_controller.c", "examples/embed_c/sil.c",
             "examples/figures/fig3_tracking_error.png", "generated/Makefile")
    assert r.stdout.split() == []


def test_every_subpackage_is_in_the_wheel():
    """pyproject.toml lists packages explicitly: a subpackage missing from the list would be
    absent from a non-editable install."""
    try:
        import tomllib
    except ModuleNotFoundError:            # Python 3.10
        import tomli as tomllib
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "tpv_sym").rglob("__init__.py")
             if "__pycache__" not in p.parts}
    assert found - listed == set(), "subpackages missing from [tool.setuptools] packages"


def test_citation_and_license_match_the_package():
    """CITATION.cff cites this version of the package and the paper the README cites; LICENSE
    is the MIT licence pyproject.toml declares."""
    import re
    try:
        import tomllib
    except ModuleNotFoundError:            # Python 3.10
        import tomli as tomllib
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    cff = (ROOT / "CITATION.cff").read_text()
    assert cff.startswith("cff-version: 1.2.0\n")
    assert re.search(rf"^version: {re.escape(project['version'])}$", cff, re.M), "CITATION.cff version != pyproject's"
    assert re.search(rf"^license: {project['license']}$", cff, re.M)
    doi = re.search(r"doi:(10\.\S+?),? ", (ROOT / "README.md").read_text()).group(1)
    assert f"doi: {doi}" in cff, "CITATION.cff does not cite the paper the README cites"
    assert project["license"] == "MIT" and (ROOT / "LICENSE").read_text().startswith("MIT License")
