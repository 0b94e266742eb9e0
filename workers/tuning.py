"""The GA of one job, one generation at a time: pymoo's ask/tell loop with a checkpoint after each.

Determinism. A run is fixed by its spec: the GA's generator is seeded from `ga.seed`, the sensor
noise from `scenario.seed`, and the engines are batch invariant (an individual's cost does not
depend on the others in its batch). To resume bit for bit, the checkpoint holds the algorithm's
state between generations: the population (decision vectors, costs and the per-individual
figures, packed as arrays by `workers._checkpoint`), the generation and evaluation counters, and
the generator's exact bit state; the current optimum is recomputed from the population as
pymoo's `tell()` computes it. A resume builds the algorithm afresh from the spec, calls pymoo's `setup()` (which
re-seeds the generator from `ga.seed`: the trap of a naive resume) and then overwrites the
generator's state with the checkpointed one, so the random stream continues where it stopped.
`minimize()` is never used: it would call `setup()` again.

Checkpoints are pickles of pymoo and numpy objects. They are read only from the job store,
which is trusted like the code itself, and only by the same software versions that wrote them.
"""

from __future__ import annotations

import functools
import pickle
import platform
import time
from collections.abc import Callable

import numpy as np
from pymoo.algorithms.soo.nonconvex.ga import GA, FitnessSurvival, comp_by_cv_and_fitness
from pymoo.core.termination import NoTermination
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.operators.selection.tournament import TournamentSelection
from pymoo.util.optimum import filter_optimum

from ._checkpoint import pack_population, unpack_population
from .errors import IncompatibleCheckpoint, InvalidSpec
from .problem import GainLayout, TuningProblem
from .records import HistoryRow, TuningResult
from .spec import GASpec, JobSpec, spec_hash
from .validation import build_scenario
from .versions import PACKAGE, distribution_version

__all__ = ["Tuner", "run", "make_algorithm", "software_versions", "provenance"]

_CHECKPOINT_FORMAT = 1


def software_versions() -> dict[str, str]:
    """Versions that decide a run's numbers: a checkpoint resumes only under the same ones."""
    return dict(_software_versions())


@functools.lru_cache(maxsize=1)
def _software_versions() -> tuple[tuple[str, str], ...]:
    # importlib.metadata takes milliseconds; the versions cannot change while the process runs
    return tuple((name, distribution_version(name)) for name in (PACKAGE, "numpy", "pymoo", "numba", "scipy"))


def provenance(spec: JobSpec) -> dict:
    """What produced a job's numbers: software versions, Python, and the robots' digests."""
    scenario = build_scenario(spec)
    model = scenario.model_robot
    return {
        **software_versions(),
        "python": platform.python_version(),
        "robot_digest": scenario.robot.digest(),
        "model_robot_digest": None if model is None else model.digest(),
    }


def make_algorithm(ga: GASpec) -> GA:
    """pymoo's GA with the spec's sizes: SBX crossover with probability `crossover_prob`, pymoo's
    polynomial mutation with its defaults, tournament selection, elitist (μ + λ) survival, duplicates
    eliminated. Fresh operators each time: pymoo's GA default arguments are shared instances."""
    return GA(
        pop_size=ga.population,
        sampling=FloatRandomSampling(),
        selection=TournamentSelection(func_comp=comp_by_cv_and_fitness),
        crossover=SBX(prob=ga.crossover_prob),
        mutation=PM(),
        survival=FitnessSurvival(),
        eliminate_duplicates=True,
    )


def _gains_dict(names: tuple[str, ...], gains: np.ndarray) -> dict[str, list[float]]:
    """{name: six per-joint values} of one individual's gains (G, 6)."""
    return {name: [float(v) for v in gains[i]] for i, name in enumerate(names)}


