"""`evaluate()`: one batched closed-loop simulation of a whole population, on the scenario's engine.

The loop itself is described in `sim.engines.numpy` (the reference) and docs/model.md, "The closed
loop and the cost"; the engines are listed in `sim.engines.MODULES`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from . import engines
from .cost import summarise
from .errors import InvalidParameter
from .scenario import Result, Scenario, Series, check_gains

__all__ = ["evaluate"]


def evaluate(scenario: Scenario, gains: Mapping[str, Any], *, series: bool = False) -> Result:
    """Simulate the closed loop for a population of gain sets and return its costs (Eq. 12), e_MS (Eq. 13)
    and torque effort.

    gains: each of `scenario.gain_names` -> (N, 6) per-joint gains [SI] (a (6,) array means N = 1).
    With `series`, the result also holds the time series (T = K samples) for plots.
    Individual k's figures do not depend on the other individuals of the batch, bit for bit.
    """
    if not isinstance(scenario, Scenario):
        raise InvalidParameter("scenario", "must be a sim.Scenario")
    checked = check_gains(scenario.controller, gains)
    prepared = scenario.prepared
    engine = engines.load(scenario.engine)
    sums, recorded = engine.run(prepared, scenario.controller, checked, fic_form=scenario.fic_form, series=series)
    K = prepared.t.shape[0]
    out = summarise(sums, K)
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
