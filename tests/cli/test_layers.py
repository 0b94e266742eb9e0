"""The layers of `app`: the service imports nothing of the CLI; the CLI's client commands import
nothing of the service, and `--help` or a client command loads no numpy, plant or service."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

from sim.controllers.registry import REGISTRY

APP = Path(__file__).resolve().parents[2] / "app"

# what a command that only talks to a service, or only prints its help, must not load; of `sim` and
# `workers` it may load only the pure-Python lists of names and of job states
HEAVY = ("numpy", "numba", "sqlalchemy", "fastapi", "uvicorn", "matplotlib", "app.api", "report", "sim.", "workers.")
# modules of the standard library only, which the CLI may load for the names and errors it shares
# (and the rooms of workers they are in, which are their docstrings only: tests/test_imports.py)
LIGHT = {"sim.names", "sim.errors", "workers.spec", "workers.spec.names", "workers.spec.states"} | {
    "workers.spec.algorithm_names",
    "workers.errors",
    "workers.versions",
    "workers.spec.verdicts",  # the words of a job's marks (infeasible, saturated) that list and result print
    "workers.spec.path_file",  # a path file's reader: `submit --path` reads the file before it sends it
}
# and the controllers' pure-Python declarations, which sim.names reads its lists from
LIGHT |= {"sim.controllers", "sim.controllers.base", "sim.controllers.registry"} | {
    definition.law.__module__ for definition in REGISTRY.values()
}


def _imports(path: Path) -> set[str]:
    """Every module `path` imports, relative imports resolved against its package."""
    package = ".".join(path.relative_to(APP.parent).with_suffix("").parts[:-1])
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = package.rsplit(".", node.level - 1)[0] if node.level else ""
            module = ".".join(part for part in (base, node.module or "") if part)
            names |= {module} | {f"{module}.{alias.name}" for alias in node.names}
    return names


def test_the_service_imports_nothing_of_the_cli():
    for path in (APP / "api").rglob("*.py"):
        assert not {name for name in _imports(path) if name.startswith("app.cli")}, path


def test_the_service_uses_the_public_names_of_workers():
    # `import workers` and `from workers import …`: the service depends on what workers publishes, not on
    # where it keeps it
    for path in (APP / "api").rglob("*.py"):
        inside = {name for name in _imports(path) if name.startswith("workers.")}
        inside = {name for name in inside if name.rpartition(".")[0] != "workers"}  # `from workers import X`
        assert not inside, (path, inside)


def test_only_the_commands_that_start_the_service_import_it():
    importers = {
        path.name for path in (APP / "cli").rglob("*.py") if any(n.startswith("app.api") for n in _imports(path))
    }
    assert importers == {"server.py"}


def _loaded_by(*args: str) -> set[str]:
    """The modules loaded by `hexarot-tune *args` in a fresh interpreter."""
    code = (
        "import json, sys\n"
        f"sys.argv = ['hexarot-tune', *{list(args)!r}]\n"
        "import app.cli\n"
        "try:\n    app.cli.main()\nexcept SystemExit:\n    pass\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    return set(json.loads(done.stdout.splitlines()[-1]))


def _heavy(modules: set[str]) -> set[str]:
    return {name for name in modules if name.startswith(HEAVY)} - LIGHT


def test_help_loads_no_plant_no_service_and_no_http():
    loaded = _loaded_by("--help")
    assert not _heavy(loaded)
    assert "httpx" not in loaded


def test_a_client_command_loads_no_plant_and_no_service():
    assert not _heavy(_loaded_by("status", "1", "--url", "http://127.0.0.1:9"))


def test_version_loads_no_plant_no_service_and_no_http():
    loaded = _loaded_by("--version")
    assert not _heavy(loaded) and "httpx" not in loaded


def test_a_robot_file_is_read_without_the_plant(tmp_path):
    robot = tmp_path / "robot.toml"
    robot.write_text("[robot]\ntau_max = 1500.0\nh = [1.39, 1.287, 1.335, 0.848, 0.742, 0.303]\n")
    loaded = _loaded_by("submit", "--robot", str(robot), "--url", "http://127.0.0.1:9")
    assert "app.cli.robot_input" in loaded  # the file was read before the connection failed
    assert not _heavy(loaded)


def test_a_path_file_is_read_without_the_plant(tmp_path):
    path = tmp_path / "path.csv"
    path.write_text("t,x,y,z,roll,pitch,yaw\n0,0,0,0.85,0,0,0\n1,0.05,0,0.85,0,0,0\n")
    loaded = _loaded_by("submit", "--path", str(path), "--url", "http://127.0.0.1:9")
    assert "workers.spec.path_file" in loaded  # the file was read before the connection failed
    assert not _heavy(loaded)
    assert not _heavy(_loaded_by("path", "check", "--help"))
