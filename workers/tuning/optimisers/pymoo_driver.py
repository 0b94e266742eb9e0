"""A pymoo algorithm driven by ask and tell, one generation per `step()`, its state pickled.

`minimize()` is never used: it would call `setup()` again, which re-seeds the generator from
`ga.seed` (the trap of a naive resume). The state is the whole algorithm object but what the spec
rebuilds (problem, evaluator, termination, display), pickled: DE's and NSGA-II's populations with
their ranks, PSO's particles, velocities, personal and swarm bests and adapted weights, each
algorithm's generator. The GA replaces it with its population packed as arrays (`ga`).
"""

from __future__ import annotations

import io
import pickle

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.individual import Individual
from pymoo.core.termination import NoTermination

from .. import unpickle
from ..problem import TuningProblem
from .base import Front, Optimiser, not_started, require

__all__ = ["PymooOptimiser"]

# what a pymoo algorithm holds that the spec rebuilds (or that is no state of the search)
_REBUILT = frozenset({"problem", "evaluator", "termination", "display", "callback", "output", "history", "start_time"})

# An Individual's attributes; derivatives stay empty here (the problem gives none), and a
# dozen empty arrays and a config dict per individual are most of the time of pickling it.
_KEPT = ("_X", "_F", "_G", "_H", "_CV", "evaluated", "data")
_EMPTY = ("_dF", "_dG", "_dH", "_ddF", "_ddG", "_ddH")


def _individual(config, kept: tuple) -> Individual:
    # a checkpoint names this function by its module path: moving it needs a line in unpickle.MOVED_MODULES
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


class PymooOptimiser(Optimiser):
    """`algorithm` (a pymoo algorithm, not set up) on `problem`, its generator seeded from `seed`."""

    def __init__(self, algorithm: Algorithm, problem: TuningProblem, *, seed: int):
        self.algorithm = algorithm
        self.problem = problem
        # setup() seeds the generator from the seed; a resume overwrites its state in restore()
        algorithm.setup(problem, termination=NoTermination(), seed=seed)

    @property
    def evaluations(self) -> int:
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
        """The optimum pymoo keeps (its survival ranks as `ranking` does), or for a multi-objective
        algorithm the point of its front with the lowest J."""
        opt = self.algorithm.opt
        if opt is None or len(opt) == 0:
            raise not_started(self)
        index = 0 if len(opt) == 1 else int(np.argmin(opt.get("F")[:, 0]))
        return opt[index].get("figures"), opt[index].X

    def front(self) -> Front | None:
        """pymoo's non-dominated set (the least infeasible point if none is feasible); None for a
        single-objective problem, whose optimum is one point."""
        if self.problem.n_obj == 1:
            return None
        opt = self.algorithm.opt
        if opt is None or len(opt) == 0:
            raise not_started(self)
        return Front(opt.get("figures"), opt.get("F"), bool(np.all(opt.get("feas"))))

    def state(self) -> dict:
        algorithm = self.algorithm
        attributes = {key: value for key, value in vars(algorithm).items() if key not in _REBUILT}
        return {"algorithm": _dumps(attributes), "n_eval": algorithm.evaluator.n_eval}

    def restore(self, state: dict) -> None:
        require(state, ("algorithm", "n_eval"), optimiser=type(self.algorithm).__name__)
        self.algorithm.evaluator.n_eval = state["n_eval"]
        vars(self.algorithm).update(unpickle.loads(state["algorithm"]))
