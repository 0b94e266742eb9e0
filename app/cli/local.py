"""Re-simulate a job's gains in this process, from its stored spec, without the service's help.

This is `hexarot-tune verify --local` and `plot --local`: the spec as the service stored it
(with its seed) becomes the same `sim.Scenario` a worker built (`workers.validation.build_scenario`),
and the gains are simulated with `sim.evaluate`, N = 1, on the engine the job reported. The
engines are batch invariant, so one individual alone gives the cost it had in its generation's
batch, bit for bit.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["LocalError", "simulate"]


class LocalError(ValueError):
    """The stored spec or gains could not be simulated here (e.g. written by another spec version)."""


def simulate(spec: Mapping[str, Any], gains: Mapping[str, Any], *, engine: str | None = None, series: bool = False):
    """`sim.Result` of one gain set on a job's spec.

    spec: the job's spec as JSON fields; gains: name -> six per-joint SI values; engine: the engine
    to use ("compiled" or "numpy"; None: the spec's). With `series`, the result holds the time
    series (T, 1, 6).
    """
    import numpy as np  # heavy: only the commands that simulate load numpy, numba and the plant

    import sim
    from workers.errors import InvalidSpec
    from workers.validation import build_scenario, parse_spec

    try:
        scenario = build_scenario(parse_spec(dict(spec)))
        if engine is not None and engine != scenario.engine:
            scenario = scenario.replace(engine=engine)
        return sim.evaluate(
            scenario, {name: np.asarray(values, dtype=float) for name, values in gains.items()}, series=series
        )
    except (InvalidSpec, sim.SimError) as exc:
        raise LocalError(f"cannot re-simulate the job here: {exc}") from exc
