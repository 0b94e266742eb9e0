"""The paper's genetic algorithm (`ga`): pymoo's GA, run on arrays (`ga_arrays`), checkpointed as
its population packed as arrays.

Construction: SBX crossover with probability `ga.crossover_prob`, pymoo's polynomial mutation with
its defaults, binary tournaments comparing violation then fitness, elitist (μ + λ) survival of the
best `ga.population`, duplicates eliminated: pymoo's `GA` with these operators, the same
individuals bit for bit, without its per-individual objects (`ga_arrays` says how).

Checkpoint: the population as a few stacked arrays, X (N, n_var), F (N, 1), G (N, C), one (N, …)
array per data key (the figure vectors of `TuningProblem`, pymoo's n_gen, n_iter and rank), and the
set of evaluated keys; beside it the counters and the generator's bit state. It is the layout the
GA had when pymoo's own objects ran it (`pack_population` of a pymoo `Population`), so the
checkpoints stored then resume here, and this GA's resume in pymoo's.
"""

from __future__ import annotations

import numpy as np
from pymoo.core.individual import Individual
from pymoo.core.population import Population
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM

from ...spec.jobspec import JobSpec
from ..problem import TuningProblem
from . import ga_arrays
from .base import Optimiser, not_started, require

__all__ = ["build", "GAOptimiser", "pack_population", "unpack_population"]

_EVALUATED = ["F", "G", "H", "figures"]  # what pymoo's evaluator marks an individual evaluated with


def build(spec: JobSpec, problem: TuningProblem) -> GAOptimiser:
    """The GA of `spec` (its `ga` sizes, crossover probability and seed) on `problem`."""
    return GAOptimiser(
        problem,
        population=spec.ga.population,
        crossover=SBX(prob=spec.ga.crossover_prob),
        mutation=PM(),
        seed=spec.ga.seed,
    )


class GAOptimiser(Optimiser):
    """pymoo's GA of `population` on `problem` with these operators, its generator seeded from `seed`
    as pymoo's `setup` seeds it (module docstring)."""

    def __init__(self, problem: TuningProblem, *, population: int, crossover, mutation, seed: int):
        self.problem = problem
        self.population = population
        self.crossover, self.mutation = crossover, mutation
        self.random_state = np.random.default_rng(seed)
        self.pop: ga_arrays.Population | None = None
        self.n_iter = 1  # pymoo's generation counter: the next generation's number
        self.n_eval = 0
        self._best: int | None = None

    @property
    def evaluations(self) -> int:
        return self.n_eval

    def step(self) -> np.ndarray | None:
        if self.pop is None:
            X = ga_arrays.sample(self.problem, self.population, self.random_state)
        else:
            X = ga_arrays.mate(
                self.problem, self.pop, self.population, self.crossover, self.mutation, self.random_state
            )
        offspring = None if X is None else self._evaluated(X)
        if self.pop is None:
            self.pop = offspring
        else:  # mating found no new distinct individual: the population alone survives
            merged = self.pop if offspring is None else ga_arrays.Population.merge(self.pop, offspring)
            self.pop = ga_arrays.survive(merged, self.population)
        self._best = ga_arrays.optimum(self.pop)
        self.n_iter += 1
        return None if offspring is None else offspring.figures

    def _evaluated(self, X: np.ndarray) -> ga_arrays.Population:
        # feasibility first: an individual the margin bound proves infeasible is ranked by its violation
        # alone (its objective only breaks ties, after the simulated ones'), so it need not be simulated
        computed = self.problem.simulate(X, spare_infeasible=True)
        n = len(X)
        G = np.empty((n, 0)) if computed.G is None else np.asarray(computed.G, dtype=np.float64).reshape(n, -1)
        generation = np.full(n, self.n_iter, dtype=np.int64)
        self.n_eval += n
        return ga_arrays.Population(
            X,
            np.asarray(computed.F, dtype=np.float64).reshape(n, -1),
            G,
            np.array(computed.vectors, dtype=np.float64),
            generation,
            generation.copy(),
        )

    def best(self) -> tuple[np.ndarray, np.ndarray]:
        """The optimum pymoo keeps: the feasible individual of lowest J, else the least infeasible."""
        if self._best is None:
            raise not_started(self)
        return self.pop.figures[self._best], self.pop.X[self._best]

    def state(self) -> dict:
        pop = self.pop
        data = {"figures": pop.figures.copy(), "n_gen": pop.n_gen.copy(), "n_iter": pop.n_iter.copy()}
        if pop.rank is not None:
            data["rank"] = pop.rank.copy()
        packed = {"X": pop.X.copy(), "F": pop.F.copy(), "G": pop.G.copy(), "evaluated": list(_EVALUATED)}
        return {
            "pop": {**packed, "data": data},
            "n_iter": self.n_iter,
            "n_eval": self.n_eval,
            "rng_state": self.random_state.bit_generator.state,
        }

    def restore(self, state: dict) -> None:
        require(state, ("pop", "n_iter", "n_eval", "rng_state"), optimiser="GA")
        packed = state["pop"]
        data = packed["data"]
        self.pop = ga_arrays.Population(
            np.array(packed["X"], dtype=np.float64),
            np.array(packed["F"], dtype=np.float64),
            np.array(packed["G"], dtype=np.float64).reshape(len(packed["X"]), -1),
            np.array(data["figures"], dtype=np.float64),
            np.array(data["n_gen"], dtype=np.int64),
            np.array(data["n_iter"], dtype=np.int64),
            None if "rank" not in data else np.array(data["rank"], dtype=np.int64),
        )
        self._best = ga_arrays.optimum(self.pop)
        self.n_iter = state["n_iter"]
        self.n_eval = state["n_eval"]
        self.random_state.bit_generator.state = state["rng_state"]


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
