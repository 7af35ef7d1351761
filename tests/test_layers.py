"""The layer rule of docs/architecture.md: imports only go down, and never in a circle."""

from __future__ import annotations

import ast
from pathlib import Path

import fusionodom

ROOT = Path(fusionodom.__file__).parent

#: Bottom to top, as drawn in docs/architecture.md.
LAYERS = (
    ("errors", "geometry"),
    ("core", "registry", "metrics"),
    ("radar",),
    ("io", "fusers"),
    ("sim", "estimators"),
    ("pipeline", "train"),
    ("viz",),
    ("benchmark",),
    ("cli", "envs"),
)
LEVEL = {pkg: i for i, layer in enumerate(LAYERS) for pkg in layer}


def _imports() -> dict[str, set[str]]:
    """Top-level package → the other fusionodom packages it imports (function-level too)."""
    out: dict[str, set[str]] = {}
    for f in ROOT.rglob("*.py"):
        rel = f.relative_to(ROOT).parts
        if rel[0] in ("__init__.py", "__main__.py"):  # the package itself: above all
            continue
        me = rel[0].removesuffix(".py")
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            for n in names:
                parts = n.split(".")
                if parts[0] == "fusionodom" and len(parts) > 1 and parts[1] != me:
                    out.setdefault(me, set()).add(parts[1])
    return out


def test_every_package_has_a_layer():
    packages = {p.name for p in ROOT.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    packages |= {p.stem for p in ROOT.glob("*.py") if not p.stem.startswith("__")}
    assert packages <= set(LEVEL), f"add {sorted(packages - set(LEVEL))} to LAYERS and the doc"


def test_imports_only_go_down_or_sideways():
    up = [
        f"{a} (layer {LEVEL[a]}) imports {b} (layer {LEVEL[b]})"
        for a, deps in _imports().items()
        for b in deps
        if LEVEL[b] > LEVEL[a]
    ]
    assert not up, up


def test_no_import_cycles_between_packages():
    graph = _imports()
    seen: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(node: str, path: list[str]) -> None:
        seen[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if seen.get(nxt) == 1:
                raise AssertionError(" -> ".join([*path, node, nxt]))
            if nxt not in seen:
                visit(nxt, [*path, node])
        seen[node] = 2

    for pkg in sorted(graph):
        if pkg not in seen:
            visit(pkg, [])
