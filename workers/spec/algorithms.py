"""The optimisers a job may choose (`algorithm` of the spec) and their options, for `GET /algorithms`.

Each optimiser is a spec model named by `name`, whose fields are its main options with pymoo's
defaults (pymoo's defaults too for everything not listed); `ga.population`, `ga.generations` and
`ga.seed` keep their meaning for all of them. `algorithms()` lists them from these models, so the
listing and the spec cannot disagree. Building the pymoo objects is `workers.tuning.optimisers`' business.

Pure pydantic: the CLI's `hexarot-tune algorithms` can list them without numpy or pymoo.
"""

from __future__ import annotations

import typing
from typing import Annotated, Any, ClassVar, Literal

from pydantic import Field

from .base import Number, SpecModel
from .names import ALGORITHMS

__all__ = [
    "ALGORITHMS",
    "DE_VARIANTS",
    "GAAlgorithm",
    "DEAlgorithm",
    "CMAESAlgorithm",
    "PSOAlgorithm",
    "NSGA2Algorithm",
    "AlgorithmSpec",
    "AlgorithmOption",
    "AlgorithmInfo",
    "algorithms",
]

DE_VARIANTS = tuple(
    f"DE/{base}/{differences}/{crossover}"
    for base in ("rand", "best", "target-to-best")
    for differences in (1, 2)
    for crossover in ("bin", "exp")
)
"""DE/<base vector>/<difference vectors>/<crossover>, pymoo's notation."""


class _Algorithm(SpecModel):
    objectives: ClassVar[str] = "single"  # "single": eq12 and weighted; "pareto": the pareto objective
    title: ClassVar[str] = ""


class GAAlgorithm(_Algorithm):
    """The paper's genetic algorithm: exactly the GA of a version-1 spec (pymoo's GA with SBX
    crossover of probability `ga.crossover_prob`, polynomial mutation, binary tournaments and
    elitist survival of the best `ga.population` of parents and offspring)."""

    title: ClassVar[str] = "genetic algorithm (the paper's)"
    name: Literal["ga"] = "ga"


class DEAlgorithm(_Algorithm):
    """pymoo's differential evolution: each member is challenged by a trial vector built from
    difference vectors of others and replaced if the trial is better."""

    title: ClassVar[str] = "differential evolution"
    name: Literal["de"]
    variant: Literal[DE_VARIANTS] = Field(
        "DE/best/1/bin",
        description="DE/<base>/<n>/<crossover>: the base vector (rand, best, or target-to-best), "
        "the number of difference vectors (1 or 2) and the crossover (bin: binomial, exp: exponential)",
    )
    F: Number = Field(0.5, gt=0.0, le=2.0, allow_inf_nan=False, description="the weight of the difference vectors")
    CR: Number = Field(
        0.2,
        ge=0.0,
        le=1.0,
        allow_inf_nan=False,
        description="the crossover rate: the share of variables from the mutant",
    )
    jitter: bool = Field(False, description="perturb F slightly per variable (pymoo's jitter)")


class CMAESAlgorithm(_Algorithm):
    """CMA-ES (the `cma` package, driven generation by generation with its own seeded generator):
    λ = `ga.population` samples a generation from an adapted normal distribution, started at the
    best of a first generation of λ Latin-hypercube samples, as pymoo's CMAES starts; it runs all
    `ga.generations` generations rather than stopping on its own tolerances."""

    title: ClassVar[str] = "covariance matrix adaptation evolution strategy"
    name: Literal["cmaes"]
    sigma: Number = Field(
        0.1,
        gt=0.0,
        le=1.0,
        allow_inf_nan=False,
        description="the initial step size, as a share of each variable's box width (the search runs in the box "
        "scaled to [0, 1])",
    )


