"""Checkpoints are pickles, and a pickle names the modules of the classes and functions it holds
(pymoo's, cma's, and two of this package's: the compact Individual of a pymoo optimiser's state and
CMA-ES's generator). A store written by an earlier commit (each optimiser's checkpoint after two
of three generations) must still resume: moving a module must not turn its running jobs into
fresh starts. Two layouts are recorded: tests/workers/data/checkpoints.json (written at 0dce454,
the optimisers at `workers.optimisers` and `workers.cmaes`) and checkpoints_13b9aea.json (at
`workers.tuning.optimisers` and `workers.tuning.cmaes`, before they became a package)."""

import base64
import gzip
import json
import sys
from pathlib import Path

import pytest

from tests.helpers.recorded import approx_recorded
from workers import JobSpec, Tuner

DATA = Path(__file__).parent / "data"
STORES = [json.loads((DATA / name).read_text()) for name in ("checkpoints.json", "checkpoints_13b9aea.json")]
CASES = [
    pytest.param(store["versions"], example, id=f"{example['algorithm']}@{store['written_at']}")
    for store in STORES
    for example in store["examples"]
]


@pytest.mark.parametrize(("versions", "example"), CASES)
def test_a_checkpoint_of_an_earlier_commit_resumes(versions, example, monkeypatch):
    # a checkpoint resumes only under the software versions that wrote it; those are the recorded
    # ones here, so that an upgrade of numpy does not hide what this test is about: module paths
    monkeypatch.setattr(sys.modules[Tuner.__module__], "software_versions", lambda: dict(versions))
    spec = JobSpec.model_validate(example["spec"])
    blob = gzip.decompress(base64.b64decode(example["checkpoint"]))
    tuner, resumed = Tuner.resume(spec, blob)
    assert resumed and tuner.generation == 2
    row = tuner.step().model_dump(mode="json", exclude={"elapsed_s"})
    assert row.keys() >= example["third_row"].keys()  # a field added since (feasible) is not recorded
    assert {key: row[key] for key in example["third_row"]} == approx_recorded(example["third_row"])
    result = tuner.result().model_dump(mode="json")
    assert result.keys() >= example["result"].keys()
    assert {key: result[key] for key in example["result"]} == approx_recorded(example["result"])


def test_both_layouts_are_recorded_for_every_optimiser_they_had():
    assert [sorted(example["algorithm"] for example in store["examples"]) for store in STORES] == [
        ["cmaes", "de", "ga", "nsga2", "pso"]
    ] * 2
