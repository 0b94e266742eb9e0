"""A stand-in for sim's multi-scenario evaluation, until sim has it: the one place workers reach it.

sim is to gain `Scenario(torque_ref=...)`, `Result.effort` and `Result.saturation` (docs/model.md,
"Effort and saturation") and `sim.evaluate_scenarios(scenarios, gains, *, series=False)`, every
individual on every scenario in one batched engine call. Until then this module gives workers the
same names with the same meaning: `make_scenario` builds a `sim.Scenario` and keeps its τ_ref
beside it, and `evaluate_scenarios` runs one `sim.evaluate` per scenario, with the time series, from
which it computes the effort and the saturated share exactly as defined:

- effort E = (1/(6K)) Σ_k Σ_j (τ_j(k)/τ_ref)², τ the applied (clipped) torque, τ_ref the scenario's
  torque_ref or else the robot's τ_max; NaN when neither is finite; inf for a diverged individual;
- saturation: the share of the samples simulated in which any joint's command was clipped at τ_max
  (the applied torque is then exactly ±τ_max); 0 when τ_max is infinite.

When sim has them, this module's body becomes `from sim import Scenario as make_scenario,
evaluate_scenarios`. Recording the series makes the stand-in slower than sim will be.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

import sim

__all__ = ["make_scenario", "evaluate_scenarios", "torque_ref"]


@dataclasses.dataclass(frozen=True)
class _Result(sim.Result):
    """`sim.Result` with effort (N,) [1] and saturation (N,) [share of samples]."""

    effort: np.ndarray | None = None
    saturation: np.ndarray | None = None


def make_scenario(*, torque_ref: float | None = None, **fields) -> sim.Scenario:
    """`sim.Scenario(**fields)` whose effort is normalised by `torque_ref` [N·m] (None: τ_max)."""
    scenario = sim.Scenario(**fields)
    if torque_ref is not None and not (math.isfinite(torque_ref) and torque_ref > 0.0):
        raise sim.InvalidParameter("torque_ref", f"must be a positive finite torque, got {torque_ref}")
    object.__setattr__(scenario, "torque_ref", torque_ref)  # sim.Scenario's field to be
    return scenario


def torque_ref(scenario: sim.Scenario) -> float:
    """τ_ref of the scenario's effort [N·m]: its torque_ref, or else its robot's τ_max (maybe inf)."""
    ref = getattr(scenario, "torque_ref", None)
    return scenario.robot.tau_max if ref is None else ref


_SHARED = ("controller", "fic_form", "engine", "sample_time", "integrator")


def evaluate_scenarios(
    scenarios: Sequence[sim.Scenario], gains: Mapping[str, Any], *, series: bool = False
) -> tuple[sim.Result, ...]:
    """Every individual of `gains` (name -> (N, 6) [SI]) on every scenario: one result per
    scenario, in order, each over the N individuals and as `sim.evaluate` gives it, plus effort
    and saturation. The scenarios must agree on controller, FIC form, engine, sample time,
    integrator and number of samples."""
    if not scenarios:
        raise sim.InvalidParameter("scenarios", "must hold at least one scenario")
    first = scenarios[0]
    for scenario in scenarios[1:]:
        for name in _SHARED:
            if getattr(scenario, name) != getattr(first, name):
                raise sim.InvalidParameter(name, "must be the same in every scenario of one evaluation")
        if scenario.reference.t.shape != first.reference.t.shape:
            raise sim.InvalidParameter("duration", "every scenario of one evaluation must have as many samples")
    return tuple(_evaluate(scenario, gains, series=series) for scenario in scenarios)


def _evaluate(scenario: sim.Scenario, gains: Mapping[str, Any], *, series: bool) -> _Result:
    result = sim.evaluate(scenario, gains, series=True)
    tau = result.series.tau  # (K, N, 6) [N·m], NaN from the sample an individual diverged on
    simulated = np.arange(result.samples)[:, None] < result.diverged_at[None, :]  # (K, N)
    tau_max, ref = scenario.robot.tau_max, torque_ref(scenario)
    if math.isfinite(ref):
        with np.errstate(invalid="ignore"):
            squares = np.where(simulated[:, :, None], (tau / ref) ** 2, 0.0)  # (K, N, 6)
        # one contiguous row per individual: its sum does not depend on the batch (batch invariance)
        rows = np.ascontiguousarray(np.moveaxis(squares, 1, 0)).reshape(squares.shape[1], -1)
        effort = np.where(result.diverged, np.inf, rows.sum(axis=1) / (6 * result.samples))
    else:
        effort = np.full(result.cost.shape, np.nan)
    if math.isfinite(tau_max):
        clipped = np.any(np.abs(np.nan_to_num(tau)) >= tau_max, axis=2) & simulated  # (K, N)
        saturation = clipped.sum(axis=0) / np.maximum(simulated.sum(axis=0), 1)
    else:
        saturation = np.zeros(result.cost.shape)
    fields = {f.name: getattr(result, f.name) for f in dataclasses.fields(sim.Result)}
    fields["series"] = result.series if series else None
    return _Result(**fields, effort=effort, saturation=saturation)
