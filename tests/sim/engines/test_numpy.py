"""The closed loop on the numpy (reference) engine: tracking, invariance, determinism, the integrator."""

import math

import numpy as np
import pytest

import sim
import sim.engines.numpy
from tests.helpers.plant import STABLE, numpy_scenario, per_joint


@pytest.mark.slow
def test_full_feedforward_and_noise_free_tracking():
    gains = per_joint(STABLE["model_based"])
    gravity = sim.evaluate(numpy_scenario(noise_std=0.0, duration=0.5), gains)
    full = sim.evaluate(numpy_scenario(noise_std=0.0, duration=0.5, feedforward="full"), gains)
    assert full.cost[0] < 0.5 * gravity.cost[0]


def _mixed_population(n, rng):
    """Log-uniform draws from the default model-based box: some of them diverge."""
    lo, hi = np.array([4.5, 2.0, 5.0, 2.5]), np.array([5.8, 3.5, 6.5, 3.45])
    x = lo + (hi - lo) * rng.random((n, 4))
    return {name: np.repeat(10.0 ** x[:, i : i + 1], 6, axis=1) for i, name in enumerate(("K_P", "K_D", "L_P", "L_D"))}


@pytest.mark.slow
def test_batch_invariance_bit_for_bit(rng):
    scenario = numpy_scenario(duration=0.3)
    gains = _mixed_population(100, rng)
    batch = sim.evaluate(scenario, gains)
    assert 0 < batch.diverged.sum() < 100, "the batch should mix stable and diverging individuals"
    for k in (0, 17, int(np.argmax(batch.diverged)), int(np.argmin(batch.diverged)), 99):
        alone = sim.evaluate(scenario, {name: value[k] for name, value in gains.items()})
        assert alone.cost[0] == batch.cost[k]
        assert alone.diverged_at[0] == batch.diverged_at[k]
        assert np.array_equal(alone.torque_rms[0], batch.torque_rms[k])


@pytest.mark.slow
def test_same_scenario_same_bits_and_the_noise_is_common(rng):
    scenario = numpy_scenario(duration=0.2)
    gains = per_joint(STABLE["model_based"], n=3)
    first, second = sim.evaluate(scenario, gains), sim.evaluate(scenario, gains)
    assert np.array_equal(first.cost, second.cost)
    assert first.cost[0] == first.cost[1] == first.cost[2]  # the same noise for every individual
    other_seed = sim.evaluate(scenario.replace(seed=1), gains)
    assert other_seed.cost[0] != first.cost[0]


@pytest.mark.slow
def test_divergence_is_charged_the_penalty_and_never_nan():
    unstable = {"K_P": 1e5, "K_D": 1e3, "L_P": 3e5, "L_D": 3e3}  # L_D > (2 + T_s² L_P/2)/T_s
    result = sim.evaluate(numpy_scenario(duration=0.5), per_joint(unstable))
    K = result.samples
    assert result.diverged[0] and 0 < result.diverged_at[0] < K
    assert result.cost[0] == pytest.approx(K * (6 * math.pi**2 + 40) * (2 - result.diverged_at[0] / K))
    assert math.isinf(result.e_ms[0])
    assert np.all(np.isfinite(result.torque_peak)) and np.all(np.isfinite(result.torque_rms))


def test_duration_and_series():
    result = sim.evaluate(numpy_scenario(controller="pid", duration=0.1), per_joint(STABLE["pid"], n=2), series=True)
    series = result.series
    assert result.samples == 100 and series.t.shape == (100,)
    for name in ("X", "X_ref", "psi", "psi_ref", "tau"):
        assert series[name].shape == (100, 2, 6)
    assert np.allclose(series.t[-1], 0.099)
    assert np.array_equal(series.X[0], series.X_ref[0])  # the plant starts on the reference
    path = sim.make_trajectory("spiral")
    assert np.allclose(series.X_ref[:, 0], path.X[:100])


@pytest.mark.slow
def test_one_rk4_step_per_sample_is_converged(monkeypatch):
    """RK4 at 1 ms against four sub-steps per sample (docs/model.md, "Limits": about 1e-10 relative in J)."""
    scenario = numpy_scenario(duration=0.5)
    gains = per_joint(STABLE["model_based"])
    one_step = sim.evaluate(scenario, gains).cost[0]
    single = sim.engines.numpy.rk4_step

    def four_substeps(robot, X, Xd, tau, dt):
        for _ in range(4):
            X, Xd = single(robot, X, Xd, tau, dt / 4)
        return X, Xd

    monkeypatch.setattr(sim.engines.numpy, "rk4_step", four_substeps)
    refined = sim.evaluate(scenario, gains).cost[0]
    # reached: 1e-10 relative at these gains
    assert abs(one_step - refined) < 1e-6 * refined
