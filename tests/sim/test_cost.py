"""The effort and the saturation (`sim.cost`): their definitions by hand, their limits on runs whose torque
is known, their agreement with the time series, and what the physics says about them."""

import math

import numpy as np
import pytest

import sim
from sim import cost
from tests.helpers.plant import STABLE, numpy_scenario, per_joint

NO_FEEDBACK = {"K_P": 0.0, "K_D": 0.0, "L_P": 0.0, "L_D": 0.0}


def test_effort_by_hand():
    torque_sq = np.array([[4.0, 0.0, 0.0, 0.0, 0.0, 8.0], [0.0] * 6])  # Σ_k τ² over K = 2 samples [N²·m²]
    np.testing.assert_allclose(cost.effort(torque_sq, 2, 2.0), [12.0 / (6 * 2 * 4.0), 0.0], rtol=1e-15)


def test_sample_saturated_by_hand():
    command = np.array([[0.0, 2000.0, -1999.0, 0, 0, 0], [0.0, 0, 0, 0, 0, -2000.5], [np.nan, 0, 0, 0, 0, 0]])
    assert cost.sample_saturated(command, 2000.0).tolist() == [False, True, False]
    assert not cost.sample_saturated(np.full((1, 6), 1e300), np.inf).any()


def _sums(diverged_at, torque_sq, saturated):
    n = len(diverged_at)
    return cost.LoopSums(
        np.zeros(n), np.zeros(n), np.asarray(diverged_at), np.zeros((n, 6)), np.asarray(torque_sq, dtype=float),
        np.asarray(saturated),
    )  # fmt: skip


def test_summarise_effort_and_saturation():
    """K = 10: the stable individual's figures over 10 samples, the one diverged at k = 4 over 4 samples."""
    sums = _sums([10, 4], np.full((2, 6), 9.0), [5, 3])
    out = cost.summarise(sums, 10, 3.0)
    np.testing.assert_allclose(out["effort"], [6 * 9.0 / (6 * 10 * 9.0), np.inf])
    np.testing.assert_array_equal(out["saturation"], [0.5, 0.75])
    np.testing.assert_array_equal(out["torque_rms"][1], np.full(6, 1.5))  # √(9 / 4)
    undefined = cost.summarise(sums, 10, math.inf)
    assert np.all(np.isnan(undefined["effort"]))
    np.testing.assert_array_equal(undefined["saturation"], [0.5, 0.75])


@pytest.mark.parametrize("engine", sim.ENGINES)
def test_a_run_without_torque_has_no_effort(engine):
    """A plant without gravity under a pid with zero gains: no torque at any sample, so E = 0, nothing clipped."""
    plant = sim.Robot.default().replace(g=0.0)
    scenario = sim.Scenario(controller="pid", robot=plant, duration=0.1, engine=engine)
    result = sim.evaluate(scenario, per_joint({"K_P": 0.0, "K_I": 0.0, "K_D": 0.0}))
    assert not result.diverged[0]
    assert result.effort[0] == 0.0 and result.saturation[0] == 0.0
    assert np.all(result.torque_peak == 0.0)


@pytest.mark.parametrize("engine", sim.ENGINES)
@pytest.mark.parametrize("torque_ref", [None, 20.0])
def test_a_run_clipped_on_every_sample(engine, torque_ref):
    """The feedforward believes in a gravity the plant does not have: it commands more than 82 N·m on every
    joint along the path (the gravity torques of Eq. 8), which a 50 N·m limit clips at every sample. Then
    E = (τ_max/τ_ref)² and the saturation is 1."""
    plant = sim.Robot.default().replace(g=0.0, tau_max=50.0)
    scenario = sim.Scenario(
        robot=plant, model_robot=sim.Robot.default(), noise_std=0.0, duration=0.1, engine=engine, torque_ref=torque_ref
    )
    assert np.all(np.abs(scenario.prepared.feedforward) > 80.0)
    result = sim.evaluate(scenario, per_joint(NO_FEEDBACK))
    assert not result.diverged[0]
    reference = 50.0 if torque_ref is None else torque_ref
    assert result.effort[0] == pytest.approx((50.0 / reference) ** 2, rel=1e-12)
    assert result.saturation[0] == 1.0
    np.testing.assert_array_equal(result.torque_peak[0], np.full(6, 50.0))


