"""The optimisers a job may choose (`algorithm` of the spec), their options, and the registry that
lists them.

Each optimiser is a spec model named by `name`, whose fields are its main options with pymoo's
defaults (pymoo's defaults too for everything not listed); `ga.population`, `ga.generations` and
`ga.seed` keep their meaning for all of them. `REGISTRY` (name -> model) is the one list of
optimisers: the spec's `algorithm` union (`AlgorithmSpec`), `algorithms()` (`GET /algorithms`, the
dashboard's choices) and the generated `algorithm_names` (the names the command line's help shows
without pydantic) are derived from it. An optimiser's construction and checkpoint are
`workers.tuning.optimisers.<name>`, the module of its name (docs/architecture.md, "an optimiser").

Pure pydantic: the spec and the listing cost no numpy or pymoo. `python -m workers.spec.algorithms`
writes `algorithm_names.py` anew from `REGISTRY` (`--check` compares).
"""

from __future__ import annotations

import argparse
import sys
import typing
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal, Union

from pydantic import Field

from . import algorithm_names
from .base import Number, SpecModel

__all__ = [
    "ALGORITHMS",
    "REGISTRY",
    "OBJECTIVE_KINDS",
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
    "taking",
    "wanted",
    "default_algorithm",
    "names_module",
]

DE_VARIANTS = tuple(
    f"DE/{base}/{differences}/{crossover}"
    for base in ("rand", "best", "target-to-best")
    for differences in (1, 2)
    for crossover in ("bin", "exp")
)
"""DE/<base vector>/<difference vectors>/<crossover>, pymoo's notation."""


OBJECTIVE_KINDS = ("single", "pareto")
"""What an optimiser takes: "single" (the eq12 and weighted objectives) or "pareto"."""


class _Algorithm(SpecModel):
    """The options of one optimiser: `name` (a one-value Literal, its registry key) and its option fields."""

    objectives: ClassVar[str] = "single"  # one of OBJECTIVE_KINDS
    title: ClassVar[str] = ""

    @classmethod
    def registered_name(cls) -> str:
        """The optimiser's name: the one value its `name` field takes."""
        return typing.get_args(cls.model_fields["name"].annotation)[0]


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


REGISTRY: dict[str, type[_Algorithm]] = {
    model.registered_name(): model for model in (GAAlgorithm, DEAlgorithm, CMAESAlgorithm, PSOAlgorithm, NSGA2Algorithm)
}
"""Every optimiser a job may choose, by name, in the order the listing and the help show them."""

ALGORITHMS = tuple(REGISTRY)
"""The optimisers' names, in `REGISTRY`'s order."""

# a stale names module would have the command line offer other optimisers than the spec takes; the
# generator itself (this module run as __main__) must still run to write it anew
if algorithm_names.ALGORITHMS != ALGORITHMS and __name__ != "__main__":
    raise ImportError(
        f"workers/spec/algorithm_names.py names {algorithm_names.ALGORITHMS}, the registry {ALGORITHMS}: "
        "run python -m workers.spec.algorithms"
    )

for _name, _model in REGISTRY.items():  # a model that breaks the contract fails here, not in a job
    if _model.objectives not in OBJECTIVE_KINDS or not _model.title or not _model.__doc__:
        raise ImportError(f"the optimiser {_name} needs a title, a docstring and objectives in {OBJECTIVE_KINDS}")

AlgorithmSpec = Annotated[Union[tuple(REGISTRY.values())], Field(discriminator="name")]  # noqa: UP007
"""The spec's `algorithm`: one of `REGISTRY`'s models, chosen by its `name`."""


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
    objectives: Literal[OBJECTIVE_KINDS]
    description: str
    options: list[AlgorithmOption]


def _option(name: str, field) -> AlgorithmOption:
    annotation = field.annotation
    choices = list(typing.get_args(annotation)) if typing.get_origin(annotation) is Literal else None
    kind = "boolean" if annotation is bool else "string" if choices else "number"
    return AlgorithmOption(name=name, type=kind, default=field.default, meaning=field.description, choices=choices)


def algorithms() -> list[AlgorithmInfo]:
    """Every optimiser a job may choose, with its options, in the order of `REGISTRY`."""
    return [
        AlgorithmInfo(
            name=name,
            title=model.title,
            objectives=model.objectives,
            description=" ".join(model.__doc__.split()),
            options=[_option(key, field) for key, field in model.model_fields.items() if key != "name"],
        )
        for name, model in REGISTRY.items()
    ]


def taking(objectives: str) -> tuple[str, ...]:
    """The names of the optimisers that take `objectives` ("single" or "pareto"), in registry order."""
    return tuple(name for name, model in REGISTRY.items() if model.objectives == objectives)


def wanted(objective_kind: str) -> str:
    """The optimisers a spec with this objective kind (eq12, weighted, pareto) may name, as its error says it."""
    kind = "pareto" if objective_kind == "pareto" else "single"
    names = taking(kind)
    if len(names) == 1:
        return names[0]
    return f"one of the {'pareto' if kind == 'pareto' else 'single-objective'} optimisers ({', '.join(names)})"


def default_algorithm(objective_kind: str) -> _Algorithm:
    """The optimiser of a spec that names none: NSGA-II for the pareto objective, else the paper's GA."""
    return NSGA2Algorithm(name="nsga2") if objective_kind == "pareto" else GAAlgorithm()


# ---------------------------------------------------------------------------------------------- the names module
NAMES_PATH = Path(__file__).with_name("algorithm_names.py")


def names_module() -> str:
    """The text of `algorithm_names.py`: `REGISTRY`'s names for code that must not load pydantic."""
    names = ", ".join(f'"{name}"' for name in REGISTRY) + ("," if len(REGISTRY) == 1 else "")
    return (
        "# GENERATED FILE - do not edit. Written by `python -m workers.spec.algorithms` from\n"
        "# workers.spec.algorithms.REGISTRY (a test checks they agree).\n"
        '"""The optimisers\' names in the registry\'s order, without pydantic (the command line\'s help)."""\n'
        "\n"
        f"ALGORITHMS = ({names})\n"
    )


def main(argv: list[str] | None = None) -> int:
    """Write `algorithm_names.py` from `REGISTRY`; with --check, only say whether it is current."""
    parser = argparse.ArgumentParser(prog="python -m workers.spec.algorithms", description=main.__doc__)
    parser.add_argument("--check", action="store_true", help="compare; exit 1 if the file is stale")
    args = parser.parse_args(argv)
    text = names_module()
    if args.check:
        current = NAMES_PATH.read_text() == text
        print(f"{NAMES_PATH.name} is {'current' if current else 'stale: run python -m workers.spec.algorithms'}")
        return 0 if current else 1
    NAMES_PATH.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
