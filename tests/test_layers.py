"""The package's imports run one way: from the command line down to geometry, no cycles.

Every ``import`` in ``src/spherikin`` is read from the syntax tree, at module level and
inside functions alike (a deferred import is still a dependency). Each module belongs to a
layer; a module may import from its own layer or a lower one, never a higher one, and the
graph of imports between modules has no cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "spherikin"

#: Lowest first. The key is the first component below ``spherikin``; ``""`` is the
#: package's ``__init__`` (the public API).
LAYERS: dict[str, int] = {
    "errors": 1, "tolerances": 1, "version": 1, "interrupts": 1,
    "geometry": 2,
    "model": 3,
    "spec": 4, "families": 4, "checks": 4, "assembly": 4,
    "position": 5,
    "kinematics": 6,
    "backends": 7,
    "analysis": 8,
    "sweeps": 9, "workspace": 9, "certify": 9,
    "designs": 10, "design_range": 10, "design_space": 10, "design_dims": 10, "design_opt": 10,
    "plot": 11,
    "cli": 12, "serve": 12,
    "api": 13,
    "": 13,
}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _exists(module: str) -> bool:
    base = SRC.joinpath(*module.split("."))
    return base.with_suffix(".py").exists() or (base / "__init__.py").exists()


def _imports(path: Path) -> set[str]:
    """Modules of spherikin imported anywhere in one file."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                found.add(sub if _exists(sub) else target)
    return {m for m in found if m == "spherikin" or m.startswith("spherikin.")}


def _layer(module: str) -> int:
    key = module.split(".")[1] if "." in module else ""
    assert key in LAYERS, f"module {module} is in no layer: add it to LAYERS"
    return LAYERS[key]


GRAPH = {_module_name(p): _imports(p) for p in sorted(PACKAGE.rglob("*.py"))}


def test_every_module_is_in_a_layer() -> None:
    for module in GRAPH:
        _layer(module)


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_no_upward_import(module: str) -> None:
    upward = sorted(t for t in GRAPH[module] if _layer(t) > _layer(module))
    assert not upward, f"{module} (layer {_layer(module)}) imports higher layers: {upward}"


def test_no_import_cycle() -> None:
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in GRAPH.get(v, ()):
            if w == v:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def test_the_scan_sees_imports() -> None:
    """The scanner itself: it finds deferred imports and resolves relative ones."""
    assert "spherikin.errors" in GRAPH["spherikin.model"]
    assert any(t.startswith("spherikin.position") for t in GRAPH["spherikin.sweeps"] | set().union(
        *(GRAPH[m] for m in GRAPH if m.startswith("spherikin.sweeps"))))


def test_no_module_is_over_600_lines() -> None:
    long = {str(p.relative_to(SRC)): n for p in PACKAGE.rglob("*.py") if (n := len(p.read_text().splitlines())) > 600}
    assert not long, long


def _architecture_rows() -> list[tuple[list[str], list[str]]]:
    import re

    text = (SRC.parent / "docs" / "architecture.md").read_text(encoding="utf-8")
    section = text.split("## Where each concept lives", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 3 or cells[0] in ("concept (the method's name)", "---"):
            continue
        modules = re.findall(r"`([\w/.]+?)(?:\.py)?`", cells[1])
        names = [n.split(".")[-1] for n in re.findall(r"`([\w.]+)`", cells[2]) if not n.startswith("(")]
        rows.append((modules, names))
    return rows


def test_the_architecture_table_names_what_exists() -> None:
    """Every module of docs/architecture.md's concept table exists, and every name it lists
    is defined in one of the row's modules."""
    rows = _architecture_rows()
    assert len(rows) >= 30
    for modules, names in rows:
        defined: set[str] = set()
        for m in modules:
            path = PACKAGE / (m if m.endswith("/") else m + ".py")
            assert path.exists() or (PACKAGE / m).is_dir(), m
            files = sorted((PACKAGE / m).glob("*.py")) if (PACKAGE / m).is_dir() else [path]
            for f in files:
                for node in ast.walk(ast.parse(f.read_text())):
                    if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
                        defined.add(node.name)
                    elif isinstance(node, ast.Assign):
                        defined.update(t.id for t in node.targets if isinstance(t, ast.Name))
                    elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                        defined.add(node.target.id)
        missing = [n for n in names if n not in defined]
        assert not missing, (modules, missing)
