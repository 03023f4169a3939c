"""The house's structure (src/ARCHITECTURE.md): no import circle, and no import up a layer.

Imports are read from the source text (ast), module by module: `import a.b`, `from a.b import c`
(c a module or a name in a.b) and relative imports, resolved against the packages under src/.
A package's `__init__` that imports its own modules to register them is the one allowed way in;
a module never imports its package's `__init__` back.
"""

import ast
from pathlib import Path

from support import ROOT

SRC = ROOT / "src"
PACKAGES = ("sync_control", "sync_sim", "sync_tools", "sync_bench")


def _modules() -> dict[str, Path]:
    """Every module of our packages by dotted name (a package by its own name, for its __init__)."""
    out = {}
    for package in PACKAGES:
        base = SRC / package
        for path in (base / package).rglob("*.py"):
            parts = list(path.relative_to(base).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """The modules of ours that module `name` imports (the deepest module each import names)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            # `from a import b`: module a.b if there is one, else the name b of module a.
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base for alias in node.names]
        else:
            continue
        for target in targets:
            while target and target not in MODULES:
                target = target.rpartition(".")[0]
            if target and target != name:
                found.add(target)
    return found


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _is_parent(package: str, module: str) -> bool:
    return module.startswith(package + ".")


def test_no_two_modules_import_each_other_directly_or_in_a_loop():
    # A package's __init__ importing its own modules is how registries fill; every other edge counts.
    edges = {name: {t for t in targets if not _is_parent(name, t)} for name, targets in GRAPH.items()}
    index, low, stack, on_stack, circles = {}, {}, [], set(), []

    def visit(v):  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in edges[v]:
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
                circles.append(sorted(component))

    for v in edges:
        if v not in index:
            visit(v)
    assert not circles, circles


def test_a_module_never_imports_its_own_package_init():
    back = [(name, t) for name, targets in GRAPH.items() for t in targets if _is_parent(t, name)]
    assert not back, back


def _importers(prefix: str, external: str) -> list[str]:
    """Modules under `prefix` whose source imports the outside package `external`."""
    out = []
    for name, path in MODULES.items():
        if name == prefix or name.startswith(prefix + "."):
            for node in ast.walk(ast.parse(path.read_text())):
                names = (
                    [a.name for a in node.names]
                    if isinstance(node, ast.Import)
                    else [node.module or ""]
                    if isinstance(node, ast.ImportFrom) and not node.level
                    else []
                )
                if any(n == external or n.startswith(external + ".") for n in names):
                    out.append(name)
                    break
    return out


def test_no_import_runs_up_a_layer():
    rules = {
        # the pure core: numpy, Pinocchio and itself
        "sync_control.core": [
            "rclpy",
            "sync_control.ros",
            "sync_control.nodes",
            "sync_sim",
            "sync_tools",
            "sync_bench",
        ],
        "sync_control.ros": ["sync_control.nodes", "sync_sim", "sync_tools", "sync_bench"],
        "sync_control.nodes": ["sync_sim", "sync_tools", "sync_bench"],
        "sync_sim.plants": ["rclpy", "sync_control.ros", "sync_control.nodes", "sync_sim.nodes", "sync_tools"],
        "sync_sim": ["sync_tools", "sync_bench"],
        "sync_tools": ["sync_bench"],
        "sync_tools.analysis": ["rclpy"],
    }
    found = {
        (prefix, external): _importers(prefix, external)
        for prefix, externals in rules.items()
        for external in externals
        if _importers(prefix, external)
    }
    assert not found, found


def test_the_reader_sees_every_module():
    assert {"sync_control.core.plans.base", "sync_sim.plants.plant_set", "sync_bench.floor"} <= set(MODULES)
    assert "sync_control.core.plans.base" in GRAPH["sync_control.core.plans.line"]
    assert "sync_control.core.fields" in GRAPH["sync_control.core.plans.line"]
