"""Spec hashes are a stored contract: a job's `spec_hash` and an idempotency key's request hash of
specs of versions 1 and 2, written by the code of an earlier commit (tests/workers/data/spec_hashes.json),
must come out the same today. A refactoring that changes a default, a field's order or what stays
out of the canonical JSON fails here. One stored hash was written again since: the pareto example's,
when the reference point's J (a simulated cost, whose last bits differ between machines, and with
them the hash) came to be rounded up to six digits at submission."""

import json
from pathlib import Path

import numpy as np
import pytest

import workers

EXAMPLES = json.loads((Path(__file__).parent / "data" / "spec_hashes.json").read_text())["examples"]


def test_the_examples_cover_both_versions():
    versions = {example["spec"].get("spec_version", 2) for example in EXAMPLES}
    assert versions == {1, 2}


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda example: example["parsed_hash"][:8])
def test_a_parsed_spec_hashes_as_it_did(example):
    # what the idempotency key's request hash is taken of: the spec as the client sent it
    assert workers.spec_hash(workers.JobSpec.model_validate(example["spec"])) == example["parsed_hash"]


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda example: example["stored_hash"][:8])
def test_a_validated_spec_hashes_as_it_did(example):
    # what a stored job's spec_hash is: the spec completed at submission (seeds, reference point)
    assert workers.spec_hash(workers.validate_spec(example["spec"])) == example["stored_hash"]


def test_a_pareto_reference_point_does_not_depend_on_the_last_bits(monkeypatch):
    from workers.tuning import validation

    spec = {"objective": {"kind": "pareto"}, "ga": {"population": 12, "generations": 2, "seed": 9}}
    hold, seen = validation.hold_cost, []

    def one_ulp_up(nominal):
        seen.append(hold(nominal))
        return float(np.nextafter(seen[-1], np.inf))

    here = workers.validate_spec(spec).objective.reference_point
    monkeypatch.setattr(validation, "hold_cost", one_ulp_up)
    assert workers.validate_spec(spec).objective.reference_point == here
    # six digits, and still a J no tuned result is worse than: at least the hold's
    assert here[0] == float(f"{here[0]:.6g}") and here[0] >= seen[0]
