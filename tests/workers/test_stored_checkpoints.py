"""Checkpoints are pickles, and a pickle names the modules of the classes and functions it holds
(pymoo's, cma's, and two of this package's: the compact Individual of the optimisers' state and
CMA-ES's generator). A store written by an earlier commit (tests/workers/data/checkpoints.json, each
optimiser's checkpoint after two of three generations) must still resume: moving a module must not
turn its running jobs into fresh starts."""

import base64
import gzip
import json
import sys
from pathlib import Path

import pytest

from tests.helpers.recorded import approx_recorded
from workers import JobSpec, Tuner

STORED = json.loads((Path(__file__).parent / "data" / "checkpoints.json").read_text())


@pytest.fixture
def stored_versions(monkeypatch):
    # a checkpoint resumes only under the software versions that wrote it; those are the recorded
    # ones here, so that an upgrade of numpy does not hide what this test is about: module paths
    monkeypatch.setattr(sys.modules[Tuner.__module__], "software_versions", lambda: dict(STORED["versions"]))


@pytest.mark.parametrize("example", STORED["examples"], ids=lambda example: example["algorithm"])
def test_a_checkpoint_of_an_earlier_commit_resumes(example, stored_versions):
    spec = JobSpec.model_validate(example["spec"])
    blob = gzip.decompress(base64.b64decode(example["checkpoint"]))
    tuner, resumed = Tuner.resume(spec, blob)
    assert resumed and tuner.generation == 2
    row = tuner.step().model_dump(mode="json", exclude={"elapsed_s"})
    assert row == approx_recorded(example["third_row"])
    assert tuner.result().model_dump(mode="json") == approx_recorded(example["result"])
