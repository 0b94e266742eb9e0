"""The CLI's labels of a robust job's scenarios name each scenario the worker builds, in its order."""

from __future__ import annotations

import workers
from app.cli.render import scenario_labels, scenario_set_text
from tests.helpers.jobs import spec_dict
from workers.tuning.scenarios import build_scenario, build_scenarios


def test_each_label_names_the_scenario_built_in_its_place():
    spec = workers.validate_spec(
        spec_dict(
            duration=0.2,
            robust={
                "paths": [{"trajectory": "square"}, {"trajectory": "sine"}],
                "noise_seed_count": 2,
                "payload_scale": [1.0, 1.5],
                "viscous_friction": [0.0, 20.0],
            },
        )
    )
    fields = spec.model_dump(mode="json")
    labels = scenario_labels(fields)
    scenarios = build_scenarios(spec)
    assert len(labels) == len(scenarios) == 16
    nominal = build_scenario(spec).robot
    for label, scenario in zip(labels, scenarios, strict=True):
        path, seed, payload, friction = label.split(", ")
        assert path == scenario.trajectory
        assert seed == f"seed {scenario.seed}"
        assert payload == f"payload ×{scenario.robot.m_p / nominal.m_p:g}"
        assert friction == f"b {scenario.robot.b:g}"
    assert scenario_set_text(fields) == (
        "16 scenarios: paths square, sine × noise seeds 0, 1 × payload ×1, ×1.5 × b 0, 20 N·m·s/rad (mean)"
    )


def test_a_job_of_one_scenario_is_nominal():
    fields = workers.validate_spec(spec_dict()).model_dump(mode="json")
    assert scenario_labels(fields) == ["nominal"]
    assert scenario_set_text(fields) == "one scenario (noise seed 0)"
