"""The paper's comparison as one campaign: tune every controller, then evaluate the tuned gains.

A campaign tunes each `Variant` by GA on the spiral with sensor noise (one job per variant, run
in this process or on the service), then re-simulates the stored best gains of every job on
every path, over several noise seeds and without noise, on perturbed plants, and (with a sweep)
under other noise levels and friction. Every figure of the report is computed here from the
stored best gains; nothing is typed in by hand. Each re-simulation is a job spec (the job's own,
its scenario changed: `Tuned.spec_for`) handed to an `Evaluator` (`report.evaluation`): in this
process by default, or whatever the caller passes (the command line's helper, which may run them
on the service).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

import sim
from workers.spec.jobspec import JobSpec
from workers.tuning.validation import build_scenario

from .evaluation import Evaluated, Evaluator, LocalEvaluator
from .tuning import FinishedJob, LocalTuning, TuningBackend

__all__ = [
    "PATHS",
    "VARIANTS",
    "MAIN_VARIANTS",
    "PLANT_CHANGES",
    "SWEEP_NOISE",
    "SWEEP_FRICTION",
    "Variant",
    "Campaign",
    "Tuned",
    "Evaluation",
    "CampaignResult",
    "run_campaign",
    "evaluate_tuned",
]

PATHS = ("spiral", "square", "sine", "random")
PLANT_CHANGES = (-0.2, 0.2, 0.5)
"""Relative change of the plant's platform mass and inertia that the feedforward does not know."""
SWEEP_NOISE = (1e-4, 1e-3, 1e-2)
"""[rad] sensor noise levels of the sweep."""
SWEEP_FRICTION = (0.0, 100.0)
"""[N·m·s/rad] actuator friction levels of the sweep."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class Variant:
    """One controller as the campaign tunes it: its kind, FIC form, and the plant's friction b."""

    key: str
    label: str
    controller: str
    fic_form: str = "positional"
    friction: float | None = None  # [N·m·s/rad]; None: the campaign's friction


MAIN_VARIANTS = (
    Variant(key="pid", label="PID", controller="pid"),
    Variant(key="fic", label="FIC (positional)", controller="fic"),
    Variant(key="observer_pd", label="observer-PD", controller="observer_pd"),
    Variant(key="model_based", label="model-based", controller="model_based"),
)
VARIANTS = MAIN_VARIANTS + (
    Variant(key="fic_incremental", label="FIC (incremental)", controller="fic", fic_form="incremental"),
    Variant(
        key="fic_incremental_b100",
        label="FIC (incremental), b = 100",
        controller="fic",
        fic_form="incremental",
        friction=100.0,
    ),
)


@dataclasses.dataclass(frozen=True, kw_only=True)
class Campaign:
    """What a campaign runs. Defaults are the paper's: population 100, 20 generations, σ = 1e-3 rad.

    duration: [s] simulate only the first `duration` seconds of every path (None: whole paths);
    noise_seeds: sensor-noise realisations per evaluation (seeds 0 … noise_seeds-1);
    friction: [N·m·s/rad] actuator friction b of the plant (a variant may fix its own).
    """

    population: int = 100
    generations: int = 20
    seed: int = 1
    noise_std: float = 1e-3
    friction: float = 0.0
    noise_seeds: int = 10
    duration: float | None = None
    engine: str = "compiled"
    variants: tuple[Variant, ...] = VARIANTS

    def job_spec(self, variant: Variant, *, noise_std: float | None = None, friction: float | None = None) -> dict:
        """The job spec (JSON fields) that tunes `variant` on the spiral."""
        b = variant.friction if variant.friction is not None else (self.friction if friction is None else friction)
        scenario: dict[str, Any] = {
            "trajectory": "spiral",
            "noise_std": self.noise_std if noise_std is None else noise_std,
            "seed": 0,
            "fic_form": variant.fic_form,
            "engine": self.engine,
            "robot": {"b": b} if b else {},
        }
        if self.duration is not None:
            scenario["duration"] = self.duration
        return {
            "controller": variant.controller,
            "scenario": scenario,
            "ga": {"population": self.population, "generations": self.generations, "seed": self.seed},
        }


