"""Reference trajectories: defaults, exact derivatives, reach checks, `head` and parameter errors."""

import json
import math
import re

import numpy as np
import pytest

from sim.errors import InvalidParameter, OutOfReach
from sim.kinematics import HOME, inverse_kinematics, jacobian
from sim.path_length import check_duration, path_length
from sim.robot import Robot
from sim.trajectories import TRAJECTORIES, Trajectory, make_trajectory
from tests.helpers.plant import PATH_PARAMS


@pytest.fixture(scope="module")
def robot():
    return Robot.default()


@pytest.fixture(scope="module")
def paths():
    return {kind: make_trajectory(kind, **PATH_PARAMS.get(kind, {})) for kind in TRAJECTORIES}


def test_names():
    assert TRAJECTORIES == ("sine", "spiral", "square", "random", "waypoints")


# ------------------------------------------------------------------------------ defaults
@pytest.mark.parametrize(
    "kind, samples", [("sine", 2000), ("spiral", 2000), ("square", 2000), ("random", 10000), ("waypoints", 2000)]
)
def test_defaults_sampled_at_control_rate(paths, kind, samples):
    path = paths[kind]
    assert path.name == kind and path.sample_time == 1e-3
    assert path.t.shape == (samples,) and path.X.shape == path.Xd.shape == path.Xdd.shape == (samples, 6)
    np.testing.assert_array_equal(path.t, np.arange(samples) * 1e-3)  # the end time is not a sample
    assert path.duration == pytest.approx(samples * 1e-3, rel=1e-15)
    for array in (path.t, path.X, path.Xd, path.Xdd):
        assert not array.flags.writeable


@pytest.mark.parametrize("kind", TRAJECTORIES)
def test_defaults_reachable(robot, paths, kind):
    paths[kind].check_reach(robot)
    psi = paths[kind].psi(robot)
    assert psi.shape == paths[kind].X.shape and np.all(np.isfinite(psi))


def test_sine_starts_at_home_moving(paths):
    path = paths["sine"]
    A = np.array([0.04, 0.06, 0.04, math.radians(5), math.radians(2), math.radians(2)])
    np.testing.assert_array_equal(path.X[0], HOME)
    np.testing.assert_allclose(path.Xd[0], A * 2 * np.pi * 3.0, rtol=1e-15)
    np.testing.assert_allclose(path.Xdd[0], 0.0, atol=1e-15)
    np.testing.assert_allclose(np.abs(path.X - HOME).max(axis=0), A, rtol=1e-12)


def test_spiral_starts_moving_along_the_helix(paths):
    path = paths["spiral"]
    np.testing.assert_allclose(path.X[0], [-0.15, 0.10, 0.85, 0, 0, 0], atol=1e-15)
    # x' = L/T, z' = r 2π n / T at t = 0
    np.testing.assert_allclose(path.Xd[0], [0.15, 0.0, 0.1 * 2 * np.pi * 3 / 2, 0, 0, 0], atol=1e-15)
    radius = np.hypot(path.X[:, 1], path.X[:, 2] - 0.85)
    np.testing.assert_allclose(radius, 0.10, rtol=1e-14)
    np.testing.assert_allclose(path.X[:, 3:], 0.0, atol=0.0)


def test_random_starts_at_home_at_rest(paths):
    path = paths["random"]
    np.testing.assert_array_equal(path.X[0], HOME)
    np.testing.assert_array_equal(path.Xd[0], 0.0)
    np.testing.assert_array_equal(path.Xdd[0], 0.0)


