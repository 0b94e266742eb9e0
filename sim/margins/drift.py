"""`gain_drift`: what a drift of the loop gains, or one more sample of delay, does on the nonlinear plant.

The gains that scale the feedback command (the registry's `loop_gains`) times each factor k, and
the nominal gains with `extra_delay` more samples of measurement delay, simulated on the scenario
itself (its path, noise, plant and engine) in one engine call (`sim.evaluate_groups`): the nominal
gains and the factors are one population on the scenario, the nominal gains alone a second group on
the delayed scenario, so the call runs the len(factors) + 2 loops it reports and no others. J is
Eq. 12 and e_MS Eq. 13 [deg²] as `sim.evaluate` reports them, bit for bit.
"""

from __future__ import annotations

import numpy as np

from ..controllers.registry import controller as declaration
from ..errors import InvalidParameter
from ..names import MAX_DELAY_SAMPLES
from ..simulate import evaluate_groups
from .loop import gain_sets

__all__ = ["gain_drift", "FACTORS"]

FACTORS = (0.5, 0.8, 1.25, 2.0)
"""The loop-gain factors of the issue: a drift of the gains down to half and up to twice."""


def _figures(result, i: int) -> dict:
    e_ms = float(result.e_ms[i])
    return {
        "J": float(result.cost[i]),
        "e_ms": e_ms if np.isfinite(e_ms) else None,
        "diverged": bool(result.diverged[i]),
    }


def gain_drift(robot, scenario, controller: str, gains, *, factors=FACTORS, extra_delay: int = 1, engine=None) -> dict:
    """J and e_MS of one gain set with its loop gains times each of `factors`, and with `extra_delay`
    more samples of delay, on `scenario` with `robot` (None: its own), `controller` and `engine` (None:
    the scenario's). gains: (p,) or (p, 6) [SI] in the controller's gain order, or a mapping name ->
    scalar or (6,). Returns {"factors": [{"k", "J", "e_ms", "diverged"}, …], "extra_delay": {"samples",
    "J", "e_ms", "diverged"}, "nominal": {"J", "e_ms", "diverged"}}; e_ms None where it diverged."""
    definition = declaration(controller)
    sets = gain_sets(controller, gains)
    if sets.shape[0] != 1:
        raise InvalidParameter("gains", f"must be one gain set, got {sets.shape[0]}")
    try:
        factors = [float(k) for k in factors]
    except (TypeError, ValueError):
        raise InvalidParameter("factors", "must be a sequence of numbers") from None
    if not factors or not all(np.isfinite(k) and k > 0.0 for k in factors):
        raise InvalidParameter("factors", "must be positive finite numbers, at least one")
    if isinstance(extra_delay, bool) or not isinstance(extra_delay, (int, np.integer)) or extra_delay < 0:
        raise InvalidParameter("extra_delay", f"must be a whole number of samples ≥ 0, got {extra_delay!r}")
    changes = {"controller": controller}
    if robot is not None:
        changes["robot"] = robot
    if engine is not None:
        changes["engine"] = engine
    nominal = scenario.replace(**changes)
    if nominal.delay_samples + extra_delay > MAX_DELAY_SAMPLES:
        raise InvalidParameter("extra_delay", f"takes the delay past {MAX_DELAY_SAMPLES} samples")
    delayed = nominal.replace(delay_samples=nominal.delay_samples + int(extra_delay))
    scale = np.array([1.0, *factors])  # individual 0: the nominal gains
    population = {}
    for index, name in enumerate(definition.gain_names):
        value = np.repeat(sets[:, index, :], scale.size, axis=0)
        if name in definition.loop_gains:
            value = value * scale[:, None]
        population[name] = value
    alone = {name: value[:1] for name, value in population.items()}
    ((plain,), (late,)) = evaluate_groups((((nominal,), population), ((delayed,), alone)))
    return {
        "factors": [{"k": k, **_figures(plain, i + 1)} for i, k in enumerate(factors)],
        "extra_delay": {"samples": int(extra_delay), **_figures(late, 0)},
        "nominal": _figures(plain, 0),
    }
