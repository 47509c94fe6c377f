"""The package's import graph, read from the source (ast), function-level imports included: no module imports
one that imports it back, however far round, and no folder imports one above it (docs/design.md's table)."""

from __future__ import annotations

import ast
from pathlib import Path
from harness import REPO

PACKAGE = REPO / "wc_vibration"


def _module(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _type_only(tree: ast.AST) -> set[int]:
    """Line numbers of imports under ``if TYPE_CHECKING:`` (never run)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", getattr(node.test, "attr", "")) == "TYPE_CHECKING":
            out |= {n.lineno for child in node.body for n in ast.walk(child)}
    return out


def graph() -> dict[str, set[str]]:
    """module -> the package's modules it imports (anywhere in it)."""
    files = {(_module(p)): p for p in PACKAGE.rglob("*.py")}
    edges: dict[str, set[str]] = {m: set() for m in files}
    for name, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        skip = _type_only(tree)
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in ast.walk(tree):
            if getattr(node, "lineno", None) in skip:
                continue
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
                UNRESOLVED.extend(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}: import {t}" for t in targets
                                  if t.startswith("wc_vibration") and t not in files)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                    base = ".".join(anchor + ([base] if base else []))
                if base.startswith("wc_vibration") and base not in files:
                    UNRESOLVED.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}: from {base}")
                # `from . import x` imports the submodule x (its package is loaded already, being its parent)
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in files else base for a in node.names]
            for target in targets:
                while target and target not in files:  # a name inside a module: the module
                    target = target.rsplit(".", 1)[0] if "." in target else ""
                if target and target != name and target.startswith("wc_vibration"):
                    edges[name].add(target)
    return edges


#: Imports of the package's own modules that name none (a relative import gone stale when a module moved):
#: filled by :func:`graph`.
UNRESOLVED: list[str] = []


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected groups of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                out.append(sorted(group))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


#: Each folder's layer (the first name under wc_vibration/; a top-level module by its name): a module imports its
#: own layer and lower ones only. Data flows down: faces -> nodes -> report, plots -> offline -> recordings ->
#: bags -> core. The package root (its version) and exits.py (exit codes, the one-line parser) are leaves.
LAYERS = {"wc_vibration": 0, "exits": 0, "core": 0, "bags": 1, "recordings": 2, "offline": 3, "plots": 4,
          "report": 4, "nodes": 5, "cli": 6, "console": 6, "demo": 6}
#: Inside recordings: the formats above what they share (spec, probe, table, text, units, pipeline ...), the
#: reader (read(): source, and the package's face) above the formats.
RECORDINGS = {"formats": 1, "source": 2}


def layer(module: str) -> tuple[int, int]:
    """(folder layer, layer inside recordings) of a module of the package."""
    parts = module.split(".")
    if len(parts) == 1:
        return LAYERS["wc_vibration"], 0
    inner = 0
    if parts[1] == "recordings":
        inner = RECORDINGS.get(parts[2], 0) if len(parts) > 2 else RECORDINGS["source"]
    return LAYERS[parts[1]], inner


def upward(edges: dict[str, set[str]]) -> list[tuple[str, str]]:
    """The imports of a module from a higher layer than its own."""
    return sorted((a, b) for a, targets in edges.items() for b in targets if layer(b) > layer(a))


def test_every_import_of_the_package_names_one_of_its_modules():
    UNRESOLVED.clear()
    graph()
    assert not UNRESOLVED, UNRESOLVED


def test_every_folder_has_a_layer():
    assert {m.split(".")[1] for m in graph() if "." in m} <= set(LAYERS)


def test_no_module_imports_one_above_it():
    found = upward(graph())
    assert not found, found


def test_the_layer_check_finds_an_upward_import():
    assert upward({"wc_vibration.core.model": {"wc_vibration.nodes.vibration.node"},
                   "wc_vibration.recordings.spec": {"wc_vibration.recordings.formats.bag"},
                   "wc_vibration.cli.model": {"wc_vibration.core.model"}}) == [
        ("wc_vibration.core.model", "wc_vibration.nodes.vibration.node"),
        ("wc_vibration.recordings.spec", "wc_vibration.recordings.formats.bag")]


def test_no_import_cycles():
    found = cycles(graph())
    assert not found, found


def test_the_cycle_finder_finds_one():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
