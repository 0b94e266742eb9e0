"""The study's evaluations: gain sets re-simulated on a path over the evaluation noise seeds, all
of them in one batched engine call (`evaluate`), and the end-effector figures of Figs. 9 and 11
(`end_effector_errors`).

Each evaluation starts from a job spec (the tuning job's own, or a minimal one for the paper's
gains) and changes its scenario: the path (whole, or the study's cut), σ and seed, a realism
setting, the feedforward, and for the ablation the controller (model-based gains run as the
observer-PD they contain). What it returns and what the record keeps are plain lists, so that a
test can recompute any of them from the stored gains.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

import sim
from workers.spec.jobspec import JobSpec
from workers.tuning.scenarios import build_scenario

from .paper import PAPER_CONTROLLERS, TABLE_4

__all__ = ["evaluate", "evaluation_scenarios", "rerun", "end_effector_errors", "running_rms"]


def _changed_spec(
    spec: Mapping[str, Any],
    *,
    path: str,
    duration: float | None,
    changes: Mapping[str, Any] | None = None,
    controller: str | None = None,
    feedforward: str | None = None,
) -> dict[str, Any]:
    out = copy.deepcopy(dict(spec))
    scenario = out.setdefault("scenario", {})
    scenario.update(trajectory=path, trajectory_params={}, duration=duration)
    for name, value in (changes or {}).items():
        if name == "robot":
            scenario["robot"] = {**scenario.get("robot", {}), **value}
        else:
            scenario[name] = value
    if feedforward is not None:
        scenario["feedforward"] = feedforward
    if controller is not None:
        out["controller"] = controller
    for name in ("robust", "validation", "constraints", "objective", "bounds", "algorithm"):
        out.pop(name, None)  # an evaluation is the nominal scenario of one seed: none of these apply
    return out


def evaluation_scenarios(
    spec: Mapping[str, Any],
    *,
    path: str,
    noise_std: float,
    seeds: Sequence[int | None],
    duration: float | None,
    changes: Mapping[str, Any] | None = None,
    controller: str | None = None,
    feedforward: str | None = None,
) -> list[sim.Scenario]:
    """The scenarios of one evaluation: `spec`'s (JSON fields) on `path` (its first `duration`
    seconds, None: whole), with noise `noise_std` [rad] of each seed (None: no noise), with the
    scenario `changes` (JSON fields), and the controller and feedforward replaced if given."""
    base = _changed_spec(
        spec, path=path, duration=duration, changes=changes, controller=controller, feedforward=feedforward
    )
    base["scenario"]["noise_std"] = noise_std
    nominal = build_scenario(JobSpec.model_validate(base))
    return [nominal.replace(seed=0, noise_std=0.0) if s is None else nominal.replace(seed=s) for s in seeds]


def _stacked(gain_sets: Sequence[Mapping[str, Sequence[float]]]) -> dict[str, np.ndarray]:
    names = list(gain_sets[0])
    return {name: np.array([[float(v) for v in g[name]] for g in gain_sets]) for name in names}


def evaluate(
    spec: Mapping[str, Any], gain_sets: Sequence[Mapping[str, Sequence[float]]], **where: Any
) -> dict[str, list]:
    """Simulate N gain sets (name -> six per-joint SI values each) on S seeds in one engine call,
    on the scenarios `evaluation_scenarios(spec, **where)` builds (path, noise_std, seeds, duration,
    changes, controller, feedforward).

    Returns JSON fields, each (N, S) nested lists: e_ms [deg², None if diverged]; diverged_at [s,
    None if not]; torque_rms [N·m, the largest per-joint RMS torque].
    """
    scenarios = evaluation_scenarios(spec, **where)
    results = sim.evaluate_scenarios(scenarios, _stacked(gain_sets))
    ts = scenarios[0].sample_time
    n = len(gain_sets)
    e_ms = [[None if r.diverged[i] else float(r.e_ms[i]) for r in results] for i in range(n)]
    diverged_at = [[float(r.diverged_at[i] * ts) if r.diverged[i] else None for r in results] for i in range(n)]
    torque_rms = [[float(np.max(r.torque_rms[i])) for r in results] for i in range(n)]
    return {"e_ms": e_ms, "diverged_at": diverged_at, "torque_rms": torque_rms}


def rerun(entry: Mapping[str, Any], jobs: Mapping[str, Mapping[str, Any]]) -> dict[str, list]:
    """A recorded evaluation (of the study's record; not an end-effector one) simulated again from
    its stored gains: its jobs' (`jobs`: spec hash -> stored job) or the paper's Table 4. Returns
    what `evaluate` returns, to compare with the record's."""
    if entry["what"] == "paper":
        spec, gains = PAPER_CONTROLLERS[entry["variant"]][1], [TABLE_4[entry["variant"]]]
    else:
        found = [jobs[h] for h in entry["jobs"]]
        spec, gains = found[0]["spec"], [job["result"]["gains"] for job in found]
    return evaluate(
        spec,
        gains,
        path=entry["path"],
        noise_std=entry["noise_std"],
        seeds=entry["seeds"],
        duration=entry["duration"],
        changes=entry["changes"],
        controller=entry["controller"],
        feedforward=entry["feedforward"],
    )


def running_rms(t: np.ndarray, error: np.ndarray, window: float) -> np.ndarray:
    """The RMS of `error` (T,) over the last `window` seconds at each sample of `t` (T,) [s]
    (shorter at the start), NaN once the error is NaN (a diverged run)."""
    ts = float(t[1] - t[0]) if t.size > 1 else 1.0
    width = max(1, round(window / ts))
    squared = np.concatenate([[0.0], np.cumsum(np.where(np.isfinite(error), error, np.inf) ** 2)])
    index = np.arange(1, error.size + 1)
    start = np.maximum(index - width, 0)
    with np.errstate(invalid="ignore"):
        rms = np.sqrt((squared[index] - squared[start]) / (index - start))
    rms[~np.isfinite(rms)] = np.nan
    return rms


def end_effector_errors(
    spec: Mapping[str, Any],
    gains: Mapping[str, Sequence[float]],
    *,
    path: str,
    noise_std: float,
    seed: int | None,
    duration: float | None,
) -> tuple[np.ndarray, np.ndarray]:
    """One run's end-effector position error: t (T,) [s] and |X - X_ref| (T,) [m] (NaN after divergence)."""
    [scenario] = evaluation_scenarios(spec, path=path, noise_std=noise_std, seeds=[seed], duration=duration)
    result = sim.evaluate(scenario, _stacked([gains]), series=True)
    series = result.series
    error = np.linalg.norm(series.X[:, 0, :3] - series.X_ref[:, 0, :3], axis=1)
    return np.asarray(series.t), error
