"""What the study runs: its settings (`Study`), the controllers it compares (`Variant`, from the registry), the
conditions it tunes them under (`Condition`) and the job spec of each (`Study.spec`).

A condition is one controller tuned on one path at one noise level, perhaps with a realism
setting of the plant or sensor, or an RMS-torque limit; it is tuned once per GA seed, each job
robust over the study's tuning noise seeds and validated on the held-out seeds the workers draw.
Its gains are then evaluated on noise seeds that neither the tuning nor the validation saw.
"""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Any

from sim.controllers.registry import REGISTRY
from sim.names import PAPER_CONTROLLERS

__all__ = [
    "Variant",
    "variant",
    "PAPER_VARIANTS",
    "VARIANTS",
    "FOUR",
    "EXTRA_VARIANTS",
    "FRICTION_VARIANTS",
    "ALL_VARIANTS",
    "PLAN",
    "Condition",
    "Study",
    "REALISM",
    "PAPER_E_MS",
    "PAPER_GA",
]


@dataclasses.dataclass(frozen=True, kw_only=True)
class Variant:
    """One controller as a report tunes it: the sim controller, its feedforward and FIC form, and
    the plant's friction b [N·m·s/rad] it is tuned on (None: the condition's)."""

    key: str
    label: str
    short: str  # for rankings: "MB < OPD < PID < FIC"
    controller: str
    feedforward: str = "gravity"
    fic_form: str = "positional"
    friction: float | None = None

    @property
    def title(self) -> str:
        """Its controller's title in the registry ("model-based"), without form or feedforward."""
        return REGISTRY[self.controller].title


def _short(title: str) -> str:
    """A title's initials, a word in capitals whole: "observer-PD" -> "OPD", "model-based" -> "MB"."""
    return "".join(word if word.isupper() else word[0].upper() for word in re.split(r"[-\s]+", title) if word)


def variant(
    name: str, *, feedforward: str = "gravity", fic_form: str | None = None, friction: float | None = None
) -> Variant:
    """The variant of the registry's controller `name` (`sim.controllers.registry`): its title, with
    its form where it has several and its feedforward where it has one, and the friction."""
    definition = REGISTRY[name]
    form = fic_form or (definition.forms[0] if definition.forms else "positional")
    has_feedforward = "feedforward" in definition.tracks
    notes = ([form] if definition.forms else []) + ([feedforward] if has_feedforward else [])
    key = name
    if has_feedforward and feedforward != "gravity":
        key += f"_{feedforward}"
    if definition.forms and form != definition.forms[0]:
        key += f"_{form}"
    label = definition.title + (f" ({', '.join(notes)})" if notes else "")
    if friction is not None:
        key, label = f"{key}_b{friction:g}", f"{label}, b = {friction:g}"
    short = _short(definition.title) + (feedforward[0] if has_feedforward and feedforward != "gravity" else "")
    return Variant(
        key=key, label=label, short=short, controller=name, feedforward=feedforward, fic_form=form, friction=friction
    )


PAPER_VARIANTS = tuple(variant(name) for name in PAPER_CONTROLLERS)
"""The paper's four controllers (the registry's), as they are tuned by default."""

VARIANTS = (*PAPER_VARIANTS, variant("model_based", feedforward="full"))
"""The study's: the paper's four controllers, and the model-based one with the full inverse dynamics of Eq. 8."""

FOUR = tuple(v.key for v in PAPER_VARIANTS)
"""The keys of the paper's four controllers: those the study compares, ranks and claims about."""

EXTRA_VARIANTS = (variant("computed_torque"),)
"""Tuned beside the paper's four, never ranked with them: the textbook's computed torque, to say how far
the paper's best is from it."""

FRICTION = 100.0
"""[N·m·s/rad] the actuator friction b under which the paper's incremental FIC can settle (docs/model.md)."""