@dataclasses.dataclass(frozen=True, kw_only=True)
class Tuned:
    """A finished tuning job: its validated spec, its history rows and its result (JSON fields)."""

    variant: Variant
    spec: dict
    history: list[dict]
    result: dict
    job_id: int | str | None = None

    @classmethod
    def of(cls, variant: Variant, job: FinishedJob) -> Tuned:
        """The finished job's records as the JSON fields a report keeps (and `campaign.json` holds)."""
        return cls(
            variant=variant,
            job_id=job.job_id,
            spec=job.spec.model_dump(mode="json"),
            history=[row.model_dump(mode="json") for row in job.history],
            result=job.result.model_dump(mode="json"),
        )

    def gains(self) -> dict[str, np.ndarray]:
        """The best gains, name -> (6,) per-joint SI values."""
        return {name: np.array(values, dtype=float) for name, values in self.result["gains"].items()}

    @functools.cached_property
    def _own_scenario(self) -> sim.Scenario:
        return build_scenario(JobSpec.model_validate(self.spec))

    def scenario(self, **changes) -> sim.Scenario:
        """The job's own scenario with `changes` (e.g. another trajectory, seed or noise)."""
        return self._own_scenario.replace(**changes) if changes else self._own_scenario

    def spec_for(
        self, *, path: str, noise_std: float, seed: int | None, duration: float | None, plant_change: float = 0.0
    ) -> dict:
        """The job's spec (JSON fields) with its scenario changed to `path` with its default
        parameters, its first `duration` seconds, noise `noise_std` of `seed` (None: no noise); with
        a plant change, the plant's platform mass and inertia scaled by (1 + change) while the
        feedforward keeps the job's own robot as its model."""
        scenario = dict(
            self.spec["scenario"],
            trajectory=path,
            trajectory_params={},
            duration=duration,
            noise_std=0.0 if seed is None else noise_std,
            seed=0 if seed is None else seed,
        )
        if plant_change:
            own = self.scenario()
            plant = _plant(own.robot, plant_change)
            scenario["robot"] = {
                **scenario["robot"],
                "m_p": plant.m_p,
                "platform_inertia": plant.platform_inertia.tolist(),
            }
            believed = self.spec["scenario"].get("model_robot")
            scenario["model_robot"] = self.spec["scenario"]["robot"] if believed is None else believed
        return dict(self.spec, scenario=scenario)


@dataclasses.dataclass(frozen=True, kw_only=True)
class Evaluation:
    """One re-simulation of a tuned controller's best gains (N = 1).

    `condition` names the study ("nominal", "plant", "sweep"); `plant_change` the relative change of
    the platform's mass and inertia; `seed` None means no sensor noise.
    """

    variant: str
    job: str  # the spec hash of the tuning job whose gains ran
    path: str
    noise_std: float
    seed: int | None
    condition: str
    plant_change: float
    friction: float
    cost: float
    e_ms: float  # [deg²], inf if diverged
    diverged: bool
    torque_rms: float  # [N·m], max over the joints
    torque_peak: float  # [N·m], max over the joints


@dataclasses.dataclass(kw_only=True)
class CampaignResult:
    """Everything a report shows: the tuned jobs, every evaluation, and the series for the figures."""

    campaign: Campaign
    tuned: dict[str, Tuned]  # variant key -> job
    evaluations: list[Evaluation]
    series: dict[tuple[str, str, str], sim.Series]  # (variant, path, "clean" | "noisy") -> series of N = 1
    sweep: dict[tuple[float, float], dict[str, Tuned]]  # (σ, b) -> variant key -> job
    wall_time_s: float = 0.0

    def select(self, **fields) -> list[Evaluation]:
        """The evaluations whose fields equal the given values."""
        return [e for e in self.evaluations if all(getattr(e, k) == v for k, v in fields.items())]


def _plant(base: sim.Robot, change: float) -> sim.Robot:
    return base.replace(m_p=base.m_p * (1.0 + change), platform_inertia=base.platform_inertia * (1.0 + change))


def evaluate_tuned(
    tuned: Tuned,
    *,
    path: str,
    noise_std: float,
    seed: int | None,
    duration: float | None,
    plant_change: float = 0.0,
    series: bool = False,
    evaluator: Evaluator | None = None,
) -> Evaluated:
    """Re-simulate a job's best gains on `path` (`Tuned.spec_for`); `seed` None runs without noise.

    With a plant change, the plant's platform mass and inertia are scaled by (1 + change) while
    the feedforward keeps the job's own robot as its model. `evaluator`: who simulates (default:
    `LocalEvaluator`, this process).
    """
    spec = tuned.spec_for(path=path, noise_std=noise_std, seed=seed, duration=duration, plant_change=plant_change)
    return (evaluator or LocalEvaluator()).run(spec, tuned.result["gains"], series=series)


def _record(tuned: Tuned, result: Evaluated, **fields) -> Evaluation:
    return Evaluation(
        variant=tuned.variant.key,
        job=tuned.result["spec_hash"],
        cost=float(result.cost),
        e_ms=float(result.e_ms),
        diverged=bool(result.diverged),
        torque_rms=float(np.max(result.torque_rms)),
        torque_peak=float(np.max(result.torque_peak)),
        friction=float(tuned.scenario().robot.b),
        **fields,
    )


