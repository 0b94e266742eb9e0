import math

import numpy as np
import pytest

import sim


def test_default_is_the_robot_of_docs_model(robot):
    assert robot.a_u == 0.63 and robot.a_l == 0.728
    assert np.array_equal(robot.h, [1.39, 1.287, 1.335, 0.848, 0.742, 0.303])
    assert (robot.s_1, robot.s_2) == (0.774, 0.06)
    assert (robot.m_p, robot.m_u, robot.m_l, robot.J_m) == (100.0, 10.0, 5.0, 0.5)
    assert np.array_equal(robot.platform_inertia, np.diag([15.0, 15.0, 30.0]))
    assert robot.b == 0.0 and robot.tau_max == 2000.0
    assert robot.arm_inertia == pytest.approx(10.0 * 0.63**2 / 3.0 + 0.5)


def test_robot_is_immutable(robot):
    with pytest.raises(AttributeError):
        robot.a_u = 1.0
    with pytest.raises(ValueError):
        robot.h[0] = 2.0
    with pytest.raises(ValueError):
        robot.platform_joints[0, 0] = 1.0


def test_platform_joints_pair_legs_at_vertices(robot):
    p = robot.platform_joints
    assert np.allclose(np.linalg.norm(p[:, :2], axis=1), math.hypot(0.774, 0.03))
    for vertex in range(3):
        assert np.linalg.norm(p[vertex] - p[vertex + 3]) == pytest.approx(0.06)
    assert np.allclose(p.sum(axis=0), 0.0, atol=1e-15)
    assert p[3, 0] < 0.0 < p[0, 0]  # vertex 0 at 90°, t_0 = -x: its minus joint lies towards +x


def test_toml_round_trip(tmp_path, robot):
    changed = robot.replace(m_p=120.0, tau_max=math.inf, b=100.0, h=[1.4, 1.3, 1.3, 0.85, 0.74, 0.3])
    path = tmp_path / "robot.toml"
    changed.save(path)
    assert "inf" in path.read_text()
    loaded = sim.Robot.load(path)
    assert loaded == changed
    assert loaded.digest() == changed.digest() != robot.digest()


@pytest.mark.parametrize(
    "field, value",
    [
        ("a_u", -0.1),
        ("a_l", 0.0),
        ("m_p", -1.0),
        ("m_l", 0.0),
        ("h", [1.0] * 5),
        ("h", [1, 1, 1, 1, 1, -1]),
        ("b", -1.0),
        ("tau_max", 0.0),
        ("platform_inertia", [1.0, 1.0, 5.0]),
        ("s_1", math.nan),
        ("m_u", "heavy"),
    ],
)
def test_invalid_fields_name_the_field(robot, field, value):
    with pytest.raises(sim.InvalidParameter, match=field):
        robot.replace(**{field: value})


def test_unknown_field_and_bad_toml(tmp_path, robot):
    with pytest.raises(ValueError, match="mass"):
        robot.replace(mass=1.0)
    path = tmp_path / "bad.toml"
    path.write_text("[robot]\na_u = -1.0\n")
    with pytest.raises(sim.InvalidParameter, match="a_u"):
        sim.Robot.load(path)
    path.write_text("a_u = = 1")
    with pytest.raises(sim.InvalidParameter, match="TOML"):
        sim.Robot.load(path)


def test_the_actuator_fields_at_their_defaults_leave_the_digest(tmp_path, robot):
    """A robot that does not use the fields added later keeps its stored form and digest."""
    spelled_out = robot.replace(coulomb=0.0, coulomb_velocity=0.05, actuator_time_constant=0.0)
    assert spelled_out.to_dict() == robot.to_dict() and spelled_out.digest() == robot.digest()
    assert not set(sim.robot.ADDED_FIELDS) & set(robot.to_dict())
    rough = robot.replace(coulomb=40.0, coulomb_velocity=0.08, actuator_time_constant=2e-3)
    assert rough.digest() != robot.digest()
    path = tmp_path / "rough.toml"
    rough.save(path)
    loaded = sim.Robot.load(path)
    assert loaded == rough and loaded.actuator_time_constant == 2e-3 and loaded.coulomb_velocity == 0.08
