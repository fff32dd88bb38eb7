"""The layering of docs/architecture.md, read from the source: every import (function-local ones
included) looks down or sideways, never up, and no two modules import each other in a loop."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# Lowest first. cad_layer (the runtime) sits below all of them and never imports cad_train.
FLOORS = ["common", "data", "sim", "methods", "training", "evaluation", "nav", "label", "reports", "cli"]


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path, modules: set[str] = frozenset()) -> set[str]:
    """Every `import x` / `from x import y` of the file, wherever it sits: x.y where that is a module
    of `modules`, else x."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                found.add(sub if sub in modules else node.module)
    return found


def source_files(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def floor_of(module: str) -> int:
    """cad_train.<floor>.…; the package's own __init__ and __main__ sit on top."""
    parts = module.split(".")
    if parts[0] == "cad_layer":
        return -1
    return FLOORS.index(parts[1]) if len(parts) > 1 and parts[1] in FLOORS else len(FLOORS)


NATIVE_MODULES = {"cad_layer._native", "cad_train.sim._raycast"}  # built by CMake, no .py source


def known_modules() -> set[str]:
    return {module_name(p) for pkg in ("cad_layer", "cad_train") for p in source_files(pkg)} | NATIVE_MODULES


def resolve(name: str, modules: set[str]) -> str | None:
    """The project module `name` refers to (a module, or a name inside one), None outside the project."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def project_graph() -> dict[str, set[str]]:
    modules = known_modules()
    graph = {}
    for pkg in ("cad_layer", "cad_train"):
        for path in source_files(pkg):
            me = module_name(path)
            graph[me] = {t for n in imported_modules(path, modules) if (t := resolve(n, modules)) and t != me}
    return graph


def test_every_module_sits_on_a_known_floor():
    stray = [p for p in source_files("cad_train") if floor_of(module_name(p)) == len(FLOORS)]
    assert {module_name(p) for p in stray} == {"cad_train", "cad_train.__main__"}


def test_imports_only_look_down():
    upward = [
        f"{me} (floor {floor_of(me)}) imports {target} (floor {floor_of(target)})"
        for me, targets in project_graph().items()
        for target in targets
        if floor_of(target) > floor_of(me)
    ]
    assert not upward, "\n".join(upward)


def test_no_import_loops():
    graph, state, loops = project_graph(), {}, []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = "open"
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                loops.append(" -> ".join([*stack[stack.index(nxt) :], nxt]))
            elif nxt not in state:
                visit(nxt, [*stack, nxt])
        state[node] = "done"

    for start in sorted(graph):
        if start not in state:
            visit(start, [start])
    # cad_train/__init__ re-exports nothing from its floors, so no package __init__ closes a loop
    assert not loops, "\n".join(loops)


@pytest.mark.parametrize("folder", ["cad_layer", "cad_train", "benchmarks", "tools"])
def test_shipped_and_benchmark_code_does_not_import_the_tests(folder):
    offenders = [str(p.relative_to(ROOT)) for p in source_files(folder) if any(
        n == "tests" or n.startswith("tests.") for n in imported_modules(p))]  # fmt: skip
    assert not offenders


def test_the_checker_sees_an_upward_import(tmp_path):
    """The rule is not vacuous: a data module importing the trainer is flagged."""
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from cad_train.training.fit import fit\n")
    modules = known_modules()
    targets = {resolve(n, modules) for n in imported_modules(bad, modules)} - {None}
    assert targets == {"cad_train.training.fit"}
    assert floor_of("cad_train.training.fit") > floor_of("cad_train.data.kitti")
