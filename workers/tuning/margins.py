"""A job's stability margins and gain drift of given gains, as its result and front report them.

The one place `workers` calls `sim.margins`: `loop_margins` for a batch of gain sets (a pareto
front's points in one call), `gain_drift` for one (a result's). Both run on the job's nominal
scenario (`workers.tuning.scenarios.build_scenario`: its own path, noise and plant), the margins
at the spec's `margins.pose_step`, the drift on the spec's engine. What sim returns becomes the
records of `workers.spec.margins` (non-finite numbers as null), so a result stored as JSON reads
back equal and `verify` compares the same numbers.

A scenario whose measurement delay exceeds `sim.names.MAX_MARGIN_DELAY_SAMPLES` has no linearised
margins (`margins_computed` says so): its results and front points keep `margins: null`, the
drift is still measured, and the job's warnings say why (`workers.runtime.outcome`).

They are computed once, when a job ends: the tuner's result has them (`with_margins`) and its
last front each point's (`front_with_margins`), so the generations pay nothing for them and the
fronts of the generations before have none. The last generation's best starts computing them as
soon as it is known (`start_margins`, in a thread of its own), beside the main thread's last
validation, history row and drift: they are numpy's and LAPACK's work, which leave the GIL, and the
engine's calls leave it too, so the job's end waits for the longer of the two, not for both. A
pareto job's result is one of its front's points: the two share each gain set's margins, computed
for whichever asks first (`_known`, held while the job's scenario lives), which are the same
numbers either way, since a gain set's margins do not depend on the others computed beside it.
"""

from __future__ import annotations

import os
import weakref
from collections.abc import Mapping, Sequence
from concurrent.futures import Future, wait

import numpy as np

import sim
from sim import margins as sim_margins
from sim.names import MAX_MARGIN_DELAY_SAMPLES
from sim.threads import ThreadPool

from ..spec.jobspec import JobSpec
from ..spec.jsonable import finite_json
from ..spec.margins import GainDrift, LoopMargins
from ..spec.records import FrontPoint, TuningResult

__all__ = ["loop_margins", "gain_drift", "with_margins", "front_with_margins", "margins_computed", "start_margins"]


def margins_computed(scenario: sim.Scenario) -> bool:
    """Whether `scenario`'s loops get margins: its measurement delay is at most
    `sim.names.MAX_MARGIN_DELAY_SAMPLES` (a longer one makes the linearised loop too large to check)."""
    return scenario.delay_samples <= MAX_MARGIN_DELAY_SAMPLES


def _stacked(gains: np.ndarray) -> np.ndarray:
    """(N, G, 6) per-joint SI gains of `gains` (N, G, 6) or (G, 6)."""
    gains = np.asarray(gains, dtype=float)
    return gains[None] if gains.ndim == 2 else gains


def _by_name(spec: JobSpec, gains: np.ndarray) -> dict[str, np.ndarray]:
    """name -> (N, 6) per-joint SI gains, the engines' form, of `gains` (N, G, 6)."""
    return {name: gains[:, i, :] for i, name in enumerate(spec.gain_names)}


def loop_margins(spec: JobSpec, scenario: sim.Scenario, gains: np.ndarray) -> list[LoopMargins]:
    """The margins of each gain set of `gains` (N, G, 6) [SI per joint, the spec's gain order] or
    (G, 6), in order, on `scenario` (the job's nominal one) at the spec's pose step: one batched
    `sim.margins.loop_margins` call."""
    stacked = _stacked(gains)
    if stacked.shape[0] == 0:
        return []
    found = sim_margins.loop_margins(
        scenario.robot,
        scenario,
        scenario.controller,
        _by_name(spec, stacked),
        pose_step=spec.margins.pose_step,
    )
    return [LoopMargins.model_validate(_numbered(finite_json(margins))) for margins in found]


