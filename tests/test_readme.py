"""The READMEs cannot drift: every code block of every README is run as printed.

The READMEs are the top-level README.md, one per room of the package
(tpv_sym/<room>/README.md), benchmarks/README.md, tests/README.md and any
examples/<x>/README.md (``readmes()`` finds them).  Commands in all of them are
written from the repository root.

- ```python blocks are executed, each on its own, in a fresh interpreter;
- ```c blocks are compiled with -std=c99 -Wall -Wextra -Wpedantic -Werror against
  generated/ (with its sources linked in) and the program is run, under
  AddressSanitizer and UBSan when the compiler has them;
- ```sh blocks (also ```bash, ```shell) are run by bash -eo pipefail in a temporary
  folder holding a copy of generated/ and examples/ (so repository-relative commands
  work and nothing is written into the checkout), with this interpreter's bin/ first
  on PATH;
- ```text, ```toml, ```json, ```csv, ```ini and ```markdown blocks are listings and are
  not run; a block without a language is an error (say what it is).

A block that is too expensive or needs what CI lacks is preceded by the line
``<!-- readme-test: skip (the reason) -->``: it is reported as skipped with that
reason (``pytest -rs tests/test_readme.py`` lists them), never silently passed.

Two more markers, each on the line right above its block:

- ``<!-- readme-test: output (...) -->`` above a ```text listing that follows a run
  block: what that block prints.  Every line of the listing other than ``...`` must
  be a line of the block's stdout, in the listing's order (``...`` stands for lines
  left out), so a stale number in a printed output fails the test;
- ``<!-- readme-test: file NAME (...) -->`` above a run block: the nearest ```c block
  above it is written as NAME into the block's folder first (a build command for the
  program printed above runs on that very program).
"""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
# the folders whose READMEs are documentation (not the copies in a venv, an out/ folder, ...)
README_DIRS = ("tpv_sym", "examples", "benchmarks", "tests", "generated")
GENERATED = ROOT / "generated"
RUN = {"python": "python", "c": "c", "sh": "sh", "bash": "sh", "shell": "sh"}
LISTING = {"text", "toml", "json", "csv", "ini", "markdown"}
SKIP = re.compile(r"^<!--\s*readme-test:\s*skip\s*\((?P<reason>.*)\)\s*-->\s*$")
OUTPUT = re.compile(r"^<!--\s*readme-test:\s*output\b.*-->\s*$")
FILE = re.compile(r"^<!--\s*readme-test:\s*file\s+(?P<name>[\w.-]+)\b.*-->\s*$")
FENCE = re.compile(r"^```(?P<lang>[^`\s]*)\s*$")
CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O1"]
SANITIZE = ["-fsanitize=address,undefined", "-fno-sanitize-recover=undefined", "-fno-omit-frame-pointer"]
TIMEOUT = 300


@dataclass
class Block:
    line: int             # 1-based line of the opening fence
    lang: str
    code: str
    skip: str | None      # the reason, if marked
    output: bool = False  # a listing marked as the output of the run block before it
    file: str | None = None   # write the nearest c block above under this name first
    doc: str = "README.md"    # the README it is in, relative to the repository root

    @property
    def id(self):
        return f"{self.doc}:{self.line}-{self.lang or 'nolang'}"


def readmes() -> list[Path]:
    """Every README of the repository: the top one first, then the rooms', benchmarks/ ..."""
    found = [p for d in README_DIRS for p in sorted((ROOT / d).rglob("README.md"))
             if "__pycache__" not in p.parts and not any(part.startswith(".") for part in p.relative_to(ROOT).parts)]
    return [README, *found]


