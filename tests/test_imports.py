"""The house's layers: no upward import and no import cycle, function-level imports included.

The layers, lowest first: ``suspension`` (physics and measures), ``envs`` (Gymnasium),
``controllers``, ``benchmarks``. Every ``import`` and ``from ... import`` in every module
is read from its source (an import inside a function counts as much as one at the top):
a module may import its own layer and those below it, and the graph of project modules
must have no cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("suspension", "envs", "controllers", "benchmarks")


def modules() -> dict[str, Path]:
    out = {}
    for pkg in LAYERS:
        for p in (ROOT / pkg).rglob("*.py"):
            parts = p.relative_to(ROOT).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    return out


def imports(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The project modules that module ``name`` imports anywhere in its source."""

    def owner(target: str) -> str | None:  # the module a dotted name lives in
        while target and target not in known:
            target = target.rpartition(".")[0]
        return target or None

    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {m for a in node.names if (m := owner(a.name))}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            for a in node.names:  # ``from pkg import submodule`` depends on the submodule
                m = owner(f"{base}.{a.name}") if f"{base}.{a.name}" in known else owner(base)
                if m:
                    out.add(m)
    out.discard(name)
    return out


def graph() -> dict[str, set[str]]:
    known = modules()
    return {name: imports(name, path, known) for name, path in known.items()}


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(g[v]):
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
                out.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def test_the_import_graph_is_read_from_every_module():
    g = graph()
    assert len(g) > 100
    # a function-level import is seen (ride_comfort imports the design choice inside one)
    assert "controllers.design_choice" in g["benchmarks.ride_comfort"]
    assert "suspension._artefacts" in g["suspension._kernel_cache"]


def test_no_module_imports_a_layer_above_its_own():
    layer = {p: i for i, p in enumerate(LAYERS)}
    up = [(m, d) for m, deps in graph().items() for d in deps
          if layer[d.split(".")[0]] > layer[m.split(".")[0]]]  # fmt: skip
    assert up == []


def test_no_import_cycle():
    assert cycles(graph()) == []


def test_the_cycle_finder_finds_one():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
