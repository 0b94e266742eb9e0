"""CMA-ES with an exact checkpoint: `cma.CMAEvolutionStrategy` driven one generation at a time.

pymoo's CMAES cannot be checkpointed: it drops its `cma` state when pickled, and `cma` draws its
samples from numpy's global generator. Here the strategy draws from a generator of its own,
seeded from `ga.seed` (cma's `randn` option), and is pickled whole, generator included; every
call into `cma` also runs with numpy's global generator set to a state of this optimiser's (and
put back afterwards), so no draw of any other code in the process can change a run, nor a run
the process's other draws.

The run follows pymoo's CMAES: generation 1 is λ Latin-hypercube samples of the box, and the
strategy starts at their best with step size `sigma` in the box scaled to [0, 1]; each later
generation is λ samples of the strategy. It runs all `ga.generations` generations: its own
termination criteria are not consulted. Constraints rank as in pymoo's single-objective survival:
feasible individuals by the objective, then infeasible ones by their violation; CMA-ES sees only
that ranking (it is rank-based), as the f-values 0, 1, …, λ−1. The best so far is kept across
generations (CMA-ES is not elitist).
"""

from __future__ import annotations

import contextlib
import pickle

import cma
import numpy as np
from pymoo.operators.sampling.lhs import LHS

from . import unpickle
from .problem import TuningProblem

__all__ = ["CMAESOptimiser"]


class _Randn:
    """cma's `randn(*shape)` drawn from a numpy Generator (picklable, with its state)."""

    def __init__(self, generator: np.random.Generator):
        self.generator = generator

    def __call__(self, *shape):
        return self.generator.standard_normal(shape)


def _violation(G: np.ndarray | None, n: int) -> np.ndarray:
    """pymoo's constraint violation: Σ max(0, g) per individual (0 without constraints)."""
    return np.zeros(n) if G is None else np.maximum(G, 0.0).sum(axis=1)


def _ranking(F: np.ndarray, CV: np.ndarray) -> np.ndarray:
    """Positions (N,) of the individuals, feasible first by F (N, 1), then by CV; ties keep order."""
    infeasible = CV > 0.0
    order = np.lexsort((np.arange(len(CV)), np.where(infeasible, CV, F[:, 0]), infeasible))
    positions = np.empty(len(CV))
    positions[order] = np.arange(len(CV))
    return positions


class CMAESOptimiser:
    """CMA-ES on `problem` with λ = `population` and initial step `sigma` (share of the box)."""

    def __init__(self, problem: TuningProblem, *, population: int, sigma: float, seed: int):
        self.problem = problem
        self.population, self.sigma = population, sigma
        self.lower, self.width = problem.xl, problem.xu - problem.xl
        sampling, self._strategy_seed, global_seed = np.random.SeedSequence(seed).spawn(3)
        self._sampling = np.random.default_rng(sampling)
        self._global_state = np.random.RandomState(global_seed.generate_state(1)[0]).get_state()
        self.es: cma.CMAEvolutionStrategy | None = None
        self.n_eval = 0
        self._best: tuple[np.ndarray, np.ndarray, float, float] | None = None  # vector, x, f, cv

    @contextlib.contextmanager
    def _own_global_generator(self):
        outer = np.random.get_state()
        np.random.set_state(self._global_state)
        try:
            yield
        finally:
            self._global_state = np.random.get_state()
            np.random.set_state(outer)

    def _evaluate(self, X: np.ndarray):
        computed = self.problem.simulate(X)
        self.n_eval += X.shape[0]
        CV = _violation(computed.G, X.shape[0])
        self._keep_best(X, computed.F, CV, computed.vectors)
        return computed, CV

    def _keep_best(self, X, F, CV, vectors) -> None:
        i = int(np.argmin(_ranking(F, CV)))
        candidate = (vectors[i].copy(), X[i].copy(), float(F[i, 0]), float(CV[i]))
        if self._best is None or _better(candidate, self._best):
            self._best = candidate

    def step(self) -> np.ndarray:
        if self.es is None:  # the first generation: Latin-hypercube samples; the strategy starts at their best
            X = LHS().do(self.problem, self.population, random_state=self._sampling).get("X")
            computed, _ = self._evaluate(X)
            start = (self._best[1] - self.lower) / self.width
            options = {
                "popsize": self.population,
                "bounds": [0.0, 1.0],
                "randn": _Randn(np.random.default_rng(self._strategy_seed)),
                "seed": np.nan,  # cma's own seeding of the global generator is not used
                "verbose": -9,
                "verb_disp": 0,
                "verb_log": 0,
            }
            with self._own_global_generator():
                self.es = cma.CMAEvolutionStrategy(start.tolist(), self.sigma, options)
            return computed.vectors
        with self._own_global_generator():
            unit = np.array(self.es.ask())  # (λ, n_var) in [0, 1]
        X = self.lower + np.clip(unit, 0.0, 1.0) * self.width
        computed, CV = self._evaluate(X)
        with self._own_global_generator():
            self.es.tell(list(unit), _ranking(computed.F, CV).tolist())
        return computed.vectors

    def best(self) -> tuple[np.ndarray, np.ndarray]:
        return self._best[0], self._best[1]

    def state(self) -> dict:
        return {
            "es": pickle.dumps(self.es, protocol=5),
            "sampling": self._sampling.bit_generator.state,
            "global": self._global_state,
            "n_eval": self.n_eval,
            "best": self._best,
        }

    def restore(self, state: dict) -> None:
        self.es = unpickle.loads(state["es"])
        self._sampling.bit_generator.state = state["sampling"]
        self._global_state = state["global"]
        self.n_eval = state["n_eval"]
        self._best = state["best"]


def _better(a: tuple, b: tuple) -> bool:
    """Whether candidate a (vector, x, f, cv) ranks before b: feasible first by f, then by cv."""
    (_, _, fa, cva), (_, _, fb, cvb) = a, b
    if (cva > 0.0) != (cvb > 0.0):
        return cva <= 0.0
    return cva < cvb if cva > 0.0 else fa < fb
