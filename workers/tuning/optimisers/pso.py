"""pymoo's particle swarm (`pso`), its options those of `workers.spec.algorithms.PSOAlgorithm`; its
checkpoint the pickled algorithm (`pymoo_driver`): particles, velocities, personal and swarm bests,
adapted weights and generator."""

from __future__ import annotations

from pymoo.algorithms.soo.nonconvex.pso import PSO

from ...spec.jobspec import JobSpec
from ..problem import TuningProblem
from .pymoo_driver import PymooOptimiser

__all__ = ["build"]


def build(spec: JobSpec, problem: TuningProblem) -> PymooOptimiser:
    """PSO of `spec`'s options with `ga.population` particles (pymoo's Latin-hypercube start), seeded from `ga.seed`."""
    options = spec.algorithm
    algorithm = PSO(
        pop_size=spec.ga.population,
        w=options.w,
        c1=options.c1,
        c2=options.c2,
        adaptive=options.adaptive,
        initial_velocity=options.initial_velocity,
        max_velocity_rate=options.max_velocity_rate,
        pertube_best=options.perturb_best,  # pymoo's spelling
    )
    return PymooOptimiser(algorithm, problem, seed=spec.ga.seed)
