"""Who re-simulates a campaign's tuned gains: the `Evaluator` contract, what it answers
(`Evaluated`), and `LocalEvaluator`, which simulates in this process.

A campaign evaluates each tuned controller by handing the evaluator a job spec (JSON fields: the
job's own spec with its scenario changed, i.e. another path, noise seed or plant) and the tuned
gains; the evaluator simulates them once on that spec's nominal scenario. The command line passes
its own re-simulation helper (`app.cli.resimulate.Resimulator`, in process or through the
service's POST /evaluate), so `compare` re-simulates as `verify` and `plot` do; `LocalEvaluator`
is the default for the library.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any, Protocol

from workers.tuning.reevaluate import simulate
from workers.tuning.validation import parse_spec

__all__ = ["Evaluated", "Evaluator", "LocalRun", "LocalEvaluator"]


class Evaluated(Protocol):
    """One gain set simulated once: cost J [SI]; e_ms [deg², inf if it diverged]; diverged;
    torque_peak, torque_rms (6,) [N·m]; series: a `sim.Series` (T, 1, 6) when asked for."""

    cost: float
    e_ms: float
    diverged: bool
    torque_peak: Sequence[float]
    torque_rms: Sequence[float]
    series: Any


class Evaluator(Protocol):
    """Simulates gains (name -> six per-joint SI values) on the nominal scenario of a job spec."""

    def run(self, spec: Mapping[str, Any], gains: Mapping[str, Any], *, series: bool = False) -> Evaluated: ...


@dataclasses.dataclass(frozen=True)
class LocalRun:
    """`Evaluated` of a run in this process."""

    cost: float
    e_ms: float
    diverged: bool
    torque_peak: list[float]
    torque_rms: list[float]
    series: Any = None


class LocalEvaluator:
    """Simulates in this process: the spec's scenario as a worker builds it (`workers.simulate`), N = 1."""

    def run(self, spec: Mapping[str, Any], gains: Mapping[str, Any], *, series: bool = False) -> LocalRun:
        result = simulate(parse_spec(dict(spec)), gains, series=series)
        return LocalRun(
            cost=float(result.cost[0]),
            e_ms=float(result.e_ms[0]),
            diverged=bool(result.diverged[0]),
            torque_peak=result.torque_peak[0].tolist(),
            torque_rms=result.torque_rms[0].tolist(),
            series=result.series,
        )
