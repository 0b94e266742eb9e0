"""The optimisers' registry (`workers.spec.algorithms.REGISTRY`) is their one list: every entry is
found everywhere a job's optimiser is named or chosen (the spec's schema, the committed OpenAPI
document, `GET /algorithms`, the dashboard's choices, the command line's help, the names module the
CLI reads, a tuning module that builds it, the docs' table and the resume tests), and adding one
takes two hand-written files: its options in the registry and its module."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

import workers
from app import cli
from tests.helpers.service import make_client
from tests.workers.test_optimisers import CASES
from tests.workers.test_processes import OPTIMISERS as CRASH_CASES
from workers.spec import algorithm_names, names
from workers.spec.algorithms import NAMES_PATH, REGISTRY, algorithms, default_algorithm, names_module
from workers.tuning.optimisers.base import Optimiser
from workers.tuning.optimisers.registry import module_of
from workers.tuning.tuner import Tuner

ROOT = Path(__file__).resolve().parents[1]
REGISTERED = list(REGISTRY)


def _spec_of(name: str) -> dict:
    """The smallest spec that runs the optimiser `name`."""
    objective = {"kind": "pareto"} if REGISTRY[name].objectives == "pareto" else {"kind": "eq12"}
    return {
        "objective": objective,
        "algorithm": {"name": name},
        "scenario": {"engine": "numpy", "duration": 0.02},
        "ga": {"population": 4, "generations": 2, "seed": 1},
    }


def test_the_registry_holds_the_five_optimisers_in_their_order():
    assert REGISTERED == ["ga", "de", "cmaes", "pso", "nsga2"]


def test_the_names_the_command_line_reads_are_the_registry_s():
    assert NAMES_PATH.read_text() == names_module(), "stale: run python -m workers.spec.algorithms"
    assert list(algorithm_names.ALGORITHMS) == list(names.ALGORITHMS) == list(workers.ALGORITHMS) == REGISTERED


def _chosen_by_name(schema: dict) -> list[str]:
    """The optimisers a discriminated union's schema takes, in its order, each checked against its
    `name` in the discriminator's mapping."""
    models = [choice["$ref"].rsplit("/", 1)[1] for choice in schema["oneOf"]]
    mapping = {name: ref.rsplit("/", 1)[1] for name, ref in schema["discriminator"]["mapping"].items()}
    by_model = {model: name for name, model in mapping.items()}
    assert len(by_model) == len(mapping) == len(models)
    return [by_model[model] for model in models]


def test_the_spec_s_schema_and_the_committed_document_take_every_optimiser():
    schema = workers.JobSpec.model_json_schema()["properties"]["algorithm"]
    assert _chosen_by_name(schema) == REGISTERED
    assert [ref["$ref"].rsplit("/", 1)[1] for ref in schema["oneOf"]] == [m.__name__ for m in REGISTRY.values()]
    document = json.loads((ROOT / "docs" / "openapi.json").read_text())
    unions = [
        schema
        for schema in _walk(document)
        if isinstance(schema, dict) and schema.get("discriminator", {}).get("propertyName") == "name"
    ]
    assert unions and all(_chosen_by_name(union) == REGISTERED for union in unions)


def _walk(tree):
    yield tree
    children = tree.values() if isinstance(tree, dict) else tree if isinstance(tree, list) else ()
    for child in children:
        yield from _walk(child)


def test_the_service_lists_every_optimiser_and_the_dashboard_offers_it(sqlite_url):
    with make_client(sqlite_url) as client:
        listed = client.get("/algorithms").json()
        page = client.get("/").text
    assert [entry["name"] for entry in listed["data"]] == REGISTERED and listed["count"] == len(REGISTERED)
    assert listed["data"] == [info.model_dump(mode="json") for info in algorithms()]
    choices = json.loads(re.search(r'<script type="application/json" id="choices">(.*?)</script>', page).group(1))
    assert choices["algorithms"] == REGISTERED


def test_the_command_line_s_help_names_every_optimiser():
    shown = CliRunner().invoke(cli.app, ["submit", "--help"], env={"COLUMNS": "200"}).stdout
    assert [name for name in REGISTERED if not re.search(rf"\b{name}\b", shown)] == []


