"""The compiled (numba) engine against the numpy reference: costs, divergence, series, determinism.

The numpy engine is slow (about 2 ms per sample for a handful of individuals), so most comparisons
run 0.3 s of each path; the full-length spiral runs are marked slow.
"""

import dataclasses

import numba
import numpy as np
import pytest

import sim
import sim.engines.numpy
from sim.engines import compiled
from sim.engines.compiled import _kernel
from sim.scenario import check_gains
from tests.helpers.recorded import ACROSS_MACHINES

DAMPED = sim.Robot.default().replace(b=100.0)

# Each case: controller, scenario keywords, gains that track every default path stably (checked on
# the full paths: no divergence; the pid at K_D = 1e3 saturates on noise now and then, which is
# harmless: the loop still contracts).
CASES = {
    "pid": ("pid", {}, {"K_P": 1e5, "K_I": 1e5, "K_D": 1e3}),
    "fic_positional": ("fic", {}, {"S_e": 10.0, "S_d": 0.01, "S_u": 1e4}),
    "fic_incremental": ("fic", {"fic_form": "incremental", "robot": DAMPED}, {"S_e": 0.34, "S_d": 0.14, "S_u": 430.0}),
    "observer_pd": ("observer_pd", {}, {"K_P": 1e5, "K_D": 1e3, "L_P": 3e5, "L_D": 1e3}),
    "model_based_gravity": ("model_based", {}, {"K_P": 1e5, "K_D": 1e3, "L_P": 3e5, "L_D": 1e3}),
    "model_based_full": ("model_based", {"feedforward": "full"}, {"K_P": 1e5, "K_D": 1e3, "L_P": 3e5, "L_D": 1e3}),
    "computed_torque": ("computed_torque", {}, {"K_P": 600.0, "K_D": 25.0, "L_P": 4.8e5, "L_D": 1.2e3}),
}
TRAJECTORIES = ("spiral", "sine", "square", "random")
OBSERVER_GAINS = ("K_P", "K_D", "L_P", "L_D")
RTOL = 1e-9


def batch(gains, scales=(1.0,)):
    """(N, 6) gains: the given set times each scale (per individual, the same for all joints)."""
    return {name: np.outer(np.asarray(scales, dtype=float), np.full(6, value)) for name, value in gains.items()}


def both(scenario, gains, **keywords):
    reference = sim.evaluate(scenario.replace(engine="numpy"), gains, **keywords)
    compiled = sim.evaluate(scenario.replace(engine="compiled"), gains, **keywords)
    return reference, compiled


def assert_results_agree(reference, compiled, rtol=RTOL):
    assert compiled.engine == "compiled"
    np.testing.assert_array_equal(compiled.diverged, reference.diverged)
    np.testing.assert_array_equal(compiled.diverged_at, reference.diverged_at)
    # the count of clipped samples is exact: no command of these loops lies within rounding of the limit
    np.testing.assert_array_equal(compiled.saturation, reference.saturation)
    for name in ("cost", "e_ms", "torque_peak", "torque_rms", "effort"):
        np.testing.assert_allclose(getattr(compiled, name), getattr(reference, name), rtol=rtol, atol=0.0, err_msg=name)


def observer_batch(rows):
    rows = np.asarray(rows, dtype=float)
    return {name: np.repeat(rows[:, i : i + 1], 6, axis=1) for i, name in enumerate(OBSERVER_GAINS)}


def default_box_draws(n, seed):
    """Log-uniform draws from the default model_based search box: a GA's first generation."""
    lo, hi = np.array([4.5, 2.0, 5.0, 2.5]), np.array([5.8, 3.5, 6.5, 3.45])
    return observer_batch(10.0 ** (lo + (hi - lo) * np.random.default_rng(seed).random((n, 4))))


FIGURES = ("cost", "e_ms", "diverged_at", "torque_peak", "torque_rms", "effort", "saturation")


def same_bits(a, b):
    return all(np.array_equal(getattr(a, name), getattr(b, name)) for name in FIGURES)


def test_compiled_is_the_default_engine():
    assert sim.Scenario().engine == "compiled"


def test_the_cases_cover_every_controller_and_form():
    covered = {(controller, keywords.get("fic_form", "positional")) for controller, keywords, _ in CASES.values()}
    for controller in sim.CONTROLLERS:
        forms = sim.FIC_FORMS if controller == "fic" else ("positional",)
        assert {(controller, form) for form in forms} <= covered, controller


