"""The delay margin from the characteristic loci against the spectral radius stepped one sample at a time,
and computed torque's forms built once per gain set against its law at every pose."""

from __future__ import annotations

import numpy as np
import pytest

import sim
from sim.controllers.linear import linear_form
from sim.margins.frequency import FACTORED_FROM, LOCI_FROM, grid, sweep
from sim.margins.loci import above_one, crossing_delays
from sim.margins.loop import Loop, controller_response
from sim.margins.report import prepare
from sim.margins.stability import delay_margin, spectral_radius
from tests.helpers.plant import STABLE

CASES = [("pid", 1.0), ("observer_pd", 0.3), ("model_based", 0.3), ("computed_torque", 1.0), ("computed_torque", 0.4)]


def _loop(name: str, scale: float, **scenario) -> Loop:
    gains = [
        STABLE[name][g] * (scale if g in sim.controllers.REGISTRY[name].loop_gains else 1.0)
        for g in sim.names.GAINS[name]
    ]
    _, _, loop, _ = prepare(None, sim.Scenario(controller=name, **scenario), name, np.array(gains), 0.5)
    return loop


def _tau(loop: Loop) -> np.ndarray:
    """τ (P,) of gain set 0 at every pose, its loci read on the whole grid."""
    omega = grid(loop.plant.sample_time)
    return crossing_delays(loop, omega, np.array([0]), above_one(loop.response(omega)[:1]), prune=False)[0]


def _first_unstable(loop: Loop, pose: int, limit: int = 60) -> int:
    """The least extra delay at which the loop of gain set 0 is unstable at `pose`, stepped from 0."""
    for m in range(limit):
        if spectral_radius(loop, 1.0, m, pairs=np.array([pose]))[0, 0] >= 1.0:
            return m
    raise AssertionError(f"still stable with {limit} more samples")


@pytest.mark.parametrize(("name", "scale"), CASES)
def test_each_poses_loci_give_the_delay_that_destabilises_it(name, scale):
    loop = _loop(name, scale)
    tau = _tau(loop)
    assert np.all(np.isfinite(tau)) and np.all(tau > 0.0)
    for pose in (0, 2):
        # stable with every whole delay below τ, unstable with the first one above it
        assert _first_unstable(loop, pose) == int(np.ceil(tau[pose]))


@pytest.mark.parametrize(("name", "scale"), CASES)
def test_the_margin_from_the_loci_is_the_stepped_one(name, scale):
    loop = _loop(name, scale)
    omega = grid(loop.plant.sample_time)
    rows = np.array([0])
    swept = sweep(loop, omega, rows)
    estimate = swept.delay / loop.plant.sample_time
    stepped = delay_margin(loop, rows, estimate, swept.delay_pose)
    tau = _tau(loop)[None]
    assert delay_margin(loop, rows, estimate, swept.delay_pose, tau)[0] == stepped[0] == int(np.ceil(tau.min())) - 1
    # the sweep reads the loci only where the estimate says the margin is long; pruned, the least is kept
    read = crossing_delays(loop, omega, rows, swept.above)
    if estimate[0] >= LOCI_FROM:
        assert read.min() == pytest.approx(tau.min(), rel=1e-9)
        assert np.all(read[np.isfinite(read)] == pytest.approx(tau[np.isfinite(read)], rel=1e-9))
    else:
        assert np.all(np.isnan(read))


def test_a_lag_and_a_delay_enter_the_loci():
    loop = _loop("observer_pd", 0.3, robot=sim.Robot.default().replace(actuator_time_constant=0.002), delay_samples=2)
    assert _first_unstable(loop, 1) == int(np.ceil(_tau(loop)[1]))