def test_square_visits_corners_counter_clockwise_at_rest(paths):
    path = paths["square"]
    corners = {0.0: (-0.1, -0.1), 0.5: (0.1, -0.1), 1.0: (0.1, 0.1), 1.5: (-0.1, 0.1)}
    for time, (x, y) in corners.items():
        k = round(time / path.sample_time)
        assert path.t[k] == pytest.approx(time, abs=1e-15)
        np.testing.assert_allclose(path.X[k], [x, y, 0.85, 0, 0, 0], atol=1e-15)
        np.testing.assert_allclose(path.Xd[k], 0.0, atol=1e-14)
        np.testing.assert_allclose(path.Xdd[k], 0.0, atol=1e-12)
    # mid-edge: half way along each edge, moving at the quintic's peak speed 1.875 e / T_seg
    speed = 1.875 * 0.2 / 0.5
    for k, (x, y), velocity in [
        (250, (0, -0.1), (speed, 0)),
        (750, (0.1, 0), (0, speed)),
        (1250, (0, 0.1), (-speed, 0)),
        (1750, (-0.1, 0), (0, -speed)),
    ]:
        np.testing.assert_allclose(path.X[k, :2], (x, y), atol=1e-15)
        np.testing.assert_allclose(path.Xd[k, :2], velocity, atol=1e-14)
    # the last sample is one step short of the closing corner: τ = 1 - 2e-3 of the quintic
    tau = 1 - 2e-3
    np.testing.assert_allclose(path.X[-1, :2], (-0.1, 0.1 - 0.2 * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)), atol=1e-15)
    np.testing.assert_allclose(path.X[:, 2:], np.broadcast_to(HOME[2:], (2000, 4)), atol=0.0)


# ------------------------------------------------------------------------------ exact derivatives
def _hermite_residual(path):
    """X(k+1) - X(k) - h/2 (X'(k) + X'(k+1)) - h²/12 (X''(k) - X''(k+1)) = h⁵/720 X⁽⁵⁾ + …"""
    h, X, Xd, Xdd = path.sample_time, path.X, path.Xd, path.Xdd
    return X[1:] - X[:-1] - h / 2 * (Xd[1:] + Xd[:-1]) - h * h / 12 * (Xdd[:-1] - Xdd[1:])


def _numerov_residual(path):
    """X(k+1) - 2 X(k) + X(k-1) - h²/12 (X''(k+1) + 10 X''(k) + X''(k-1)) = h⁶/240 X⁽⁶⁾ + …"""
    h, X, Xdd = path.sample_time, path.X, path.Xdd
    return X[2:] - 2 * X[1:-1] + X[:-2] - h * h / 12 * (Xdd[2:] + 10 * Xdd[1:-1] + Xdd[:-2])


@pytest.mark.parametrize("kind", TRAJECTORIES)
def test_derivatives_exact_at_the_samples(paths, kind):
    # Both relations hold to the truncation term, which at h = 1 ms is below 3e-13 (Hermite) and
    # 2e-14 (Numerov) on every default path: e.g. the sine's roll, A ω⁵ h⁵/720 = 2.9e-13 and
    # A ω⁶ h⁶/240 = 1.6e-14; rounding of X ≈ 0.85 adds ~1e-15. Derivatives with any O(h²) error
    # (finite differences: ~1e-4 on these paths) would leave residuals of 1e-8 or more.
    path = paths[kind]
    assert np.abs(_hermite_residual(path)).max() < 1e-12
    numerov = _numerov_residual(path)
    if kind == "square":  # the jerk jumps at the corners, where the 3-point relation straddles two segments
        numerov = np.delete(numerov, np.arange(499, numerov.shape[0], 500), axis=0)
    assert np.abs(numerov).max() < 1e-13


@pytest.mark.parametrize("kind", ["sine", "spiral", "square"])
def test_analytic_derivatives_match_fine_central_differences(paths, kind):
    # The analytic paths are the same path at any sample time: rebuild at h = 0.1 ms.
    h = 1e-4
    fine = make_trajectory(kind, sample_time=h)
    np.testing.assert_allclose(fine.X[::10], paths[kind].X, rtol=0, atol=1e-15)
    X, Xd, Xdd = fine.X, fine.Xd, fine.Xdd
    velocity = (X[2:] - X[:-2]) / (2 * h)
    acceleration = (X[2:] - 2 * X[1:-1] + X[:-2]) / h**2
    if kind == "square":  # the second difference errs by O(h) where the jerk jumps, at the corners
        corners = np.arange(4999, acceleration.shape[0], 5000)
        acceleration[corners] = Xdd[corners + 1]
    # truncation h²/6 X''' and h²/12 X'''' relative to the peaks is at most 6e-7 (the sine's roll,
    # h² ω²/6); rounding eps·|X|/h² is 2e-8 m/s² against peaks of 4.6–31 m/s²
    assert np.abs(velocity - Xd[1:-1]).max() < 1e-6 * np.abs(Xd).max()
    assert np.abs(acceleration - Xdd[1:-1]).max() < 1e-6 * np.abs(Xdd).max()


