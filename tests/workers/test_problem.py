"""The pymoo problem: layouts map log10 variables to per-joint SI gains; one batched call per generation."""

from __future__ import annotations

import numpy as np
import pytest

import sim
import workers
from tests.helpers.jobs import spec_dict
from workers.spec.jobspec import JobSpec
from workers.tuning.problem import JOINT_SLOTS, GainLayout


def _layout(layout, controller="model_based"):
    return GainLayout.from_spec(JobSpec.model_validate({"controller": controller, "layout": layout}))


@pytest.mark.parametrize(("layout", "n_var"), [("shared", 4), ("paper", 12), ("per_joint", 24)])
def test_variables_per_layout(layout, n_var):
    gl = _layout(layout)
    assert gl.n_var == n_var == len(gl.variable_names) == gl.lower.shape[0] == gl.upper.shape[0]
    assert np.all(gl.lower < gl.upper)


def test_shared_layout_sets_all_joints_to_one_value():
    gl = _layout("shared")
    X = np.array([[5.0, 3.0, 6.0, 3.2], [4.6, 2.1, 5.1, 2.6]])
    gains = gl.gains(X)
    assert gains.shape == (2, 4, 6)
    np.testing.assert_array_equal(gains, np.repeat(10.0 ** X[:, :, None], 6, axis=2))
    assert gl.variable_names == ["K_P", "K_D", "L_P", "L_D"]


def test_paper_layout_is_a_b_c_c_b_a():
    gl = _layout("paper", controller="pid")
    X = np.array([[4.0, 5.0, 6.0, 1.0, 2.0, 3.0, 1.5, 2.5, 3.5]])  # K_P a b c, K_I a b c, K_D a b c
    gains = gl.gains(X)[0]
    np.testing.assert_array_equal(gains[0], 10.0 ** np.array([4.0, 5.0, 6.0, 6.0, 5.0, 4.0]))
    np.testing.assert_array_equal(gains[1], 10.0 ** np.array([1.0, 2.0, 3.0, 3.0, 2.0, 1.0]))
    assert gl.variable_names[:3] == ["K_P[1,6]", "K_P[2,5]", "K_P[3,4]"]
    assert JOINT_SLOTS["paper"] == (0, 1, 2, 2, 1, 0)


def test_per_joint_layout_is_one_value_per_joint():
    gl = _layout("per_joint", controller="fic")
    X = np.linspace(0.0, 1.0, 18)[None, :]
    np.testing.assert_array_equal(gl.gains(X)[0], 10.0 ** X.reshape(3, 6))
    assert gl.variable_names[6] == "S_d[1]"


def test_at_bound_reports_variables_within_one_percent_of_the_box():
    gl = _layout("shared")
    lo, hi = gl.lower, gl.upper
    x = (lo + hi) / 2
    assert gl.at_bound(x) == []
    x = x.copy()
    x[0] = lo[0] + 0.009 * (hi[0] - lo[0])  # within 1 %
    x[3] = hi[3] - 0.011 * (hi[3] - lo[3])  # just outside
    x[2] = hi[2]
    assert gl.at_bound(x) == ["K_P", "L_P"]


@pytest.mark.parametrize(
    ("extra", "n_obj", "n_constr"),
    [
        ({}, 1, 0),
        ({"objective": {"kind": "weighted", "torque_weight": 0.1}}, 1, 0),
        ({"objective": {"kind": "pareto"}, "constraints": {"torque_rms_max": 500, "saturation_max": 0.2}}, 2, 2),
    ],
)
def test_the_problem_is_vectorised_with_the_specs_objectives_and_constraints(extra, n_obj, n_constr):
    problem = workers.Tuner(workers.validate_spec({**spec_dict(), **extra})).problem
    assert problem.elementwise is False
    assert (problem.n_var, problem.n_obj, problem.n_ieq_constr) == (4, n_obj, n_constr)


@pytest.mark.parametrize("seeds", [1, 3])
def test_each_generation_is_one_batched_evaluation_of_all_scenarios(monkeypatch, seeds):
    calls = []
    real = sim.evaluate_scenarios

    def counting(scenarios, gains, **kwargs):
        calls.append((len(scenarios), {name: np.shape(value) for name, value in gains.items()}))
        return real(scenarios, gains, **kwargs)

    monkeypatch.setattr(sim, "evaluate_scenarios", counting)
    spec = {**spec_dict(population=8, generations=3, duration=0.05), "validation": {"noise_seeds": []}}
    spec["robust"] = {"noise_seed_count": seeds}
    tuner = workers.Tuner(workers.validate_spec(spec))
    for generation in (1, 2, 3):
        row = tuner.step()
        assert len(calls) == generation  # one call per generation, never one per individual or scenario
        assert calls[-1][0] == seeds and all(shape == (8, 6) for shape in calls[-1][1].values())
        assert row.evaluations == 8 * generation
