"""The validation of a generation's new best runs in the next generation's engine call (the tuner
runs that generation ahead), its row keeps the validation of its own best, and a job killed
between the two (after a generation, before the call that validates its best returns) resumes
from the checkpoint before it, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import sim
import workers
from sim import simulate as simulate_module
from tests.helpers.jobs import SMALL, spec_dict, without_elapsed
from workers.tuning.problem import TuningProblem
from workers.tuning.tuner import Tuner


class _Killed(Exception):
    """What the test raises where a worker would have died."""


def _engine_calls(monkeypatch) -> list[list[int]]:
    """Each engine call's lane counts, one per group (`sim.simulate._run` makes one engine call)."""
    calls, run = [], simulate_module._run

    def spy(groups, series):
        calls.append([len(scenarios) * next(iter(gains.values())).shape[0] for scenarios, gains in groups])
        return run(groups, series)

    monkeypatch.setattr(simulate_module, "_run", spy)
    return calls


def test_a_new_best_is_validated_in_the_next_generation_s_call(monkeypatch, reference_small):
    spec = workers.validate_spec(SMALL)
    calls = _engine_calls(monkeypatch)
    tuner, history = Tuner(spec), []
    while not tuner.done:  # the steps' calls only (a result may simulate more, for its own figures)
        history.append(tuner.step())
    assert without_elapsed(history) == without_elapsed(reference_small[0])
    seeds = len(spec.validation.noise_seeds)
    new_bests = sum(
        1
        for before, row in zip([None, *history], history, strict=False)
        if before is None or row.best_gains != before.best_gains
    )
    last_is_new = history[-1].best_gains != history[-2].best_gains
    # one call per generation; a new best's lanes ride on the next one, the last generation's alone
    assert len(calls) == spec.ga.generations + last_is_new
    folded = [lanes for lanes in calls if len(lanes) == 2]
    assert len(folded) == new_bests - last_is_new > 0 and all(lanes[1] == seeds for lanes in folded)
    assert calls[spec.ga.generations :] == [[seeds]] * last_is_new


def test_each_row_s_validation_is_of_its_own_best(reference_small):
    spec = workers.validate_spec(SMALL)
    scenarios = workers.build_validation_scenarios(spec)
    for row in reference_small[0]:
        gains = {name: np.array([values]) for name, values in row.best_gains.items()}
        costs = [float(r.cost[0]) for r in sim.evaluate_scenarios(scenarios, gains)]
        assert row.validation_cost == float(np.mean(costs))


@pytest.mark.parametrize("killed_in", [2, 3])
def test_a_kill_between_a_generation_and_its_validation_resumes_bit_for_bit(monkeypatch, reference_small, killed_in):
    """Generation k - 1's row and checkpoint are written; generation k has run and its best is new;
    the call of generation k + 1, which validates it, dies. The job resumes from the checkpoint after
    k - 1: generation k again (its best's validation folded into k + 1's call again), the same rows."""
    spec = workers.validate_spec(SMALL)
    reference = reference_small[0]
    assert reference[killed_in - 1].best_gains != reference[killed_in - 2].best_gains  # its best is new
    simulate, calls = TuningProblem.simulate, []

    def new_best(generation):
        return generation == 1 or reference[generation - 1].best_gains != reference[generation - 2].best_gains

    # the call that validates generation k's best is the one that folds the n-th new best in
    fatal = sum(new_best(generation) for generation in range(1, killed_in + 1))

    def dying(problem, X, **keywords):
        calls.append(problem._fold is not None)
        if problem._fold is not None and sum(calls) == fatal:
            raise _Killed
        return simulate(problem, X, **keywords)

    tuner, stored, rows = Tuner(spec), None, []
    monkeypatch.setattr(TuningProblem, "simulate", dying)
    with pytest.raises(_Killed):
        while True:
            row = tuner.step()  # the worker writes the row and the checkpoint after it
            rows.append(row)
            stored = tuner.checkpoint()
    assert [row.generation for row in rows] == list(range(1, killed_in))
    monkeypatch.setattr(TuningProblem, "simulate", simulate)
    resumed = Tuner(spec, checkpoint=stored)
    assert resumed.generation == killed_in - 1
    while not resumed.done:
        rows.append(resumed.step())
    assert without_elapsed(rows) == without_elapsed(reference)
    assert resumed.result() == reference_small[1]


def test_the_checkpoint_is_of_the_generation_shown_not_the_one_ahead():
    """After a step that ran the next generation ahead, the checkpoint, the result and the
    evaluations are still those of the row returned."""
    spec = workers.validate_spec(spec_dict(population=8, generations=3, duration=0.1))
    tuner = Tuner(spec)
    row = tuner.step()
    assert tuner.optimiser.evaluations > row.evaluations  # generation 2 ran ahead, with row 1's validation
    again = Tuner(spec, checkpoint=tuner.checkpoint())
    assert again.optimiser.evaluations == row.evaluations and again.generation == 1
    assert again.result() == tuner.result()
    assert tuner.result().cost == row.best_cost
