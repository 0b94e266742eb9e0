"""Scenarios that ask for the same reference path share one, built and checked once; the lazy
properties of scenarios and robots do not make threads wait for each other."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import sim
from sim._lazy import lazy_property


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