def parse(text: str, doc: str = "README.md") -> tuple[list[Block], list[int]]:
    """The fenced blocks of a Markdown text, and the lines of markers that precede no block."""
    lines = text.splitlines()
    blocks, dangling, i = [], [], 0
    pending = None          # (line, kind, value) of a marker waiting for its block
    while i < len(lines):
        m = FENCE.match(lines[i])
        marker = next(((kind, r.match(lines[i].strip())) for kind, r in
                       (("skip", SKIP), ("output", OUTPUT), ("file", FILE)) if r.match(lines[i].strip())), None)
        if marker:
            if pending:
                dangling.append(pending[0])
            kind, mm = marker
            pending = (i + 1, kind, mm.group("reason").strip() if kind == "skip" else
                       mm.group("name") if kind == "file" else True)
        elif m:
            j = i + 1
            while j < len(lines) and lines[j].rstrip() != "```":
                j += 1
            kind, value = (pending[1], pending[2]) if pending else (None, None)
            blocks.append(Block(i + 1, m.group("lang").lower(), "\n".join(lines[i + 1:j]) + "\n",
                                value if kind == "skip" else None, kind == "output",
                                value if kind == "file" else None, doc))
            pending, i = None, j
        elif lines[i].strip() and pending:
            dangling.append(pending[0])         # a marker must sit right above its block
            pending = None
        i += 1
    if pending:
        dangling.append(pending[0])
    return blocks, dangling


DOCS = {str(p.relative_to(ROOT)): parse(p.read_text(), str(p.relative_to(ROOT))) for p in readmes()}
BLOCKS = [b for blocks, _ in DOCS.values() for b in blocks]      # in file order, each README's together
DANGLING = [f"{doc}:{line}" for doc, (_, lines) in DOCS.items() for line in lines]


def readme_text() -> str:
    """All READMEs as one text: a number quoted in the docs may live in any room's README."""
    return "\n".join((ROOT / doc).read_text() for doc in DOCS)


def _same_doc_before(block):
    """The blocks above `block` in its own README."""
    return [a for a in BLOCKS[:BLOCKS.index(block)] if a.doc == block.doc]


def test_markers_and_languages():
    assert DANGLING == [], f"skip markers not directly above a code block at {DANGLING}"
    bad = [b.id for b in BLOCKS if b.lang not in RUN and b.lang not in LISTING]
    assert bad == [], f"code blocks without a known language ({sorted(RUN) + sorted(LISTING)}): {bad}"
    empty = [b.id for b in BLOCKS if b.skip is not None and not b.skip]
    assert empty == [], f"skip markers without a reason: {empty}"
    for b in BLOCKS:
        before = _same_doc_before(b)
        if b.output:        # an output listing: a text block right after a run block
            assert b.lang == "text" and before and before[-1].lang in RUN, \
                f"{b.id}: an output marker belongs above a text listing that follows a run block"
        if b.file:
            assert b.lang in RUN and any(a.lang == "c" for a in before), \
                f"{b.id}: a file marker belongs above a run block with a c block above it"


ROOMS = ("model", "params", "build", "codegen", "sim", "flight", "verify", "studies", "integrations", "fmu", "cli")


def test_every_room_has_a_readme():
    """The detail lives beside its code: each room of the package, and benchmarks/, has a README,
    and the top-level README links each of them."""
    top = README.read_text()
    for d in [f"tpv_sym/{room}" for room in ROOMS] + ["benchmarks"]:
        assert (ROOT / d / "README.md").is_file(), f"{d}/README.md is missing"
        assert f"]({d}/README.md)" in top, f"README.md does not link {d}/README.md"


LINK = re.compile(r"\]\((?!https?:|mailto:|#)(?P<target>[^)\s#]+)(?:#[^)]*)?\)")


def test_relative_links_resolve():
    """Every relative link and image of every README points to a file or folder of the checkout
    (a README moved into a room keeps its figures)."""
    broken = [f"{doc}: {m.group('target')}" for doc in DOCS
              for m in LINK.finditer((ROOT / doc).read_text())
              if not ((ROOT / doc).parent / m.group("target")).exists()]
    assert broken == [], f"links to nothing: {broken}"


