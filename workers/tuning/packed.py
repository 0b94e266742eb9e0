"""A pymoo population as plain arrays, for checkpoints: fast to pickle, and rebuilt exactly.

Pickling pymoo's `Individual` objects one by one costs about 75 µs each (a dozen small arrays and
a config dict per individual): 8 ms a generation for 100 individuals, as much as the GA itself.
Between generations every individual of a GA population carries the same attributes, so the
population packs into a few stacked arrays: X (N, n_var), F (N, 1), one (N, …) array per data
key (the per-individual figures of `TuningProblem`, pymoo's n_gen, n_iter and rank), and the set
of evaluated keys. Constraint values are empty (the problem has none) and the constraint
violation is recomputed from them on demand, as pymoo does.
"""

from __future__ import annotations

import numpy as np
from pymoo.core.individual import Individual
from pymoo.core.population import Population

__all__ = ["pack_population", "unpack_population"]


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
