"""No import cycle between the project's modules, counting every import a module makes (at its top
or inside a function), so that none can hide behind a deferred import."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("sim", "workers", "app", "report", "migrations")
GENERATED = {"sim.engines.compiled._kernel"}


def _modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            found[name] = path
    return found


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The project modules `name` imports, relative imports resolved; imports under TYPE_CHECKING
    do not run and do not count."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            targets.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:  # `from . import module` imports the module, `from .a import b` a
                submodule = f"{source}.{alias.name}"
                targets.add(submodule if submodule in modules else source)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text(), filename=str(path)))
    return {target for target in targets if target in modules and target != name}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def connect(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for successor in graph[node]:
            if successor not in index:
                connect(successor)
                low[node] = min(low[node], low[successor])
            elif successor in on_stack:
                low[node] = min(low[node], index[successor])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            connect(node)
    return components


def test_no_module_imports_another_that_imports_it_back():
    modules = {name: path for name, path in _modules().items() if name not in GENERATED}
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    assert sum(map(len, graph.values())) > 100  # the parser saw the project's imports
    assert _cycles(graph) == []


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


# `workers`' rooms, bottom up: a module may import its own room and the rooms below it, never one
# beside it or above it (docs/architecture.md, "workers in rooms").
WORKERS_LEVELS = {
    "workers.errors": 0,
    "workers.settings": 0,
    "workers.versions": 0,
    "workers.spec": 1,
    "workers.tuning": 2,
    "workers.store": 2,
    "workers.runtime": 3,
    "workers.library": 4,
    "workers": 5,  # the package's table of public names
}
# what of sim the spec may import: the numpy-free modules, so that the CLI and the schema stay light
SPEC_MAY_IMPORT_OF_SIM = {"sim", "sim.names", "sim.errors"}


def _room(module: str) -> str:
    """The room of a module of workers: its subpackage, or the top-level module itself."""
    parts = module.split(".")
    return ".".join(parts[:2])


def _upward_imports(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    """(importer, imported) pairs inside workers that import a room beside or above the importer's."""
    found = []
    for importer, imported in graph.items():
        if not importer.startswith("workers"):
            continue
        for target in imported:
            if not target.startswith("workers"):
                continue
            here, there = _room(importer), _room(target)
            if here != there and WORKERS_LEVELS[there] >= WORKERS_LEVELS[here]:
                found.append((importer, target))
    return sorted(found)


def _graph() -> dict[str, set[str]]:
    modules = {name: path for name, path in _modules().items() if name not in GENERATED}
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def test_every_module_of_workers_is_in_a_room():
    assert {_room(name) for name in _modules() if name.startswith("workers")} == set(WORKERS_LEVELS)


def test_no_module_of_workers_imports_a_room_beside_or_above_its_own():
    assert _upward_imports(_graph()) == []


def test_the_order_finder_finds_an_upward_import():
    graph = {"workers.spec.jobspec": {"workers.tuning.tuner"}, "workers.store.database": {"workers.tuning.problem"}}
    assert _upward_imports(graph) == [
        ("workers.spec.jobspec", "workers.tuning.tuner"),
        ("workers.store.database", "workers.tuning.problem"),
    ]


def test_the_spec_imports_only_the_numpy_free_modules_of_sim():
    graph = _graph()
    imported = {target for name, targets in graph.items() if name.startswith("workers.spec") for target in targets}
    assert {target for target in imported if target.split(".")[0] == "sim"} <= SPEC_MAY_IMPORT_OF_SIM


def test_workers_does_not_import_the_migrations_that_import_it():
    graph = _graph()
    assert not [
        (name, target)
        for name, targets in graph.items()
        if name.startswith("workers")
        for target in targets
        if target.startswith("migrations")
    ]
    assert any(target.startswith("workers.store") for target in graph["migrations.env"])


def test_a_room_of_workers_is_its_docstring_only():
    # so that `import workers.spec.states` (the CLI's) loads that module and nothing beside it
    for room in WORKERS_LEVELS:
        path = ROOT / room.replace(".", "/") / "__init__.py"
        if room == "workers" or not path.exists():
            continue
        body = ast.parse(path.read_text()).body
        assert len(body) == 1 and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant), room


TESTS = ROOT / "tests"


def _test_modules() -> list[Path]:
    return sorted(TESTS.rglob("*.py"))


def test_no_test_imports_a_conftest():
    importers = []
    for path in _test_modules():
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.ImportFrom) and (node.module or "").rpartition(".")[2] == "conftest":
                importers.append(str(path.relative_to(ROOT)))
    assert importers == []


def test_no_fixture_is_written_twice():
    # the same fixture in two folders' conftests belongs once in a conftest above both
    written: dict[str, list[str]] = {}
    for path in TESTS.rglob("conftest.py"):
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.FunctionDef) and any("fixture" in ast.unparse(d) for d in node.decorator_list):
                body = ast.dump(ast.Module(body=node.body, type_ignores=[]))
                written.setdefault(f"{node.name}: {body}", []).append(str(path.relative_to(ROOT)))
    assert [paths for paths in written.values() if len(paths) > 1] == []