FRICTION_VARIANTS = (
    variant("pid", friction=FRICTION),
    variant("fic", fic_form="incremental", friction=FRICTION),
    variant("observer_pd", friction=FRICTION),
    variant("model_based", friction=FRICTION),
    variant("fic", fic_form="incremental", friction=0.0),
)
"""The friction part: the paper's four on one plant with b = `FRICTION`, the FIC in the paper's
incremental form, and that FIC tuned on the frictionless plant beside them (the simulation beside
its linear region's closed loop, `report.study.fic_loop`)."""

FRICTIONLESS_FIC = FRICTION_VARIANTS[-1].key

ALL_VARIANTS = (*VARIANTS, *EXTRA_VARIANTS, *FRICTION_VARIANTS)
"""Every variant a study may tune (looked up by key)."""

PLAN = 2
"""The plan of `Study`'s defaults: 1, the study of issue 25 (15 generations, the search on the
evaluation seeds, the random path tuned on its first 2 s); 2, issue 26's. A record says its plan, and
its page is rendered by the template of that plan (`report.study.page`)."""

PLAUSIBLE_NOISE = 1e-2
"""[rad] the largest joint-sensor noise taken as plausible: 0.57° per sample, five times a 10-bit
encoder's quantisation noise (2π/1024/√12 ≈ 1.8e-3 rad) and far beyond any encoder a robot is
controlled with."""

PAPER_GA = {"population": 100, "generations": 20}
"""The paper's GA budget per controller: its population and generations (the quick campaign's defaults)."""

PAPER_E_MS = {"pid": (55.0,), "fic": (20.0,), "observer_pd": (12.0,), "model_based": (4.0, 7.0)}
"""[deg²] the paper's e_MS on the spiral with noise (Fig. 8; model-based: 4 in the abstract, 7 in the text)."""

REALISM = {
    "coulomb": ({"robot": {"coulomb": 50.0}}, {"robot": {"coulomb": 200.0}}),
    "encoder": ({"encoder_resolution": 2 * math.pi / 4096}, {"encoder_resolution": 2 * math.pi / 1024}),
    "delay": ({"delay_samples": 1}, {"delay_samples": 3}),
    "actuator_lag": ({"robot": {"actuator_time_constant": 0.002}}, {"robot": {"actuator_time_constant": 0.01}}),
}
"""The realism settings of the sensitivity study, a milder and a stronger level each (scenario fields):
Coulomb friction 50 and 200 N·m; a 12- and a 10-bit encoder; a delay of 1 and 3 samples; an
actuator lag of 2 and 10 ms."""


def realism_label(setting: dict[str, Any]) -> str:
    """A scenario change as text, e.g. "delay_samples = 3" or "robot.coulomb = 200"."""
    parts = []
    for name, value in sorted(setting.items()):
        if isinstance(value, dict):
            parts += [f"robot.{k} = {v:g}" for k, v in sorted(value.items())]
        else:
            parts.append(f"{name} = {value:.4g}")
    return ", ".join(parts) or "none"