class PSOAlgorithm(_Algorithm):
    """pymoo's particle swarm optimisation with its adaptive inertia and weights."""

    title: ClassVar[str] = "particle swarm optimisation"
    name: Literal["pso"]
    w: Number = Field(
        0.9, ge=0.0, le=2.0, allow_inf_nan=False, description="the inertia weight (its start when adaptive)"
    )
    c1: Number = Field(
        2.0, ge=0.0, le=4.0, allow_inf_nan=False, description="the pull towards each particle's own best"
    )
    c2: Number = Field(2.0, ge=0.0, le=4.0, allow_inf_nan=False, description="the pull towards the swarm's best")
    adaptive: bool = Field(True, description="adapt w, c1 and c2 every generation from the swarm's spread")
    initial_velocity: Literal["random", "zero"] = Field("random", description="the particles' first velocities")
    max_velocity_rate: Number = Field(
        0.2, gt=0.0, le=1.0, allow_inf_nan=False, description="the largest step of a generation, as a share of the box"
    )
    perturb_best: bool = Field(True, description="mutate the swarm's best each generation (pymoo's pertube_best)")


class NSGA2Algorithm(_Algorithm):
    """pymoo's NSGA-II for the pareto objective: non-dominated sorting with crowding distance, SBX
    crossover and polynomial mutation."""

    objectives: ClassVar[str] = "pareto"
    title: ClassVar[str] = "non-dominated sorting genetic algorithm II"
    name: Literal["nsga2"]
    crossover_prob: Number = Field(
        0.9, ge=0.0, le=1.0, allow_inf_nan=False, description="the SBX crossover probability"
    )
    crossover_eta: Number = Field(
        15.0,
        gt=0.0,
        le=100.0,
        allow_inf_nan=False,
        description="SBX's distribution index (larger: children nearer their parents)",
    )
    mutation_eta: Number = Field(
        20.0, gt=0.0, le=100.0, allow_inf_nan=False, description="polynomial mutation's distribution index"
    )


_MODELS: tuple[type[_Algorithm], ...] = (GAAlgorithm, DEAlgorithm, CMAESAlgorithm, PSOAlgorithm, NSGA2Algorithm)

_NAMES = tuple(typing.get_args(model.model_fields["name"].annotation)[0] for model in _MODELS)
if _NAMES != ALGORITHMS:  # a model added here and not there, or the other way round
    raise ImportError(f"the optimisers' models are named {_NAMES}, workers.spec.names.ALGORITHMS {ALGORITHMS}")

AlgorithmSpec = Annotated[
    GAAlgorithm | DEAlgorithm | CMAESAlgorithm | PSOAlgorithm | NSGA2Algorithm, Field(discriminator="name")
]
"""The spec's `algorithm`: one of the models above, chosen by its `name`."""


class AlgorithmOption(SpecModel):
    """One option of an optimiser: its field name, JSON type, default, meaning, and the allowed
    values of a choice (null for a number or a flag)."""

    name: str
    type: Literal["number", "boolean", "string"]
    default: Any
    meaning: str
    choices: list[str] | None


class AlgorithmInfo(SpecModel):
    """An optimiser as `GET /algorithms` lists it: its name, what it is, which objectives it takes
    ("single": eq12 and weighted; "pareto"), a description, and its options."""

    name: str
    title: str
    objectives: Literal["single", "pareto"]
    description: str
    options: list[AlgorithmOption]


def _option(name: str, field) -> AlgorithmOption:
    annotation = field.annotation
    choices = list(typing.get_args(annotation)) if typing.get_origin(annotation) is Literal else None
    kind = "boolean" if annotation is bool else "string" if choices else "number"
    return AlgorithmOption(name=name, type=kind, default=field.default, meaning=field.description, choices=choices)


def algorithms() -> list[AlgorithmInfo]:
    """Every optimiser a job may choose, with its options, in the order of ALGORITHMS."""
    return [
        AlgorithmInfo(
            name=name,
            title=model.title,
            objectives=model.objectives,
            description=" ".join(model.__doc__.split()),
            options=[_option(key, field) for key, field in model.model_fields.items() if key != "name"],
        )
        for name, model in zip(ALGORITHMS, _MODELS, strict=True)
    ]


def default_algorithm(objective_kind: str) -> _Algorithm:
    """The optimiser of a spec that names none: NSGA-II for the pareto objective, else the GA."""
    return NSGA2Algorithm(name="nsga2") if objective_kind == "pareto" else GAAlgorithm()
