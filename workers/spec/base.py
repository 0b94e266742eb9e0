"""What the parts of the job spec share: the strict frozen model and the types of seeds and numbers.

Pure pydantic (no numpy, no sim), so `import workers.spec.jobspec` stays light for the CLI.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, Strict
from pydantic_core import PydanticCustomError

from sim.names import SEED_MAX

__all__ = ["SpecModel", "SEED_MAX", "Seed", "Number", "Integer", "distinct"]

# Numbers are strict: pydantic would otherwise read `true` as 1 and `"0.5"` as 0.5, and a typo must
# not run a job (an integer is still a valid float).
Number = Annotated[float, Strict()]
Integer = Annotated[int, Strict()]

Seed = Annotated[Integer, Field(ge=0, le=SEED_MAX)]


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
