"""The package's shape (ARCHITECTURE.md), read from the source with ``ast``: every module
sits in a registered room of a layer, imports point to its own room or down a layer
(never up or across), there is no import cycle, imports inside functions are only of
optional heavy packages, every public module declares ``__all__``, every old import
path warns once and forwards, every subcommand module has add_parser/run."""
from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "tpv_sym"

# room -> layer.  A room is a top-level module or subpackage of tpv_sym.  A new module
# inside a room needs nothing; a new room must be added here (and to ARCHITECTURE.md).
ROOMS = {
    "errors": 0, "checks": 0, "files": 0, "interrupt": 0, "progress": 0, "layout": 0, "failures": 0,
    "model": 1,
    "params": 2, "scenario": 2,
    "build": 3, "codegen": 3, "fmu": 3,
    "sim": 4, "flight": 4, "verify": 4, "plots": 4,
    "studies": 5, "integrations": 5,
    "cli": 6, "__main__": 6, "": 6,          # "": tpv_sym/__init__.py, the public API
}
# Imports across rooms of one layer that the design allows (importer room, imported room).
ACROSS = {
    ("plots", "sim"),                         # figures from simulation results
    ("codegen", "build"), ("fmu", "build"), ("fmu", "codegen"),   # generate -> compile
    ("scenario", "params"),
    ("cli", ""), ("__main__", "cli"),         # the version string; python -m tpv_sym
}
# L0 leaves may import each other (no cycle, checked below).
LEAVES = {room for room, layer in ROOMS.items() if layer == 0}
# Packages (and tpv_sym modules built on one) that may be imported inside a function, so
# that tpv_sym works without them or starts without paying for them.
LAZY = {"optuna", "dask", "distributed", "rotorpy", "mpmath", "flint", "matplotlib", "fmpy", "crazyflow",
        "scipy", "jax", "diffrax", "tpv_sym.plots", "tpv_sym.verify.interval", "tpv_sym.integrations.rotorpy",
        "tpv_sym.cli.app"}       # the console script's subcommands, imported after its signal handling is in place


def _name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(rel[:-1] if rel[-1] == "__init__" else rel)


MODULES = {_name(p): p for p in sorted(ROOT.rglob("*.py"))}
MODULES.pop("tpv_sym._moved")
# the old import paths (tpv_sym/_moved.py: one import hook, no files)
SHIMS = sorted(f"tpv_sym.{old}" for old in ast.literal_eval(
    next(n.value for n in ast.parse((ROOT / "_moved.py").read_text()).body
         if isinstance(n, ast.Assign) and n.targets[0].id == "MOVED")))


def room(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _resolve(module: str, path: Path, node) -> list[str]:
    """The tpv_sym modules (or external top-level packages) an import statement names."""
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        base = node.module or ""
        if node.level:
            pkg = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
            pkg = pkg[:len(pkg) - node.level + 1]
            base = ".".join(pkg + ([node.module] if node.module else []))
        names = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES or f"{base}.{a.name}" in SHIMS else base
                 for a in node.names]
    out = []
    for n in names:
        if n.split(".")[0] != "tpv_sym":
            out.append(n.split(".")[0])
            continue
        while n not in MODULES and n not in SHIMS and "." in n:
            n = n.rsplit(".", 1)[0]
        out.append(n)
    return out


def _imports():
    """(importer, imported, inside a function, line) for every import statement."""
    for module, path in MODULES.items():
        tree = ast.parse(path.read_text())
        local = set()
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                local.update(id(n) for n in ast.walk(fn) if isinstance(n, (ast.Import, ast.ImportFrom)))
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for target in _resolve(module, path, node):
                    if target != module:
                        yield module, target, id(node) in local, node.lineno


IMPORTS = list(_imports())


def test_every_module_is_in_a_registered_room():
    unknown = sorted(m for m in MODULES if room(m) not in ROOMS)
    assert not unknown, (f"{unknown}: not in a registered room; add the room with its layer to ROOMS in "
                         f"tests/test_architecture.py (and to ARCHITECTURE.md), or move the module into a room")


def test_imports_point_down_or_within_the_room():
    bad = []
    for a, b, _, line in IMPORTS:
        if not b.startswith("tpv_sym"):
            continue
        if b in SHIMS:
            bad.append(f"{MODULES[a].relative_to(ROOT.parent)}:{line} imports the old path {b}")
            continue
        ra, rb = room(a), room(b)
        if ra == rb or ROOMS[rb] < ROOMS[ra] or (ra, rb) in ACROSS or (ra in LEAVES and rb in LEAVES):
            continue
        if a.startswith(b + ".") and MODULES[b].name == "__init__.py":
            continue
        kind = "up" if ROOMS[rb] > ROOMS[ra] else "across"
        bad.append(f"{MODULES[a].relative_to(ROOT.parent)}:{line} {a} (L{ROOMS[ra]}) imports {b} "
                   f"(L{ROOMS[rb]}): {kind}")
    assert not bad, "\n".join(bad)


