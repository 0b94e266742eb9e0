"""The optimiser of one job, one generation at a time, with a checkpoint after each.

A `Tuner` builds the job's scenarios (`workers.tuning.scenarios`), its problem (`workers.tuning.problem`) and its
optimiser (`workers.tuning.optimisers.registry.make_optimiser`, which keeps the contract of
`workers.tuning.optimisers.base.Optimiser`). `step()` runs one generation, re-simulates the best so far on the
validation seeds when it changed, and returns the generation's history row; `result()` is the
best as a finished job reports it and `front()` a pareto job's non-dominated front.

The validation of a new best costs no call of its own: its lanes run in the engine call of the
next generation (`TuningProblem.fold`, `sim.evaluate_groups`), which `step()` runs ahead before
it returns the row; the next `step()` returns that generation's row. The optimiser is then a
generation ahead of the row returned, so the rows, `result()`, `front()` and the checkpoint read
the generation shown (its best, front, evaluations and the optimiser's state taken before the
generation ahead), never the optimiser's own. Only the last generation's new best is validated
alone. docs/architecture.md says how a kill between the two resumes.

Determinism. A run is fixed by its spec: the optimiser's generator is seeded from `ga.seed`, the
sensor noise from each scenario's seed, and the engines are batch invariant (an individual's
figures do not depend on the others in its batch). To resume bit for bit, the checkpoint holds
the optimiser's state between generations (its `state()`), the generation
counter, the validation of the best so far, and the compute time so far.

Checkpoints are pickles of pymoo, cma and numpy objects. They are read only from the job store,
which is trusted like the code itself, and only by the same software versions that wrote them:
another version, format or spec raises `IncompatibleCheckpoint`, and `Tuner.resume` then starts
the job afresh (its numbers would not be the same otherwise).
"""

from __future__ import annotations

import functools
import pickle
import platform
import time
from collections.abc import Callable

import numpy as np
from pymoo.indicators.hv import HV

import sim

from ..errors import IncompatibleCheckpoint, InvalidSpec
from ..spec.jobspec import JobSpec, spec_hash
from ..spec.records import FrontPoint, HistoryRow, TuningResult, ValidationResult
from ..versions import PACKAGE, distribution_version
from . import unpickle
from .margin_bound import with_reported_shortfall
from .margins import front_with_margins, start_margins, with_margins
from .metrics import Figures
from .optimisers.registry import make_optimiser
from .problem import GainLayout, TuningProblem
from .scenarios import build_scenario, build_scenarios, build_validation_scenarios

__all__ = ["Tuner", "run", "software_versions", "provenance"]

_CHECKPOINT_FORMAT = 2  # 1: before spec version 2 (a GA population without constraint values)


def software_versions() -> dict[str, str]:
    """Versions that decide a run's numbers: a checkpoint resumes only under the same ones."""
    return dict(_software_versions())


@functools.lru_cache(maxsize=1)
def _software_versions() -> tuple[tuple[str, str], ...]:
    # importlib.metadata takes milliseconds; the versions cannot change while the process runs
    names = (PACKAGE, "numpy", "pymoo", "cma", "numba", "scipy")
    return tuple((name, distribution_version(name)) for name in names)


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


def _gains_dict(names: tuple[str, ...], gains: np.ndarray) -> dict[str, list[float]]:
    """{name: six per-joint values} of one individual's gains (G, 6)."""
    return {name: [float(v) for v in gains[i]] for i, name in enumerate(names)}


