"""The optimisers of a job, one generation at a time, each with an exact checkpoint of its state.

An optimiser runs one generation per `step()` and returns the figure vectors of the individuals
it simulated (None when it found none to simulate); `best()` is the individual it ranks first,
`front()` a pareto job's non-dominated set; `state()` is everything its next generations depend
on, and `restore(state)` on an optimiser built afresh from the same spec continues bit for bit.

- ga, de, pso, nsga2: pymoo's algorithms driven by ask/tell (`PymooOptimiser`). `minimize()` is
  never used: it would call `setup()` again, which re-seeds the generator from `ga.seed` (the trap
  of a naive resume). The GA's state is its population packed as arrays (`workers.tuning.packed`),
  its counters and its generator's bit state, as before spec version 2; the others' is the whole
  algorithm object but what is rebuilt from the spec (problem, evaluator, termination, display),
  pickled: DE's and NSGA-II's populations with their ranks, PSO's particles, velocities, personal
  and swarm bests and adapted weights, each algorithm's generator.
- cmaes: `workers.tuning.cmaes`, which drives `cma.CMAEvolutionStrategy` itself.
"""

from __future__ import annotations

import io
import pickle

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.algorithms.soo.nonconvex.de import DE
from pymoo.algorithms.soo.nonconvex.ga import GA, FitnessSurvival, comp_by_cv_and_fitness
from pymoo.algorithms.soo.nonconvex.pso import PSO
from pymoo.core.algorithm import Algorithm
from pymoo.core.individual import Individual
from pymoo.core.termination import NoTermination
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.operators.selection.tournament import TournamentSelection
from pymoo.util.optimum import filter_optimum

from ..spec.algorithms import CMAESAlgorithm, DEAlgorithm, GAAlgorithm, NSGA2Algorithm, PSOAlgorithm
from ..spec.jobspec import JobSpec
from . import unpickle
from .cmaes import CMAESOptimiser
from .packed import pack_population, unpack_population
from .problem import TuningProblem

__all__ = ["make_algorithm", "make_optimiser", "PymooOptimiser", "lexicographic_best"]


def make_algorithm(spec: JobSpec) -> Algorithm:
    """The pymoo algorithm of a spec's ga, de, pso or nsga2 optimiser, with fresh operators each
    time (pymoo's default arguments are shared instances).

    ga: SBX crossover with probability `ga.crossover_prob`, pymoo's polynomial mutation with its
    defaults, tournament selection, elitist (μ + λ) survival, duplicates eliminated: the paper's GA.
    """
    options, population = spec.algorithm, spec.ga.population
    if isinstance(options, GAAlgorithm):
        return GA(
            pop_size=population,
            sampling=FloatRandomSampling(),
            selection=TournamentSelection(func_comp=comp_by_cv_and_fitness),
            crossover=SBX(prob=spec.ga.crossover_prob),
            mutation=PM(),
            survival=FitnessSurvival(),
            eliminate_duplicates=True,
        )
    if isinstance(options, DEAlgorithm):
        return DE(
            pop_size=population,
            sampling=FloatRandomSampling(),
            variant=options.variant,
            F=options.F,
            CR=options.CR,
            jitter=options.jitter,
        )
    if isinstance(options, PSOAlgorithm):
        return PSO(
            pop_size=population,
            w=options.w,
            c1=options.c1,
            c2=options.c2,
            adaptive=options.adaptive,
            initial_velocity=options.initial_velocity,
            max_velocity_rate=options.max_velocity_rate,
            pertube_best=options.perturb_best,
        )
    if isinstance(options, NSGA2Algorithm):
        return NSGA2(
            pop_size=population,
            sampling=FloatRandomSampling(),
            crossover=SBX(eta=options.crossover_eta, prob=options.crossover_prob),
            mutation=PM(eta=options.mutation_eta),
            eliminate_duplicates=True,
        )
    raise ValueError(f"{options.name} is not a pymoo algorithm of this module")


def make_optimiser(spec: JobSpec, problem: TuningProblem):
    """The optimiser of the spec's `algorithm` on `problem`, seeded from `ga.seed`."""
    if isinstance(spec.algorithm, CMAESAlgorithm):
        return CMAESOptimiser(problem, population=spec.ga.population, sigma=spec.algorithm.sigma, seed=spec.ga.seed)
    return PymooOptimiser(make_algorithm(spec), problem, seed=spec.ga.seed, packed=spec.algorithm.name == "ga")


def lexicographic_best(F: np.ndarray, CV: np.ndarray) -> int:
    """Index of the first of (N,) candidates ranked feasible first by F (N, 1), then by CV (N,),
    the order of pymoo's single-objective survival; ties go to the first."""
    feasible = CV <= 0.0
    if feasible.any():
        return int(np.flatnonzero(feasible)[np.argmin(F[feasible, 0])])
    return int(np.argmin(CV))


