"""History rows say whether the generation's best meets the job's constraints, and what docs/api.md
says of best J holds: it may rise while no best is feasible and when the first feasible one comes,
and never rises after (the paper's objective)."""

from __future__ import annotations

import numpy as np

import workers
from tests.helpers.jobs import spec_dict

# the best of generation 1 misses the RMS limit; generation 2's meets it with a higher J
CONSTRAINED = spec_dict(population=10, generations=6, duration=0.4, seed=2, constraints={"torque_rms_max": 400.0})


def test_each_rows_feasibility_is_its_best_gains_and_best_j_falls_once_feasible():
    spec = workers.validate_spec(CONSTRAINED)
    history, result = workers.run(spec)
    gains = {name: np.array([row.best_gains[name] for row in history]) for name in spec.gain_names}
    again = workers.reevaluate(spec, gains)
    assert [row.feasible for row in history] == [figures.feasible for figures in again]
    assert [row.best_cost for row in history] == [figures.cost for figures in again]
    first = next(k for k, row in enumerate(history) if row.feasible)
    assert first == 1 and history[1].best_cost > history[0].best_cost  # the rise the docs describe
    after = [row.best_cost for row in history[first:]]
    assert after == sorted(after, reverse=True)
    assert result.feasible and history[-1].feasible


def test_a_job_without_constraints_is_feasible_every_generation():
    history, _ = workers.run(workers.validate_spec(spec_dict(population=6, generations=2, duration=0.2)))
    assert [row.feasible for row in history] == [True, True]