class Tuner:
    """The optimiser of one job. `step()` runs one generation and returns its history row;
    `checkpoint()` is the state to store after it; a `Tuner` built with that checkpoint continues
    bit for bit.

    The spec must be validated (`workers.validate_spec` sets `ga.seed` and the validation seeds).
    `scenario` is the spec's own (nominal) scenario, `scenarios` the tuning set.
    """

    def __init__(self, spec: JobSpec, *, checkpoint: bytes | None = None):
        if spec.ga.seed is None:
            raise InvalidSpec([("ga.seed", "must be set before a run (workers.validate_spec draws one)")])
        self.spec = spec
        self.spec_hash = spec_hash(spec)
        self.layout = GainLayout.from_spec(spec)
        self.scenarios = build_scenarios(spec)
        self.scenario = self.scenarios[0] if spec.robust.is_nominal else build_scenario(spec)
        self.validation_scenarios = build_validation_scenarios(spec)
        self.figures = Figures(spec, self.scenarios)
        self.problem = TuningProblem(self.layout, self.figures, self.scenarios)
        self.optimiser = make_optimiser(spec, self.problem)
        self.generation = 0
        self._validated: tuple[bytes, tuple[float, ...]] | None = None  # (gains bytes, costs) of the best
        self._elapsed_before = self._elapsed_shown = 0.0
        # the generation shown (the last row's) and, when its best was new and not the last, the
        # next one run ahead with that best's validation: its figures, and the optimiser's state
        # before it (the checkpoint after the one shown)
        self._shown: tuple[tuple[np.ndarray, np.ndarray], object, int] | None = None
        self._ahead: tuple[np.ndarray | None] | None = None
        self._state: dict | None = None
        if checkpoint is not None:
            self._restore(checkpoint)
        self._clock = time.perf_counter()

    @classmethod
    def resume(cls, spec: JobSpec, checkpoint: bytes | None) -> tuple[Tuner, bool]:
        """(a Tuner, whether it resumed the checkpoint): a checkpoint this code cannot continue
        bit for bit (another format, spec or software version) gives a fresh Tuner instead."""
        if checkpoint is None:
            return cls(spec), False
        try:
            return cls(spec, checkpoint=checkpoint), True
        except IncompatibleCheckpoint:
            return cls(spec), False

    @property
    def done(self) -> bool:
        """All `ga.generations` generations have run."""
        return self.generation >= self.spec.ga.generations

    @property
    def elapsed_s(self) -> float:
        """[s] compute time of this job so far, over all its attempts."""
        return self._elapsed_before + (time.perf_counter() - self._clock)

    @property
    def pareto(self) -> bool:
        return self.spec.objective.kind == "pareto"

    def step(self) -> HistoryRow:
        """Run one generation (the first is the initial population) and return its history row.

        The row's `validation_cost` is of its best: when the best is new, its validation lanes run
        in the engine call of the next generation, which this step runs ahead (module docstring);
        the last generation's new best is validated in a call of its own.
        """
        if self.done:
            raise RuntimeError(f"all {self.spec.ga.generations} generations have run")
        if self._ahead is None:
            simulated = self.optimiser.step()
        else:  # run ahead by the step before, with that step's validation in its call
            (simulated,), self._ahead = self._ahead, None
        self._state = None  # the optimiser's own state is this generation's again
        self.generation += 1
        self._shown = self._showing()
        self._elapsed_shown = self.elapsed_s
        if self.done:  # the result's gains are known: their margins compute beside what is left to do
            start_margins(self.spec, self.scenario, self.figures.gains(self._best[0]))
        fields = self._row_fields(simulated)
        self._validate_best()
        return HistoryRow(**fields, validation_cost=self._validation_cost)

    def _showing(self) -> tuple[tuple[np.ndarray, np.ndarray], object, int]:
        """(best, front, evaluations) of the optimiser now: what the rows, `result()` and `front()` report until
        the next step (the optimiser itself may be a generation ahead)."""
        best = self.optimiser.best()
        front = self.optimiser.front() if self.pareto else None
        return (best[0].copy(), best[1].copy()), front, self.optimiser.evaluations

    @property
    def _best(self) -> tuple[np.ndarray, np.ndarray]:
        """(figure vector, decision vector) of the best shown; the optimiser's RuntimeError before
        the first generation."""
        return self.optimiser.best() if self._shown is None else self._shown[0]

    # ------------------------------------------------------------------ validation
    def _validate_best(self) -> None:
        """Re-simulate the best on the validation seeds, if it is not the one validated already:
        folded into the next generation's call, run ahead here, or alone after the last one."""
        if not self.validation_scenarios:
            return
        gains = self.figures.gains(self._best[0])
        key = gains.tobytes()
        if self._validated is not None and self._validated[0] == key:
            return
        results = None
        if not self.done:
            self._state = self.optimiser.state()  # the checkpoint after this generation, before the next
            self.problem.fold(self.validation_scenarios, gains[None])
            self._ahead = (self.optimiser.step(),)
            results = self.problem.take_folded()
        if results is None:  # the last generation, or the next one had nothing to simulate
            results = sim.evaluate_scenarios(self.validation_scenarios, self.layout.as_dict(gains[None]))
        self._validated = (key, tuple(float(r.cost[0]) for r in results))

    @property
    def _validation_costs(self) -> tuple[float, ...] | None:
        return None if self._validated is None else self._validated[1]

    @property
    def _validation_cost(self) -> float | None:
        costs = self._validation_costs
        return None if costs is None else float(np.mean(costs))

    # ------------------------------------------------------------------ rows, result, front
    def _front_figures(self) -> tuple[int, float, float] | tuple[None, None, None]:
        """(front size, hypervolume, lowest E) of a pareto job's front; Nones for other jobs."""
        if not self.pareto:
            return None, None, None
        front = self._shown[1]
        vectors = front.vectors
        stable = ~self.figures.diverged(vectors)
        points = front.objectives[stable] if front.feasible else front.objectives[:0]
        volume = float(HV(ref_point=np.array(self.spec.objective.reference_point))(points)) if len(points) else 0.0
        effort = self.figures.effort(vectors[stable])
        return len(vectors), volume, float(effort.min()) if effort.size else None

    def _row_fields(self, simulated: np.ndarray | None) -> dict:
        """The history row but its validation, after a generation whose simulated individuals'
        figures are `simulated`."""
        figures = self.figures
        if simulated is None:
            costs, diverged = np.empty(0), np.empty(0, dtype=bool)
        else:  # in the order they were simulated; those the margin bound spared count nowhere
            ran = figures.simulated(simulated)
            costs, diverged = figures.cost(simulated[ran]), figures.diverged(simulated[ran])
        stable = costs[~diverged]
        best = self._best[0]
        front_size, hypervolume, best_effort = self._front_figures()
        return dict(
            generation=self.generation,
            evaluations=self._shown[2],
            best_cost=float(figures.cost(best)),
            mean_cost=float(np.mean(stable)) if stable.size else None,
            median_cost=float(np.median(stable)) if stable.size else None,
            n_diverged=int(diverged.sum()),
            best_gains=_gains_dict(self.layout.names, figures.gains(best)),
            elapsed_s=self._elapsed_shown,
            objective_value=figures.objective_value(best),
            front_size=front_size,
            hypervolume=hypervolume,
            best_effort=best_effort,
            feasible=figures.feasible(best),
        )

    def result(self) -> TuningResult:
        """The best individual so far, as a finished job reports it, with its gains' stability
        margins and drift (`workers.tuning.margins`); a margin constraint it misses, by the larger of
        the bound's and its reported margins' shortfall (`workers.tuning.margin_bound`)."""
        vector, x = self._best
        figures, costs = self.figures, self._validation_costs
        reported = figures.reported(vector)
        result = TuningResult(
            **reported,
            gains=_gains_dict(self.layout.names, figures.gains(vector)),
            at_bound=self.layout.at_bound(x),
            engine=self.scenario.engine,
            spec_hash=self.spec_hash,
            validation=None
            if costs is None
            else ValidationResult(
                noise_seeds=list(self.spec.validation.noise_seeds),
                costs=list(costs),
                mean=float(np.mean(costs)),
                gap=float(np.mean(costs)) - reported["cost"],
            ),
        )
        return with_reported_shortfall(self.spec, with_margins(self.spec, self.scenario, result))

    def front(self) -> list[FrontPoint] | None:
        """A pareto job's non-dominated front so far, stable points only, sorted by J (None for
        other jobs); the last generation's with each point's margins, the others' without."""
        if not self.pareto:
            return None
        figures = self.figures
        if self.generation == 0:
            return []
        vectors = self._shown[1].vectors
        vectors = vectors[~figures.diverged(vectors)]
        keys = ("cost", "effort", "e_ms", "torque_peak", "torque_rms", "saturation")
        points = []
        for v in vectors:
            reported = figures.reported(v)
            fields = {key: reported[key] for key in keys}
            points.append(FrontPoint(**fields, gains=_gains_dict(self.layout.names, figures.gains(v))))
        points.sort(key=lambda point: (point.cost, point.effort))
        return front_with_margins(self.spec, self.scenario, points) if self.done else points

    # ------------------------------------------------------------------ checkpoints
    def checkpoint(self) -> bytes:
        """The state after the last generation, for `Tuner(spec, checkpoint=...)`."""
        state = {
            "format": _CHECKPOINT_FORMAT,
            "versions": software_versions(),
            "spec_hash": self.spec_hash,
            "generation": self.generation,
            "elapsed_s": self._elapsed_shown,
            "optimiser": self.optimiser.state() if self._state is None else self._state,
            "validated": self._validated,
        }
        return pickle.dumps(state, protocol=5)

    def _restore(self, blob: bytes) -> None:
        try:
            state = unpickle.loads(blob)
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
        self.optimiser.restore(state["optimiser"])
        self.generation = state["generation"]
        self._validated = state["validated"]
        self._elapsed_before = self._elapsed_shown = state["elapsed_s"]
        if self.generation > 0:
            self._shown = self._showing()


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