def test_no_import_cycle():
    edges = {m: set() for m in MODULES}
    for a, b, _, _ in IMPORTS:
        # a package's __init__ re-exporting its own children is not a cycle of design
        if b in MODULES and not (b.startswith(a + ".") and MODULES[a].name == "__init__.py"):
            edges[a].add(b)
    index, low, stack, on, cycles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))
    for m in sorted(edges):
        if m not in index:
            visit(m)
    assert not cycles, cycles


def test_function_level_imports_only_of_optional_heavy_packages():
    bad = [f"{MODULES[a].relative_to(ROOT.parent)}:{line} imports {b} inside a function"
           for a, b, local, line in IMPORTS
           if local and b not in LAZY and not any(b.startswith(x + ".") for x in LAZY)]
    assert not bad, ("\n".join(bad) + "\nimport at module level; only the optional heavy packages of LAZY "
                     "(tests/test_architecture.py) may be imported inside a function")


def test_every_public_module_declares_all():
    missing = [m for m in MODULES if not any(p.startswith("_") for p in m.split(".")[1:])
               and m != "tpv_sym.__main__" and "__all__" not in MODULES[m].read_text()]
    assert not missing, f"{missing}: declare __all__ (the module's public names)"


def test_every_old_path_warns_once_and_forwards():
    code = """
import importlib, json, sys, warnings
out = {}
for old in sys.argv[1:]:
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        mod = importlib.import_module(old)
    target = importlib.import_module(mod.__dict__["_target"])
    names = [n for n in getattr(target, "__all__", dir(target)) if not n.startswith("_")]
    forwards = all(getattr(mod, n) is getattr(target, n) for n in names)
    out[old] = [sum(issubclass(x.category, DeprecationWarning) and old in str(x.message) for x in w), forwards]
import tpv_sym.simulate as s
out["callable"] = callable(s) and s(t_final=0.05).status in ("converged", "not_converged")
print(json.dumps(out))
"""
    res = subprocess.run([sys.executable, "-c", code, *SHIMS], capture_output=True, text=True, timeout=300,
                         cwd=ROOT.parent)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out.pop("callable") is True
    bad = {old: v for old, v in out.items() if v != [1, True]}
    assert not bad, f"old path -> [DeprecationWarnings, forwards]: {bad}"
    assert len(out) == len(SHIMS) >= 20


def test_every_subcommand_module_has_add_parser_and_run():
    import inspect

    from tpv_sym.cli import app
    files = {p.stem for p in (ROOT / "cli").glob("*.py")} - {"__init__", "app", "common"}
    assert files == {m.__name__.rsplit(".", 1)[1] for m in app.COMMANDS}, \
        "every module of tpv_sym/cli/ but app and common is a subcommand listed in app.COMMANDS"
    for m in app.COMMANDS:
        assert list(inspect.signature(m.add_parser).parameters) == ["sub"], m.__name__
        assert list(inspect.signature(m.run).parameters) == ["args"], m.__name__
    parser = app.build_parser()
    subs = parser._subparsers._group_actions[0].choices
    assert len(subs) == len(app.COMMANDS)
    for name, p in subs.items():
        assert p.get_default("func").__module__.startswith("tpv_sym.cli."), name


def test_the_test_sees_the_package():
    """Guards the guards: the import reader finds the edges it should."""
    edges = {(a, b) for a, b, _, _ in IMPORTS}
    assert ("tpv_sym.sim.run", "tpv_sym.params.core") in edges
    assert ("tpv_sym.cli.app", "tpv_sym.interrupt") in edges
    assert len(MODULES) > 60 and len(IMPORTS) > 150


def test_one_build_path():
    """Every compiled artefact goes through build.compiled.build (generate -> compile ->
    checksummed cache -> load): no other room calls the cache or the loader itself."""
    bad = []
    for module, path in MODULES.items():
        if room(module) == "build":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call):
                fn = node.func
                name = fn.attr if isinstance(fn, ast.Attribute) else getattr(fn, "id", "")
                if name in ("load_library", "cached_library", "compile_c"):
                    bad.append(f"{path.relative_to(ROOT.parent)}:{node.lineno} calls {name}")
    assert not bad, "\n".join(bad) + "\nuse tpv_sym.build.compiled.build(stem, write, flags, loader, entry)"
