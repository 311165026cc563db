"""The non-editable install carries the whole package: build the wheel
from the tracked source tree, offline, and compare its tpv_sym/ files with the tree's.
From that install, outside the checkout, the RotorPy flight block of
tpv_sym/integrations/README.md runs and prints what that README shows."""
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def tracked_package_files():
    out = subprocess.run(["git", "ls-files", "tpv_sym"], cwd=ROOT, capture_output=True, text=True)
    if out.returncode == 0 and out.stdout.strip():
        names = out.stdout.split()
    else:                                   # not a git checkout (e.g. an sdist): every file on disk
        names = [str(p.relative_to(ROOT)) for p in (ROOT / "tpv_sym").rglob("*") if p.is_file()]
    return sorted(n for n in names if "__pycache__" not in n and not n.endswith(".pyc"))


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """The wheel built offline from the tracked files, and a folder it is installed into."""
    tmp_path = tmp_path_factory.mktemp("wheel")
    src = tmp_path / "src"
    for name in tracked_package_files() + ["pyproject.toml", "README.md", "LICENSE"]:
        (src / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, src / name)
    p = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                        "-w", str(tmp_path / "dist"), str(src)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-1500:]
    (whl,) = (tmp_path / "dist").glob("tpv_sym-*.whl")
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(whl)],
                   check=True, capture_output=True)
    return whl, site


def test_wheel_contains_every_package_file(wheel, tmp_path):
    whl, site = wheel
    with zipfile.ZipFile(whl) as z:
        in_wheel = sorted(n for n in z.namelist() if n.startswith("tpv_sym/"))
        entry_points = next(z.read(n).decode() for n in z.namelist() if n.endswith("entry_points.txt"))
    missing = sorted(set(tracked_package_files()) - set(in_wheel))
    extra = sorted(set(in_wheel) - set(tracked_package_files()))
    assert missing == [], f"files of tpv_sym/ missing from the wheel (register them in pyproject.toml): {missing}"
    assert extra == [], f"files in the wheel that are not in the source tree: {extra}"
    assert "tpv_sym/flight/_sampled_ext.c" in in_wheel          # the extension binding of Controller, built at first use
    assert "tpv_sym/sim/README.md" in in_wheel                  # each room's documentation beside its code
    with zipfile.ZipFile(whl) as z:
        assert any(n.endswith(".dist-info/licenses/LICENSE") for n in z.namelist()), "the wheel lacks LICENSE"
    assert "tpv-sym = tpv_sym.cli:main" in entry_points
    # and the installed wheel (not the source tree) imports and runs
    code = ("import tpv_sym, tpv_sym.verify, tpv_sym.cli; print(tpv_sym.__file__); "
            "print(tpv_sym.Controller(backend='c').binding)")       # the extension from the wheel's source
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
                       env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin", "TPV_SYM_CACHE": str(tmp_path / "cache")})
    assert p.returncode == 0, p.stderr[-800:]
    where, binding = p.stdout.split()
    assert where.startswith(str(site))
    headers = Path(sysconfig.get_paths()["include"], "Python.h").is_file() and shutil.which("gcc")
    assert binding == ("extension" if headers else "ctypes"), p.stderr[-800:]


def test_readme_rotorpy_flight_from_the_wheel(wheel, tmp_path):
    """The few lines from an install to a RotorPy flight (tpv_sym/integrations/README.md), run as
    printed from the installed wheel in a folder outside the checkout, print that README's listing."""
    pytest.importorskip("rotorpy", reason="the rotorpy extra is not installed (CI installs it)")
    from test_readme import BLOCKS, unmatched
    k, block = next((k, b) for k, b in enumerate(BLOCKS)
                    if b.lang == "python" and "from tpv_sym.integrations.rotorpy import" in b.code)
    listing = BLOCKS[k + 1]
    assert listing.output, f"{block.id} should be followed by its output listing"
    _, site = wheel
    env = {**os.environ, "PYTHONPATH": str(site), "MPLBACKEND": "Agg"}
    code = "import tpv_sym; print(tpv_sym.__file__)\n" + block.code
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, env=env,
                       timeout=300)
    assert p.returncode == 0, p.stderr[-1500:]
    assert p.stdout.splitlines()[0].startswith(str(site)), p.stdout[:300]
    missing = unmatched(listing.code, p.stdout)
    assert missing is None, f"{listing.id}: {missing!r} not printed by the installed wheel:\n{p.stdout[-1500:]}"


# the optional extras' top-level modules, hidden from the plain install's interpreter
EXTRAS_HIDDEN = ("optuna", "dask", "distributed", "mpmath", "flint", "rotorpy", "scipy", "numba", "numbalsoda",
                 "jax", "diffrax", "fmpy", "crazyflow")
HIDE = f"""
import importlib.abc, sys
class _Hidden(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {EXTRAS_HIDDEN!r}:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
sys.meta_path.insert(0, _Hidden())
"""


def test_plain_install_runs_every_subcommand(wheel, tmp_path):
    """``pip install .`` without extras (the wheel, non-editable, with the extras' modules hidden):
    every subcommand's default path runs, or says in one line which extra it needs."""
    _, site = wheel
    hide = tmp_path / "hide"
    hide.mkdir()
    (hide / "sitecustomize.py").write_text(HIDE)
    env = {**os.environ, "PYTHONPATH": f"{site}{os.pathsep}{hide}", "MPLBACKEND": "Agg"}
    env.pop("TPV_SYM_NATIVE", None)

    def tpv(*argv, code=0):
        p = subprocess.run([sys.executable, "-m", "tpv_sym", *argv], cwd=tmp_path, capture_output=True, text=True,
                           env=env, timeout=600)
        assert p.returncode == code, f"tpv-sym {' '.join(argv)}: exit {p.returncode}\n{p.stderr[-1500:]}"
        assert "Traceback" not in p.stderr, p.stderr[-1500:]
        return p
    where = subprocess.run([sys.executable, "-c", "import tpv_sym, mpmath"], cwd=tmp_path, capture_output=True,
                           text=True, env=env)
    assert "No module named 'mpmath'" in where.stderr            # the extras are hidden indeed
    tpv("--version")
    tpv("simulate", "--quiet")
    assert (tmp_path / "out" / "params.json").is_file()
    tpv("verify", "--quiet")                                      # the default method: sample
    assert (tmp_path / "report.json").is_file()
    tpv("codegen")
    assert (tmp_path / "generated" / "tpv_sampled.c").is_file()
    tpv("montecarlo", "--n", "2", "--t-final", "5", "--quiet")
    assert (tmp_path / "mc" / "summary.json").is_file()
    tpv("presets")
    tpv("fmu", "--kind", "controller", "--out", "controller.fmu")
    assert (tmp_path / "controller.fmu").is_file()
    p = tpv("tune", "--quiet", code=2)                            # needs the tune extra: one line naming it
    assert p.stderr.strip().splitlines() == ["tpv-sym: error: tune: optuna is not installed: pip install 'tpv_sym[tune]'"]
    p = tpv("verify", "--method", "interval", "--samples", "2", "--quiet", "--out", "", code=2)
    assert "tpv_sym[proof]" in p.stderr and len(p.stderr.strip().splitlines()) == 1