# what a pymoo algorithm holds that the spec rebuilds (or that is no state of the search)
_REBUILT = frozenset({"problem", "evaluator", "termination", "display", "callback", "output", "history", "start_time"})

# An Individual's attributes; derivatives stay empty here (the problem gives none), and a
# dozen empty arrays and a config dict per individual are most of the time of pickling it.
_KEPT = ("_X", "_F", "_G", "_H", "_CV", "evaluated", "data")
_EMPTY = ("_dF", "_dG", "_dH", "_ddF", "_ddG", "_ddH")


def _individual(config, kept: tuple) -> Individual:
    individual = Individual.__new__(Individual)
    state = dict(zip(_KEPT, kept, strict=True))
    state.update({name: np.array([]) for name in _EMPTY})
    state["config"] = Individual.default_config() if config is None else config
    vars(individual).update(state)
    return individual


class _StatePickler(pickle.Pickler):
    """Pickles an Individual as its evaluated attributes (identity kept: shared ones stay shared)."""

    def reducer_override(self, obj):
        if type(obj) is not Individual or set(vars(obj)) != {*_KEPT, *_EMPTY, "config"}:
            return NotImplemented
        if any(getattr(obj, name).size for name in _EMPTY):
            return NotImplemented
        config = None if obj.config == Individual.default_config() else obj.config
        return _individual, (config, tuple(getattr(obj, name) for name in _KEPT))


def _dumps(value) -> bytes:
    buffer = io.BytesIO()
    _StatePickler(buffer, protocol=5).dump(value)
    return buffer.getvalue()


class PymooOptimiser:
    """A pymoo algorithm set up on the problem with `seed`. packed: checkpoint the population as
    arrays (the GA's fast form; its individuals all carry the same attributes)."""

    def __init__(self, algorithm: Algorithm, problem: TuningProblem, *, seed: int, packed: bool):
        self.algorithm = algorithm
        self.problem = problem
        self.packed = packed
        # setup() seeds the generator from the seed; a resume overwrites its state in restore()
        algorithm.setup(problem, termination=NoTermination(), seed=seed)

    @property
    def n_eval(self) -> int:
        return int(self.algorithm.evaluator.n_eval)

    def step(self) -> np.ndarray | None:
        algorithm = self.algorithm
        offspring = algorithm.ask()
        if offspring is not None and len(offspring) > 0:
            # ask() gives new individuals only, so the evaluator simulates every one of them
            algorithm.evaluator.eval(self.problem, offspring, algorithm=algorithm)
        else:  # mating found no new distinct individual: the population carries over unchanged
            offspring = None
        algorithm.tell(infills=offspring)
        return None if offspring is None else offspring.get("figures")

    def best(self) -> tuple[np.ndarray, np.ndarray]:
        """(figure vector, decision vector) of the best: the optimum pymoo keeps, or for a pareto
        job the point of its front with the lowest J."""
        opt = self.algorithm.opt
        index = 0 if len(opt) == 1 else int(np.argmin(opt.get("F")[:, 0]))
        return opt[index].get("figures"), opt[index].X

    def front(self) -> np.ndarray:
        """(M, width) figure vectors of the non-dominated set (the least infeasible one if none is feasible)."""
        return self.algorithm.opt.get("figures")

    def front_objectives(self) -> tuple[np.ndarray, bool]:
        """(F (M, n_obj) of the front, whether it is feasible)."""
        opt = self.algorithm.opt
        return opt.get("F"), bool(np.all(opt.get("feas")))

    def state(self) -> dict:
        algorithm = self.algorithm
        if self.packed:
            return {
                "pop": pack_population(algorithm.pop),
                "n_iter": algorithm.n_iter,
                "n_eval": algorithm.evaluator.n_eval,
                "rng_state": algorithm.random_state.bit_generator.state,
            }
        attributes = {key: value for key, value in vars(algorithm).items() if key not in _REBUILT}
        return {"algorithm": _dumps(attributes), "n_eval": algorithm.evaluator.n_eval}

    def restore(self, state: dict) -> None:
        algorithm = self.algorithm
        algorithm.evaluator.n_eval = state["n_eval"]
        if not self.packed:
            vars(algorithm).update(unpickle.loads(state["algorithm"]))
            return
        algorithm.pop = unpack_population(state["pop"])
        algorithm.opt = filter_optimum(algorithm.pop, least_infeasible=True)  # what tell() had set
        algorithm.n_iter = state["n_iter"]
        algorithm.is_initialized = True
        algorithm.random_state.bit_generator.state = state["rng_state"]