def test_computed_torque_with_a_model_the_plant_does_not_match_agrees_with_numpy():
    """A payload the model does not know and friction: the bias and inertia are the model's, not the plant's."""
    plant = sim.Robot.default().replace(m_p=130.0, b=20.0)
    controller, keywords, gains = CASES["computed_torque"]
    scenario = sim.Scenario(controller=controller, duration=0.2, robot=plant, model_robot=sim.Robot.default())
    reference, compiled = both(scenario, batch(gains, (1.0, 0.6)))
    assert not reference.diverged.any()
    assert_results_agree(reference, compiled)
    matched = sim.evaluate(scenario.replace(model_robot=None), batch(gains, (1.0, 0.6)))
    assert np.all(np.abs(matched.cost / compiled.cost - 1.0) > 1e-6)


# ----------------------------------------------------------------------------- costs vs numpy
@pytest.mark.slow
@pytest.mark.parametrize("trajectory", TRAJECTORIES)
@pytest.mark.parametrize("case", sorted(CASES))
def test_costs_agree_with_numpy(case, trajectory):
    controller, keywords, gains = CASES[case]
    scenario = sim.Scenario(controller=controller, trajectory=trajectory, duration=0.3, **keywords)
    reference, compiled = both(scenario, batch(gains, (1.0, 0.7)))
    assert not reference.diverged.any()
    assert_results_agree(reference, compiled)


def test_saturating_loops_agree_on_effort_and_saturation():
    """The pid on the sine clips its command on most samples; both engines count the same samples."""
    controller, keywords, gains = CASES["pid"]
    scenario = sim.Scenario(controller=controller, trajectory="sine", duration=0.3, **keywords)
    reference, compiled = both(scenario, batch(gains, (1.0, 0.7, 0.3)))
    assert np.all(reference.saturation > 0.0) and np.all(reference.saturation < 1.0)
    assert_results_agree(reference, compiled)


@pytest.mark.slow
def test_costs_agree_for_other_robots():
    """No torque limit, friction, a payload the feedforward does not know, an off-diagonal inertia."""
    plant = sim.Robot.default().replace(
        tau_max=np.inf, b=20.0, m_p=130.0, platform_inertia=((18.0, 0.4, 0.0), (0.4, 17.0, -0.2), (0.0, -0.2, 33.0))
    )
    gains = batch(CASES["model_based_full"][2], (1.0, 1.5))
    scenario = sim.Scenario(duration=0.3, feedforward="full", robot=plant, model_robot=sim.Robot.default())
    reference, compiled = both(scenario, gains)
    assert np.max(reference.torque_peak) > 2000.0  # the limit is really off
    assert_results_agree(reference, compiled)
    assert np.all(compiled.saturation == 0.0) and np.all(np.isnan(compiled.effort))  # no τ_max, no τ_ref
    reference, compiled = both(scenario.replace(torque_ref=2000.0), gains)
    assert np.all(np.isfinite(compiled.effort))
    assert_results_agree(reference, compiled)


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_costs_agree_with_numpy_on_the_whole_spiral(case):
    controller, keywords, gains = CASES[case]
    reference, compiled = both(sim.Scenario(controller=controller, **keywords), batch(gains))
    assert not reference.diverged.any()
    assert_results_agree(reference, compiled)


@pytest.mark.slow
def test_divergence_agrees_with_numpy():
    """Stable and diverging individuals in one batch: the same verdicts, steps and costs."""
    stable = [(1e5, 1e3, 3e5, 1e3), (3e5, 1e3, 3e5, 1.5e3), (6e4, 3e2, 2e5, 8e2)]
    # observer stable iff T_s L_P < L_D < (2 + T_s² L_P / 2) / T_s: with L_P = 3e5, 300 < L_D < 2150
    unstable = [(1e5, 1e3, 3e5, 250.0), (1e5, 1e3, 3e5, 2300.0), (1e5, 1e3, 3e5, 4000.0), (1e5, 1e3, 3e6, 1e3)]
    scenario = sim.Scenario(duration=0.5)
    reference, compiled = both(scenario, observer_batch(stable + unstable))
    np.testing.assert_array_equal(reference.diverged, [False] * len(stable) + [True] * len(unstable))
    assert_results_agree(reference, compiled)
    assert np.all(np.isinf(compiled.e_ms[len(stable) :])) and np.all(np.isinf(compiled.effort[len(stable) :]))


@pytest.mark.slow
def test_divergence_steps_agree_on_a_first_generation():
    """Draws from the default box diverge at many different samples; every verdict and step agrees."""
    reference, compiled = both(sim.Scenario(duration=0.5), default_box_draws(24, seed=7))
    assert 3 <= reference.diverged.sum() <= 21
    np.testing.assert_array_equal(compiled.diverged, reference.diverged)
    np.testing.assert_array_equal(compiled.diverged_at, reference.diverged_at)
    np.testing.assert_array_equal(compiled.cost[reference.diverged], reference.cost[reference.diverged])
    np.testing.assert_array_equal(compiled.effort[reference.diverged], np.inf)


