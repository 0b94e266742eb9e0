"""Spec hashes are a stored contract: a job's `spec_hash` and an idempotency key's request hash of
specs of versions 1 and 2, written by the code of an earlier commit (tests/workers/data/spec_hashes.json),
must come out the same today. A refactoring that changes a default, a field's order or what stays
out of the canonical JSON fails here."""

import json
from pathlib import Path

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