def _env():
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env["MPLBACKEND"] = "Agg"
    env.setdefault("PYTHONHASHSEED", "0")
    return env


def _check(proc, block):
    assert proc.returncode == 0, (f"{block.id} exited with {proc.returncode}\n--- block ---\n{block.code}"
                                  f"--- stdout ---\n{proc.stdout[-3000:]}\n--- stderr ---\n{proc.stderr[-3000:]}")


def _run_python(block, tmp):
    return subprocess.run([sys.executable, "-c", block.code], cwd=tmp, env=_env(), capture_output=True,
                          text=True, timeout=TIMEOUT)


def _run_c(block, tmp):
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")          # reported as skipped, never passed
    src = tmp / "block.c"
    src.write_text(block.code)
    exe = tmp / "block"

    def build(extra):
        return subprocess.run([cc, *CFLAGS, *extra, f"-I{GENERATED}", "-o", str(exe), str(src),
                               *sorted(str(p) for p in GENERATED.glob("*.c")), "-lm"],
                              capture_output=True, text=True, timeout=TIMEOUT)

    strict = build([])
    assert strict.returncode == 0, f"{block.id} does not compile strictly:\n{strict.stderr[-4000:]}"
    # run it under AddressSanitizer/UBSan when the toolchain has them: a buffer sized for an
    # older layout (e.g. ref[12] after ref grew) compiles cleanly but writes out of bounds
    if build(SANITIZE).returncode != 0:
        warnings.warn(f"{block.id}: {cc} has no {' '.join(SANITIZE)}; run without sanitizers")
        assert build([]).returncode == 0
    return subprocess.run([str(exe)], cwd=tmp, capture_output=True, text=True, timeout=TIMEOUT,
                          env={**os.environ, "ASAN_OPTIONS": "detect_leaks=0",
                               "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1"})


def _run_sh(block, tmp):
    if block.file:
        (tmp / block.file).write_text(next(a for a in reversed(_same_doc_before(block)) if a.lang == "c").code)
    ignore = shutil.ignore_patterns("*.o", "*.a", "*.so", "sil", "*.csv", "__pycache__")
    for d in ("generated", "examples", "benchmarks"):
        if (ROOT / d).is_dir():
            shutil.copytree(ROOT / d, tmp / d, ignore=ignore)
    return subprocess.run(["bash", "-eo", "pipefail", "-c", block.code], cwd=tmp, env=_env(),
                          capture_output=True, text=True, timeout=TIMEOUT)


RUNNERS = {"python": _run_python, "c": _run_c, "sh": _run_sh}


@pytest.mark.parametrize("block", [b for b in BLOCKS if b.lang in RUN], ids=lambda b: b.id)
def test_block(block, tmp_path):
    if block.skip is not None:
        pytest.skip(f"{block.id}: {block.skip}")
    proc = RUNNERS[RUN[block.lang]](block, tmp_path)
    _check(proc, block)
    k = BLOCKS.index(block)
    if k + 1 < len(BLOCKS) and BLOCKS[k + 1].output and BLOCKS[k + 1].doc == block.doc:
        missing = unmatched(BLOCKS[k + 1].code, proc.stdout)
        assert missing is None, (f"{BLOCKS[k + 1].id}, the printed output of {block.id}, is stale: its line "
                                 f"{missing!r} is not in the output (in that order):\n{proc.stdout[-3000:]}")


def unmatched(listing: str, stdout: str) -> str | None:
    """The first line of an output listing that the stdout does not have (after the previous
    line's match), or None; ``...`` lines of the listing stand for lines left out."""
    out = [line.rstrip() for line in stdout.splitlines()]
    at = 0
    for want in (line.rstrip() for line in listing.splitlines()):
        if want.strip() in ("", "..."):
            continue
        try:
            at = out.index(want, at) + 1
        except ValueError:
            return want
    return None


