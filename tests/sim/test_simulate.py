"""`evaluate` dispatches to the scenario's engine and assembles one `Result`; `evaluate_scenarios` runs
several scenarios in one engine call, each scenario's figures the bits `evaluate` gives it alone."""

import re

import numpy as np
import pytest

import sim
from sim import engines
from tests.helpers.plant import STABLE, numpy_scenario, per_joint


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


# ----------------------------------------------------------------------------- several scenarios at once
FIGURES = ("cost", "e_ms", "diverged", "diverged_at", "torque_peak", "torque_rms", "effort", "saturation")


def _default_box_draws(n, seed):
    """Log-uniform draws from the default model_based box: some of them diverge."""
    lo, hi = np.array([4.5, 2.0, 5.0, 2.5]), np.array([5.8, 3.5, 6.5, 3.45])
    x = 10.0 ** (lo + (hi - lo) * np.random.default_rng(seed).random((n, 4)))
    return {name: np.repeat(x[:, i : i + 1], 6, axis=1) for i, name in enumerate(("K_P", "K_D", "L_P", "L_D"))}


def _variations(base):
    """Scenarios that differ from `base` in everything `evaluate_scenarios` lets them differ in."""
    nominal = sim.Robot.default()
    return [
        base,
        base.replace(seed=1),
        base.replace(seed=2, noise_std=3e-3),
        base.replace(robot=nominal.replace(m_p=130.0, platform_inertia=1.3 * nominal.platform_inertia)),
        base.replace(robot=nominal.replace(b=40.0, tau_max=1500.0), model_robot=nominal, torque_ref=1000.0),
        base.replace(robot=nominal.replace(a_u=0.64, h=(1.4, 1.29, 1.34, 0.85, 0.74, 0.3))),
        base.replace(feedforward="full", trajectory_params={"radius": 0.05}),
        base.replace(trajectory="sine", robot=nominal.replace(tau_max=np.inf)),
    ]


def _assert_same_bits(alone, together):
    for name in FIGURES:
        assert np.array_equal(getattr(alone, name), getattr(together, name), equal_nan=True), name
    assert alone.engine == together.engine and alone.samples == together.samples


def test_each_scenario_gets_the_bits_it_gets_alone():
    """13 individuals on 8 scenarios: each block of 8 lanes holds an individual on all of them; some
    individuals diverge."""
    scenarios = _variations(sim.Scenario(duration=0.3))
    gains = _default_box_draws(13, seed=5)
    together = sim.evaluate_scenarios(scenarios, gains, series=True)
    assert isinstance(together, tuple) and len(together) == len(scenarios)
    diverged = [int(result.diverged.sum()) for result in together]
    assert any(0 < count < 13 for count in diverged)
    for scenario, result in zip(scenarios, together, strict=True):
        alone = sim.evaluate(scenario, gains, series=True)
        _assert_same_bits(alone, result)
        for name in ("X", "psi", "tau", "X_ref", "psi_ref"):
            np.testing.assert_array_equal(result.series[name], alone.series[name], err_msg=name)
    assert len({result.cost.tobytes() for result in together}) == len(scenarios)  # every variation tells
    assert np.all(np.isnan(together[-1].effort)) and np.all(together[-1].saturation == 0.0)


def test_blocks_that_mix_individuals_and_scenarios():
    """5 individuals on 3 scenarios: 15 lanes, each block holds several individuals on several scenarios
    and the last one is padded."""
    scenarios = _variations(sim.Scenario(duration=0.3))[2:5]
    gains = _default_box_draws(5, seed=8)
    for scenario, result in zip(scenarios, sim.evaluate_scenarios(scenarios, gains), strict=True):
        _assert_same_bits(sim.evaluate(scenario, gains), result)


@pytest.mark.slow
def test_the_numpy_engine_runs_several_scenarios_too():
    scenarios = _variations(numpy_scenario(duration=0.05))[:4]
    gains = per_joint(STABLE["model_based"], n=2)
    for scenario, result in zip(scenarios, sim.evaluate_scenarios(scenarios, gains), strict=True):
        _assert_same_bits(sim.evaluate(scenario, gains), result)


@pytest.mark.parametrize("engine", sim.ENGINES)
def test_all_scenarios_run_in_one_engine_call(engine, monkeypatch):
    module = engines.load(engine)
    calls = []
    run = module.run

    def spy(prepared, *args, **keywords):
        calls.append(len(prepared))
        return run(prepared, *args, **keywords)

    monkeypatch.setattr(module, "run", spy)
    scenarios = [sim.Scenario(engine=engine, duration=0.01, seed=seed) for seed in range(3)]
    results = sim.evaluate_scenarios(scenarios, per_joint(STABLE["model_based"], n=2))
    assert calls == [3] and [result.cost.shape for result in results] == [(2,)] * 3


@pytest.mark.parametrize(
    "other, field",
    [
        ({"controller": "observer_pd"}, "scenarios[1].controller"),
        ({"engine": "numpy"}, "scenarios[1].engine"),
        ({"sample_time": 2e-3, "duration": 0.2}, "scenarios[1].sample_time"),
        ({"duration": 0.2}, "scenarios[1].duration"),
    ],
)
def test_scenarios_must_agree_on_the_kernel_and_the_samples(other, field):
    base = sim.Scenario(duration=0.1)
    with pytest.raises(sim.InvalidParameter, match=re.escape(field)):
        sim.evaluate_scenarios([base, base.replace(**other)], per_joint(STABLE["model_based"]))


def test_scenarios_must_agree_on_the_fic_form():
    base = sim.Scenario(controller="fic", duration=0.1)
    with pytest.raises(sim.InvalidParameter, match=re.escape("scenarios[1].fic_form")):
        sim.evaluate_scenarios([base, base.replace(fic_form="incremental")], per_joint(STABLE["fic"]))


@pytest.mark.parametrize(
    "scenarios, field",
    [([], "scenarios"), (sim.Scenario(), "scenarios"), ([sim.Scenario(), "spiral"], "scenarios[1]")],
)
def test_bad_scenario_lists_name_the_field(scenarios, field):
    with pytest.raises(sim.InvalidParameter, match=rf"^{re.escape(field)}:"):
        sim.evaluate_scenarios(scenarios, per_joint(STABLE["model_based"]))