@dataclasses.dataclass(frozen=True, kw_only=True)
class Condition:
    """One tuning condition: `variant` (a `VARIANTS` key) tuned on `path` at noise `noise_std`
    [rad]; `setting`: a realism change of the scenario (JSON fields, as a sorted tuple of items so
    the condition can key a dict); `torque_rms_max` [N·m]: the RMS-torque limit, or None; `part`
    names the study part it belongs to ("map", "search", "operating", "effort", "sensitivity")."""

    part: str
    variant: str
    path: str
    noise_std: float
    setting: tuple = ()
    torque_rms_max: float | None = None

    @property
    def scenario_changes(self) -> dict[str, Any]:
        return {name: (dict(value) if isinstance(value, tuple) else value) for name, value in self.setting}

    def as_json(self) -> dict[str, Any]:
        return {
            "part": self.part,
            "variant": self.variant,
            "path": self.path,
            "noise_std": self.noise_std,
            "setting": self.scenario_changes,
            "torque_rms_max": self.torque_rms_max,
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Condition:
        return cls(
            part=data["part"],
            variant=data["variant"],
            path=data["path"],
            noise_std=data["noise_std"],
            setting=frozen_setting(data["setting"]),
            torque_rms_max=data["torque_rms_max"],
        )


def frozen_setting(setting: dict[str, Any]) -> tuple:
    """A scenario change (JSON fields) as a hashable, sorted tuple of items (nested dicts too)."""
    return tuple(
        sorted(
            (name, tuple(sorted(value.items())) if isinstance(value, dict) else value)
            for name, value in setting.items()
        )
    )


@dataclasses.dataclass(frozen=True, kw_only=True)
class Study:
    """The study's settings; the defaults are the committed study of docs/results.md.

    plan: which plan's parts and page (`PLAN`; a record without one is of plan 1);
    population, generations: the GA budget per job, the paper's (plan 1: 15 generations);
    ga_seeds: GA seeds per condition; ga_seeds_operating: at the operating point and (plan 2) at
    every σ of `focus_noise`, in every part but the search (one GA seed);
    tuning_seeds: the noise seeds every job tunes over (robust, mean); path_tuning_seeds: per path,
    the seeds instead of those (the random path's 10 s hold 10,000 samples of noise on one seed, more
    than the spiral's three seeds of 2 s, 6,000, so one seed averages its noise as well); evaluation_seeds: the noise
    seeds of every evaluation, disjoint from those and from the validation seeds the workers draw;
    map_variants: the variants of the ranking map (the full feedforward is in the operating point
    and the ablation); map_noise, paper_noise: [rad] σ of the ranking map and of the paper's-gains
    sweep; search_noise: [rad] the operating-point search's first grid, search_steps its refinements; duration: [s] cut
    every path to its first seconds (reduced runs; None: whole paths); tuning_duration: [s] per
    path, the part tuned on (the random path is long; it is evaluated whole); widen_rounds: how
    often a condition whose first GA seed's gains end at a bound is tuned again in a wider box
    (`conditions.tune_conditions`); widen_decades: by how much a box widens at that bound.
    Plan 2: search_seeds: the noise seeds the search scores its σ on, disjoint from the evaluation
    seeds (so the operating point is chosen on other runs than those it is reported on);
    plausible_noise: [rad] `PLAUSIBLE_NOISE`; random_noise: [rad] σ at which the random path is
    tuned whole beside the operating point's; friction_noise: [rad] σ of the friction part
    (`FRICTION_VARIANTS`, on the spiral); extra_variants: tuned in the map and at the operating point
    beside the four (`EXTRA_VARIANTS`); fallbacks: how often the search may fall back to its next
    σ when the operating point's own GA seeds diverge at the one it picked; search_gap: where that next
    σ lies more than this factor below the rejected one, the σ halfway between them is searched first
    (about the spacing the search's second refinement step leaves, 1.19).
    """

    plan: int = PLAN
    population: int = 100
    generations: int = 20
    ga_seeds: int = 3
    ga_seeds_operating: int = 5
    tuning_seeds: tuple[int, ...] = (0, 1, 2)
    path_tuning_seeds: tuple[tuple[str, tuple[int, ...]], ...] = (("random", (0,)),)
    evaluation_seeds: tuple[int, ...] = tuple(range(1000, 1010))
    map_noise: tuple[float, ...] = (1e-4, 1e-3, 1e-2, 3e-2)
    paper_noise: tuple[float, ...] = (0.0, 1e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1)
    map_paths: tuple[str, ...] = ("spiral", "square")
    map_variants: tuple[str, ...] = PAPER_CONTROLLERS
    paths: tuple[str, ...] = ("spiral", "square", "sine", "random")
    search_noise: tuple[float, ...] = (0.01, 0.03, 0.05, 0.1)
    search_steps: int = 2
    duration: float | None = None
    tuning_duration: tuple[tuple[str, float], ...] = ()
    widen_rounds: int = 1
    widen_decades: float = 1.0
    engine: str = "compiled"
    focus_noise: tuple[float, ...] = (1e-3, 1e-2)
    search_seeds: tuple[int, ...] = tuple(range(2000, 2010))
    plausible_noise: float = PLAUSIBLE_NOISE
    random_noise: tuple[float, ...] = (1e-3, 1e-2)
    friction_noise: tuple[float, ...] = (1e-3, 1e-2)
    extra_variants: tuple[str, ...] = tuple(v.key for v in EXTRA_VARIANTS)
    fallbacks: int = 8
    search_gap: float = 1.25

    def __post_init__(self):
        tuned = set(self.tuning_seeds).union(*(seeds for _, seeds in self.path_tuning_seeds))
        overlap = tuned & set(self.evaluation_seeds)
        if overlap:
            raise ValueError(f"evaluation_seeds must be disjoint from tuning_seeds, both hold {sorted(overlap)}")
        overlap = set(self.search_seeds) & (set(self.evaluation_seeds) | tuned)
        if overlap:
            raise ValueError(
                f"search_seeds must be disjoint from evaluation_seeds and tuning_seeds, both hold {sorted(overlap)}"
            )
        if self.ga_seeds < 1 or self.ga_seeds_operating < 1:
            raise ValueError("ga_seeds and ga_seeds_operating must be at least 1")
        if not self.search_gap > 1:
            raise ValueError(f"search_gap must be above 1, got {self.search_gap}")
        if not self.plausible_noise > 0:
            raise ValueError(f"plausible_noise must be above 0 rad, got {self.plausible_noise}")

    def variant(self, key: str) -> Variant:
        return next(v for v in ALL_VARIANTS if v.key == key)

    def seeds_at(self, noise_std: float, operating: float | None = None) -> int:
        """GA seeds of a condition at σ = `noise_std` [rad]: `ga_seeds_operating` at the operating
        point `operating` and at every σ of `focus_noise`, `ga_seeds` elsewhere."""
        if noise_std == operating or noise_std in self.focus_noise:
            return self.ga_seeds_operating
        return self.ga_seeds

    def tuned_seeds(self, path: str) -> tuple[int, ...]:
        """The noise seeds a job on `path` tunes over (`path_tuning_seeds`, else `tuning_seeds`)."""
        return dict(self.path_tuning_seeds).get(path, self.tuning_seeds)

    def tuned_duration(self, path: str) -> float | None:
        """[s] the part of `path` a job tunes on (None: all of it)."""
        own = dict(self.tuning_duration).get(path)
        if self.duration is None:
            return own
        return self.duration if own is None else min(own, self.duration)

    def spec(self, condition: Condition, *, ga_seed: int, bounds: dict[str, list[float]] | None = None) -> dict:
        """The job spec (JSON fields) that tunes `condition` with GA seed `ga_seed` in `bounds`
        (log10 boxes; None: the default box)."""
        variant = self.variant(condition.variant)
        scenario: dict[str, Any] = {
            "trajectory": condition.path,
            "noise_std": condition.noise_std,
            "seed": self.tuned_seeds(condition.path)[0],
            "feedforward": variant.feedforward,
            "fic_form": variant.fic_form,
            "engine": self.engine,
        }
        if variant.friction is not None:
            scenario["robot"] = {"b": variant.friction}
        duration = self.tuned_duration(condition.path)
        if duration is not None:
            scenario["duration"] = duration
        for name, value in condition.scenario_changes.items():
            scenario[name] = value
        spec: dict[str, Any] = {
            "controller": variant.controller,
            "scenario": scenario,
            "robust": {"noise_seeds": list(self.tuned_seeds(condition.path))},
            "ga": {"population": self.population, "generations": self.generations, "seed": ga_seed},
        }
        if bounds:
            spec["bounds"] = {name: list(box) for name, box in bounds.items()}
        if condition.torque_rms_max is not None:
            spec["constraints"] = {"torque_rms_max": condition.torque_rms_max}
        return spec
