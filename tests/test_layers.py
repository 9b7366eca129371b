"""The package's modules form layers: no module imports, directly or through others, one that
imports it back, whether at the top or deferred inside a function (annotations under
``TYPE_CHECKING`` excepted: they never run)."""

from __future__ import annotations

import ast
from pathlib import Path

import uavpso_rs

PACKAGE = Path(uavpso_rs.__file__).parent


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(n) for n in ast.walk(node)}
    out = set()
    for node in ast.walk(tree):
        if id(node) in skip or not isinstance(node, ast.ImportFrom) or node.level != 1:
            continue
        if node.module:
            out.add(node.module.split(".")[0])
        else:
            out |= {alias.name for alias in node.names}
    return out - {"_core"}


def graph() -> dict[str, set[str]]:
    modules = {p.stem for p in PACKAGE.glob("*.py")} - {"__init__"}
    return {m: _imports(PACKAGE / f"{m}.py") & modules for m in modules}


def test_no_import_circles():
    g = graph()
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        path.append(m)
        for n in sorted(g[m]):
            assert state.get(n) != 1, f"import circle: {' -> '.join([*path[path.index(n) :], n])}"
            if n not in state:
                visit(n)
        path.pop()
        state[m] = 2

    for m in sorted(g):
        if m not in state:
            visit(m)


def test_the_scenario_model_sits_below_what_uses_it():
    g = graph()
    assert not g["scenario"] & {"catalogue", "terrain", "reference", "export", "planner", "realtime"}
    assert not g["threats"] & {"scenario", "scenario_file", "geojson"}


def _rust_graph() -> dict[str, set[str]]:
    import re

    root = PACKAGE.parent.parent / "rust"
    files = {p.stem: p.read_text() for p in root.glob("*.rs") if p.stem != "lib"}
    graph = {}
    for name, src in files.items():
        body = src.split("#[cfg(test)]\nmod tests")[0]  # unit tests may use anything
        graph[name] = set(re.findall(r"crate::(\w+)", body)) & set(files) - {name}
    return graph


def test_no_module_circles_in_the_rust_crate():
    g = _rust_graph()
    assert g, "the crate's sources were not found"
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for n in sorted(g[m]):
            assert state.get(n) != 1, f"module circle: {' -> '.join([*path[path.index(n) :], m, n])}"
            if n not in state:
                visit(n, [*path, m])
        state[m] = 2

    for m in sorted(g):
        if m not in state:
            visit(m, [])
    # The layers the renovation set: the index knows discs, the swarm knows no variant.
    assert "world" not in g["index"] and "immune" not in g["swarm"] and "algorithm" not in g["swarm"]
