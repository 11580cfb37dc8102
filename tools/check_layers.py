"""Check the package's layer rules: no import cycles at runtime, OCP/cadquery only in the kernel.

Every ``import`` statement of every module counts, including those inside functions (lazy
imports run at runtime too); imports under ``if TYPE_CHECKING:`` do not. The layers, lowest
first (a module may import from its own layer and the ones below):

    base      errors, tolerance, diagnostics, palette, _typing, _files, _console, _workers, _report, _jit
    geometry  geometry/*          (numpy, scipy, geomdl; never OCP)
    kernel    kernel/*            (the only place that imports OCP or cadquery)
    solver    solver/*            (numpy; the kernel only for the rare nesting check)
    stages    stages/*
    top       hull, scene, render, cli, testing, __init__, __main__, planar/*, curves

Usage: ``python tools/check_layers.py`` prints the violations and exits 1 if there are any.
"""
from __future__ import annotations

import ast
import sys
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parents[1] / "concavehull_nurbs"
PACKAGE = "concavehull_nurbs"
OCCT = ("OCP", "cadquery", "OCC")
LAYERS = ["base", "geometry", "kernel", "solver", "stages", "top"]
BASE = {"errors", "tolerance", "diagnostics", "palette", "_typing", "_files", "_console", "_workers", "_report", "_jit"}
#: the documented exceptions: (importing module, imported module) pairs allowed to climb the
#: layers, each a lazy import inside one function. They are left out of the cycle check too
#: (a function-level import runs after both modules are initialised).
#: - ``ClosedSurface.shape`` hands a surface to cadquery; a surface of the geometry core cannot
#:   build its OCCT solid itself, so the property imports the kernel's converter when called.
ALLOWED = {("geometry.surface", "kernel.native")}


def layer_of(module: str) -> str:
    """The layer of a dotted module name inside the package (without the package prefix)."""
    head = module.split(".")[0]
    if head in BASE:
        return "base"
    if head in ("geometry", "kernel", "solver", "stages"):
        return head
    return "top"


def _module_name(path: Path, root: Path = ROOT) -> str:
    rel = path.relative_to(root).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def runtime_imports(path: Path, root: Path = ROOT) -> list[tuple[str, int]]:
    """``(absolute module, line)`` of every runtime import in a module of the package."""
    tree = ast.parse(path.read_text(), filename=str(path))
    me = _module_name(path, root)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out: list[tuple[str, int]] = []

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child):
                for sub in child.orelse:
                    visit(sub)
                continue
            if isinstance(child, ast.Import):
                out.extend((a.name, child.lineno) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".") if package else []
                    base = base[: len(base) - (child.level - 1)] if child.level > 1 else base
                    target = ".".join([p for p in base if p] + ([child.module] if child.module else []))
                    names = [target] if child.module else []
                    if not child.module:  # from . import x, y: submodules
                        names = [".".join([p for p in base if p] + [a.name]) for a in child.names]
                    else:  # from .m import x: x may be a submodule of m
                        names += [f"{target}.{a.name}" for a in child.names]
                    out.extend((f"{PACKAGE}.{n}" if n else PACKAGE, child.lineno) for n in names)
                else:
                    out.append((child.module or "", child.lineno))
            visit(child)

    visit(tree)
    return out


def check(root: Path = ROOT) -> list[str]:
    """All violations of the layer rules, as messages (empty when the rules hold)."""
    files = sorted(root.rglob("*.py"))
    modules = {_module_name(f, root): f for f in files}
    graph = nx.DiGraph()
    problems: list[str] = []
    for name, path in modules.items():
        graph.add_node(name)
        for target, line in runtime_imports(path, root):
            where = f"{path.relative_to(root.parent)}:{line}"
            top = target.split(".")[0]
            if top in OCCT and layer_of(name) != "kernel":
                problems.append(f"{where}: imports {target} outside the kernel")
            if not target.startswith(PACKAGE + ".") and target != PACKAGE:
                continue
            inner = target[len(PACKAGE) + 1 :] if target != PACKAGE else ""
            if inner not in modules:
                continue  # a name imported from a module, not a submodule
            if (name, inner) in ALLOWED:
                continue
            graph.add_edge(name, inner, where=where)
            if name and inner and LAYERS.index(layer_of(inner)) > LAYERS.index(layer_of(name)):
                problems.append(f"{where}: {layer_of(name)} module {name} imports {layer_of(inner)} module {inner}")
    # package __init__ files import their children: not a cycle worth reporting (Python
    # initialises the package first); cycles between modules are
    inits = {n for n, p in modules.items() if p.name == "__init__.py"}
    sub = graph.subgraph(n for n in graph if n not in inits)
    for cycle in nx.simple_cycles(sub):
        edges = [graph.edges[a, b]["where"] for a, b in zip(cycle, cycle[1:] + cycle[:1])]
        problems.append("import cycle: " + " -> ".join(cycle + cycle[:1]) + f" ({'; '.join(edges)})")
    return problems


def main() -> int:
    problems = check()
    for p in problems:
        print(p)
    if not problems:
        print(f"layers ok: {len(list(ROOT.rglob('*.py')))} modules, no cycles, OCP only in the kernel")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
