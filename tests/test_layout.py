"""The package's layers: every import (deferred ones inside functions included) points to the
same layer or a lower one, and there is no import cycle."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "bipedmj"
#: layer of each module or subpackage, bottom up (a dotted key overrides its package's)
LAYERS = {
    "errors": 0, "params": 0, "_numba_cache": 0, "_inner": 0, "engines": 0, "_static": 0, "slots": 0,
    "files": 0,
    "laws": 1, "roots": 1,
    "section": 2, "convergence": 2,
    # the engines' leg-generic kernels, below the legs that specialise them
    "reference": 3, "engine": 3,
    "legs": 4,
    # what reads the registry of legs: the engines' maps and models
    "reference.map": 5, "engine.map": 5, "engine.model": 5, "maps": 5,
    "analysis": 6, "runner": 6,
    "sweep": 7, "figures": 7, "trajectory": 7, "baseline": 7,
    "render": 8, "reproduce": 8, "tune": 8,
    "cli": 9,
}
#: a package's __init__ whose layer differs from its modules' (it re-exports the map)
INITS = {"reference": 5, "engine": 5}


def _modules() -> dict[str, Path]:
    out = {}
    for p in PACKAGE.rglob("*.py"):
        rel = p.relative_to(PACKAGE).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(["bipedmj", *parts])] = p
    return out


def _imports(name: str, path: Path, modules) -> set[str]:
    """Package modules imported anywhere in the file (resolved to the longest known name)."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")
                up = up[:len(up) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            # "from pkg import sub" imports the submodule; "from mod import name" the module
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base
                       for a in node.names]
        for t in targets:
            while t and t not in modules:
                t = t.rpartition(".")[0]
            # a module's own parent packages are initialised before it: not a dependency
            if t and t != name and not name.startswith(t + "."):
                found.add(t)
    return found


def _layer(name: str) -> int | None:
    parts = name.split(".")[1:]
    if len(parts) == 1 and parts[0] in INITS and (PACKAGE / parts[0]).is_dir():
        return INITS[parts[0]]
    for k in range(len(parts), 0, -1):
        if ".".join(parts[:k]) in LAYERS:
            return LAYERS[".".join(parts[:k])]
    return None


def test_every_module_has_a_layer():
    missing = [n for n in _modules() if n != "bipedmj" and n != "bipedmj.__main__"
               and _layer(n) is None]
    assert not missing, f"add these to LAYERS: {missing}"


def test_imports_point_down():
    modules = _modules()
    wrong = []
    for name, path in modules.items():
        here = _layer(name)
        if here is None:
            continue
        for dep in _imports(name, path, modules):
            there = _layer(dep)
            if there is not None and there > here:
                wrong.append(f"{name} (layer {here}) imports {dep} (layer {there})")
    assert not wrong, "\n".join(wrong)


def test_no_import_cycle():
    modules = _modules()
    graph = {n: _imports(n, p, modules) for n, p in modules.items()}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for d in graph.get(n, ()):
            if state.get(d) == 1:
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(d):] + [d]))
            if d not in state:
                visit(d)
        stack.pop()
        state[n] = 2

    for n in graph:
        if n not in state:
            visit(n)


def test_every_package_is_installed():
    """pyproject.toml lists the packages explicitly (for the models/ mapping): none missing."""
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11

    listed = set(tomllib.loads((PACKAGE.parent / "pyproject.toml").read_text())
                 ["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(PACKAGE.parent).parts)
             for p in PACKAGE.rglob("__init__.py")} | {"bipedmj.models"}
    assert listed == found
