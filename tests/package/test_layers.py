"""The import graph: layers point one way and nothing imports in a circle (docs/architecture.md section 2).

Every ``import`` statement counts, those inside functions included, so that a lazy import cannot
hide a cycle. ``lint-imports`` (import-linter, run by ``.ci/run``) checks the same layer contract
from ``pyproject.toml``; this test keeps it true under plain ``pytest`` too.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "cosim"
#: Layers from the top; a module may import only from its own layer or from those below it.
LAYERS = (("app",), ("coupling",), ("planning", "flight"), ("physics",))
#: Third-party packages that only the flight layer may import.
FLIGHT_ONLY = {"jsbsim", "control"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _imports(name: str, path: Path) -> set[str]:
    """Every module named by an import statement anywhere in the file."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            found.add(module)
            found.update(f"{module}.{alias.name}" for alias in node.names)
    return found


MODULES = _modules()
GRAPH = {
    name: {t for t in _imports(name, path) if t in MODULES and t != name} for name, path in MODULES.items()
}


def _layer(module: str) -> int | None:
    parts = module.split(".")
    if len(parts) < 2:
        return None
    for rank, names in enumerate(LAYERS):
        if parts[1] in names:
            return rank
    return None


def test_the_layers_exist_and_hold_the_package():
    tops = {name.split(".")[1] for name in MODULES if name.count(".") >= 1}
    assert {n for layer in LAYERS for n in layer} <= tops
    # outside the layers only the package root and the shared exceptions
    assert tops - {n for layer in LAYERS for n in layer} == {"errors"}


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_module_imports_a_higher_layer_or_a_sibling_layer(module):
    own = _layer(module)
    if own is None:
        return
    for target in GRAPH[module]:
        other = _layer(target)
        if other is None:
            continue
        assert other >= own, f"{module} imports {target}, a higher layer"
        if other == own and module.split(".")[1] != target.split(".")[1]:
            pytest.fail(f"{module} imports {target}: planning and flight are independent")


def test_no_import_cycle_lazy_imports_included():
    # Edges to a module's own package (its __init__) or its own submodules are package plumbing.
    def edges(module: str) -> set[str]:
        return {t for t in GRAPH[module] if not module.startswith(t + ".") and not t.startswith(module + ".")}

    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(edges(node)):
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt) :] + [nxt])
            elif nxt not in state:
                visit(nxt, stack + [nxt])
        state[node] = 2

    for module in sorted(MODULES):
        if module not in state:
            visit(module, [module])
    assert not cycles, " ; ".join(" -> ".join(c) for c in cycles[:5])


def test_jsbsim_and_python_control_are_imported_by_the_flight_layer_only():
    for module, path in MODULES.items():
        external = {t.split(".")[0] for t in _imports(module, path)} & FLIGHT_ONLY
        if external:
            assert module.startswith("cosim.flight."), f"{module} imports {sorted(external)}"


def test_physics_knows_nothing_of_scenarios_jsbsim_or_control():
    for module, path in MODULES.items():
        if module.startswith("cosim.physics"):
            names = _imports(module, path)
            assert not any(n.startswith(("cosim.app", "jsbsim", "control")) for n in names), module
