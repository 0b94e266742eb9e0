"""Scenarios that ask for the same reference path share one, built and checked once; the lazy
properties of scenarios and robots do not make threads wait for each other."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import sim
from sim._lazy import lazy_property
from sim.controllers.registry import REGISTRY
from sim.controllers.tracks import controller_tracks


def test_equal_paths_are_one_path():
    a = sim.Scenario(trajectory="spiral", duration=0.2, seed=1)
    b = sim.Scenario(trajectory="spiral", duration=0.2, seed=2, noise_std=0.0, controller="pid")
    assert a.reference is b.reference
    assert not a.reference.X.flags.writeable  # shared, so read-only


@pytest.mark.parametrize(
    "other",
    [
        {"duration": 0.3},
        {"sample_time": 0.002},
        {"trajectory_params": {"radius": 0.02}},
        {"trajectory": "sine"},
        {"robot": sim.Robot.default().replace(tau_max=100.0)},
    ],
)
def test_another_path_or_robot_is_another_path(other):
    base = {"trajectory": "spiral", "duration": 0.2}
    a, b = sim.Scenario(**base), sim.Scenario(**{**base, **other})
    assert a.reference is not b.reference
    fresh = sim.make_trajectory(b.trajectory, sample_time=b.sample_time, **b.trajectory_params).head(b.duration)
    np.testing.assert_array_equal(b.reference.X, fresh.X)


def test_a_path_out_of_reach_fails_every_time():
    for _ in range(2):
        with pytest.raises(sim.OutOfReach):
            sim.Scenario(trajectory="spiral", trajectory_params={"radius": 5.0}).reference  # noqa: B018


def test_the_model_robot_is_checked_too():
    small = sim.Robot.default().replace(a_l=0.364)  # lower links half as long: the spiral is out of its reach
    plain = sim.Scenario(controller="model_based", duration=0.2)
    modelled = sim.Scenario(controller="model_based", duration=0.2, model_robot=small)
    assert plain.reference.t.shape == (200,)
    with pytest.raises(sim.OutOfReach):
        modelled.reference  # noqa: B018
    # the PID controller has no model: its path is the plain one
    assert sim.Scenario(controller="pid", duration=0.2, model_robot=small).reference is plain.reference


class _Slow:
    def __init__(self, started: threading.Event, release: threading.Event):
        self.started, self.release, self.calls = started, release, 0

    @lazy_property
    def value(self):
        self.calls += 1
        self.started.set()
        return self.release.wait(timeout=10)  # True if another instance's value was computed meanwhile


def test_a_lazy_value_is_computed_once_and_holds_no_lock_across_instances():
    started, release = threading.Event(), threading.Event()
    slow = _Slow(started, release)
    result = []
    thread = threading.Thread(target=lambda: result.append(slow.value))
    thread.start()
    assert started.wait(timeout=10)
    # another instance's value, while the first is being computed: with Python 3.11's
    # functools.cached_property this would wait for the first one (one lock for all instances)
    other = _Slow(threading.Event(), threading.Event())
    other.release.set()
    assert other.value is True
    release.set()
    thread.join(timeout=10)
    assert result == [True]
    assert slow.value is True and slow.calls == 1


def test_equal_scenarios_share_the_joint_reference_and_the_tracks():
    a = sim.Scenario(controller="computed_torque", duration=0.2, seed=1)
    b = sim.Scenario(controller="computed_torque", duration=0.2, seed=2, noise_std=0.0)
    assert a.prepared.psi_ref is b.prepared.psi_ref
    assert all(a.prepared.tracks[name] is b.prepared.tracks[name] for name in a.prepared.tracks)
    assert a.prepared.tracks is not b.prepared.tracks  # each scenario its own dictionary of the shared arrays
    assert not np.array_equal(a.prepared.noise, b.prepared.noise)  # the noise is the scenario's own
    fresh = controller_tracks(REGISTRY["computed_torque"], a.robot, a.reference, feedforward=a.feedforward)
    for name, values in fresh.items():
        np.testing.assert_array_equal(b.prepared.tracks[name], values)
        assert not b.prepared.tracks[name].flags.writeable


@pytest.mark.parametrize("other", [{"feedforward": "full"}, {"model_robot": sim.Robot.default().replace(m_p=120.0)}])
def test_another_model_or_option_is_other_tracks(other):
    base = {"controller": "model_based", "duration": 0.2}
    a, b = sim.Scenario(**base), sim.Scenario(**{**base, **other})
    assert not np.array_equal(a.prepared.tracks["feedforward"], b.prepared.tracks["feedforward"])
    model = b.model_robot or b.robot
    fresh = controller_tracks(REGISTRY["model_based"], model, b.reference, feedforward=b.feedforward)
    np.testing.assert_array_equal(b.prepared.tracks["feedforward"], fresh["feedforward"])


@pytest.mark.parametrize("controller", ["computed_torque", "model_based"])
def test_the_tracks_at_some_samples_are_the_whole_paths_there(controller):
    samples = np.array([0, 7, 100, 249])
    alone = sim.Scenario(controller=controller, duration=0.25, trajectory_params={"radius": 0.011})
    at = alone.tracks_at(samples)  # no equal scenario has its tracks yet: these samples alone are computed
    whole = sim.Scenario(controller=controller, duration=0.25, trajectory_params={"radius": 0.011}).prepared.tracks
    assert sorted(at) == sorted(whole)
    for name, values in whole.items():
        np.testing.assert_array_equal(at[name], values[samples])  # bit for bit
        np.testing.assert_array_equal(alone.tracks_at(samples)[name], values[samples])  # now from the shared ones