def test_computed_torques_forms_once_per_gain_set_are_its_law_at_every_pose():
    scenario = sim.Scenario(controller="computed_torque")
    sets = np.array([list(STABLE["computed_torque"].values()), [900.0, 40.0, 6e5, 2e3]])
    _, plant, loop, _ = prepare(None, scenario, "computed_torque", sets, 0.5)
    assert loop.factored is not None
    names = sim.names.GAINS["computed_torque"]
    inertia = scenario.prepared.tracks["inertia"]
    for n, gains in enumerate(sets):
        for p in (0, 3):
            law = linear_form(
                "computed_torque",
                dict(zip(names, gains, strict=True)),
                plant.sample_time,
                tracks={"inertia": inertia[plant.indices[p]]},
            )
            for part, ours in zip("ABCD", loop.forms, strict=True):
                np.testing.assert_allclose(ours[n, p], getattr(law, part), rtol=1e-13, atol=0.0)
    # K_p(z) = M_p K(z): the sweep's response, once per gain set, against the forms at each pose
    z = np.exp(1j * grid(plant.sample_time)[::20] * plant.sample_time)
    direct = controller_response(loop.forms, z[None, None, :])
    factored = loop.factored.left[None, :, None] @ controller_response(loop.factored.base, z[None, None, :])
    np.testing.assert_allclose(factored, direct, rtol=1e-12, atol=1e-12 * np.abs(direct).max())


def test_computed_torques_loci_counts_through_its_gain_free_part_are_its_loops():
    # FACTORED_FROM gain sets and more: the counts come from M_q P's eigenvalues times k(z), the six
    # joints' k equal only up to rounding; they must be the counts of each loop's own eigenvalues
    base = np.array(list(STABLE["computed_torque"].values()))
    sets = base * np.array([[1.0, 1.0, 1.0, 1.0], [0.4, 1.0, 1.0, 1.0], [1.0, 0.5, 1.0, 1.0], [0.6, 0.7, 1.0, 1.0]])
    assert sets.shape[0] >= FACTORED_FROM
    _, plant, loop, _ = prepare(None, sim.Scenario(controller="computed_torque"), "computed_torque", sets, 0.5)
    omega = grid(plant.sample_time)
    rows = np.arange(sets.shape[0])
    swept = sweep(loop, omega, rows)
    read = np.flatnonzero(swept.above[:, 0, 0] >= 0)
    assert read.size >= 2  # the loci are read for most of these gain sets
    np.testing.assert_array_equal(swept.above[read], above_one(loop.response(omega)[read]))


@pytest.mark.parametrize("name", ["computed_torque", "pid"])
def test_the_loci_pruned_keep_each_gain_sets_least_delay_bit_for_bit(name):
    # crossings whose narrow brackets put them above another's are dropped; the least τ, its pose and
    # every τ still read are the numbers of the loci refined one and all
    rng = np.random.default_rng(3)
    scale = 10.0 ** rng.uniform(-0.4, 0.2, (12, 1))
    gains = np.array(list(STABLE[name].values())) * np.where(
        [g in sim.controllers.REGISTRY[name].loop_gains for g in sim.names.GAINS[name]], scale, 1.0
    )
    _, plant, loop, _ = prepare(None, sim.Scenario(controller=name), name, gains, 0.2)
    rows = np.flatnonzero(spectral_radius(loop).max(axis=1) < 1.0)
    omega = grid(plant.sample_time)
    swept = sweep(loop, omega, rows)
    read = np.flatnonzero(swept.above[:, 0, 0] >= 0)
    assert read.size >= 3
    pruned = crossing_delays(loop, omega, rows[read], swept.above[read])
    every = crossing_delays(loop, omega, rows[read], swept.above[read], prune=False)
    assert np.array_equal(pruned.min(axis=1), every.min(axis=1))
    assert np.array_equal(np.argmin(pruned, axis=1), np.argmin(every, axis=1))
    kept = np.isfinite(pruned)
    assert np.array_equal(pruned[kept], every[kept])
    assert np.count_nonzero(np.isfinite(every) & ~kept) > 0  # some poses were pruned: the test tests something