def test_random_trapezoid_integral_reproduces_the_path(paths):
    path = paths["random"]
    h, X, Xd, Xdd = path.sample_time, path.X, path.Xd, path.Xdd
    trapezoid = np.concatenate([np.zeros((1, 6)), np.cumsum(h / 2 * (Xd[1:] + Xd[:-1]), axis=0)])
    error = X - X[0] - trapezoid
    # Euler–Maclaurin: the composite trapezoid errs by -h²/12 (X''(t) - X''(0)) + O(h⁴), so the
    # integral of X' is second-order accurate, and once corrected with X'' accurate to O(h⁴) ~ 1e-11
    assert np.abs(error).max() < h**2 / 6 * np.abs(Xdd).max()
    assert np.abs(error).max() > 1e-7  # the O(h²) term is really there: X' is not a difference of X
    np.testing.assert_allclose(error, -(h**2) / 12 * (Xdd - Xdd[0]), rtol=0, atol=1e-10)
    # and likewise X' from X'': the O(h²) term now needs the jerk, here from differences of X''
    # (second order); what is left, O(h⁴) over 10 s, is ~1e-9 against an h² term of ~2e-5
    trapezoid_d = np.concatenate([np.zeros((1, 6)), np.cumsum(h / 2 * (Xdd[1:] + Xdd[:-1]), axis=0)])
    jerk = np.gradient(Xdd, h, axis=0, edge_order=2)
    error_d = Xd - Xd[0] - trapezoid_d
    assert np.abs(error_d).max() > 1e-6
    np.testing.assert_allclose(error_d, -(h**2) / 12 * (jerk - jerk[0]), rtol=0, atol=1e-8)


# ------------------------------------------------------------------------------ random path
def test_random_deterministic_per_seed_and_peak_equals_amplitude(paths):
    path = paths["random"]
    again = make_trajectory("random")
    for name in ("X", "Xd", "Xdd"):
        np.testing.assert_array_equal(getattr(again, name), getattr(path, name))
    other = make_trajectory("random", seed=2)
    assert np.abs(other.X - path.X).max() > 1e-2
    amplitude = np.array([0.05, 0.05, 0.04, math.radians(5), math.radians(4), math.radians(5)])
    for p in (path, other):
        np.testing.assert_allclose(np.abs(p.X - HOME).max(axis=0), amplitude, rtol=1e-12)


def test_random_custom_amplitude_and_center(robot):
    center = [0.02, -0.01, 0.86, 0.0, 0.01, 0.0]
    amplitude = [0.03, 0.0, 0.02, 0.0, 0.0, math.radians(3)]
    path = make_trajectory("random", amplitude=amplitude, center=center, duration=3.0, seed=7, cutoff=2.0)
    np.testing.assert_array_equal(path.X[0], center)
    np.testing.assert_allclose(np.abs(path.X - center).max(axis=0), amplitude, rtol=1e-12)
    np.testing.assert_array_equal(path.X[:, [1, 3, 4]], np.broadcast_to(np.array(center)[[1, 3, 4]], (3000, 3)))
    path.check_reach(robot)


# ------------------------------------------------------------------------------ joint space
def test_spiral_peak_joint_speed_about_165_deg_per_s(robot, paths):
    # measured: 163.4 °/s on the samples (docs/model.md; the paper says about 165 °/s)
    path = paths["spiral"]
    psi_d = np.einsum("kij,kj->ki", jacobian(robot, path.X), path.Xd)
    peak = np.rad2deg(np.abs(psi_d).max())
    assert 140.0 < peak < 190.0, peak


