"""The `waypoints` path: a clamped quintic spline through the rows, its exact derivatives, its checks,
and the square path sampled as waypoints tracking as the square does."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

import sim
from sim.errors import InvalidParameter, OutOfReach
from sim.names import MAX_WAYPOINTS
from sim.path_length import check_duration
from sim.trajectories import make_trajectory, waypoint_spline
from tests.helpers.plant import STABLE, WAYPOINTS, per_joint

ROWS = np.array(WAYPOINTS)
TIMES = ROWS[:, 0]


@pytest.fixture(scope="module")
def path():
    return sim.Trajectory.from_waypoints(WAYPOINTS)


@pytest.fixture(scope="module")
def spline():
    return waypoint_spline(WAYPOINTS)


# ------------------------------------------------------------------------------ the spline
def test_it_passes_through_every_waypoint(path, spline):
    np.testing.assert_allclose(spline(TIMES), ROWS[:, 1:], rtol=0, atol=1e-12)
    # the waypoints' times lie on the 1 ms grid here, so the samples hold them too (all but the
    # last, at the end time, which is not a sample)
    for t, pose in zip(TIMES[:-1], ROWS[:-1, 1:], strict=True):
        np.testing.assert_allclose(path.X[round(t / path.sample_time)], pose, rtol=0, atol=1e-12)


def test_it_rests_at_both_ends(path, spline):
    for end in (TIMES[0], TIMES[-1]):
        np.testing.assert_allclose(spline.derivative(1)(end), 0.0, atol=1e-12)
        np.testing.assert_allclose(spline.derivative(2)(end), 0.0, atol=1e-10)
    np.testing.assert_allclose(path.Xd[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(path.Xdd[0], 0.0, atol=1e-10)
    np.testing.assert_array_equal(path.X[0], ROWS[0, 1:])


def test_rates_and_accelerations_are_continuous_at_interior_waypoints(spline):
    # C⁴ inside: derivatives 1 to 4 agree from both sides of each interior row; the 5th jumps
    # (it is piecewise constant), which shows the test can tell a knot is there
    eps = 1e-9
    for t in TIMES[1:-1]:
        for order in (1, 2, 3, 4):
            d = spline.derivative(order)
            scale = np.abs(d(np.linspace(0, TIMES[-1], 201))).max()
            np.testing.assert_allclose(d(t - eps), d(t + eps), rtol=0, atol=1e-6 * scale)
        fifth = spline.derivative(5)
        assert np.abs(fifth(t - eps) - fifth(t + eps)).max() > 1e-3 * np.abs(fifth(t + eps)).max()


def test_derivatives_are_the_spline_s_own_not_differences(path):
    h, X, Xd, Xdd = path.sample_time, path.X, path.Xd, path.Xdd
    # central differences of X and Xd agree with Xd and Xdd to their O(h²) error, h²/6 max|X'''|
    # and h²/6 max|X''''|
    spline = waypoint_spline(WAYPOINTS)
    t = np.linspace(0, TIMES[-1], 4001)
    bound3 = h * h / 6 * np.abs(spline.derivative(3)(t)).max()
    bound4 = h * h / 6 * np.abs(spline.derivative(4)(t)).max()
    np.testing.assert_allclose((X[2:] - X[:-2]) / (2 * h), Xd[1:-1], rtol=0, atol=1.01 * bound3 + 1e-12)
    np.testing.assert_allclose((Xd[2:] - Xd[:-2]) / (2 * h), Xdd[1:-1], rtol=0, atol=1.01 * bound4 + 1e-10)
    # and to the spline's order: the Hermite relation of X, X', X'' holds to h⁵/720 X⁽⁵⁾, below
    # 1e-12 here, where derivatives by differences would leave residuals around 1e-8
    hermite = X[1:] - X[:-1] - h / 2 * (Xd[1:] + Xd[:-1]) - h * h / 12 * (Xdd[:-1] - Xdd[1:])
    bound5 = h**5 / 720 * np.abs(spline.derivative(5)(t)).max()
    assert np.abs(hermite).max() <= 1.01 * bound5 + 1e-14 < 1e-12


def test_two_waypoints_are_the_rest_to_rest_quintic():
    start, end = np.array(sim.HOME), np.array(sim.HOME) + [0.05, -0.02, 0.01, 0.02, 0.0, -0.03]
    path = sim.Trajectory.from_waypoints([[0.0, *start], [0.5, *end]])
    tau = (path.t / 0.5)[:, None]
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    np.testing.assert_allclose(path.X, start + (end - start) * s, rtol=0, atol=1e-13)
    np.testing.assert_allclose(path.Xd, (end - start) * 30 * tau**2 * (1 - tau) ** 2 / 0.5, rtol=0, atol=1e-11)


def test_a_duration_takes_the_head_and_params_rebuild_the_path(path):
    head = sim.Trajectory.from_waypoints(WAYPOINTS, duration=0.7)
    assert head.t.shape == (700,) and head.params["duration"] == 0.7
    np.testing.assert_array_equal(head.X, path.X[:700])
    np.testing.assert_array_equal(head.Xdd, path.Xdd[:700])
    assert path.params == {"waypoints": WAYPOINTS, "duration": 2.0}
    rebuilt = make_trajectory("waypoints", **json.loads(json.dumps(path.params)))
    np.testing.assert_array_equal(rebuilt.Xd, path.Xd)


def test_a_coarser_sample_time_samples_the_same_spline(spline):
    coarse = sim.Trajectory.from_waypoints(WAYPOINTS, sample_time=0.01)
    assert coarse.t.shape == (200,)
    np.testing.assert_allclose(coarse.X, spline(coarse.t), rtol=0, atol=1e-15)


# ------------------------------------------------------------------------------ checks
def _rows(*changes):
    rows = [list(row) for row in WAYPOINTS]
    for index, column, value in changes:
        rows[index][column] = value
    return rows


@pytest.mark.parametrize(
    "waypoints, field, message",
    [
        (None, "trajectory_params.waypoints", "is required"),
        ("0,0,0", "trajectory_params.waypoints", "must be a list of rows"),
        (WAYPOINTS[:1], "trajectory_params.waypoints", f"2 to {MAX_WAYPOINTS:,} rows, got 1"),
        ([WAYPOINTS[0]] * (MAX_WAYPOINTS + 1), "trajectory_params.waypoints", "got 5,001"),
        ([*WAYPOINTS[:2], WAYPOINTS[2][:6], *WAYPOINTS[3:]], "trajectory_params.waypoints", "waypoint 3: must be 7"),
        ([*WAYPOINTS[:3], [*WAYPOINTS[3], 1.0]], "trajectory_params.waypoints", "waypoint 4: must be 7 numbers"),
        (_rows((1, 2, "a")), "trajectory_params.waypoints", "waypoint 2: must be 7 numbers"),
        (_rows((4, 3, float("nan"))), "trajectory_params.waypoints", "waypoint 5: must be finite"),
        (_rows((0, 0, 0.1)), "trajectory_params.waypoints", "waypoint 1: the path starts at t = 0 s"),
        (_rows((3, 0, 0.8)), "trajectory_params.waypoints", "waypoint 4: times must increase strictly"),
        (_rows((5, 0, 2.0005)), "trajectory_params.waypoints", "the last waypoint's time"),
    ],
)
def test_bad_waypoints_name_the_row(waypoints, field, message):
    with pytest.raises(InvalidParameter, match=re.escape(message)) as info:
        make_trajectory("waypoints", waypoints=waypoints)
    assert info.value.field == field


def test_a_duration_past_the_last_waypoint_is_refused():
    with pytest.raises(InvalidParameter, match="exceeds the last waypoint's time 2.0 s") as info:
        sim.Trajectory.from_waypoints(WAYPOINTS, duration=2.5)
    assert info.value.field == "trajectory_params.duration"
    with pytest.raises(InvalidParameter, match="whole number of samples") as info:
        sim.Trajectory.from_waypoints(WAYPOINTS, duration=1.0005)
    assert info.value.field == "trajectory_params.duration"


def test_the_first_waypoint_out_of_reach_is_named_with_its_time_and_legs(robot):
    far = _rows((3, 3, 1.4))  # waypoint 4 (t = 1.2 s) 55 cm above home: no leg reaches it
    path = sim.Trajectory.from_waypoints(far)
    with pytest.raises(OutOfReach, match=r"waypoint 4 out of reach at t = 1.2 s: legs? \d") as info:
        path.check_reach(robot)
    assert info.value.waypoint == 4 and info.value.time == 1.2 and info.value.legs


def test_a_path_that_leaves_the_workspace_between_reachable_waypoints_names_the_sample(robot):
    # a lift of 16 cm, about 2 mm short of where a leg gives out, held from 0.1 s to 0.3 s: every
    # row is reachable, but the spline overshoots the plateau (to about 36 cm) on its way up
    high = [0.0, 0.0, 0.85 + 0.16, 0.0, 0.0, 0.0]
    rows = [[0.0, *sim.HOME], [0.1, *high], [0.3, *high], [0.4, *sim.HOME]]
    for row in rows:
        sim.Trajectory.from_waypoints([[0.0, *row[1:]], [0.1, *row[1:]]]).check_reach(robot)
    with pytest.raises(OutOfReach) as info:
        sim.Trajectory.from_waypoints(rows).check_reach(robot)
    assert info.value.waypoint is None and 0.0 < info.value.time < 0.3
    assert "pose out of reach" in str(info.value)


def test_the_length_check_reads_the_last_waypoint():
    long = [[0.0, *sim.HOME], [61.0, *sim.HOME]]
    with pytest.raises(InvalidParameter, match="makes a path of 61 s; at most 60 s") as info:
        check_duration("waypoints", {"waypoints": long}, at_most=60.0)
    assert info.value.field == "trajectory_params.waypoints"
    check_duration("waypoints", {"waypoints": long, "duration": 30.0}, at_most=60.0)
    check_duration("waypoints", {"waypoints": "not rows"}, at_most=60.0)  # left to make_trajectory


# ------------------------------------------------------------------------------ tracking
@pytest.mark.parametrize("controller", ["pid", "fic", "observer_pd", "model_based"])  # the paper's four
def test_the_square_sampled_every_50_ms_tracks_as_the_square(controller):
    """The square starts and ends at rest, so a clamped spline through its poses every 50 ms is
    nearly the same path: the same gains give e_MS within 1 % on both."""
    square = make_trajectory("square")
    rows = [[square.t[k], *square.X[k]] for k in range(0, 2000, 50)] + [[2.0, *square.X[0]]]  # closes the square
    sampled = sim.Trajectory.from_waypoints(rows)
    assert sampled.t.shape == square.t.shape
    gains = per_joint(STABLE[controller], 1)
    on_square = sim.evaluate(sim.Scenario(controller=controller, trajectory=square), gains)
    on_waypoints = sim.evaluate(sim.Scenario(controller=controller, trajectory=sampled), gains)
    assert not on_square.diverged[0] and not on_waypoints.diverged[0]
    assert on_waypoints.e_ms[0] == pytest.approx(on_square.e_ms[0], rel=0.01)
