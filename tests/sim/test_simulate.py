"""`evaluate` dispatches to the scenario's engine and assembles one `Result`."""

import numpy as np
import pytest

import sim
from sim import engines
from tests.sim.conftest import STABLE, per_joint


@pytest.mark.parametrize("engine", sim.ENGINES)
def test_evaluate_runs_the_scenario_s_engine(engine, monkeypatch):
    module = engines.load(engine)
    calls = []
    run = module.run

    def spy(*args, **keywords):
        calls.append(engine)
        return run(*args, **keywords)

    monkeypatch.setattr(module, "run", spy)
    result = sim.evaluate(sim.Scenario(engine=engine, duration=0.01), per_joint(STABLE["model_based"], n=2))
    assert calls == [engine]
    assert result.engine == engine and result.samples == 10 and result.cost.shape == (2,)


def test_series_broadcast_the_reference():
    scenario = sim.Scenario(engine="numpy", duration=0.01)
    result = sim.evaluate(scenario, per_joint(STABLE["model_based"], n=2), series=True)
    assert result.series.X_ref.shape == (10, 2, 6)
    assert np.array_equal(result.series.X_ref[:, 1], scenario.prepared.X_ref)
    assert np.array_equal(result.series.psi_ref[:, 0], scenario.prepared.psi_ref)


def test_evaluate_needs_a_scenario():
    with pytest.raises(sim.InvalidParameter, match="scenario"):
        sim.evaluate({"controller": "pid"}, per_joint(STABLE["pid"]))
