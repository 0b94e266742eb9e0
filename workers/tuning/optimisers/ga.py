"""The paper's genetic algorithm (`ga`): pymoo's GA, checkpointed as its population packed as arrays.

Construction: SBX crossover with probability `ga.crossover_prob`, pymoo's polynomial mutation with
its defaults, binary tournaments comparing violation then fitness, elitist (μ + λ) survival of the
best `ga.population`, duplicates eliminated; fresh operators each time (pymoo's default arguments
are shared instances).

Checkpoint: pickling pymoo's `Individual` objects one by one costs about 75 µs each (a dozen small
arrays and a config dict per individual): 8 ms a generation for 100 individuals, as much as the
GA itself. Between generations every individual of a GA population carries the same attributes,
so the population packs into a few stacked arrays: X (N, n_var), F (N, 1), G (N, C), one (N, …)
array per data key (the figure vectors of `TuningProblem`, pymoo's n_gen, n_iter and rank), and
the set of evaluated keys; beside it the counters and the generator's bit state.
"""

from __future__ import annotations

import numpy as np
from pymoo.algorithms.soo.nonconvex.ga import GA, FitnessSurvival, comp_by_cv_and_fitness
from pymoo.core.individual import Individual
from pymoo.core.population import Population
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.operators.selection.tournament import TournamentSelection
from pymoo.util.optimum import filter_optimum

from ...spec.jobspec import JobSpec
from ..problem import TuningProblem
from .base import require
from .pymoo_driver import PymooOptimiser

__all__ = ["build", "GAOptimiser", "pack_population", "unpack_population"]


def build(spec: JobSpec, problem: TuningProblem) -> GAOptimiser:
    """The GA of `spec` (its `ga` sizes, crossover probability and seed) on `problem`."""
    algorithm = GA(
        pop_size=spec.ga.population,
        sampling=FloatRandomSampling(),
        selection=TournamentSelection(func_comp=comp_by_cv_and_fitness),
        crossover=SBX(prob=spec.ga.crossover_prob),
        mutation=PM(),
        survival=FitnessSurvival(),
        eliminate_duplicates=True,
    )
    return GAOptimiser(algorithm, problem, seed=spec.ga.seed)


class GAOptimiser(PymooOptimiser):
    """pymoo's GA driven by ask and tell, its state the packed population (module docstring)."""

    def state(self) -> dict:
        algorithm = self.algorithm
        return {
            "pop": pack_population(algorithm.pop),
            "n_iter": algorithm.n_iter,
            "n_eval": algorithm.evaluator.n_eval,
            "rng_state": algorithm.random_state.bit_generator.state,
        }

    def restore(self, state: dict) -> None:
        require(state, ("pop", "n_iter", "n_eval", "rng_state"), optimiser="GA")
        algorithm = self.algorithm
        algorithm.evaluator.n_eval = state["n_eval"]
        algorithm.pop = unpack_population(state["pop"])
        algorithm.opt = filter_optimum(algorithm.pop, least_infeasible=True)  # what tell() had set
        algorithm.n_iter = state["n_iter"]
        algorithm.is_initialized = True
        algorithm.random_state.bit_generator.state = state["rng_state"]


def pack_population(pop: Population) -> dict:
    """{"X", "F", "G", "evaluated", "data"} of a population whose individuals share their attributes."""
    first = pop[0]
    keys, evaluated = sorted(first.data), sorted(first.evaluated)
    for individual in pop:
        if sorted(individual.data) != keys or sorted(individual.evaluated) != evaluated:
            raise ValueError("cannot pack a population whose individuals carry different attributes")
        if individual.H.size:
            raise ValueError("cannot pack a population with equality constraint values")
    return {
        "X": np.array([individual.X for individual in pop]),
        "F": np.array([individual.F for individual in pop]),
        "G": np.array([individual.G for individual in pop]),
        "evaluated": evaluated,
        "data": {key: np.array([individual.data[key] for individual in pop]) for key in keys},
    }


def unpack_population(packed: dict) -> Population:
    """The population `pack_population` packed: equal values, new objects."""
    individuals = []
    for i in range(packed["X"].shape[0]):
        individual = Individual(X=packed["X"][i].copy(), F=packed["F"][i].copy(), G=packed["G"][i].copy())
        for key, values in packed["data"].items():
            value = values[i]
            individual.data[key] = value.copy() if isinstance(value, np.ndarray) else value
        individual.evaluated = set(packed["evaluated"])
        individuals.append(individual)
    return Population.create(*individuals)
