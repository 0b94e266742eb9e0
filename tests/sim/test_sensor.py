"""The encoder's quantisation and the measurement delay, in the closed loop of both engines: what the
controller sees (`Series.psi_measured`), and the checks of the fields (docs/model.md, "The actuator
and the sensor")."""

import numpy as np
import pytest

import sim
from sim.sensor import DelayLine, quantise
from sim.trajectories import Trajectory

ENGINES = ("numpy", "compiled")
OBSERVER_ZERO = {name: np.zeros(6) for name in ("K_P", "K_D", "L_P", "L_D")}


def _still(K):
    """Home held for K samples at rest."""
    return Trajectory("still", {}, 1e-3, np.arange(K) * 1e-3, np.tile(sim.HOME, (K, 1)), *np.zeros((2, K, 6)))


@pytest.mark.parametrize("engine", ENGINES)
def test_a_quantised_constant_angle_reads_the_nearest_level(engine):
    """g = 0 and no torque: the plant rests at home, and the encoder reads the level nearest each ψ."""
    resolution = 2.0 * np.pi / 4096  # a 12-bit encoder
    scenario = sim.Scenario(
        controller="observer_pd",
        trajectory=_still(20),
        noise_std=0.0,
        encoder_resolution=resolution,
        robot=sim.Robot.default().replace(g=0.0),
        engine=engine,
    )
    series = sim.evaluate(scenario, OBSERVER_ZERO, series=True).series
    psi = series.psi[0, 0]
    np.testing.assert_array_equal(series.psi[:, 0], np.tile(psi, (20, 1)))  # at rest
    np.testing.assert_allclose(psi, sim.inverse_kinematics(scenario.robot, sim.HOME), rtol=0.0, atol=1e-14)
    nearest = np.round(psi / resolution) * resolution
    np.testing.assert_array_equal(series.psi_measured[:, 0], np.tile(nearest, (20, 1)))
    error = np.abs(nearest - psi)
    assert np.all(error <= 0.5 * resolution) and np.all(error > 1e-6 * resolution)  # it really rounds


@pytest.mark.parametrize("engine", ENGINES)
def test_the_encoder_rounds_after_the_noise(engine):
    resolution = 1e-3
    scenario = sim.Scenario(
        controller="observer_pd",
        trajectory=_still(50),
        noise_std=2e-3,
        encoder_resolution=resolution,
        robot=sim.Robot.default().replace(g=0.0),
        engine=engine,
    )
    series = sim.evaluate(scenario, OBSERVER_ZERO, series=True).series
    noisy = series.psi[:, 0] + scenario.prepared.noise
    measured = series.psi_measured[:, 0]
    np.testing.assert_array_equal(measured, np.floor(noisy / resolution + 0.5) * resolution)
    assert np.abs(measured - noisy).max() <= 0.5 * resolution
    assert len(np.unique(np.round(measured[:, 0] / resolution))) > 3  # the noise spans several levels


def _open_loop(delay, engine):
    """The model-based controller without gains on the spiral: its torque is the full feedforward
    whatever it measures, so the plant's motion does not depend on the delay."""
    scenario = sim.Scenario(duration=0.1, feedforward="full", delay_samples=delay, engine=engine)
    return sim.evaluate(scenario, OBSERVER_ZERO, series=True).series


@pytest.mark.slow
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("delay", [1, 7])
def test_a_delay_of_d_samples_shifts_the_measured_series_by_d(engine, delay):
    prompt, late = _open_loop(0, engine), _open_loop(delay, engine)
    np.testing.assert_array_equal(late.psi, prompt.psi)  # the same motion
    measured, shifted = prompt.psi_measured[:, 0], late.psi_measured[:, 0]
    np.testing.assert_array_equal(shifted[delay:], measured[:-delay])
    np.testing.assert_array_equal(shifted[:delay], np.tile(measured[0], (delay, 1)))  # the first measurement
    assert np.abs(np.diff(measured, axis=0)).min() > 0.0  # a moving series: a shift is visible


@pytest.mark.parametrize("engine", ENGINES)
def test_the_controller_acts_on_the_delayed_quantised_measurement(engine):
    """A proportional controller in closed loop: τ(k) = K_P (ψ_ref(k) - m(k - d)), m = q(ψ + n)."""
    delay, resolution, K_P = 3, 5e-4, 2e4
    scenario = sim.Scenario(
        controller="pid", duration=0.05, delay_samples=delay, encoder_resolution=resolution, engine=engine
    )
    gains = {"K_P": np.full(6, K_P), "K_I": np.zeros(6), "K_D": np.zeros(6)}
    result = sim.evaluate(scenario, gains, series=True)
    series = result.series
    assert not result.diverged[0]
    measured = quantise(series.psi[:, 0] + scenario.prepared.noise, resolution)
    expected = np.concatenate([np.tile(measured[:1], (delay, 1)), measured[:-delay]])
    np.testing.assert_array_equal(series.psi_measured[:, 0], expected)
    np.testing.assert_array_equal(series.tau[:, 0], np.clip(K_P * (series.psi_ref[:, 0] - expected), -2000, 2000))


def test_delay_line_keeps_the_rows_of_the_individuals_left():
    line = DelayLine(2, 3)
    for k in range(2):
        line.push(k, np.full((3, 6), float(k)) + np.arange(3)[:, None])
    line.keep(np.array([0, 2]))
    out = line.push(2, np.full((2, 6), 9.0))
    np.testing.assert_array_equal(out[:, 0], [0.0, 2.0])  # m(0) of individuals 0 and 2
    assert quantise(np.array([0.24, 0.25, -0.25]), 0.5).tolist() == [0.0, 0.5, 0.0]


@pytest.mark.parametrize(
    ("keywords", "field"),
    [
        ({"encoder_resolution": -1e-3}, "encoder_resolution"),
        ({"encoder_resolution": 0.5}, "encoder_resolution"),
        ({"encoder_resolution": np.nan}, "encoder_resolution"),
        ({"delay_samples": -1}, "delay_samples"),
        ({"delay_samples": 1.5}, "delay_samples"),
        ({"delay_samples": True}, "delay_samples"),
        ({"delay_samples": 1001}, "delay_samples"),
    ],
)
def test_bad_sensor_settings_name_the_field(keywords, field):
    with pytest.raises(sim.InvalidParameter) as caught:
        sim.Scenario(**keywords)
    assert caught.value.field == field


def test_off_is_none_or_zero():
    for resolution in (None, 0.0, 0):
        assert sim.Scenario(encoder_resolution=resolution).prepared.encoder_resolution == 0.0
    assert sim.Scenario().prepared.delay_samples == 0