def test_psi_unwrapped_and_consistent_with_kinematics(robot, paths):
    path = paths["spiral"]
    psi = path.psi(robot)
    np.testing.assert_allclose(np.cos(psi), np.cos(inverse_kinematics(robot, path.X)), atol=1e-12)
    np.testing.assert_allclose(np.sin(psi), np.sin(inverse_kinematics(robot, path.X)), atol=1e-12)
    assert np.abs(np.diff(psi, axis=0)).max() < 0.01  # continuous: no 2π jumps
    # ψ' = J X' agrees with central differences of the joint angles, to O(h²)
    h = path.sample_time
    psi_d = np.einsum("kij,kj->ki", jacobian(robot, path.X), path.Xd)
    np.testing.assert_allclose((psi[2:] - psi[:-2]) / (2 * h), psi_d[1:-1], rtol=0, atol=2e-4)


# ------------------------------------------------------------------------------ reach
def test_out_of_reach_names_leg_and_time(robot):
    path = make_trajectory("spiral", radius=0.5)
    with pytest.raises(OutOfReach, match=r"at t = 0 s: leg") as info:
        path.check_reach(robot)
    assert info.value.legs and info.value.time == 0.0
    with pytest.raises(OutOfReach):
        path.psi(robot)


def test_out_of_reach_first_time(robot):
    # the paper's 250 mm spiral leaves this workspace part way along the first turn
    path = make_trajectory("spiral", radius=0.25)
    with pytest.raises(OutOfReach) as info:
        path.check_reach(robot)
    error = info.value
    k = round(error.time / path.sample_time)
    assert 0 < k and error.index == k and error.time == path.t[k]
    assert f"t = {error.time:.6g} s" in str(error) and f"leg {error.legs[0]}" in str(error)
    path.head(k * path.sample_time).check_reach(robot)  # every earlier sample is reachable


def test_non_finite_pose_out_of_reach(robot, paths):
    path = paths["sine"]
    X = np.array(path.X)
    X[7, 4] = np.nan
    bad = Trajectory("sine", path.params, path.sample_time, path.t, X, path.Xd, path.Xdd)
    with pytest.raises(OutOfReach) as info:
        bad.check_reach(robot)
    assert info.value.time == path.t[7] and info.value.legs == (1, 2, 3, 4, 5, 6)


# ------------------------------------------------------------------------------ head
def test_head_keeps_the_path(paths):
    path = paths["sine"]
    head = path.head(0.5)
    assert head.t.shape == (500,) and head.duration == pytest.approx(0.5)
    assert head.name == path.name and head.params == path.params and head.sample_time == path.sample_time
    for name in ("t", "X", "Xd", "Xdd"):
        np.testing.assert_array_equal(getattr(head, name), getattr(path, name)[:500])
        assert not getattr(head, name).flags.writeable
    assert path.head(path.duration).t.shape == path.t.shape


@pytest.mark.parametrize("duration", [0.1005, 0.0, -1.0, 2.001, math.nan, math.inf, "1"])
def test_head_rejects_bad_durations(paths, duration):
    with pytest.raises(InvalidParameter) as info:
        paths["sine"].head(duration)
    assert info.value.field == "duration"


# ------------------------------------------------------------------------------ parameters
def test_params_resolved_json_and_rebuild(paths):
    for kind, path in paths.items():
        text = json.dumps(path.params)
        rebuilt = make_trajectory(kind, sample_time=path.sample_time, **json.loads(text))
        np.testing.assert_array_equal(rebuilt.X, path.X)
        np.testing.assert_array_equal(rebuilt.Xdd, path.Xdd)
    assert paths["sine"].params == {
        "amplitude": [0.04, 0.06, 0.04, math.radians(5), math.radians(2), math.radians(2)],
        "frequency": 3.0,
        "duration": 2.0,
        "center": [0.0, 0.0, 0.85, 0.0, 0.0, 0.0],
    }
    assert set(paths["spiral"].params) == {"radius", "length", "turns", "duration", "center"}
    assert set(paths["square"].params) == {"edge", "segment_time", "center"}
    assert paths["random"].params["seed"] == 1 and paths["random"].params["order"] == 8