@pytest.mark.parametrize("name", REGISTERED)
def test_a_tuning_module_builds_every_optimiser(name):
    assert callable(module_of(name).build)
    tuner = Tuner(workers.validate_spec(_spec_of(name)))
    assert isinstance(tuner.optimiser, Optimiser)
    with pytest.raises(RuntimeError, match="before its first generation"):
        tuner.optimiser.best()
    if REGISTRY[name].objectives == "single":
        assert tuner.optimiser.front() is None
    else:
        with pytest.raises(RuntimeError, match="before its first generation"):
            tuner.optimiser.front()
    tuner.step()
    vector, x = tuner.optimiser.best()
    assert x.shape == (tuner.layout.n_var,) and tuner.optimiser.evaluations > 0
    if REGISTRY[name].objectives == "pareto":
        front = tuner.optimiser.front()
        assert len(front.vectors) == len(front.objectives) > 0


def test_a_name_outside_the_registry_has_no_module():
    with pytest.raises(ValueError, match="not an optimiser"):
        module_of("simplex")


def _optimiser_of(case: dict) -> str:
    """The optimiser a test case's spec runs: its algorithm, or its objective's default."""
    chosen = case.get("algorithm", {}).get("name")
    return chosen or default_algorithm(case.get("objective", {}).get("kind", "eq12")).name


def test_every_optimiser_is_resumed_by_the_resume_and_crash_tests():
    resumed = {_optimiser_of(case) for case in CASES.values()}
    crashed = {_optimiser_of(case) for case in CRASH_CASES.values()}
    assert resumed == crashed == set(REGISTERED)


def test_the_docs_table_has_a_row_per_optimiser():
    page = (ROOT / "docs" / "optimisers.md").read_text()
    table = page.split("## The optimisers a job may choose", 1)[1]
    rows = [line.split("|")[1:-1] for line in table.splitlines() if line.startswith("| `")]
    assert [row[0].strip().strip("`") for row in rows] == REGISTERED
    for row, (name, model) in zip(rows, REGISTRY.items(), strict=True):
        cells = [cell.strip() for cell in row]
        assert cells[1] == model.title
        assert cells[2] == model.objectives
        options = [key for key in model.model_fields if key != "name"]
        assert re.findall(r"`(\w+)`", cells[3]) == options or (not options and cells[3].startswith("none"))
        assert cells[4] == f"`workers/tuning/optimisers/{name}.py`" and (ROOT / cells[4].strip("`")).is_file()


# ------------------------------------------------------------------------------------ adding an optimiser
RANDOM_SEARCH_OPTIONS = '''

class RandomSearchAlgorithm(_Algorithm):
    """Random search: each generation samples the box uniformly around the best so far."""

    title: ClassVar[str] = "random search"
    name: Literal["random_search"]
    width: Number = Field(
        1.0, gt=0.0, le=1.0, allow_inf_nan=False, description="the share of the box sampled around the best"
    )
'''

RANDOM_SEARCH_MODULE = '''"""Random search (`random_search`): a test's optimiser, to show what registering one takes."""

import numpy as np

from ..problem import TuningProblem
from . import ranking
from .base import Optimiser, not_started, require


def build(spec, problem: TuningProblem) -> Optimiser:
    return RandomSearch(problem, population=spec.ga.population, width=spec.algorithm.width, seed=spec.ga.seed)


class RandomSearch(Optimiser):
    def __init__(self, problem, *, population, width, seed):
        self.problem, self.population, self.width = problem, population, width
        self.generator = np.random.default_rng(seed)
        self.count, self.kept = 0, None

    @property
    def evaluations(self):
        return self.count

    def step(self):
        low, high = self.problem.xl, self.problem.xu
        if self.kept is not None:
            half = 0.5 * self.width * (high - low)
            low, high = np.maximum(low, self.kept[1] - half), np.minimum(high, self.kept[1] + half)
        X = self.generator.uniform(low, high, size=(self.population, len(low)))
        computed = self.problem.simulate(X)
        self.count += len(X)
        cv = ranking.violation(computed.G, len(X))
        i = int(ranking.order(computed.F[:, 0], cv)[0])
        candidate = (computed.vectors[i], X[i], float(computed.F[i, 0]), float(cv[i]))
        if self.kept is None or ranking.precedes(*candidate[2:], *self.kept[2:]):
            self.kept = candidate
        return computed.vectors

    def best(self):
        if self.kept is None:
            raise not_started(self)
        return self.kept[0], self.kept[1]

    def state(self):
        return {"generator": self.generator.bit_generator.state, "count": self.count, "kept": self.kept}

    def restore(self, state):
        require(state, ("generator", "count", "kept"), optimiser="random search")
        self.generator.bit_generator.state = state["generator"]
        self.count, self.kept = state["count"], state["kept"]
'''