def test_series_agree_with_numpy():
    gains = observer_batch([(1e5, 1e3, 3e5, 1e3), (1e5, 1e3, 3e5, 4000.0), (2e5, 5e2, 4e5, 1.2e3)])
    reference, compiled = both(sim.Scenario(duration=0.5), gains, series=True)
    assert reference.diverged.tolist() == [False, True, False]
    for name, scale in (("X", 1.0), ("psi", 1.0), ("tau", 2000.0)):
        expected, got = reference.series[name], compiled.series[name]
        assert got.shape == expected.shape == (500, 3, 6)
        np.testing.assert_array_equal(np.isnan(got), np.isnan(expected))
        np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-9 * scale, err_msg=name)
    k = reference.diverged_at[1]
    assert np.all(np.isnan(compiled.series.X[k:, 1])) and np.all(np.isfinite(compiled.series.X[:k, 1]))
    np.testing.assert_array_equal(compiled.series.t, reference.series.t)
    np.testing.assert_array_equal(compiled.series.psi_ref, reference.series.psi_ref)


def test_recorded_torque_matches_the_sums():
    gains = observer_batch([(1e5, 1e3, 3e5, 1e3), (1e5, 1e3, 3e5, 4000.0)])
    result = sim.evaluate(sim.Scenario(duration=0.5), gains, series=True)
    assert result.diverged.tolist() == [False, True]
    tau = result.series.tau
    np.testing.assert_array_equal(np.nanmax(np.abs(tau), axis=0), result.torque_peak)
    samples = result.diverged_at[:, None]
    np.testing.assert_allclose(np.sqrt(np.nansum(tau * tau, axis=0) / samples), result.torque_rms, rtol=1e-12)


# ----------------------------------------------------------------------------- determinism
@pytest.fixture
def restore_threads():
    threads = numba.get_num_threads()
    yield
    numba.set_num_threads(threads)


def test_same_bits_on_one_and_two_threads(restore_threads):
    scenario, gains = sim.Scenario(duration=0.3), default_box_draws(100, seed=3)
    results = []
    for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
        numba.set_num_threads(threads)
        results.append(sim.evaluate(scenario, gains))
    assert same_bits(*results)
    assert results[0].diverged.any() and not results[0].diverged.all()


def test_batch_invariance_and_blocks():
    """Individual k gets the same bits alone, in a batch of 100, and in a batch cut anywhere."""
    scenario, gains = sim.Scenario(duration=0.3), default_box_draws(100, seed=3)
    whole = sim.evaluate(scenario, gains)
    lanes = _kernel.LANES
    for k in (0, lanes - 1, lanes, 37, 99):
        alone = sim.evaluate(scenario, {name: value[k] for name, value in gains.items()})
        assert same_bits(alone, _rows(whole, slice(k, k + 1))), k
    for start, stop in ((3, 16), (1, 100), (95, 100)):  # partial blocks, shifted block boundaries
        part = sim.evaluate(scenario, {name: value[start:stop] for name, value in gains.items()})
        assert same_bits(part, _rows(whole, slice(start, stop))), (start, stop)


def _rows(result, index):
    """The figures of some individuals of a result."""
    return dataclasses.replace(result, **{name: getattr(result, name)[index] for name in FIGURES + ("diverged",)})


def test_each_controller_is_batch_invariant():
    for case, (controller, keywords, gains) in CASES.items():
        scenario = sim.Scenario(controller=controller, trajectory="sine", duration=0.2, **keywords)
        many = sim.evaluate(scenario, batch(gains, np.linspace(0.5, 2.0, 11)))
        one = sim.evaluate(scenario, batch(gains, (np.linspace(0.5, 2.0, 11)[6],)))
        assert same_bits(one, _rows(many, slice(6, 7))), case


def test_fully_diverged_block_stops_and_reports_the_penalty():
    gains = observer_batch([(1e5, 1e3, 3e5, 4000.0)] * 3)
    result = sim.evaluate(sim.Scenario(duration=0.5), gains)
    assert result.diverged.all() and np.all(result.diverged_at == result.diverged_at[0])
    np.testing.assert_array_equal(result.cost, sim.divergence_penalty(500, result.diverged_at))