@pytest.mark.slow
def test_effort_and_saturation_are_those_of_the_time_series():
    """E is the mean of (τ/τ_ref)² over the samples and joints of the applied torque; the saturation the
    share of samples in which some joint sits at ±τ_max. The pid on the sine clips on part of its samples."""
    scenario = numpy_scenario(controller="pid", trajectory="sine", duration=0.3)
    gains = {name: np.outer([1.0, 0.5], np.full(6, value)) for name, value in STABLE["pid"].items()}
    result = sim.evaluate(scenario, gains, series=True)
    tau = result.series.tau  # (K, N, 6)
    assert not result.diverged.any()
    np.testing.assert_allclose(result.effort, np.mean((tau / 2000.0) ** 2, axis=(0, 2)), rtol=1e-12)
    at_limit = np.any(np.abs(tau) == 2000.0, axis=2)
    np.testing.assert_array_equal(result.saturation, np.mean(at_limit, axis=0))
    assert np.all((0.0 < result.saturation) & (result.saturation < 1.0))
    halved = sim.evaluate(scenario.replace(torque_ref=1000.0), gains)
    np.testing.assert_allclose(halved.effort, 4.0 * result.effort, rtol=1e-15)
    np.testing.assert_array_equal(halved.saturation, result.saturation)  # τ_ref does not move the limit


@pytest.mark.slow
def test_a_diverged_run_has_infinite_effort_and_its_saturation_over_the_samples_simulated():
    unstable = {"K_P": 1e5, "K_D": 1e3, "L_P": 3e5, "L_D": 3e3}  # L_D > (2 + T_s² L_P/2)/T_s
    result = sim.evaluate(numpy_scenario(duration=0.5), per_joint(unstable), series=True)
    k = result.diverged_at[0]
    assert result.diverged[0] and 0 < k < result.samples
    assert math.isinf(result.effort[0])
    at_limit = np.any(np.abs(result.series.tau[:k, 0]) == 2000.0, axis=1)
    assert at_limit.any()
    assert result.saturation[0] == np.mean(at_limit)


def test_sensor_noise_drives_the_effort():
    """The observer passes the measurement noise to the torque: with σ = 1e-3 rad the model-based loop
    spends about four times the effort it needs on a noise-free measurement (its RMS torque near 530 N·m
    against 210-290), and starts to touch the limit."""
    gains = per_joint(STABLE["model_based"])
    quiet = sim.evaluate(sim.Scenario(noise_std=0.0), gains)
    noisy = sim.evaluate(sim.Scenario(noise_std=1e-3), gains)
    assert quiet.saturation[0] == 0.0 and noisy.saturation[0] > 0.0
    assert noisy.effort[0] > 3.0 * quiet.effort[0]
    assert quiet.effort[0] == pytest.approx(np.mean((quiet.torque_rms[0] / 2000.0) ** 2), rel=1e-12)


def test_a_heavier_payload_needs_more_effort():
    """30 % more platform mass and inertia, the feedforward's model nominal: the feedback makes up for the
    gravity the model does not know, and the torque needed grows with the load."""
    nominal = sim.Robot.default()
    heavy = nominal.replace(m_p=1.3 * nominal.m_p, platform_inertia=1.3 * nominal.platform_inertia)
    gains = per_joint(STABLE["model_based"])
    light = sim.evaluate(sim.Scenario(noise_std=0.0), gains)
    loaded = sim.evaluate(sim.Scenario(noise_std=0.0, robot=heavy, model_robot=nominal), gains)
    assert loaded.effort[0] > 1.3 * light.effort[0]
    assert np.all(loaded.torque_rms[0] > light.torque_rms[0])
