"""`evaluate()` and `evaluate_scenarios()`: one batched closed-loop simulation of a whole population, on
one scenario or on several at once, on the scenarios' engine.

The loop itself is described in `sim.engines.numpy` (the reference) and docs/model.md, "The closed
loop and the cost"; the engines are listed in `sim.engines.MODULES`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from . import engines
from .cost import summarise
from .errors import InvalidParameter
from .scenario import Result, Scenario, Series, check_gains

__all__ = ["evaluate", "evaluate_scenarios"]

SHARED = ("controller", "fic_form", "engine", "sample_time", "integrator")
"""The keywords every scenario of one `evaluate_scenarios` call must agree on (with the number of samples):
they decide the kernel's code and its time step, not the data of a lane."""


def evaluate(scenario: Scenario, gains: Mapping[str, Any], *, series: bool = False) -> Result:
    """Simulate the closed loop for a population of gain sets and return its costs (Eq. 12), e_MS (Eq. 13),
    torque figures, effort and saturation.

    gains: each of `scenario.gain_names` -> (N, 6) per-joint gains [SI] (a (6,) array means N = 1).
    With `series`, the result also holds the time series (T = K samples) for plots.
    Individual k's figures do not depend on the other individuals of the batch, bit for bit.
    """
    if not isinstance(scenario, Scenario):
        raise InvalidParameter("scenario", "must be a sim.Scenario")
    return evaluate_scenarios((scenario,), gains, series=series)[0]


def evaluate_scenarios(
    scenarios: Iterable[Scenario], gains: Mapping[str, Any], *, series: bool = False
) -> tuple[Result, ...]:
    """Simulate every individual of a population on every scenario, all N·S closed loops in one engine call.

    scenarios: S `Scenario`s that agree on `SHARED` and on the number of samples K, and may differ
    in everything else (noise and its seed, the robot, the feedforward's model, the path, torque_ref);
    gains: as for `evaluate`, (N, 6) per name. Returns S `Result`s, one per scenario in order, each
    over the N individuals and bit for bit what `evaluate(scenario, gains)` returns for it alone.
    """
    scenarios = _checked_scenarios(scenarios)
    first = scenarios[0]
    checked = check_gains(first.controller, gains)
    prepared = [scenario.prepared for scenario in scenarios]
    K = prepared[0].t.shape[0]
    for index, one in enumerate(prepared[1:], start=1):
        if one.t.shape[0] != K:
            raise InvalidParameter(
                f"scenarios[{index}].duration", f"gives {one.t.shape[0]} samples, scenarios[0] {K}: they must agree"
            )
    engine = engines.load(first.engine)
    runs = engine.run(prepared, first.controller, checked, fic_form=first.fic_form, series=series)
    return tuple(
        _result(scenario, one, sums, recorded, series)
        for scenario, one, (sums, recorded) in zip(scenarios, prepared, runs, strict=True)
    )


def _checked_scenarios(scenarios) -> tuple[Scenario, ...]:
    if isinstance(scenarios, Scenario) or not isinstance(scenarios, Iterable):
        raise InvalidParameter("scenarios", "must be a sequence of sim.Scenario")
    scenarios = tuple(scenarios)
    if not scenarios:
        raise InvalidParameter("scenarios", "must hold at least one sim.Scenario")
    for index, scenario in enumerate(scenarios):
        if not isinstance(scenario, Scenario):
            raise InvalidParameter(f"scenarios[{index}]", "must be a sim.Scenario")
        for field in SHARED:
            value, expected = getattr(scenario, field), getattr(scenarios[0], field)
            if value != expected:
                raise InvalidParameter(
                    f"scenarios[{index}].{field}", f"is {value!r}, scenarios[0]'s {expected!r}: they must agree"
                )
    return scenarios


def _result(scenario: Scenario, prepared, sums, recorded, series: bool) -> Result:
    K = prepared.t.shape[0]
    out = summarise(sums, K, scenario.torque_reference)
    result_series = None
    if series:
        n = sums.cost_sum.shape[0]
        result_series = Series(
            t=prepared.t,
            X_ref=np.broadcast_to(prepared.X_ref[:, None, :], (K, n, 6)),
            psi_ref=np.broadcast_to(prepared.psi_ref[:, None, :], (K, n, 6)),
            **recorded,
        )
    return Result(engine=scenario.engine, samples=K, series=result_series, **out)