def test_parser():
    text = ("a\n```python\nprint(1)\n```\n\n<!-- readme-test: skip (too slow) -->\n```sh\nsleep 99\n```\n"
            "<!-- readme-test: skip (x) -->\n\nprose\n```text\nout\n```\n```\nno language\n```\n")
    blocks, dangling = parse(text)
    assert [(b.line, b.lang, b.skip) for b in blocks] == [(2, "python", None), (7, "sh", "too slow"),
                                                          (13, "text", None), (16, "", None)]
    assert blocks[0].code == "print(1)\n" and dangling == [10]
    text = ("```c\nint main(void) { return 0; }\n```\n<!-- readme-test: file main.c (the program above) -->\n"
            "```sh\ncc main.c\n```\n<!-- readme-test: output (what it prints) -->\n```text\na\n...\nb\n```\n"
            "<!-- readme-test: output -->\nprose\n```text\nx\n```\n")
    blocks, dangling = parse(text)
    assert [(b.lang, b.file, b.output) for b in blocks] == [("c", None, False), ("sh", "main.c", False),
                                                            ("text", None, True), ("text", None, False)]
    assert dangling == [14]


def test_output_matching():
    assert unmatched("status: ok\n...\nwrote x\n", "status: ok\nlines\nmore\nwrote x\n") is None
    assert unmatched("a\nb\n", "b\na\n") == "b"                  # order matters
    assert unmatched("final 0.5 m\n", "final 0.49 m\n") == "final 0.5 m"   # a stale number


def test_instruction_counts_quoted_in_readme():
    """The sizes of the controller that the READMEs quote are today's (they grew with each
    extension: 467, 505 with the yaw reference, 509 with the yaw-axis gains)."""
    from tpv_sym.model.closed_loop import controller_function
    from tpv_sym.model.sampled import sampled_step_function
    text = " ".join(readme_text().split())
    now = re.search(r"The controller is (\d+) CasADi instructions", text)
    sampled = re.search(r"`tpv_sampled_step`: (\d+) CasADi instructions, the controller's (\d+)", text)
    assert now and sampled, "the README no longer quotes the instruction counts this test checks"
    n_ctl, n_sampled = controller_function().n_instructions(), sampled_step_function().n_instructions()
    assert (int(now.group(1)), int(sampled.group(2)), int(sampled.group(1))) == (n_ctl, n_ctl, n_sampled)


def test_verifier_counts_quoted_in_readmes():
    """The counts of the committed verification report that the READMEs quote (the top one's
    first run prints the first and last; verify/README.md lists them) are VERIFICATION.json's."""
    from tpv_sym import verify
    _, entries = verify.load_json(ROOT / "VERIFICATION.json")
    summary = verify.table(entries).splitlines()[-3:]        # N entries: ..., by method: ..., coverage: ...
    text = readme_text().splitlines()
    for line in summary:
        if line.startswith("by method:"):
            assert line in (ROOT / "tpv_sym" / "verify" / "README.md").read_text(), \
                f"tpv_sym/verify/README.md does not quote VERIFICATION.json's {line!r}"
        else:
            assert line in text, f"no README quotes the committed report's {line!r}"


def test_tests_named_in_readmes_exist():
    """Every `test_x.py::test_y` a README names (the reliability cases of tests/README.md, ...)
    is a test of that file."""
    missing, current = [], None
    for m in re.finditer(r"`(?P<file>test_\w+\.py)?::(?P<name>\w+)[^`]*`|`(?P<only>test_\w+\.py)`", readme_text()):
        if m.group("only"):
            current = m.group("only")
            continue
        current = m.group("file") or current
        path = ROOT / "tests" / current
        if not path.is_file() or f"def {m.group('name')}" not in path.read_text():
            missing.append(f"{current}::{m.group('name')}")
    assert missing == [], f"tests named in the READMEs that do not exist: {missing}"