_known: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""scenario -> {(pose step, gain names, the gain set's bytes): its `LoopMargins`}, for `_shared`."""

KNOWN_MAX = 1024
"""Gain sets kept per scenario at most (a front is at most a population)."""


_pending: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""scenario -> {key as in `_known`: the `Future` of that gain set's `LoopMargins`}, for `start_margins`."""

_AHEAD = ThreadPool(1, "margins-ahead")


def _finish_pending() -> None:
    """Before a fork: the margins started and still computing are finished first, so that no thread is
    inside them (importing a module, holding a lock) when the process is copied. A worker pool's fork
    server has just run a generation (`workers.runtime.preload`); its children get the results."""
    futures = [future for started in list(_pending.values()) for future in list(started.values())]
    wait(futures)


os.register_at_fork(before=_finish_pending)


def _key(spec: JobSpec, gains: np.ndarray) -> tuple:
    """The key of one gain set (G, 6) in `_known` and `_pending`."""
    return spec.margins.pose_step, tuple(spec.gain_names), np.ascontiguousarray(gains).tobytes()


def start_margins(spec: JobSpec, scenario: sim.Scenario, gains: np.ndarray) -> None:
    """Start computing the margins of one gain set `gains` (G, 6) [SI per joint] on `scenario` in a
    thread of their own, for `with_margins` and `front_with_margins` to take when they ask for them
    (the same numbers as computed there: a gain set's margins do not depend on when or beside what).
    Nothing where the scenario has no margins or they are known or started already."""
    if not margins_computed(scenario):
        return
    gains = np.array(gains, dtype=float)
    key = _key(spec, gains)
    pending = _pending.setdefault(scenario, {})
    if key in pending or key in _known.get(scenario, {}):
        return
    pending[key] = _AHEAD.submit(lambda: loop_margins(spec, scenario, gains[None])[0])


def _take_pending(scenario: sim.Scenario, known: dict) -> None:
    """Move the margins started on `scenario` (`start_margins`) into `known`, waiting for any still running
    (an error of theirs is raised here, as it would have been had they been computed here)."""
    started: dict[tuple, Future] = _pending.pop(scenario, {})
    for key, future in started.items():
        known[key] = future.result()


def _shared(spec: JobSpec, scenario: sim.Scenario, gains: np.ndarray) -> list[LoopMargins]:
    """`loop_margins` of `gains` (N, G, 6), computed only for the gain sets not yet computed on `scenario`."""
    known = _known.setdefault(scenario, {})
    _take_pending(scenario, known)
    keys = [_key(spec, one) for one in gains]
    missing = [i for i, key in enumerate(keys) if key not in known]
    if len(known) + len(missing) > KNOWN_MAX:
        known.clear()
        missing = list(range(len(keys)))
    if missing:
        for i, margins in zip(missing, loop_margins(spec, scenario, gains[missing]), strict=True):
            known[keys[i]] = margins
    return [known[key] for key in keys]


def _numbered(margins: dict) -> dict:
    """`margins` with its joints numbered 1…6, as the service numbers joints everywhere (sim's
    per-joint list is in joint order, its own `joint` field counting from 0)."""
    if margins.get("per_joint") is None:
        return margins
    joints = [{**joint, "joint": j} for j, joint in enumerate(margins["per_joint"], start=1)]
    return {**margins, "per_joint": joints}


def gain_drift(spec: JobSpec, scenario: sim.Scenario, gains: np.ndarray) -> GainDrift:
    """J and e_MS of one gain set `gains` (G, 6) [SI per joint] on `scenario` (the job's nominal
    one, nonlinear plant, its engine) under the loop-gain factors and one more sample of delay."""
    found = sim_margins.gain_drift(
        scenario.robot,
        scenario,
        scenario.controller,
        _by_name(spec, _stacked(gains)),
        engine=scenario.engine,
    )
    return GainDrift.model_validate(finite_json(found))


def _array(spec: JobSpec, gains: Mapping[str, Sequence[float]]) -> np.ndarray:
    """(G, 6) [SI per joint] of a record's gains (name -> six values), in the spec's gain order."""
    return np.array([gains[name] for name in spec.gain_names], dtype=float)


def with_margins(spec: JobSpec, scenario: sim.Scenario, result: TuningResult) -> TuningResult:
    """`result` with its gains' margins and drift on `scenario` (the job's nominal one)."""
    gains = _array(spec, result.gains)
    margins = _shared(spec, scenario, gains[None])[0] if margins_computed(scenario) else None
    return result.model_copy(update={"margins": margins, "drift": gain_drift(spec, scenario, gains)})


def front_with_margins(spec: JobSpec, scenario: sim.Scenario, points: list[FrontPoint]) -> list[FrontPoint]:
    """A front's `points` with each one's margins on `scenario` (the job's nominal one), all the
    points in one batched call."""
    if not points or not margins_computed(scenario):
        return points
    gains = np.stack([_array(spec, point.gains) for point in points])
    found = _shared(spec, scenario, gains)
    return [point.model_copy(update={"margins": margins}) for point, margins in zip(points, found, strict=True)]
