"""A job's marks from its JSON (`workers.spec.verdicts.marks`): what the CLI and the dashboard print
beside its state."""

from __future__ import annotations

from workers.spec.verdicts import SATURATED_SHARE, marks


def _job(result=None, warnings=(), feasible=None) -> dict:
    return {"status": "succeeded", "result": result, "warnings": list(warnings), "progress": {"feasible": feasible}}


def test_a_plain_result_has_no_mark():
    assert marks(_job({"feasible": True, "saturation": 0.35})) == []


def test_an_infeasible_result_and_an_infeasible_best_so_far():
    assert marks(_job({"feasible": False, "saturation": 0.0})) == ["infeasible"]
    assert marks({"status": "cancelled", "result": None, "progress": {"feasible": False}}) == ["infeasible"]
    assert marks({"status": "running", "result": None, "progress": {"feasible": None}}) == []


def test_saturated_by_the_warning_or_by_the_share_of_a_job_finished_before_the_warnings():
    assert marks(_job({"feasible": True, "saturation": 0.2}, [{"code": "saturated", "message": "…"}])) == ["saturated"]
    assert marks(_job({"feasible": True, "saturation": SATURATED_SHARE + 0.01})) == ["saturated"]
    assert marks(_job({"feasible": True, "saturation": SATURATED_SHARE})) == []  # more than half, not half


def test_every_mark_in_order():
    warnings = [{"code": "torque_above_max", "message": "…"}, {"code": "cannot_follow", "message": "…"}]
    assert marks(_job({"feasible": False, "saturation": 1.0}, warnings)) == ["infeasible", "saturated", "cannot follow"]
