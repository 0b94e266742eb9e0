"""pymoo's differential evolution (`de`), its options those of `workers.spec.algorithms.DEAlgorithm`;
its checkpoint the pickled algorithm (`pymoo_driver`)."""

from __future__ import annotations

from pymoo.algorithms.soo.nonconvex.de import DE
from pymoo.operators.sampling.rnd import FloatRandomSampling

from ...spec.jobspec import JobSpec
from ..problem import TuningProblem
from .pymoo_driver import PymooOptimiser

__all__ = ["build"]


def build(spec: JobSpec, problem: TuningProblem) -> PymooOptimiser:
    """DE of `spec`'s options, `ga.population` members, a random initial population, seeded from `ga.seed`."""
    options = spec.algorithm
    algorithm = DE(
        pop_size=spec.ga.population,
        sampling=FloatRandomSampling(),
        variant=options.variant,
        F=options.F,
        CR=options.CR,
        jitter=options.jitter,
    )
    return PymooOptimiser(algorithm, problem, seed=spec.ga.seed)
