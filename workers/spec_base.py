"""What the parts of the job spec share: the strict frozen model and the types of seeds and numbers.

Pure pydantic (no numpy, no sim), so `import workers.spec` stays light for the CLI.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field
from pydantic_core import PydanticCustomError

__all__ = ["SpecModel", "SEED_MAX", "Seed", "distinct"]

SEED_MAX = 2**32 - 1
"""Largest seed of a generator a spec may name (numpy's seeds are unsigned 32-bit here)."""

Seed = Annotated[int, Field(ge=0, le=SEED_MAX)]


class SpecModel(BaseModel):
    """A part of the job spec: unknown keys are errors, not silently dropped (a typo must not run
    the default job), and a validated spec is immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def distinct(values: list) -> list:
    """`values` if no value repeats; a repeated seed or factor would count one scenario twice."""
    seen = set()
    for value in values:
        if value in seen:
            raise PydanticCustomError("repeated", "{value} appears more than once", {"value": value})
        seen.add(value)
    return values
