"""CMA-ES (`cmaes`) with an exact checkpoint: `cma.CMAEvolutionStrategy` driven one generation at a time.

pymoo's CMAES cannot be checkpointed: it drops its `cma` state when pickled, and `cma` draws its
samples from numpy's global generator. Here the strategy draws from a generator of its own,
seeded from `ga.seed` (cma's `randn` option), and is pickled whole, generator included; every
call into `cma` also runs with numpy's global generator set to a state of this optimiser's (and
put back afterwards), so no draw of any other code in the process can change a run, nor a run
the process's other draws.

The run follows pymoo's CMAES: generation 1 is λ Latin-hypercube samples of the box, and the
strategy starts at their best with step size `sigma` in the box scaled to [0, 1]; each later
generation is λ samples of the strategy. It runs all `ga.generations` generations: its own
termination criteria are not consulted. Constraints rank as in pymoo's single-objective survival
(`ranking`): feasible individuals by the objective, then infeasible ones by their violation; CMA-ES
sees only that ranking (it is rank-based), as the f-values 0, 1, …, λ−1. The best so far is kept
across generations by the same ranking (CMA-ES is not elitist). Its options are those of
`workers.spec.algorithms.CMAESAlgorithm`.
"""

from __future__ import annotations

import contextlib
import pickle

import cma
import numpy as np
from pymoo.operators.sampling.lhs import LHS

from ...spec.jobspec import JobSpec
from .. import unpickle
from ..problem import TuningProblem
from . import ranking
from .base import Optimiser, not_started, require

__all__ = ["build", "CMAESOptimiser"]


def build(spec: JobSpec, problem: TuningProblem) -> CMAESOptimiser:
    """CMA-ES with λ = `ga.population`, the spec's initial step, seeded from `ga.seed`."""
    return CMAESOptimiser(problem, population=spec.ga.population, sigma=spec.algorithm.sigma, seed=spec.ga.seed)


class _Randn:
    """cma's `randn(*shape)` drawn from a numpy Generator (picklable, with its state). A checkpoint
    names this class by its module path: moving it needs a line in `unpickle.MOVED_MODULES`."""

    def __init__(self, generator: np.random.Generator):
        self.generator = generator

    def __call__(self, *shape):
        return self.generator.standard_normal(shape)


class CMAESOptimiser(Optimiser):
    """CMA-ES on `problem` with λ = `population` and initial step `sigma` (share of the box)."""

    def __init__(self, problem: TuningProblem, *, population: int, sigma: float, seed: int):
        self.problem = problem
        self.population, self.sigma = population, sigma
        self.lower, self.width = problem.xl, problem.xu - problem.xl
        sampling, self._strategy_seed, global_seed = np.random.SeedSequence(seed).spawn(3)
        self._sampling = np.random.default_rng(sampling)
        self._global_state = np.random.RandomState(global_seed.generate_state(1)[0]).get_state()
        self.es: cma.CMAEvolutionStrategy | None = None
        self._evaluations = 0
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

    @property
    def evaluations(self) -> int:
        return self._evaluations

    def _evaluate(self, X: np.ndarray):
        computed = self.problem.simulate(X)
        self._evaluations += X.shape[0]
        CV = ranking.violation(computed.G, X.shape[0])
        self._keep_best(X, computed.F, CV, computed.vectors)
        return computed, CV

    def _keep_best(self, X, F, CV, vectors) -> None:
        i = int(ranking.order(F[:, 0], CV)[0])
        candidate = (vectors[i].copy(), X[i].copy(), float(F[i, 0]), float(CV[i]))
        if self._best is None or ranking.precedes(candidate[2], candidate[3], self._best[2], self._best[3]):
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
            self.es.tell(list(unit), ranking.positions(computed.F[:, 0], CV).tolist())
        return computed.vectors

    def best(self) -> tuple[np.ndarray, np.ndarray]:
        if self._best is None:
            raise not_started(self)
        return self._best[0], self._best[1]

    def state(self) -> dict:
        return {
            "es": pickle.dumps(self.es, protocol=5),
            "sampling": self._sampling.bit_generator.state,
            "global": self._global_state,
            "n_eval": self._evaluations,
            "best": self._best,
        }

    def restore(self, state: dict) -> None:
        require(state, ("es", "sampling", "global", "n_eval", "best"), optimiser="CMA-ES")
        self.es = unpickle.loads(state["es"])
        self._sampling.bit_generator.state = state["sampling"]
        self._global_state = state["global"]
        self._evaluations = state["n_eval"]
        self._best = state["best"]