def _evaluate_seeds(tuned: Tuned, *, paths: Iterable[str], seeds: int, condition: str, evaluator, **at):
    """Without noise and with each of `seeds` noise seeds on each path; `at`: noise_std, duration
    and plant_change (default 0) of the runs."""
    out = []
    change = at.get("plant_change", 0.0)
    for path in paths:
        for seed in [None, *range(seeds)]:
            result = evaluate_tuned(tuned, path=path, seed=seed, evaluator=evaluator, **at)
            noise_std = 0.0 if seed is None else at["noise_std"]
            fields = {
                "path": path,
                "noise_std": noise_std,
                "seed": seed,
                "condition": condition,
                "plant_change": change,
            }
            out.append(_record(tuned, result, **fields))
    return out


def _tune(backend: TuningBackend, jobs: list[tuple[Variant, dict]], log) -> list[Tuned]:
    start = time.perf_counter()

    def done(index):
        variant, spec = jobs[index]
        condition = f"σ = {spec['scenario']['noise_std']:g} rad, b = {spec['scenario']['robot'].get('b', 0.0):g}"
        log(f"  tuned {variant.label:<28} {condition:<24} ({time.perf_counter() - start:6.1f} s)")

    finished = backend.tune([spec for _, spec in jobs], on_done=done)
    return [Tuned.of(variant, job) for (variant, _), job in zip(jobs, finished, strict=True)]


def run_campaign(
    campaign: Campaign,
    *,
    backend: TuningBackend | None = None,
    evaluator: Evaluator | None = None,
    sweep: bool = False,
    log: Callable[[str], None] = lambda line: None,
) -> CampaignResult:
    """Tune every variant (by `backend`, default in this process), then evaluate the tuned gains
    (by `evaluator`, default in this process); with `sweep`, also under other conditions."""
    backend = backend or LocalTuning()
    evaluator = evaluator or LocalEvaluator()
    start = time.perf_counter()
    conditions = [(campaign.noise_std, campaign.friction)]
    if sweep:
        conditions += [(s, b) for s in SWEEP_NOISE for b in SWEEP_FRICTION if (s, b) != conditions[0]]
    jobs: list[tuple[Variant, dict]] = [(v, campaign.job_spec(v)) for v in campaign.variants]
    sweep_keys: list[tuple[float, float]] = []
    for noise_std, friction in conditions[1:]:
        for variant in MAIN_VARIANTS:
            jobs.append((variant, campaign.job_spec(variant, noise_std=noise_std, friction=friction)))
            sweep_keys.append((noise_std, friction))
    log(f"tuning {len(jobs)} jobs (population {campaign.population}, {campaign.generations} generations)")
    tuned_all = _tune(backend, jobs, log)
    tuned = {t.variant.key: t for t in tuned_all[: len(campaign.variants)]}
    sweep_jobs: dict[tuple[float, float], dict[str, Tuned]] = {}
    if sweep:
        sweep_jobs[conditions[0]] = {k: tuned[k] for k in (v.key for v in MAIN_VARIANTS) if k in tuned}
        for key, job in zip(sweep_keys, tuned_all[len(campaign.variants) :], strict=True):
            sweep_jobs.setdefault(key, {})[job.variant.key] = job

    log("evaluating the tuned gains")
    evaluations: list[Evaluation] = []
    series: dict[tuple[str, str, str], sim.Series] = {}
    d = campaign.duration
    for key, job in tuned.items():
        evaluations += _evaluate_seeds(
            job,
            paths=PATHS,
            noise_std=campaign.noise_std,
            seeds=campaign.noise_seeds,
            duration=d,
            condition="nominal",
            evaluator=evaluator,
        )
        for change in PLANT_CHANGES:
            evaluations += _evaluate_seeds(
                job,
                paths=("spiral",),
                noise_std=campaign.noise_std,
                seeds=campaign.noise_seeds,
                duration=d,
                condition="plant",
                plant_change=change,
                evaluator=evaluator,
            )
        for path in PATHS:
            series[(key, path, "clean")] = evaluate_tuned(
                job, path=path, noise_std=0.0, seed=None, duration=d, series=True, evaluator=evaluator
            ).series
            series[(key, path, "noisy")] = evaluate_tuned(
                job, path=path, noise_std=campaign.noise_std, seed=0, duration=d, series=True, evaluator=evaluator
            ).series
    for (noise_std, _), jobs_at in sweep_jobs.items():
        for job in jobs_at.values():
            evaluations += _evaluate_seeds(
                job,
                paths=("spiral", "square"),
                noise_std=noise_std,
                seeds=campaign.noise_seeds,
                duration=d,
                condition="sweep",
                evaluator=evaluator,
            )
    return CampaignResult(
        campaign=campaign,
        tuned=tuned,
        evaluations=evaluations,
        series=series,
        sweep=sweep_jobs,
        wall_time_s=time.perf_counter() - start,
    )


def mean_std(values: Sequence[float]) -> tuple[float, float]:
    """Mean and (population) standard deviation; inf when any value is inf (a diverged run)."""
    array = np.asarray(values, dtype=float)
    if array.size == 0:
        return math.nan, math.nan
    if not np.all(np.isfinite(array)):
        return math.inf, math.inf
    return float(array.mean()), float(array.std())