class Tuner:
    """The GA of one job. `step()` runs one generation and returns its history row; `checkpoint()`
    is the state to store after it; a `Tuner` built with that checkpoint continues bit for bit.

    The spec must have `ga.seed` set (`workers.validate_spec` draws one).
    """

    def __init__(self, spec: JobSpec, *, checkpoint: bytes | None = None):
        if spec.ga.seed is None:
            raise InvalidSpec([("ga.seed", "must be set before a run (workers.validate_spec draws one)")])
        self.spec = spec
        self.spec_hash = spec_hash(spec)
        self.layout = GainLayout.from_spec(spec)
        self.scenario = build_scenario(spec)
        self.problem = TuningProblem(self.layout, self.scenario)
        self.algorithm = make_algorithm(spec.ga)
        # setup() seeds the generator from ga.seed; a resume overwrites its state just below
        self.algorithm.setup(self.problem, termination=NoTermination(), seed=spec.ga.seed)
        self.generation = 0
        self._elapsed_before = 0.0
        if checkpoint is not None:
            self._restore(checkpoint)
        self._clock = time.perf_counter()

    @property
    def done(self) -> bool:
        """All `ga.generations` generations have run."""
        return self.generation >= self.spec.ga.generations

    @property
    def elapsed_s(self) -> float:
        """[s] compute time of this job so far, over all its attempts."""
        return self._elapsed_before + (time.perf_counter() - self._clock)

    def step(self) -> HistoryRow:
        """Run one generation (the first is the initial population) and return its history row."""
        if self.done:
            raise RuntimeError(f"all {self.spec.ga.generations} generations have run")
        algorithm = self.algorithm
        offspring = algorithm.ask()
        if offspring is not None and len(offspring) > 0:
            # ask() gives new individuals only, so the evaluator simulates every one of them
            algorithm.evaluator.eval(self.problem, offspring, algorithm=algorithm)
        else:  # mating found no new distinct individual: the population carries over unchanged
            offspring = None
        algorithm.tell(infills=offspring)
        self.generation += 1
        return self._row(offspring)

    def _best(self):
        return self.algorithm.opt[0]

    def _row(self, offspring) -> HistoryRow:
        """The history row after a generation whose simulated individuals are `offspring` (None: none)."""
        figures = self.problem.figures
        if offspring is None:
            costs, diverged = np.empty(0), np.empty(0, dtype=bool)
        else:  # in the order they were simulated: F (N, 1) and the figures (N, width) of each
            costs = offspring.get("F")[:, 0]
            diverged = figures.diverged(offspring.get("figures"))
        stable = costs[~diverged]
        best = self._best()
        return HistoryRow(
            generation=self.generation,
            evaluations=int(self.algorithm.evaluator.n_eval),
            best_cost=float(best.F[0]),
            mean_cost=float(np.mean(stable)) if stable.size else None,
            median_cost=float(np.median(stable)) if stable.size else None,
            n_diverged=int(diverged.sum()),
            best_gains=_gains_dict(self.layout.names, figures.gains(best.get("figures"))),
            elapsed_s=self.elapsed_s,
        )

    def result(self) -> TuningResult:
        """The best individual so far, as a finished job reports it."""
        best, figures = self._best(), self.problem.figures
        vector = best.get("figures")
        e_ms = figures.e_ms(vector)
        return TuningResult(
            cost=float(best.F[0]),
            e_ms=e_ms if np.isfinite(e_ms) else None,
            diverged=bool(figures.diverged(vector)),
            gains=_gains_dict(self.layout.names, figures.gains(vector)),
            torque_peak=[float(v) for v in figures.torque_peak(vector)],
            torque_rms=[float(v) for v in figures.torque_rms(vector)],
            at_bound=self.layout.at_bound(best.X),
            engine=self.scenario.engine,
            spec_hash=self.spec_hash,
        )

    # ------------------------------------------------------------------ checkpoints
    def checkpoint(self) -> bytes:
        """The state after the last generation, for `Tuner(spec, checkpoint=...)`."""
        algorithm = self.algorithm
        state = {
            "format": _CHECKPOINT_FORMAT,
            "versions": software_versions(),
            "spec_hash": self.spec_hash,
            "generation": self.generation,
            "elapsed_s": self.elapsed_s,
            "pop": pack_population(algorithm.pop),
            "n_iter": algorithm.n_iter,
            "n_eval": algorithm.evaluator.n_eval,
            "rng_state": algorithm.random_state.bit_generator.state,
        }
        return pickle.dumps(state, protocol=5)

    def _restore(self, blob: bytes) -> None:
        try:
            state = pickle.loads(blob)
        except Exception as exc:  # a truncated or foreign blob: say so rather than a pickle traceback
            raise IncompatibleCheckpoint(f"the checkpoint cannot be read: {exc}") from exc
        if not isinstance(state, dict) or state.get("format") != _CHECKPOINT_FORMAT:
            raise IncompatibleCheckpoint("the checkpoint has an unknown format")
        if state["spec_hash"] != self.spec_hash:
            raise IncompatibleCheckpoint("the checkpoint belongs to another spec")
        versions = software_versions()
        if state["versions"] != versions:
            changed = ", ".join(
                f"{name} {state['versions'].get(name)} -> {versions[name]}"
                for name in versions
                if state["versions"].get(name) != versions[name]
            )
            raise IncompatibleCheckpoint(
                f"the checkpoint was written by other software versions ({changed}); resubmit the spec to rerun it"
            )
        algorithm = self.algorithm
        algorithm.pop = unpack_population(state["pop"])
        algorithm.opt = filter_optimum(algorithm.pop, least_infeasible=True)  # what tell() had set
        algorithm.n_iter = state["n_iter"]
        algorithm.evaluator.n_eval = state["n_eval"]
        algorithm.is_initialized = True
        algorithm.random_state.bit_generator.state = state["rng_state"]
        self.generation = state["generation"]
        self._elapsed_before = state["elapsed_s"]


def run(
    spec: JobSpec, *, on_generation: Callable[[HistoryRow], None] | None = None
) -> tuple[list[HistoryRow], TuningResult]:
    """Run a whole job in this process, without a store: its history rows and its result."""
    tuner = Tuner(spec)
    history = []
    while not tuner.done:
        row = tuner.step()
        history.append(row)
        if on_generation is not None:
            on_generation(row)
    return history, tuner.result()