def test_overrides_change_the_path():
    path = make_trajectory("sine", frequency=1.0, duration=1.0, amplitude=[0.01, 0, 0, 0, 0, 0])
    assert path.t.shape == (1000,)
    np.testing.assert_allclose(path.X[250], HOME + [0.01, 0, 0, 0, 0, 0], atol=1e-15)
    square = make_trajectory("square", edge=0.1, segment_time=0.25, center=[0.01, 0.02, 0.8, 0, 0, 0])
    assert square.duration == pytest.approx(1.0)
    np.testing.assert_allclose(square.X[500], [0.06, 0.07, 0.8, 0, 0, 0], atol=1e-15)


def test_unknown_kind_and_parameter():
    with pytest.raises(InvalidParameter, match="trajectory: unknown kind 'circle'") as info:
        make_trajectory("circle")
    assert isinstance(info.value, ValueError) and info.value.field == "trajectory"
    with pytest.raises(ValueError) as info:
        make_trajectory("square", duration=2.0)
    assert isinstance(info.value, InvalidParameter) and info.value.field == "trajectory_params.duration"
    assert "unknown parameter" in str(info.value)


@pytest.mark.parametrize(
    "kind, params, field, message",
    [
        ("sine", {"frequency": 0.0}, "trajectory_params.frequency", "> 0"),
        ("sine", {"frequency": math.nan}, "trajectory_params.frequency", "finite"),
        ("sine", {"duration": -2.0}, "trajectory_params.duration", "> 0"),
        ("sine", {"duration": 2.0005}, "trajectory_params.duration", "whole number of samples"),
        ("sine", {"amplitude": [0.01, 0.02]}, "trajectory_params.amplitude", "6 values"),
        ("sine", {"amplitude": [-0.01, 0, 0, 0, 0, 0]}, "trajectory_params.amplitude", ">= 0"),
        ("spiral", {"radius": math.inf}, "trajectory_params.radius", "finite"),
        ("spiral", {"turns": True}, "trajectory_params.turns", "number"),
        ("spiral", {"center": [0, 0, "a", 0, 0, 0]}, "trajectory_params.center", "6 numbers"),
        ("square", {"segment_time": 0.0}, "trajectory_params.segment_time", "> 0"),
        ("square", {"segment_time": 0.5004}, "trajectory_params.segment_time", "whole number of samples"),
        ("random", {"order": 2}, "trajectory_params.order", "in [3, 12]"),
        ("random", {"order": 8.5}, "trajectory_params.order", "integer"),
        ("random", {"seed": -1}, "trajectory_params.seed", ">= 0"),
        ("random", {"cutoff": 600.0}, "trajectory_params.cutoff", "Nyquist"),
    ],
)
def test_invalid_values_name_field_and_limit(kind, params, field, message):
    with pytest.raises(InvalidParameter, match=re.escape(message)) as info:
        make_trajectory(kind, **params)
    assert info.value.field == field


@pytest.mark.parametrize("sample_time, message", [(0.0, "> 0"), (0.2, "<= 0.1"), (math.nan, "finite")])
def test_invalid_sample_time(sample_time, message):
    with pytest.raises(InvalidParameter, match=message) as info:
        make_trajectory("sine", sample_time=sample_time)
    assert info.value.field == "sample_time"


def test_coarse_sample_time_allowed():
    path = make_trajectory("spiral", sample_time=0.1)
    assert path.t.shape == (20,)


@pytest.mark.parametrize(
    ("kind", "params", "field"),
    [
        ("spiral", {"duration": 61.0}, "trajectory_params.duration"),
        ("square", {"segment_time": 16.0}, "trajectory_params.segment_time"),
    ],
)
def test_a_path_too_long_is_refused_before_it_is_sampled(kind, params, field):
    with pytest.raises(InvalidParameter, match="at most 60 s") as error:
        check_duration(kind, params, at_most=60.0)
    assert error.value.field == field
    check_duration(kind, {}, at_most=60.0)  # the defaults last 2 s


@pytest.mark.parametrize("kind", ["sine", "spiral", "square", "random"])
def test_a_paths_length_is_known_before_it_is_sampled(kind):
    path = make_trajectory(kind)
    assert path_length(kind, {}) == pytest.approx(path.t[-1] + path.sample_time)
    assert path_length("square", {"segment_time": 3.0}) == 12.0 and path_length("spiral", {"duration": "x"}) is None
