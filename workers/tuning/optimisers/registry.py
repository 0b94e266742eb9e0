"""The tuning half of the optimisers' registry: the spec's optimiser, built by the module of its name.

`workers.spec.algorithms.REGISTRY` lists the optimisers and their options (numpy-free, for the
spec, the service and the command line); the optimiser named `name` is built by
`workers.tuning.optimisers.<name>.build(spec, problem)`, so registering one is its options' model
there and its module here, and no list of this room names them again.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from ...spec.algorithms import REGISTRY
from ...spec.jobspec import JobSpec
from ..problem import TuningProblem
from .base import Optimiser

__all__ = ["make_optimiser", "module_of"]


def module_of(name: str) -> ModuleType:
    """The module that builds the optimiser `name` of the registry (ValueError for another name)."""
    if name not in REGISTRY:
        raise ValueError(f"{name!r} is not an optimiser of workers.spec.algorithms.REGISTRY ({', '.join(REGISTRY)})")
    # imported when first chosen, so that a job loads only its own optimiser's library (cma, pymoo's algorithm)
    return importlib.import_module(f"{__package__}.{name}")


def make_optimiser(spec: JobSpec, problem: TuningProblem) -> Optimiser:
    """The optimiser of the spec's `algorithm` on `problem`, seeded from `ga.seed`."""
    return module_of(spec.algorithm.name).build(spec, problem)
