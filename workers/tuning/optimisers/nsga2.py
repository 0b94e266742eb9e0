"""pymoo's NSGA-II (`nsga2`), the pareto objective's optimiser, its options those of
`workers.spec.algorithms.NSGA2Algorithm`; its checkpoint the pickled algorithm (`pymoo_driver`),
whose `front()` is the non-dominated set."""

from __future__ import annotations

from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import FloatRandomSampling

from ...spec.jobspec import JobSpec
from ..problem import TuningProblem
from .pymoo_driver import PymooOptimiser

__all__ = ["build"]


def build(spec: JobSpec, problem: TuningProblem) -> PymooOptimiser:
    """NSGA-II of `spec`'s options, `ga.population` members, duplicates eliminated, seeded from `ga.seed`."""
    options = spec.algorithm
    algorithm = NSGA2(
        pop_size=spec.ga.population,
        sampling=FloatRandomSampling(),
        crossover=SBX(eta=options.crossover_eta, prob=options.crossover_prob),
        mutation=PM(eta=options.mutation_eta),
        eliminate_duplicates=True,
    )
    return PymooOptimiser(algorithm, problem, seed=spec.ga.seed)