def test_rotorpy_table_row_is_reproduced():
    """One row of the README's RotorPy table (Crazyflie, hover, tpv_sym: 15 s at 200 Hz, about
    5-10 s here) flown again by examples/rotorpy_flights.py: the README's numbers are today's
    (the flight is deterministic; numbers compared to 1e-3 relative, a 4-digit table's rounding)."""
    pytest.importorskip("rotorpy", reason="the rotorpy extra is not installed (CI installs it)")
    import importlib.util
    spec = importlib.util.spec_from_file_location("rotorpy_flights", ROOT / "examples" / "rotorpy_flights.py")
    flights = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(flights)
    row, _ = flights.fly_one("crazyflie", "hover", "tpv_sym", 15.0, 200.0)
    fresh = flights.table_markdown([row], "").splitlines()[-1]
    printed = [ln for ln in readme_text().splitlines() if ln.startswith("| crazyflie | hover | tpv_sym |")]
    assert len(printed) == 1, "the README's RotorPy table has no (or several) Crazyflie hover tpv_sym rows"

    def cells(line):
        return [c.strip().rstrip(" %") for c in line.strip("|").split("|")]

    for want, got in zip(cells(printed[0]), cells(fresh), strict=True):
        try:
            same = abs(float(want) - float(got)) <= 1e-3 * abs(float(want)) + 1e-12
        except ValueError:
            same = want == got
        assert same, f"README's row\n{printed[0]}\nbut examples/rotorpy_flights.py flies\n{fresh}"


def test_generated_text_names_its_documents():
    """What generated/ and the verifier's notes cite is a document by its path (and a section by a
    heading of it), never a bare "README"."""
    texts = {p: p.read_text() for p in sorted((ROOT / "generated").rglob("*")) if p.suffix in (".c", ".h")}
    texts[ROOT / "VERIFICATION.json"] = " ".join(e["note"] for e in json.loads(
        (ROOT / "VERIFICATION.json").read_text())["entries"])
    bad = []
    for where, text in texts.items():
        text = re.sub(r"\s*\n\s*\*\s*", " ", text)             # C comments: one line
        for m in re.finditer(r"([\w./-]*README[\w.]*)(?:, [\"']([^\"']+)[\"'])?", text):
            path, section = m.group(1), m.group(2)
            doc = ROOT / path
            if "/" not in path or not path.endswith("README.md") or not doc.is_file():
                bad.append(f"{where.name}: {m.group(0)!r} names no document")
            elif section and not any(line.startswith("#") and section in line or f"**{section}" in line
                                     for line in doc.read_text().splitlines()):
                bad.append(f"{where.name}: {m.group(0)!r}: no heading {section!r} in {path}")
    assert not bad, "\n".join(bad)


def test_parameter_vector_quoted_in_model_readme():
    """The layout table of tpv_sym/model/README.md lists the controller's par as layout.py has it."""
    from tpv_sym.layout import CONTROLLER_PARAMS
    text = (ROOT / "tpv_sym" / "model" / "README.md").read_text()
    assert f"| controller `par` ({len(CONTROLLER_PARAMS)}) | `{', '.join(CONTROLLER_PARAMS)}` " in text


def test_every_module_is_named_in_its_rooms_readme():
    """A room's README says what each of its modules is for: every .py, .c and .h file of the
    room (but __init__.py, the vendored FMI headers and the presets) is named in it."""
    missing = []
    for room in ROOMS:
        folder = ROOT / "tpv_sym" / room
        text = (folder / "README.md").read_text()
        for f in sorted(folder.rglob("*")):
            rel = f.relative_to(folder)
            if (f.suffix not in (".py", ".c", ".h") or f.name == "__init__.py" or "__pycache__" in rel.parts
                    or rel.parts[:2] == ("c", "fmi2")):
                continue
            if f"`{rel}`" not in text and f"`{f.name}`" not in text:
                missing.append(f"tpv_sym/{room}/{rel}")
    assert missing == [], f"modules their room's README does not name: {missing}"