CHECK_ADDED = """
import json, pickle, re
from typer.testing import CliRunner
from fastapi.testclient import TestClient
import workers
from app import cli
from app.api.main import create_app
from app.api.settings import ApiSettings
from workers.tuning.tuner import Tuner

spec = workers.validate_spec({
    "algorithm": {"name": "random_search", "width": 0.5},
    "scenario": {"engine": "numpy", "duration": 0.02},
    "ga": {"population": 4, "generations": 3, "seed": 2},
})
history, result = workers.run(spec)
tuner = Tuner(spec)
tuner.step()
resumed = Tuner(spec, checkpoint=pickle.loads(pickle.dumps(tuner.checkpoint())))
rows = [resumed.step(), resumed.step()]
same = [r.model_dump(exclude={"elapsed_s"}) for r in rows] == [r.model_dump(exclude={"elapsed_s"}) for r in history[1:]]
with TestClient(create_app(ApiSettings(database_url="sqlite:///" + __import__("sys").argv[1]))) as client:
    listed = [entry["name"] for entry in client.get("/algorithms").json()["data"]]
help_text = CliRunner().invoke(cli.app, ["submit", "--help"], env={"COLUMNS": "200"}).stdout
print(json.dumps({
    "evaluations": history[-1].evaluations,
    "resumed_bit_for_bit": same and resumed.result() == result,
    "listed": listed,
    "schema": sorted(workers.JobSpec.model_json_schema()["properties"]["algorithm"]["discriminator"]["mapping"]),
    "in_help": bool(re.search(r"random_search", help_text)),
}))
"""


def _copy_project(to: Path) -> None:
    for package in ("sim", "workers", "app"):
        shutil.copytree(ROOT / package, to / package, ignore=shutil.ignore_patterns("__pycache__"))


def _changed_files(copy: Path) -> list[str]:
    changed = []
    for path in sorted(copy.rglob("*")):
        if path.is_dir() or "__pycache__" in path.parts:
            continue
        original = ROOT / path.relative_to(copy)
        if not original.exists() or original.read_bytes() != path.read_bytes():
            changed.append(str(path.relative_to(copy)))
    return changed


@pytest.mark.slow
def test_adding_an_optimiser_takes_its_options_in_the_registry_and_its_module(tmp_path):
    """The recipe of docs/architecture.md on a copy of the project: a model and its registry entry in
    workers/spec/algorithms.py, a module workers/tuning/optimisers/<name>.py, one command; then the
    spec, the service, the command line and the checkpoints take it."""
    copy = tmp_path / "project"
    _copy_project(copy)
    options = copy / "workers" / "spec" / "algorithms.py"
    text = options.read_text()
    anchor = "\n\nREGISTRY: dict[str, type[_Algorithm]] = {"
    entries = "(GAAlgorithm, DEAlgorithm, CMAESAlgorithm, PSOAlgorithm, NSGA2Algorithm)"
    assert anchor in text and entries in text, "the recipe's anchors in workers/spec/algorithms.py moved"
    text = text.replace(anchor, RANDOM_SEARCH_OPTIONS + anchor)
    options.write_text(text.replace(entries, entries[:-1] + ", RandomSearchAlgorithm)"))
    (copy / "workers" / "tuning" / "optimisers" / "random_search.py").write_text(RANDOM_SEARCH_MODULE)
    run = {"cwd": copy, "capture_output": True, "text": True, "timeout": 300}
    stale = subprocess.run([sys.executable, "-m", "workers.spec.algorithms", "--check"], **run)
    assert stale.returncode == 1 and "stale" in stale.stdout
    subprocess.run([sys.executable, "-m", "workers.spec.algorithms"], check=True, **run)

    assert _changed_files(copy) == [
        "workers/spec/algorithm_names.py",  # generated by the command
        "workers/spec/algorithms.py",
        "workers/tuning/optimisers/random_search.py",
    ]
    done = subprocess.run([sys.executable, "-c", CHECK_ADDED, str(tmp_path / "store.db")], **run)
    assert done.returncode == 0, done.stderr
    found = json.loads(done.stdout.splitlines()[-1])
    assert found == {
        "evaluations": 12,
        "resumed_bit_for_bit": True,
        "listed": [*REGISTERED, "random_search"],
        "schema": sorted([*REGISTERED, "random_search"]),
        "in_help": True,
    }