def test_run_matches_the_numpy_engine_types():
    scenario = sim.Scenario(duration=0.05)
    gains = check_gains("model_based", observer_batch([(1e5, 1e3, 3e5, 1e3)] * 2))
    [(expected, _)] = sim.engines.numpy.run([scenario.prepared], "model_based", gains)
    [(got, recorded)] = compiled.run([scenario.prepared], "model_based", gains)
    assert recorded is None
    assert type(got) is type(expected)
    for a, b in zip(got, expected, strict=True):
        assert a.dtype == b.dtype and a.shape == b.shape


# ----------------------------------------------------------------------------- the actuator and the sensor
REALISM = {
    "encoder": {"encoder_resolution": 2.0 * np.pi / 4096},
    "delay": {"delay_samples": 2},
    "coulomb": {"robot": sim.Robot.default().replace(coulomb=150.0, coulomb_velocity=0.05)},
    "lag": {"robot": sim.Robot.default().replace(actuator_time_constant=3e-3)},
    "all": {
        "encoder_resolution": 2.0 * np.pi / 4096,
        "delay_samples": 2,
        "robot": sim.Robot.default().replace(coulomb=150.0, b=20.0, actuator_time_constant=3e-3),
    },
}


@pytest.mark.slow
@pytest.mark.parametrize("case", ["pid", "model_based_full"])
@pytest.mark.parametrize("feature", sorted(REALISM))
def test_costs_agree_with_numpy_with_each_actuator_and_sensor_effect(feature, case):
    controller, keywords, gains = CASES[case]
    plain = sim.Scenario(controller=controller, duration=0.2, **keywords)
    reference, compiled = both(plain.replace(**REALISM[feature]), batch(gains, (1.0, 0.7)))
    assert not reference.diverged.any()
    assert_results_agree(reference, compiled)
    ideal = sim.evaluate(plain, batch(gains, (1.0, 0.7)))
    assert np.all(np.abs(compiled.cost / ideal.cost - 1.0) > 1e-6)  # the effect is really there


def test_series_agree_with_numpy_with_every_effect_on():
    gains = observer_batch([(1e5, 1e3, 3e5, 1e3), (2e5, 5e2, 4e5, 1.2e3)])
    reference, compiled = both(sim.Scenario(duration=0.3, **REALISM["all"]), gains, series=True)
    for name, scale in (("X", 1.0), ("psi", 1.0), ("psi_measured", 1.0), ("tau", 2000.0)):
        np.testing.assert_allclose(compiled.series[name], reference.series[name], rtol=0.0, atol=1e-9 * scale)


@pytest.mark.slow
def test_scenarios_with_different_effects_share_one_call():
    """Lanes of one block on scenarios with and without each effect: every scenario's figures are the
    bits it gets alone, and they agree with the numpy engine."""
    scenarios = [sim.Scenario(duration=0.06)]
    scenarios += [sim.Scenario(duration=0.06, seed=s, **REALISM[name]) for s, name in enumerate(sorted(REALISM))]
    gains = observer_batch([(1e5, 1e3, 3e5, 1e3), (2e5, 5e2, 4e5, 1.2e3), (6e4, 3e2, 2e5, 8e2)])
    together = sim.evaluate_scenarios(scenarios, gains)  # 18 lanes: blocks of 8 mix the scenarios
    reference = sim.evaluate_scenarios([scenario.replace(engine="numpy") for scenario in scenarios], gains)
    for scenario, got, expected in zip(scenarios, together, reference, strict=True):
        assert same_bits(got, sim.evaluate(scenario, gains))
        assert_results_agree(expected, got)


def test_the_default_plant_keeps_its_numbers():
    """The default robot's digest and a default run's figures, as computed before the actuator and sensor
    effects existed: with every effect off, both engines still compute the same numbers."""
    assert sim.Robot.default().digest() == "c0a6dc83161b9bd445415c897511ed1920c78a21ec4ca352a202ba60233ea2e0"
    gains = batch(CASES["model_based_gravity"][2])
    expected = {
        "compiled": (0.010809850116701693, 0.013790147247548838, 462.5397142977559),
        "numpy": (0.010809850116701653, 0.01379014724754873, 462.5397142977562),
    }
    for engine, (cost, e_ms, rms) in expected.items():
        result = sim.evaluate(sim.Scenario(duration=0.3, engine=engine), gains)
        got = [result.cost[0], result.e_ms[0], result.torque_rms[0, 0]]
        # to 1e-9 (ACROSS_MACHINES), not to the last bit: recorded on an AVX-512 machine, whose
        # vector instructions round the compiled engine's sums differently (1.3e-14 seen on AVX2)
        np.testing.assert_allclose(got, [cost, e_ms, rms], rtol=ACROSS_MACHINES)
